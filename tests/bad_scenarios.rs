//! Every file in tests/bad_scenarios/ is a scenario with one mistake, beside a
//! `.expected` file holding a fragment of the error it must produce (usually the
//! dotted key, or `file:line:column` for parse errors) and, where the mistake is in an
//! override, an `.args` file with the extra arguments, one a line. Each goes through
//! the real binary: exit code 2, the fragment on stderr, no panic, and no output
//! directory. The other tests put a wrong type in every key of every table.

use std::path::PathBuf;
use std::process::Command;

#[test]
fn every_bad_scenario_is_rejected_with_its_message() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/bad_scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 30, "only {} bad scenarios", files.len());
    let mut failures = Vec::new();
    for f in &files {
        let expected = std::fs::read_to_string(f.with_extension("expected"))
            .unwrap_or_else(|_| panic!("{} has no .expected file", f.display()));
        let expected = expected.trim();
        let out = std::env::temp_dir().join(format!(
            "trackdyn-bad-{}-{}",
            std::process::id(),
            f.file_stem().unwrap().to_string_lossy()
        ));
        let _ = std::fs::remove_dir_all(&out);
        let extra: Vec<String> = std::fs::read_to_string(f.with_extension("args"))
            .map(|t| t.lines().map(str::to_string).collect())
            .unwrap_or_default();
        let o = Command::new(env!("CARGO_BIN_EXE_trackdyn"))
            .arg("run")
            .arg(f)
            .args(&extra)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        let name = f.file_name().unwrap().to_string_lossy();
        if o.status.code() != Some(2) {
            failures.push(format!("{name}: exit {:?}, stderr: {err}", o.status.code()));
        } else if !err.contains(expected) {
            failures.push(format!("{name}: stderr lacks {expected:?}: {err}"));
        } else if err.contains("panicked") || err.contains("RUST_BACKTRACE") {
            failures.push(format!("{name}: panic: {err}"));
        } else if out.exists() {
            failures.push(format!("{name}: left an output directory"));
        } else if !err.starts_with("error") {
            failures.push(format!(
                "{name}: stderr does not start with an error: {err}"
            ));
        } else if let Some(l) = err.lines().find(|l| !is_diagnostic_line(l)) {
            failures.push(format!(
                "{name}: the line {l:?} is neither an error, a warning nor a part of one: {err}"
            ));
        }
        let _ = std::fs::remove_dir_all(&out);
    }
    assert!(
        failures.is_empty(),
        "{} of {} failed:\n{}",
        failures.len(),
        files.len(),
        failures.join("\n")
    );
}

/// A line of an error or warning as rustc prints them: the title, a blank line between
/// two, or a line of the snippet (` --> file:3:1`, `  |`, `3 | key = 1`, `  = note`).
fn is_diagnostic_line(l: &str) -> bool {
    l.starts_with("error")
        || l.starts_with("warning")
        || l.is_empty()
        || l.starts_with(' ')
        || l.split_once(" |")
            .is_some_and(|(n, _)| n.trim().parse::<usize>().is_ok())
}

/// Every leaf key of `v` with its dotted path (the first element of an array of
/// tables stands for all).
fn leaves(v: &toml::Value, path: String, out: &mut Vec<(String, toml::Value)>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                leaves(x, p, out);
            }
        }
        toml::Value::Array(a) if a.iter().all(|x| x.is_table()) && !a.is_empty() => {
            for (i, x) in a.iter().enumerate() {
                leaves(x, format!("{path}[{i}]"), out);
            }
        }
        x => out.push((path, x.clone())),
    }
}

fn set_leaf(v: &mut toml::Value, path: &str, new: toml::Value) {
    let mut cur = v;
    for part in path.split('.') {
        let (name, index) = match part.split_once('[') {
            Some((n, i)) => (n, Some(i.trim_end_matches(']').parse::<usize>().unwrap())),
            None => (part, None),
        };
        cur = cur.as_table_mut().unwrap().get_mut(name).unwrap();
        if let Some(i) = index {
            cur = cur.as_array_mut().unwrap().get_mut(i).unwrap();
        }
    }
    *cur = new;
}

/// A value of another type than `v`: a string for numbers, booleans and arrays, a
/// number for strings.
fn wrong_type(v: &toml::Value) -> toml::Value {
    match v {
        toml::Value::String(_) => toml::Value::Integer(7),
        _ => toml::Value::String("seven".into()),
    }
}

/// The scenarios whose keys together are every key of every table: the default (a
/// random irregularity of two spectra, German and Sato), a table spectrum and both
/// other kinds of irregularity, with every optional key written out.
fn documents() -> Vec<toml::Value> {
    let mut base = toml::Value::try_from(trackdyn::scenario::Scenario::default()).unwrap();
    set_leaf(
        &mut base,
        "contact",
        toml::toml! { constant_m_per_n2_3 = 4.5e-8 wheel_radius_m = 0.43 tread = "conical" }.into(),
    );
    set_leaf(
        &mut base,
        "track.mat.zones",
        toml::Value::Array(vec![toml::toml! {
            start_m = 0.0 end_m = 200.0 stiffness_n_per_mm3 = 0.04 damping_n_s_per_m3 = 3.5e4
        }
        .into()]),
    );
    set_leaf(
        &mut base,
        "assessment",
        toml::toml! { bands = true lowest_band_hz = 1.0 highest_band_hz = 6300.0 running_rms_window_s = 1.0 }.into(),
    );
    let kinds = [
        toml::toml! { kind = "random" seed = 1 method = "ifft" sample_spacing_m = 0.00125 taper_m = 5.0
        [[spectra]] kind = "german-high" min_wavelength_m = 1.0 max_wavelength_m = 80.0
        [[spectra]] kind = "table" file = "s.csv" min_wavelength_m = 0.01 max_wavelength_m = 1.0 },
        toml::toml! { kind = "harmonic" amplitude_mm = 0.2 wavelength_m = 0.63 },
        toml::toml! { kind = "profile" file = "p.csv" },
    ];
    let mut docs = vec![base.clone()];
    for k in kinds {
        let mut d = base.clone();
        set_leaf(&mut d, "irregularity", k.into());
        docs.push(d);
    }
    docs
}

#[test]
fn a_wrong_type_in_every_key_is_named_with_its_place() {
    let mut failures = Vec::new();
    let mut checked = std::collections::BTreeSet::new();
    for doc in documents() {
        let text = toml::to_string(&doc).unwrap();
        trackdyn::scenario::parse(&text, "s.toml", &[])
            .unwrap_or_else(|e| panic!("the document itself is valid: {e}\n{text}"));
        let mut keys = Vec::new();
        leaves(&doc, String::new(), &mut keys);
        for (key, value) in keys {
            let mut bad = doc.clone();
            set_leaf(&mut bad, &key, wrong_type(&value));
            let text = toml::to_string(&bad).unwrap();
            let Err(e) = trackdyn::scenario::parse(&text, "s.toml", &[]) else {
                failures.push(format!("{key}: a wrong type was accepted"));
                continue;
            };
            let line = e.one_line();
            // The key's dotted path, and the place of its value in the file: the
            // line it points at holds the key.
            let last = key.rsplit('.').next().unwrap();
            let at_line = line
                .strip_prefix("s.toml:")
                .and_then(|r| r.split(':').next())
                .and_then(|n| n.parse::<usize>().ok())
                .and_then(|n| text.lines().nth(n - 1));
            if !line.contains(&format!("{key}:")) {
                failures.push(format!("{key}: not named in {line:?}"));
            } else if !at_line.is_some_and(|l| l.starts_with(&format!("{last} = "))) {
                failures.push(format!("{key}: points at {at_line:?}: {line:?}"));
            } else if line.lines().count() != 1 {
                failures.push(format!("{key}: more than the one problem: {line:?}"));
            }
            checked.insert(key);
        }
    }
    assert!(checked.len() >= 70, "only {} keys", checked.len());
    for k in [
        "irregularity.seed",
        "irregularity.sample_spacing_m",
        "irregularity.taper_m",
        "irregularity.method",
        "irregularity.amplitude_mm",
        "irregularity.file",
        "irregularity.spectra[0].min_wavelength_m",
        "irregularity.spectra[1].max_wavelength_m",
        "irregularity.spectra[1].a",
        "irregularity.spectra[1].file",
        "contact.constant_m_per_n2_3",
        "track.mat.zones[0].end_m",
        "assessment.bands",
        "assessment.highest_band_hz",
        "assessment.running_rms_window_s",
    ] {
        assert!(checked.contains(k), "{k} not checked");
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_problem_of_a_file_is_reported_at_once() {
    let text = "[run]\nspeed_km_h = \"fast\"\ntime_step_s = 1e-5\nsped_km_h = 3\n\n[irregularity]\nkind = \"random\"\nseed = -1\n\n[[track.mat.zones]]\nstart_m = \"zero\"\nstiffness_n_per_mm3 = 0.04\n";
    let e = trackdyn::scenario::parse(text, "s.toml", &[]).unwrap_err();
    let lines: Vec<String> = e.one_line().lines().map(String::from).collect();
    let places: Vec<&str> = lines
        .iter()
        .map(|l| l.split(": ").next().unwrap())
        .collect();
    assert_eq!(
        places,
        ["s.toml:2:14", "s.toml:4:1", "s.toml:8:8", "s.toml:11:11"],
        "{lines:#?}"
    );
    assert!(
        lines[1].contains("did you mean `speed_km_h`?"),
        "{}",
        lines[1]
    );
}

#[test]
fn an_override_error_names_the_override() {
    let sets = [
        "run.speed_km_h=fast".to_string(),
        "irregularity.seed=x".to_string(),
    ];
    let e = trackdyn::scenario::parse("", "s.toml", &sets).unwrap_err();
    let lines = e.one_line();
    assert!(
        lines.contains("--set run.speed_km_h=fast: expected a number, found the string \"fast\""),
        "{lines}"
    );
    assert!(
        lines.contains("--set irregularity.seed=x: expected a whole number"),
        "{lines}"
    );
    assert!(!lines.contains("s.toml:"), "{lines}");
}
