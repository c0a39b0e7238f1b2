//! The frame decoders of both directions on any bytes: no panic, no false accept
//! (`vpf_tests::bad_input::frames`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use vpf_tests::bad_input::frames::check_frames;

fuzz_target!(|data: &[u8]| {
    if let Err(violation) = check_frames(data) {
        panic!("{violation}");
    }
});
