//! The 2.5D tunnel–ground model (src/ground, src/analysis/ground.rs) against
//! closed-form solutions and the laws it must keep (docs/ground.md gives the
//! tolerances' reasons):
//! - the full space at ξ = 0 against the 2D line load (Kausel's Hankel-function form);
//! - the full space's point load, through the inverse transform over ξ, against
//!   Stokes' solution, and the power it puts in against the closed-form radiated power;
//! - the half-space's surface load: the Boussinesq limit as f → 0, the Rayleigh wave's
//!   speed and its 1/√r decay;
//! - the PML moved out by a wavelength; reciprocity of source and receiver;
//! - the soil's impedance to a rigid ring in the full space against the rigid cylinder's
//!   closed form.

use num_complex::Complex64 as C;
use trackdyn::ground::model::material::{rayleigh_speed, Solid};
use trackdyn::ground::model::section::{
    build, sizing, Domain, Geometry, Ground, GroundMesh, Tunnel,
};
use trackdyn::ground::reference::{line_load, stokes};
use trackdyn::ground::solver::system::{
    frequency_response, wavenumber_response, SectionReceiver, SectionSource, System, XiOptions,
};

const TAU: f64 = 2.0 * std::f64::consts::PI;

/// The paper's soil (60 MPa, 1900 kg/m³, Poisson 0.35): a shear wave of 108 m/s.
fn soil(loss: f64) -> Solid {
    Solid {
        youngs_modulus_pa: 60e6,
        poisson_ratio: 0.35,
        density_kg_m3: 1900.0,
        loss_factor: loss,
    }
}

fn homogeneous(s: Solid) -> Ground {
    Ground {
        layers: vec![],
        halfspace: s,
    }
}

/// A mesh of the default density: 6 elements a shear wavelength, at most 2 m, a PML
/// half a wavelength thick absorbing 4 nepers.
fn mesh(g: &Geometry, ground: &Ground, f: f64, domain: Domain, per_wavelength: f64) -> GroundMesh {
    let z = sizing(ground, f, per_wavelength, 2.0, 0.5, 4.0);
    build(g, ground, domain, z).unwrap()
}

fn unit_at(p: [f64; 2]) -> SectionSource {
    SectionSource {
        point: p,
        force_n: 1.0,
    }
}

fn rel(a: C, b: C) -> f64 {
    (a - b).norm() / b.norm()
}

#[test]
fn the_full_space_at_zero_wavenumber_is_the_line_load() {
    // 5 %: the tolerance. What limits it is the mesh's dispersion: at 6 nine-node
    // elements a wavelength the phase drifts by about 0.3 % of a wavelength per
    // wavelength travelled, so at 80 Hz and 20 m (15 wavelengths) the complex value
    // is 7 % off while its magnitude is within 1 %; there the complex difference is
    // held to 10 % (docs/ground.md, the convergence table).
    let s = soil(0.05);
    let g = homogeneous(s);
    let pts = [
        [5.0, 0.0],
        [10.0, 0.0],
        [20.0, 0.0],
        [0.0, -10.0],
        [7.0, 7.0],
    ];
    for f in [5.0, 10.0, 20.0, 40.0, 80.0] {
        let m = mesh(
            &Geometry::FullSpace,
            &g,
            f,
            Domain {
                half_width_m: 21.0,
                depth_m: 21.0,
            },
            6.0,
        );
        let u = wavenumber_response(&m, f, 0.0, &[unit_at([0.0, 0.0])], &pts).unwrap();
        for (p, ui) in pts.iter().zip(&u[0]) {
            let (g2, _) = line_load(&s, TAU * f, p[0], p[1]).unwrap();
            // model components (across, vertical); the line load's (y, z)
            for (c, want) in [(0, g2[0][1]), (1, g2[1][1])] {
                if want.norm() < 1e-3 * g2[1][1].norm() {
                    assert!(ui[c].norm() < 1e-3 * g2[1][1].norm(), "{f} Hz {p:?} {c}");
                    continue;
                }
                let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
                let wavelengths = r * f / s.shear_speed().re;
                let complex_tol = if wavelengths > 10.0 { 0.10 } else { 0.05 };
                assert!(
                    rel(ui[c], want) < complex_tol,
                    "{f} Hz at {p:?}, component {c}: {} against {want} ({:.3})",
                    ui[c],
                    rel(ui[c], want)
                );
                assert!(
                    (ui[c].norm() / want.norm() - 1.0).abs() < 0.05,
                    "{f} Hz at {p:?}, component {c}: magnitude {} against {}",
                    ui[c].norm(),
                    want.norm()
                );
            }
        }
    }
}

/// The point load's response at section points and along-track distances.
fn point_response(
    m: &GroundMesh,
    f: f64,
    src: [f64; 2],
    pts: &[[f64; 2]],
    along: &[f64],
    opts: &XiOptions,
) -> Vec<Vec<[C; 3]>> {
    let recv: Vec<SectionReceiver> = pts
        .iter()
        .map(|&p| SectionReceiver {
            point: p,
            along_m: along.to_vec(),
        })
        .collect();
    let g = Ground {
        layers: vec![],
        halfspace: m.media[0],
    };
    let kr = TAU * f / (rayleigh_speed(g.halfspace.poisson_ratio) * g.slowest_shear_speed());
    let d_min = pts
        .iter()
        .map(|p| ((p[0] - src[0]).powi(2) + (p[1] - src[1]).powi(2)).sqrt())
        .fold(f64::INFINITY, f64::min)
        .max(m.sizing.element_m);
    let xi_max = 1.1 * kr + 10.0 / d_min;
    let r = frequency_response(m, f, &unit_at(src), &recv, xi_max, opts, 1e12).unwrap();
    assert!(
        r.converged,
        "{f} Hz: quadrature error {}",
        r.estimated_error
    );
    r.u
}

#[test]
fn the_full_space_point_load_through_the_wavenumber_transform_is_stokes() {
    // 5 %: the tolerance; the quadrature's own error is held below 1 % and the
    // reduced model's residual below 1e-6, so what remains is the mesh's (as for the
    // line load, well inside 5 % at these distances and frequencies). The 40 and 80 Hz
    // cases are the ignored test below (minutes).
    let s = soil(0.05);
    let g = homogeneous(s);
    let pts = [
        [5.0, 0.0],
        [10.0, 0.0],
        [20.0, 0.0],
        [0.0, -10.0],
        [7.0, 7.0],
    ];
    let along = [0.0, 5.0];
    for f in [5.0, 20.0] {
        stokes_case(&g, &s, f, &pts, &along, 0.05);
    }
}

fn stokes_case(g: &Ground, s: &Solid, f: f64, pts: &[[f64; 2]], along: &[f64], tol: f64) {
    let dom = Domain {
        half_width_m: 21.0,
        depth_m: 21.0,
    };
    let m = mesh(&Geometry::FullSpace, g, f, dom, 6.0);
    let u = point_response(&m, f, [0.0, 0.0], pts, along, &XiOptions::default());
    for (i, p) in pts.iter().enumerate() {
        for (j, &x) in along.iter().enumerate() {
            let e = stokes(s, TAU * f, [x, p[0], p[1]]);
            // model (across, vertical, along) against Stokes's (along x, y, z) for a
            // force along z
            for (c, want) in [(0, e[1][2]), (1, e[2][2]), (2, e[0][2])] {
                if want.norm() < 1e-2 * e[2][2].norm() {
                    continue;
                }
                assert!(
                    rel(u[i][j][c], want) < tol,
                    "{f} Hz at {p:?}, x = {x}, component {c}: {} against {want} ({:.3})",
                    u[i][j][c],
                    rel(u[i][j][c], want)
                );
            }
        }
    }
}

#[test]
#[ignore = "minutes: the 40 and 80 Hz point loads (docs/ground.md)"]
fn the_full_space_point_load_is_stokes_to_80_hz() {
    let s = soil(0.05);
    let g = homogeneous(s);
    let along = [0.0, 5.0];
    stokes_case(
        &g,
        &s,
        40.0,
        &[[5.0, 0.0], [10.0, 0.0], [20.0, 0.0], [0.0, -10.0]],
        &along,
        0.05,
    );
    // at 80 Hz, 20 m is 15 wavelengths: the dispersion limit of the line-load test
    stokes_case(
        &g,
        &s,
        80.0,
        &[[5.0, 0.0], [10.0, 0.0], [0.0, -10.0], [7.0, 7.0]],
        &along,
        0.05,
    );
    stokes_case(&g, &s, 80.0, &[[20.0, 0.0]], &along, 0.10);
}

#[test]
fn the_power_a_point_force_puts_into_the_full_space_is_the_radiated_power() {
    // Undamped soil: all the power −(ω/2) Im u(source) leaves through the PML, and in
    // closed form it is ω²(1/α³ + 2/β³)/(24πρ) per unit force squared (Aki & Richards
    // eq. 4.23 at r → 0). The source point's imaginary part is regular (its real part
    // is the mesh's), so a tight quadrature gives it to 1 %.
    let s = soil(0.0);
    let g = homogeneous(s);
    let opts = XiOptions {
        tolerance: 1e-4,
        residual_tolerance: 1e-8,
        ..Default::default()
    };
    for f in [5.0, 10.0] {
        let m = mesh(
            &Geometry::FullSpace,
            &g,
            f,
            Domain {
                half_width_m: 12.0,
                depth_m: 12.0,
            },
            6.0,
        );
        let u = point_response(&m, f, [0.0, 0.0], &[[0.0, 0.0], [6.0, 0.0]], &[0.0], &opts);
        let w = TAU * f;
        let p_in = -0.5 * w * u[0][0][1].im;
        let (a, b) = (s.compression_speed().re, s.shear_speed().re);
        let p_rad = w * w * (1.0 / a.powi(3) + 2.0 / b.powi(3))
            / (24.0 * std::f64::consts::PI * s.density_kg_m3);
        assert!(
            (p_in / p_rad - 1.0).abs() < 0.01,
            "{f} Hz: power in {p_in:e} W/N² against radiated {p_rad:e}"
        );
    }
}

#[test]
fn the_half_space_surface_load_tends_to_boussinesq_as_the_frequency_vanishes() {
    // u_z = (1 − ν) / (2π μ r) under a unit point load on the surface. The dynamic
    // solution's real part falls below it as the frequency rises (at 0.25 Hz by 1.3 %
    // at 5 m and 3.4 % at 10 m, k_S r = 0.07 and 0.15, independent of the mesh and of
    // the domain's size); the test asks that the difference shrink from 0.25 Hz to
    // 0.1 Hz at both distances and be within 1.5 % (5 m) and 2.5 % (10 m) at 0.1 Hz.
    let s = soil(0.0);
    let g = homogeneous(s);
    let pts = [[5.0, 0.0], [10.0, 0.0]];
    let mu = s.mu().re;
    let opts = XiOptions {
        tolerance: 1e-3,
        ..Default::default()
    };
    let error = |f: f64| -> Vec<f64> {
        let z = sizing(&g, f, 6.0, 0.5, 0.5, 4.0);
        let dom = Domain {
            half_width_m: 30.0,
            depth_m: 30.0,
        };
        let m = build(&Geometry::HalfSpace, &g, dom, z).unwrap();
        let u = point_response(&m, f, [0.0, 0.0], &pts, &[0.0], &opts);
        pts.iter()
            .zip(&u)
            .map(|(p, ui)| {
                let want = (1.0 - s.poisson_ratio) / (2.0 * std::f64::consts::PI * mu * p[0]);
                (ui[0][1].re / want - 1.0).abs()
            })
            .collect()
    };
    let (e25, e10) = (error(0.25), error(0.1));
    for (i, tol) in [(0, 0.015), (1, 0.025)] {
        assert!(
            e10[i] < e25[i],
            "r = {} m: {} at 0.1 Hz, {} at 0.25 Hz",
            pts[i][0],
            e10[i],
            e25[i]
        );
        assert!(
            e10[i] < tol,
            "r = {} m: {} against Boussinesq at 0.1 Hz",
            pts[i][0],
            e10[i]
        );
    }
}

#[test]
fn the_half_space_carries_the_rayleigh_wave_at_its_speed_decaying_as_one_over_root_r() {
    // A line load on the surface (ξ = 0): far from it the surface motion is the
    // Rayleigh wave, u ∝ e^{−i k_R y}. Its phase over 60-120 m (12 wavelengths at
    // 20 Hz) gives k_R to the mesh's dispersion (0.3 % at 8 elements a wavelength),
    // within the 1 %; its amplitude, with the damping's e^{Im(k_R) y} taken
    // out, is constant there to 3 % (the surface's P and S waves beat with it by ±5 %
    // within 40 m and by ±2 % at 60 m: the far field is asked for). Then the point load:
    // ln(|u| e^{−Im(k_R) r}) against ln r over 60-120 m has the slope −1/2 within 0.03.
    let eta = 0.01;
    let s = soil(eta);
    let g = homogeneous(s);
    let f = 20.0;
    let dom = Domain {
        half_width_m: 122.0,
        depth_m: 12.0,
    };
    let m = mesh(&Geometry::HalfSpace, &g, f, dom, 8.0);
    let rs: Vec<f64> = (0..=60).map(|i| 60.0 + i as f64).collect();
    let pts: Vec<[f64; 2]> = rs.iter().map(|&y| [y, 0.0]).collect();
    let u = wavenumber_response(&m, f, 0.0, &[unit_at([0.0, 0.0])], &pts).unwrap();
    let mut phase: Vec<f64> = u[0].iter().map(|v| v[1].arg()).collect();
    for i in 1..phase.len() {
        while phase[i] - phase[i - 1] > std::f64::consts::PI {
            phase[i] -= TAU;
        }
        while phase[i] - phase[i - 1] < -std::f64::consts::PI {
            phase[i] += TAU;
        }
    }
    let fit = |xs: &[f64], ys: &[f64]| {
        let n = xs.len() as f64;
        let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
        xs.iter()
            .zip(ys)
            .map(|(x, y)| (x - mx) * (y - my))
            .sum::<f64>()
            / xs.iter().map(|x| (x - mx).powi(2)).sum::<f64>()
    };
    let c_r = TAU * f / -fit(&rs, &phase);
    let want = rayleigh_speed(s.poisson_ratio) * soil(0.0).shear_speed().re;
    assert!(
        (c_r / want - 1.0).abs() < 0.01,
        "Rayleigh speed {c_r} m/s against {want} m/s"
    );
    let k_im = (TAU * f / (want * C::new(1.0, eta).sqrt())).im;
    let amp: Vec<f64> = rs
        .iter()
        .zip(&u[0])
        .map(|(r, v)| v[1].norm() * (-k_im * r).exp())
        .collect();
    let mean = amp.iter().sum::<f64>() / amp.len() as f64;
    for (r, a) in rs.iter().zip(&amp) {
        assert!(
            (a / mean - 1.0).abs() < 0.03,
            "line load at {r} m: {a:e} against the mean {mean:e}"
        );
    }
    // the point load
    let u = point_response(&m, f, [0.0, 0.0], &pts, &[0.0], &XiOptions::default());
    let xs: Vec<f64> = rs.iter().map(|r| r.ln()).collect();
    let ys: Vec<f64> = rs
        .iter()
        .zip(&u)
        .map(|(r, v)| (v[0][1].norm() * (-k_im * r).exp()).ln())
        .collect();
    let p = fit(&xs, &ys);
    assert!((p + 0.5).abs() < 0.03, "decay exponent {p} against -1/2");
}

#[test]
fn moving_the_pml_out_by_a_wavelength_changes_the_response_by_less_than_two_percent() {
    // The half-space's point response at 5 Hz (shear wavelength 21.6 m), at the
    // surface and at depth, with the domain's far side and base each moved out by a
    // wavelength.
    let s = soil(0.05);
    let g = homogeneous(s);
    let f = 5.0;
    let lambda = s.shear_speed().re / f;
    let pts = [[10.0, 0.0], [20.0, 0.0], [5.0, -10.0]];
    let run = |extra: f64| {
        let m = mesh(
            &Geometry::HalfSpace,
            &g,
            f,
            Domain {
                half_width_m: 22.0 + extra,
                depth_m: 15.0 + extra,
            },
            6.0,
        );
        point_response(&m, f, [0.0, 0.0], &pts, &[0.0, 10.0], &XiOptions::default())
    };
    let (a, b) = (run(0.0), run(lambda));
    for (i, p) in pts.iter().enumerate() {
        for j in 0..2 {
            for c in [0, 1] {
                let scale = a[i][j][1].norm().max(a[i][j][0].norm());
                assert!(
                    (a[i][j][c] - b[i][j][c]).norm() < 0.02 * scale,
                    "{p:?} offset {j} component {c}: {} against {}",
                    a[i][j][c],
                    b[i][j][c]
                );
            }
        }
    }
}

fn paper_tunnel() -> Tunnel {
    let conc = |e: f64| Solid {
        youngs_modulus_pa: e,
        poisson_ratio: 0.2,
        density_kg_m3: 2500.0,
        loss_factor: 0.02,
    };
    Tunnel {
        lining_outer_radius_m: 6.37,
        lining_thickness_m: 0.334,
        lining: conc(34.5e9),
        fill_thickness_m: 1.0,
        fill: conc(30e9),
        mat_thickness_m: 0.03,
        mat: Solid {
            youngs_modulus_pa: 1.2e6,
            poisson_ratio: 0.0,
            density_kg_m3: 1000.0,
            loss_factor: 0.2,
        },
        slab_half_width_m: 1.2,
        slab_thickness_m: 0.19,
        slab: conc(36e9),
        cover_m: 10.0,
        near_field_m: 1.5,
    }
}

#[test]
fn source_and_receiver_are_reciprocal_in_the_tunnel_model() {
    // The assembled matrix is complex symmetric (no conjugate: the PML and the complex
    // moduli keep it so), so swapping the vertical source and receiver gives the same
    // response to the solver's rounding: 1e-6 is far above it and far below any
    // asymmetry an error of formulation would make. Both points on the centreline
    // plane (each the half model's share ½), at ξ = 0 and ξ = 0.4 rad/m.
    let g = homogeneous(soil(0.05));
    let f = 8.0;
    let m = mesh(
        &Geometry::Tunnel(paper_tunnel()),
        &g,
        f,
        Domain {
            half_width_m: 20.0,
            depth_m: 30.0,
        },
        6.0,
    );
    let lm = m.landmarks.unwrap();
    let a = [0.0, lm.slab_top_y_m];
    let b = [0.0, 0.0];
    for xi in [0.0, 0.4] {
        let u = wavenumber_response(&m, f, xi, &[unit_at(a), unit_at(b)], &[a, b]).unwrap();
        let (ab, ba) = (u[0][1][1], u[1][0][1]);
        assert!(
            (ab - ba).norm() < 1e-6 * ab.norm(),
            "ξ = {xi}: slab to surface {ab}, surface to slab {ba}"
        );
        // off the plane: rail seat (full force in the half model: the pair) and a
        // surface point 10 m across; the pair's response is reciprocal to the pair's
        let (c, d) = ([0.75, lm.slab_top_y_m], [10.0, 0.0]);
        let u = wavenumber_response(&m, f, xi, &[unit_at(c), unit_at(d)], &[c, d]).unwrap();
        let (cd, dc) = (u[0][1][1], u[1][0][1]);
        assert!(
            (cd - dc).norm() < 1e-6 * cd.norm(),
            "ξ = {xi}: rail seat to surface {cd}, surface to rail seat {dc}"
        );
    }
}

#[test]
#[ignore = "a table, not a check: cargo test --release --test ground_model -- --ignored --nocapture convergence"]
fn convergence_table_of_the_line_load_in_elements_per_wavelength() {
    let s = soil(0.05);
    let g = homogeneous(s);
    let f = 80.0;
    let pts = [[5.0, 0.0], [10.0, 0.0], [20.0, 0.0]];
    eprintln!("| elements per shear wavelength | DOFs | 5 m | 10 m | 20 m | (complex error; magnitude error) |");
    for n in [4.0, 6.0, 8.0, 10.0] {
        let m = mesh(
            &Geometry::FullSpace,
            &g,
            f,
            Domain {
                half_width_m: 21.0,
                depth_m: 21.0,
            },
            n,
        );
        let u = wavenumber_response(&m, f, 0.0, &[unit_at([0.0, 0.0])], &pts).unwrap();
        let mut row = format!("| {n} | {} |", 3 * m.nodes.len());
        for (p, ui) in pts.iter().zip(&u[0]) {
            let (g2, _) = line_load(&s, TAU * f, p[0], p[1]).unwrap();
            row += &format!(
                " {:.2} %; {:.2} % |",
                100.0 * rel(ui[1], g2[1][1]),
                100.0 * (ui[1].norm() / g2[1][1].norm() - 1.0)
            );
        }
        eprintln!("{row}");
    }
}

#[test]
fn the_rigid_ring_in_a_full_space_is_the_rigid_cylinder() {
    // The soil's impedance to the tunnel moving as a rigid ring (the lining's outer
    // surface bonded to it), ξ = 0, against the closed form of a rigid cylinder in the
    // full space (potentials in Hankel functions, fundamental.rs). The half model's
    // impedance is half the whole cylinder's. 1 %: they agree to 0.03 % at the default
    // mesh; a wrong tie, PML or modulus would show by far more (a factor 2 of the half
    // model, reflections of a few per cent).
    use trackdyn::ground::model::section::rigid_ring;
    use trackdyn::ground::reference::rigid_cylinder_impedance;
    use trackdyn::ground::solver::impedance::{impedance, Load};
    let s = soil(0.05);
    let g = homogeneous(s);
    let t = Tunnel {
        cover_m: 8.0,
        ..paper_tunnel()
    };
    for f in [2.0, 10.0, 40.0] {
        let m = mesh(
            &Geometry::TunnelFullSpace(t.clone()),
            &g,
            f,
            Domain {
                half_width_m: 16.0,
                depth_m: 30.0,
            },
            6.0,
        );
        let ring = rigid_ring(&m).unwrap();
        let sys = System::assemble(&ring, TAU * f).unwrap();
        let z = impedance(
            sys,
            &ring,
            f,
            Load::RigidRing,
            &[0.0],
            None,
            &XiOptions::default(),
        )
        .unwrap();
        let exact = rigid_cylinder_impedance(&s, TAU * f, t.lining_outer_radius_m).unwrap();
        let fe = 2.0 * z.z[0];
        eprintln!(
            "{f} Hz: FE {fe:.4e}, closed form {exact:.4e}, {:.3} %",
            100.0 * rel(fe, exact)
        );
        assert!(rel(fe, exact) < 0.01, "{f} Hz: {fe} against {exact}");
    }
}
