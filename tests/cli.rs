//! The command line: bad input gets one line per problem naming the key, exit code 2,
//! no panic and no result files; --help works; scenarios lists the embedded cases.

use std::process::Command;

fn trackdyn() -> Command {
    Command::new(env!("CARGO_BIN_EXE_trackdyn"))
}

fn tmpdir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("trackdyn-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn bad_input_exits_2_naming_the_key() {
    let cases: &[(&[&str], &str)] = &[
        (&["--set", "run.speed_km_h=-300"], "run.speed_km_h"),
        (&["--set", "run.sped_km_h=300"], "sped_km_h"),
        (
            &["--set", "track.element_size_m=0.2"],
            "track.element_size_m",
        ),
        (
            &["--set", "vehicle.car_body_mass_kg=0"],
            "vehicle.car_body_mass_kg",
        ),
        (&["--set", "run.run_distance_m=500"], "run.run_distance_m"),
        (
            &["--set", "evaluation.window_end_m=900"],
            "evaluation.window_end_m",
        ),
        (
            &["--set", "track.mat.damping_n_s_per_m3=-1"],
            "track.mat.damping_n_s_per_m3",
        ),
        (&["--set", "run.speed_km_h=3000"], "run.time_step_s"),
        (&["--set", "track.length_m=\"long\""], "track.length_m"),
    ];
    for (i, (args, key)) in cases.iter().enumerate() {
        let out = tmpdir(&format!("bad{i}"));
        let o = trackdyn()
            .arg("run")
            .args(*args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(key),
            "{args:?}: message does not name {key}: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        assert!(
            !out.join("summary.json").exists(),
            "{args:?} wrote a summary"
        );
    }
}

#[test]
fn all_problems_reported_at_once() {
    let out = tmpdir("many");
    let o = trackdyn()
        .args([
            "run",
            "--set",
            "run.speed_km_h=-1",
            "--set",
            "vehicle.bogie_mass_kg=-5",
            "--set",
            "track.fastener.damping_kn_s_per_m=-2",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2));
    for k in [
        "run.speed_km_h",
        "vehicle.bogie_mass_kg",
        "track.fastener.damping_kn_s_per_m",
    ] {
        assert!(err.contains(k), "{k} missing from: {err}");
    }
}

#[test]
fn help_scenarios_and_init() {
    let o = trackdyn().arg("--help").output().unwrap();
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("trackdyn run"));
    let o = trackdyn().arg("scenarios").output().unwrap();
    let s = String::from_utf8_lossy(&o.stdout);
    for n in 1..=9 {
        assert!(s.contains(&format!("paper-case{n}")), "{s}");
    }
    let d = tmpdir("init");
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join("s.toml");
    assert!(trackdyn().arg("init").arg(&p).status().unwrap().success());
    let o = trackdyn()
        .arg("run")
        .arg(&p)
        .arg("--check")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // init refuses to overwrite
    assert_eq!(
        trackdyn().arg("init").arg(&p).status().unwrap().code(),
        Some(2)
    );
}

/// `trackdyn schema`: the JSON Schema of each kind of file on standard output or in a
/// file (never over an existing one without --force), the templates `init` writes, and
/// a clear error for a study's template, which has no defaults.
#[test]
fn schema_command_writes_each_kind() {
    for kind in ["scenario", "study", "foundation"] {
        let o = trackdyn().args(["schema", kind]).output().unwrap();
        assert!(
            o.status.success(),
            "{kind}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(
            v["$schema"], "https://json-schema.org/draft/2020-12/schema",
            "{kind}"
        );
        assert!(
            v["description"].as_str().is_some_and(|d| !d.is_empty()),
            "{kind}"
        );
    }
    let d = tmpdir("schema");
    std::fs::create_dir_all(&d).unwrap();
    let f = d.join("s.json");
    let o = trackdyn()
        .args(["schema", "scenario", "--out"])
        .arg(&f)
        .output()
        .unwrap();
    assert!(o.status.success() && f.exists());
    let o = trackdyn()
        .args(["schema", "scenario", "--out"])
        .arg(&f)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "overwrote {}", f.display());
    // The template is what init writes.
    let o = trackdyn()
        .args(["schema", "scenario", "--format", "template"])
        .output()
        .unwrap();
    let init = d.join("init.toml");
    assert!(trackdyn()
        .arg("init")
        .arg(&init)
        .status()
        .unwrap()
        .success());
    assert_eq!(
        String::from_utf8_lossy(&o.stdout),
        std::fs::read_to_string(&init).unwrap()
    );
    let o = trackdyn()
        .args(["schema", "study", "--format", "template"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).starts_with("error: --format"));
    let o = trackdyn().args(["schema", "nothing"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn existing_results_are_not_overwritten() {
    let d = tmpdir("exists");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("summary.json"), "{}").unwrap();
    let o = trackdyn()
        .args(["run", "--set", "irregularity.kind=\"none\"", "--out"])
        .arg(&d)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    assert_eq!(
        std::fs::read_to_string(d.join("summary.json")).unwrap(),
        "{}"
    );
}

#[test]
fn irregularity_command_writes_profile_psd_and_plots() {
    let d = tmpdir("irr");
    let out = trackdyn()
        .args(["irregularity", "--length", "50", "--seed", "3", "--out"])
        .arg(&d)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("german-low")
            && stdout.contains("sato")
            && stdout.contains("target sd (mm)")
    );
    for f in [
        "profile.csv",
        "bands.csv",
        "psd.csv",
        "third_octaves.csv",
        "summary.json",
        "psd.png",
        "psd.svg",
        "profile.png",
        "profile.svg",
    ] {
        let p = d.join(f);
        assert!(
            p.metadata().map(|m| m.len() > 100).unwrap_or(false),
            "{f} missing or empty"
        );
    }
    // PNG signature.
    let png = std::fs::read(d.join("psd.png")).unwrap();
    assert_eq!(&png[..4], b"\x89PNG");
    // The profile is a valid scenario profile file: a run on it reads it.
    let txt = std::fs::read_to_string(d.join("profile.csv")).unwrap();
    assert!(txt.starts_with("x_m,z_m\n"));
    assert_eq!(txt.lines().count(), 1 + 40001);
    // Not overwritten without --force.
    let again = trackdyn()
        .args(["irregularity", "--length", "50", "--out"])
        .arg(&d)
        .output()
        .unwrap();
    assert_eq!(again.status.code(), Some(2));
    // Bad options: exit 2, one line naming the option, no panic.
    for (args, key) in [
        (&["--dx", "0.01"][..], "--dx"),
        (&["--length=-5"][..], "--length"),
        (&["--spectrum", "german-lo"][..], "--spectrum"),
        (&["--spectrum", "sato:1-0.01"][..], "--spectrum"),
        (&["--sato-a", "0"][..], "--sato-a"),
    ] {
        let e = tmpdir("irr-bad");
        let o = trackdyn()
            .arg("irregularity")
            .args(args)
            .arg("--out")
            .arg(&e)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(key), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!e.join("summary.json").exists());
    }
    std::fs::remove_dir_all(&d).ok();
}

/// `trackdyn receptance`: bad options are one-line errors naming the option, exit 2,
/// nothing written; a small valid call writes its CSV, JSON and plot and finds the
/// slab-on-mat resonance near its hand estimate.
#[test]
fn receptance_command_checks_its_options_and_writes_its_files() {
    let out = tmpdir("receptance");
    for (args, want) in [
        (vec!["--at", "250"], "--at = 250: off the track"),
        (vec!["--at=-1"], "--at = -1: off the track"),
        (vec!["--band", "100:10"], "--band = 100:10"),
        (vec!["--band", "0:100"], "--band = 0:100"),
        (vec!["--band=-5:100"], "--band = -5:100"),
        (vec!["--band", "fast"], "--band = fast"),
        (vec!["--per-decade", "2"], "--per-decade = 2"),
    ] {
        let o = trackdyn()
            .arg("receptance")
            .args(&args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    let o = trackdyn()
        .args([
            "receptance",
            "--band",
            "20:100",
            "--per-decade",
            "100",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "receptance.csv",
        "receptance.json",
        "receptance.png",
        "receptance.svg",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("receptance.json")).unwrap())
            .unwrap();
    let est = v["estimates"]["slab_on_mat_hz"].as_f64().unwrap();
    let slab = v["resonances"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["response"] == "slab" && r["nearest_estimate"] == "slab on mat")
        .expect("the slab-on-mat resonance");
    let f = slab["frequency_hz"].as_f64().unwrap();
    // The two-mass estimate leaves out the rail's and slab's bending: 5 % apart at most.
    assert!((f / est - 1.0).abs() < 0.05, "{f} Hz against {est} Hz");
    std::fs::remove_dir_all(&out).ok();
}

/// Output into a pipe that is closed (`trackdyn receptance | head -0`) ends the program
/// quietly, without a panic.
#[test]
fn a_closed_pipe_is_no_panic() {
    use std::process::Stdio;
    let out = tmpdir("pipe");
    let mut child = trackdyn()
        .args([
            "receptance",
            "--band",
            "10:100",
            "--per-decade",
            "20",
            "--out",
        ])
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close the reading end before the program prints anything.
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked"), "{err}");
    std::fs::remove_dir_all(&out).ok();
}
