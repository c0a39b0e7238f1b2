//! The frame decoders of both directions on any bytes: no panic, no false accept
//! (`vpf_tests::bad_input::frames`). Every 2^20 inputs the totals go to stderr.
#![no_main]

use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

use libfuzzer_sys::fuzz_target;
use vpf_tests::bad_input::frames::check_frames;

static INPUTS: AtomicU64 = AtomicU64::new(0);
static ACCEPTED: AtomicU64 = AtomicU64::new(0);
static NON_CANONICAL: AtomicU64 = AtomicU64::new(0);
static CORRUPTED: AtomicU64 = AtomicU64::new(0);

fuzz_target!(|data: &[u8]| {
    let outcome = match check_frames(data) {
        Ok(outcome) => outcome,
        Err(violation) => panic!("{violation}"),
    };
    ACCEPTED.fetch_add(u64::from(outcome.accepted), Relaxed);
    NON_CANONICAL.fetch_add(u64::from(outcome.non_canonical), Relaxed);
    CORRUPTED.fetch_add(u64::from(outcome.corrupted), Relaxed);
    let n = INPUTS.fetch_add(1, Relaxed) + 1;
    if n % (1 << 20) == 0 {
        eprintln!(
            "frame_decoder totals: {n} inputs, {} messages accepted (each re-encoded and \
             compared), {} non-canonical bodies refused, {} corrupted frames, 0 false accepts",
            ACCEPTED.load(Relaxed),
            NON_CANONICAL.load(Relaxed),
            CORRUPTED.load(Relaxed)
        );
    }
});
