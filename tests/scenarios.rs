//! The scenario layer and a full (shortened) run of the reference scenario.

use std::sync::atomic::AtomicBool;

use trackdyn::irregularity::Profile;
use trackdyn::scenario::{self, embedded, Severity};

#[test]
fn every_embedded_scenario_is_valid() {
    for (name, text) in embedded::ALL {
        let sc = scenario::parse(text, name, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(&sc.name, name);
        let errors: Vec<_> = scenario::validate(&sc)
            .into_iter()
            .filter(|f| f.severity == Severity::Error)
            .collect();
        assert!(errors.is_empty(), "{name}: {errors:?}");
    }
}

/// The default scenario file states every default: parsing it equals the built-in
/// defaults (so `trackdyn init` documents exactly what runs).
#[test]
fn default_file_equals_built_in_defaults() {
    let from_file =
        scenario::parse(embedded::get("paper-case3").unwrap(), "paper-case3", &[]).unwrap();
    let builtin = scenario::Scenario {
        name: from_file.name.clone(),
        description: from_file.description.clone(),
        ..Default::default()
    };
    assert_eq!(
        serde_json::to_value(&from_file).unwrap(),
        serde_json::to_value(&builtin).unwrap()
    );
}

#[test]
fn overrides_and_unknown_keys() {
    let t = embedded::get("paper-case3").unwrap();
    let sc = scenario::parse(
        t,
        "x",
        &["run.speed_km_h=250".into(), "consist.vehicles=2".into()],
    )
    .unwrap();
    assert_eq!(sc.run.speed_km_h, 250.0);
    assert_eq!(sc.consist.vehicles, 2);
    let e = scenario::parse(t, "x", &["run.sped_km_h=250".into()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("run") && e.contains("sped_km_h"), "{e}");
    let e = scenario::parse("[track]\nlength_m = \"long\"\n", "f.toml", &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("track.length_m"), "{e}");
}

/// The reference vehicle is statically determinate: every wheel carries
/// (Mc/4 + Mt/2 + Mw) g = 71.1225 kN whatever the track and the irregularity under it,
/// and the loads of an 8-car train sum to its weight (to Newton's tolerance, 1e-10).
#[test]
fn static_wheel_loads_sum_to_the_weight() {
    for (cars, irr) in [(1usize, "none"), (8, "random")] {
        let sc = scenario::parse(
            embedded::get("paper-case3").unwrap(),
            "x",
            &[
                format!("consist.vehicles={cars}"),
                format!("irregularity.kind=\"{irr}\""),
                "track.length_m=260".into(),
                "run.start_position_m=200".into(),
                "run.run_distance_m=1".into(),
            ],
        )
        .unwrap();
        let prep = trackdyn::run::Prepared::new(&sc, std::path::Path::new(".")).unwrap();
        let (consist, profile) = (&prep.consist, &prep.profile);
        let model = prep.model(&sc);
        let st = model.static_state(1e-10).unwrap();
        let w = consist.total_weight_n();
        let sum: f64 = st.wheel_load_n.iter().sum();
        assert!((sum - w).abs() / w < 1e-10, "sum {sum} weight {w}");
        for p in &st.wheel_load_n {
            assert!((p - 71122.5).abs() < 1e-3, "wheel load {p}");
        }
        if let Profile::Smooth = profile {
            // Under one car on smooth track all four wheels see about the same rail
            // displacement (within 5 %: the car's two bogies are 17 m apart).
            let r = &st.rail_displacement_m;
            let mean = r.iter().sum::<f64>() / r.len() as f64;
            assert!(r.iter().all(|x| (x - mean).abs() < 0.05 * mean));
        }
    }
}

/// A short run of the reference case: finite maxima, every Table 5 key, contact
/// converged, results physically ordered.
#[test]
fn short_reference_run() {
    let sc = scenario::parse(
        embedded::get("paper-case3").unwrap(),
        "x",
        &[
            "track.length_m=100".into(),
            "run.run_distance_m=20".into(),
            "evaluation.window_start_m=40".into(),
            "evaluation.window_end_m=70".into(),
            "output.observation_points_m=[55.0]".into(),
            "run.time_step_s=4e-5".into(),
        ],
    )
    .unwrap();
    let r = trackdyn::run::execute(
        &sc,
        std::path::Path::new("."),
        &AtomicBool::new(false),
        &mut |_, _| {},
    )
    .unwrap();
    let js = serde_json::to_value(&r.maxima).unwrap();
    for key in [
        "wheelset_acceleration_m_s2",
        "bogie_acceleration_m_s2",
        "car_body_acceleration_m_s2",
        "wheel_rail_force_kn",
        "rail_displacement_mm",
        "rail_acceleration_m_s2",
        "slab_acceleration_m_s2",
        "tunnel_acceleration_m_s2",
        "tunnel_vibration_level_db",
        "rail_positive_moment_kn_m",
        "rail_negative_moment_kn_m",
        "fastener_compression_kn",
        "fastener_tension_kn",
        "slab_positive_moment_kn_m_per_m",
        "slab_negative_moment_kn_m_per_m",
        "mat_compressive_stress_mpa",
        "mat_compression_mm",
    ] {
        let v = js[key].as_f64().unwrap_or_else(|| panic!("{key} missing"));
        assert!(v.is_finite() && v > 0.0, "{key} = {v}");
    }
    let m = &r.maxima;
    // Orders that the physics guarantees: the dynamic wheel force exceeds the static
    // load on an irregular track; accelerations fall from rail to slab to tunnel and
    // from wheelset to bogie to car body; the vibration level is 20 log10(a / 1e-6).
    assert!(m.wheel_rail_force_kn > 71.1);
    assert!(
        m.rail_acceleration_m_s2 > m.slab_acceleration_m_s2
            && m.slab_acceleration_m_s2 > m.tunnel_acceleration_m_s2
    );
    assert!(
        m.wheelset_acceleration_m_s2 > m.bogie_acceleration_m_s2
            && m.bogie_acceleration_m_s2 > m.car_body_acceleration_m_s2
    );
    assert!(
        (m.tunnel_vibration_level_db - 20.0 * (m.tunnel_acceleration_m_s2 / 1e-6).log10()).abs()
            < 1e-9
    );
    assert!(r.solver.contact_iterations_max >= 1 && r.solver.contact_iterations_max <= 50);
    let (h, rows) = r.timeseries.as_ref().unwrap();
    assert_eq!(rows.len() % h.len(), 0);
}

/// A profile file (x_m,z_m) holding the same harmonic as `kind = "harmonic"` gives the
/// same run: maxima within 0.5 % (126 samples a wavelength; Catmull–Rom error ~1e-6 of
/// the amplitude, the rest is the peak sampling of accelerations). A malformed file is
/// an input error naming the line and column.
#[test]
fn profile_file_equals_harmonic() {
    let dir = std::env::temp_dir().join(format!("trackdyn-profile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (amp, lam, len) = (0.1e-3, 0.63, 100.0);
    let mut s = String::from("x_m,z_m\n");
    let dx = 0.005;
    for i in 0..=((len / dx) as usize) {
        let x = i as f64 * dx;
        s.push_str(&format!(
            "{x:.6},{:.12e}\n",
            amp * (2.0 * std::f64::consts::PI * x / lam).cos()
        ));
    }
    std::fs::write(dir.join("p.csv"), s).unwrap();
    let common = [
        "track.length_m=100".to_string(),
        "run.run_distance_m=20".into(),
        "evaluation.window_start_m=40".into(),
        "evaluation.window_end_m=70".into(),
        "run.time_step_s=4e-5".into(),
        "output.timeseries=false".into(),
    ];
    let run = |irr: String| {
        let mut sets = common.to_vec();
        sets.push(irr);
        let sc = scenario::parse(embedded::get("paper-case3").unwrap(), "x", &sets).unwrap();
        trackdyn::run::execute(&sc, &dir, &AtomicBool::new(false), &mut |_, _| {})
    };
    let a = run(format!(
        "irregularity={{kind=\"harmonic\", amplitude_mm=0.1, wavelength_m={lam}}}"
    ))
    .unwrap();
    let b = run("irregularity={kind=\"profile\", file=\"p.csv\"}".into()).unwrap();
    let (ja, jb) = (
        serde_json::to_value(&a.maxima).unwrap(),
        serde_json::to_value(&b.maxima).unwrap(),
    );
    for (k, va) in ja.as_object().unwrap() {
        let (va, vb) = (va.as_f64().unwrap(), jb[k].as_f64().unwrap());
        assert!(
            (va - vb).abs() <= 0.005 * va.abs(),
            "{k}: harmonic {va}, file {vb}"
        );
    }
    std::fs::write(dir.join("bad.csv"), "x_m,z_m\n0.0,0.0\n0.005,abc\n").unwrap();
    let e = run("irregularity={kind=\"profile\", file=\"bad.csv\"}".into())
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("irregularity.file") && e.contains("line 3") && e.contains("column 2"),
        "{e}"
    );
    let e = run("irregularity={kind=\"profile\", file=\"missing.csv\"}".into())
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("irregularity.file") && e.contains("cannot read"),
        "{e}"
    );
}
