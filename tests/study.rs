//! A reduced version of the paper's study (60 m of track, coarse step, a harmonic
//! irregularity) through the real binary, checked against relations the physics
//! guarantees rather than snapshot numbers (issue 5):
//! - a softer mat isolates better: the tunnel acceleration falls as the mat softens;
//! - a softer mat carries the rail down further: the rail displacement rises;
//! - the vibration-suppression effect of the reference case is zero;
//! - the mat's maximum stress is its stiffness times its maximum compression, plus what
//!   its damping adds: at the instant of maximum compression the compression rate is
//!   zero, so sigma_max >= k delta_max; and for a response near the slab-on-mat
//!   resonance omega_n the damping adds at most the factor sqrt(1 + (c omega_n / k)^2).
//!
//! It also checks that the study's numbers do not depend on the number of threads
//! (bit-identical study.json cases with --jobs 1 and --jobs 2), and --resume.

use std::path::{Path, PathBuf};
use std::process::Command;

const STIFF: [f64; 3] = [0.02, 0.1, 4.0];

fn study_file(dir: &Path) -> PathBuf {
    let common = r#"set = ["track.length_m=60.0", "track.element_size_m=0.3125", "track.fastener.spacing_m=0.625", "track.foundation.absorbing_length_m=10.0", "run.time_step_s=5e-5", "run.start_position_m=20.0", "run.run_distance_m=20.0", "evaluation.window_start_m=20.0", "evaluation.window_end_m=40.0", "evaluation.start_time_s=0.05", "output.observation_points_m=[30.0]", "irregularity={kind=\"harmonic\",amplitude_mm=0.2,wavelength_m=0.63}", "#;
    let mut s = String::from(
        "name = \"reduced\"\ndescription = \"reduced paper study for the tests\"\nreference = \"stiff\"\n\n[design_rule]\nrail_displacement_limit_mm = 2.0\ncases = [\"soft\", \"medium\", \"stiff\"]\n",
    );
    for (name, k) in ["soft", "medium", "stiff"].iter().zip(STIFF) {
        s.push_str(&format!(
            "\n[[cases]]\nname = \"{name}\"\nscenario = \"paper-case3\"\n{common}\"track.mat.zones=[{{start_m=0.0,stiffness_n_per_mm3={k}}}]\"]\n"
        ));
    }
    // A smooth track against the harmonic reference: no like-for-like comparison.
    s.push_str(&format!(
        "\n[[cases]]\nname = \"smooth\"\nscenario = \"paper-case3\"\n{}\"track.mat.zones=[{{start_m=0.0,stiffness_n_per_mm3=0.02}}]\"]\n",
        common.replace("irregularity={kind=\\\"harmonic\\\",amplitude_mm=0.2,wavelength_m=0.63}", "irregularity={kind=\\\"none\\\"}")
    ));
    let p = dir.join("reduced.toml");
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(&p, s).unwrap();
    p
}

fn run_study(file: &Path, out: &Path, extra: &[&str]) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_trackdyn"))
        .arg("study")
        .arg(file)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "study failed: {err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap();
    assert_eq!(v["status"], "complete");
    v
}

fn q(v: &serde_json::Value, case: usize, key: &str) -> f64 {
    v["cases"][case]["quantities"][key]["mean"]
        .as_f64()
        .unwrap()
}

#[test]
fn reduced_study_obeys_the_physics() {
    let dir = std::env::temp_dir().join(format!("trackdyn-study-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let file = study_file(&dir);
    let v = run_study(&file, &dir.join("a"), &["--jobs", "2"]);
    for f in [
        "table5.csv",
        "table5.md",
        "study.json",
        "plots/stiffness.png",
        "plots/stiffness.svg",
        "plots/soft-accelerations.png",
        "insertion_loss.csv",
        "insertion_loss.md",
        "plots/band-spectra.png",
        "plots/insertion-loss.png",
    ] {
        assert!(dir.join("a").join(f).exists(), "{f} missing");
    }
    let ta: Vec<f64> = (0..3)
        .map(|c| q(&v, c, "tunnel_acceleration_m_s2"))
        .collect();
    let rd: Vec<f64> = (0..3).map(|c| q(&v, c, "rail_displacement_mm")).collect();
    assert!(
        ta[0] < ta[1] && ta[1] < ta[2],
        "tunnel acceleration against stiffness {STIFF:?}: {ta:?}"
    );
    assert!(
        rd[0] > rd[1] && rd[1] > rd[2],
        "rail displacement against stiffness {STIFF:?}: {rd:?}"
    );
    assert_eq!(q(&v, 2, "vibration_suppression_effect_db"), 0.0);
    assert!(
        q(&v, 0, "vibration_suppression_effect_db") > q(&v, 1, "vibration_suppression_effect_db")
    );
    // Insertion loss: none for the reference against itself, positive for the soft mat
    // on every single number and in the bands well above its resonance (31 Hz), in the
    // time domain and as the transfer receptances predict; and only a reason for the
    // smooth track.
    let il = v["insertion_loss"].as_array().unwrap();
    let levels = |case: &str| -> Vec<serde_json::Value> {
        il.iter().find(|c| c["case"] == case).unwrap()["levels"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|r| r["quantity"] == "tunnel")
            .cloned()
            .collect()
    };
    for r in levels("stiff") {
        assert_eq!(r["loss_db"]["mean"], 0.0, "{r}");
    }
    for r in levels("soft") {
        assert!(r["loss_db"]["mean"].as_f64().unwrap() > 1.0, "{r}");
    }
    let smooth = il.iter().find(|c| c["case"] == "smooth").unwrap();
    assert!(smooth["note"]
        .as_str()
        .unwrap()
        .contains("a smooth track against a harmonic"));
    assert!(levels("smooth").iter().all(|r| r["loss_db"].is_null()));
    assert!(v["cases"][3]["quantities"]["vibration_suppression_effect_db"].is_null());
    let csv = std::fs::read_to_string(dir.join("a/insertion_loss.csv")).unwrap();
    let mut checked = 0;
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let band: f64 = f[4].parse().unwrap_or(0.0);
        if f[2] != "tunnel" || band < 100.0 {
            continue;
        }
        let (loss, pred) = (f[5].parse::<f64>().ok(), f[10].parse::<f64>().ok());
        match f[0] {
            "stiff" => assert_eq!((loss, pred), (Some(0.0), Some(0.0)), "{line}"),
            "soft" => {
                assert!(loss.unwrap() > 0.0 && pred.unwrap() > 0.0, "{line}");
                checked += 1;
            }
            "smooth" => assert!(loss.is_none() && pred.is_some(), "{line}"),
            _ => {}
        }
    }
    assert!(checked >= 8, "{checked} bands of the soft case checked");
    let md = std::fs::read_to_string(dir.join("a/insertion_loss.md")).unwrap();
    assert!(
        md.contains("| **VAL** |") && md.contains("- smooth: a smooth track"),
        "{md}"
    );
    // Mat stress against stiffness x compression (the scenario's mat damping, 3.5e4 N s/m^3).
    let c = 3.5e4;
    let m_slab = 2500.0 * 0.19; // kg per m^2 of slab
    for (i, k) in STIFF.iter().enumerate() {
        let kk = k * 1e9; // N/m^3
        let sigma = q(&v, i, "mat_compressive_stress_mpa") * 1e6;
        let delta = q(&v, i, "mat_compression_mm") * 1e-3;
        let wn = (kk / m_slab).sqrt();
        let bound = (1.0 + (c * wn / kk).powi(2)).sqrt();
        let r = sigma / (kk * delta);
        assert!(
            r >= 1.0 - 1e-3 && r <= bound,
            "case {i}: sigma / (k delta) = {r}, allowed 1 to {bound}"
        );
    }
    // The design rule brackets or reports; the table has the paper's rows.
    let md = std::fs::read_to_string(dir.join("a/table5.md")).unwrap();
    assert!(
        md.contains("Vibration level of tunnel") && md.contains("Effects on vibration suppression")
    );
    assert!(v["design_rule"]["points"].as_array().unwrap().len() == 3);
    // One thread gives the same numbers, bit for bit.
    let w = run_study(&file, &dir.join("b"), &["--jobs", "1", "--no-plots"]);
    assert_eq!(
        v["cases"], w["cases"],
        "results depend on the number of threads"
    );
    // --resume re-runs nothing when everything is complete, and gives the same table.
    let x = run_study(&file, &dir.join("b"), &["--resume", "--no-plots"]);
    assert!(x["runs"]
        .as_array()
        .unwrap()
        .iter()
        .all(|r| r["reused"] == true));
    assert_eq!(w["cases"], x["cases"]);
    // Without --resume or --force an existing study is not overwritten.
    let o = Command::new(env!("CARGO_BIN_EXE_trackdyn"))
        .args(["study"])
        .arg(&file)
        .arg("--out")
        .arg(dir.join("b"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).ok();
}
