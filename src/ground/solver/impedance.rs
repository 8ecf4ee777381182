//! The tunnel's dynamic impedance from the 2.5D ground model, per unit length of the
//! half model, and the foundation of the 2D model it stands for.
//!
//! - **The rigid ring**: the soil alone (`ground::model::section::rigid_ring`), its nodes on the
//!   lining's outer surface moving together vertically; a unit force per unit length on
//!   that one unknown, at wavenumber ξ along the track: Z_ring(ξ, ω) = 1 / u. This is
//!   what the 2D model's Winkler spring and dashpot under the tunnel beam represent.
//! - **The invert**: the whole tunnel in the ground; a unit line force at the lining's
//!   inner invert on the centreline (the half model takes ½): Z_invert = ½ / u_invert.
//!   It holds the lining's ovalling and the tunnel's own mass too.
//!
//! **The equivalent Winkler foundation** (Dieterman & Metrikine 1996, "The equivalent
//! stiffness of a half-space interacting with a beam", Eur. J. Mech. A/Solids 15(1)):
//! the tunnel beam of the 2D model (bending stiffness EI, mass m per unit length) on the
//! ground, under a harmonic point force, moves at the load as
//! u = (1/2π) ∫ dξ / (EIξ⁴ − mω² + Z_ring(ξ, ω)); the complex constant k*(ω) that gives
//! the beam the same displacement on a Winkler foundation solves
//! ∫ dξ / (EIξ⁴ + a) = (π/√2) EI^{−1/4} a^{−3/4}, a = k* − mω² (the principal branch,
//! exact for a off the negative real axis). Its real part is the spring, Im k*/ω the
//! dashpot, at that frequency.

use num_complex::Complex64 as C;

use super::system::{GroundSolveError, PointWeights, ReducedModel, System, XiOptions};
use crate::ground::model::section::GroundMesh;

/// The tunnel beam of the 2D model (half model): what the foundation carries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Beam {
    pub bending_stiffness_n_m2: f64,
    pub mass_kg_per_m: f64,
}

/// Where the impedance is taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Load {
    /// The rigid ring's tied unknown (`GroundMesh::tied`).
    RigidRing,
    /// A vertical line force at a section point (½ of it on the centreline plane).
    Point([f64; 2]),
}

/// One frequency's impedance, half model, N/m².
#[derive(Clone, Debug)]
pub struct Impedance {
    pub frequency_hz: f64,
    /// Z at each wavenumber asked for.
    pub z: Vec<C>,
    /// The equivalent Winkler foundation k*(ω), if a beam was given.
    pub equivalent: Option<C>,
    /// The wavenumber range the reduced model covers, its snapshots and residual.
    pub xi_max_rad_m: f64,
    pub snapshots: Vec<f64>,
    pub max_residual: f64,
    /// Points of the equivalent foundation's quadrature over ξ.
    pub quadrature_points: usize,
    pub dofs: usize,
}

/// The impedance at wavenumbers `xis` at one frequency, and the equivalent Winkler
/// foundation of `beam` on it. The reduced model over ξ covers the wavenumbers asked
/// for and, for the beam, up to where EIξ⁴ exceeds the rest of the beam's dynamic
/// stiffness a thousandfold (the rest of the integral is then 1/(3EIξ³) to 0.1 %).
/// `sys` is the mesh's system at the frequency (`System::assemble`).
pub fn impedance(
    mut sys: System,
    mesh: &GroundMesh,
    frequency_hz: f64,
    load: Load,
    xis: &[f64],
    beam: Option<&Beam>,
    opts: &XiOptions,
) -> Result<Impedance, GroundSolveError> {
    let omega = 2.0 * std::f64::consts::PI * frequency_hz;
    let (weights, share) = match load {
        Load::RigidRing => {
            let e = sys.tied_equation.ok_or_else(|| GroundSolveError::Outside {
                what: "the rigid ring (the mesh has no tied nodes)".into(),
                x: 0.0,
                y: 0.0,
            })?;
            (
                PointWeights {
                    entries: [vec![], vec![(e, 1.0)], vec![]],
                },
                1.0,
            )
        }
        Load::Point(p) => (
            sys.point_weights(mesh, p, "the impedance's load point")?,
            if p[0] == 0.0 { 0.5 } else { 1.0 },
        ),
    };
    let mut f = vec![C::new(0.0, 0.0); sys.n];
    for &(r, w) in &weights.entries[1] {
        f[r as usize] += C::from(w * share);
    }
    let recv = [weights];
    let mut rm = ReducedModel::new(&sys, f, &recv);
    let z_of = |rm: &ReducedModel, xi: f64| share / rm.at(xi)[0][1];
    let table_max = xis.iter().copied().fold(0.0, f64::max);
    let mut xi_max = table_max.max(1e-3);
    if let Some(b) = beam {
        rm.snapshot(&mut sys, 0.0, frequency_hz)?;
        let a0 = (z_of(&rm, 0.0) - b.mass_kg_per_m * omega * omega).norm();
        xi_max = xi_max.max(6.0 * (a0 / b.bending_stiffness_n_m2).powf(0.25));
        for xi in [0.5 * xi_max, xi_max] {
            rm.snapshot(&mut sys, xi, frequency_hz)?;
        }
    } else {
        for xi in [0.0, 0.5 * xi_max, xi_max] {
            rm.snapshot(&mut sys, xi, frequency_hz)?;
        }
    }
    let mut max_residual = rm.refine(&mut sys, xi_max, opts, frequency_hz)?;
    let mut equivalent = None;
    let mut quadrature_points = 0;
    if let Some(b) = beam {
        // widen until EIξ⁴ dominates at the range's end
        for _ in 0..8 {
            let a = (z_of(&rm, xi_max) - b.mass_kg_per_m * omega * omega).norm();
            if b.bending_stiffness_n_m2 * xi_max.powi(4) >= 1e3 * a {
                break;
            }
            xi_max *= 2.0;
            rm.snapshot(&mut sys, xi_max, frequency_hz)?;
            max_residual = rm.refine(&mut sys, xi_max, opts, frequency_hz)?;
        }
        let (k, n) = equivalent_winkler(b, omega, &|xi| z_of(&rm, xi), xi_max, 1e-6);
        equivalent = Some(k);
        quadrature_points = n;
    }
    Ok(Impedance {
        frequency_hz,
        z: xis.iter().map(|&xi| z_of(&rm, xi)).collect(),
        equivalent,
        xi_max_rad_m: xi_max,
        snapshots: rm.snapshots.clone(),
        max_residual,
        quadrature_points,
        dofs: sys.n,
    })
}

/// The equivalent Winkler foundation k*(ω) of `beam` on a foundation of impedance
/// `z(ξ)` (N/m² at ξ ≥ 0, even in ξ), integrating over [0, ξ_max] by adaptive Simpson
/// to the relative tolerance `tol`, with the rest as 1/(3EIξ_max³). Returns k* and the
/// number of points.
pub fn equivalent_winkler(
    beam: &Beam,
    omega: f64,
    z: &dyn Fn(f64) -> C,
    xi_max: f64,
    tol: f64,
) -> (C, usize) {
    let ei = beam.bending_stiffness_n_m2;
    let mw2 = beam.mass_kg_per_m * omega * omega;
    let g = |xi: f64| 1.0 / (ei * xi.powi(4) - mw2 + z(xi));
    let mut points = 0usize;
    // the first pass over 64 panels, then each refined to its share of the tolerance
    let n0 = 64;
    let h = xi_max / n0 as f64;
    let mut total = C::new(0.0, 0.0);
    let mut panels = vec![];
    for i in 0..n0 {
        let (a, b) = (i as f64 * h, (i + 1) as f64 * h);
        let (fa, fm, fb) = (g(a), g(0.5 * (a + b)), g(b));
        points += 3;
        let s = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
        total += s;
        panels.push((a, b, fa, fm, fb, s));
    }
    let scale = total.norm().max(1e-300);
    let mut result = C::new(0.0, 0.0);
    #[allow(clippy::type_complexity)]
    fn simpson(
        g: &dyn Fn(f64) -> C,
        p: (f64, f64, C, C, C, C),
        eps: f64,
        depth: usize,
        points: &mut usize,
    ) -> C {
        let (a, b, fa, fm, fb, s) = p;
        let m = 0.5 * (a + b);
        let (fl, fr) = (g(0.5 * (a + m)), g(0.5 * (m + b)));
        *points += 2;
        let sl = (m - a) / 6.0 * (fa + 4.0 * fl + fm);
        let sr = (b - m) / 6.0 * (fm + 4.0 * fr + fb);
        if depth == 0 || (sl + sr - s).norm() <= 15.0 * eps {
            return sl + sr + (sl + sr - s) / 15.0;
        }
        simpson(g, (a, m, fa, fl, fm, sl), 0.5 * eps, depth - 1, points)
            + simpson(g, (m, b, fm, fr, fb, sr), 0.5 * eps, depth - 1, points)
    }
    for p in panels {
        result += simpson(&g, p, tol * scale / n0 as f64, 30, &mut points);
    }
    // ∫_{-∞}^{∞} = 2 (∫_0^ξmax + 1/(3EIξmax³))
    let whole = 2.0 * (result + 1.0 / (3.0 * ei * xi_max.powi(3)));
    // a^{−3/4} = whole √2 EI^{1/4} / π
    let g34 = whole * std::f64::consts::SQRT_2 * ei.powf(0.25) / std::f64::consts::PI;
    let a = g34.powf(-4.0 / 3.0);
    (a + mw2, points)
}

/// The spring and dashpot per unit length, k + iωc, closest in the least-squares sense
/// to the equivalent foundation at the given (ω, k*) pairs: k the mean of Re k*, c the
/// least-squares slope of Im k* against ω through the origin.
pub fn fit_spring_dashpot(points: &[(f64, C)]) -> Option<(f64, f64)> {
    if points.is_empty() {
        return None;
    }
    let k = points.iter().map(|p| p.1.re).sum::<f64>() / points.len() as f64;
    let (num, den) = points
        .iter()
        .fold((0.0, 0.0), |(n, d), p| (n + p.0 * p.1.im, d + p.0 * p.0));
    Some((k, num / den))
}

#[cfg(test)]
mod tests {
    use super::*;

    const BEAM: Beam = Beam {
        bending_stiffness_n_m2: 34.5e9 * 125.0,
        mass_kg_per_m: 2500.0 * 6.5,
    };

    /// On a constant foundation the equivalent foundation is that constant, below and
    /// above the beam's cut-on frequency (where a = k − mω² turns negative and only the
    /// damping keeps it off the branch cut): the quadrature to 1e-6 and the tail to
    /// 1e-3 of the tail, which at ξ_max = 6 (|a|/EI)^{1/4} is 1/(3·6³·...) of the whole.
    #[test]
    fn a_constant_foundation_is_its_own_equivalent() {
        for (f, k, c) in [(0.5, 2.6e7, 2.2e6), (5.0, 2.6e7, 2.2e6), (60.0, 2.6e7, 1e5)] {
            let omega = 2.0 * std::f64::consts::PI * f;
            let z = C::new(k, omega * c);
            let a = (z - BEAM.mass_kg_per_m * omega * omega).norm();
            let xi_max = 6.0 * (1e3 * a / BEAM.bending_stiffness_n_m2).powf(0.25);
            let (eq, _) = equivalent_winkler(&BEAM, omega, &|_| z, xi_max, 1e-8);
            assert!(
                (eq - z).norm() < 1e-5 * z.norm(),
                "{f} Hz: {eq} against {z}"
            );
        }
    }

    /// A foundation stiffer at short wavelengths is worth more than its ξ = 0 value and
    /// less than its value at the beam's own wavenumber scale.
    #[test]
    fn a_wavenumber_dependent_foundation_lies_between_its_values() {
        let k0 = 2.6e7;
        let xi0 = (k0 / BEAM.bending_stiffness_n_m2).powf(0.25);
        let z = |xi: f64| C::new(k0 * (1.0 + (xi / xi0).powi(2)), 1.0);
        let (eq, _) = equivalent_winkler(&BEAM, 1e-3, &z, 200.0 * xi0, 1e-8);
        assert!(eq.re > k0 && eq.re < z(2.0 * xi0).re, "{eq}");
    }

    #[test]
    fn the_fit_recovers_a_spring_and_dashpot() {
        let pts: Vec<(f64, C)> = [10.0, 50.0, 200.0]
            .iter()
            .map(|&w| (w, C::new(3e7, w * 2e6)))
            .collect();
        let (k, c) = fit_spring_dashpot(&pts).unwrap();
        assert!((k - 3e7).abs() < 1e-6 * 3e7 && (c - 2e6).abs() < 1e-6 * 2e6);
        assert!(fit_spring_dashpot(&[]).is_none());
    }
}
