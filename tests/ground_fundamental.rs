//! The closed-form fundamental solutions the 2.5D ground model will be tested against
//! (src/ground/fundamental.rs), each checked against something independent of it:
//! - Stokes' harmonic point load tends to Kelvin's static solution as ω → 0, and it
//!   satisfies the damped Navier equation away from the load (finite differences);
//! - the line load (Kausel's Hankel-function form) equals Stokes' point load
//!   integrated along the line, in-plane and antiplane;
//! - the point load in the wavenumber domain along the track, transformed back over
//!   ξ, is Stokes's point load; at ξ = 0 it is the line load;
//! - the Rayleigh speed matches its exact values at ν = 0.25 and 0.5 and Viktorov's
//!   approximation elsewhere.

use num_complex::Complex64 as C;
use trackdyn::ground::model::material::{rayleigh_speed, Solid};
use trackdyn::ground::reference::{kelvin, line_load, stokes, stokes_wavenumber};

/// The paper's soil (60 MPa, 1900 kg/m³): a shear wave of 108 m/s.
fn soil(loss: f64) -> Solid {
    Solid {
        youngs_modulus_pa: 60e6,
        poisson_ratio: 0.35,
        density_kg_m3: 1900.0,
        loss_factor: loss,
    }
}

#[test]
fn stokes_tends_to_kelvin_as_the_frequency_vanishes_and_radiates_the_point_force_power() {
    // At ω r / c ≈ 1e-3 the real part is Kelvin's to (ωr/c)² = 1e-6 (and the near-field
    // term's cancellation costs 1e-16 / 1e-6 of precision): 1e-5. The imaginary part
    // is the radiation: −ω (1/α³ + 2/β³) δᵢⱼ / (12πρ), the power a point force puts
    // into the full space, ω²F²(1/α³ + 2/β³)/(24πρ) (the ω r/c → 0 expansion of the
    // three terms; Aki & Richards' eq. 4.23), uniform near the load to (ωr/c)²: 1e-3.
    let s = soil(0.0);
    let w = 1e-2;
    let (a, b) = (s.compression_speed().re, s.shear_speed().re);
    let radiation =
        -w * (1.0 / a.powi(3) + 2.0 / b.powi(3)) / (12.0 * std::f64::consts::PI * s.density_kg_m3);
    for x in [[10.0, 0.0, 0.0], [3.0, -4.0, 12.0], [0.0, 0.0, 5.0]] {
        let g = stokes(&s, w, x);
        let k = kelvin(&s, x);
        let scale = k[0][0].abs().max(k[2][2].abs());
        for i in 0..3 {
            for j in 0..3 {
                assert!(
                    (g[i][j].re - k[i][j]).abs() < 1e-5 * scale,
                    "{x:?} {i}{j}: {} against {}",
                    g[i][j],
                    k[i][j]
                );
                let want = if i == j { radiation } else { 0.0 };
                assert!(
                    (g[i][j].im - want).abs() < 1e-3 * radiation.abs(),
                    "{x:?} {i}{j}: imaginary part {} against {want}",
                    g[i][j].im
                );
            }
        }
    }
}

#[test]
fn stokes_satisfies_the_damped_navier_equation_away_from_the_load() {
    // μ∇²u + (λ + μ)∇(∇·u) + ρω²u = 0 for each load direction, by central differences
    // of step h = λ_S / 400 (error of order (kh)² ≈ 2.5e-4 of the terms).
    let s = soil(0.05);
    let w = 2.0 * std::f64::consts::PI * 40.0;
    let (mu, la, rho) = (s.mu(), s.lambda(), s.density_kg_m3);
    let h = s.shear_speed().norm() / 40.0 / 400.0;
    let x0 = [4.0, 3.0, -2.0];
    let u = |x: [f64; 3], j: usize| -> [C; 3] {
        let g = stokes(&s, w, x);
        [g[0][j], g[1][j], g[2][j]]
    };
    let at = |d: [f64; 3]| [x0[0] + d[0], x0[1] + d[1], x0[2] + d[2]];
    let e = |k: usize, a: f64| {
        let mut d = [0.0; 3];
        d[k] = a;
        d
    };
    for j in 0..3 {
        let u0 = u(x0, j);
        // ∂²u_i/∂x_k∂x_l by central differences.
        let d2 = |i: usize, k: usize, l: usize| -> C {
            if k == l {
                (u(at(e(k, h)), j)[i] - 2.0 * u0[i] + u(at(e(k, -h)), j)[i]) / (h * h)
            } else {
                let p = |a: f64, b: f64| {
                    let mut d = e(k, a);
                    d[l] += b;
                    u(at(d), j)[i]
                };
                (p(h, h) - p(h, -h) - p(-h, h) + p(-h, -h)) / (4.0 * h * h)
            }
        };
        for (i, ui) in u0.iter().enumerate() {
            let lap: C = (0..3).map(|k| d2(i, k, k)).sum();
            let grad_div: C = (0..3).map(|k| d2(k, i, k)).sum();
            let inertia = rho * w * w * ui;
            let residual = mu * lap + (la + mu) * grad_div + inertia;
            let scale = (mu * lap).norm() + inertia.norm();
            assert!(
                residual.norm() < 2e-3 * scale,
                "load {j}, component {i}: residual {} of {scale}",
                residual.norm()
            );
        }
    }
}

/// The composite Simpson weight of point k of 0..=n (n even), without h/3.
fn simpson(k: usize, n: usize) -> f64 {
    if k == 0 || k == n {
        1.0
    } else if k % 2 == 1 {
        4.0
    } else {
        2.0
    }
}

/// ∫ G(x, y, z) dx over the line by the composite Simpson rule, to where the damped
/// waves have died out.
fn integrated(s: &Solid, w: f64, y: f64, z: f64) -> [[C; 3]; 3] {
    let (h, n) = (0.01, 60_000); // 600 m each way; the decay length is 17 m at 20 Hz
    let mut acc = [[C::new(0.0, 0.0); 3]; 3];
    for k in 0..=n {
        let x = k as f64 * h;
        let wgt = simpson(k, n);
        // Both sides: the integrand is even in x for the components used here.
        let f = 2.0;
        let g = stokes(s, w, [x, y, z]);
        for (a, row) in acc.iter_mut().zip(g) {
            for (b, v) in a.iter_mut().zip(row) {
                *b += v * (wgt * f * h / 3.0);
            }
        }
    }
    acc
}

#[test]
fn the_line_load_is_the_point_load_integrated_along_the_line() {
    let s = soil(0.1);
    for (f_hz, y, z) in [(20.0, 10.0, 0.0), (20.0, 3.0, -4.0), (40.0, 0.0, 5.0)] {
        let w = 2.0 * std::f64::consts::PI * f_hz;
        let (inplane, antiplane) = line_load(&s, w, y, z).unwrap();
        let g = integrated(&s, w, y, z);
        let scale = inplane[0][0].norm().max(inplane[1][1].norm());
        for i in 0..2 {
            for j in 0..2 {
                // Simpson at 0.01 m against a 5 m shear wavelength: 1e-8 relative; the
                // tail beyond 600 m: e^-35. 1e-5 leaves room for the Bessel functions.
                let d = (inplane[i][j] - g[i + 1][j + 1]).norm();
                assert!(
                    d < 1e-5 * scale,
                    "{f_hz} Hz ({y}, {z}) {i}{j}: Hankel {} against integrated {}",
                    inplane[i][j],
                    g[i + 1][j + 1]
                );
            }
        }
        let d = (antiplane - g[0][0]).norm();
        assert!(
            d < 1e-5 * antiplane.norm(),
            "{f_hz} Hz antiplane: {antiplane} against {}",
            g[0][0]
        );
    }
}

#[test]
fn the_rayleigh_speed_matches_its_exact_values_and_viktorovs_approximation() {
    // ν = 0.25: c_R/c_S = sqrt(2 − 2/√3) exactly; ν = 0.5: the root of
    // c⁶ − 8c⁴ + 24c² − 16 = 0, 0.955313.
    assert!((rayleigh_speed(0.25) - (2.0 - 2.0 / 3f64.sqrt()).sqrt()).abs() < 1e-10);
    assert!((rayleigh_speed(0.4999999) - 0.955313).abs() < 1e-5);
    for nu in [0.0, 0.1, 0.2, 0.3, 0.35, 0.4, 0.45] {
        let viktorov = (0.87 + 1.12 * nu) / (1.0 + nu);
        let c = rayleigh_speed(nu);
        assert!(
            (c / viktorov - 1.0).abs() < 5e-3,
            "ν = {nu}: {c} against Viktorov's {viktorov}"
        );
    }
}

#[test]
fn the_point_load_transformed_back_over_the_wavenumber_is_stokes() {
    let s = soil(0.1);
    for (f_hz, x, y, z) in [
        (20.0, 5.0, 10.0, 0.0),
        (20.0, 0.0, 3.0, -4.0),
        (40.0, 8.0, 0.0, 5.0),
    ] {
        let w = 2.0 * std::f64::consts::PI * f_hz;
        // At ξ = 0 the transform is the line load.
        let (inplane, antiplane) = line_load(&s, w, y, z).unwrap();
        let g0 = stokes_wavenumber(&s, w, 0.0, y, z).unwrap();
        assert!((g0[0][0] - antiplane).norm() < 1e-12 * antiplane.norm());
        for i in 0..2 {
            for j in 0..2 {
                assert!((g0[i + 1][j + 1] - inplane[i][j]).norm() < 1e-12 * inplane[0][0].norm());
            }
        }
        // (1/2π) ∫ G̃ e^{−iξx} dξ by Simpson over |ξ| ≤ 40/r (beyond, G̃ ~ e^{−|ξ|r}
        // < 1e-17), with dξ = 2e-3 rad/m: 200 points across the damped branch points
        // (width Im k ≈ 0.06 rad/m at 20 Hz).
        let r = (y * y + z * z).sqrt();
        let (lim, h) = (40.0 / r, 2e-3);
        let n = (2.0 * lim / h).round() as usize / 2 * 2;
        let h = 2.0 * lim / n as f64;
        let mut acc = [[C::new(0.0, 0.0); 3]; 3];
        for k in 0..=n {
            let xi = -lim + k as f64 * h;
            let wgt = simpson(k, n);
            let g = stokes_wavenumber(&s, w, xi, y, z).unwrap();
            let e = C::new(0.0, -xi * x).exp() * (wgt * h / 3.0 / (2.0 * std::f64::consts::PI));
            for (a, row) in acc.iter_mut().zip(g) {
                for (b, v) in a.iter_mut().zip(row) {
                    *b += v * e;
                }
            }
        }
        let want = stokes(&s, w, [x, y, z]);
        let scale = want[0][0]
            .norm()
            .max(want[1][1].norm())
            .max(want[2][2].norm());
        for i in 0..3 {
            for j in 0..3 {
                assert!(
                    (acc[i][j] - want[i][j]).norm() < 1e-4 * scale,
                    "{f_hz} Hz ({x}, {y}, {z}) {i}{j}: transformed back {} against Stokes {}",
                    acc[i][j],
                    want[i][j]
                );
            }
        }
    }
}
