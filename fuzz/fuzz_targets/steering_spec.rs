//! The steering-spec parser on arbitrary strings (specs naming files are skipped: the fuzzer
//! must not open arbitrary paths).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(s) = std::str::from_utf8(data) {
        if s.starts_with("file:") {
            return;
        }
        if let Ok(st) = skidpad_steer::Steering::parse(s) {
            for t in [0.0, 0.25, 1.0, 100.0] {
                assert!(st.value(t).is_finite());
            }
        }
    }
});
