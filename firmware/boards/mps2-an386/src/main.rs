//! vpf firmware on QEMU's mps2-an386 (Cortex-M4F): a thin board around `vpf_firmware::Node`.
//!
//! * UART0: the host link (the vpf protocol), interrupt-driven into a fixed queue.
//! * UART1: the plant port (vpf_protocol::plant_port): the motor drivers' duties (and the wheel
//!   command) out after every tick and every run of the wheel speed loop between ticks (the
//!   plant's `Run`), the encoder counts in; the plant's `Go` lets the next tick
//!   run (lockstep). Between them the firmware's wheel speed loop and odometry (`wheels`).
//! * SysTick: one control period at `tick_hz` after each `Go`; the tick runs at its interrupt.
//!   The board's clock is its tick count: tick k is at round(k * 1e6 / tick_hz) us.
//! * Boot id: a counter kept across resets in `.uninit` RAM (see `boot`).
//! * Panic, HardFault and unexpected interrupts: motors off, then a semihosting exit with a
//!   code (see `fault`).
//!
//! On the host this crate builds as an empty program, so the workspace's tests run.
#![cfg_attr(target_os = "none", no_std)]
#![cfg_attr(target_os = "none", no_main)]

#[cfg(target_os = "none")]
mod board;
#[cfg(target_os = "none")]
mod boot;
#[cfg(target_os = "none")]
mod clock;
#[cfg(target_os = "none")]
mod fault;
#[cfg(target_os = "none")]
mod plant;
#[cfg(target_os = "none")]
mod uart;
#[cfg(target_os = "none")]
mod vectors;
#[cfg(target_os = "none")]
mod wheels;

#[cfg(not(target_os = "none"))]
fn main() {
    eprintln!(
        "vpf-board-mps2-an386 is firmware: build it with `cargo board` \
         (target/thumbv7em-none-eabihf/mcu/vpf-board-mps2-an386) and run it with `vpf hil`"
    );
}
