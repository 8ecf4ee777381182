//! `trackdyn calibrate-foundation`: the stiffness it writes reproduces the 3D model's
//! tunnel settlement in the 2D model; its files; its boundary conditions; bad input.

use std::process::Command;

use trackdyn::foundation3d::model::Component;
use trackdyn::foundation3d::solver::calibration::{tunnel_max_2d, Prepared3d};
use trackdyn::scenario::foundation3d::{parse, Foundation3dFile, TEMPLATE};

fn trackdyn() -> Command {
    Command::new(env!("CARGO_BIN_EXE_trackdyn"))
}

fn tmpdir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("trackdyn-cal-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A coarse model: a few seconds in a debug build.
const COARSE: &[&str] = &[
    "--set",
    "mesh.angular_elements=12",
    "--set",
    "mesh.soil_radial_elements=5",
    "--set",
    "mesh.shortest_wavelength_m=5.0",
    "--set",
    "model.length_m=200.0",
    "--set",
    "model.positions=2",
    "--set",
    "output.vtk_spacing_m=25.0",
];

fn coarse_file() -> Foundation3dFile {
    let sets: Vec<String> = COARSE.chunks(2).map(|c| c[1].to_string()).collect();
    parse(TEMPLATE, "template", &sets).unwrap()
}

/// `calibrate-foundation` of the coarse model into `out` with `extra` arguments: it
/// must succeed; its standard output and calibration.json.
fn calibrate_coarse(
    out: &std::path::Path,
    extra: &[&std::ffi::OsStr],
) -> (String, serde_json::Value) {
    let o = trackdyn()
        .arg("calibrate-foundation")
        .args(COARSE)
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let j = serde_json::from_str(&std::fs::read_to_string(out.join("calibration.json")).unwrap())
        .unwrap();
    (stdout, j)
}

#[test]
fn the_stiffness_written_gives_the_3d_settlement_in_the_2d_model() {
    let out = tmpdir("run");
    let scen = out.join("calibrated.toml");
    let (stdout, j) = calibrate_coarse(&out, &["--write-scenario".as_ref(), scen.as_os_str()]);
    let k = j["stiffness_n_per_m2"].as_f64().unwrap();
    let w3 = j["settlement_3d_mm"].as_f64().unwrap() * 1e-3;
    assert!(j["relative_error"].as_f64().unwrap() < 1e-6);
    assert!((j["stiffness_whole_section_mpa"].as_f64().unwrap() - 2.0 * k / 1e6).abs() < 1e-9);
    let line = j["scenario_line"].as_str().unwrap();
    assert!(stdout.contains(line), "{stdout}");
    for f in [
        "tunnel-settlement.csv",
        "tunnel-settlement.png",
        "tunnel-settlement.svg",
        "foundation-3d.vtu",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // The written scenario carries the stiffness; with it the 2D model's maximum tunnel
    // settlement under the same train is the 3D model's, to the printed precision.
    let (sc, _) = trackdyn::scenario::load(Some(scen.to_str().unwrap()), &[]).unwrap();
    let k_written = sc.track.foundation.stiffness_n_per_m2;
    assert!((k_written / k - 1.0).abs() < 1e-12);
    let pasted: f64 = line.rsplit('=').next().unwrap().trim().parse().unwrap();
    assert!((pasted / k - 1.0).abs() < 1e-6);
    let spec = sc.track_spec();
    let consist = trackdyn::run::consist(&sc);
    let offs: Vec<f64> = consist.wheel_offsets().iter().map(|w| w.2).collect();
    let c = offs.iter().sum::<f64>() / offs.len() as f64;
    let p = trackdyn::analysis::coupled::mean_wheel_load(&consist);
    let s = spec.fastener.spacing_m;
    let xf =
        spec.fastener.first_m + ((0.5 * spec.length_m - spec.fastener.first_m) / s).round() * s;
    let sets: Vec<Vec<(f64, f64)>> = [0.0, 0.5 * s]
        .iter()
        .map(|d| offs.iter().map(|o| (xf + d + o - c, p)).collect())
        .collect();
    let (w2, _, _) = tunnel_max_2d(&spec, &sets).unwrap();
    assert!((w2 / w3 - 1.0).abs() < 1e-6, "2D {w2:e} m, 3D {w3:e} m");
    // the VTU holds a point per section node and plane
    let nodes = j["mesh"]["section_nodes"].as_u64().unwrap() as usize;
    let vtu = std::fs::read_to_string(out.join("foundation-3d.vtu")).unwrap();
    let planes = (200.0f64 / 25.0).round() as usize + 1;
    assert!(
        vtu.contains(&format!("NumberOfPoints=\"{}\"", nodes * planes)),
        "{}",
        &vtu[..400.min(vtu.len())]
    );
    // and reads back as an unstructured grid (vtkio's XML reader)
    let back = vtkio::Vtk::import(out.join("foundation-3d.vtu")).expect("a readable .vtu");
    match back.data {
        vtkio::model::DataSet::UnstructuredGrid { pieces, .. } => assert_eq!(pieces.len(), 1),
        other => panic!("not an unstructured grid: {other:?}"),
    }
    // a second run into the same directory is refused without --force
    let o = trackdyn()
        .arg("calibrate-foundation")
        .args(COARSE)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&out);
}

/// The 2D model's settlement moves in steps as its foundation stiffness grows: the
/// stiffness shares a diagonal entry of K with the tunnel's far larger bending
/// stiffness. `foundation_resolution` predicts the step from the assembled K; over a
/// range of three steps of k the settlement must change in jumps, the largest no more
/// than the predicted step and more than a tenth of it (the settlement is about
/// proportional to k^-1/4 to k^-1, so a step of k moves it by 0.25 to 1 step).
#[test]
fn the_settlement_moves_in_the_steps_the_resolution_predicts() {
    use trackdyn::foundation3d::solver::calibration::foundation_resolution;
    let (sc, _) = trackdyn::scenario::load(Some("paper-case3"), &[]).unwrap();
    let mut spec = sc.track_spec();
    let sets = vec![vec![(100.0, 70_000.0), (102.5, 70_000.0)]];
    for k0 in [4.4e5, 2.6e7] {
        let rho = foundation_resolution(&spec, k0).unwrap();
        let (mut last, mut jumps, mut largest) = (f64::NAN, 0, 0.0f64);
        for i in 0..=150 {
            spec.foundation.stiffness_n_per_m2 = k0 * (1.0 + 3.0 * rho * i as f64 / 150.0);
            let (w, _, _) = tunnel_max_2d(&spec, &sets).unwrap();
            if last.is_finite() {
                let d = (w / last - 1.0).abs();
                if d > 1e-3 * rho {
                    jumps += 1;
                    largest = largest.max(d);
                }
            }
            last = w;
        }
        assert!(
            jumps >= 2,
            "k = {k0:e}: {jumps} jumps over three steps of {rho:e}"
        );
        assert!(
            largest <= rho && largest > 0.1 * rho,
            "k = {k0:e}: largest jump {largest:e}, resolution {rho:e}"
        );
    }
}

/// A soft soil (1 MPa): the model cannot match the 3D settlement to 1e-6, and the
/// calibration matches it to its resolution and says so.
#[test]
fn a_soft_soil_is_calibrated_to_the_models_resolution() {
    let out = tmpdir("soft");
    let (stdout, j) = calibrate_coarse(
        &out,
        &[
            "--set".as_ref(),
            "soil.youngs_modulus_mpa=1".as_ref(),
            "--set".as_ref(),
            "output.vtk=false".as_ref(),
        ],
    );
    let (e, rho) = (
        j["relative_error"].as_f64().unwrap(),
        j["resolution"].as_f64().unwrap(),
    );
    assert!(rho > 1e-5 && rho < 1e-3, "resolution {rho:e}");
    assert!(
        e <= rho,
        "relative error {e:e} above the resolution {rho:e}"
    );
    assert!(
        stdout.contains("its foundation stiffness resolved to"),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_input_exits_2_naming_the_file_line_and_key() {
    let out = tmpdir("bad");
    std::fs::create_dir_all(&out).unwrap();
    let cfg = out.join("model.toml");
    let with_file = |text: &str| {
        std::fs::write(&cfg, text).unwrap();
        let o = trackdyn()
            .arg("calibrate-foundation")
            .arg(&cfg)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{err}");
        err
    };
    let err = with_file("[soil]\ncover_m = 10.0\npoison_ratio = 0.3\n");
    assert!(
        err.contains("model.toml:3")
            && err.contains("poison_ratio")
            && err.contains("poisson_ratio"),
        "{err}"
    );
    let err = with_file("[fill]\nthickness_m = 7.0\n");
    assert!(err.contains("fill.thickness_m = 7"), "{err}");
    let err = with_file("[soil]\npoisson_ratio = 0.5\n");
    assert!(
        err.contains("model.toml:2") && err.contains("soil.poisson_ratio = 0.5"),
        "{err}"
    );
    // sizes that would exhaust the memory before any estimate could be made
    for (text, what) in [
        (
            "[model]\npositions = 100000\n",
            "model.positions = 100000: must be 1 to 1000",
        ),
        (
            "[mesh]\nrefinement = 64\n",
            "mesh.refinement = 64: must be 1 to 16",
        ),
        (
            "[mesh]\nangular_elements = 5000\n",
            "mesh.angular_elements = 5000: must be 1 to 1000",
        ),
        (
            "[mesh]\nshortest_wavelength_m = 1e-6\n",
            "harmonics over the 300 m model",
        ),
        ("[output]\nvtk_spacing_m = 1e-6\n", "output.vtk_spacing_m"),
    ] {
        let err = with_file(text);
        assert!(err.contains(what), "{text}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    // a mesh that would not fit in the memory allowed is refused before it is factored
    let o = trackdyn()
        .arg("calibrate-foundation")
        .args(["--set", "output.max_memory_gib=0.001", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("GiB")
            && err.contains("mesh.refinement")
            && err.contains("mesh.shortest_wavelength_m"),
        "{err}"
    );
    // nothing that looks like a result was left
    assert!(!out.join("calibration.json").exists());
    // --init writes the commented default, which reads back as the defaults
    let init = out.join("init.toml");
    let o = trackdyn()
        .arg("calibrate-foundation")
        .arg("--init")
        .arg(&init)
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = std::fs::read_to_string(&init).unwrap();
    assert_eq!(
        parse(&text, "init.toml", &[]).unwrap(),
        Foundation3dFile::default()
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// The boundary conditions of the tunnel model: u_x = 0 on the centreline (symmetry)
/// and on the far side (rollers), everything fixed on the base, the ground free; along
/// the track u_z = 0 at both ends and the settlement is level there (the roller planes
/// are planes of symmetry); the fasteners carry the whole train.
#[test]
fn the_tunnel_model_has_its_documented_boundary_conditions() {
    let (sc, _) = trackdyn::scenario::load(None, &[]).unwrap();
    let file = coarse_file();
    let spec = file.model_spec(&sc);
    let prep = Prepared3d::new(&spec).unwrap();
    let m = &prep.mesh.clone();
    let fixed = |n: usize, c: Component| m.mesh.fixed.contains(&(n, c));
    let w = spec.section.block_half_width_m;
    let mut counts = [0; 4];
    for (i, p) in m.mesh.nodes.iter().enumerate() {
        if p[1] == m.base_y_m {
            counts[0] += 1;
            assert!(fixed(i, Component::X) && fixed(i, Component::Y) && fixed(i, Component::Z));
        } else if p[0] == 0.0 || p[0] == w {
            counts[1] += 1;
            assert!(fixed(i, Component::X) && !fixed(i, Component::Y) && !fixed(i, Component::Z));
        } else {
            assert!(!fixed(i, Component::X) && !fixed(i, Component::Y) && !fixed(i, Component::Z));
            if p[1] == m.ground_y_m {
                counts[2] += 1;
            }
        }
        if p[1] == m.ground_y_m {
            counts[3] += 1;
        }
    }
    assert!(counts.iter().all(|&c| c > 0), "{counts:?}");
    let solved = prep.solve(&|| {}).unwrap();
    let l = spec.length_m;
    let p = 7.0e4;
    let loads = [(0.5 * l - 1.25, p), (0.5 * l + 1.25, p)];
    let st = solved.static_loads(&loads).unwrap();
    let total: f64 = st.fastener_force_n.iter().sum();
    assert!(
        (total / (2.0 * p) - 1.0).abs() < 1e-9,
        "fasteners carry {total}"
    );
    let node = m.lining_nodes[m.lining_nodes.len() / 2];
    let scale = solved.settlement_along(&st, node, &[0.5 * l])[0].abs();
    for z in [0.0, l] {
        let uz = solved.displacement(&st, node, Component::Z, z);
        assert!(uz.abs() < 1e-12 * scale, "u_z at z = {z}: {uz:e}");
        let h = 1e-6;
        let inside = if z == 0.0 { h } else { l - h };
        let w0 = solved.settlement_along(&st, node, &[z])[0];
        let w1 = solved.settlement_along(&st, node, &[inside])[0];
        // typical slopes under the train are of order scale / 20 m
        assert!(((w1 - w0) / h).abs() < 1e-3 * scale, "slope at z = {z}");
    }
}

/// The harmonics are shared over the cores: one thread and two give the same numbers.
#[test]
fn one_thread_and_two_give_the_same_stiffness_bit_for_bit() {
    let mut results = vec![];
    for threads in ["1", "2"] {
        let out = tmpdir(&format!("threads{threads}"));
        let o = trackdyn()
            .env("RAYON_NUM_THREADS", threads)
            .arg("calibrate-foundation")
            .args(COARSE)
            .args(["--set", "output.vtk=false", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("calibration.json")).unwrap())
                .unwrap();
        results.push((
            j["stiffness_n_per_m2"].as_f64().unwrap().to_bits(),
            std::fs::read(out.join("tunnel-settlement.csv")).unwrap(),
        ));
        let _ = std::fs::remove_dir_all(&out);
    }
    assert!(results[0] == results[1]);
}
