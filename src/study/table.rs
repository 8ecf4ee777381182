//! Table 5: per case and quantity the mean, standard deviation and range over the
//! seeds; the vibration-suppression effect against the reference case; the design rule.

use crate::format;
use std::collections::BTreeMap;

use serde::Serialize;

use super::{Job, StudyError, StudySpec};

/// The rows of the paper's Table 5, in its order: summary.json key, row label, unit.
pub const QUANTITIES: &[(&str, &str, &str)] = &[
    (
        "wheelset_acceleration_m_s2",
        "Maximum vertical acceleration of wheel-set",
        "m/s^2",
    ),
    (
        "bogie_acceleration_m_s2",
        "Maximum vertical acceleration of bogie",
        "m/s^2",
    ),
    (
        "car_body_acceleration_m_s2",
        "Maximum vertical acceleration of car body",
        "m/s^2",
    ),
    ("wheel_rail_force_kn", "Maximum force of wheel-set", "kN"),
    ("rail_displacement_mm", "Maximum displacement of rail", "mm"),
    (
        "rail_acceleration_m_s2",
        "Maximum acceleration of rail",
        "m/s^2",
    ),
    (
        "slab_acceleration_m_s2",
        "Maximum acceleration of slab",
        "m/s^2",
    ),
    (
        "tunnel_acceleration_m_s2",
        "Maximum acceleration of tunnel",
        "m/s^2",
    ),
    (
        "tunnel_vibration_level_db",
        "Vibration level of tunnel",
        "dB",
    ),
    (
        "vibration_suppression_effect_db",
        "Effects on vibration suppression",
        "dB",
    ),
    (
        "rail_positive_moment_kn_m",
        "Maximum positive moment of rail",
        "kN.m",
    ),
    (
        "rail_negative_moment_kn_m",
        "Maximum negative moment of rail",
        "kN.m",
    ),
    (
        "fastener_compression_kn",
        "Maximum pressure force of fastener",
        "kN",
    ),
    (
        "fastener_tension_kn",
        "Maximum tension force of fastener",
        "kN",
    ),
    (
        "slab_positive_moment_kn_m_per_m",
        "Maximum positive moment of slab",
        "kN.m/m",
    ),
    (
        "slab_negative_moment_kn_m_per_m",
        "Maximum negative moment of slab",
        "kN.m/m",
    ),
    (
        "mat_compressive_stress_mpa",
        "Maximum compressive stress of rubber mat layer",
        "MPa",
    ),
    (
        "mat_compression_mm",
        "Maximum compressive displacement of rubber mat layer",
        "mm",
    ),
];

/// Mean, sample standard deviation (n - 1; 0 for one value) and range.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Stats {
    pub n: usize,
    pub mean: f64,
    pub sd: f64,
    pub min: f64,
    pub max: f64,
}

impl Stats {
    pub fn of(v: &[f64]) -> Stats {
        let n = v.len();
        let mean = v.iter().sum::<f64>() / n.max(1) as f64;
        let sd = if n > 1 {
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        Stats {
            n,
            mean,
            sd,
            min: v.iter().cloned().fold(f64::INFINITY, f64::min),
            max: v.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct CaseStats {
    pub name: String,
    pub scenario: String,
    pub seeds: Vec<u64>,
    /// The mat stiffness when it is one value over the whole track.
    pub uniform_mat_stiffness_n_per_mm3: Option<f64>,
    /// Mat zones (start_m, end_m, stiffness N/mm^3), for the plots.
    pub zones: Vec<(f64, f64, f64)>,
    pub quantities: BTreeMap<String, Stats>,
}

/// Condense each case's samples; the suppression effect pairs sample k of a case with
/// sample k of the reference (common random numbers: the same seed offset), or with
/// its only sample when the reference is deterministic.
pub fn case_stats(
    spec: &StudySpec,
    per_case: &[Vec<(usize, BTreeMap<String, f64>)>],
    jobs: &[Vec<&Job>],
) -> Vec<CaseStats> {
    let ri = spec
        .cases
        .iter()
        .position(|c| c.name == spec.reference)
        .unwrap_or(0);
    let level = |m: &BTreeMap<String, f64>| m.get("tunnel_vibration_level_db").copied();
    let mut refs: Vec<(usize, f64)> = per_case[ri]
        .iter()
        .filter_map(|(k, m)| Some((*k, level(m)?)))
        .collect();
    refs.sort_by_key(|x| x.0);
    let mut out = Vec::new();
    for (ci, c) in spec.cases.iter().enumerate() {
        // No suppression effect between unlike irregularities (a smooth track against a
        // random reference): the difference would be the irregularity's, not the mat's.
        let like = match (jobs[ci].first(), jobs.get(ri).and_then(|j| j.first())) {
            (Some(a), Some(b)) => {
                super::insertion::incomparable(&a.scenario, &b.scenario).is_none()
            }
            _ => true,
        };
        let mut samples = per_case[ci].clone();
        samples.sort_by_key(|x| x.0);
        let mut q = BTreeMap::new();
        for (key, _, _) in QUANTITIES {
            let v: Vec<f64> = if *key == "vibration_suppression_effect_db" && !like {
                Vec::new()
            } else if *key == "vibration_suppression_effect_db" {
                samples
                    .iter()
                    .filter_map(|(k, m)| {
                        let r = refs.iter().find(|(rk, _)| rk == k).or(refs.first())?.1;
                        Some(r - level(m)?)
                    })
                    .collect()
            } else {
                samples
                    .iter()
                    .filter_map(|(_, m)| m.get(*key).copied())
                    .collect()
            };
            if !v.is_empty() {
                q.insert(key.to_string(), Stats::of(&v));
            }
        }
        let sc = &jobs[ci][0].scenario;
        let zones: Vec<(f64, f64, f64)> = sc
            .zones()
            .iter()
            .map(|z| (z.start_m, z.end_m, z.stiffness_n_per_m3 * 1e-9))
            .collect();
        let first = zones.first().map(|z| z.2);
        let uniform = first.filter(|k| zones.iter().all(|z| (z.2 - k).abs() <= 1e-12 * k.abs()));
        let mut seeds: Vec<u64> = jobs[ci].iter().filter_map(|j| j.seed).collect();
        seeds.sort();
        out.push(CaseStats {
            name: c.name.clone(),
            scenario: c.scenario.clone(),
            seeds,
            uniform_mat_stiffness_n_per_mm3: uniform,
            zones,
            quantities: q,
        });
    }
    out
}

/// The lowest mat stiffness whose rail displacement stays within the limit.
#[derive(Clone, Debug, Serialize)]
pub struct DesignRule {
    pub rail_displacement_limit_mm: f64,
    /// (stiffness N/mm^3, mean rail displacement mm, mean tunnel level dB) per case, by
    /// stiffness.
    pub points: Vec<(f64, f64, f64)>,
    /// The lowest stiffness meeting the limit, interpolated linearly in log stiffness
    /// between the two cases that bracket the limit; None if no case meets it.
    pub min_stiffness_n_per_mm3: Option<f64>,
    /// How it was found.
    pub basis: String,
    /// Tunnel vibration level at that stiffness (interpolated the same way).
    pub tunnel_vibration_level_db: Option<f64>,
    /// Reduction against the reference case's mean level.
    pub vibration_reduction_db: Option<f64>,
}

pub fn design_rule(
    spec: &StudySpec,
    cases: &[CaseStats],
) -> Result<Option<DesignRule>, StudyError> {
    let Some(d) = &spec.design_rule else {
        return Ok(None);
    };
    let mut pts = Vec::new();
    for n in &d.cases {
        let c = cases.iter().find(|c| &c.name == n).expect("validated");
        let k = c.uniform_mat_stiffness_n_per_mm3.ok_or_else(|| {
            StudyError::Invalid(format!(
                "error: design_rule.cases: {n:?} has more than one mat stiffness; the rule needs uniform cases"
            ))
        })?;
        let disp = c.quantities.get("rail_displacement_mm").map(|s| s.mean);
        let lev = c
            .quantities
            .get("tunnel_vibration_level_db")
            .map(|s| s.mean);
        if let (Some(a), Some(b)) = (disp, lev) {
            pts.push((k, a, b));
        }
    }
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let lim = d.rail_displacement_limit_mm;
    let reference = cases
        .iter()
        .find(|c| c.name == spec.reference)
        .and_then(|c| c.quantities.get("tunnel_vibration_level_db"))
        .map(|s| s.mean);
    let first_ok = pts.iter().position(|p| p.1 <= lim);
    let (kmin, lev, basis) = match first_ok {
        None => (None, None, format!("no case keeps the rail displacement within {lim} mm")),
        Some(0) => (
            Some(pts[0].0),
            Some(pts[0].2),
            format!(
                "the softest case ({} N/mm^3) already meets the limit; the rule's stiffness is at most this",
                format::input(pts[0].0)
            ),
        ),
        Some(i) => {
            let (a, b) = (pts[i - 1], pts[i]);
            let t = (lim - a.1) / (b.1 - a.1);
            let lk = a.0.ln() + t * (b.0.ln() - a.0.ln());
            (
                Some(lk.exp()),
                Some(a.2 + t * (b.2 - a.2)),
                format!(
                    "interpolated in log stiffness between {} N/mm^3 ({} mm) and {} N/mm^3 ({} mm)",
                    format::input(a.0),
                    format::result(a.1),
                    format::input(b.0),
                    format::result(b.1)
                ),
            )
        }
    };
    Ok(Some(DesignRule {
        rail_displacement_limit_mm: lim,
        points: pts,
        min_stiffness_n_per_mm3: kmin,
        basis,
        tunnel_vibration_level_db: lev,
        vibration_reduction_db: match (reference, lev) {
            (Some(r), Some(l)) => Some(r - l),
            _ => None,
        },
    }))
}

/// One row a quantity; per case four columns: mean, sd, min, max.
pub fn table5_csv(cases: &[CaseStats]) -> String {
    let mut s = String::from("quantity,unit");
    for c in cases {
        for f in ["mean", "sd", "min", "max"] {
            s.push_str(&format!(",{}_{f}", c.name));
        }
    }
    s.push('\n');
    for (key, label, unit) in QUANTITIES {
        s.push_str(&format!("\"{label}\",{unit}"));
        for c in cases {
            match c.quantities.get(*key) {
                Some(st) => s.push_str(&format!(
                    ",{:.6e},{:.6e},{:.6e},{:.6e}",
                    st.mean, st.sd, st.min, st.max
                )),
                None => s.push_str(",,,,"),
            }
        }
        s.push('\n');
    }
    s
}

/// A cell: the mean to `format::RESULT_DIGITS` significant digits; with several seeds
/// that differ also "± sd (min–max)", to the mean's decimal place.
pub fn cell(st: &Stats) -> String {
    let mean = format::result(st.mean);
    if st.n > 1 && st.min != st.max {
        let d = format::decimals(st.mean, format::RESULT_DIGITS);
        format!(
            "{mean} ± {} ({}–{})",
            format::to_places(st.sd, d),
            format::to_places(st.min, d),
            format::to_places(st.max, d)
        )
    } else {
        mean
    }
}

/// The design rule in one sentence, for table5.md and the terminal.
pub fn design_rule_sentence(d: &DesignRule, reference: &str) -> String {
    match d.min_stiffness_n_per_mm3 {
        Some(k) => format!(
            "rail displacement <= {} mm needs a mat stiffness of at least {} N/mm^3 ({}); tunnel vibration level there {} dB, {} dB below {}",
            format::input(d.rail_displacement_limit_mm),
            format::result(k),
            d.basis,
            format::result(d.tunnel_vibration_level_db.unwrap_or(f64::NAN)),
            format::result(d.vibration_reduction_db.unwrap_or(f64::NAN)),
            reference
        ),
        None => d.basis.clone(),
    }
}

pub fn table5_markdown(r: &super::StudyResult) -> String {
    let mut s = format!(
        "# Table 5: {}\n\n{}\n\nReference case for the vibration suppression: {}. Seeds per random case: {}. \
         Cells with several seeds: mean ± standard deviation (min–max).\n\n",
        r.spec.name, r.spec.description, r.spec.reference, r.seeds
    );
    s.push_str("| Quantity | Unit |");
    for c in &r.cases {
        s.push_str(&format!(" {} |", c.name));
    }
    s.push_str("\n|---|---|");
    for _ in &r.cases {
        s.push_str("---|");
    }
    s.push('\n');
    s.push_str("| Mat stiffness | N/mm^3 |");
    for c in &r.cases {
        let z: Vec<String> = match c.uniform_mat_stiffness_n_per_mm3 {
            Some(k) => vec![format::input(k)],
            None => c.zones.iter().map(|z| format::input(z.2)).collect(),
        };
        s.push_str(&format!(" {} |", z.join("-")));
    }
    s.push('\n');
    for (key, label, unit) in QUANTITIES {
        s.push_str(&format!("| {label} | {unit} |"));
        for c in &r.cases {
            match c.quantities.get(*key) {
                Some(st) => s.push_str(&format!(" {} |", cell(st))),
                None => s.push_str(" – |"),
            }
        }
        s.push('\n');
    }
    let unlike: Vec<&str> = r
        .cases
        .iter()
        .filter(|c| !c.quantities.contains_key("vibration_suppression_effect_db"))
        .map(|c| c.name.as_str())
        .collect();
    if !unlike.is_empty() {
        s.push_str(&format!(
            "\nNo suppression effect (–) for {}: their irregularity is not the reference's (insertion_loss.md says how), so the difference in level would be the irregularity's, not the mat's.\n",
            unlike.join(", ")
        ));
    }
    if let Some(d) = &r.design_rule {
        s.push_str(&format!(
            "\n**Design rule**: {}.\n",
            design_rule_sentence(d, &r.spec.reference)
        ));
    }
    s
}

/// The terminal table: one column a case, means (and ± sd with several seeds).
pub fn terminal_table(r: &super::StudyResult) -> String {
    let w = if r.seeds > 1 { 17 } else { 10 };
    let mut s = format!("{:<52} {:>7}", "Case", "");
    for c in &r.cases {
        s.push_str(&format!(" {:>w$}", c.name));
    }
    s.push('\n');
    for (key, label, unit) in QUANTITIES {
        s.push_str(&format!("{:<52} {:>7}", label, unit));
        for c in &r.cases {
            let t = match c.quantities.get(*key) {
                Some(st) if st.n > 1 && st.min != st.max => {
                    let d = format::decimals(st.mean, format::RESULT_DIGITS);
                    format!(
                        "{}±{}",
                        format::result(st.mean),
                        format::to_places(st.sd, d)
                    )
                }
                Some(st) => format::result(st.mean),
                None => "-".into(),
            };
            s.push_str(&format!(" {t:>w$}"));
        }
        s.push('\n');
    }
    s
}
