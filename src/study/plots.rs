//! The study's figures, drawn from the files the runs wrote (timeseries.csv,
//! envelope.csv) and from study data, as PNG and SVG under `plots/`:
//! - `<case>-accelerations`: rail, slab and tunnel acceleration at the first
//!   observation point against time (the paper's Figs. 9-11);
//! - `irregularity`: the first random case's sample, total and per band (Fig. 8);
//! - `stiffness`: rail displacement and tunnel vibration level against mat stiffness,
//!   with the displacement limit (the design rule);
//! - `<case>-envelopes`: for cases with several mat zones, the maxima along the track
//!   with the zones drawn in;
//! - `band-spectra`: the tunnel's one-third-octave band levels at the first
//!   observation point, every case (mean over the seeds);
//! - `insertion-loss`: each case's insertion loss against the reference band by band,
//!   mean and seed spread, with the loss the transfer receptances predict.

use std::path::{Path, PathBuf};

use super::{CaseSpec, CaseStats, DesignRule, Job, StudyError, StudyResult};
use crate::plot::{self, Chart, HLine, Line, Span};

fn read_csv(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), StudyError> {
    let mut rd = csv::Reader::from_path(path)
        .map_err(|e| StudyError::Io(format!("error: reading {}: {e}", path.display())))?;
    let head: Vec<String> = rd
        .headers()
        .map_err(|e| StudyError::Io(format!("error: reading {}: {e}", path.display())))?
        .iter()
        .map(String::from)
        .collect();
    let mut cols = vec![Vec::new(); head.len()];
    for rec in rd.records() {
        let rec =
            rec.map_err(|e| StudyError::Io(format!("error: reading {}: {e}", path.display())))?;
        for (i, f) in rec.iter().enumerate().take(head.len()) {
            cols[i].push(f.trim().parse::<f64>().unwrap_or(f64::NAN));
        }
    }
    Ok((head, cols))
}

fn col<'a>(head: &[String], cols: &'a [Vec<f64>], prefix: &str) -> Option<(&'a [f64], String)> {
    let i = head.iter().position(|h| h.starts_with(prefix))?;
    Some((&cols[i], head[i].clone()))
}

fn perr(e: plot::PlotError) -> StudyError {
    StudyError::Io(format!("error: {e}"))
}

/// Every plot of a study: per case its accelerations and (over zones) its envelopes, the
/// irregularity, the band spectra and insertion loss, the design rule.
pub fn draw_all(r: &StudyResult, jobs: &[Job], out: &Path) -> Result<Vec<PathBuf>, StudyError> {
    let dir = out.join("plots");
    std::fs::create_dir_all(&dir)
        .map_err(|e| StudyError::Io(format!("error: cannot create {}: {e}", dir.display())))?;
    let mut files = Vec::new();
    for (ci, c) in r.spec.cases.iter().enumerate() {
        let Some(job) = jobs.iter().find(|j| j.case == ci && j.sample == 0) else {
            continue;
        };
        files.extend(acceleration_plots(c, job, &dir)?);
        files.extend(envelope_plots(c, &r.cases[ci], job, &dir)?);
    }
    files.extend(irregularity_plot(r, jobs, &dir)?);
    if let Some(l) = &r.insertion_loss {
        files.extend(assessment_plots(r, jobs, l, &dir)?);
    }
    if let Some(d) = &r.design_rule {
        files.extend(design_rule_plots(r, d, &dir)?);
    }
    Ok(files)
}

/// The rail's, the slab's and the tunnel's accelerations of a case's first run against
/// time.
fn acceleration_plots(c: &CaseSpec, job: &Job, dir: &Path) -> Result<Vec<PathBuf>, StudyError> {
    let mut files = Vec::new();
    let ts = job.dir.join("timeseries.csv");
    if ts.exists() {
        let (head, cols) = read_csv(&ts)?;
        let t = &cols[0];
        let mut charts = Vec::new();
        for (what, title) in [
            ("rail_acceleration_m_s2@", "rail"),
            ("slab_acceleration_m_s2@", "slab"),
            ("tunnel_acceleration_m_s2@", "tunnel"),
        ] {
            if let Some((y, name)) = col(&head, &cols, what) {
                let at = name.split('@').nth(1).unwrap_or("");
                let pts: Vec<(f64, f64)> = t.iter().cloned().zip(y.iter().cloned()).collect();
                charts.push(Chart {
                    title: format!("{}: {title} acceleration at x = {at} m", c.name),
                    x_label: "time (s)".into(),
                    y_label: "acceleration (m/s^2)".into(),
                    lines: vec![Line {
                        label: title.into(),
                        points: plot::decimate_minmax(&pts, 6000),
                        color: 0,
                        markers: false,
                    }],
                    ..Default::default()
                });
            }
        }
        if !charts.is_empty() {
            files.extend(
                plot::save(
                    &dir.join(format!("{}-accelerations", c.name)),
                    &charts,
                    1000,
                    280,
                )
                .map_err(perr)?,
            );
        }
    }
    Ok(files)
}

/// The maxima along the track of a case of several zones, with the zones drawn.
fn envelope_plots(
    c: &CaseSpec,
    cs: &CaseStats,
    job: &Job,
    dir: &Path,
) -> Result<Vec<PathBuf>, StudyError> {
    let mut files = Vec::new();
    let env = job.dir.join("envelope.csv");
    if cs.zones.len() > 1 && env.exists() {
        let (head, cols) = read_csv(&env)?;
        let x = &cols[0];
        let spans: Vec<Span> = cs
            .zones
            .iter()
            .map(|z| Span {
                x0: z.0,
                x1: z.1,
                label: format!("{}", z.2),
            })
            .collect();
        let (w0, w1) = (
            job.scenario.evaluation.window_start_m,
            job.scenario.evaluation.window_end_m,
        );
        let mut charts = Vec::new();
        for (key, title, unit) in [
            ("rail_displacement_mm", "rail displacement", "mm"),
            (
                "slab_positive_moment_kn_m_per_m",
                "slab positive moment",
                "kN m/m",
            ),
            (
                "slab_negative_moment_kn_m_per_m",
                "slab negative moment",
                "kN m/m",
            ),
            ("fastener_compression_kn", "fastener compression", "kN"),
            (
                "mat_compressive_stress_mpa",
                "mat compressive stress",
                "MPa",
            ),
            ("tunnel_acceleration_m_s2", "tunnel acceleration", "m/s^2"),
        ] {
            if let Some((y, _)) = col(&head, &cols, key) {
                let pts: Vec<(f64, f64)> = x
                    .iter()
                    .cloned()
                    .zip(y.iter().cloned())
                    .filter(|p| p.0 >= w0 && p.0 <= w1)
                    // Fastener forces exist only at fastener nodes.
                    .filter(|p| !key.starts_with("fastener") || p.1 != 0.0)
                    .collect();
                charts.push(Chart {
                    title: format!(
                        "{}: maximum {title} along the track (zones: mat stiffness, N/mm^3)",
                        c.name
                    ),
                    x_label: "x (m)".into(),
                    y_label: format!("{title} ({unit})"),
                    lines: vec![Line {
                        label: title.into(),
                        points: pts,
                        color: 0,
                        markers: false,
                    }],
                    spans: spans.clone(),
                    ..Default::default()
                });
            }
        }
        if !charts.is_empty() {
            files.extend(
                plot::save(
                    &dir.join(format!("{}-envelopes", c.name)),
                    &charts,
                    1100,
                    260,
                )
                .map_err(perr)?,
            );
        }
    }
    Ok(files)
}

/// The irregularity of the first random case.
fn irregularity_plot(
    r: &StudyResult,
    jobs: &[Job],
    dir: &Path,
) -> Result<Vec<PathBuf>, StudyError> {
    let mut files = Vec::new();
    if let Some(job) = jobs
        .iter()
        .find(|j| j.sample == 0 && super::is_random(&j.scenario))
    {
        let sample = crate::run::random_sample(&job.scenario, &job.base)
            .map_err(|e| StudyError::Invalid(e.to_string()))?;
        if let Some((bands, s)) = sample {
            let mut charts = crate::plot::irregularity::profile_charts(&bands, &s, s.dx_m);
            charts[0].title = format!(
                "Irregularity of {} (seed {}): all bands",
                r.spec.cases[job.case].name,
                job.seed.unwrap_or_default()
            );
            files.extend(plot::save(&dir.join("irregularity"), &charts, 1100, 280).map_err(perr)?);
        }
    }
    Ok(files)
}

/// The design rule's rail displacement and tunnel level against the mat stiffness,
/// with the limit and the spread over seeds.
fn design_rule_plots(
    r: &StudyResult,
    d: &DesignRule,
    dir: &Path,
) -> Result<Vec<PathBuf>, StudyError> {
    let disp: Vec<(f64, f64)> = d.points.iter().map(|p| (p.0, p.1)).collect();
    let lev: Vec<(f64, f64)> = d.points.iter().map(|p| (p.0, p.2)).collect();
    let range = |key: &str, lo: bool| -> Vec<(f64, f64)> {
        r.spec
            .design_rule
            .as_ref()
            .map(|dr| {
                dr.cases
                    .iter()
                    .filter_map(|n| {
                        let c = r.cases.iter().find(|c| &c.name == n)?;
                        let st = c.quantities.get(key)?;
                        (st.n > 1).then_some((
                            c.uniform_mat_stiffness_n_per_mm3?,
                            if lo { st.min } else { st.max },
                        ))
                    })
                    .collect()
            })
            .unwrap_or_default()
    };
    let mut l1 = vec![Line {
        label: "mean over the seeds".into(),
        points: disp,
        color: 0,
        markers: false,
    }];
    let mut l2 = vec![Line {
        label: "mean over the seeds".into(),
        points: lev,
        color: 1,
        markers: false,
    }];
    for (lines, key) in [
        (&mut l1, "rail_displacement_mm"),
        (&mut l2, "tunnel_vibration_level_db"),
    ] {
        let (lo, hi) = (range(key, true), range(key, false));
        if !lo.is_empty() {
            lines.push(Line {
                label: "min and max over the seeds".into(),
                points: lo,
                color: 7,
                markers: true,
            });
            lines.push(Line {
                label: String::new(),
                points: hi,
                color: 7,
                markers: true,
            });
        }
    }
    let charts = vec![
        Chart {
            title: "Rail displacement against mat stiffness".into(),
            x_label: "mat stiffness (N/mm^3)".into(),
            y_label: "max rail displacement (mm)".into(),
            x_log: true,
            lines: l1,
            hlines: vec![HLine {
                y: d.rail_displacement_limit_mm,
                label: format!("limit {} mm", d.rail_displacement_limit_mm),
            }],
            ..Default::default()
        },
        Chart {
            title: "Tunnel vibration level against mat stiffness".into(),
            x_label: "mat stiffness (N/mm^3)".into(),
            y_label: "tunnel vibration level (dB re 1e-6 m/s^2)".into(),
            x_log: true,
            lines: l2,
            ..Default::default()
        },
    ];
    plot::save(&dir.join("stiffness"), &charts, 900, 380).map_err(perr)
}

/// The band spectra of every case and the insertion loss of each against the reference.
fn assessment_plots(
    r: &StudyResult,
    jobs: &[Job],
    losses: &[super::insertion::CaseLoss],
    dir: &Path,
) -> Result<Vec<PathBuf>, StudyError> {
    let mut files = Vec::new();
    let Some(x) = losses
        .iter()
        .flat_map(|c| c.rows.iter())
        .find(|row| row.quantity == "tunnel")
        .map(|row| row.x_m.clone())
    else {
        return Ok(files);
    };
    let key = (x.clone(), "tunnel".to_string());
    let mut spectra = Chart {
        title: format!("Tunnel acceleration at x = {x} m: one-third-octave band levels (RMS over the pass, mean over the seeds)"),
        x_label: "band centre frequency (Hz)".into(),
        y_label: "level (dB re 1e-6 m/s^2)".into(),
        x_log: true,
        ..Default::default()
    };
    for (ci, c) in r.spec.cases.iter().enumerate() {
        let pts = super::insertion::mean_spectrum(jobs, ci, &key)?;
        if !pts.is_empty() {
            spectra.lines.push(Line {
                label: c.name.clone(),
                points: pts,
                color: ci,
                markers: false,
            });
        }
    }
    files.extend(plot::save(&dir.join("band-spectra"), &[spectra], 1000, 520).map_err(perr)?);
    let mut charts = Vec::new();
    for (ci, c) in losses.iter().enumerate() {
        if c.case == r.spec.reference || c.note.is_some() {
            continue;
        }
        let rows: Vec<&super::insertion::Row> = c
            .rows
            .iter()
            .filter(|row| row.quantity == "tunnel" && row.x_m == x && row.band_hz.is_some())
            .collect();
        let pick = |f: &dyn Fn(&super::insertion::Row) -> Option<f64>| -> Vec<(f64, f64)> {
            rows.iter()
                .filter_map(|row| Some((row.band_hz?, f(row)?)))
                .collect()
        };
        let mean = pick(&|row| row.loss_db.map(|s| s.mean));
        let many = rows.iter().any(|row| row.loss_db.is_some_and(|s| s.n > 1));
        let mut lines = vec![Line {
            label: "tunnel wall, time domain, moving train (mean over the seeds)".into(),
            points: mean,
            color: ci,
            markers: false,
        }];
        if many {
            lines.push(Line {
                label: "mean ± standard deviation over the seeds".into(),
                points: pick(&|row| row.loss_db.map(|s| s.mean - s.sd)),
                color: 7,
                markers: true,
            });
            lines.push(Line {
                label: String::new(),
                points: pick(&|row| row.loss_db.map(|s| s.mean + s.sd)),
                color: 7,
                markers: true,
            });
        }
        // the receivers in the ground, beside the tunnel wall
        let mut receivers: Vec<(String, Vec<(f64, f64)>)> = vec![];
        for row in c
            .rows
            .iter()
            .filter(|row| row.quantity.starts_with("ground ") && row.band_hz.is_some())
        {
            let (Some(f), Some(l)) = (row.band_hz, row.loss_db) else {
                continue;
            };
            let name = row.quantity.trim_start_matches("ground ").to_string();
            match receivers.iter_mut().find(|(n, _)| *n == name) {
                Some((_, pts)) => pts.push((f, l.mean)),
                None => receivers.push((name, vec![(f, l.mean)])),
            }
        }
        for (k, (name, pts)) in receivers.into_iter().enumerate() {
            lines.push(Line {
                label: format!("receiver {name} in the ground (mean over the seeds)"),
                points: pts,
                color: 2 + k,
                markers: true,
            });
        }
        let pred = pick(&|row| row.predicted_db);
        if !pred.is_empty() {
            lines.push(Line {
                label: "predicted from the tunnel transfer receptances".into(),
                points: pred,
                color: 1,
                markers: true,
            });
        }
        charts.push(Chart {
            title: format!(
                "{}: insertion loss against {}, tunnel at x = {x} m",
                c.case, r.spec.reference
            ),
            x_label: "band centre frequency (Hz)".into(),
            y_label: "insertion loss (dB)".into(),
            x_log: true,
            lines,
            hlines: vec![HLine {
                y: 0.0,
                label: "no loss".into(),
            }],
            ..Default::default()
        });
    }
    if !charts.is_empty() {
        files.extend(plot::save(&dir.join("insertion-loss"), &charts, 1000, 340).map_err(perr)?);
    }
    Ok(files)
}
