//! The steering CSV reader on arbitrary text.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(s) = std::str::from_utf8(data) {
        if let Ok(st) = skidpad_steer::Steering::from_csv_str(s, "fuzz.csv") {
            for t in [-1.0, 0.0, 0.5, 1e6] {
                assert!(st.value(t).is_finite());
            }
        }
    }
});
