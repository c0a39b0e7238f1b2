//! The device part of the vector table: the mps2-an386's 32 external interrupts (QEMU's model of
//! the AN386 FPGA image has an NVIC with 32 lines), every one of them to `DefaultHandler`, which
//! dispatches the UARTs' receive interrupts and treats any other line as a fault (see `fault`).
//!
//! cortex-m-rt's `device` feature leaves this table to the board; without it cortex-m-rt emits
//! the architecture's 240 vectors (960 bytes of flash for lines the board does not have).

/// External interrupt lines of the mps2-an386 (NVIC numbers 0 to 31).
const EXTERNAL_INTERRUPTS: usize = 32;

/// An interrupt vector: the handler's address.
type Vector = unsafe extern "C" fn();

extern "C" {
    /// cortex-m-rt's name for the handler `fault` defines with `#[exception] DefaultHandler`.
    fn DefaultHandler();
}

/// The interrupts portion of the vector table, placed by cortex-m-rt's link.x after the 16
/// system exception vectors.
#[link_section = ".vector_table.interrupts"]
#[no_mangle]
#[used]
static __INTERRUPTS: [Vector; EXTERNAL_INTERRUPTS] = [DefaultHandler; EXTERNAL_INTERRUPTS];
