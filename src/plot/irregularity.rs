//! Charts of an irregularity: its sample, band by band (the paper's Fig. 8), and its
//! PSD estimate against the target spectrum. Drawn by `trackdyn irregularity` and by
//! the study's plots.

use super::{decimate_minmax, Chart, Line};
use crate::irregularity::check::{self, ThirdOctave};
use crate::irregularity::{Band, Sample};

/// The PSD estimate of a sample and its one-third-octave means, against the target.
pub fn psd_chart(psd: &check::PsdEstimate, thirds: &[ThirdOctave]) -> Chart {
    // Draw the estimate over the target's wavenumber range widened by half a decade;
    // beyond it the estimate is leakage and rounding, many decades down.
    let (lo, hi) = psd
        .wavenumber
        .iter()
        .zip(&psd.target)
        .filter(|(_, t)| **t > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(a, b), (w, _)| {
            (a.min(w.0), b.max(w.0))
        });
    let floor = psd
        .target
        .iter()
        .cloned()
        .filter(|t| *t > 0.0)
        .fold(f64::INFINITY, f64::min)
        * 1e-3;
    let est: Vec<(f64, f64)> = psd
        .wavenumber
        .iter()
        .zip(&psd.estimate)
        .skip(1)
        .filter(|(w, _)| w.0 >= lo / 3.0 && w.0 <= hi * 3.0)
        .map(|(w, e)| (w.0, e.max(floor)))
        .collect();
    let tgt: Vec<(f64, f64)> = psd
        .wavenumber
        .iter()
        .zip(&psd.target)
        .skip(1)
        .filter(|(_, t)| **t > 0.0)
        .map(|(w, t)| (w.0, *t))
        .collect();
    Chart {
        title: "Irregularity PSD: Welch estimate against the target".into(),
        x_label: "wavenumber (rad/m)".into(),
        y_label: "PSD (m^2/(rad/m))".into(),
        x_log: true,
        y_log: true,
        lines: vec![
            Line {
                label: "Welch estimate".into(),
                points: super::decimate_log(&est, 4000),
                color: 7,
                markers: false,
            },
            Line {
                label: "target".into(),
                points: super::decimate_log(&tgt, 4000),
                color: 1,
                markers: false,
            },
            Line {
                label: "third-octave mean of the estimate".into(),
                points: thirds
                    .iter()
                    .map(|t| (t.centre_rad_per_m, t.estimate))
                    .collect(),
                color: 0,
                markers: true,
            },
        ],
        ..Default::default()
    }
}

/// Panels like the paper's Fig. 8: the combined sample, then each band.
pub fn profile_charts(bands: &[Band], sample: &Sample, dx: f64) -> Vec<Chart> {
    let series = |z: &[f64]| -> Vec<(f64, f64)> {
        let pts: Vec<(f64, f64)> = z
            .iter()
            .enumerate()
            .map(|(i, v)| (i as f64 * dx, v * 1e3))
            .collect();
        decimate_minmax(&pts, 6000)
    };
    let mut charts = vec![Chart {
        title: "Irregularity sample: all bands".into(),
        x_label: "distance (m)".into(),
        y_label: "irregularity (mm)".into(),
        lines: vec![Line {
            label: "sum".into(),
            points: series(&sample.z_m),
            color: 0,
            markers: false,
        }],
        ..Default::default()
    }];
    for (i, (b, p)) in bands.iter().zip(&sample.parts).enumerate() {
        charts.push(Chart {
            title: format!(
                "{} ({} m to {} m)",
                b.label, b.min_wavelength_m, b.max_wavelength_m
            ),
            x_label: "distance (m)".into(),
            y_label: "irregularity (mm)".into(),
            lines: vec![Line {
                label: b.label.clone(),
                points: series(p),
                color: i + 1,
                markers: false,
            }],
            ..Default::default()
        });
    }
    charts
}
