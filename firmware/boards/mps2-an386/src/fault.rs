//! Every way out of the control loop: the panic handler, the HardFault handler and unexpected
//! interrupts all turn the motors off first (a zero wheel command and a `MotorsOff` packet on the
//! plant port), then end the program through semihosting with
//! [`exit_code`](vpf_protocol::plant_port::exit_code).

use core::panic::PanicInfo;
use cortex_m_rt::{exception, ExceptionFrame};
use vpf_protocol::plant_port::{exit_code, BoardPacket, FaultPath, MAX_LEN};

use crate::uart::{UART0, UART1};

/// Semihosting SYS_EXIT_EXTENDED: an exit status other than 0 or 1.
const SYS_EXIT_EXTENDED: usize = 0x20;
/// ADP_Stopped_ApplicationExit.
const APPLICATION_EXIT: usize = 0x2_0026;

/// Ends the program with `status` (QEMU's exit status).
pub fn exit(status: u32) -> ! {
    let block = [APPLICATION_EXIT, status as usize];
    // SAFETY: a semihosting call with its parameter block (QEMU runs with semihosting on).
    unsafe { cortex_m_semihosting::syscall(SYS_EXIT_EXTENDED, &block) };
    loop {
        cortex_m::asm::wfi();
    }
}

/// Turns the motors off, reports why on the plant port, and exits. Never returns.
pub fn motors_off_and_exit(fault: FaultPath) -> ! {
    cortex_m::interrupt::disable();
    crate::wheels::motors_off();
    let mut packet = [0u8; MAX_LEN];
    let n = BoardPacket::MotorsOff(fault).encode(&mut packet);
    UART1.send(packet.get(..n).unwrap_or(&[]));
    exit(exit_code(fault))
}

#[panic_handler]
fn panic(_info: &PanicInfo) -> ! {
    motors_off_and_exit(FaultPath::Panic)
}

#[exception]
unsafe fn HardFault(_frame: &ExceptionFrame) -> ! {
    motors_off_and_exit(FaultPath::HardFault)
}

/// Device interrupts: UART0 RX (IRQ 0) and UART1 RX (IRQ 2); anything else is a fault.
#[exception]
unsafe fn DefaultHandler(irqn: i16) {
    match irqn {
        0 => UART0.on_rx_interrupt(),
        2 => UART1.on_rx_interrupt(),
        _ => motors_off_and_exit(FaultPath::UnexpectedInterrupt),
    }
}

#[exception]
fn SysTick() {
    crate::clock::on_systick();
}

/// Interrupts of the board (NVIC numbers).
#[derive(Clone, Copy)]
pub enum Irq {
    /// UART0 receive.
    Uart0Rx = 0,
    /// UART1 receive.
    Uart1Rx = 2,
    /// An interrupt without a handler (used to test the fault path).
    Unhandled = 5,
}

// SAFETY: the numbers are NVIC interrupt lines of the mps2-an386.
unsafe impl cortex_m::interrupt::InterruptNumber for Irq {
    fn number(self) -> u16 {
        self as u16
    }
}

/// Provokes `fault` (a rig test of the fault paths).
pub fn inject(fault: FaultPath) -> ! {
    match fault {
        FaultPath::Panic => {
            #[allow(clippy::panic)]
            {
                panic!("fault injected from the plant port")
            }
        }
        FaultPath::HardFault => cortex_m::asm::udf(),
        FaultPath::UnexpectedInterrupt => {
            // SAFETY: unmasking an interrupt whose handler is the fault path.
            unsafe { cortex_m::peripheral::NVIC::unmask(Irq::Unhandled) };
            cortex_m::peripheral::NVIC::pend(Irq::Unhandled);
            cortex_m::asm::dsb();
            cortex_m::asm::isb();
            // Taken at once; should it not be, the rig sees no answer and reports a hang.
            loop {
                cortex_m::asm::wfi();
            }
        }
        FaultPath::PlantPortError => motors_off_and_exit(FaultPath::PlantPortError),
    }
}
