//! The firmware node on raw bytes, well-formed messages with any field values and ticks at any
//! monotonic times: no panic, every wheel command finite and within the drive limits
//! (`vpf_tests::bad_input::node_input`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use vpf_tests::bad_input::node_input::run_node;

fuzz_target!(|data: &[u8]| {
    if let Err(violation) = run_node(data) {
        panic!("{violation}");
    }
});
