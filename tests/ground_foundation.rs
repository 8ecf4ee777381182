//! The 2D model's tunnel foundation from the ground model
//! (`track.foundation.ground_config`, `propagation::foundation`), through the binary:
//! the spring and dashpot a run stands on are the fit `trackdyn ground impedance`
//! reports for the same file, the run is the run on those two numbers given by hand
//! (bit for bit), and a second run reads the fit from the cache.
//!
//! The ground is the paper's tunnel with a small domain (one receiver 10 m off) and one
//! frequency, 10 Hz, as the cheap impedance run of tests/ground_command.rs.

use std::path::PathBuf;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_trackdyn");

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("trackdyn-fnd-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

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
    let dir = tmp("fit");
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
