//! Runs that do not finish leave outputs that say so (issue 4): an interrupted run
//! (SIGINT from the test) exits 130 and leaves summary.json with status "incomplete",
//! the time reached and the reason; a run that fails numerically (the contact iteration
//! cannot converge in the iterations allowed) exits 1 and leaves status "failed" naming
//! the step, the time and the wheel. Neither leaves the result files of a complete run.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn summary(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn interrupted_run_is_marked_incomplete_and_exits_130() {
    let dir = std::env::temp_dir().join(format!("trackdyn-sigint-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let child = Command::new(env!("CARGO_BIN_EXE_trackdyn"))
        .args(["run", "--out"])
        .arg(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the run is under way (its status file exists), then interrupt it.
    let t0 = Instant::now();
    while !dir.join("summary.json").exists() && t0.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(800));
    let st = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "stderr: {err}");
    assert!(!err.contains("panicked"));
    let s = summary(&dir);
    assert_eq!(s["status"], "incomplete", "{s}");
    let t = s["time_reached_s"].as_f64().unwrap();
    assert!(t > 0.0 && t < 1.32, "time reached {t}");
    assert!(s["reason"].as_str().unwrap().contains("interrupt"), "{s}");
    assert!(
        s.get("maxima").is_none(),
        "an interrupted run must not report maxima"
    );
    for f in ["timeseries.csv", "envelope.csv"] {
        assert!(!dir.join(f).exists(), "{f} written by an interrupted run");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn run_that_fails_numerically_is_marked_failed_and_exits_1() {
    let dir = std::env::temp_dir().join(format!("trackdyn-fail-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_trackdyn"))
        .args([
            "run",
            "--set",
            "run.contact_max_iterations=1",
            "--set",
            "run.contact_tolerance=1e-15",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "stderr: {err}");
    assert!(err.contains("step") && err.contains("wheel"), "{err}");
    assert!(!err.contains("panicked"));
    let s = summary(&dir);
    assert_eq!(s["status"], "failed", "{s}");
    assert!(s["reason"].as_str().unwrap().contains("converge"), "{s}");
    assert!(s.get("maxima").is_none());
    std::fs::remove_dir_all(&dir).ok();
}
