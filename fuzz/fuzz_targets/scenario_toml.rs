//! The scenario loader on any text: no panic, every error one line naming the file and a field
//! (`vpf_tests::bad_input::scenario_input`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use vpf_tests::bad_input::scenario_input::check_scenario;

fuzz_target!(|data: &[u8]| {
    // The loader takes text; bytes that are not UTF-8 are refused before it (`read_to_string`).
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Err(violation) = check_scenario(text) {
        panic!("{violation}");
    }
});
