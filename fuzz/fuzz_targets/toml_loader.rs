//! The car-file loader on arbitrary bytes: an error or a validated car, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(car) = skidpad_vehicle::Car::from_toml_str(text, "fuzz.toml") {
            assert!(car.validate().is_ok());
        }
    }
});
