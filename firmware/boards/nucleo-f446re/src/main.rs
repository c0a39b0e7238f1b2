//! vpf firmware on an ST Nucleo-F446RE (STM32F446RE, Cortex-M4F): a thin binary around
//! `vpf_firmware::Node`. Init, configuration, loop:
//!
//! * USART2 (PA2/PA3, the ST-LINK virtual COM port) carries the host link; its receive and
//!   transmit interrupts move bytes through fixed queues ([`uart`]).
//! * TIM5 interrupts at [`settings::BASE_TICK_HZ`] (1 kHz): the clock and the wheel speed loops;
//!   the controller ticks every `BASE_TICK_HZ / tick_hz` base ticks ([`schedule`]).
//! * TIM1 PWM plus a direction pin per motor driver, TIM2 and TIM3 quadrature encoders
//!   ([`wheels`]).
//! * A panic or a hard fault turns both motors off before halting ([`halt`]).
//! * Each boot reports its own id, a counter kept across resets in `.uninit` RAM (`boot`).
//!
//! Built for the host (as a workspace member) only the pure modules and a stub `main` compile.
#![cfg_attr(target_os = "none", no_std, no_main)]
#![deny(missing_docs)]

pub mod schedule;
pub mod settings;

#[cfg(target_os = "none")]
mod boot;
#[cfg(target_os = "none")]
mod halt;
#[cfg(target_os = "none")]
mod tick;
#[cfg(target_os = "none")]
mod uart;
#[cfg(target_os = "none")]
mod wheels;

#[cfg(target_os = "none")]
mod run;

/// On the host there is no board: say how to build and flash it.
#[cfg(not(target_os = "none"))]
fn main() {
    eprintln!(
        "vpf-board-nucleo-f446re runs on an STM32F446RE: build it with `cargo nucleo` and flash \
         it with `cargo run --release` in firmware/boards/nucleo-f446re (probe-rs)"
    );
}
