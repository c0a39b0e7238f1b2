//! The last resort: a panic or a hard fault drives both PWM pins low, whatever state the HAL
//! objects are in, then halts. It writes the registers directly, so it works from any context.

use core::panic::PanicInfo;
use core::ptr::{read_volatile, write_volatile};

use cortex_m_rt::{exception, ExceptionFrame};

/// GPIOA: the PWM pins PA8 (left) and PA9 (right).
const GPIOA_BASE: usize = 0x4002_0000;
const GPIO_MODER: usize = 0x00;
const GPIO_BSRR: usize = 0x18;
/// TIM1's compare registers of channels 1 and 2.
const TIM1_BASE: usize = 0x4001_0000;
const TIM_CCR1: usize = 0x34;
const TIM_CCR2: usize = 0x38;
const PWM_PINS: [u32; 2] = [8, 9];

/// Both motors off: duty 0, and the PWM pins taken from the timer as plain outputs driven low.
pub fn motors_off() {
    // SAFETY: fixed, documented register addresses of the STM32F446; volatile single-word
    // accesses; nothing else may run once we are here (panic or fault).
    unsafe {
        write_volatile((TIM1_BASE + TIM_CCR1) as *mut u32, 0);
        write_volatile((TIM1_BASE + TIM_CCR2) as *mut u32, 0);
        let mut reset = 0u32;
        let mut mode_mask = 0u32;
        let mut mode_output = 0u32;
        for pin in PWM_PINS {
            reset |= 1 << (16 + pin);
            mode_mask |= 0b11 << (2 * pin);
            mode_output |= 0b01 << (2 * pin);
        }
        write_volatile((GPIOA_BASE + GPIO_BSRR) as *mut u32, reset);
        let moder = (GPIOA_BASE + GPIO_MODER) as *mut u32;
        write_volatile(moder, (read_volatile(moder) & !mode_mask) | mode_output);
    }
}

fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(info: &PanicInfo) -> ! {
    cortex_m::interrupt::disable();
    motors_off();
    // The location only: formatting the message would pull core::fmt into the image.
    match info.location() {
        Some(at) => defmt::error!("panic at {=str}:{=u32}", at.file(), at.line()),
        None => defmt::error!("panic"),
    }
    halt()
}

#[exception]
unsafe fn HardFault(frame: &ExceptionFrame) -> ! {
    motors_off();
    defmt::error!("hard fault at pc {=u32:#x}", frame.pc());
    halt()
}
