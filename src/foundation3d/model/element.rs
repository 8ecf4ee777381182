//! The nine-node Lagrange quadrilateral of the cross-section, as a volume element whose
//! displacement varies along the track as one Fourier harmonic:
//!
//! u_x = U_x(x, y) cos(k z),  u_y = U_y(x, y) cos(k z),  u_z = U_z(x, y) sin(k z),
//!
//! with k = n pi / L. With this form the end planes z = 0 and z = L carry rollers exactly
//! (u_z = 0 and no shear traction there), and the harmonics do not couple in a body that
//! is uniform along the track. The strains, in the order xx, yy, zz, xy, yz, zx, are
//!
//! eps_xx = U_x,x c, eps_yy = U_y,y c, eps_zz = k U_z c, gamma_xy = (U_x,y + U_y,x) c,
//! gamma_yz = (U_z,y - k U_y) s, gamma_zx = (U_z,x - k U_x) s   (c = cos kz, s = sin kz),
//!
//! so B = B0 + k B1 and the stiffness of a harmonic is K0 + k K1 + k^2 K2 (the integral
//! over the section; the integral of c^2 or s^2 along the track is applied by the
//! analysis). For n = 0 only the cos group remains (plane strain, u_z = 0): [`Q9Matrices::k0_cos`].

use super::Material;

/// Gauss points and weights of the three-point rule on [-1, 1].
pub const GAUSS3: [(f64, f64); 3] = [
    (-0.774_596_669_241_483_4, 5.0 / 9.0),
    (0.0, 8.0 / 9.0),
    (0.774_596_669_241_483_4, 5.0 / 9.0),
];

/// One-dimensional quadratic Lagrange functions at the nodes -1, 0, 1 and their derivatives.
pub fn lagrange3(t: f64) -> ([f64; 3], [f64; 3]) {
    (
        [0.5 * t * (t - 1.0), 1.0 - t * t, 0.5 * t * (t + 1.0)],
        [t - 0.5, -2.0 * t, t + 0.5],
    )
}

/// Shape functions of the nine-node element and their derivatives in (xi, eta). Local
/// node `3 j + i` sits at xi = i - 1, eta = j - 1.
pub fn shape(xi: f64, eta: f64) -> ([f64; 9], [f64; 9], [f64; 9]) {
    let (nx, dx) = lagrange3(xi);
    let (ny, dy) = lagrange3(eta);
    let mut n = [0.0; 9];
    let mut nxi = [0.0; 9];
    let mut neta = [0.0; 9];
    for j in 0..3 {
        for i in 0..3 {
            n[3 * j + i] = nx[i] * ny[j];
            nxi[3 * j + i] = dx[i] * ny[j];
            neta[3 * j + i] = nx[i] * dy[j];
        }
    }
    (n, nxi, neta)
}

/// Element geometry failed: a Jacobian that is not positive somewhere.
#[derive(Debug, thiserror::Error)]
#[error(
    "element with a non-positive Jacobian ({det:.3e}) at ({x:.3}, {y:.3}) m: the mesh folds over"
)]
pub struct BadElement {
    pub det: f64,
    pub x: f64,
    pub y: f64,
}

/// Shape functions and their x, y derivatives at a point of the element, with the
/// Jacobian determinant.
pub struct ShapeAt {
    pub n: [f64; 9],
    pub dx: [f64; 9],
    pub dy: [f64; 9],
    pub det: f64,
}

/// Evaluate the shape functions of an element with node coordinates `xy` at (xi, eta).
pub fn shape_at(xy: &[[f64; 2]; 9], xi: f64, eta: f64) -> Result<ShapeAt, BadElement> {
    let (n, nxi, neta) = shape(xi, eta);
    let (mut j11, mut j12, mut j21, mut j22) = (0.0, 0.0, 0.0, 0.0);
    for a in 0..9 {
        j11 += nxi[a] * xy[a][0];
        j12 += nxi[a] * xy[a][1];
        j21 += neta[a] * xy[a][0];
        j22 += neta[a] * xy[a][1];
    }
    let det = j11 * j22 - j12 * j21;
    // The grid orientation of a region may be either way round: the mapping must not
    // fold, so the sign must be the same everywhere; the caller checks it is not zero.
    if det.abs() < 1e-14 {
        let x: f64 = (0..9).map(|a| n[a] * xy[a][0]).sum();
        let y: f64 = (0..9).map(|a| n[a] * xy[a][1]).sum();
        return Err(BadElement { det, x, y });
    }
    let mut dx = [0.0; 9];
    let mut dy = [0.0; 9];
    for a in 0..9 {
        dx[a] = (j22 * nxi[a] - j12 * neta[a]) / det;
        dy[a] = (-j21 * nxi[a] + j11 * neta[a]) / det;
    }
    Ok(ShapeAt { n, dx, dy, det })
}

/// The parts of one element's harmonic stiffness, 27 x 27 (node a, component c at
/// 3 a + c), integrated with 3 x 3 Gauss points.
pub struct Q9Matrices {
    /// k^0 part from the cos group (the plane-strain stiffness).
    pub k0_cos: [[f64; 27]; 27],
    /// k^0 part from the sin group (U_z,x and U_z,y in the out-of-plane shears).
    pub k0_sin: [[f64; 27]; 27],
    /// k^1 part (symmetric).
    pub k1: [[f64; 27]; 27],
    /// k^2 part.
    pub k2: [[f64; 27]; 27],
}

/// Isotropic elasticity matrix in the order xx, yy, zz, xy, yz, zx (engineering shears).
pub fn elasticity(m: &Material) -> [[f64; 6]; 6] {
    let (e, nu) = (m.youngs_modulus_pa, m.poisson_ratio);
    let lam = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
    let mu = e / (2.0 * (1.0 + nu));
    let mut d = [[0.0; 6]; 6];
    for i in 0..3 {
        for j in 0..3 {
            d[i][j] = lam;
        }
        d[i][i] = lam + 2.0 * mu;
        d[3 + i][3 + i] = mu;
    }
    d
}

/// Strain-displacement rows at a point: B0 (k-free) and B1 (coefficient of k), 6 x 27.
fn b_rows(s: &ShapeAt) -> ([[f64; 27]; 6], [[f64; 27]; 6]) {
    let mut b0 = [[0.0; 27]; 6];
    let mut b1 = [[0.0; 27]; 6];
    for a in 0..9 {
        let (ux, uy, uz) = (3 * a, 3 * a + 1, 3 * a + 2);
        b0[0][ux] = s.dx[a];
        b0[1][uy] = s.dy[a];
        b1[2][uz] = s.n[a];
        b0[3][ux] = s.dy[a];
        b0[3][uy] = s.dx[a];
        b0[4][uz] = s.dy[a];
        b1[4][uy] = -s.n[a];
        b0[5][uz] = s.dx[a];
        b1[5][ux] = -s.n[a];
    }
    (b0, b1)
}

fn add_btdb(
    out: &mut [[f64; 27]; 27],
    bl: &[[f64; 27]; 6],
    br: &[[f64; 27]; 6],
    d: &[[f64; 6]; 6],
    rows: std::ops::Range<usize>,
    w: f64,
) {
    // out += w * bl^T D br over the strain rows `rows` (D couples only within a group).
    let mut db = [[0.0; 27]; 6];
    for i in rows.clone() {
        for j in rows.clone() {
            if d[i][j] != 0.0 {
                for c in 0..27 {
                    db[i][c] += d[i][j] * br[j][c];
                }
            }
        }
    }
    for p in 0..27 {
        for i in rows.clone() {
            let bp = bl[i][p];
            if bp != 0.0 {
                let f = w * bp;
                for q in 0..27 {
                    out[p][q] += f * db[i][q];
                }
            }
        }
    }
}

impl Q9Matrices {
    pub fn new(xy: &[[f64; 2]; 9], m: &Material) -> Result<Self, BadElement> {
        let d = elasticity(m);
        let mut k0_cos = [[0.0; 27]; 27];
        let mut k0_sin = [[0.0; 27]; 27];
        let mut k1 = [[0.0; 27]; 27];
        let mut k2 = [[0.0; 27]; 27];
        let mut sign = 0.0;
        for &(xi, wx) in &GAUSS3 {
            for &(eta, wy) in &GAUSS3 {
                let s = shape_at(xy, xi, eta)?;
                if sign == 0.0 {
                    sign = s.det.signum();
                } else if s.det.signum() != sign {
                    let x: f64 = (0..9).map(|a| s.n[a] * xy[a][0]).sum();
                    let y: f64 = (0..9).map(|a| s.n[a] * xy[a][1]).sum();
                    return Err(BadElement { det: s.det, x, y });
                }
                let w = wx * wy * s.det.abs();
                let (b0, b1) = b_rows(&s);
                // cos group: xx, yy, zz, xy (rows 0..4); sin group: yz, zx (rows 4..6)
                add_btdb(&mut k0_cos, &b0, &b0, &d, 0..4, w);
                add_btdb(&mut k0_sin, &b0, &b0, &d, 4..6, w);
                add_btdb(&mut k1, &b0, &b1, &d, 0..6, w);
                add_btdb(&mut k1, &b1, &b0, &d, 0..6, w);
                add_btdb(&mut k2, &b1, &b1, &d, 0..6, w);
            }
        }
        Ok(Q9Matrices {
            k0_cos,
            k0_sin,
            k1,
            k2,
        })
    }
}

/// Consistent nodal loads of a traction along one edge of an element. `edge` lists the
/// edge's three nodes in order (corner, mid, corner) as local indices; `traction`
/// gives the force per unit length (x, y) at a point, from the point and the unit
/// tangent (along the node order). Returns (local node, fx, fy) triples.
pub fn edge_load(
    xy: &[[f64; 2]; 9],
    edge: [usize; 3],
    mut traction: impl FnMut([f64; 2], [f64; 2]) -> [f64; 2],
) -> [(usize, f64, f64); 3] {
    let mut out = [
        (edge[0], 0.0, 0.0),
        (edge[1], 0.0, 0.0),
        (edge[2], 0.0, 0.0),
    ];
    // Five points: exact for a quadratic edge under a traction up to quadratic order.
    const G5: [(f64, f64); 5] = [
        (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
        (-0.538_469_310_105_683, 0.478_628_670_499_366_5),
        (0.0, 0.568_888_888_888_888_9),
        (0.538_469_310_105_683, 0.478_628_670_499_366_5),
        (0.906_179_845_938_664, 0.236_926_885_056_189_1),
    ];
    for &(t, w) in &G5 {
        let (n, dn) = lagrange3(t);
        let mut p = [0.0; 2];
        let mut d = [0.0; 2];
        for a in 0..3 {
            for c in 0..2 {
                p[c] += n[a] * xy[edge[a]][c];
                d[c] += dn[a] * xy[edge[a]][c];
            }
        }
        let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let f = traction(p, [d[0] / len, d[1] / len]);
        for a in 0..3 {
            out[a].1 += w * len * n[a] * f[0];
            out[a].2 += w * len * n[a] * f[1];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(h: f64) -> [[f64; 2]; 9] {
        let mut xy = [[0.0; 2]; 9];
        for j in 0..3 {
            for i in 0..3 {
                xy[3 * j + i] = [0.5 * h * i as f64, 0.5 * h * j as f64];
            }
        }
        xy
    }

    #[test]
    fn shape_functions_are_a_partition_of_unity_and_reproduce_coordinates() {
        let mut xy = square(2.0);
        xy[4] = [1.1, 0.93]; // a moved centre node
        for &(xi, eta) in &[(-0.3, 0.7), (0.9, -0.2), (0.0, 0.0)] {
            let s = shape_at(&xy, xi, eta).unwrap();
            let sum: f64 = s.n.iter().sum();
            assert!((sum - 1.0).abs() < 1e-14);
            // d/dx of x is 1, d/dy of x is 0 (the isoparametric map reproduces it)
            let dxx: f64 = (0..9).map(|a| s.dx[a] * xy[a][0]).sum();
            let dyx: f64 = (0..9).map(|a| s.dy[a] * xy[a][0]).sum();
            assert!((dxx - 1.0).abs() < 1e-12 && dyx.abs() < 1e-12);
        }
    }

    #[test]
    fn rigid_motions_store_no_energy() {
        // Translations in x and y (and, for k = 0, in z) and the in-plane rotation are
        // rigid for every k-free part; the stiffness times them is zero.
        let mut xy = square(1.0);
        xy[8] = [1.1, 1.05];
        let m = Material {
            youngs_modulus_pa: 3e7,
            poisson_ratio: 0.3,
        };
        let q = Q9Matrices::new(&xy, &m).unwrap();
        let mut modes = vec![];
        for c in 0..3 {
            let mut u = [0.0; 27];
            for a in 0..9 {
                u[3 * a + c] = 1.0;
            }
            modes.push(u);
        }
        let mut rot = [0.0; 27];
        for a in 0..9 {
            rot[3 * a] = -xy[a][1];
            rot[3 * a + 1] = xy[a][0];
        }
        modes.push(rot);
        for u in &modes {
            for p in 0..27 {
                let r: f64 = (0..27)
                    .map(|j| (q.k0_cos[p][j] + q.k0_sin[p][j]) * u[j])
                    .sum();
                assert!(r.abs() < 1e-6 * 3e7, "residual {r}");
            }
        }
    }

    #[test]
    fn an_edge_load_sums_to_the_resultant() {
        let xy = square(2.0);
        // the top edge (eta = 1): nodes 6, 7, 8; a uniform downward 5 N/m over 2 m
        let f = edge_load(&xy, [6, 7, 8], |_, _| [0.0, -5.0]);
        let total: f64 = f.iter().map(|t| t.2).sum();
        assert!((total + 10.0).abs() < 1e-12);
        // consistent loads of a quadratic edge: 1/6, 2/3, 1/6
        assert!((f[1].2 + 10.0 * 2.0 / 3.0).abs() < 1e-12);
    }
}
