//! Writing results so that they never lie: every file goes to a temporary name and is
//! renamed when complete; summary.json is written first as "incomplete" and replaced at
//! the end by the finished (or "failed") one.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::run::RunResult;
use crate::scenario::Scenario;

#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("output directory {0} already holds results; pass --force to overwrite")]
    Exists(String),
    #[error("cannot write {path}: {err}")]
    Io { path: String, err: std::io::Error },
}

/// Write `bytes` to `dir/name` through a temporary file and a rename
/// (`files::write_atomic`).
pub fn write_atomic(dir: &Path, name: &str, bytes: &[u8]) -> Result<(), OutputError> {
    crate::files::write_atomic(dir, name, bytes).map_err(|err| OutputError::Io {
        path: dir.join(name).display().to_string(),
        err,
    })
}

/// Prepare the output directory: refuse to overwrite results unless `force`.
pub fn prepare_dir(dir: &Path, force: bool) -> Result<(), OutputError> {
    if dir.join("summary.json").exists() && !force {
        return Err(OutputError::Exists(dir.display().to_string()));
    }
    std::fs::create_dir_all(dir).map_err(|err| OutputError::Io {
        path: dir.display().to_string(),
        err,
    })?;
    // Remove results of an earlier run so nothing stale looks current.
    for f in [
        "timeseries.csv",
        "envelope.csv",
        "irregularity.csv",
        "spectra.csv",
        "receivers.csv",
        "summary.json",
    ] {
        let _ = std::fs::remove_file(dir.join(f));
    }
    Ok(())
}

#[derive(Serialize)]
pub struct Provenance<'a> {
    pub trackdyn_version: &'static str,
    pub scenario_name: &'a str,
    pub seed: Option<u64>,
}

pub fn provenance(sc: &Scenario) -> Provenance<'_> {
    let seed = match &sc.irregularity {
        crate::scenario::IrregularitySection::Random { seed, .. } => Some(*seed),
        _ => None,
    };
    Provenance {
        trackdyn_version: env!("CARGO_PKG_VERSION"),
        scenario_name: &sc.name,
        seed,
    }
}

/// A summary for a run that did not finish.
pub fn write_status(
    dir: &Path,
    sc: &Scenario,
    status: &str,
    reason: &str,
    time_reached_s: Option<f64>,
) -> Result<(), OutputError> {
    let v = serde_json::json!({
        "status": status,
        "reason": reason,
        "time_reached_s": time_reached_s,
        "provenance": provenance(sc),
        "scenario": sc,
    });
    write_atomic(
        dir,
        "summary.json",
        serde_json::to_string_pretty(&v).expect("json").as_bytes(),
    )
}

pub fn summary_json(sc: &Scenario, r: &RunResult) -> serde_json::Value {
    let mut v = serde_json::json!({
        "status": "complete",
        "provenance": provenance(sc),
        "maxima": r.maxima,
        "static": r.statics,
        "solver": r.solver,
        "contact_loss": r.contact_loss,
        "contact_filter": r.contact_filter,
        "assessment": r.assessment.as_ref().map(assessment_json),
        "warnings": r.warnings,
        "scenario": sc,
    });
    if let Some(g) = &r.receivers {
        v["receivers"] = serde_json::to_value(g).expect("json");
    }
    if let Some(f) = &r.foundation {
        v["foundation_from_ground"] = serde_json::to_value(f).expect("json");
    }
    if !r.defects.is_empty() {
        v["defects"] = serde_json::to_value(&r.defects).expect("json");
    }
    let flats = sc.wheel_flats();
    if !flats.is_empty() {
        // The geometry each flat has (a sharp flat's depth follows from its length).
        v["wheel_flats"] = flats
            .iter()
            .map(|(i, f)| {
                serde_json::json!({
                    "defect": i,
                    "wheel": f.wheel + 1,
                    "shape": f.shape,
                    "length_mm": f.length_m * 1e3,
                    "depth_mm": f.depth_m * 1e3,
                    "period_m": f.period_m(),
                })
            })
            .collect();
    }
    v
}

/// The weighted levels of a run as summary.json holds them, point by point.
pub fn assessment_json(a: &crate::run::Assessment) -> serde_json::Value {
    let mut points: Vec<serde_json::Value> = Vec::new();
    for (x, q, l) in &a.points {
        if points.last().and_then(|p| p["x_m"].as_f64()) != Some(*x) {
            points.push(serde_json::json!({ "x_m": x }));
        }
        let p = points.last_mut().expect("a point");
        p[*q] = serde_json::to_value(l.weighted).expect("json");
    }
    let bands: Vec<f64> = a
        .points
        .first()
        .map(|(_, _, l)| l.bands.iter().map(|b| b.nominal_hz()).collect())
        .unwrap_or_default();
    serde_json::json!({
        "reference_m_s2": crate::assess::REFERENCE_M_S2,
        "sampling_hz": a.sampling_hz,
        "running_rms_window_s": a.window_s,
        "record_s": a.record_s,
        "bands_hz": bands,
        "wall_time_s": a.wall_time_s,
        "points": points,
    })
}

/// The tunnel's weighted levels at each observation point, one line each, for the
/// terminal.
pub fn assessment_lines(a: &crate::run::Assessment) -> String {
    use crate::format::result;
    let mut s = String::new();
    for (x, q, l) in a.points.iter().filter(|p| p.1 == "tunnel") {
        let w = &l.weighted;
        let opt = |v: Option<f64>| v.map(result).unwrap_or_else(|| "-".into());
        s.push_str(&format!(
            "{q} at {} m, dB re 1e-6 m/s^2: VAL {}, VLz (Wk) {}, VLz (ISO 2631:1985) {}, peak {} (running RMS over {} s; bands in spectra.csv)\n",
            crate::format::input(*x),
            opt(w.val_db),
            result(w.vlz_wk_db),
            opt(w.vlz_iso2631_1985_db),
            result(w.peak_level_db),
            crate::format::input(a.window_s),
        ));
    }
    s
}

/// spectra.csv: the one-third-octave band levels of every beam at every point.
pub fn spectra_csv(a: &crate::run::Assessment) -> String {
    let mut s = String::from("x_m,quantity,band_hz,exact_centre_hz,rms_db,max_running_rms_db\n");
    for (x, q, l) in &a.points {
        for (i, b) in l.bands.iter().enumerate() {
            s.push_str(&format!(
                "{},{q},{},{:.6},{:.4},{:.4}\n",
                crate::format::input(*x),
                b.nominal_hz(),
                b.centre.0,
                l.rms_db[i],
                l.max_running_db[i]
            ));
        }
    }
    s
}

fn csv_bytes(header: &[String], rows: &[f64], ncol: usize) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::with_capacity(rows.len() * 12));
    w.write_record(header).expect("in-memory csv");
    let mut rec = Vec::with_capacity(ncol);
    for row in rows.chunks(ncol) {
        rec.clear();
        rec.extend(row.iter().map(|v| format!("{v:.9e}")));
        w.write_record(&rec).expect("in-memory csv");
    }
    w.into_inner().expect("in-memory csv")
}

/// The envelopes along the track as envelope.csv holds them: the column names (units
/// in the names) and the rows, node by node, flattened.
pub fn envelope_table(sc: &Scenario, r: &RunResult) -> (Vec<String>, Vec<f64>) {
    let e = &r.envelope;
    let header: Vec<String> = [
        "x_m",
        "rail_displacement_mm",
        "rail_acceleration_m_s2",
        "slab_acceleration_m_s2",
        "slab_positive_moment_kn_m_per_m",
        "slab_negative_moment_kn_m_per_m",
        "fastener_compression_kn",
        "fastener_tension_kn",
        "mat_compressive_stress_mpa",
        "tunnel_acceleration_m_s2",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let w = sc.track.slab.width_m;
    let mut rows = Vec::with_capacity(r.node_x.len() * header.len());
    for i in 0..r.node_x.len() {
        rows.extend_from_slice(&[
            r.node_x[i],
            e.rail_displacement[i] * 1e3,
            e.rail_acceleration[i],
            e.slab_acceleration[i],
            e.slab_moment_max[i] / 1e3 / w,
            e.slab_moment_min[i] / 1e3 / w,
            e.fastener_compression[i] / 1e3,
            e.fastener_tension[i] / 1e3,
            e.mat_stress[i] / 1e6,
            e.tunnel_acceleration[i],
        ]);
    }
    (header, rows)
}

/// Write every result file, summary.json last.
pub fn write_results(
    dir: &Path,
    sc: &Scenario,
    r: &RunResult,
) -> Result<Vec<PathBuf>, OutputError> {
    let mut written = Vec::new();
    if let Some((h, rows)) = &r.timeseries {
        write_atomic(dir, "timeseries.csv", &csv_bytes(h, rows, h.len()))?;
        written.push(dir.join("timeseries.csv"));
    }
    if sc.output.envelopes {
        let (header, rows) = envelope_table(sc, r);
        write_atomic(
            dir,
            "envelope.csv",
            &csv_bytes(&header, &rows, header.len()),
        )?;
        written.push(dir.join("envelope.csv"));
    }
    if let Some(a) = &r.assessment {
        write_atomic(dir, "spectra.csv", spectra_csv(a).as_bytes())?;
        written.push(dir.join("spectra.csv"));
    }
    if let Some(g) = &r.receivers {
        let csv = crate::propagation::predict::receivers_csv(g);
        write_atomic(dir, "receivers.csv", csv.as_bytes())?;
        written.push(dir.join("receivers.csv"));
    }
    if let Some((dx, z)) = &r.profile {
        let mut s = String::with_capacity(z.len() * 30);
        s.push_str("x_m,z_m\n");
        for (i, v) in z.iter().enumerate() {
            s.push_str(&format!("{:.6},{:.9e}\n", i as f64 * dx, v));
        }
        write_atomic(dir, "irregularity.csv", s.as_bytes())?;
        written.push(dir.join("irregularity.csv"));
    }
    let js = serde_json::to_string_pretty(&summary_json(sc, r)).expect("json");
    write_atomic(dir, "summary.json", js.as_bytes())?;
    written.push(dir.join("summary.json"));
    Ok(written)
}

/// The maxima as an aligned table with units, for the terminal.
pub fn maxima_table(r: &RunResult) -> String {
    let m = &r.maxima;
    let rows: [(&str, &str, f64); 17] = [
        (
            "Wheelset acceleration",
            "m/s^2",
            m.wheelset_acceleration_m_s2,
        ),
        ("Bogie acceleration", "m/s^2", m.bogie_acceleration_m_s2),
        (
            "Car body acceleration",
            "m/s^2",
            m.car_body_acceleration_m_s2,
        ),
        ("Wheel-rail force", "kN", m.wheel_rail_force_kn),
        ("Rail displacement", "mm", m.rail_displacement_mm),
        ("Rail acceleration", "m/s^2", m.rail_acceleration_m_s2),
        ("Slab acceleration", "m/s^2", m.slab_acceleration_m_s2),
        ("Tunnel acceleration", "m/s^2", m.tunnel_acceleration_m_s2),
        ("Tunnel vibration level", "dB", m.tunnel_vibration_level_db),
        ("Rail positive moment", "kN m", m.rail_positive_moment_kn_m),
        ("Rail negative moment", "kN m", m.rail_negative_moment_kn_m),
        ("Fastener compression", "kN", m.fastener_compression_kn),
        ("Fastener tension", "kN", m.fastener_tension_kn),
        (
            "Slab positive moment",
            "kN m/m",
            m.slab_positive_moment_kn_m_per_m,
        ),
        (
            "Slab negative moment",
            "kN m/m",
            m.slab_negative_moment_kn_m_per_m,
        ),
        (
            "Mat compressive stress",
            "MPa",
            m.mat_compressive_stress_mpa,
        ),
        ("Mat compression", "mm", m.mat_compression_mm),
    ];
    let mut s = String::new();
    s.push_str(&format!(
        "{:<26} {:>8} {:>12}\n",
        "maximum", "unit", "value"
    ));
    for (n, u, v) in rows {
        s.push_str(&format!(
            "{n:<26} {u:>8} {:>12}\n",
            crate::format::result(v)
        ));
    }
    s
}
