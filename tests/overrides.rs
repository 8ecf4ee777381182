//! Overrides (`--set`, a study case's `set`, Python's `Scenario.set`) act on every
//! scenario alike: a key in a table the file leaves to its defaults behaves as if the
//! defaults were written out, and a key inside an array of tables is set by its index.

use std::process::Command;

use trackdyn::scenario::{self, embedded, IrregularitySection, Severity, SpectrumSection};

fn parse(name: &str, sets: &[&str]) -> Result<scenario::Scenario, scenario::ScenarioError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    scenario::parse(embedded::get(name).unwrap(), name, &sets)
}

fn json(sc: &scenario::Scenario) -> serde_json::Value {
    serde_json::to_value(sc).unwrap()
}

/// On every embedded scenario with a random irregularity, written out or left to the
/// defaults, `irregularity.seed` and the Sato level `irregularity.spectra[1].a` change
/// that value and nothing else.
#[test]
fn irregularity_keys_are_set_on_every_random_scenario() {
    let mut random = 0;
    for (name, _) in embedded::ALL {
        let base = parse(name, &[]).unwrap();
        let IrregularitySection::Random { spectra, .. } = &base.irregularity else {
            // A smooth or harmonic case: the seed is not one of its keys.
            let e = parse(name, &["irregularity.seed=5"])
                .unwrap_err()
                .to_string();
            assert!(e.contains("seed"), "{name}: {e}");
            continue;
        };
        random += 1;
        let sc = parse(name, &["irregularity.seed=5"]).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut expect = json(&base);
        expect["irregularity"]["seed"] = 5.into();
        assert_eq!(json(&sc), expect, "{name}");

        let sato = spectra
            .iter()
            .position(|s| matches!(s, SpectrumSection::Sato { .. }))
            .unwrap_or_else(|| panic!("{name} has no Sato spectrum"));
        let key = format!("irregularity.spectra[{sato}].a=4.15e-8");
        let sc = parse(name, &[&key]).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut expect = json(&base);
        expect["irregularity"]["spectra"][sato]["a"] = 4.15e-8.into();
        assert_eq!(json(&sc), expect, "{name}");

        // The whole array, too.
        let sc = parse(name, &[r#"irregularity.spectra=[{kind="sato", a=1e-7}]"#])
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let IrregularitySection::Random { spectra, .. } = &sc.irregularity else {
            panic!("{name}: not random")
        };
        assert_eq!(spectra.len(), 1, "{name}");
    }
    assert!(random >= 8, "only {random} random scenarios");
}

/// Keys inside arrays of tables and array elements: the mat zone's stiffness, an
/// observation point; an index beyond the array names the key and its length.
#[test]
fn array_elements_are_set_by_index() {
    let sc = parse(
        "paper-case8",
        &["track.mat.zones[2].stiffness_n_per_mm3=0.03"],
    )
    .unwrap();
    assert_eq!(sc.track.mat.zones[2].stiffness_n_per_mm3, 0.03);
    let base = parse("paper-case8", &[]).unwrap();
    assert_eq!(sc.track.mat.zones.len(), base.track.mat.zones.len());
    // paper-case1 leaves [track.mat] to a single zone of its own.
    let sc = parse(
        "paper-case1",
        &["track.mat.zones[0].damping_n_s_per_m3=5e4"],
    )
    .unwrap();
    assert_eq!(sc.track.mat.zones[0].damping_n_s_per_m3, Some(5e4));
    let sc = parse("paper-case3", &["output.observation_points_m[0]=90"]).unwrap();
    assert_eq!(sc.output.observation_points_m, vec![90.0]);

    let e = parse("paper-case1", &["irregularity.spectra[5].a=1e-7"])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("irregularity.spectra") && e.contains("has 2 elements") && e.contains("[5]"),
        "{e}"
    );
    let e = parse("paper-case3", &["output.observation_points_m[3]=1"])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("output.observation_points_m") && e.contains("1 element"),
        "{e}"
    );
    let e = parse("paper-case3", &["run[0].speed_km_h=1"])
        .unwrap_err()
        .to_string();
    assert!(e.contains("`run` is not an array"), "{e}");
}

/// A key of a table left to its defaults elsewhere: the 3D model file and the contact's
/// optional keys.
#[test]
fn defaults_are_written_out_for_every_section() {
    for (name, _) in embedded::ALL {
        let sc = parse(name, &["contact.patch_length_mm=12"]).unwrap();
        assert_eq!(sc.contact.patch_length_mm, Some(12.0), "{name}");
        let base = parse(name, &[]).unwrap();
        assert_eq!(
            sc.contact.wheel_radius_m, base.contact.wheel_radius_m,
            "{name}"
        );
        let sc = parse(name, &["track.rail.area_cm2=70"]).unwrap();
        assert_eq!(sc.track.rail.area_cm2, 70.0, "{name}");
        assert_eq!(
            sc.track.mat.zones.len(),
            base.track.mat.zones.len(),
            "{name}"
        );
    }
    let f =
        trackdyn::scenario::foundation3d::parse("", "x.toml", &["soil.cover_m=5".into()]).unwrap();
    assert_eq!(f.soil.cover_m, 5.0);
    assert_eq!(f.soil.poisson_ratio, 0.35);
}

/// The overrides of the bad-scenario corpus (`.args`) and of the command-line tests,
/// applied to every embedded scenario: each is an error naming its key.
#[test]
fn bad_overrides_fail_on_every_scenario() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_scenarios");
    let mut sets: Vec<(String, String)> = Vec::new();
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "args") {
            let text = std::fs::read_to_string(&p).unwrap();
            let args: Vec<&str> = text.lines().collect();
            for w in args.windows(2).filter(|w| w[0] == "--set") {
                let key = w[1].split_once('=').unwrap().0.to_string();
                sets.push((w[1].to_string(), key));
            }
        }
    }
    assert!(!sets.is_empty());
    for (s, k) in [
        ("run.speed_km_h=-300", "run.speed_km_h"),
        ("run.sped_km_h=300", "sped_km_h"),
        ("track.element_size_m=0.2", "track.element_size_m"),
        ("vehicle.car_body_mass_kg=0", "vehicle.car_body_mass_kg"),
        ("run.run_distance_m=500", "run.run_distance_m"),
        ("evaluation.window_end_m=900", "evaluation.window_end_m"),
        (
            "track.mat.damping_n_s_per_m3=-1",
            "track.mat.damping_n_s_per_m3",
        ),
        ("track.length_m=\"long\"", "track.length_m"),
        (
            "irregularity.spectra[0].min_wavelength_m=-1",
            "irregularity.spectra[0].min_wavelength_m",
        ),
        (
            "track.mat.zones[0].stiffness_n_per_mm3=0",
            "track.mat.zones[0].stiffness_n_per_mm3",
        ),
    ] {
        sets.push((s.to_string(), k.to_string()));
    }
    for (name, _) in embedded::ALL {
        let base = parse(name, &[]).unwrap();
        for (s, key) in &sets {
            if key.starts_with("irregularity.spectra")
                && !matches!(base.irregularity, IrregularitySection::Random { .. })
            {
                continue;
            }
            let text = match parse(name, &[s]) {
                Err(e) => e.to_string(),
                Ok(sc) => scenario::validate(&sc)
                    .into_iter()
                    .filter(|f| f.severity == Severity::Error)
                    .map(|f| f.to_string())
                    .collect::<Vec<_>>()
                    .join("\n"),
            };
            assert!(text.contains(key.as_str()), "{name} --set {s}: {text:?}");
        }
    }
}

/// The two commands of the issue through the binary.
#[test]
fn the_commands_of_the_report_run() {
    for set in ["irregularity.seed=5", "irregularity.spectra[1].a=4.15e-8"] {
        let o = Command::new(env!("CARGO_BIN_EXE_trackdyn"))
            .args(["run", "paper-case1", "--check", "--set", set])
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(0),
            "{set}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}
