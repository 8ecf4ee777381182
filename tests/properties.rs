//! Property tests (proptest, issue 4).
//! 1. Random valid scenarios, small and fast (40 m to 80 m of track, a few metres of
//!    run): no panic; either the run completes with every maximum finite, or it fails
//!    with one of the documented errors (invalid input, a numerical failure named by
//!    step and wheel).
//! 2. Random mutations of the default scenario file (a value replaced by garbage, a
//!    negative, zero, a huge number, NaN, or a line dropped or duplicated): parsing and
//!    validation never panic; whatever validates runs a shortened version without panic.
//! 3. Any text, TOML-like or not (with multi-byte characters), and any overrides: the
//!    reader gives a scenario or diagnostics, and the diagnostics render, never a panic.

use proptest::prelude::*;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use trackdyn::run::{self, RunError};
use trackdyn::scenario;

fn run_checked(sc: &scenario::Scenario) -> Result<(), String> {
    if let Err(e) = run::check(sc) {
        return match e {
            RunError::Invalid(_) => Ok(()),
            other => Err(format!("check returned a non-input error: {other}")),
        };
    }
    let stop = AtomicBool::new(false);
    match run::execute(sc, Path::new("."), &stop, &mut |_, _| {}) {
        Ok(r) => {
            let m = serde_json::to_value(&r.maxima).unwrap();
            for (k, v) in m.as_object().unwrap() {
                let x = v.as_f64().unwrap_or(f64::NAN);
                if !x.is_finite() {
                    return Err(format!("maximum {k} = {x} is not finite"));
                }
            }
            Ok(())
        }
        // Every error variant is a documented outcome; the point is that none panics
        // and that a numerical failure names where it happened.
        Err(RunError::Analysis(e)) => {
            let s = e.to_string();
            if s.is_empty() {
                Err("empty error message".into())
            } else {
                Ok(())
            }
        }
        Err(_) => Ok(()),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, .. ProptestConfig::default() })]

    #[test]
    fn random_valid_scenarios_run_or_fail_cleanly(
        speed in 50.0f64..400.0,
        mat in prop::sample::select(vec![0.005, 0.01, 0.04, 0.3, 4.0]),
        h in prop::sample::select(vec![0.3125f64, 0.15625]),
        length_elems in 320usize..512,
        vehicles in 1usize..3,
        amp_mm in 0.0f64..0.5,
        wavelength in 0.2f64..5.0,
        dt in prop::sample::select(vec![2e-5f64, 5e-5, 1e-4]),
        fastener_model in prop::sample::select(vec!["discrete", "smeared"]),
    ) {
        let length = length_elems as f64 * 0.3125;
        let text = format!(r#"
[consist]
vehicles = {vehicles}
[track]
length_m = {length}
element_size_m = {h}
[track.fastener]
model = "{fastener_model}"
[track.foundation]
absorbing_length_m = 5.0
[[track.mat.zones]]
start_m = 0.0
stiffness_n_per_mm3 = {mat}
[irregularity]
kind = "harmonic"
amplitude_mm = {amp_mm}
wavelength_m = {wavelength}
[run]
speed_km_h = {speed}
time_step_s = {dt}
start_position_m = {start}
run_distance_m = 3.0
[evaluation]
window_start_m = 5.0
window_end_m = {we}
start_time_s = 0.0
[output]
observation_points_m = [{obs}]
"#,
            start = 8.0 + 25.0 * vehicles as f64 - 12.5 * (vehicles as f64 - 1.0) + 5.0,
            we = length - 5.0,
            obs = length / 2.0,
        );
        let sc = scenario::parse(&text, "prop", &[]).expect("the generator writes valid TOML");
        // The generator only makes valid scenarios: validation must pass (warnings
        // allowed), so that every case really runs.
        if let Err(e) = run::check(&sc) {
            return Err(TestCaseError::fail(format!("generated scenario rejected: {e}")));
        }
        let r = run_checked(&sc);
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    #[test]
    fn mutated_scenario_files_never_panic(
        line in 0usize..200,
        kind in 0usize..8,
        garbage in "[ -~]{0,12}",
    ) {
        let text = scenario::embedded::get("paper-case3").unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let i = line % lines.len();
        let mut out: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        let l = lines[i];
        let replace_value = |v: &str| -> String {
            match l.split_once('=') {
                Some((k, _)) => format!("{k}= {v}"),
                None => format!("{l}{v}"),
            }
        };
        match kind {
            0 => out[i] = replace_value(&garbage),
            1 => out[i] = replace_value("-1.0"),
            2 => out[i] = replace_value("0"),
            3 => out[i] = replace_value("1e300"),
            4 => out[i] = replace_value("nan"),
            5 => { out.remove(i); }
            6 => out.insert(i, l.to_string()),
            _ => out[i] = replace_value(&format!("\"{garbage}\"")),
        }
        let mutated = out.join("\n");
        // Parse and validate must not panic, whatever the text.
        if let Ok(mut sc) = scenario::parse(&mutated, "mutated", &[]) {
            let _ = scenario::validate(&sc);
            // Whatever validates runs a shortened version of itself.
            sc.run.run_distance_m = sc.run.run_distance_m.min(1.0);
            if run::check(&sc).is_ok() && sc.steps() <= 20_000 && sc.track.length_m <= 400.0 {
                let r = run_checked(&sc);
                prop_assert!(r.is_ok(), "{}", r.unwrap_err());
            }
        }
    }
}

proptest! {
    // Reading is cheap: many cases.
    #![proptest_config(ProptestConfig { cases: 1024, .. ProptestConfig::default() })]

    #[test]
    fn any_text_and_overrides_give_a_scenario_or_diagnostics(
        text in "(\\[{1,2}[a-z_.é]{0,14}\\]{0,2}\n|[a-z_€]{1,14} = (\"[^\"\n]{0,6}\"|[0-9.e+-]{1,6}|nan|true|\\[[0-9, ]{0,6}\\]?|\\{[a-z=0-9 ,]{0,8}\\}?|😀)?\n|\\PC{0,6}\n){0,14}",
        sets in proptest::collection::vec("([a-z_.\\[\\]0-9]{0,20}=[^\n]{0,10})|\\PC{0,12}", 0..4),
    ) {
        parses_or_diagnoses(&text, "any.toml", &sets)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, .. ProptestConfig::default() })]

    /// The same overrides on every embedded scenario (those that leave tables to their
    /// defaults and those that write them out), with keys inside arrays of tables.
    #[test]
    fn any_overrides_on_any_embedded_scenario_give_a_scenario_or_diagnostics(
        which in 0usize..64,
        sets in proptest::collection::vec(
            "((irregularity|track\\.mat|output|run|contact)(\\.[a-z_]{1,12}(\\[[0-9]\\])?){0,2}=[^\n]{0,10})|([a-z_.\\[\\]0-9]{0,20}=[^\n]{0,10})",
            0..4,
        ),
    ) {
        let (name, text) = scenario::embedded::ALL[which % scenario::embedded::ALL.len()];
        parses_or_diagnoses(text, name, &sets)?;
    }
}

/// The text with the overrides gives a scenario (which validates without panic) or
/// diagnostics that start with an error and fit on lines.
fn parses_or_diagnoses(text: &str, origin: &str, sets: &[String]) -> Result<(), TestCaseError> {
    match scenario::parse(text, origin, sets) {
        Ok(sc) => {
            let _ = scenario::validate(&sc);
        }
        Err(e) => {
            let (full, short) = (e.to_string(), e.one_line());
            prop_assert!(full.starts_with("error"), "{full}");
            prop_assert!(!short.is_empty());
        }
    }
    Ok(())
}
