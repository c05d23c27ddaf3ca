//! Any bytes as a scenario file: parsing and validation accept it or return an error, never
//! panic; an accepted scenario prints (`scenario show`) as TOML that parses back to the same
//! model (same hash) and has a placement count.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skyhaul::placement::Placements;
use skyhaul::Scenario;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(s) = Scenario::from_toml(text) else {
        return;
    };
    let shown = s.to_toml();
    let again = Scenario::from_toml(&shown)
        .unwrap_or_else(|e| panic!("`scenario show` output does not parse back: {e}\n{shown}"));
    assert_eq!(again.model_hash(), s.model_hash(), "{shown}");
    assert!(!Placements::new(&s).is_empty());
});
