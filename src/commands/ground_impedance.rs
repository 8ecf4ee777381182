//! `trackdyn ground impedance`: the tunnel's dynamic impedance per unit length from the
//! 2.5D ground model (`analysis::ground_impedance`), against frequency and wavenumber,
//! for the ring as a rigid body and for the invert; the equivalent Winkler foundation of
//! the 2D model's tunnel beam; the spring and dashpot fitted over a band, written as the
//! scenario's lines, beside the static calibration and the radiation damping estimate.
//!
//! Every frequency (the file's, and its low ones for the limit ω → 0) solves two
//! meshes: the soil around the rigid ring, and the whole tunnel in the ground. Nothing is
//! written until all are solved; `impedance.json` is written last.

use num_complex::Complex64 as C;
use rayon::prelude::*;
use serde::Serialize;

use super::calibrate::{available_bytes, bar};
use super::ground::{domain, frequency_mesh, invalid, io, Budget, Options};
use super::irregularity::CommandError;
use crate::analysis::ground::{System, XiOptions};
use crate::analysis::ground_impedance::{fit_spring_dashpot, impedance, Beam, Load};
use crate::assess::bands::Band;
use crate::ground::section::rigid_ring;
use crate::output::write_atomic;
use crate::plot;
use crate::scenario::ground::{GeometryKey, GroundFile};

/// One frequency in impedance.json (half model, N/m²).
#[derive(Clone, Debug, Serialize)]
pub struct ImpedanceFrequency {
    pub frequency_hz: f64,
    pub band_hz: Option<f64>,
    /// Solved only for the limit ω → 0 (`impedance.static_limit_hz`).
    pub static_limit: bool,
    /// The equivalent Winkler foundation of the tunnel beam: Re k* and Im k* / ω.
    pub equivalent_stiffness_n_per_m2: f64,
    pub equivalent_damping_n_s_per_m2: f64,
    /// The rigid ring's and the invert's impedance at each of `wavenumbers_rad_m`, as
    /// [re, im].
    pub ring_n_per_m2: Vec<[f64; 2]>,
    pub invert_n_per_m2: Vec<[f64; 2]>,
    pub ring_dofs: usize,
    pub tunnel_dofs: usize,
    pub factorisations: usize,
    pub xi_max_rad_m: f64,
    pub reduced_model_residual: f64,
    pub wall_s: f64,
}

/// The spring and dashpot fitted over the band, and their scenario lines.
#[derive(Clone, Debug, Serialize)]
pub struct Fit {
    pub lowest_hz: f64,
    pub highest_hz: f64,
    pub frequencies_hz: Vec<f64>,
    pub stiffness_n_per_m2: f64,
    pub damping_n_s_per_m2: f64,
    /// How far the equivalent foundation strays from the fit over the band: the
    /// standard deviations of Re k* and of Im k*/ω about the fitted values.
    pub stiffness_spread_n_per_m2: f64,
    pub damping_spread_n_s_per_m2: f64,
    pub scenario_lines: [String; 2],
}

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

/// The tunnel beam of the 2D model for the file's lining: the ring's bending stiffness
/// E π (R⁴ − r⁴)/4 and mass ρ π (R² − r²), halved.
pub fn beam(file: &GroundFile) -> Beam {
    let t = &file.tunnel;
    let (ro, ri) = (
        t.lining_outer_radius_m,
        t.lining_outer_radius_m - t.lining_thickness_m,
    );
    let pi = std::f64::consts::PI;
    Beam {
        bending_stiffness_n_m2: 0.5
            * t.lining_youngs_modulus_gpa
            * 1e9
            * pi
            * (ro.powi(4) - ri.powi(4))
            / 4.0,
        mass_kg_per_m: 0.5 * t.concrete_density_kg_m3 * pi * (ro * ro - ri * ri),
    }
}

struct Solved {
    report: ImpedanceFrequency,
    equivalent: C,
}

fn solve_frequency(
    file: &GroundFile,
    f_hz: f64,
    static_limit: bool,
    budget: &Budget,
) -> Result<Solved, CommandError> {
    let t0 = std::time::Instant::now();
    let (mesh, _) = frequency_mesh(file, f_hz, domain(file))?;
    budget.refuse_mesh(f_hz, &mesh)?;
    let ring = rigid_ring(&mesh).ok_or_else(|| invalid("the rigid ring needs a tunnel".into()))?;
    let omega = 2.0 * std::f64::consts::PI * f_hz;
    let w = &file.wavenumbers;
    let opts = XiOptions {
        residual_tolerance: w.residual_tolerance,
        max_snapshots: w.max_snapshots,
        ..Default::default()
    };
    let xis = &file.impedance.wavenumbers_rad_m;
    let b = beam(file);
    let fail = |e: crate::analysis::ground::GroundSolveError| invalid(e.to_string());
    let (ring_z, ring_dofs) = {
        let sys = System::assemble(&ring, omega).map_err(fail)?;
        let _held = budget.reserve(f_hz, sys.memory_estimate_bytes())?;
        let dofs = sys.n;
        let z = impedance(sys, &ring, f_hz, Load::RigidRing, xis, Some(&b), &opts).map_err(fail)?;
        (z, dofs)
    };
    let lm = mesh.landmarks.expect("a tunnel mesh has its landmarks");
    let (inv_z, tunnel_dofs) = {
        let sys = System::assemble(&mesh, omega).map_err(fail)?;
        let _held = budget.reserve(f_hz, sys.memory_estimate_bytes())?;
        let dofs = sys.n;
        let load = Load::Point([0.0, lm.lining_inner_invert_y_m]);
        let z = impedance(sys, &mesh, f_hz, load, xis, None, &opts).map_err(fail)?;
        (z, dofs)
    };
    let k = ring_z
        .equivalent
        .expect("the ring's impedance has its beam");
    let pair = |v: &[C]| v.iter().map(|z| [z.re, z.im]).collect();
    Ok(Solved {
        report: ImpedanceFrequency {
            frequency_hz: f_hz,
            band_hz: (!static_limit)
                .then(|| Band::at(crate::units::FrequencyHz(f_hz)).ok())
                .flatten()
                .map(|b| b.nominal_hz()),
            static_limit,
            equivalent_stiffness_n_per_m2: k.re,
            equivalent_damping_n_s_per_m2: k.im / omega,
            ring_n_per_m2: pair(&ring_z.z),
            invert_n_per_m2: pair(&inv_z.z),
            ring_dofs,
            tunnel_dofs,
            factorisations: ring_z.snapshots.len() + inv_z.snapshots.len(),
            xi_max_rad_m: ring_z.xi_max_rad_m,
            reduced_model_residual: ring_z.max_residual.max(inv_z.max_residual),
            wall_s: t0.elapsed().as_secs_f64(),
        },
        equivalent: k,
    })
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

/// Run the impedance of a ground file (`origin` its path, or a name for the default)
/// and write it into `opts.out`.
pub fn run(
    file: &GroundFile,
    origin: &str,
    opts: &Options,
) -> Result<ImpedanceReport, CommandError> {
    let t0 = std::time::Instant::now();
    if file.model.geometry != GeometryKey::Tunnel {
        return Err(invalid(format!(
            "model.geometry = \"{}\": the impedance is the tunnel's; use \"tunnel\"",
            super::ground::geometry_name(file.model.geometry)
        )));
    }
    let imp = &file.impedance;
    let freqs = file.frequencies_hz();
    let in_band: Vec<f64> = freqs
        .iter()
        .copied()
        .filter(|&f| f >= imp.fit_lowest_hz * 0.98 && f <= imp.fit_highest_hz * 1.02)
        .collect();
    if in_band.is_empty() {
        return Err(invalid(format!(
            "impedance.fit_lowest_hz = {}, fit_highest_hz = {}: no frequency solved lies in the band (the frequencies run {:.3}-{:.3} Hz)",
            imp.fit_lowest_hz,
            imp.fit_highest_hz,
            freqs.iter().copied().fold(f64::INFINITY, f64::min),
            freqs.iter().copied().fold(0.0, f64::max)
        )));
    }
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
    let mut all: Vec<(f64, bool)> = imp.static_limit_hz.iter().map(|&f| (f, true)).collect();
    all.extend(freqs.iter().map(|&f| (f, false)));
    let limit = file
        .output
        .max_memory_gib
        .map(|g| g * 2f64.powi(30))
        .or_else(|| available_bytes().map(|b| b as f64))
        .unwrap_or(f64::INFINITY);
    let budget = Budget::new(limit);
    let pb = bar(
        opts.progress,
        all.len() as u64,
        "ground impedance: frequencies",
    );
    let mut order: Vec<usize> = (0..all.len()).collect();
    order.sort_by(|&a, &b| all[b].0.total_cmp(&all[a].0));
    let solved: Vec<(usize, Result<Solved, CommandError>)> = order
        .par_iter()
        .map(|&i| {
            let r = solve_frequency(file, all[i].0, all[i].1, &budget);
            pb.inc(1);
            (i, r)
        })
        .collect();
    pb.finish_and_clear();
    let mut solved: Vec<(usize, Solved)> = solved
        .into_iter()
        .map(|(i, r)| r.map(|s| (i, s)))
        .collect::<Result<_, _>>()?;
    solved.sort_by(|a, b| all[a.0].0.total_cmp(&all[b.0].0));
    let b = beam(file);
    // the fit over the band
    let pts: Vec<(f64, C)> = solved
        .iter()
        .filter(|(i, _)| !all[*i].1 && in_band.contains(&all[*i].0))
        .map(|(_, s)| {
            (
                2.0 * std::f64::consts::PI * s.report.frequency_hz,
                s.equivalent,
            )
        })
        .collect();
    let (k_fit, c_fit) = fit_spring_dashpot(&pts).expect("the band holds a frequency");
    let spread = |g: &dyn Fn(&(f64, C)) -> f64| {
        (pts.iter().map(|p| g(p).powi(2)).sum::<f64>() / pts.len() as f64).sqrt()
    };
    let fit = Fit {
        stiffness_spread_n_per_m2: spread(&|p| p.1.re - k_fit),
        damping_spread_n_s_per_m2: spread(&|p| p.1.im / p.0 - c_fit),
        lowest_hz: imp.fit_lowest_hz,
        highest_hz: imp.fit_highest_hz,
        frequencies_hz: in_band.clone(),
        stiffness_n_per_m2: k_fit,
        damping_n_s_per_m2: c_fit,
        scenario_lines: [
            format!("track.foundation.stiffness_n_per_m2 = {k_fit:.6e}"),
            format!("track.foundation.damping_n_s_per_m2 = {c_fit:.4e}"),
        ],
    };
    let t = &file.tunnel;
    let soil = file
        .ground()
        .solids()
        .nth(
            file.ground()
                .medium_at_depth(t.cover_m + t.lining_outer_radius_m),
        )
        .copied()
        .expect("the ground has its half-space");
    let lysmer = 0.5
        * crate::analysis::foundation::radiation_damping_n_s_per_m2(
            &crate::continuum::Material {
                youngs_modulus_pa: soil.youngs_modulus_pa,
                poisson_ratio: soil.poisson_ratio,
            },
            soil.density_kg_m3,
            2.0 * t.lining_outer_radius_m,
        );
    // impedance.csv and winkler.csv
    let xis = &imp.wavenumbers_rad_m;
    let mut icsv = String::from(
        "frequency_hz,wavenumber_rad_m,ring_re_n_per_m2,ring_im_n_per_m2,invert_re_n_per_m2,invert_im_n_per_m2\n",
    );
    let mut wcsv = String::from(
        "frequency_hz,band_hz,equivalent_stiffness_n_per_m2,equivalent_damping_n_s_per_m2,in_fit_band,static_limit\n",
    );
    for (i, s) in &solved {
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
            !all[*i].1 && in_band.contains(&r.frequency_hz),
            r.static_limit
        );
    }
    write_atomic(&opts.out, "impedance.csv", icsv.as_bytes()).map_err(io)?;
    write_atomic(&opts.out, "winkler.csv", wcsv.as_bytes()).map_err(io)?;
    let lowest = &solved[0].1.report;
    if opts.plots {
        let series = |f: &dyn Fn(&ImpedanceFrequency) -> f64| -> Vec<(f64, f64)> {
            solved
                .iter()
                .map(|(_, s)| (s.report.frequency_hz, f(&s.report)))
                .collect()
        };
        let band_line = |label: String, y: f64, color: usize| plot::Line {
            label,
            points: vec![(imp.fit_lowest_hz, y), (imp.fit_highest_hz, y)],
            color,
            markers: false,
        };
        let mut stiff_h = vec![];
        if let Some(k) = calibration {
            stiff_h.push(plot::HLine {
                y: k,
                label: format!("static 3D calibration {k:.3e}"),
            });
        }
        let charts = [
            plot::Chart {
                title: "Equivalent Winkler stiffness of the tunnel beam on the ground (half model)"
                    .into(),
                x_label: "frequency (Hz)".into(),
                y_label: "Re k* (N/m^2)".into(),
                x_log: true,
                lines: vec![
                    plot::Line {
                        label: "2.5D ground model".into(),
                        points: series(&|r| r.equivalent_stiffness_n_per_m2),
                        color: 0,
                        markers: true,
                    },
                    band_line(format!("fit {k_fit:.3e}"), k_fit, 1),
                ],
                hlines: stiff_h,
                legend_lower_left: true,
                ..Default::default()
            },
            plot::Chart {
                title: "Equivalent damping Im k*/omega (half model)".into(),
                x_label: "frequency (Hz)".into(),
                y_label: "N s/m^2".into(),
                x_log: true,
                lines: vec![
                    plot::Line {
                        label: "2.5D ground model".into(),
                        points: series(&|r| r.equivalent_damping_n_s_per_m2),
                        color: 0,
                        markers: true,
                    },
                    band_line(format!("fit {c_fit:.3e}"), c_fit, 1),
                ],
                hlines: vec![plot::HLine {
                    y: lysmer,
                    label: format!("Lysmer's analogue {lysmer:.3e}"),
                }],
                legend_lower_left: true,
                ..Default::default()
            },
        ];
        // the ring's impedance against frequency, a line per tabulated wavenumber
        let per_xi = |part: usize| -> Vec<plot::Line> {
            xis.iter()
                .enumerate()
                .map(|(k, xi)| plot::Line {
                    label: format!("xi = {xi} rad/m"),
                    points: series(&|r| r.ring_n_per_m2[k][part]),
                    color: k,
                    markers: false,
                })
                .collect()
        };
        let ring_chart = |part: usize, what: &str| plot::Chart {
            title: format!("Rigid ring's impedance, {what} part (half model)"),
            x_label: "frequency (Hz)".into(),
            y_label: "N/m^2".into(),
            x_log: true,
            lines: per_xi(part),
            legend_lower_left: true,
            ..Default::default()
        };
        let mut charts = charts.to_vec();
        charts.push(ring_chart(0, "real"));
        charts.push(ring_chart(1, "imaginary"));
        plot::save(&opts.out.join("impedance"), &charts, 1000, 700).map_err(io)?;
    }
    let report = ImpedanceReport {
        status: "complete",
        config: origin.to_string(),
        beam_bending_stiffness_n_m2: b.bending_stiffness_n_m2,
        beam_mass_kg_per_m: b.mass_kg_per_m,
        wavenumbers_rad_m: xis.clone(),
        static_limit_hz: lowest.frequency_hz,
        static_limit_stiffness_n_per_m2: lowest.equivalent_stiffness_n_per_m2,
        frequencies: solved.iter().map(|(_, s)| s.report.clone()).collect(),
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
