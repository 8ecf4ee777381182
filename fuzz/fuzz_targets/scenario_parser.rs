//! Fuzz the scenario parser and validator: any bytes, as a scenario file and as
//! `--set` overrides, must give a scenario or an error, never a panic. See
//! docs/robustness.md for how to run it.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // The whole input as a scenario file.
    if let Ok(sc) = trackdyn::scenario::parse(text, "fuzz", &[]) {
        let _ = trackdyn::scenario::validate(&sc);
        let _ = trackdyn::run::check(&sc);
    }
    // Its lines as overrides of the default scenario.
    let sets: Vec<String> = text.lines().take(8).map(String::from).collect();
    let base = trackdyn::scenario::embedded::get("paper-case3").unwrap();
    if let Ok(sc) = trackdyn::scenario::parse(base, "fuzz", &sets) {
        let _ = trackdyn::scenario::validate(&sc);
    }
});
