//! SysTick, in two roles that never overlap: it paces the control loop (one interrupt one
//! control period after the plant allowed the next tick) and, between interrupts, it is the
//! stopwatch that counts the cost of a tick or of received bytes in processor clocks.
//!
//! Under QEMU's `-icount shift=N` one instruction takes 2^N ns of virtual time and SysTick
//! counts the 25 MHz processor clock (40 ns), so a count of c clocks is c * 40 / 2^N
//! instructions (docs/method.md §9).

use core::sync::atomic::{compiler_fence, AtomicBool, Ordering};
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;

/// Processor clock of the mps2-an386 [Hz].
pub const SYSCLK_HZ: u32 = 25_000_000;
/// Largest SysTick reload.
const MAX_RELOAD: u32 = 0x00FF_FFFF;

/// SysTick CSR: CLKSOURCE = processor clock (0 would be the 1 MHz reference clock).
const CSR_CLKSOURCE_CORE: u32 = 1 << 2;

/// Set by the SysTick interrupt: a control period has passed.
static TICK_DUE: AtomicBool = AtomicBool::new(false);

/// SysTick as pacer and stopwatch.
pub struct Clock {
    syst: SYST,
    period_counts: u32,
}

impl Clock {
    /// Takes SysTick (stopped) for a loop at `tick_hz`.
    pub fn new(mut syst: SYST, tick_hz: u16) -> Self {
        syst.disable_interrupt();
        syst.disable_counter();
        syst.set_clock_source(SystClkSource::Core);
        let mut clock = Self {
            syst,
            period_counts: 0,
        };
        clock.set_rate(tick_hz);
        clock
    }

    /// The control rate [Hz] (0 is taken as 1; periods beyond SysTick's range are clipped).
    pub fn set_rate(&mut self, tick_hz: u16) {
        self.period_counts = (SYSCLK_HZ / u32::from(tick_hz.max(1))).clamp(2, MAX_RELOAD + 1);
    }

    /// Starts one control period; its end raises the SysTick interrupt.
    pub fn arm_period(&mut self) {
        self.syst.disable_counter();
        self.syst.set_clock_source(SystClkSource::Core);
        self.syst.set_reload(self.period_counts - 1);
        self.syst.clear_current();
        self.syst.enable_interrupt();
        self.syst.enable_counter();
    }

    /// True (once) when the armed period has passed.
    pub fn take_tick_due(&self) -> bool {
        TICK_DUE.swap(false, Ordering::AcqRel)
    }

    /// True when the armed period has passed (without taking it).
    pub fn is_tick_due(&self) -> bool {
        TICK_DUE.load(Ordering::Acquire)
    }

    /// Runs `f` and returns its result and the processor clocks it took (interrupts masked, so
    /// the count is the function's alone). SysTick is stopped afterwards.
    pub fn measure<R>(&mut self, f: impl FnOnce() -> R) -> (R, u32) {
        self.syst.disable_interrupt();
        self.syst.disable_counter();
        self.syst.set_clock_source(SystClkSource::Core);
        self.syst.set_reload(MAX_RELOAD);
        self.syst.clear_current();
        cortex_m::interrupt::free(|_| {
            self.syst.enable_counter();
            let start = SYST::get_current();
            // Keep the work between the two reads (volatile reads alone do not order it).
            compiler_fence(Ordering::SeqCst);
            let r = core::hint::black_box(f());
            compiler_fence(Ordering::SeqCst);
            let end = SYST::get_current();
            self.syst.disable_counter();
            (r, start.wrapping_sub(end) & MAX_RELOAD)
        })
    }
}

/// The SysTick interrupt: the period is over; SysTick stops until the next one is armed.
pub fn on_systick() {
    // SAFETY: only the SysTick control register is written, from its own interrupt.
    let syst = unsafe { &*SYST::PTR };
    // SAFETY: stops the counter and its interrupt; the clock source stays the processor clock.
    unsafe { syst.csr.write(CSR_CLKSOURCE_CORE) };
    TICK_DUE.store(true, Ordering::Release);
}

/// The board's time of each tick: tick k after a rate change at tick k0 and time t0 is at
/// t0 + round((k - k0) 1e6 / hz) us. Stepped tick by tick with a quotient and a remainder in
/// 32-bit arithmetic (the M4F has no 64-bit divide instruction; the software one is 864 bytes).
pub struct TickTimes {
    /// Time of the tick the rate took effect at [us].
    base_us: u64,
    /// round((k - k0) 1e6 / hz) as floor(((k - k0) 2e6 + hz) / 2hz): quotient and remainder.
    quotient_us: u64,
    remainder: u32,
    /// 2e6 / 2hz and 2e6 mod 2hz: what one tick adds.
    step_us: u32,
    step_remainder: u32,
    /// 2 hz.
    divisor: u32,
}

impl TickTimes {
    /// Tick 0 at time 0 at `tick_hz` (0 is taken as 1).
    pub fn new(tick_hz: u16) -> Self {
        let mut t = Self {
            base_us: 0,
            quotient_us: 0,
            remainder: 0,
            step_us: 0,
            step_remainder: 0,
            divisor: 2,
        };
        t.set_rate(0, tick_hz);
        t
    }

    /// The time of the current tick [us].
    pub fn now_us(&self) -> u64 {
        self.base_us + self.quotient_us
    }

    /// On to the next tick.
    pub fn advance(&mut self) {
        self.quotient_us += u64::from(self.step_us);
        self.remainder += self.step_remainder;
        if self.remainder >= self.divisor {
            self.remainder -= self.divisor;
            self.quotient_us += 1;
        }
    }

    /// The current tick is at `now_us` and counts at `tick_hz` from here on.
    pub fn set_rate(&mut self, now_us: u64, tick_hz: u16) {
        let hz = u32::from(tick_hz.max(1));
        self.base_us = now_us;
        self.divisor = 2 * hz;
        self.quotient_us = 0;
        // (0 * 2e6 + hz) / 2hz = 0 remainder hz.
        self.remainder = hz;
        self.step_us = 2_000_000 / self.divisor;
        self.step_remainder = 2_000_000 % self.divisor;
    }
}
