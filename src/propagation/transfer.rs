//! The receivers' transfer functions: the scenario's ground model (a `ground transfer`
//! file) with the scenario's receivers in place of its own, the track taken out of
//! its tunnel (`ground::model::section::without_track`: the 2D model's track gives the
//! forces), and the source the slab's width on the fill's top, as four vertical
//! forces across each half (for a track at grade on a half-space: on the surface).
//! H(d, f) is solved at every frequency of the ground file and at every distance
//! along the track the window's nodes have from each receiver, and cached on disk by
//! all of these inputs: a second run, or every run of a study, reads it back.

use std::path::{Path, PathBuf};

use serde::Serialize;

pub use super::cache::cache_dir;
use super::solve::{domain, frequency_mesh, slowest_rayleigh_speed, solve_in_parallel, xi_max};
use super::{cache, GroundRunError};
use crate::assess::bands::Band;
use crate::ground::model::section::without_track;
use crate::ground::solver::system::{
    respond_to, SectionReceiver, SectionSource, System, XiOptions,
};
use crate::propagation::path::PathTable;
use crate::scenario::ground::{GeometryKey, GroundFile, ReceiverKeys};

/// The forces across each half of the slab's width.
const STRIP_POINTS: usize = 4;

fn invalid(s: String) -> GroundRunError {
    GroundRunError::Invalid(format!("error: {s}"))
}

/// The ground model of a scenario's receivers.
#[derive(Clone, Debug)]
pub struct PathModel {
    /// The ground file with one receiver per distinct section point.
    pub file: GroundFile,
    /// Where it was read from.
    pub origin: PathBuf,
    /// Each receiver's section point (index into `file.receivers`).
    pub receiver_point: Vec<usize>,
}

impl PathModel {
    /// The model for receivers at (across, depth) points; `origin` names the file.
    pub fn new(mut file: GroundFile, origin: PathBuf, points: &[(f64, f64)]) -> Self {
        let mut distinct: Vec<(f64, f64)> = vec![];
        let receiver_point = points
            .iter()
            .map(|&(a, d)| {
                let p = (a.abs(), d);
                match distinct.iter().position(|&q| q == p) {
                    Some(i) => i,
                    None => {
                        distinct.push(p);
                        distinct.len() - 1
                    }
                }
            })
            .collect();
        file.receivers = distinct
            .iter()
            .enumerate()
            .map(|(i, &(a, d))| ReceiverKeys {
                name: format!("point-{i}"),
                across_m: a,
                depth_m: d,
                along_m: 0.0,
            })
            .collect();
        PathModel {
            file,
            origin,
            receiver_point,
        }
    }

    /// The bands the prediction covers: those of `[frequencies]`, or for a list, the
    /// bands whose centres lie within it.
    pub fn bands(&self) -> Vec<Band> {
        let fr = &self.file.frequencies;
        let idx = |f: f64| (10.0 * (f / 1000.0).log10()).round() as i32;
        let (lo, hi) = if fr.list_hz.is_empty() {
            (idx(fr.lowest_band_hz), idx(fr.highest_band_hz))
        } else {
            let f = self.frequencies_hz();
            let c = |f: f64| 10.0 * (f / 1000.0).log10();
            (
                (c(f[0]) - 0.05).ceil() as i32,
                (c(f[f.len() - 1]) + 0.05).floor() as i32,
            )
        };
        (lo..=hi).map(Band::new).collect()
    }

    /// The solved frequencies, ascending.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        let mut f = self.file.frequencies_hz();
        f.sort_by(f64::total_cmp);
        f.dedup();
        f
    }

    /// The source's points in the section: the slab's half-width on the fill's top
    /// (tunnel) or on the surface (half-space), each 1/8 N: 1 N over the whole width.
    pub fn strip(&self) -> Vec<SectionSource> {
        let t = &self.file.tunnel;
        let y = match self.file.model.geometry {
            GeometryKey::Tunnel => {
                let (ro, ri) = (
                    t.lining_outer_radius_m,
                    t.lining_outer_radius_m - t.lining_thickness_m,
                );
                -(t.cover_m + ro + ri - t.fill_thickness_m)
            }
            _ => 0.0,
        };
        let w = t.slab_half_width_m;
        (0..STRIP_POINTS)
            .map(|k| SectionSource {
                point: [w * (k as f64 + 0.5) / STRIP_POINTS as f64, y],
                force_n: 0.5 / STRIP_POINTS as f64,
            })
            .collect()
    }
}

/// What the cache is keyed by: everything the tables depend on.
#[derive(Serialize)]
struct Key<'a> {
    format: u32,
    trackdyn_version: &'static str,
    ground: &'a GroundFile,
    distances_m: &'a [Vec<f64>],
}

/// Where the tables of `model` at `distances` (per section point) are kept, and the key.
pub fn cache_file(model: &PathModel, distances: &[Vec<f64>], dir: &Path) -> (PathBuf, String) {
    let key = serde_json::to_string(&Key {
        format: 1,
        trackdyn_version: env!("CARGO_PKG_VERSION"),
        ground: &model.file,
        distances_m: distances,
    })
    .expect("the key serialises");
    (cache::file(dir, "ground-paths", &key), key)
}

/// Whether the tables came from the cache or were solved now.
#[derive(Clone, Debug, Serialize)]
pub struct TablesReport {
    pub cache_file: String,
    pub from_cache: bool,
    pub frequencies: usize,
    pub wall_s: f64,
}

/// The tables of every section point, from the cache or solved (and then cached).
pub fn tables(
    model: &PathModel,
    distances: &[Vec<f64>],
    dir: &Path,
    progress: bool,
) -> Result<(Vec<PathTable>, TablesReport), GroundRunError> {
    let t0 = std::time::Instant::now();
    let (path, key) = cache_file(model, distances, dir);
    let report = |from_cache: bool| TablesReport {
        cache_file: path.display().to_string(),
        from_cache,
        frequencies: model.frequencies_hz().len(),
        wall_s: t0.elapsed().as_secs_f64(),
    };
    if let Some(tables) = cache::read::<Vec<PathTable>>(&path, &key) {
        if tables.len() == distances.len() {
            return Ok((tables, report(true)));
        }
    }
    let tables = cache::write(&path, &key, &solve_tables(model, distances, progress)?)?;
    Ok((tables, report(false)))
}

/// Solve every frequency: H at each section point and distance.
fn solve_tables(
    model: &PathModel,
    distances: &[Vec<f64>],
    progress: bool,
) -> Result<Vec<PathTable>, GroundRunError> {
    let file = &model.file;
    let freqs = model.frequencies_hz();
    let dom = domain(file);
    let strip = model.strip();
    let ground = file.ground();
    let c_r = slowest_rayleigh_speed(&ground);
    let receivers: Vec<SectionReceiver> = file
        .receivers
        .iter()
        .zip(distances)
        .map(|(r, d)| SectionReceiver {
            point: [r.across_m, -r.depth_m],
            along_m: d.clone(),
        })
        .collect();
    let section_distance = |r: &SectionReceiver| {
        strip
            .iter()
            .map(|s| ((r.point[0] - s.point[0]).powi(2) + (r.point[1] - s.point[1]).powi(2)).sqrt())
            .fold(f64::INFINITY, f64::min)
    };
    let w = &file.wavenumbers;
    let opts = XiOptions {
        tolerance: w.tolerance,
        residual_tolerance: w.residual_tolerance,
        max_snapshots: w.max_snapshots,
        ..Default::default()
    };
    let solved = solve_in_parallel(
        file,
        &freqs,
        progress,
        "ground model for the receivers",
        |i, budget| -> Result<Vec<Vec<[f64; 2]>>, GroundRunError> {
            let f_hz = freqs[i];
            let (mesh, z) = frequency_mesh(file, f_hz, dom)?;
            let mesh = match file.model.geometry {
                GeometryKey::Tunnel => without_track(&mesh).expect("a tunnel's mesh"),
                _ => mesh,
            };
            budget.refuse_mesh(f_hz, &mesh)?;
            let omega = 2.0 * std::f64::consts::PI * f_hz;
            let d_min = receivers
                .iter()
                .map(section_distance)
                .fold(f64::INFINITY, f64::min)
                .max(z.element_m);
            let sys = System::assemble(&mesh, omega).map_err(|e| invalid(e.to_string()))?;
            let _held = budget.reserve(f_hz, sys.memory_estimate_bytes())?;
            let r = respond_to(
                sys,
                &mesh,
                f_hz,
                &strip,
                &receivers,
                xi_max(omega, c_r, d_min),
                &opts,
                &[],
            )
            .map_err(|e| invalid(e.to_string()))?;
            Ok(r.u
                .iter()
                .map(|u| u.iter().map(|v| [v[1].re, v[1].im]).collect())
                .collect())
        },
    )?;
    let hi = model
        .bands()
        .last()
        .map_or(freqs[freqs.len() - 1], |b| b.upper.0);
    Ok(receivers
        .iter()
        .enumerate()
        .map(|(p, r)| PathTable {
            frequencies_hz: freqs.clone(),
            distances_m: distances[p].clone(),
            h: solved.iter().map(|s| s[p].clone()).collect(),
            section_distance_m: section_distance(r),
            reference_speed_m_s: c_r,
            highest_hz: hi.max(freqs[freqs.len() - 1]),
        })
        .collect())
}
