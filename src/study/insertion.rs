//! Insertion loss against the reference case: band by band and on the single-number
//! levels (VAL, VLz), at every observation point and beam, from the runs' spectra.csv
//! and summary.json; with the insertion loss the tunnel transfer receptances predict
//! (reference track over case track) beside it. Sample k of a case is paired with
//! sample k of the reference (the same seed offset: common random numbers), or with
//! the reference's only sample. A case whose irregularity is not the reference's (a
//! smooth track against a random one) gets no insertion loss, only the reason.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use super::{Job, StudyError, StudyResult};
use crate::analysis::receptance;
use crate::assess::Band;
use crate::format;
use crate::scenario::Scenario;
use crate::track::TrackModel;
use crate::units::FrequencyHz;

use super::table::{cell, Stats};

/// The single-number levels of summary.json, with their names in the tables.
pub const MEASURES: [(&str, &str); 4] = [
    ("val_db", "VAL"),
    ("vlz_wk_db", "VLz (Wk)"),
    ("vlz_iso2631_1985_db", "VLz (ISO 2631:1985)"),
    ("vdb", "VdB"),
];

/// The quantity of a receiver's rows: "ground <name>" (its x_m the receiver's place
/// along the track).
pub fn receiver_quantity(name: &str) -> String {
    format!("ground {name}")
}

/// The levels of one run, read back from its files: per (x, beam) the band levels
/// (nominal centre, RMS dB) and the single-number levels.
#[derive(Clone, Debug, Default)]
pub struct RunLevels {
    pub bands: BTreeMap<(String, String), Vec<(f64, f64)>>,
    pub single: BTreeMap<(String, String), BTreeMap<String, f64>>,
}

/// Read spectra.csv and the assessment of summary.json in `dir` (None: the run made
/// no assessment).
pub fn read_run(dir: &Path) -> Result<Option<RunLevels>, StudyError> {
    let io = |p: &Path, e: String| StudyError::Io(format!("error: reading {}: {e}", p.display()));
    let spectra = dir.join("spectra.csv");
    if !spectra.exists() {
        return Ok(None);
    }
    let mut out = RunLevels::default();
    let mut rd = csv::Reader::from_path(&spectra).map_err(|e| io(&spectra, e.to_string()))?;
    for rec in rd.records() {
        let rec = rec.map_err(|e| io(&spectra, e.to_string()))?;
        let f = |i: usize| rec.get(i).unwrap_or("").trim().to_string();
        let num = |i: usize| f(i).parse::<f64>().map_err(|e| io(&spectra, e.to_string()));
        out.bands
            .entry((f(0), f(1)))
            .or_default()
            .push((num(2)?, num(4)?));
    }
    let summary = dir.join("summary.json");
    let text = std::fs::read_to_string(&summary).map_err(|e| io(&summary, e.to_string()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| io(&summary, e.to_string()))?;
    // the receivers in the ground: their velocity bands (RMS over the record) and
    // VLz, VdB
    let receivers = dir.join("receivers.csv");
    if receivers.exists() {
        let mut rd =
            csv::Reader::from_path(&receivers).map_err(|e| io(&receivers, e.to_string()))?;
        for rec in rd.records() {
            let rec = rec.map_err(|e| io(&receivers, e.to_string()))?;
            let f = |i: usize| rec.get(i).unwrap_or("").trim().to_string();
            let num = |i: usize| {
                f(i).parse::<f64>()
                    .map_err(|e| io(&receivers, e.to_string()))
            };
            let x = format::input(num(2)?);
            out.bands
                .entry((x, receiver_quantity(&f(0))))
                .or_default()
                .push((num(4)?, num(8)?));
        }
        for r in v["receivers"]["receivers"].as_array().into_iter().flatten() {
            let x = r["along_m"].as_f64().map(format::input).unwrap_or_default();
            let name = r["name"].as_str().unwrap_or_default();
            let mut m = BTreeMap::new();
            for (k, key) in [("vlz_db", "vlz_iso2631_1985_db"), ("vdb", "vdb")] {
                if let Some(l) = r[k].as_f64() {
                    m.insert(key.to_string(), l);
                }
            }
            out.single.insert((x, receiver_quantity(name)), m);
        }
    }
    for p in v["assessment"]["points"].as_array().into_iter().flatten() {
        let x = p["x_m"].as_f64().map(format::input).unwrap_or_default();
        for q in ["rail", "slab", "tunnel"] {
            let mut m = BTreeMap::new();
            for (key, _) in MEASURES {
                if let Some(l) = p[q][key].as_f64() {
                    m.insert(key.to_string(), l);
                }
            }
            out.single.insert((x.clone(), q.to_string()), m);
        }
    }
    Ok(Some(out))
}

/// Why a case gets no insertion loss against the reference, if it does not.
pub fn incomparable(case: &Scenario, reference: &Scenario) -> Option<String> {
    let strip = |s: &Scenario| {
        let mut v = serde_json::to_value(&s.irregularity).unwrap_or_default();
        if let Some(o) = v.as_object_mut() {
            o.remove("seed");
        }
        v
    };
    if strip(case) == strip(reference) {
        return None;
    }
    let kind = |s: &Scenario| {
        serde_json::to_value(&s.irregularity).unwrap_or_default()["kind"]
            .as_str()
            .unwrap_or("?")
            .to_string()
    };
    let (a, b) = (kind(case), kind(reference));
    Some(if a == b {
        format!("its {a} irregularity differs from the reference's (spectra or parameters): not like for like")
    } else {
        let name = |k: &str| match k {
            "none" => "a smooth track".to_string(),
            k => format!("a {k} irregularity"),
        };
        format!(
            "{} against {} of the reference: not like for like",
            name(&a),
            name(&b)
        )
    })
}

/// The insertion loss of one measure (a band or a single number) at one point and beam.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub x_m: String,
    pub quantity: String,
    /// "band" or a key of MEASURES.
    pub measure: String,
    pub band_hz: Option<f64>,
    pub loss_db: Option<Stats>,
    /// From the tunnel transfer receptances (tunnel bands only).
    pub predicted_db: Option<f64>,
}

#[derive(Clone, Debug, Serialize)]
pub struct CaseLoss {
    pub case: String,
    /// Why the case has no insertion loss, if it has none.
    pub note: Option<String>,
    pub rows: Vec<Row>,
}

/// The band mean square of |values|² over the grid points inside each band.
fn band_mean_square(freqs: &[FrequencyHz], values: &[faer::c64], band: &Band) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0);
    for (f, v) in freqs.iter().zip(values) {
        if f.0 >= band.lower.0 && f.0 < band.upper.0 {
            s += v.norm_sqr();
            n += 1;
        }
    }
    (n > 0).then(|| s / n as f64)
}

/// The tunnel transfer receptance of a scenario's track, band by band (mean square
/// over 50 frequencies a decade, five a band), for a force on the rail at the fastener
/// nearest x.
fn tunnel_band_transfer(sc: &Scenario, x: f64, bands: &[Band]) -> Result<Vec<f64>, StudyError> {
    let track = TrackModel::build(&sc.track_spec())
        .map_err(|e| StudyError::Invalid(format!("error: {e}")))?;
    let (xf, _) = receptance::load_positions(&track, x);
    let (lo, hi) = match (bands.first(), bands.last()) {
        (Some(a), Some(b)) => (a.lower, b.upper),
        _ => return Ok(Vec::new()),
    };
    let freqs = receptance::log_grid(lo, hi, 50);
    let r = receptance::receptances(&track, &[xf], &freqs)
        .map_err(|e| StudyError::Io(format!("error: {e}")))?;
    Ok(bands
        .iter()
        .map(|b| band_mean_square(&freqs, &r[0].values[2], b).unwrap_or(f64::NAN))
        .collect())
}

/// The insertion losses of every case against the reference case.
pub fn insertion_losses(
    r: &StudyResult,
    jobs: &[Job],
) -> Result<Option<Vec<CaseLoss>>, StudyError> {
    let spec = &r.spec;
    let Some(ri) = spec.cases.iter().position(|c| c.name == spec.reference) else {
        return Ok(None);
    };
    let runs_of = |ci: usize| -> Result<Vec<(usize, RunLevels)>, StudyError> {
        let mut v = Vec::new();
        for j in jobs.iter().filter(|j| j.case == ci) {
            if let Some(l) = read_run(&j.dir)? {
                v.push((j.sample, l));
            }
        }
        v.sort_by_key(|x| x.0);
        Ok(v)
    };
    let refs = runs_of(ri)?;
    let Some((_, ref0)) = refs.first() else {
        return Ok(None);
    };
    let ref_job = jobs.iter().find(|j| j.case == ri).expect("a reference job");
    // The predicted insertion loss: the tunnel at the first observation point.
    let x0 = ref_job
        .scenario
        .output
        .observation_points_m
        .first()
        .copied();
    let tunnel_key = x0.map(|x| (format::input(x), "tunnel".to_string()));
    let pred_bands: Vec<Band> = tunnel_key
        .as_ref()
        .and_then(|k| ref0.bands.get(k))
        .map(|v| {
            v.iter()
                .filter_map(|(f, _)| Band::at(FrequencyHz(*f)).ok())
                .collect()
        })
        .unwrap_or_default();
    let ref_transfer = match x0 {
        Some(x) if !pred_bands.is_empty() => {
            Some(tunnel_band_transfer(&ref_job.scenario, x, &pred_bands)?)
        }
        _ => None,
    };
    let mut out = Vec::new();
    for (ci, c) in spec.cases.iter().enumerate() {
        let job = jobs.iter().find(|j| j.case == ci).expect("a job a case");
        let note = incomparable(&job.scenario, &ref_job.scenario);
        let runs = if note.is_none() {
            runs_of(ci)?
        } else {
            Vec::new()
        };
        let predicted: Option<Vec<f64>> = match (&ref_transfer, x0) {
            (Some(rt), Some(_)) if ci == ri => Some(vec![0.0; rt.len()]),
            (Some(rt), Some(x)) => {
                let t = tunnel_band_transfer(&job.scenario, x, &pred_bands)?;
                Some(
                    rt.iter()
                        .zip(&t)
                        .map(|(a, b)| 10.0 * (a / b).log10())
                        .collect(),
                )
            }
            _ => None,
        };
        let pair = |k: usize| -> &RunLevels {
            refs.iter()
                .find(|(rk, _)| *rk == k)
                .map(|x| &x.1)
                .unwrap_or(ref0)
        };
        let mut rows = Vec::new();
        for (key, ref_bands) in &ref0.bands {
            for (bi, (f, _)) in ref_bands.iter().enumerate() {
                let v: Vec<f64> = runs
                    .iter()
                    .filter_map(|(k, l)| {
                        let mine = l.bands.get(key)?.iter().find(|b| b.0 == *f)?.1;
                        let theirs = pair(*k).bands.get(key)?.iter().find(|b| b.0 == *f)?.1;
                        Some(theirs - mine)
                    })
                    .collect();
                let predicted_db = (Some(key) == tunnel_key.as_ref())
                    .then(|| predicted.as_ref().and_then(|p| p.get(bi).copied()))
                    .flatten();
                rows.push(Row {
                    x_m: key.0.clone(),
                    quantity: key.1.clone(),
                    measure: "band".into(),
                    band_hz: Some(*f),
                    loss_db: (!v.is_empty()).then(|| Stats::of(&v)),
                    predicted_db,
                });
            }
            for (m, _) in MEASURES {
                if ref0.single.get(key).and_then(|l| l.get(m)).is_none() {
                    continue; // a measure this point does not have (VdB of a beam)
                }
                let v: Vec<f64> = runs
                    .iter()
                    .filter_map(|(k, l)| {
                        Some(pair(*k).single.get(key)?.get(m)? - l.single.get(key)?.get(m)?)
                    })
                    .collect();
                rows.push(Row {
                    x_m: key.0.clone(),
                    quantity: key.1.clone(),
                    measure: m.into(),
                    band_hz: None,
                    loss_db: (!v.is_empty()).then(|| Stats::of(&v)),
                    predicted_db: None,
                });
            }
        }
        out.push(CaseLoss {
            case: c.name.clone(),
            note,
            rows,
        });
    }
    Ok(Some(out))
}

/// insertion_loss.csv: one row a case, point, beam and measure.
pub fn csv(losses: &[CaseLoss]) -> String {
    let mut s = String::from(
        "case,x_m,quantity,measure,band_hz,loss_mean_db,loss_sd_db,loss_min_db,loss_max_db,samples,predicted_loss_db,note\n",
    );
    for c in losses {
        for r in &c.rows {
            let band = r.band_hz.map(|f| f.to_string()).unwrap_or_default();
            let st = match &r.loss_db {
                Some(st) => format!(
                    "{:.4},{:.4},{:.4},{:.4},{}",
                    st.mean, st.sd, st.min, st.max, st.n
                ),
                None => ",,,,0".into(),
            };
            let pred = r
                .predicted_db
                .map(|p| format!("{p:.4}"))
                .unwrap_or_default();
            let note = c.note.as_deref().unwrap_or("").replace('"', "'");
            s.push_str(&format!(
                "{},{},{},{},{band},{st},{pred},\"{note}\"\n",
                c.case, r.x_m, r.quantity, r.measure
            ));
        }
    }
    s
}

/// insertion_loss.md: the tunnel at the first observation point, single numbers and
/// bands, one column a case; a dash (with the reason below) where there is none.
pub fn markdown(r: &StudyResult, losses: &[CaseLoss]) -> String {
    let reference = &r.spec.reference;
    let first = losses
        .iter()
        .flat_map(|c| c.rows.iter())
        .find(|row| row.quantity == "tunnel")
        .map(|row| row.x_m.clone());
    let Some(x) = first else {
        return String::new();
    };
    let mut s = format!(
        "# Insertion loss against {reference}: tunnel at x = {x} m\n\n\
         Reference level minus case level, dB; with several seeds mean ± standard deviation \
         (min–max) over the seed pairs. Bands: RMS over the pass; single numbers: maximum \
         running RMS (docs/assessment.md). In brackets: the loss the tunnel transfer \
         receptances predict (reference track over case track, force on the rail above a \
         fastener).\n\n"
    );
    let cases: Vec<&CaseLoss> = losses.iter().filter(|c| c.case != *reference).collect();
    s.push_str("| Measure |");
    for c in &cases {
        s.push_str(&format!(" {} |", c.case));
    }
    s.push_str("\n|---|");
    for _ in &cases {
        s.push_str("---|");
    }
    s.push('\n');
    let tunnel_rows = |c: &CaseLoss| -> Vec<Row> {
        c.rows
            .iter()
            .filter(|row| row.quantity == "tunnel" && row.x_m == x)
            .cloned()
            .collect()
    };
    let mut lines: Vec<(String, Vec<String>)> = Vec::new();
    let all: Vec<Vec<Row>> = cases.iter().map(|c| tunnel_rows(c)).collect();
    let n = all.first().map(|v| v.len()).unwrap_or(0);
    let order: Vec<usize> = {
        let rows = all.first().cloned().unwrap_or_default();
        let mut singles: Vec<usize> = (0..n).filter(|&i| rows[i].band_hz.is_none()).collect();
        singles.extend((0..n).filter(|&i| rows[i].band_hz.is_some()));
        singles
    };
    for i in order {
        let label = match (&all[0][i].band_hz, all[0][i].measure.as_str()) {
            (Some(f), _) => format!("{f} Hz"),
            (None, m) => MEASURES
                .iter()
                .find(|(k, _)| *k == m)
                .map(|(_, l)| format!("**{l}**"))
                .unwrap_or_else(|| m.to_string()),
        };
        let cells = all
            .iter()
            .map(|rows| {
                let row = &rows[i];
                let l = row.loss_db.as_ref().map(cell).unwrap_or_else(|| "–".into());
                match row.predicted_db {
                    Some(p) => format!("{l} ({})", format::to_places(p, 1)),
                    None => l,
                }
            })
            .collect();
        lines.push((label, cells));
    }
    for (label, cells) in lines {
        s.push_str(&format!("| {label} |"));
        for c in cells {
            s.push_str(&format!(" {c} |"));
        }
        s.push('\n');
    }
    s.push_str(&receivers_markdown(reference, &x, &cases));
    let notes: Vec<String> = cases
        .iter()
        .filter_map(|c| c.note.as_ref().map(|n| format!("- {}: {n}.", c.case)))
        .collect();
    if !notes.is_empty() {
        s.push_str("\nNo insertion loss (–):\n\n");
        s.push_str(&notes.join("\n"));
        s.push('\n');
    }
    s
}

/// The insertion loss at the receivers in the ground beside that at the tunnel wall,
/// a table a case (none without receivers).
fn receivers_markdown(reference: &str, x: &str, cases: &[&CaseLoss]) -> String {
    let mut s = String::new();
    for c in cases.iter().filter(|c| c.note.is_none()) {
        let mut points: Vec<(String, String)> = vec![(x.to_string(), "tunnel".to_string())];
        for row in &c.rows {
            let k = (row.x_m.clone(), row.quantity.clone());
            if row.quantity.starts_with("ground ") && !points.contains(&k) {
                points.push(k);
            }
        }
        if points.len() == 1 {
            continue;
        }
        if s.is_empty() {
            s.push_str(&format!(
                "\n## At the receivers in the ground, beside the tunnel wall\n\n\
                 Reference ({reference}) level minus case level, dB, mean ± standard deviation \
                 (min–max) over the seed pairs: the tunnel's acceleration at x = {x} m (the 2D \
                 model's tunnel beam), and each receiver's vertical velocity (the ground \
                 model's path from the forces into the tunnel). Bands: RMS over the pass.\n"
            ));
        }
        s.push_str(&format!("\n### {}\n\n| Measure |", c.case));
        for (px, q) in &points {
            let name = q.strip_prefix("ground ").unwrap_or("tunnel wall");
            s.push_str(&format!(" {name} (x = {px} m) |"));
        }
        s.push_str("\n|---|");
        for _ in &points {
            s.push_str("---|");
        }
        s.push('\n');
        let find = |p: &(String, String), m: &str, f: Option<f64>| {
            c.rows
                .iter()
                .find(|r| r.x_m == p.0 && r.quantity == p.1 && r.measure == m && r.band_hz == f)
                .and_then(|r| r.loss_db.as_ref())
                .map(cell)
                .unwrap_or_else(|| "–".into())
        };
        for (m, label) in MEASURES
            .iter()
            .filter(|(m, _)| ["vlz_iso2631_1985_db", "vdb"].contains(m))
        {
            s.push_str(&format!("| **{label}** |"));
            for p in &points {
                s.push_str(&format!(" {} |", find(p, m, None)));
            }
            s.push('\n');
        }
        let bands: Vec<f64> = c
            .rows
            .iter()
            .filter(|r| r.quantity == points[1].1 && r.band_hz.is_some())
            .filter_map(|r| r.band_hz)
            .collect();
        for f in bands {
            s.push_str(&format!("| {f} Hz |"));
            for p in &points {
                s.push_str(&format!(" {} |", find(p, "band", Some(f))));
            }
            s.push('\n');
        }
    }
    s
}

/// The single-number insertion losses per case, point and beam, for study.json (the
/// band rows are in insertion_loss.csv).
pub fn single_numbers(losses: &[CaseLoss]) -> serde_json::Value {
    let cases: Vec<serde_json::Value> = losses
        .iter()
        .map(|c| {
            let rows: Vec<&Row> = c.rows.iter().filter(|r| r.band_hz.is_none()).collect();
            serde_json::json!({ "case": c.case, "note": c.note, "levels": rows })
        })
        .collect();
    serde_json::Value::Array(cases)
}

/// The mean over a case's runs of its band levels at `key` (x, beam): (centre, dB).
pub fn mean_spectrum(
    jobs: &[Job],
    case: usize,
    key: &(String, String),
) -> Result<Vec<(f64, f64)>, StudyError> {
    let mut sum: Vec<(f64, f64)> = Vec::new();
    let mut n = 0.0;
    for j in jobs.iter().filter(|j| j.case == case) {
        let Some(l) = read_run(&j.dir)? else { continue };
        let Some(b) = l.bands.get(key) else { continue };
        if sum.is_empty() {
            sum = b.iter().map(|(f, _)| (*f, 0.0)).collect();
        }
        for (s, (_, v)) in sum.iter_mut().zip(b) {
            s.1 += v;
        }
        n += 1.0;
    }
    Ok(sum.into_iter().map(|(f, s)| (f, s / n)).collect())
}
