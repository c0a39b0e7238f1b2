//! The firmware node on raw bytes, well-formed messages with any field values and ticks at any
//! monotonic times: no panic, every wheel command finite and within the drive limits
//! (`vpf_tests::bad_input::node_input`). Every 2^16 inputs the totals go to stderr.
#![no_main]

use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

use libfuzzer_sys::fuzz_target;
use vpf_tests::bad_input::node_input::run_node;

static INPUTS: AtomicU64 = AtomicU64::new(0);
static TICKS: AtomicU64 = AtomicU64::new(0);
static RUNNING_TICKS: AtomicU64 = AtomicU64::new(0);
static FRAMES: AtomicU64 = AtomicU64::new(0);
static INVALID_MEASUREMENTS: AtomicU64 = AtomicU64::new(0);

fuzz_target!(|data: &[u8]| {
    let outcome = match run_node(data) {
        Ok(outcome) => outcome,
        Err(violation) => panic!("{violation}"),
    };
    TICKS.fetch_add(outcome.ticks, Relaxed);
    RUNNING_TICKS.fetch_add(outcome.running_ticks, Relaxed);
    FRAMES.fetch_add(u64::from(outcome.frames_ok), Relaxed);
    INVALID_MEASUREMENTS.fetch_add(u64::from(outcome.invalid_measurements), Relaxed);
    let n = INPUTS.fetch_add(1, Relaxed) + 1;
    if n % (1 << 16) == 0 {
        eprintln!(
            "node_input totals: {n} inputs, {} ticks checked ({} running), {} frames decoded, \
             {} measurements refused as invalid",
            TICKS.load(Relaxed),
            RUNNING_TICKS.load(Relaxed),
            FRAMES.load(Relaxed),
            INVALID_MEASUREMENTS.load(Relaxed)
        );
    }
});
