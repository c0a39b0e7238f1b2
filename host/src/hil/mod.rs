//! Hardware in the loop on an emulated board: the firmware image of `vpf-board-mps2-an386`
//! running in QEMU, behind the same [`Mcu`](crate::sim::mcu::Mcu) trait as the in-process
//! firmware, so `vpf hil` runs the simulator's world against it (docs/method.md §9).
//!
//! * [`qemu`]: the QEMU process and its UART sockets.
//! * [`board_mcu`]: the board as the closed loop's MCU (host link on UART0, plant port on UART1).
//! * [`run`]: one run of a scenario on the board.
//! * [`figures`]: the firmware's cost per tick and per frame, flash and RAM, against the goals.
//! * [`elf`]: flash and static RAM of the image.

pub mod board_mcu;
pub mod elf;
pub mod error;
pub mod figures;
pub mod qemu;
pub mod run;

pub use board_mcu::{BoardLog, BoardMcu, BoardTick};
pub use error::HilError;
pub use figures::FirmwareFigures;
pub use qemu::{default_firmware, find_qemu, QemuConfig};
pub use run::{run_hil, HilOptions, HilOutput};
