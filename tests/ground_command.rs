//! `trackdyn ground transfer` end to end: its files and their units on the half-space
//! benchmark (and the field as VTK), and every bad ground file of tests/bad_grounds/ refused with exit 2, its
//! message (key and value), and nothing written; `ground impedance`, and a scenario's
//! tunnel foundation taken from its fit (`track.foundation.ground_config`).

use std::path::PathBuf;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_trackdyn");

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("trackdyn-ground-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn every_bad_ground_file_is_refused_with_its_message_and_nothing_written() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/bad_grounds");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 15, "only {} bad files", files.len());
    let mut failures = vec![];
    for f in &files {
        let expected = std::fs::read_to_string(f.with_extension("expected")).unwrap();
        let extra: Vec<String> = std::fs::read_to_string(f.with_extension("args"))
            .map(|t| t.lines().map(str::to_string).collect())
            .unwrap_or_default();
        let out = tmp(&f.file_stem().unwrap().to_string_lossy());
        let o = Command::new(BIN)
            .args(["ground", "transfer"])
            .arg(f)
            .args(&extra)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        let name = f.file_name().unwrap().to_string_lossy();
        if o.status.code() != Some(2) {
            failures.push(format!("{name}: exit {:?}: {err}", o.status.code()));
        } else if !err.contains(expected.trim()) {
            failures.push(format!("{name}: stderr lacks {:?}: {err}", expected.trim()));
        } else if err.contains("panicked") {
            failures.push(format!("{name}: panic: {err}"));
        } else if out.exists() {
            failures.push(format!("{name}: left {}", out.display()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_half_space_benchmark_writes_its_transfer_functions_and_mobilities() {
    // Two frequencies of the shipped half-space benchmark: the CSV columns of the issue,
    // the point mobility 20 log10(ω |u_z|) of the same row, the line-source mobility
    // above the point mobility (a line of sources gives more than one), and
    // transfer.json complete and written last.
    let cfg = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/ground/half-space.toml");
    let out = tmp("half-space");
    let o = Command::new(BIN)
        .args(["ground", "transfer"])
        .arg(&cfg)
        .args(["--set", "frequencies.list_hz=[5.0, 10.0]"])
        .args(["--set", "output.vtk_frequencies_hz=[5.0]"])
        .args(["--no-plots", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = std::fs::read_to_string(out.join("transfer.csv")).unwrap();
    let mut lines = t.lines();
    assert_eq!(
        lines.next().unwrap(),
        "frequency_hz,receiver,x_m,y_m,z_m,ux_re,ux_im,uy_re,uy_im,uz_re,uz_im"
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    let m = std::fs::read_to_string(out.join("mobility.csv")).unwrap();
    let mrows: Vec<Vec<String>> = m
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(rows.len(), mrows.len());
    for (r, mr) in rows.iter().zip(&mrows) {
        let f: f64 = r[0].parse().unwrap();
        let (re, im): (f64, f64) = (r[9].parse().unwrap(), r[10].parse().unwrap());
        let db = 20.0 * (2.0 * std::f64::consts::PI * f * re.hypot(im)).log10();
        let point: f64 = mr[3].parse().unwrap();
        let line: f64 = mr[4].parse().unwrap();
        assert!((db - point).abs() < 1e-2, "{r:?}: {db} against {point}");
        assert!(line > point, "{mr:?}");
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("transfer.json")).unwrap()).unwrap();
    assert_eq!(j["status"], "complete");
    assert_eq!(j["frequencies"].as_array().unwrap().len(), 2);
    for f in j["frequencies"].as_array().unwrap() {
        assert_eq!(f["quadrature_converged"], true, "{f}");
    }
    // the field at 5 Hz for ParaView, and none at 10 Hz
    let listing: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    let vtu = std::fs::read_to_string(out.join("ground-field-5Hz.vtu"))
        .unwrap_or_else(|e| panic!("{e}: {listing:?}"));
    assert!(vtu.contains("displacement_re_m_per_n") && vtu.contains("UnstructuredGrid"));
    assert!(!out.join("ground-field-10Hz.vtu").exists());
    // a second run into the same directory is refused without --force
    let o = Command::new(BIN)
        .args(["ground", "transfer"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&out);
}

/// A cheap paper-tunnel impedance run: one receiver close by (a small domain), one
/// band frequency and one low frequency.
fn impedance_args(out: &std::path::Path) -> Vec<String> {
    let mut a: Vec<String> = [
        "ground",
        "impedance",
        "--set",
        "receivers=[{name = \"r\", across_m = 10.0, depth_m = 0.0}]",
        "--set",
        "frequencies.list_hz=[10.0]",
        "--set",
        "impedance.static_limit_hz=[0.2]",
        "--set",
        "impedance.wavenumbers_rad_m=[0.0, 0.05]",
        "--set",
        "impedance.fit_lowest_hz=10",
        "--set",
        "impedance.fit_highest_hz=10",
        "--no-plots",
        "--out",
    ]
    .map(String::from)
    .to_vec();
    a.push(out.display().to_string());
    a
}

#[test]
fn the_tunnel_impedance_writes_its_tables_fit_and_scenario_lines() {
    // Its CSVs and impedance.json agree; the fit over one frequency is that frequency's
    // equivalent foundation; the scenario lines carry the fit; the ring's impedance has
    // positive damping (radiation) and grows with the wavenumber; the static
    // calibration is read and compared when named; --write-scenario writes a valid
    // scenario with the fitted foundation.
    let out = tmp("impedance");
    let cal = tmp("impedance-cal.json");
    std::fs::write(&cal, r#"{"stiffness_n_per_m2": 2.6e7}"#).unwrap();
    let written = tmp("impedance-scenario.toml");
    let mut args = impedance_args(&out);
    args.extend([
        "--set".into(),
        format!("impedance.calibration_json=\"{}\"", cal.display()),
    ]);
    args.extend(["--write-scenario".into(), written.display().to_string()]);
    let o = Command::new(BIN).args(&args).output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("impedance.json")).unwrap())
            .unwrap();
    assert_eq!(j["status"], "complete");
    let fr = j["frequencies"].as_array().unwrap();
    assert_eq!(fr.len(), 2);
    assert_eq!(fr[0]["static_limit"], true);
    assert_eq!(j["static_limit_hz"], 0.2);
    let k10 = fr[1]["equivalent_stiffness_n_per_m2"].as_f64().unwrap();
    let c10 = fr[1]["equivalent_damping_n_s_per_m2"].as_f64().unwrap();
    let fit = &j["fit"];
    assert!((fit["stiffness_n_per_m2"].as_f64().unwrap() / k10 - 1.0).abs() < 1e-12);
    assert!((fit["damping_n_s_per_m2"].as_f64().unwrap() / c10 - 1.0).abs() < 1e-12);
    let line = fit["scenario_lines"][0].as_str().unwrap();
    assert!(
        line.starts_with("track.foundation.stiffness_n_per_m2 = "),
        "{line}"
    );
    let v: f64 = line.rsplit(' ').next().unwrap().parse().unwrap();
    assert!((v / k10 - 1.0).abs() < 1e-6, "{line}");
    assert!(stdout.contains(line), "{stdout}");
    assert_eq!(j["calibration_stiffness_n_per_m2"], 2.6e7);
    assert!(stdout.contains("static 3D calibration"), "{stdout}");
    for f in fr {
        let ring = f["ring_n_per_m2"].as_array().unwrap();
        let (r0, r1) = (ring[0][0].as_f64().unwrap(), ring[1][0].as_f64().unwrap());
        assert!(ring[0][1].as_f64().unwrap() > 0.0 && r1 > r0, "{f}");
    }
    let icsv = std::fs::read_to_string(out.join("impedance.csv")).unwrap();
    let mut rows = icsv.lines();
    assert_eq!(
        rows.next().unwrap(),
        "frequency_hz,wavenumber_rad_m,ring_re_n_per_m2,ring_im_n_per_m2,invert_re_n_per_m2,invert_im_n_per_m2"
    );
    assert_eq!(rows.count(), 4);
    let w = std::fs::read_to_string(out.join("winkler.csv")).unwrap();
    assert!(w.lines().nth(2).unwrap().starts_with("10,10,"), "{w}");
    // the written scenario (paper-case3 with the fitted foundation) is valid and has it
    let o = Command::new(BIN)
        .args(["run", "--check"])
        .arg(&written)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let sc: toml::Value = toml::from_str(&std::fs::read_to_string(&written).unwrap()).unwrap();
    let fnd = &sc["track"]["foundation"];
    assert!((fnd["stiffness_n_per_m2"].as_float().unwrap() / k10 - 1.0).abs() < 1e-12);
    assert!((fnd["damping_n_s_per_m2"].as_float().unwrap() / c10 - 1.0).abs() < 1e-12);
    let _ = std::fs::remove_file(&written);
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_file(&cal);
}

#[test]
fn the_impedance_refuses_what_it_cannot_do_and_writes_nothing() {
    let half = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/ground/half-space.toml");
    let cases: [(&[&str], &str); 3] = [
        (
            &[
                "--set",
                "impedance.fit_lowest_hz=100",
                "--set",
                "impedance.fit_highest_hz=200",
            ],
            "impedance.fit_lowest_hz = 100",
        ),
        (
            &[
                "--set",
                "impedance.calibration_json=\"no/such/calibration.json\"",
            ],
            "impedance.calibration_json = \"no/such/calibration.json\"",
        ),
        (&["HALF"], "model.geometry = \"half-space\""),
    ];
    for (extra, expected) in cases {
        let out = tmp("impedance-bad");
        let mut args = impedance_args(&out);
        for e in extra {
            if *e == "HALF" {
                args.insert(2, half.display().to_string());
            } else {
                args.push(e.to_string());
            }
        }
        let o = Command::new(BIN).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(expected), "{extra:?}: {err}");
        assert!(!out.exists(), "{extra:?} left {}", out.display());
    }
    // a mesh too large for the memory allowed is refused before it is assembled, and
    // leaves no impedance.json
    let out = tmp("impedance-memory");
    let mut args = impedance_args(&out);
    args.extend(["--set".into(), "output.max_memory_gib=0.001".into()]);
    let o = Command::new(BIN).args(&args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("elements) needs about") && err.contains("output.max_memory_gib"),
        "{err}"
    );
    assert!(!out.join("impedance.json").exists());
    let _ = std::fs::remove_dir_all(&out);
}

/// The 2D model's tunnel foundation from the ground model
/// (`track.foundation.ground_config`, `propagation::foundation`): the spring and dashpot
/// a run stands on are the fit `trackdyn ground impedance` reports for the same file,
/// the run is the run on those two numbers given by hand (bit for bit), and a second
/// run reads the fit from the cache. The ground is the paper's tunnel with a small
/// domain (one receiver 10 m off) and one frequency, 10 Hz, as `impedance_args`.
const GROUND: &str = "[[receivers]]\nname = \"r\"\nacross_m = 10.0\ndepth_m = 0.0\n\
[frequencies]\nlist_hz = [10.0]\n\
[impedance]\nwavenumbers_rad_m = [0.0, 0.05]\nstatic_limit_hz = [0.2]\nfit_lowest_hz = 10.0\nfit_highest_hz = 10.0\n";

/// A short run of paper case 3 on a 60 m track.
fn short_run() -> Vec<String> {
    [
        "paper-case3",
        "--set",
        "track.length_m=60.0",
        "--set",
        "track.element_size_m=0.3125",
        "--set",
        "track.fastener.spacing_m=0.625",
        "--set",
        "track.foundation.absorbing_length_m=10.0",
        "--set",
        "run.time_step_s=5e-5",
        "--set",
        "run.start_position_m=20.0",
        "--set",
        "run.run_distance_m=10.0",
        "--set",
        "evaluation.window_start_m=20.0",
        "--set",
        "evaluation.window_end_m=40.0",
        "--set",
        "evaluation.start_time_s=0.05",
        "--set",
        "output.observation_points_m=[30.0]",
        "--set",
        "output.timeseries=false",
    ]
    .map(String::from)
    .to_vec()
}

fn summary(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_scenario_stands_on_the_ground_models_fitted_foundation() {
    let dir = tmp("foundation-fit");
    std::fs::create_dir_all(&dir).unwrap();
    let ground = dir.join("tunnel.toml");
    std::fs::write(&ground, GROUND).unwrap();
    let cache = dir.join("cache");
    // the fit of `ground impedance`
    let o = Command::new(BIN)
        .args(["ground", "impedance"])
        .arg(&ground)
        .args(["--no-plots", "--out"])
        .arg(dir.join("impedance"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let imp: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("impedance/impedance.json")).unwrap(),
    )
    .unwrap();
    let k = imp["fit"]["stiffness_n_per_m2"].as_f64().unwrap();
    let c = imp["fit"]["damping_n_s_per_m2"].as_f64().unwrap();
    // the default foundation is far from it: the test tells the two apart
    assert!(k > 2.0 * 6.0e6 && c > 10.0 * 6.0e4, "k = {k}, c = {c}");

    let run = |out: &str, extra: &[String]| {
        let o = Command::new(BIN)
            .arg("run")
            .args(short_run())
            .args(extra)
            .arg("--out")
            .arg(dir.join(out))
            .env("TRACKDYN_CACHE_DIR", &cache)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        (
            summary(&dir.join(out)),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    let from_ground = vec![
        "--set".to_string(),
        format!("track.foundation.ground_config=\"{}\"", ground.display()),
    ];
    let (a, err_a) = run("from-ground", &from_ground);
    assert!(err_a.contains("solved"), "{err_a}");
    let f = &a["foundation_from_ground"];
    assert_eq!(f["from_cache"], false);
    // the same solve of the ring at 10 Hz, without the invert's: the same numbers
    assert_eq!(f["fit"]["stiffness_n_per_m2"].as_f64().unwrap(), k);
    assert_eq!(f["fit"]["damping_n_s_per_m2"].as_f64().unwrap(), c);

    // the run on the two numbers given by hand: the same run, bit for bit
    let (b, _) = run(
        "by-hand",
        &[
            "--set".into(),
            format!("track.foundation.stiffness_n_per_m2={k:e}"),
            "--set".into(),
            format!("track.foundation.damping_n_s_per_m2={c:e}"),
        ],
    );
    assert!(b.get("foundation_from_ground").is_none());
    assert_eq!(a["maxima"], b["maxima"]);
    assert_eq!(a["static"], b["static"]);
    // and not the run on the default foundation
    let (d, _) = run("default", &[]);
    assert_ne!(a["static"], d["static"]);

    // a second run reads the fit back
    let (a2, err2) = run("again", &from_ground);
    assert!(err2.contains("from the cache"), "{err2}");
    assert_eq!(a2["foundation_from_ground"]["from_cache"], true);
    assert_eq!(a2["maxima"], a["maxima"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The 2D model's tunnel beam and the ground file's lining are one tunnel: the paper's
/// scenario on the paper's ground file gives no warning; a beam of another area is
/// warned of before the run, naming both keys, and `run --check` counts it.
#[test]
fn a_tunnel_beam_unlike_the_ground_files_lining_is_warned_of() {
    let ground = format!(
        "track.foundation.ground_config=\"{}/scenarios/ground/paper-tunnel.toml\"",
        env!("CARGO_MANIFEST_DIR")
    );
    let check = |extra: &[&str]| {
        Command::new(BIN)
            .args(["run", "paper-case3", "--check", "--set", &ground])
            .args(extra)
            .output()
            .unwrap()
    };
    let same = check(&[]);
    assert!(same.status.success());
    assert!(String::from_utf8_lossy(&same.stdout).contains("valid (0 warnings)"));
    let other = check(&["--set", "track.tunnel.area_m2=10"]);
    let err = String::from_utf8_lossy(&other.stderr);
    assert!(other.status.success(), "{err}");
    assert!(
        err.contains(
            "warning: track.tunnel.area_m2 = 10: the ground file of track.foundation.ground_config"
        ) && err.contains("tunnel.lining_outer_radius_m = 6.37"),
        "{err}"
    );
    assert!(String::from_utf8_lossy(&other.stdout).contains("valid (1 warnings)"));
}
