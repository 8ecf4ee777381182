//! Closed-form checks of the 3D foundation model's solver: the section element, the
//! harmonic series along the track, the rail on discrete springs.

use faer::Mat;
use trackdyn::foundation3d::model::element::edge_load;
use trackdyn::foundation3d::model::{
    rectangle_grid, Component, Material, MeshBuilder, Region, SectionMesh,
};
use trackdyn::foundation3d::solver::calibration::rail_on_supports;
use trackdyn::foundation3d::solver::harmonic::{length_weight, SectionSystem};

const SOIL: Material = Material {
    youngs_modulus_pa: 60e6,
    poisson_ratio: 0.3,
};

fn no_tick() {}

/// Add a traction along the edge of every element whose edge `edge` lies where
/// `on(x, y)` holds at its three nodes.
fn edge_traction(
    mesh: &SectionMesh,
    sys: &SectionSystem,
    rhs: &mut [f64],
    on: impl Fn(f64, f64) -> bool,
    t: impl Fn([f64; 2], [f64; 2]) -> [f64; 2],
) {
    const EDGES: [[usize; 3]; 4] = [[0, 1, 2], [2, 5, 8], [8, 7, 6], [6, 3, 0]];
    for e in 0..mesh.elements.len() {
        let xy = mesh.element_xy(e);
        for ed in EDGES {
            if ed.iter().all(|&a| on(xy[a][0], xy[a][1])) {
                for (a, fx, fy) in edge_load(&xy, ed, &t) {
                    let node = mesh.elements[e].nodes[a];
                    sys.add_force(rhs, node, Component::X, fx);
                    sys.add_force(rhs, node, Component::Y, fy);
                }
            }
        }
    }
}

fn node_at(mesh: &SectionMesh, x: f64, y: f64) -> usize {
    mesh.nodes
        .iter()
        .position(|p| (p[0] - x).abs() < 1e-9 && (p[1] - y).abs() < 1e-9)
        .expect("a node there")
}

/// Patch test of the section element (plane strain, the n = 0 harmonic): a patch of
/// four elements with distorted interior nodes under a uniform edge stress must give
/// the linear displacement field exactly, at every node.
#[test]
fn patch_test_constant_stress_on_a_distorted_patch() {
    let (a, b) = (2.0, 1.5);
    let mut grid = rectangle_grid([0.0, a], [0.0, b], 2, 2);
    // move every interior node (not on the patch's boundary) by a fixed pattern
    for (i, col) in grid.iter_mut().enumerate().take(4).skip(1) {
        for (j, p) in col.iter_mut().enumerate().take(4).skip(1) {
            p[0] += 0.11 * ((i * 7 + j * 3) % 5) as f64 / 5.0 - 0.05;
            p[1] += 0.09 * ((i * 3 + j * 5) % 7) as f64 / 7.0 - 0.04;
        }
    }
    for (sxx, syy) in [(1.0e5, 0.0), (0.0, -2.0e5), (3.0e4, 5.0e4)] {
        let mut mb = MeshBuilder::default();
        mb.add_grid(&grid, Region::Soil, SOIL);
        let mut mesh = mb.finish();
        mesh.fix_where(&[Component::X], |x, _| x == 0.0);
        mesh.fix_where(&[Component::Y], |_, y| y == 0.0);
        let sys = SectionSystem::assemble(&mesh).unwrap();
        let mut f = vec![0.0; sys.n];
        edge_traction(&mesh, &sys, &mut f, |x, _| x == a, |_, _| [sxx, 0.0]);
        edge_traction(&mesh, &sys, &mut f, |_, y| y == b, |_, _| [0.0, syy]);
        let u = &sys.solve_harmonics(&[0.0], &f, &no_tick).unwrap()[0];
        // plane strain: eps = ((1 - nu^2) s - nu (1 + nu) s_other) / E
        let (e, nu) = (SOIL.youngs_modulus_pa, SOIL.poisson_ratio);
        let exx = ((1.0 - nu * nu) * sxx - nu * (1.0 + nu) * syy) / e;
        let eyy = ((1.0 - nu * nu) * syy - nu * (1.0 + nu) * sxx) / e;
        let scale = exx.abs().max(eyy.abs()) * a;
        for (i, p) in mesh.nodes.iter().enumerate() {
            let ux = sys.value(u, i, Component::X);
            let uy = sys.value(u, i, Component::Y);
            assert!((ux - exx * p[0]).abs() < 1e-10 * scale, "node {i}: ux {ux}");
            assert!((uy - eyy * p[1]).abs() < 1e-10 * scale, "node {i}: uy {uy}");
        }
    }
}

/// An elastic layer on a rigid base under a uniform load, rollers at the sides: one
/// dimensional compression, settlement p h / M with M the constrained modulus. Exact
/// for the element (the field is linear), on a graded, unevenly layered mesh.
#[test]
fn layer_on_a_rigid_base_compresses_one_dimensionally() {
    let h = 12.0;
    let mut mb = MeshBuilder::default();
    let mut grid = rectangle_grid([0.0, 3.0], [-h, 0.0], 2, 5);
    for col in grid.iter_mut() {
        for (j, p) in col.iter_mut().enumerate() {
            let t = j as f64 / 10.0;
            p[1] = -h * (1.0 - t * t); // finer at the top
        }
    }
    mb.add_grid(&grid, Region::Soil, SOIL);
    let mut mesh = mb.finish();
    mesh.fix_where(&[Component::X], |x, _| x == 0.0 || x == 3.0);
    mesh.fix_where(&[Component::X, Component::Y, Component::Z], |_, y| y == -h);
    let sys = SectionSystem::assemble(&mesh).unwrap();
    let p = 5.0e4;
    let mut f = vec![0.0; sys.n];
    edge_traction(&mesh, &sys, &mut f, |_, y| y == 0.0, |_, _| [0.0, -p]);
    let u = &sys.solve_harmonics(&[0.0], &f, &no_tick).unwrap()[0];
    let exact = p * h / SOIL.constrained_modulus_pa();
    for (i, q) in mesh.nodes.iter().enumerate() {
        let uy = sys.value(u, i, Component::Y);
        let want = -exact * (q[1] + h) / h;
        assert!(
            (uy - want).abs() < 1e-10 * exact,
            "node {i}: {uy} vs {want}"
        );
    }
}

/// Lamé: a thick-walled cylinder under internal pressure, plane strain, meshed as a
/// half ring (x >= 0) with u_x = 0 on the centreline and u_y = 0 where y = 0.
/// u_r = p a^2 / (E (b^2 - a^2)) ((1 + nu)(1 - 2 nu) r + (1 + nu) b^2 / r).
/// On 24 x 4 quadratic elements the worst node is off by 5e-5; the tolerance 2e-4
/// leaves room and still catches any wrong term (which would be of order 1).
#[test]
fn lame_thick_cylinder_under_internal_pressure() {
    let (ra, rb) = (1.0, 2.0);
    let m = Material {
        youngs_modulus_pa: 30e9,
        poisson_ratio: 0.25,
    };
    let (na, nr) = (24, 4);
    let pi = std::f64::consts::PI;
    let grid: Vec<Vec<[f64; 2]>> = (0..=2 * na)
        .map(|k| {
            let phi = pi * k as f64 / (2 * na) as f64;
            let (s, c) = if k == 0 {
                (0.0, 1.0)
            } else if k == 2 * na {
                (0.0, -1.0)
            } else if k == na {
                (1.0, 0.0)
            } else {
                (phi.sin(), phi.cos())
            };
            (0..=2 * nr)
                .map(|j| {
                    let r = ra + (rb - ra) * j as f64 / (2 * nr) as f64;
                    [r * s, -r * c]
                })
                .collect()
        })
        .collect();
    let mut mb = MeshBuilder::default();
    mb.add_grid(&grid, Region::Lining, m);
    let mut mesh = mb.finish();
    mesh.fix_where(&[Component::X], |x, _| x == 0.0);
    mesh.fix_where(&[Component::Y], |_, y| y == 0.0);
    let sys = SectionSystem::assemble(&mesh).unwrap();
    let p = 1.0e6;
    let mut f = vec![0.0; sys.n];
    // the inner surface: traction p along the outward normal of the body (towards the centre is -r)
    edge_traction(
        &mesh,
        &sys,
        &mut f,
        |x, y| ((x * x + y * y).sqrt() - ra).abs() < 1e-9,
        |q, _| {
            let r = (q[0] * q[0] + q[1] * q[1]).sqrt();
            [p * q[0] / r, p * q[1] / r]
        },
    );
    let u = &sys.solve_harmonics(&[0.0], &f, &no_tick).unwrap()[0];
    let (e, nu) = (m.youngs_modulus_pa, m.poisson_ratio);
    let exact = |r: f64| {
        p * ra * ra / (e * (rb * rb - ra * ra))
            * ((1.0 + nu) * (1.0 - 2.0 * nu) * r + (1.0 + nu) * rb * rb / r)
    };
    let mut worst: f64 = 0.0;
    for (i, q) in mesh.nodes.iter().enumerate() {
        let r = (q[0] * q[0] + q[1] * q[1]).sqrt();
        let ur = (sys.value(u, i, Component::X) * q[0] + sys.value(u, i, Component::Y) * q[1]) / r;
        worst = worst.max((ur / exact(r) - 1.0).abs());
    }
    eprintln!("worst {worst:e}");
    assert!(worst < 2e-4, "worst relative error of u_r: {worst:e}");
}

/// The node on the axis (x = 0) nearest the depth d.
fn axis_node(mesh: &SectionMesh, d: f64) -> usize {
    (0..mesh.nodes.len())
        .filter(|&i| mesh.nodes[i][0] == 0.0)
        .min_by(|&a, &b| {
            (mesh.nodes[a][1] + d)
                .abs()
                .total_cmp(&(mesh.nodes[b][1] + d).abs())
        })
        .unwrap()
}

/// The settlement difference between depths d1 and d2 against its closed form, to 1 %.
fn within_one_percent(d1: f64, w1: f64, d2: f64, w2: f64, exact: f64) {
    let rel = (w1 - w2) / exact - 1.0;
    eprintln!("relative error {rel:e} (d {d1}..{d2})");
    assert!(
        rel.abs() < 0.01,
        "d {d1}..{d2}: {} vs {exact}: {rel:e}",
        w1 - w2
    );
}

/// A graded block [0, w] x [-d, 0] (half model): elements fine at the origin, growing
/// geometrically to the far side and the base.
fn graded_block(w: f64, d: f64, n: usize, h0: f64, m: Material) -> SectionMesh {
    let axis = |len: f64| -> Vec<f64> {
        // first element h0, geometric growth to reach len in n elements
        let mut q: f64 = 1.5;
        for _ in 0..200 {
            let s = h0 * (q.powi(n as i32) - 1.0) / (q - 1.0);
            q *= (len / s).powf(0.5 / n as f64);
        }
        let mut ends = vec![0.0];
        for e in 0..n {
            ends.push(ends[e] + h0 * q.powi(e as i32));
        }
        let scale = len / ends[n];
        let mut t = vec![0.0];
        for e in 0..n {
            t.push(0.5 * (ends[e] + ends[e + 1]) * scale);
            t.push(if e + 1 == n { len } else { ends[e + 1] * scale });
        }
        t
    };
    let xs = axis(w);
    let ys = axis(d);
    let grid: Vec<Vec<[f64; 2]>> = xs
        .iter()
        .map(|&x| ys.iter().rev().map(|&y| [x, -y]).collect())
        .collect();
    let mut mb = MeshBuilder::default();
    mb.add_grid(&grid, Region::Soil, m);
    let mut mesh = mb.finish();
    mesh.fix_where(&[Component::X], |x, _| x == 0.0 || x == w);
    mesh.fix_where(&[Component::X, Component::Y, Component::Z], |_, y| y == -d);
    mesh
}

/// Flamant: a line load P on an elastic half-plane (the n = 0 harmonic, plane strain).
/// Under the load, eps_yy = -2 P (1 - nu^2) / (pi E y) on the axis, so the settlement
/// between depths d1 and d2 differs by 2 P (1 - nu^2) / (pi E) ln(d2 / d1). The error
/// is the finite block's: 0.13 % for this 400 m block, 0.26 % for a 200 m one (it
/// halves as the block doubles); the tolerance, 1 %, is four times the 200 m block's.
#[test]
fn flamant_line_load_on_a_deep_block() {
    let mesh = graded_block(400.0, 400.0, 24, 0.05, SOIL);
    let sys = SectionSystem::assemble(&mesh).unwrap();
    let p = 1.0e5; // N/m on the whole line; the half model carries half of it
    let mut f = vec![0.0; sys.n];
    sys.add_force(&mut f, node_at(&mesh, 0.0, 0.0), Component::Y, -0.5 * p);
    let u = &sys.solve_harmonics(&[0.0], &f, &no_tick).unwrap()[0];
    let w = |d: f64| {
        let i = axis_node(&mesh, d);
        (-mesh.nodes[i][1], -sys.value(u, i, Component::Y))
    };
    let (e, nu) = (SOIL.youngs_modulus_pa, SOIL.poisson_ratio);
    let (d1, w1) = w(1.0);
    let (d2, w2) = w(4.0);
    let exact = 2.0 * p * (1.0 - nu * nu) / (std::f64::consts::PI * e) * (d2 / d1).ln();
    within_one_percent(d1, w1, d2, w2, exact);
}

/// Boussinesq: a point load P on an elastic half-space, through the series along the
/// track (every harmonic). On the axis u = P (1 + nu)(3 - 2 nu) / (2 pi E d), so the
/// settlement between depths d1 and d2 differs by P (1 + nu)(3 - 2 nu) / (2 pi E)
/// (1/d1 - 1/d2). Measured: 0.003 % for this block (60 m wide and deep, 120 m long,
/// harmonics down to a 0.4 m wavelength), 0.06 % for a 30 m block with harmonics to
/// 0.2 m; the tolerance, 1 %, is far above both and far below a wrong term's error.
#[test]
fn boussinesq_point_load_through_the_series_along_the_track() {
    let mesh = graded_block(60.0, 60.0, 22, 0.05, SOIL);
    let sys = SectionSystem::assemble(&mesh).unwrap();
    let l = 120.0;
    let z0 = 0.5 * l;
    let nh = (2.0 * l / 0.4) as usize;
    let ks: Vec<f64> = (0..=nh)
        .map(|n| n as f64 * std::f64::consts::PI / l)
        .collect();
    let p = 1.0e5;
    let mut f = vec![0.0; sys.n];
    sys.add_force(&mut f, node_at(&mesh, 0.0, 0.0), Component::Y, -0.5 * p);
    let r = sys.solve_harmonics(&ks, &f, &no_tick).unwrap();
    let settle = |d: f64| {
        let i = axis_node(&mesh, d);
        let w: f64 = (0..ks.len())
            .map(|n| {
                let c = (ks[n] * z0).cos();
                -sys.value(&r[n], i, Component::Y) * c * c / length_weight(n, l)
            })
            .sum();
        (-mesh.nodes[i][1], w)
    };
    let (e, nu) = (SOIL.youngs_modulus_pa, SOIL.poisson_ratio);
    let (d1, w1) = settle(1.0);
    let (d2, w2) = settle(4.0);
    let exact = p * (1.0 + nu) * (3.0 - 2.0 * nu) / (2.0 * std::f64::consts::PI * e)
        * (1.0 / d1 - 1.0 / d2);
    within_one_percent(d1, w1, d2, w2, exact);
}

/// The harmonic terms (k K1 + k^2 K2) against the plane-strain element turned on its
/// side: a layer on a rigid base under a load p cos(k z), rollers at both sides, is a
/// plane-strain problem in (y, z). Solved once as one harmonic of the section, once as
/// a plane-strain mesh whose x plays z over half a wavelength (rollers at both ends are
/// the planes of symmetry of the cosine). They agree to 8e-6 (the plane-strain mesh's
/// discretisation of the cosine); tolerance 5e-5.
#[test]
fn one_harmonic_equals_the_plane_strain_layer_turned_on_its_side() {
    let (h, lambda) = (6.0, 8.0);
    let k = 2.0 * std::f64::consts::PI / lambda;
    let p = 1.0e4;
    // route 1: a narrow section strip, harmonic k
    let mut mb = MeshBuilder::default();
    mb.add_grid(
        &rectangle_grid([0.0, 1.0], [-h, 0.0], 1, 12),
        Region::Soil,
        SOIL,
    );
    let mut strip = mb.finish();
    strip.fix_where(&[Component::X], |_, _| true);
    strip.fix_where(&[Component::X, Component::Y, Component::Z], |_, y| y == -h);
    let sys = SectionSystem::assemble(&strip).unwrap();
    let mut f = vec![0.0; sys.n];
    edge_traction(&strip, &sys, &mut f, |_, y| y == 0.0, |_, _| [0.0, -p]);
    let u1 = &sys.solve_harmonics(&[k], &f, &no_tick).unwrap()[0];
    let a1 = -sys.value(u1, node_at(&strip, 0.0, 0.0), Component::Y);
    // route 2: plane strain over half a wavelength, x as z
    let mut mb = MeshBuilder::default();
    mb.add_grid(
        &rectangle_grid([0.0, 0.5 * lambda], [-h, 0.0], 16, 12),
        Region::Soil,
        SOIL,
    );
    let mut side = mb.finish();
    side.fix_where(&[Component::X], |x, _| x == 0.0 || x == 0.5 * lambda);
    side.fix_where(&[Component::X, Component::Y, Component::Z], |_, y| y == -h);
    let sys2 = SectionSystem::assemble(&side).unwrap();
    let mut f2 = vec![0.0; sys2.n];
    edge_traction(
        &side,
        &sys2,
        &mut f2,
        |_, y| y == 0.0,
        |q, _| [0.0, -p * (k * q[0]).cos()],
    );
    let u2 = &sys2.solve_harmonics(&[0.0], &f2, &no_tick).unwrap()[0];
    let a2 = -sys2.value(u2, node_at(&side, 0.0, 0.0), Component::Y);
    // the strip's unit width carries p: its amplitude per unit width is a1
    let rel = a1 / a2 - 1.0;
    eprintln!("relative difference {rel:e}");
    assert!(
        rel.abs() < 5e-5,
        "harmonic {a1:e} vs plane strain {a2:e}: {rel:e}"
    );
}

/// The rail on discrete springs on a rigid base against Hetényi's beam on a continuous
/// foundation k = k_f / s, within 3 m of the load (where the deflection is not small):
/// springs every 0.05 m (s beta = 0.058) are close to continuous; the tolerance is
/// 1e-5 of the peak (measured: 8e-8).
#[test]
fn rail_on_discrete_springs_against_hetenyi() {
    let ei = 210e9 * 3217e-8;
    let kf = 2.4e6; // N/m per spring at 0.05 m: k = 4.8e7 N/m^2
    let s = 0.05;
    let l = 40.0;
    let n = (l / s) as usize;
    let z: Vec<f64> = (0..n).map(|j| (j as f64 + 0.5) * s).collect();
    let mut sup = Mat::<f64>::zeros(n, n);
    for j in 0..n {
        sup[(j, j)] = kf;
    }
    let p = 1.0e5;
    let z0 = z[n / 2];
    let sol = rail_on_supports(ei, l, &z, &sup, &[(z0, p)]).unwrap();
    let (rz, w, q) = (sol.z, sol.w, sol.support_force_n);
    let k = kf / s;
    let beta = (k / (4.0 * ei)).powf(0.25);
    let het = |x: f64| {
        let b = beta * x.abs();
        p * beta / (2.0 * k) * (-b).exp() * (b.cos() + b.sin())
    };
    let mut worst: f64 = 0.0;
    for (i, &zi) in rz.iter().enumerate() {
        if (zi - z0).abs() < 3.0 {
            worst = worst.max(((w[i] - het(zi - z0)) / het(0.0)).abs());
        }
    }
    eprintln!("worst difference {worst:e} of the peak");
    assert!(worst < 1e-5, "worst {worst:e}");
    // equilibrium: the springs carry the load
    let total: f64 = q.iter().sum();
    assert!((total / p - 1.0).abs() < 1e-9);
}
