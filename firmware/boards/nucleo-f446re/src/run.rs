//! Init, configuration and the loop.

use cortex_m_rt::entry;
use defmt_rtt as _;
use stm32f4xx_hal::pac;
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::qei::Qei;
use stm32f4xx_hal::rcc::Config;
use stm32f4xx_hal::serial::Serial;
use vpf_firmware::{Node, WheelCommand};
use vpf_protocol::frame::MCU_TO_HOST_MAX_FRAME;

use crate::schedule::{ControlSchedule, Count16, MillisClock};
use crate::settings::{BASE_TICK_HZ, BASE_TICK_S, HOST_BAUD, MAX_CATCH_UP_TICKS, PWM_HZ};
use crate::wheels::{LeftEncoder, RightEncoder, Wheels};
use crate::{tick, uart};

/// Telemetry bytes staged per controller tick (several frames).
const TX_STAGE_LEN: usize = 4 * MCU_TO_HOST_MAX_FRAME;

/// Base ticks between two status lines on the defmt log (1 s).
const LOG_EVERY_TICKS: u32 = BASE_TICK_HZ;

/// The controller state for the log (without core::fmt).
fn state_name(state: vpf_protocol::ControllerState) -> &'static str {
    use vpf_protocol::ControllerState as S;
    match state {
        S::Idle => "idle",
        S::Ready => "ready",
        S::Running => "running",
        S::Stopping => "stopping",
        S::Stopped => "stopped",
        S::Finished => "finished",
    }
}

/// One status line: controller state and target, wheel speeds, link errors.
fn log_status(node: &Node, wheels: &Wheels) {
    let (rx_overflow, line_errors) = uart::errors();
    let (left_radps, right_radps) = wheels.measured_radps();
    let status = node.controller().status();
    defmt::info!(
        "state {=str} target {} wheels {} {} rad/s (measured) faults {=u16:#x} rx overflow {} line errors {} frames dropped {}",
        state_name(status.state),
        status.target_index,
        left_radps,
        right_radps,
        node.faults(),
        rx_overflow,
        line_errors,
        node.decode_stats().dropped(),
    );
}

#[entry]
fn main() -> ! {
    // First, before any interrupt: the record is read and written once.
    let boot_id = crate::boot::next_boot_id();
    let Some(dp) = pac::Peripherals::take() else {
        crate::halt::motors_off();
        loop {
            cortex_m::asm::wfi();
        }
    };
    // 16 MHz HSI through the PLL: needs no crystal or ST-LINK clock.
    let mut rcc = dp
        .RCC
        .freeze(Config::hsi().sysclk(84.MHz()).pclk1(42.MHz()));
    let gpioa = dp.GPIOA.split(&mut rcc);
    let gpiob = dp.GPIOB.split(&mut rcc);
    let gpioc = dp.GPIOC.split(&mut rcc);

    // Motors: TIM1 CH1 (PA8) left, CH2 (PA9) right; direction pins PC7 and PB6; duty 0 first.
    let (_pwm, (ch1, ch2, ..)) = dp.TIM1.pwm_hz(PWM_HZ.Hz(), &mut rcc);
    let mut pwm_left = ch1.with(gpioa.pa8);
    let mut pwm_right = ch2.with(gpioa.pa9);
    pwm_left.set_duty(0);
    pwm_right.set_duty(0);
    pwm_left.enable();
    pwm_right.enable();
    let dir_left = gpioc.pc7.into_push_pull_output();
    let dir_right = gpiob.pb6.into_push_pull_output();

    // Encoders: TIM2 on PA0/PA1 (left), TIM3 on PA6/PA7 (right).
    let enc_left = LeftEncoder(Qei::new(dp.TIM2, (gpioa.pa0, gpioa.pa1), &mut rcc));
    let enc_right = RightEncoder {
        qei: Qei::new(dp.TIM3, (gpioa.pa6, gpioa.pa7), &mut rcc),
        total: Count16::new(),
    };
    let mut wheels = Wheels::new(
        (pwm_left, dir_left, enc_left),
        (pwm_right, dir_right, enc_right),
    );

    // Host link: USART2 on PA2 (TX) / PA3 (RX), the ST-LINK virtual COM port.
    let Ok(serial) = Serial::new(dp.USART2, (gpioa.pa2, gpioa.pa3), HOST_BAUD.bps(), &mut rcc)
    else {
        defmt::error!("USART2: {} baud cannot be set", HOST_BAUD);
        crate::halt::motors_off();
        loop {
            cortex_m::asm::wfi();
        }
    };
    uart::start(serial);

    // Base tick: TIM5 at 1 kHz.
    let mut timer = dp.TIM5.counter_hz(&mut rcc);
    if timer.start(BASE_TICK_HZ.Hz()).is_err() {
        defmt::error!("TIM5: {} Hz cannot be set", BASE_TICK_HZ);
        crate::halt::motors_off();
        loop {
            cortex_m::asm::wfi();
        }
    }
    tick::start(timer);
    defmt::info!(
        "vpf on Nucleo-F446RE: USART2 at {} baud, base tick {} Hz",
        HOST_BAUD,
        BASE_TICK_HZ
    );

    let mut node = Node::with_boot_id(boot_id);
    let mut clock = MillisClock::new();
    let mut schedule = ControlSchedule::new(BASE_TICK_HZ);
    let mut command = WheelCommand::default();
    let mut done_ticks = tick::ticks();
    let mut rx = [0u8; 64];
    // The received bytes in `rx` not yet handed to the node: rx[rx_from..rx_to].
    let (mut rx_from, mut rx_to) = (0usize, 0usize);
    let mut stage = [0u8; TX_STAGE_LEN];
    let mut since_log = 0u32;
    loop {
        // Received bytes, stamped with the last base tick handled (the controller's clock never
        // goes back), one frame at a time while no base tick is due: a due tick waits for the
        // frame being handled at most, the rest wait in `rx` and the queue.
        let now_us = clock.now_us(done_ticks);
        while tick::ticks() == done_ticks {
            if rx_from >= rx_to {
                rx_from = 0;
                rx_to = uart::take_rx(&mut rx);
                if rx_to == 0 {
                    break;
                }
            }
            let bytes = rx.get(rx_from..rx_to).unwrap_or_default();
            let rest = node.receive_frame(bytes, now_us).len();
            rx_from = rx_to.saturating_sub(rest);
        }

        // Each base tick since the last pass: the controller on its schedule, the wheels on all.
        let behind = tick::ticks().wrapping_sub(done_ticks);
        if behind > MAX_CATCH_UP_TICKS {
            done_ticks = done_ticks.wrapping_add(behind - MAX_CATCH_UP_TICKS);
        }
        while done_ticks != tick::ticks() {
            done_ticks = done_ticks.wrapping_add(1);
            let t_us = clock.now_us(done_ticks);
            if schedule.base_tick(node.controller().params().tick_hz) {
                command = node.tick_with_odometry(t_us, wheels.travel());
                let room = uart::tx_room().min(stage.len());
                let n = stage.get_mut(..room).map_or(0, |s| node.poll_tx(s));
                uart::send(stage.get(..n).unwrap_or_default());
            }
            let (left_duty, right_duty) =
                wheels.update(command.left_radps, command.right_radps, BASE_TICK_S);
            node.set_wheel_duties(left_duty, right_duty);
            since_log += 1;
            if since_log >= LOG_EVERY_TICKS {
                since_log = 0;
                log_status(&node, &wheels);
            }
        }
        cortex_m::asm::wfi();
    }
}
