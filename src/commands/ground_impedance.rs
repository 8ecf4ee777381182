//! `trackdyn ground impedance`: the tunnel's dynamic impedance per unit length from the
//! 2.5D ground model (`ground::solver::impedance`), against frequency and wavenumber,
//! for the ring as a rigid body and for the invert; the equivalent Winkler foundation of
//! the 2D model's tunnel beam; the spring and dashpot fitted over a band, written as the
//! scenario's lines, beside the static calibration and the radiation damping estimate.
//!
//! Every frequency (the file's, and its low ones for the limit ω → 0) solves two
//! meshes: the soil around the rigid ring, and the whole tunnel in the ground. Nothing is
//! written until all are solved; `impedance.json` is written last.

use serde::Serialize;

use super::ground::{invalid, io, solve_in_parallel, Options};
use super::irregularity::CommandError;
use crate::output::write_atomic;
use crate::plot;
use crate::propagation::impedance::{beam, fit, fit_frequencies, lysmer, solve_frequency, Solved};
pub use crate::propagation::impedance::{Fit, ImpedanceFrequency};
use crate::scenario::ground::GroundFile;

/// impedance.json.
#[derive(Clone, Debug, Serialize)]
pub struct ImpedanceReport {
    pub status: &'static str,
    pub config: String,
    /// The tunnel beam of the 2D model the equivalent foundation is for (the lining's
    /// ring, half model).
    pub beam_bending_stiffness_n_m2: f64,
    pub beam_mass_kg_per_m: f64,
    pub wavenumbers_rad_m: Vec<f64>,
    pub frequencies: Vec<ImpedanceFrequency>,
    pub fit: Fit,
    /// The equivalent stiffness at the lowest frequency solved: the limit ω → 0.
    pub static_limit_hz: f64,
    pub static_limit_stiffness_n_per_m2: f64,
    /// The static calibration's stiffness (`impedance.calibration_json`), if given.
    pub calibration_json: Option<String>,
    pub calibration_stiffness_n_per_m2: Option<f64>,
    /// The radiation damping estimate of `calibrate-foundation` (Lysmer's analogue,
    /// half model) for the soil at the tunnel.
    pub radiation_damping_estimate_n_s_per_m2: f64,
    pub wall_s: f64,
    pub units: &'static str,
}

/// The static calibration's stiffness from its calibration.json.
fn calibration_stiffness(path: &std::path::Path, key_value: &str) -> Result<f64, CommandError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        invalid(format!(
            "impedance.calibration_json = \"{key_value}\": cannot read {}: {e}",
            path.display()
        ))
    })?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        invalid(format!(
            "impedance.calibration_json = \"{key_value}\": {} is not JSON: {e}",
            path.display()
        ))
    })?;
    v.get("stiffness_n_per_m2")
        .and_then(|s| s.as_f64())
        .ok_or_else(|| {
            invalid(format!(
                "impedance.calibration_json = \"{key_value}\": {} has no stiffness_n_per_m2 (is it a calibration.json of `trackdyn calibrate-foundation`?)",
                path.display()
            ))
        })
}

/// What the run needs before it solves anything: the geometry is a tunnel, the fit
/// band holds a frequency (returned: those in it), the calibration can be read.
fn check(file: &GroundFile, origin: &str) -> Result<(Vec<f64>, Option<f64>), CommandError> {
    let in_band = fit_frequencies(file, "")?;
    let imp = &file.impedance;
    let calibration = match &imp.calibration_json {
        Some(p) => {
            let base = std::path::Path::new(origin)
                .parent()
                .filter(|_| std::path::Path::new(origin).is_file())
                .map(|d| d.to_path_buf())
                .unwrap_or_default();
            Some(calibration_stiffness(&base.join(p), p)?)
        }
        None => None,
    };
    Ok((in_band, calibration))
}

/// impedance.csv and winkler.csv.
fn write_tables(
    out: &std::path::Path,
    xis: &[f64],
    solved: &[Solved],
    in_band: &[f64],
) -> Result<(), CommandError> {
    let mut icsv = String::from(
        "frequency_hz,wavenumber_rad_m,ring_re_n_per_m2,ring_im_n_per_m2,invert_re_n_per_m2,invert_im_n_per_m2\n",
    );
    let mut wcsv = String::from(
        "frequency_hz,band_hz,equivalent_stiffness_n_per_m2,equivalent_damping_n_s_per_m2,in_fit_band,static_limit\n",
    );
    for s in solved {
        let r = &s.report;
        for (k, xi) in xis.iter().enumerate() {
            icsv += &format!(
                "{},{xi},{:e},{:e},{:e},{:e}\n",
                r.frequency_hz,
                r.ring_n_per_m2[k][0],
                r.ring_n_per_m2[k][1],
                r.invert_n_per_m2[k][0],
                r.invert_n_per_m2[k][1]
            );
        }
        wcsv += &format!(
            "{},{},{:e},{:e},{},{}\n",
            r.frequency_hz,
            r.band_hz.map_or(String::new(), |b| b.to_string()),
            r.equivalent_stiffness_n_per_m2,
            r.equivalent_damping_n_s_per_m2,
            !r.static_limit && in_band.contains(&r.frequency_hz),
            r.static_limit
        );
    }
    write_atomic(out, "impedance.csv", icsv.as_bytes()).map_err(io)?;
    write_atomic(out, "winkler.csv", wcsv.as_bytes()).map_err(io)
}

/// impedance.png/svg: k* and Im k*/ω with the fit, the calibration and Lysmer's
/// estimate; the ring's impedance per tabulated wavenumber, real and imaginary.
fn write_plots(
    out: &std::path::Path,
    file: &GroundFile,
    solved: &[Solved],
    fit: &Fit,
    calibration: Option<f64>,
    lysmer: f64,
) -> Result<(), CommandError> {
    let imp = &file.impedance;
    let series = |f: &dyn Fn(&ImpedanceFrequency) -> f64| -> Vec<(f64, f64)> {
        solved
            .iter()
            .map(|s| (s.report.frequency_hz, f(&s.report)))
            .collect()
    };
    let chart = |title: &str, y_label: &str, lines: Vec<plot::Line>, hlines: Vec<plot::HLine>| {
        plot::Chart {
            title: title.into(),
            x_label: "frequency (Hz)".into(),
            y_label: y_label.into(),
            x_log: true,
            lines,
            hlines,
            legend_lower_left: true,
            ..Default::default()
        }
    };
    let model_and_fit = |values: Vec<(f64, f64)>, fitted: f64| {
        vec![
            plot::Line {
                label: "2.5D ground model".into(),
                points: values,
                color: 0,
                markers: true,
            },
            plot::Line {
                label: format!("fit {fitted:.3e}"),
                points: vec![(imp.fit_lowest_hz, fitted), (imp.fit_highest_hz, fitted)],
                color: 1,
                markers: false,
            },
        ]
    };
    let per_xi = |part: usize| -> Vec<plot::Line> {
        imp.wavenumbers_rad_m
            .iter()
            .enumerate()
            .map(|(k, xi)| plot::Line {
                label: format!("xi = {xi} rad/m"),
                points: series(&|r| r.ring_n_per_m2[k][part]),
                color: k,
                markers: false,
            })
            .collect()
    };
    let charts = [
        chart(
            "Equivalent Winkler stiffness of the tunnel beam on the ground (half model)",
            "Re k* (N/m^2)",
            model_and_fit(
                series(&|r| r.equivalent_stiffness_n_per_m2),
                fit.stiffness_n_per_m2,
            ),
            calibration
                .map(|k| plot::HLine {
                    y: k,
                    label: format!("static 3D calibration {k:.3e}"),
                })
                .into_iter()
                .collect(),
        ),
        chart(
            "Equivalent damping Im k*/omega (half model)",
            "N s/m^2",
            model_and_fit(
                series(&|r| r.equivalent_damping_n_s_per_m2),
                fit.damping_n_s_per_m2,
            ),
            vec![plot::HLine {
                y: lysmer,
                label: format!("Lysmer's analogue {lysmer:.3e}"),
            }],
        ),
        chart(
            "Rigid ring's impedance, real part (half model)",
            "N/m^2",
            per_xi(0),
            vec![],
        ),
        chart(
            "Rigid ring's impedance, imaginary part (half model)",
            "N/m^2",
            per_xi(1),
            vec![],
        ),
    ];
    plot::save(&out.join("impedance"), &charts, 1000, 700).map_err(io)?;
    Ok(())
}

/// Run the impedance of a ground file (`origin` its path, or a name for the default)
/// and write it into `opts.out`.
pub fn run(
    file: &GroundFile,
    origin: &str,
    opts: &Options,
) -> Result<ImpedanceReport, CommandError> {
    let t0 = std::time::Instant::now();
    let (in_band, calibration) = check(file, origin)?;
    if opts.out.join("impedance.json").exists() && !opts.force {
        return Err(invalid(format!(
            "{} holds results already; pass --force to overwrite",
            opts.out.display()
        )));
    }
    std::fs::create_dir_all(&opts.out).map_err(|e| io(format!("{}: {e}", opts.out.display())))?;
    for f in [
        "impedance.json",
        "impedance.csv",
        "winkler.csv",
        "impedance.png",
        "impedance.svg",
    ] {
        let _ = std::fs::remove_file(opts.out.join(f));
    }
    let imp = &file.impedance;
    // the low frequencies of the limit, then the file's
    let mut all: Vec<(f64, bool)> = imp.static_limit_hz.iter().map(|&f| (f, true)).collect();
    all.extend(file.frequencies_hz().into_iter().map(|f| (f, false)));
    let freqs: Vec<f64> = all.iter().map(|a| a.0).collect();
    let mut solved = solve_in_parallel(
        file,
        &freqs,
        opts.progress,
        "ground impedance",
        |i, budget| {
            solve_frequency(file, all[i].0, all[i].1, true, budget).map_err(CommandError::from)
        },
    )?;
    solved.sort_by(|a, b| a.report.frequency_hz.total_cmp(&b.report.frequency_hz));
    let fit = fit(file, &solved, &in_band);
    let lysmer = lysmer(file);
    write_tables(&opts.out, &imp.wavenumbers_rad_m, &solved, &in_band)?;
    if opts.plots {
        write_plots(&opts.out, file, &solved, &fit, calibration, lysmer)?;
    }
    let b = beam(file);
    let lowest = &solved[0].report;
    let report = ImpedanceReport {
        status: "complete",
        config: origin.to_string(),
        beam_bending_stiffness_n_m2: b.bending_stiffness_n_m2,
        beam_mass_kg_per_m: b.mass_kg_per_m,
        wavenumbers_rad_m: imp.wavenumbers_rad_m.clone(),
        static_limit_hz: lowest.frequency_hz,
        static_limit_stiffness_n_per_m2: lowest.equivalent_stiffness_n_per_m2,
        frequencies: solved.iter().map(|s| s.report.clone()).collect(),
        fit,
        calibration_json: imp.calibration_json.clone(),
        calibration_stiffness_n_per_m2: calibration,
        radiation_damping_estimate_n_s_per_m2: lysmer,
        wall_s: t0.elapsed().as_secs_f64(),
        units: "half model (the 2D model's track): force per unit length per displacement, N/m^2; damping N s/m^2",
    };
    let json = serde_json::to_string_pretty(&report).map_err(io)?;
    write_atomic(&opts.out, "impedance.json", json.as_bytes()).map_err(io)?;
    Ok(report)
}

/// The terminal's summary: each frequency's equivalent foundation, the limit, the fit
/// and its scenario lines.
pub fn terminal_table(r: &ImpedanceReport) -> String {
    let mut out = format!(
        "tunnel impedance from the 2.5D ground model ({}), half model; tunnel beam EI = {:.4e} N m^2, m = {:.0} kg/m\n",
        r.config, r.beam_bending_stiffness_n_m2, r.beam_mass_kg_per_m
    );
    out += &format!(
        "{:>9} {:>13} {:>13} {:>13} {:>13} {:>8}\n",
        "f (Hz)", "k* (N/m^2)", "c* (N s/m^2)", "ring xi=0 re", "ring xi=0 im", "time (s)"
    );
    for f in &r.frequencies {
        out += &format!(
            "{:>9.3} {:>13.4e} {:>13.4e} {:>13.4e} {:>13.4e} {:>8.1}\n",
            f.frequency_hz,
            f.equivalent_stiffness_n_per_m2,
            f.equivalent_damping_n_s_per_m2,
            f.ring_n_per_m2[0][0],
            f.ring_n_per_m2[0][1],
            f.wall_s
        );
    }
    out += &format!(
        "limit w -> 0 ({} Hz): k* = {:.4e} N/m^2",
        r.static_limit_hz, r.static_limit_stiffness_n_per_m2
    );
    if let Some(k) = r.calibration_stiffness_n_per_m2 {
        out += &format!(
            "; static 3D calibration {k:.4e} (ratio {:.3})",
            r.static_limit_stiffness_n_per_m2 / k
        );
    }
    out += "\n";
    out += &format!(
        "fit {}-{} Hz: k = {:.4e} N/m^2 (spread {:.2e}), c = {:.4e} N s/m^2 (spread {:.2e}; radiation damping estimate today, Lysmer's analogue: {:.4e})\n",
        r.fit.lowest_hz,
        r.fit.highest_hz,
        r.fit.stiffness_n_per_m2,
        r.fit.stiffness_spread_n_per_m2,
        r.fit.damping_n_s_per_m2,
        r.fit.damping_spread_n_s_per_m2,
        r.radiation_damping_estimate_n_s_per_m2
    );
    out += &format!("{}\n{}\n", r.fit.scenario_lines[0], r.fit.scenario_lines[1]);
    out += &format!("total {:.1} s\n", r.wall_s);
    out
}
