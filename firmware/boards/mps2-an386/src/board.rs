//! The board's loop: host bytes into the node as they arrive, one control tick per SysTick
//! period once the plant has answered the previous tick, the node's frames out on UART0 and the
//! wheel command out on the plant port; between ticks the wheel speed loop runs at its own rate
//! (`SPEED_LOOP_HZ`), once per `Run` of the plant, whose encoder counts it reads.

use cortex_m::peripheral::NVIC;
use cortex_m_rt::entry;
use vpf_firmware::speed_loop::SpeedLoopRate;
use vpf_firmware::Node;
use vpf_protocol::plant_port::{
    state_code, BoardPacket, FaultPath, PlantPacket, RxAckReport, TickProbe, TickReport,
};
use vpf_protocol::MCU_TO_HOST_MAX_FRAME;

use crate::clock::{Clock, TickTimes};
use crate::fault::{inject, motors_off_and_exit, Irq};
use crate::plant::PlantPort;
use crate::uart::{RX_QUEUE_LEN, UART0, UART1};
use crate::wheels::{Wheels, LEFT, RIGHT, SPEED_LOOP_HZ};

/// Host bytes staged until their frame is complete: a queue's worth.
const HOST_STAGING: usize = RX_QUEUE_LEN;
/// Room for the node's frames after one tick (its whole TX queue).
const HOST_TX_BUF: usize = MCU_TO_HOST_MAX_FRAME * vpf_firmware::node::TX_QUEUE_LEN;
/// Tick rate before the host's `Configure` [Hz] (the protocol's default).
const DEFAULT_TICK_HZ: u16 = 100;

/// The board's state between loop passes.
struct Board {
    node: Node,
    clock: Clock,
    plant: PlantPort,
    wheels: Wheels,
    /// Ticks done.
    ticks: u32,
    /// The tick rate, and the time of the coming tick at it.
    tick_hz: u16,
    /// The wheel speed loop's rate at the tick rate, and the wheel command it follows [rad/s].
    speed_rate: SpeedLoopRate,
    command_radps: (f32, f32),
    tick_times: TickTimes,
    /// Time of the latest tick: the stamp of the bytes received after it [us].
    now_us: u64,
    /// Host bytes drained from UART0 while no delimiter came with them (from the front).
    staging: [u8; HOST_STAGING],
    staged: usize,
    host_rx_total: u32,
    host_tx_total: u32,
    /// Clocks spent on received bytes since the last acknowledgement.
    rx_counts: u32,
    expected_rx_total: Option<u32>,
    acked_rx_total: Option<u32>,
    /// The plant allowed the next tick once this many host bytes were handled.
    go: Option<u32>,
    /// A control period is running.
    armed: bool,
}

#[entry]
fn main() -> ! {
    // First, before any interrupt: the record is read and written once.
    let boot_id = crate::boot::next_boot_id();
    let Some(cp) = cortex_m::Peripherals::take() else {
        motors_off_and_exit(FaultPath::Panic)
    };
    UART0.init();
    UART1.init();
    // SAFETY: both handlers exist (fault::DefaultHandler dispatches them).
    unsafe {
        NVIC::unmask(Irq::Uart0Rx);
        NVIC::unmask(Irq::Uart1Rx);
    }
    let mut board = Board {
        node: Node::with_boot_id(boot_id),
        clock: Clock::new(cp.SYST, DEFAULT_TICK_HZ),
        plant: PlantPort::new(),
        wheels: Wheels::new(),
        ticks: 0,
        tick_hz: DEFAULT_TICK_HZ,
        speed_rate: SpeedLoopRate::nearest(SPEED_LOOP_HZ, DEFAULT_TICK_HZ),
        command_radps: (0.0, 0.0),
        tick_times: TickTimes::new(DEFAULT_TICK_HZ),
        now_us: 0,
        staging: [0u8; HOST_STAGING],
        staged: 0,
        host_rx_total: 0,
        host_tx_total: 0,
        rx_counts: 0,
        expected_rx_total: None,
        acked_rx_total: None,
        go: None,
        armed: false,
    };
    loop {
        board.step();
    }
}

impl Board {
    /// One pass of the loop; sleeps when there was nothing to do.
    fn step(&mut self) {
        let mut busy = false;
        // Received bytes wait while a period runs (SysTick is busy pacing, not counting).
        if !self.armed {
            busy |= self.host_rx();
        }
        self.ack_if_due();
        match self.plant.poll() {
            Ok(Some(PlantPacket::Go { host_tx_total, .. })) => {
                self.go = Some(host_tx_total);
                busy = true;
            }
            Ok(Some(PlantPacket::Expect { host_tx_total })) => {
                self.expected_rx_total = Some(host_tx_total);
                self.ack_if_due();
                busy = true;
            }
            Ok(Some(PlantPacket::Run { .. })) => {
                self.run_speed_loop();
                let (left_duty, right_duty) = (LEFT.signed_duty(), RIGHT.signed_duty());
                self.plant.send(&BoardPacket::Duty {
                    left_duty,
                    right_duty,
                });
                busy = true;
            }
            Ok(Some(PlantPacket::Inject(fault))) => inject(fault),
            Ok(None) => {}
            Err(_) => motors_off_and_exit(FaultPath::PlantPortError),
        }
        if let Some(total) = self.go {
            if !self.armed && self.host_rx_total >= total {
                self.go = None;
                self.armed = true;
                self.clock.arm_period();
            }
        }
        if self.armed && self.clock.take_tick_due() {
            self.armed = false;
            self.tick();
            busy = true;
        }
        if !busy {
            cortex_m::interrupt::free(|_| {
                // A pending interrupt wakes WFI even while masked; it runs after `free`.
                if !self.host_rx_ready() && !UART1.has_rx() && !self.clock.is_tick_due() {
                    cortex_m::asm::wfi();
                }
            });
        }
    }

    /// Moves queued host bytes into the staging buffer once all the rig announced are in (or
    /// the queue is full), and, when a frame delimiter came with them (or the buffer is full),
    /// hands the node everything staged as one contiguous run: the node takes each whole frame
    /// in it as a slice, whatever pieces the line delivered it in, and keeps a partial frame at
    /// the end itself. Pieces without a delimiter cost the node nothing. True when there were
    /// bytes.
    fn host_rx(&mut self) -> bool {
        if !self.host_rx_ready() {
            return false;
        }
        let staged = self.staged;
        let (n, delimiters) = UART0.drain(self.staging.get_mut(staged..).unwrap_or(&mut []));
        if n == 0 {
            return false;
        }
        self.host_rx_total = self.host_rx_total.wrapping_add(n as u32);
        let total = staged + n;
        if delimiters == 0 && total < HOST_STAGING {
            self.staged = total;
            return true;
        }
        self.staged = 0;
        let (node, now_us) = (&mut self.node, self.now_us);
        let run = self.staging.get(..total).unwrap_or(&[]);
        let ((), counts) = self.clock.measure(|| node.receive(run, now_us));
        self.rx_counts = self.rx_counts.saturating_add(counts);
        true
    }

    /// True when queued host bytes are to be handed to the node now.
    fn host_rx_ready(&self) -> bool {
        let queued = UART0.rx_len();
        let announced = self
            .expected_rx_total
            .map_or(0, |e| e.wrapping_sub(self.host_rx_total) as usize);
        // The rig announces every write on the plant port first (`Expect`); that packet may
        // arrive after the bytes themselves, so bytes wait until one covers them.
        queued >= RX_QUEUE_LEN || (announced > 0 && queued >= announced)
    }

    /// One `RxAck` when the bytes the host announced have all been handled.
    fn ack_if_due(&mut self) {
        let Some(expected) = self.expected_rx_total else {
            return;
        };
        if self.host_rx_total != expected || self.acked_rx_total == Some(expected) {
            return;
        }
        self.acked_rx_total = Some(expected);
        let d = self.node.decode_stats();
        let m = self.node.measurement_stats();
        self.plant.send(&BoardPacket::RxAck(RxAckReport {
            host_rx_total: self.host_rx_total,
            frames_ok: d.frames_ok,
            frames_dropped: d
                .crc_errors
                .saturating_add(d.cobs_errors)
                .saturating_add(d.unknown_message)
                .saturating_add(d.oversize),
            used: m.used,
            not_running: m.not_running,
            other_target: m.other_target,
            old: m.old,
            stale: m.stale,
            invalid: m.invalid,
            crc_errors: d.crc_errors,
            cobs_errors: d.cobs_errors,
            unknown_message: d.unknown_message,
            systick_counts: self.rx_counts,
        }));
        self.rx_counts = 0;
    }

    /// The control tick: the encoders, the node's tick with the wheel travel, its frames to the
    /// host, the wheel speed loops, and the duties to the plant.
    fn tick(&mut self) {
        let now_us = self.tick_times.now_us();
        let target_index = self.node.controller().target_index();
        let travel = self.wheels.travel();
        let node = &mut self.node;
        let (cmd, counts) = self
            .clock
            .measure(|| node.tick_with_odometry(now_us, travel));
        self.now_us = now_us;
        self.command_radps = (cmd.left_radps, cmd.right_radps);
        self.run_speed_loop();

        let mut out = [0u8; HOST_TX_BUF];
        let n = self.node.poll_tx(&mut out);
        UART0.send(out.get(..n).unwrap_or(&[]));
        self.host_tx_total = self.host_tx_total.wrapping_add(n as u32);

        let status = self.node.controller().status();
        self.plant.send(&BoardPacket::Tick(TickReport {
            tick: self.ticks,
            time_us: now_us,
            left_radps: cmd.left_radps,
            right_radps: cmd.right_radps,
            left_duty: LEFT.signed_duty(),
            right_duty: RIGHT.signed_duty(),
            odometry_m: status.odometry_m,
            probe: TickProbe {
                state: state_code(status.state),
                target_index,
                switched: cmd.switched,
                v_law_mps: status.v_law_mps,
                omega_law_radps: status.omega_law_radps,
                omega_t_radps: status.omega_t_radps,
                m_d: status.m_d,
                v_mps: cmd.v_mps,
                omega_radps: cmd.omega_radps,
            },
            host_tx_total: self.host_tx_total,
            tick_systick_counts: counts,
        }));
        self.ticks = self.ticks.wrapping_add(1);
        self.tick_times.advance();

        // A new rate (after Configure) counts from the next tick.
        let hz = self.node.controller().params().tick_hz.max(1);
        if hz != self.tick_hz {
            let next_us = self.tick_times.now_us();
            self.tick_times.set_rate(next_us, hz);
            self.tick_hz = hz;
            self.clock.set_rate(hz);
            // The nearest rate that fits: SPEED_LOOP_HZ itself when the tick rate divides it.
            self.speed_rate = SpeedLoopRate::nearest(SPEED_LOOP_HZ, hz);
        }
    }

    /// One run of the wheel speed loops toward the last tick's command (with the tick, and at
    /// each `Run` of the plant between ticks); the node reports the duties.
    fn run_speed_loop(&mut self) {
        let (left, right) = self.command_radps;
        self.wheels.update(left, right, self.speed_rate.period_s);
        self.node
            .set_wheel_duties(LEFT.signed_duty(), RIGHT.signed_duty());
    }
}
