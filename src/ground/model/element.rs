//! The nine-node element of the 2.5D model: the displacement of a cross-section point
//! (x, y) at wavenumber ξ along the track is (U_x, U_y, U_z) e^{−iξz}; with the
//! along-track component scaled, U_z = i W_z, the strains (xx, yy, zz, xy, yz, zx) are
//! B0 + ξ B1 as in the foundation model's harmonic element (`foundation3d::model::element`),
//! times i for the two shears with z, and the stiffness is the complex symmetric
//! K0 + ξ K1 + ξ² K2 with no conjugate anywhere (the test function e^{+iξz},
//! δU_z = −i δW_z). Hysteretic damping: λ* = λ(1 + iη), μ* = μ(1 + iη) (time factor
//! e^{iωt}). In the PML the derivatives are taken along stretched coordinates,
//! ∂/∂x̃ = (1/s_x) ∂/∂x, and the area is s_x s_y dx dy, which keeps the matrices
//! symmetric.
//!
//! The 3 × 3 block of nodes a, b (components x, y, z = W_z), with a_x = ∂N_a/∂x̃ ...:
//! - K0: [[a_x(λ+2μ)b_x + a_yμb_y, a_xλb_y + a_yμb_x, 0], [a_yλb_x + a_xμb_y,
//!   a_y(λ+2μ)b_y + a_xμb_x, 0], [0, 0, μ(a_xb_x + a_yb_y)]];
//! - K1: (x, z) λa_xN_b − μN_ab_x, (y, z) λa_yN_b − μN_ab_y, (z, x) λN_ab_x − μa_xN_b,
//!   (z, y) λN_ab_y − μa_yN_b, zero elsewhere;
//! - K2: diag(μ, μ, λ+2μ) N_aN_b; M: ρ N_aN_b on the diagonal.

use num_complex::Complex64 as C;

use super::material::Solid;
use super::section::Pml;
use crate::foundation3d::model::element::{shape, GAUSS3};

/// One element's K0, K1, K2 and M, 27 × 27 (node a, component c at 3 a + c).
pub struct ElementMatrices {
    pub k0: [[C; 27]; 27],
    pub k1: [[C; 27]; 27],
    pub k2: [[C; 27]; 27],
    pub m: [[C; 27]; 27],
}

/// The element folds over (a Jacobian that is not positive).
#[derive(Debug, thiserror::Error)]
#[error("a ground element folds over at ({x:.3}, {y:.3}) m (Jacobian {det:.3e})")]
pub struct FoldedElement {
    pub x: f64,
    pub y: f64,
    pub det: f64,
}

impl ElementMatrices {
    pub fn new(xy: &[[f64; 2]; 9], s: &Solid, pml: &Pml) -> Result<Box<Self>, FoldedElement> {
        let z = C::new(0.0, 0.0);
        let mut e = Box::new(ElementMatrices {
            k0: [[z; 27]; 27],
            k1: [[z; 27]; 27],
            k2: [[z; 27]; 27],
            m: [[z; 27]; 27],
        });
        let (mu, lam) = (s.mu(), s.lambda());
        let l2m = lam + 2.0 * mu;
        let rho = s.density_kg_m3;
        let mut sign = 0.0;
        for &(xi, wx) in &GAUSS3 {
            for &(eta, wy) in &GAUSS3 {
                let (n, nxi, neta) = shape(xi, eta);
                let (mut j11, mut j12, mut j21, mut j22) = (0.0, 0.0, 0.0, 0.0);
                let (mut px, mut py) = (0.0, 0.0);
                for a in 0..9 {
                    j11 += nxi[a] * xy[a][0];
                    j12 += nxi[a] * xy[a][1];
                    j21 += neta[a] * xy[a][0];
                    j22 += neta[a] * xy[a][1];
                    px += n[a] * xy[a][0];
                    py += n[a] * xy[a][1];
                }
                let det = j11 * j22 - j12 * j21;
                if det.abs() < 1e-14 || (sign != 0.0 && det.signum() != sign) {
                    return Err(FoldedElement { x: px, y: py, det });
                }
                sign = det.signum();
                let (sx, sy) = pml.stretch(px, py);
                let w = sx * sy * (wx * wy * det.abs());
                let mut dx = [z; 9];
                let mut dy = [z; 9];
                for a in 0..9 {
                    dx[a] = C::from((j22 * nxi[a] - j12 * neta[a]) / det) / sx;
                    dy[a] = C::from((-j21 * nxi[a] + j11 * neta[a]) / det) / sy;
                }
                for a in 0..9 {
                    let (ax, ay, na) = (dx[a] * w, dy[a] * w, w * n[a]);
                    for b in 0..9 {
                        let (bx, by, nb) = (dx[b], dy[b], n[b]);
                        let (p, q) = (3 * a, 3 * b);
                        let k0 = &mut e.k0;
                        k0[p][q] += l2m * ax * bx + mu * ay * by;
                        k0[p][q + 1] += lam * ax * by + mu * ay * bx;
                        k0[p + 1][q] += lam * ay * bx + mu * ax * by;
                        k0[p + 1][q + 1] += l2m * ay * by + mu * ax * bx;
                        k0[p + 2][q + 2] += mu * (ax * bx + ay * by);
                        let k1 = &mut e.k1;
                        k1[p][q + 2] += lam * ax * nb - mu * na * bx;
                        k1[p + 1][q + 2] += lam * ay * nb - mu * na * by;
                        k1[p + 2][q] += lam * na * bx - mu * ax * nb;
                        k1[p + 2][q + 1] += lam * na * by - mu * ay * nb;
                        let nn = na * nb;
                        e.k2[p][q] += mu * nn;
                        e.k2[p + 1][q + 1] += mu * nn;
                        e.k2[p + 2][q + 2] += l2m * nn;
                        let mm = nn * rho;
                        for c in 0..3 {
                            e.m[p + c][q + c] += mm;
                        }
                    }
                }
            }
        }
        Ok(e)
    }
}
