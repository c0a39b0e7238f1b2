//! The scenario loader on any text: no panic, every error one line naming the file and a field
//! (`vpf_tests::bad_input::scenario_input`). Every 2^14 inputs the totals go to stderr.
#![no_main]

use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

use libfuzzer_sys::fuzz_target;
use vpf_tests::bad_input::scenario_input::{check_scenario, ScenarioOutcome};

static INPUTS: AtomicU64 = AtomicU64::new(0);
static REFUSED: AtomicU64 = AtomicU64::new(0);
static BUILT: AtomicU64 = AtomicU64::new(0);

fuzz_target!(|data: &[u8]| {
    // The loader takes text; bytes that are not UTF-8 are refused before it (`read_to_string`).
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match check_scenario(text) {
        Ok(ScenarioOutcome::Refused) => REFUSED.fetch_add(1, Relaxed),
        Ok(ScenarioOutcome::Built) => BUILT.fetch_add(1, Relaxed),
        Ok(ScenarioOutcome::Checked) => 0,
        Err(violation) => panic!("{violation}"),
    };
    let n = INPUTS.fetch_add(1, Relaxed) + 1;
    if n % (1 << 14) == 0 {
        eprintln!(
            "scenario_toml totals: {n} texts, {} refused (each error checked), {} built",
            REFUSED.load(Relaxed),
            BUILT.load(Relaxed)
        );
    }
});
