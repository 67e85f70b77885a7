//! Any text as a cable-leg scenario: parsing, overrides and every check of `Setup::new` must
//! return a value or an error, never panic. Relative paths resolve against `scenarios/`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    if let Ok(s) = rehabsim::scenario::Scenario::from_text(text, "fuzz.toml", &dir, &[]) {
        let _ = rehabsim::robots::cable_leg::Setup::new(&s);
    }
});
