//! The path from the tunnel's node forces to receivers (`propagation::path`,
//! `propagation`), against the 2.5D ground model itself: a stationary harmonic load
//! through the chain is the transfer function, a moving constant load is the ground
//! model's moving-load solution (1/v) H(ξ = ω/v, ω), the coherent and the FTA-style
//! estimates agree where the FTA's assumption (incoherent sources) holds, the
//! interpolation between solved frequencies is checked against a solved frequency,
//! and the recorder's forces carry the train's weight into the tunnel.
//!
//! The ground is the half-space benchmark (`scenarios/ground/half-space.toml`'s soil,
//! 60 MPa), small and fast; each test solves two to five frequencies.

use std::f64::consts::PI;

use num_complex::Complex64 as C;
use trackdyn::assess::bands::Band;
use trackdyn::ground::solver::system::wavenumber_response;
use trackdyn::propagation::path::{
    band_mean_square, coherent, fta_estimate, node_spectra, to_time, PathTable, SourceRecord,
};
use trackdyn::propagation::solve::{domain, frequency_mesh};
use trackdyn::propagation::transfer::{tables, PathModel};
use trackdyn::scenario::ground;

fn half_space(frequencies: &str) -> PathModel {
    let text = format!(
        "[model]\ngeometry = \"half-space\"\n[source]\nat = \"surface\"\n[[receivers]]\nname = \"r\"\nacross_m = 10.0\ndepth_m = 0.0\n[frequencies]\n{frequencies}\n[mesh]\ndepth_below_m = 10.0\n"
    );
    let file = ground::parse(&text, "test", &[]).unwrap_or_else(|d| panic!("{d:?}"));
    PathModel::new(file, "test".into(), &[(10.0, 0.0)])
}

/// The half-space benchmark's file with its bands 8-16 Hz, for runs through the binary
/// and the library.
const HALF_SPACE_8_TO_16_HZ: &str = "[model]\ngeometry = \"half-space\"\n[source]\nat = \"surface\"\n[[receivers]]\nname = \"r\"\nacross_m = 10.0\ndepth_m = 0.0\n[frequencies]\nlowest_band_hz = 8.0\nhighest_band_hz = 16.0\n[mesh]\ndepth_below_m = 10.0\n";

fn cache() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("trackdyn-path-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn h_at(t: &PathTable, i: usize, j: usize) -> C {
    C::new(t.h[i][j][0], t.h[i][j][1])
}

/// A stationary harmonic force at one node, sampled as the recorder samples (each
/// sample the triangular average of the steps within ±T), through the taper, the
/// padding, the transform, the coherent sum and back: in the middle of the record the
/// receiver's displacement is H F, in amplitude and phase, within 0.5 % (the rest is
/// the taper's and the averaging's leakage), and its band level is 20 log10(ω|H|F/√2).
#[test]
fn a_stationary_harmonic_load_through_the_chain_is_the_transfer_function() {
    let model = half_space("list_hz = [10.0]");
    let nodes: Vec<f64> = (0..9).map(|i| 96.0 + 0.5 * i as f64).collect();
    let receiver = 100.0;
    let d: Vec<f64> = {
        let mut d: Vec<f64> = nodes.iter().map(|x| (receiver - x).abs()).collect();
        d.sort_by(f64::total_cmp);
        d.dedup();
        d
    };
    let (t, _) = tables(&model, &[d], &cache(), false).unwrap();
    let table = &t[0];
    // samples every 2 ms, each the triangular average of 1e-4 s steps over ±2 ms
    let (dt, every) = (1e-4, 20usize);
    let fs = 1.0 / (every as f64 * dt);
    let n = 2048;
    let (f0, amp) = (10.0, 1000.0);
    let sample = |k: usize| -> f64 {
        let mut s = 0.0;
        for j in -(every as i64 - 1)..every as i64 {
            let w = (1.0 - j.unsigned_abs() as f64 / every as f64) / every as f64;
            let time = (k * every) as f64 * dt + j as f64 * dt;
            s += w * amp * (2.0 * PI * f0 * time).cos();
        }
        s
    };
    let forced = 3; // the node at 97.5 m, 2.5 m from the receiver
    let rec = SourceRecord {
        sampling_hz: fs,
        node_along_m: nodes.clone(),
        node_length_m: vec![0.5; nodes.len()],
        forces_n: (0..nodes.len())
            .map(|i| {
                if i == forced {
                    (0..n).map(sample).collect()
                } else {
                    vec![0.0; n]
                }
            })
            .collect(),
        averaging_s: every as f64 * dt,
    };
    let sp = node_spectra(&rec, 0.05, 2.0, 50.0);
    let u = coherent(&sp, &nodes, receiver, table, 1.0).unwrap();
    let x = to_time(&u, sp.n_fft, fs, 0);
    let j = table.distance_index(2.5).unwrap();
    let h = h_at(table, 0, j);
    let mut worst = 0.0f64;
    for k in (n / 2 - 100..n / 2 + 100).step_by(3) {
        let time = k as f64 / fs;
        let want = amp * (h * C::from_polar(1.0, 2.0 * PI * f0 * time)).re;
        worst = worst.max((x[k] - want).abs() / (amp * h.norm()));
    }
    assert!(worst < 5e-3, "H F within {worst:.2e} of |H F|");
    // the band level of the velocity over the record: ω|H|F/√2 (Parseval over the
    // band's lines; the tapers take 0.05 s of the 4.1 s, so the energy is low by
    // 10 log10(1 - 0.05/4.1) = 0.05 dB)
    let v: Vec<C> = u
        .iter()
        .enumerate()
        .map(|(k, z)| z * C::new(0.0, 2.0 * PI * sp.line_hz(k)))
        .collect();
    let band = Band::at(trackdyn::units::FrequencyHz(10.0)).unwrap();
    let ms = band_mean_square(&v, sp.n_fft, fs, sp.record_samples, &band);
    let want = 2.0 * PI * f0 * h.norm() * amp / 2f64.sqrt();
    let err_db = 10.0 * (ms / (want * want)).log10();
    assert!(err_db.abs() < 0.2, "the band level is {err_db:+.3} dB off");
}

/// A constant load moving at v along the track, spread over the nodes as a narrow
/// Gaussian (σ = 0.5 m, whose transform exp(−ξ²σ²/2) is known), against the 2.5D
/// model's own moving-load solution: the receiver's spectrum is (P/v) exp(−ξ²σ²/2)
/// H(ξ = ω/v, ω), with H(ξ, ω) solved directly at that wavenumber
/// (`wavenumber_response`). The speeds are above the soil's Rayleigh and shear speeds
/// (101 and 108 m/s), where the load radiates (ξ < ω/c_s): below them the moving
/// static load's field at a receiver 10 m off is evanescent, some e^{-5} of the
/// radiating one, and dominated by the record's ends. The load's magnitude rises and
/// falls with a cosine over the first and last quarter of the record, so that the ends
/// of the finite line make no step (their smooth weight adds < 0.1 %). Within 3 %: the
/// table's inverse transform is within 1 % (`wavenumbers.tolerance`) and the sum over
/// nodes 0.3125 m apart (16 to a Rayleigh wavelength at 20 Hz) is the integral to
/// spectral accuracy (the printed errors are below 1 %).
#[test]
fn a_moving_constant_load_is_the_ground_models_moving_load_solution() {
    let model = half_space("list_hz = [10.0, 20.0]");
    let h: f64 = 0.3125;
    let half: f64 = 240.0;
    let nn = (2.0 * half / h).round() as usize + 1;
    let nodes: Vec<f64> = (0..nn).map(|i| -half + i as f64 * h).collect();
    let mut d: Vec<f64> = nodes.iter().map(|x| x.abs()).collect();
    d.sort_by(f64::total_cmp);
    d.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let (t, _) = tables(&model, &[d], &cache(), false).unwrap();
    let table = &t[0];
    let (fs, n) = (640.0, 2048usize); // lines every 0.3125 Hz: 10 and 20 Hz are lines
    let (p, sigma) = (1e5, 0.5);
    let envelope = |k: usize| {
        let q = n / 4;
        let r = k.min(n - 1 - k);
        if r >= q {
            1.0
        } else {
            0.5 * (1.0 - (PI * r as f64 / q as f64).cos())
        }
    };
    for v in [120.0, 150.0] {
        let start = -0.5 * v * n as f64 / fs; // the load crosses the middle at mid-record
        let rec = SourceRecord {
            sampling_hz: fs,
            node_along_m: nodes.clone(),
            node_length_m: vec![h; nn],
            forces_n: nodes
                .iter()
                .map(|&z| {
                    (0..n)
                        .map(|k| {
                            let s = z - (start + v * k as f64 / fs);
                            envelope(k) * p * h * (-s * s / (2.0 * sigma * sigma)).exp()
                                / ((2.0 * PI).sqrt() * sigma)
                        })
                        .collect()
                })
                .collect(),
            averaging_s: 0.0,
        };
        let sp = node_spectra(&rec, 0.0, 0.0, 25.0);
        assert_eq!(sp.n_fft, n);
        let u = coherent(&sp, &nodes, 0.0, table, 1.0).unwrap();
        for f in [10.0, 20.0] {
            let k = (f * n as f64 / fs).round() as usize;
            let got = u[k].norm() / fs; // the DFT times Δt: the Fourier transform
            let xi = 2.0 * PI * f / v;
            let mesh = frequency_mesh(&model.file, f, domain(&model.file))
                .unwrap()
                .0;
            let r = wavenumber_response(&mesh, f, xi, &model.strip(), &[[10.0, 0.0]]).unwrap();
            let hxi: C = r.iter().map(|s| s[0][1]).sum();
            let want = p / v * (-xi * xi * sigma * sigma / 2.0).exp() * hxi.norm();
            let e = got / want - 1.0;
            eprintln!(
                "v = {v} m/s, {f} Hz, ξ = {xi:.3} rad/m: |U| {got:.4e} against {want:.4e}, {:+.2} %",
                100.0 * e
            );
            assert!(e.abs() < 0.03, "v = {v}, {f} Hz: {:+.2} %", 100.0 * e);
        }
    }
}

/// Where the FTA's assumption holds, independent random forces at the nodes (a line of
/// incoherent sources), the coherent sum and the FTA-style estimate (force density
/// level plus line-source transfer mobility) agree: in expectation exactly, in one
/// record within its scatter. The coherent sum at each line is one complex Gaussian
/// number, so a band's energy has a relative standard deviation of 1/√K for K
/// independent lines (K = record length × bandwidth = 64 s × 1.8 Hz = 117 at 8 Hz):
/// 0.4 dB. Each band within 1.5 dB (3.7 σ), and the mean over the four bands within
/// 0.6 dB (3 σ); the band-centre mobility against the lines' within the band adds
/// < 0.1 dB here.
#[test]
fn coherent_and_fta_agree_on_an_incoherent_line_source() {
    use rand::{RngExt, SeedableRng};
    let model = half_space("lowest_band_hz = 8.0\nhighest_band_hz = 16.0");
    let h = 0.3125;
    let nodes: Vec<f64> = (0..257).map(|i| 60.0 + i as f64 * h).collect();
    let receiver = 100.0;
    let mut d: Vec<f64> = nodes.iter().map(|x| (receiver - x).abs()).collect();
    d.sort_by(f64::total_cmp);
    d.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let (t, _) = tables(&model, &[d], &cache(), false).unwrap();
    let table = &t[0];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(33);
    let (fs, n) = (64.0, 4096usize);
    let rec = SourceRecord {
        sampling_hz: fs,
        node_along_m: nodes.clone(),
        node_length_m: vec![h; nodes.len()],
        forces_n: nodes
            .iter()
            .map(|_| (0..n).map(|_| rng.random_range(-1.0..1.0) * 1e3).collect())
            .collect(),
        averaging_s: 0.0,
    };
    let sp = node_spectra(&rec, 0.1, 1.0, 21.0);
    let u = coherent(&sp, &nodes, receiver, table, 1.0).unwrap();
    let v: Vec<C> = u
        .iter()
        .enumerate()
        .map(|(k, z)| z * C::new(0.0, 2.0 * PI * sp.line_hz(k)))
        .collect();
    let bands = model.bands();
    let fta = fta_estimate(
        &sp,
        &nodes,
        &rec.node_length_m,
        receiver,
        table,
        1.0,
        &bands,
    )
    .unwrap();
    let mut mean = 0.0;
    for (b, f) in bands.iter().zip(&fta) {
        let c = 10.0 * (band_mean_square(&v, sp.n_fft, fs, sp.record_samples, b) / 1e-18).log10();
        eprintln!(
            "{} Hz: coherent {c:.2} dB, FTA-style {:.2} dB",
            b.nominal_hz(),
            f.velocity_db
        );
        assert!(
            (c - f.velocity_db).abs() < 1.5,
            "{} Hz: {c:.2} against {:.2}",
            b.nominal_hz(),
            f.velocity_db
        );
        mean += (c - f.velocity_db) / bands.len() as f64;
    }
    assert!(mean.abs() < 0.6, "the mean difference is {mean:+.2} dB");
}

/// Between solved frequencies H is interpolated (magnitude log-log, the phase after
/// removing the Rayleigh wave's delay from the source): at the band centre 12.5 Hz,
/// from the solutions at 10 and 16 Hz, against the solution at 12.5 Hz, at distances 0
/// to 40 m along the track. The error bounds what one-third-octave spacing costs
/// (docs/ground.md): within 1.5 dB in magnitude and 0.5 rad in phase here, on the
/// surface 10 m from a surface load (the delay model's best case: one Rayleigh wave).
#[test]
fn the_interpolation_between_solved_frequencies_is_bounded() {
    let d: Vec<f64> = (0..=40).map(|i| i as f64).collect();
    let coarse = half_space("list_hz = [10.0, 16.0]");
    let fine = half_space("list_hz = [12.5]");
    let (tc, _) = tables(&coarse, std::slice::from_ref(&d), &cache(), false).unwrap();
    let (tf, _) = tables(&fine, std::slice::from_ref(&d), &cache(), false).unwrap();
    let mut hi = vec![C::new(0.0, 0.0); d.len()];
    tc[0].at(12.5, &mut hi);
    let (mut worst_db, mut worst_rad) = (0.0f64, 0.0f64);
    for (j, h) in hi.iter().enumerate() {
        let want = h_at(&tf[0], 0, j);
        worst_db = worst_db.max((20.0 * (h.norm() / want.norm()).log10()).abs());
        worst_rad = worst_rad.max((h / want).arg().abs());
    }
    eprintln!(
        "interpolated at 12.5 Hz from 10 and 16 Hz: within {worst_db:.2} dB and {worst_rad:.3} rad"
    );
    assert!(
        worst_db < 1.5 && worst_rad < 0.5,
        "{worst_db:.2} dB, {worst_rad:.3} rad"
    );
}

/// The recorder's forces carry the train into the tunnel: with the train inside the
/// window, at 30 km/h on a smooth track, the sum of the node forces is the static
/// wheel loads' sum within 1 % (the deflection bowl reaches a little beyond the
/// window, and the train's dynamic response at 30 km/h is small).
#[test]
fn the_recorded_forces_carry_the_train_into_the_tunnel() {
    use trackdyn::record::tunnel_force::TunnelForceRecorder;
    let sets: Vec<String> = [
        "irregularity.kind=\"none\"",
        "run.speed_km_h=30",
        "run.time_step_s=1e-4",
        "run.run_distance_m=20",
        "run.start_position_m=90",
    ]
    .map(String::from)
    .to_vec();
    let (sc, base) = trackdyn::scenario::load(None, &sets).unwrap();
    let prep = trackdyn::run::Prepared::new(&sc, &base).unwrap();
    let model = prep.model(&sc);
    let cfg = trackdyn::run::Prepared::config(&sc);
    let st = model.static_state(cfg.static_tolerance).unwrap();
    let mut sim = trackdyn::analysis::Simulation::new(&model, cfg, &st).unwrap();
    let mut rec = TunnelForceRecorder::new(&prep.track, (60.0, 140.0), 0.0, 10, cfg.dt, cfg.steps);
    let stop = std::sync::atomic::AtomicBool::new(false);
    sim.run_threads(trackdyn::run::Threads::One, &mut rec, &stop, &mut |_| {})
        .unwrap();
    let total: f64 = st.wheel_load_n.iter().sum();
    let f = rec.into_forces();
    let samples = f[0].len();
    assert!(samples > 100, "{samples} samples");
    for k in [samples / 4, samples / 2, 3 * samples / 4] {
        let s: f64 = f.iter().map(|n| n[k]).sum();
        eprintln!("sample {k}: the nodes carry {s:.1} N of the wheels' {total:.1} N");
        assert!((s / total - 1.0).abs() < 0.01, "{s} against {total}");
    }
}

/// A study with receivers through the binary: the transfer functions are solved once
/// for all its runs (one cache file, the runs read it), the insertion loss of a case
/// identical to the reference is 0 dB in every band at every receiver (the same seeds:
/// the same runs), and a softer mat's insertion loss at the receivers stands beside the
/// tunnel wall's in insertion_loss.csv and .md.
#[test]
fn a_study_reports_the_receivers_and_identical_tracks_lose_nothing() {
    let dir = std::env::temp_dir().join(format!("trackdyn-path-study-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let ground = dir.join("hs.toml");
    std::fs::write(&ground, HALF_SPACE_8_TO_16_HZ).unwrap();
    let cache = dir.join("cache");
    let common = format!(
        r#"set = ["track.length_m=60.0", "track.element_size_m=0.3125", "track.fastener.spacing_m=0.625", "track.foundation.absorbing_length_m=10.0", "run.time_step_s=5e-5", "run.start_position_m=20.0", "run.run_distance_m=20.0", "evaluation.window_start_m=20.0", "evaluation.window_end_m=40.0", "evaluation.start_time_s=0.05", "output.observation_points_m=[30.0]", 'ground.config="{}"', 'ground.cache_dir="{}"', "ground.criteria=[\"fta-category-2-frequent\"]", "ground.receivers=[{{name=\"near\",across_m=10.0,along_m=30.0}},{{name=\"far\",across_m=20.0,along_m=30.0}}]", "#,
        ground.display(),
        cache.display()
    );
    let mut s = String::from("name = \"receivers\"\nreference = \"ref\"\nseeds = 2\n");
    for (name, k) in [("ref", 0.04), ("same", 0.04), ("soft", 0.01)] {
        s += &format!(
            "\n[[cases]]\nname = \"{name}\"\nscenario = \"paper-case3\"\n{common}\"track.mat.zones=[{{start_m=0.0,stiffness_n_per_mm3={k}}}]\"]\n"
        );
    }
    let file = dir.join("study.toml");
    std::fs::write(&file, s).unwrap();
    let out = dir.join("out");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_trackdyn"))
        .args([
            "study",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--no-plots",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert_eq!(
        err.matches("receivers' transfer functions").count(),
        1,
        "{err}"
    );
    assert_eq!(std::fs::read_dir(&cache).unwrap().count(), 1);
    let csv = std::fs::read_to_string(out.join("insertion_loss.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let ground_rows = |case: &str| -> Vec<&Vec<&str>> {
        rows.iter()
            .filter(|r| r[0] == case && r[2].starts_with("ground "))
            .collect()
    };
    let same = ground_rows("same");
    // 4 bands and VLz, VdB at 2 receivers
    assert_eq!(same.len(), 2 * (4 + 2), "{csv}");
    for r in &same {
        assert_eq!(r[5].parse::<f64>().unwrap(), 0.0, "{r:?}");
        assert_eq!(r[9], "2", "two seed pairs: {r:?}");
    }
    // the softer mat isolates at the tunnel wall and at the receivers
    let soft_il = |q: &str, m: &str| -> f64 {
        rows.iter()
            .find(|r| r[0] == "soft" && r[2] == q && r[3] == m)
            .map(|r| r[5].parse().unwrap())
            .unwrap()
    };
    let wall = soft_il("tunnel", "vlz_iso2631_1985_db");
    let near = soft_il("ground near", "vlz_iso2631_1985_db");
    eprintln!("0.01 against 0.04 N/mm^3: VLz insertion loss {wall:.2} dB at the tunnel wall, {near:.2} dB 10 m off");
    assert!(near.is_finite() && wall.is_finite());
    let md = std::fs::read_to_string(out.join("insertion_loss.md")).unwrap();
    assert!(
        md.contains("At the receivers in the ground") && md.contains("near (x = 30 m)"),
        "{md}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A building correction moves the receiver's levels by its bands' values: 6 dB of
/// floor amplification in every band (no coupling loss) raises every band, VLz and VdB
/// by 6 dB (within 0.05 dB; the gain is interpolated between band centres and held
/// beyond them, so a uniform correction is uniform at every frequency).
#[test]
fn a_building_correction_moves_the_levels_by_its_values() {
    let dir = std::env::temp_dir().join(format!("trackdyn-path-building-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ground = dir.join("hs.toml");
    std::fs::write(&ground, HALF_SPACE_8_TO_16_HZ).unwrap();
    std::fs::write(
        dir.join("house.csv"),
        "band_hz,coupling_loss_db,floor_amplification_db\n8,0,6\n10,0,6\n12.5,0,6\n16,0,6\n",
    )
    .unwrap();
    let run = |building: bool| {
        let mut sets: Vec<String> = [
            "track.length_m=60.0",
            "track.element_size_m=0.3125",
            "track.fastener.spacing_m=0.625",
            "track.foundation.absorbing_length_m=10.0",
            "run.time_step_s=5e-5",
            "run.start_position_m=20.0",
            "run.run_distance_m=20.0",
            "evaluation.window_start_m=20.0",
            "evaluation.window_end_m=40.0",
            "evaluation.start_time_s=0.05",
            "output.observation_points_m=[30.0]",
        ]
        .map(String::from)
        .to_vec();
        sets.push(format!("ground.config=\"{}\"", ground.display()));
        sets.push(format!(
            "ground.cache_dir=\"{}\"",
            dir.join("cache").display()
        ));
        let extra = if building {
            ",building_correction_csv=\"house.csv\""
        } else {
            ""
        };
        sets.push(format!(
            "ground.receivers=[{{name=\"r\",across_m=10.0,along_m=30.0{extra}}}]"
        ));
        let (sc, _) = trackdyn::scenario::load(None, &sets).unwrap();
        let stop = std::sync::atomic::AtomicBool::new(false);
        let r = trackdyn::run::execute(&sc, &dir, &stop, &mut |_, _| {}).unwrap();
        r.receivers.unwrap().receivers.remove(0)
    };
    let (bare, house) = (run(false), run(true));
    assert!(house.building_correction && !bare.building_correction);
    for (b, (x, y)) in bare.velocity_db.iter().zip(&house.velocity_db).enumerate() {
        assert!((y - x - 6.0).abs() < 0.05, "band {b}: {x} and {y}");
    }
    let d_vlz = house.vlz_db.unwrap() - bare.vlz_db.unwrap();
    let d_vdb = house.vdb.unwrap() - bare.vdb.unwrap();
    assert!(
        (d_vlz - 6.0).abs() < 0.05 && (d_vdb - 6.0).abs() < 0.05,
        "{d_vlz} {d_vdb}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
