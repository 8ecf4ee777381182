//! The tunnel's dynamic impedance per unit length from the 2.5D ground model
//! (`ground::solver::impedance`), frequency by frequency, and the spring and dashpot of
//! the 2D model's foundation fitted to it over a band. `trackdyn ground impedance`
//! tabulates and plots it; `track.foundation.ground_config` (`propagation::foundation`)
//! puts the fit into a scenario.

use num_complex::Complex64 as C;
use serde::{Deserialize, Serialize};

use super::solve::{domain, frequency_mesh, geometry_name, Budget};
use super::GroundRunError;
use crate::assess::bands::Band;
use crate::ground::model::section::rigid_ring;
use crate::ground::solver::impedance::{fit_spring_dashpot, impedance, Beam, Load};
use crate::ground::solver::system::{GroundSolveError, System, XiOptions};
use crate::scenario::ground::{GeometryKey, GroundFile};

fn invalid(s: String) -> GroundRunError {
    GroundRunError::Invalid(format!("error: {s}"))
}

/// One frequency (half model, N/m²).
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
    /// [re, im] (the invert's empty when it was not asked for).
    pub ring_n_per_m2: Vec<[f64; 2]>,
    pub invert_n_per_m2: Vec<[f64; 2]>,
    pub ring_dofs: usize,
    pub tunnel_dofs: usize,
    pub factorisations: usize,
    pub xi_max_rad_m: f64,
    pub reduced_model_residual: f64,
    pub wall_s: f64,
}

/// One frequency solved: its report and the equivalent foundation k*(ω).
pub struct Solved {
    pub report: ImpedanceFrequency,
    pub equivalent: C,
}

/// The spring and dashpot fitted over the band, and their scenario lines.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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

/// The frequencies of the file in its fit band; an error when the geometry has no
/// tunnel or the band holds none. `key` names the file in messages.
pub fn fit_frequencies(file: &GroundFile, key: &str) -> Result<Vec<f64>, GroundRunError> {
    if file.model.geometry != GeometryKey::Tunnel {
        return Err(invalid(format!(
            "{key}model.geometry = \"{}\": the impedance is the tunnel's; use \"tunnel\"",
            geometry_name(file.model.geometry)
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
            "{key}impedance.fit_lowest_hz = {}, fit_highest_hz = {}: no frequency solved lies in the band (the frequencies run {:.3}-{:.3} Hz)",
            imp.fit_lowest_hz,
            imp.fit_highest_hz,
            freqs.iter().copied().fold(f64::INFINITY, f64::min),
            freqs.iter().copied().fold(0.0, f64::max)
        )));
    }
    Ok(in_band)
}

/// Solve one frequency: the soil around the rigid ring (its impedance and the tunnel
/// beam's equivalent foundation), and with `with_invert` the whole tunnel in the ground
/// (the invert's point impedance).
pub fn solve_frequency(
    file: &GroundFile,
    f_hz: f64,
    static_limit: bool,
    with_invert: bool,
    budget: &Budget,
) -> Result<Solved, GroundRunError> {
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
    let fail = |e: GroundSolveError| invalid(e.to_string());
    let (ring_z, ring_dofs) = {
        let sys = System::assemble(&ring, omega).map_err(fail)?;
        let _held = budget.reserve(f_hz, sys.memory_estimate_bytes())?;
        let dofs = sys.n;
        let z = impedance(sys, &ring, f_hz, Load::RigidRing, xis, Some(&b), &opts).map_err(fail)?;
        (z, dofs)
    };
    let (invert, tunnel_dofs) = if with_invert {
        let lm = mesh.landmarks.expect("a tunnel mesh has its landmarks");
        let sys = System::assemble(&mesh, omega).map_err(fail)?;
        let _held = budget.reserve(f_hz, sys.memory_estimate_bytes())?;
        let dofs = sys.n;
        let load = Load::Point([0.0, lm.lining_inner_invert_y_m]);
        let z = impedance(sys, &mesh, f_hz, load, xis, None, &opts).map_err(fail)?;
        (Some(z), dofs)
    } else {
        (None, 0)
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
            invert_n_per_m2: invert.as_ref().map_or(vec![], |z| pair(&z.z)),
            ring_dofs,
            tunnel_dofs,
            factorisations: ring_z.snapshots.len()
                + invert.as_ref().map_or(0, |z| z.snapshots.len()),
            xi_max_rad_m: ring_z.xi_max_rad_m,
            reduced_model_residual: invert.as_ref().map_or(ring_z.max_residual, |z| {
                ring_z.max_residual.max(z.max_residual)
            }),
            wall_s: t0.elapsed().as_secs_f64(),
        },
        equivalent: k,
    })
}

/// The spring and dashpot over the band's frequencies (`in_band`, of
/// [`fit_frequencies`]), their spread and scenario lines.
pub fn fit(file: &GroundFile, solved: &[Solved], in_band: &[f64]) -> Fit {
    let pts: Vec<(f64, C)> = solved
        .iter()
        .filter(|s| !s.report.static_limit && in_band.contains(&s.report.frequency_hz))
        .map(|s| {
            (
                2.0 * std::f64::consts::PI * s.report.frequency_hz,
                s.equivalent,
            )
        })
        .collect();
    let (k, c) = fit_spring_dashpot(&pts).expect("the band holds a frequency");
    let spread = |g: &dyn Fn(&(f64, C)) -> f64| {
        (pts.iter().map(|p| g(p).powi(2)).sum::<f64>() / pts.len() as f64).sqrt()
    };
    Fit {
        lowest_hz: file.impedance.fit_lowest_hz,
        highest_hz: file.impedance.fit_highest_hz,
        frequencies_hz: in_band.to_vec(),
        stiffness_n_per_m2: k,
        damping_n_s_per_m2: c,
        stiffness_spread_n_per_m2: spread(&|p| p.1.re - k),
        damping_spread_n_s_per_m2: spread(&|p| p.1.im / p.0 - c),
        scenario_lines: [
            format!("track.foundation.stiffness_n_per_m2 = {k:.6e}"),
            format!("track.foundation.damping_n_s_per_m2 = {c:.4e}"),
        ],
    }
}

/// The radiation damping estimate of `calibrate-foundation` for the soil at the
/// tunnel's centre (Lysmer's analogue, half model).
pub fn lysmer(file: &GroundFile) -> f64 {
    let t = &file.tunnel;
    let ground = file.ground();
    let soil = ground
        .solids()
        .nth(ground.medium_at_depth(t.cover_m + t.lining_outer_radius_m))
        .copied()
        .expect("the ground has its half-space");
    0.5 * crate::foundation3d::solver::calibration::radiation_damping_n_s_per_m2(
        &crate::foundation3d::model::Material {
            youngs_modulus_pa: soil.youngs_modulus_pa,
            poisson_ratio: soil.poisson_ratio,
        },
        soil.density_kg_m3,
        2.0 * t.lining_outer_radius_m,
    )
}
