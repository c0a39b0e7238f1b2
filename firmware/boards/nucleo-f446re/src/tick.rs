//! The base tick: TIM5 interrupts at `BASE_TICK_HZ` and counts milliseconds.

use core::cell::RefCell;
use core::sync::atomic::{AtomicU32, Ordering};

use critical_section::Mutex;
use stm32f4xx_hal::pac::{interrupt, Interrupt, TIM5};
use stm32f4xx_hal::timer::{CounterHz, Event, Flag};
use stm32f4xx_hal::{ClearFlags, Listen};

/// Base ticks since start (wrapping): milliseconds at 1 kHz.
static TICKS: AtomicU32 = AtomicU32::new(0);
static TIMER: Mutex<RefCell<Option<CounterHz<TIM5>>>> = Mutex::new(RefCell::new(None));

/// Starts counting with `timer` (already started at the base rate).
pub fn start(mut timer: CounterHz<TIM5>) {
    timer.listen(Event::Update);
    critical_section::with(|cs| TIMER.borrow(cs).replace(Some(timer)));
    // SAFETY: the handler below only touches TICKS and TIMER, both made for sharing.
    unsafe { cortex_m::peripheral::NVIC::unmask(Interrupt::TIM5) };
}

/// Base ticks so far (wrapping).
pub fn ticks() -> u32 {
    TICKS.load(Ordering::Relaxed)
}

#[interrupt]
fn TIM5() {
    critical_section::with(|cs| {
        if let Some(timer) = TIMER.borrow(cs).borrow_mut().as_mut() {
            timer.clear_flags(Flag::Update);
        }
    });
    TICKS.store(
        TICKS.load(Ordering::Relaxed).wrapping_add(1),
        Ordering::Relaxed,
    );
}
