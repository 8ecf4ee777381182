//! `trackdyn fit` and `trackdyn design` through the real binary, on the reduced case 3
//! of tests/bad_fits/_short.toml (60 m, dt = 5e-5 s, 0.13 s a run):
//! - a fit recovers the parameters that produced its targets (synthetic targets made by
//!   the program at known values), within the standard errors it reports;
//! - a fit interrupted by Ctrl-C exits 130, and resumed gives the uninterrupted fit's
//!   numbers bit for bit, without rerunning the runs it had completed;
//! - `design` on a monotone case finds a value that meets the limit while the value one
//!   tolerance further (softer) does not;
//! - every bad fit and design file of tests/bad_fits/ is refused with exit 2, its
//!   message, and nothing written; their problems point at their values in the file,
//!   a misspelt parameter key gets the nearest key of the scenario;
//! - `--set` overrides a key of the fit or design file, `--init` refuses an existing
//!   file unless `--force` is given.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_trackdyn");

fn short() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/bad_fits/_short.toml")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("trackdyn-fit-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// Run the short case with overrides into `out` (replacing what is there).
fn run_short(out: &Path, sets: &[String]) {
    let mut c = Command::new(BIN);
    c.arg("run").arg(short());
    for s in sets {
        c.args(["--set", s]);
    }
    let o = c.arg("--out").arg(out).arg("--force").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The seed means of some maxima of the short case at a mat stiffness and Sato level.
fn truth(dir: &Path, k: f64, a: f64, keys: &[&str]) -> Vec<f64> {
    let mut sums = vec![0.0; keys.len()];
    for seed in [7, 8] {
        let out = dir.join(format!("truth-{seed}"));
        run_short(
            &out,
            &[
                format!("track.mat.zones[0].stiffness_n_per_mm3={k:?}"),
                format!("irregularity.spectra[1].a={a:?}"),
                format!("irregularity.seed={seed}"),
            ],
        );
        let m = json(&out.join("summary.json"));
        for (s, k) in sums.iter_mut().zip(keys) {
            *s += m["maxima"][k].as_f64().unwrap();
        }
    }
    sums.iter().map(|s| s / 2.0).collect()
}

const KEYS: [&str; 3] = [
    "rail_displacement_mm",
    "rail_acceleration_m_s2",
    "tunnel_vibration_level_db",
];

/// A two-parameter fit of the short case to `targets` (the values of KEYS).
fn fit_file(dir: &Path, targets: &[f64], budget: usize) -> PathBuf {
    let mut s = format!(
        r#"name = "synthetic"
seeds = 2

[[cases]]
name = "short"
scenario = "{}"

[[parameters]]
name = "mat_stiffness"
key = "track.mat.zones[0].stiffness_n_per_mm3"
min = 0.01
max = 0.2
start = 0.02
scale = "log"

[[parameters]]
name = "sato_a"
key = "irregularity.spectra[1].a"
min = 1e-7
max = 1e-6
start = 6e-7
scale = "log"
"#,
        short().display()
    );
    for (k, v) in KEYS.iter().zip(targets) {
        let unc = if k.ends_with("_db") {
            "uncertainty_db = 1.0"
        } else {
            "relative_uncertainty = 0.05"
        };
        s += &format!("\n[[targets]]\ncase = \"short\"\nkey = \"{k}\"\nmeasured = {v:?}\n{unc}\n");
    }
    s += &format!("\n[optimiser]\nmax_evaluations = {budget}\nobjective_tolerance = 1e-4\n");
    let p = dir.join("fit.toml");
    std::fs::write(&p, s).unwrap();
    p
}

fn fit(file: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(BIN)
        .arg("fit")
        .arg(file)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn fit_recovers_the_parameters_of_synthetic_targets_within_their_standard_errors() {
    let dir = tmp("recover");
    let (k, a) = (0.05, 3e-7);
    let targets = truth(&dir, k, a, &KEYS);
    let file = fit_file(&dir, &targets, 60);
    let out = dir.join("out");
    let o = fit(&file, &out, &["--no-plots"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = json(&out.join("fit.json"));
    assert_eq!(v["status"], "complete");
    let start = v["objective"]["start"].as_f64().unwrap();
    let best = v["objective"]["optimum"].as_f64().unwrap();
    // At the truth the objective is exactly 0 (the same seeds and step); from a start
    // 2.5 and 2 times off, the search must come down by orders of magnitude.
    assert!(best < 1e-2 * start && best < 0.05, "{start} -> {best}");
    assert!(v["undetermined"].as_array().unwrap().is_empty());
    for (i, truth) in [k, a].iter().enumerate() {
        let p = &v["parameters"][i];
        let got = p["optimum"].as_f64().unwrap();
        let se = p["standard_error"].as_f64().unwrap();
        assert_eq!(p["standard_error_of"], "ln(value)");
        // The standard error (of ln) follows from 5 % and 1 dB uncertainties: it is a
        // few per cent to tens of per cent; the fit must land within it of the truth.
        assert!(se > 0.0 && se < 1.0, "{}: se {se}", p["name"]);
        assert!(
            (got / truth).ln().abs() < se,
            "{}: {got} against {truth}, se of ln {se}",
            p["name"]
        );
        assert!(p["at_bound"].is_null());
    }
    // The fitted scenario and the study file that runs it.
    let sc = std::fs::read_to_string(out.join("scenarios/short.toml")).unwrap();
    assert!(sc.contains("stiffness_n_per_mm3"));
    let o = Command::new(BIN)
        .arg("run")
        .arg(out.join("scenarios/short.toml"))
        .arg("--check")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("fitted-study.toml").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// What of fit.json must not depend on being interrupted (the run times do).
fn numbers(v: &serde_json::Value) -> serde_json::Value {
    let history: Vec<serde_json::Value> = v["history"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| serde_json::json!([h["evaluation"], h["values"], h["objective"]]))
        .collect();
    serde_json::json!({
        "parameters": v["parameters"],
        "objective": v["objective"],
        "targets": v["targets"],
        "covariance": v["covariance"],
        "jacobian": v["jacobian"],
        "history": history,
    })
}

#[test]
fn an_interrupted_fit_resumed_equals_an_uninterrupted_one_bit_for_bit() {
    let dir = tmp("resume");
    let file = fit_file(&dir, &[2.6, 2000.0, 112.0], 24);
    let whole = dir.join("whole");
    let o = fit(&file, &whole, &["--no-plots", "--jobs", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let cut = dir.join("cut");
    let child = Command::new(BIN)
        .arg("fit")
        .arg(&file)
        .arg("--out")
        .arg(&cut)
        .args(["--no-plots", "--jobs", "2"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let marker = cut.join("evaluations/0008/evaluation.json");
    while !marker.exists() && t0.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(5));
    }
    Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("--resume"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let v = json(&cut.join("fit.json"));
    assert_eq!(v["status"], "incomplete", "{v}");
    assert!(
        v.get("parameters").is_none(),
        "an interrupted fit reports no optimum"
    );
    assert!(!cut.join("fit.md").exists());

    // Without --resume (or --force) the directory is not overwritten.
    let o = fit(&file, &cut, &["--no-plots"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--resume"));

    let o = fit(&file, &cut, &["--no-plots", "--resume", "--jobs", "1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (json(&whole.join("fit.json")), json(&cut.join("fit.json")));
    assert_eq!(numbers(&a), numbers(&b));
    // The evaluations made before the interruption were read back, not rerun.
    let reused = b["evaluations"]["runs_reused"].as_u64().unwrap();
    assert!(reused >= 14, "only {reused} runs reused");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn design_meets_the_limit_and_one_tolerance_softer_does_not() {
    let dir = tmp("design");
    let tol = 0.02;
    let limit = 2.5;
    let file = dir.join("design.toml");
    std::fs::write(
        &file,
        format!(
            r#"name = "short-mat"
scenario = "{}"
seeds = 2
key = "track.mat.zones[0].stiffness_n_per_mm3"
min = 0.01
max = 1.0
scale = "log"
quantity = "rail_displacement_mm"
statistic = "mean"
limit = {limit:?}
tolerance = {tol:?}
"#,
            short().display()
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let o = Command::new(BIN)
        .arg("design")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = json(&out.join("design.json"));
    let value = v["value"].as_f64().unwrap();
    let failing = v["failing_value"].as_f64().unwrap();
    assert!(failing < value, "the softer end fails: {failing} {value}");
    assert!(value / failing - 1.0 <= tol * (1.0 + 1e-9));
    assert!(out.join("design.png").exists() && out.join("design.csv").exists());
    // Independently of the search: run the value and the value one tolerance softer.
    let mean = |k: f64| -> f64 {
        let mut s = 0.0;
        for seed in [7, 8] {
            let r = dir.join(format!("check-{seed}"));
            run_short(
                &r,
                &[
                    format!("track.mat.zones[0].stiffness_n_per_mm3={k:?}"),
                    format!("irregularity.seed={seed}"),
                ],
            );
            s += json(&r.join("summary.json"))["maxima"]["rail_displacement_mm"]
                .as_f64()
                .unwrap();
        }
        s / 2.0
    };
    let at = mean(value);
    let softer = mean(value / (1.0 + tol));
    assert!(at <= limit, "{value}: {at} > {limit}");
    assert!(
        softer > limit,
        "{}: {softer} <= {limit}",
        value / (1.0 + tol)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_bad_fit_and_design_file_is_refused_with_its_message_and_writes_nothing() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/bad_fits");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension().is_some_and(|x| x == "toml")
                && !p.file_name().unwrap().to_string_lossy().starts_with('_')
        })
        .collect();
    files.sort();
    assert!(files.len() >= 15, "only {} bad files", files.len());
    let mut failures = Vec::new();
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        let expected = std::fs::read_to_string(f.with_extension("expected"))
            .unwrap_or_else(|_| panic!("{name} has no .expected file"));
        let command = if name.contains("design") {
            "design"
        } else {
            "fit"
        };
        let out =
            std::env::temp_dir().join(format!("trackdyn-badfit-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let o = Command::new(BIN)
            .arg(command)
            .arg(f)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        // The progress lines of the runs a design makes before it knows.
        let err: String = err
            .lines()
            .filter(|l| !l.starts_with("[evaluation"))
            .collect::<Vec<_>>()
            .join("\n");
        if o.status.code() != Some(2) {
            failures.push(format!("{name}: exit {:?}: {err}", o.status.code()));
        } else if !err.contains(expected.trim()) {
            failures.push(format!("{name}: stderr lacks {:?}: {err}", expected.trim()));
        } else if err.contains("panicked") {
            failures.push(format!("{name}: panic: {err}"));
        } else if out.exists() {
            failures.push(format!("{name}: left {}", out.display()));
        } else if !err.starts_with("error") {
            failures.push(format!(
                "{name}: stderr does not start with an error: {err}"
            ));
        }
        let _ = std::fs::remove_dir_all(&out);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The mean over seeds 7 and 8 of the tunnel's band levels at x = 30 m, band by band,
/// for the bands from 10 to 250 Hz (where the mat's damping shows), at a mat damping.
fn truth_bands(dir: &Path, damping: f64) -> Vec<(String, f64)> {
    let mut sum: Vec<(String, f64)> = Vec::new();
    for seed in [7, 8] {
        let out = dir.join(format!("bands-{seed}"));
        run_short(
            &out,
            &[
                format!("track.mat.damping_n_s_per_m3={damping:?}"),
                format!("irregularity.seed={seed}"),
            ],
        );
        let text = std::fs::read_to_string(out.join("spectra.csv")).unwrap();
        let rows: Vec<(String, f64)> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').collect::<Vec<_>>())
            .filter(|c| c[1] == "tunnel")
            .filter(|c| (10.0..=250.0).contains(&c[2].parse::<f64>().unwrap()))
            .map(|c| (c[2].to_string(), c[4].parse::<f64>().unwrap()))
            .collect();
        if sum.is_empty() {
            sum = rows;
        } else {
            for (s, r) in sum.iter_mut().zip(rows) {
                assert_eq!(s.0, r.0);
                s.1 += r.1;
            }
        }
    }
    sum.into_iter().map(|(c, l)| (c, l / 2.0)).collect()
}

#[test]
fn a_fit_to_measured_band_levels_recovers_the_mat_damping() {
    let dir = tmp("bands");
    let truth = 1.2e4;
    let bands = truth_bands(&dir, truth);
    assert!(bands.len() >= 10, "{bands:?}");
    let mut csv = String::from(
        "# the tunnel at 30 m, made by the program at 1.2e4 N s/m^3\ncentre_hz,level_db\n",
    );
    for (c, l) in &bands {
        csv += &format!("{c},{l:?}\n");
    }
    std::fs::write(dir.join("measured.csv"), csv).unwrap();
    let file = dir.join("fit.toml");
    std::fs::write(
        &file,
        format!(
            r#"name = "bands"
seeds = 2

[[cases]]
name = "short"
scenario = "{}"

[[parameters]]
name = "mat_damping"
key = "track.mat.damping_n_s_per_m3"
min = 3e3
max = 2e5
start = 3.5e4
scale = "log"

[[band_targets]]
case = "short"
file = "measured.csv"
x_m = 30.0
beam = "tunnel"
uncertainty_db = 1.0

[optimiser]
max_evaluations = 30
objective_tolerance = 1e-4
"#,
            short().display()
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let o = fit(&file, &out, &["--no-plots"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = json(&out.join("fit.json"));
    assert_eq!(v["targets"].as_array().unwrap().len(), bands.len());
    let p = &v["parameters"][0];
    let got = p["optimum"].as_f64().unwrap();
    let se = p["standard_error"].as_f64().unwrap();
    // The model's band levels are read back from spectra.csv as the measured ones were
    // made, so the objective is 0 at the truth; the fit must land within its standard
    // error of it (about 1 dB over a dozen bands pins the damping to some per cent).
    assert!(se > 0.0 && se < 1.0, "se {se}");
    assert!(
        (got / truth).ln().abs() < se,
        "{got} against {truth}, se {se}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_parameter_of_one_case_is_set_in_that_case_only() {
    let dir = tmp("per-case");
    let file = dir.join("fit.toml");
    std::fs::write(
        &file,
        format!(
            r#"name = "per-case"
seeds = 1

[[cases]]
name = "soft"
scenario = "{s}"
set = ["track.mat.zones[0].stiffness_n_per_mm3=0.02"]

[[cases]]
name = "stiff"
scenario = "{s}"
set = ["track.mat.zones[0].stiffness_n_per_mm3=0.1"]

[[parameters]]
name = "soft_damping"
key = "track.mat.damping_n_s_per_m3"
min = 5e3
max = 2e5
start = 2e4
scale = "log"
cases = ["soft"]

[[parameters]]
name = "stiff_damping"
key = "track.mat.damping_n_s_per_m3"
min = 5e3
max = 2e5
start = 5e4
scale = "log"
cases = ["stiff"]

[[targets]]
case = "soft"
key = "tunnel_vibration_level_db"
measured = 105.0
uncertainty_db = 1.0

[[targets]]
case = "stiff"
key = "tunnel_vibration_level_db"
measured = 110.0
uncertainty_db = 1.0

[optimiser]
max_evaluations = 3
"#,
            s = short().display()
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let o = fit(&file, &out, &["--no-plots"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let e = json(&out.join("evaluations/0001/evaluation.json"));
    let sets = |c: &str| -> Vec<String> {
        e["sets"][c]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_str().unwrap().to_string())
            .collect()
    };
    // The start of each, in its own case; the other case's value nowhere else.
    assert!(sets("soft").contains(&"track.mat.damping_n_s_per_m3=20000.0".to_string()));
    assert!(!sets("soft").iter().any(|s| s.ends_with("=50000.0")));
    assert!(sets("stiff").contains(&"track.mat.damping_n_s_per_m3=50000.0".to_string()));
    assert!(!sets("stiff").iter().any(|s| s.ends_with("=20000.0")));
    let v = json(&out.join("fit.json"));
    assert_eq!(v["stopped_by"], "the budget of evaluations is spent");
    assert_eq!(v["history"].as_array().unwrap().len(), 3);
    // The fitted scenarios carry each case's own value.
    let soft = std::fs::read_to_string(out.join("scenarios/soft.toml")).unwrap();
    let stiff = std::fs::read_to_string(out.join("scenarios/stiff.toml")).unwrap();
    assert!(soft.contains("# track.mat.damping_n_s_per_m3="));
    assert_ne!(soft, stiff);
    let _ = std::fs::remove_dir_all(&dir);
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A misspelt parameter key is found in the case's scenario (the key exists nowhere):
/// the message points at the key's value in the fit file and names the nearest
/// real-valued key of the scenario.
#[test]
fn a_misspelt_parameter_key_is_located_and_gets_the_nearest_key() {
    let dir = tmp("misspelt");
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/bad_fits/fit-02-key-not-in-scenario.toml");
    let o = fit(&file, &dir.join("out"), &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("did you mean `track.mat.damping_n_s_per_m3`?"),
        "{err}"
    );
    assert!(err.contains("fit-02-key-not-in-scenario.toml:8:7"), "{err}");
    assert!(!dir.join("out").exists());
}

/// `--set` changes a key of the fit or design file as it does a scenario's (a misspelt
/// key gets the nearest; a value out of range is refused before anything runs), and
/// `--init` writes over an existing file only with `--force`, as the other commands do.
#[test]
fn fit_and_design_take_set_and_init_takes_force() {
    let dir = tmp("set-force");
    for (command, name) in [("fit", "fit.toml"), ("design", "design.toml")] {
        let file = dir.join(name);
        let init = |extra: &[&str]| {
            Command::new(BIN)
                .args([command, "--init"])
                .arg(&file)
                .args(extra)
                .output()
                .unwrap()
        };
        assert!(init(&[]).status.success());
        let again = init(&[]);
        assert_eq!(again.status.code(), Some(2), "{}", stderr(&again));
        assert!(stderr(&again).contains("pass --force to overwrite"));
        assert!(init(&["--force"]).status.success());
        let out = dir.join(format!("{command}-out"));
        let search = |sets: &[&str]| {
            let mut c = Command::new(BIN);
            c.arg(command).arg(&file).arg("--out").arg(&out);
            for s in sets {
                c.args(["--set", s]);
            }
            c.output().unwrap()
        };
        let (misspelt, meant, bad, why) = if command == "fit" {
            (
                "optimiser.max_evaluation=3",
                "max_evaluations",
                "optimiser.max_evaluations=0",
                "optimiser.max_evaluations = 0: must be",
            )
        } else {
            (
                "max_evaluation=3",
                "max_evaluations",
                "min=5",
                "min = 5 and max = 4: the bounds are reversed",
            )
        };
        let o = search(&[misspelt]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("did you mean `{meant}`?")),
            "{}",
            stderr(&o)
        );
        let o = search(&[bad]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(why), "{}", stderr(&o));
        assert!(!out.exists(), "{command} wrote {}", out.display());
    }
}
