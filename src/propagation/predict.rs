//! The prediction at the receivers of a scenario (`[ground]`): the ground model and the
//! building corrections read and checked before the run, the transfer functions made
//! ready (solved or read from the cache), and after the run the receivers' spectra,
//! levels and margins to the criteria from the tunnel's node forces.

use std::path::{Path, PathBuf};

use num_complex::Complex64 as C;
use serde::Serialize;

use super::transfer::{cache_dir, tables, PathModel, TablesReport};
use super::GroundRunError;
use crate::assess::{self, bands::Band, Settings};
use crate::propagation::path::{
    band_mean_square, coherent, fta_estimate, node_spectra, to_time, FtaBand, NodeSpectra,
    SourceRecord,
};
use crate::record::tunnel_force::steps_per_sample;
use crate::scenario::ground::{self as groundfile, GeometryKey};
use crate::scenario::{CriterionMeasure, Scenario};
use crate::units::FrequencyHz;

/// The half-track model's forces are half the track's.
pub const TRACK_HALVES: f64 = 2.0;
/// The cosine taper at each end of the source record, s (at most a tenth of it): the
/// record starts and ends with the train inside the model, its forces not at zero.
pub const TAPER_S: f64 = 0.05;
/// The zeros after the record, s: the ground's response after the source ends (the
/// receivers' records run on this long).
pub const PAD_S: f64 = 2.0;
/// 20 log10(1e-9 / 2.54e-8): VdB re 1 µin/s from dB re 1e-9 m/s.
pub const VDB_FROM_DB_RE_NM_S: f64 = -28.096_683_018_297_08;

/// A scenario's prediction set up: its ground model, bands and corrections.
#[derive(Clone, Debug)]
pub struct Setup {
    pub model: PathModel,
    pub bands: Vec<Band>,
    /// Per receiver, its building correction per band, dB (None: the ground's level).
    pub corrections: Vec<Option<Vec<f64>>>,
    pub cache_dir: PathBuf,
    pub config: String,
}

fn at(base: &Path, file: &str) -> PathBuf {
    base.join(file)
}

/// Read and check what the scenario's `[ground]` names: None without `ground.config`;
/// every problem at once otherwise.
pub fn setup(sc: &Scenario, base: &Path) -> Result<Option<Setup>, Vec<String>> {
    let g = &sc.ground;
    let Some(config) = &g.config else {
        return Ok(None);
    };
    let path = at(base, config);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        vec![format!(
            "error: ground.config = {config:?}: cannot read {}: {e}",
            path.display()
        )]
    })?;
    let origin = path.display().to_string();
    let file = groundfile::parse(&text, &origin, &[]).map_err(|d| {
        vec![format!(
            "error: ground.config = {config:?}: the ground model's file is not valid:\n{}",
            crate::scenario::diagnostic::render_all(&d)
        )]
    })?;
    if file.model.geometry == GeometryKey::FullSpace {
        return Err(vec![format!(
            "error: ground.config = {config:?}: model.geometry = \"full-space\" has no ground surface for receivers; use \"tunnel\" (or \"half-space\" for a track at grade)"
        )]);
    }
    let points: Vec<(f64, f64)> = g
        .receivers
        .iter()
        .map(|r| (r.across_m, r.depth_m))
        .collect();
    let model = PathModel::new(file, path.clone(), &points);
    let mut errors = vec![];
    // the ground file's own checks of its receivers, named by the scenario's keys
    for f in model.file.check_consistency() {
        if f.severity != crate::scenario::Severity::Error {
            continue;
        }
        let named = f.key.strip_prefix("receivers[").and_then(|rest| {
            let (j, k) = rest.split_once("].")?;
            let j: usize = j.parse().ok()?;
            let i = model.receiver_point.iter().position(|&p| p == j)?;
            Some(format!("ground.receivers[{i}].{k}"))
        });
        match named {
            Some(key) => errors.push(format!(
                "error: {key} = {}: {} (in the ground model {config:?})",
                f.value, f.message
            )),
            None => errors.push(format!(
                "error: ground.config = {config:?}: {} = {}: {}",
                f.key, f.value, f.message
            )),
        }
    }
    let bands = model.bands();
    if bands.is_empty() {
        errors.push(format!(
            "error: ground.config = {config:?}: its frequencies span no one-third-octave band"
        ));
        return Err(errors);
    }
    // the record against the lowest band: at least one period of its lower edge
    let record_s = sc.run.run_distance_m / sc.speed_m_s() - sc.evaluation.start_time_s;
    let need_s = 1.0 / bands[0].lower.0;
    if record_s < need_s {
        errors.push(format!(
            "error: run.run_distance_m = {}: the source record is {record_s:.3} s (from evaluation.start_time_s = {} s to the end of the run), shorter than one period ({need_s:.3} s) of the lowest band of the ground model ({} Hz, {config:?}); run further, start the record earlier, or start the ground model's bands higher",
            sc.run.run_distance_m,
            sc.evaluation.start_time_s,
            bands[0].nominal_hz()
        ));
    }
    let corrections = g
        .receivers
        .iter()
        .enumerate()
        .map(|(i, r)| {
            r.building_correction_csv.as_ref().map(|c| {
                super::building::read(
                    &at(base, c),
                    &format!("ground.receivers[{i}].building_correction_csv"),
                    &bands,
                )
            })
        })
        .collect::<Vec<_>>();
    let mut corr = vec![];
    for c in corrections {
        match c {
            None => corr.push(None),
            Some(Ok(v)) => corr.push(Some(v)),
            Some(Err(e)) => {
                errors.push(e);
                corr.push(None);
            }
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    Ok(Some(Setup {
        model,
        bands,
        corrections: corr,
        cache_dir: cache_dir(g.cache_dir.as_ref().map(|d| at(base, d)).as_deref()),
        config: config.clone(),
    }))
}

/// The problems of `[ground]` with its files, as `run::check_inputs` reports them.
pub fn check(sc: &Scenario, base: &Path) -> Vec<String> {
    match setup(sc, base) {
        Err(e) => e,
        Ok(_) => vec![],
    }
}

impl Setup {
    /// The time steps per sample of the source record: about a tenth of the period of
    /// the highest band's upper edge.
    pub fn steps_per_sample(&self, dt: f64) -> usize {
        steps_per_sample(dt, self.bands[self.bands.len() - 1].upper.0)
    }

    /// Per section point of the ground model, the distances along the track from its
    /// receivers to the window's nodes (ascending, each once).
    pub fn distances(&self, sc: &Scenario, node_along_m: &[f64]) -> Vec<Vec<f64>> {
        let mut out = vec![vec![]; self.model.file.receivers.len()];
        for (r, &p) in sc.ground.receivers.iter().zip(&self.model.receiver_point) {
            out[p].extend(node_along_m.iter().map(|&x| (r.along_m - x).abs()));
        }
        for d in out.iter_mut() {
            d.sort_by(f64::total_cmp);
            d.dedup_by(|a, b| (*a - *b).abs() < 1e-7);
        }
        out
    }
}

/// The window's nodes along the track and their lengths, as the recorder takes them.
pub fn window_nodes(sc: &Scenario) -> Result<(Vec<f64>, Vec<f64>), GroundRunError> {
    let track = crate::track::TrackModel::build(&sc.track_spec())
        .map_err(|e| GroundRunError::Invalid(format!("error: {e}")))?;
    let rec = crate::record::tunnel_force::TunnelForceRecorder::new(
        &track,
        (sc.evaluation.window_start_m, sc.evaluation.window_end_m),
        0.0,
        1,
        1.0,
        0,
    );
    Ok((rec.node_along_m(), rec.node_length_m()))
}

/// Make the scenario's transfer functions ready (solve them, or find them cached):
/// what a run does first, and a study once for all its runs.
pub fn ensure(
    sc: &Scenario,
    setup: &Setup,
    progress: bool,
) -> Result<TablesReport, GroundRunError> {
    let (along, _) = window_nodes(sc)?;
    let d = setup.distances(sc, &along);
    tables(&setup.model, &d, &setup.cache_dir, progress).map(|t| t.1)
}

/// One criterion judged.
#[derive(Clone, Debug, Serialize)]
pub struct Margin {
    pub criterion: String,
    pub measure: CriterionMeasure,
    pub limit_db: f64,
    pub level_db: f64,
    /// The limit less the level: positive where the criterion is met.
    pub margin_db: f64,
    pub meets: bool,
}

/// One receiver's results.
#[derive(Clone, Debug, Serialize)]
pub struct ReceiverLevels {
    pub name: String,
    pub across_m: f64,
    pub along_m: f64,
    pub depth_m: f64,
    /// Whether a building correction is applied to every level below.
    pub building_correction: bool,
    pub bands_hz: Vec<f64>,
    /// Per band, the maximum 1 s running RMS of the vertical velocity, dB re 1e-9 m/s.
    pub velocity_db: Vec<f64>,
    /// The same in VdB re 1 µin/s (2.54e-8 m/s).
    pub velocity_vdb: Vec<f64>,
    /// Per band, the maximum 1 s running RMS of the vertical acceleration, dB re 1e-6 m/s².
    pub acceleration_db: Vec<f64>,
    /// Per band, the velocity's RMS over the source record (the coherent sum, its
    /// lines inside the band's edges), dB re 1e-9 m/s: the FTA-style estimate's measure.
    pub coherent_record_db: Vec<f64>,
    /// Per band, the FTA-style estimate of the same, and its two terms.
    pub fta: Vec<FtaBand>,
    /// VLz, the ISO 2631:1985 vertical weighting (GB 10070), maximum 1 s running RMS,
    /// dB re 1e-6 m/s².
    pub vlz_db: Option<f64>,
    /// The velocity level over the bands, maximum 1 s running RMS, VdB re 1 µin/s.
    pub vdb: Option<f64>,
    /// The coherent and the FTA-style velocity over the record, all bands, VdB.
    pub coherent_record_vdb: f64,
    pub fta_record_vdb: f64,
    /// The largest vertical velocity, mm/s.
    pub peak_velocity_mm_s: f64,
    pub criteria: Vec<Margin>,
}

/// The receivers of a run.
#[derive(Clone, Debug, Serialize)]
pub struct ReceiversResult {
    pub ground_config: String,
    pub transfer_functions: TablesReport,
    pub source_sampling_hz: f64,
    pub source_nodes: usize,
    pub record_s: f64,
    pub wall_s: f64,
    pub receivers: Vec<ReceiverLevels>,
}

/// The receivers' results from a run's source record.
pub fn predict(
    sc: &Scenario,
    setup: &Setup,
    record: &SourceRecord,
    progress: bool,
) -> Result<ReceiversResult, GroundRunError> {
    let t0 = std::time::Instant::now();
    let distances = setup.distances(sc, &record.node_along_m);
    let (tabs, report) = tables(&setup.model, &distances, &setup.cache_dir, progress)?;

    let top = tabs.iter().map(|t| t.top_hz()).fold(0.0, f64::max);
    let taper_s = TAPER_S.min(0.1 * record.duration_s());
    let sp = node_spectra(record, taper_s, PAD_S, top);
    let receivers = sc
        .ground
        .receivers
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let table = &tabs[setup.model.receiver_point[i]];
            receiver(sc, setup, i, r, table, record, &sp)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(ReceiversResult {
        ground_config: setup.config.clone(),
        transfer_functions: report,
        source_sampling_hz: record.sampling_hz,
        source_nodes: record.node_along_m.len(),
        record_s: record.duration_s(),
        wall_s: t0.elapsed().as_secs_f64(),
        receivers,
    })
}

fn receiver(
    sc: &Scenario,
    setup: &Setup,
    i: usize,
    r: &crate::scenario::GroundReceiver,
    table: &crate::propagation::path::PathTable,
    record: &SourceRecord,
    sp: &NodeSpectra,
) -> Result<ReceiverLevels, GroundRunError> {
    let bands = &setup.bands;
    let bad = |e: String| GroundRunError::Invalid(format!("error: ground.receivers[{i}]: {e}"));
    let mut u = coherent(sp, &record.node_along_m, r.along_m, table, TRACK_HALVES).map_err(bad)?;
    let corr = setup.corrections[i].as_deref();
    if let Some(c) = corr {
        for (k, v) in u.iter_mut().enumerate() {
            *v *= 10f64.powf(correction_db(bands, c, sp.line_hz(k)) / 20.0);
        }
    }
    let fs = sp.sampling_hz;
    let vel = to_time(&u, sp.n_fft, fs, 1);
    let acc = to_time(&u, sp.n_fft, fs, 2);
    let settings = Settings {
        lowest: bands[0].centre,
        highest: Some(bands[bands.len() - 1].centre),
        window_s: 1.0,
    };
    let fail = |e: assess::AssessError| {
        GroundRunError::Invalid(format!("error: ground.receivers[{i}]: {e}"))
    };
    let lv = assess::assess(&vel, FrequencyHz(fs), &settings).map_err(fail)?;
    let la = assess::assess(&acc, FrequencyHz(fs), &settings).map_err(fail)?;
    // dB re 1e-6 (m/s) from assess; re 1e-9 m/s: + 60 dB
    let velocity_db: Vec<f64> = lv.max_running_db.iter().map(|v| v + 60.0).collect();
    let velocity_vdb: Vec<f64> = velocity_db
        .iter()
        .map(|v| v + VDB_FROM_DB_RE_NM_S)
        .collect();
    let vdb = lv.weighted.val_db.map(|v| v + 60.0 + VDB_FROM_DB_RE_NM_S);
    let vlz = la.weighted.vlz_iso2631_1985_db;
    // the record's RMS, coherent and FTA-style, with the velocity's lines
    let vlines: Vec<C> = u
        .iter()
        .enumerate()
        .map(|(k, v)| v * C::new(0.0, 2.0 * std::f64::consts::PI * sp.line_hz(k)))
        .collect();
    let coh: Vec<f64> = bands
        .iter()
        .map(|b| band_mean_square(&vlines, sp.n_fft, fs, sp.record_samples, b))
        .collect();
    let mut fta = fta_estimate(
        sp,
        &record.node_along_m,
        &record.node_length_m,
        r.along_m,
        table,
        TRACK_HALVES,
        bands,
    )
    .map_err(bad)?;
    if let Some(c) = corr {
        for (f, c) in fta.iter_mut().zip(c) {
            f.velocity_db += c;
        }
    }
    let sum_db = |v: &mut dyn Iterator<Item = f64>| {
        10.0 * v.map(|x| 10f64.powf(x / 10.0)).sum::<f64>().log10()
    };
    let coherent_record_db: Vec<f64> = coh.iter().map(|&m| 10.0 * (m / 1e-18).log10()).collect();
    let coherent_record_vdb = sum_db(&mut coherent_record_db.iter().copied()) + VDB_FROM_DB_RE_NM_S;
    let fta_record_vdb = sum_db(&mut fta.iter().map(|f| f.velocity_db)) + VDB_FROM_DB_RE_NM_S;
    let peak = vel.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let criteria = sc
        .ground
        .criteria
        .iter()
        .filter_map(|c| {
            let (measure, limit) = c.limit();
            let level = match measure {
                CriterionMeasure::Vlz => vlz?,
                CriterionMeasure::Vdb => vdb?,
            };
            Some(Margin {
                criterion: c.name(),
                measure,
                limit_db: limit,
                level_db: level,
                margin_db: limit - level,
                meets: level <= limit,
            })
        })
        .collect();
    Ok(ReceiverLevels {
        name: r.name.clone(),
        across_m: r.across_m,
        along_m: r.along_m,
        depth_m: r.depth_m,
        building_correction: corr.is_some(),
        bands_hz: bands.iter().map(Band::nominal_hz).collect(),
        velocity_db,
        velocity_vdb,
        acceleration_db: la.max_running_db.clone(),
        coherent_record_db,
        fta,
        vlz_db: vlz,
        vdb,
        coherent_record_vdb,
        fta_record_vdb,
        peak_velocity_mm_s: 1e3 * peak,
        criteria,
    })
}

/// A building's correction at frequency `f`: its band values at the band centres,
/// linear in log f between them and held beyond the outer ones (a smooth gain, so that
/// a band's filter sees the band's own value also in its skirts).
fn correction_db(bands: &[Band], c: &[f64], f: f64) -> f64 {
    let k = bands.partition_point(|b| b.centre.0 <= f);
    if k == 0 {
        return c[0];
    }
    if k == bands.len() {
        return c[c.len() - 1];
    }
    let (f0, f1) = (bands[k - 1].centre.0, bands[k].centre.0);
    let t = (f / f0).ln() / (f1 / f0).ln();
    c[k - 1] + t * (c[k] - c[k - 1])
}

/// receivers.csv: a row per receiver and band.
pub fn receivers_csv(r: &ReceiversResult) -> String {
    let mut s = String::from(
        "receiver,across_m,along_m,depth_m,band_hz,velocity_db_re_1e-9_m_s,velocity_vdb,acceleration_db_re_1e-6_m_s2,coherent_record_db_re_1e-9_m_s,fta_record_db_re_1e-9_m_s,force_density_db_re_1_n_per_sqrt_m,line_mobility_db_re_1_m_s_per_n_per_sqrt_m\n",
    );
    for x in &r.receivers {
        for (b, f) in x.bands_hz.iter().enumerate() {
            s += &format!(
                "{},{},{},{},{f},{:.2},{:.2},{:.2},{:.2},{:.2},{:.2},{:.2}\n",
                x.name,
                x.across_m,
                x.along_m,
                x.depth_m,
                x.velocity_db[b],
                x.velocity_vdb[b],
                x.acceleration_db[b],
                x.coherent_record_db[b],
                x.fta[b].velocity_db,
                x.fta[b].force_density_db,
                x.fta[b].line_mobility_db
            );
        }
    }
    s
}

/// The terminal's table of the receivers.
pub fn receivers_table(r: &ReceiversResult) -> String {
    let mut s = format!(
        "receivers (ground model {}, transfer functions {}):\n  {:<16} {:>8} {:>8} {:>8} {:>9} {:>9}  criteria (margin, dB)\n",
        r.ground_config,
        if r.transfer_functions.from_cache { "cached" } else { "solved now" },
        "receiver",
        "across m",
        "VLz dB",
        "VdB",
        "FTA VdB",
        "v mm/s"
    );
    for x in &r.receivers {
        let c: Vec<String> = x
            .criteria
            .iter()
            .map(|m| {
                format!(
                    "{} {:+.1}{}",
                    m.criterion,
                    m.margin_db,
                    if m.meets { "" } else { " EXCEEDED" }
                )
            })
            .collect();
        s += &format!(
            "  {:<16} {:>8.1} {:>8} {:>8} {:>9.1} {:>9.4}  {}\n",
            x.name,
            x.across_m,
            x.vlz_db.map_or("-".into(), |v| format!("{v:.1}")),
            x.vdb.map_or("-".into(), |v| format!("{v:.1}")),
            x.fta_record_vdb,
            x.peak_velocity_mm_s,
            c.join(", ")
        );
    }
    s
}
