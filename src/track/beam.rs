//! Euler–Bernoulli beam element: cubic Hermite shape functions, consistent mass,
//! bending moment, and the exact interior correction for a point load.
//!
//! Sign conventions: w positive downward, theta = dw/dx, x along the track.
//! A positive (sagging) moment is M = -EI w'' with w positive downward.

/// Hermite shape functions at local coordinate `xi` in [0, 1] for an element of
/// length `l`: w(x) = N . [w1, th1, w2, th2].
#[inline]
pub fn shape(xi: f64, l: f64) -> [f64; 4] {
    let x2 = xi * xi;
    let x3 = x2 * xi;
    [
        1.0 - 3.0 * x2 + 2.0 * x3,
        l * (xi - 2.0 * x2 + x3),
        3.0 * x2 - 2.0 * x3,
        l * (x3 - x2),
    ]
}

/// Second derivatives d2N/dx2 at `xi`.
#[inline]
pub fn curvature_shape(xi: f64, l: f64) -> [f64; 4] {
    [
        (-6.0 + 12.0 * xi) / (l * l),
        (-4.0 + 6.0 * xi) / l,
        (6.0 - 12.0 * xi) / (l * l),
        (-2.0 + 6.0 * xi) / l,
    ]
}

/// Element bending stiffness matrix (4x4).
pub fn stiffness(ei: f64, l: f64) -> [[f64; 4]; 4] {
    let a = ei / (l * l * l);
    [
        [12.0 * a, 6.0 * l * a, -12.0 * a, 6.0 * l * a],
        [6.0 * l * a, 4.0 * l * l * a, -6.0 * l * a, 2.0 * l * l * a],
        [-12.0 * a, -6.0 * l * a, 12.0 * a, -6.0 * l * a],
        [6.0 * l * a, 2.0 * l * l * a, -6.0 * l * a, 4.0 * l * l * a],
    ]
}

/// Integral of N^T N over the element times `q` (per unit length): the consistent mass
/// for q = rho A, and the consistent matrix of a continuous spring layer for q = k.
pub fn consistent(q: f64, l: f64) -> [[f64; 4]; 4] {
    let a = q * l / 420.0;
    [
        [156.0 * a, 22.0 * l * a, 54.0 * a, -13.0 * l * a],
        [
            22.0 * l * a,
            4.0 * l * l * a,
            13.0 * l * a,
            -3.0 * l * l * a,
        ],
        [54.0 * a, 13.0 * l * a, 156.0 * a, -22.0 * l * a],
        [
            -13.0 * l * a,
            -3.0 * l * l * a,
            -22.0 * l * a,
            4.0 * l * l * a,
        ],
    ]
}

/// Sagging moment from the nodal values at `xi` (Hermite part only).
#[inline]
pub fn moment_hermite(ei: f64, l: f64, xi: f64, d: &[f64; 4]) -> f64 {
    let b = curvature_shape(xi, l);
    -ei * (b[0] * d[0] + b[1] * d[1] + b[2] * d[2] + b[3] * d[3])
}

/// Moment at `x` (from the left node) of a fixed–fixed beam of length `l` under a
/// downward point load `p` at `a`. Adding it to the Hermite moment gives the exact
/// static Euler–Bernoulli moment inside an element loaded by a point force.
#[inline]
pub fn fixed_fixed_moment(l: f64, a: f64, p: f64, x: f64) -> f64 {
    let b = l - a;
    let ma = -p * a * b * b / (l * l);
    let ra = p * b * b * (3.0 * a + b) / (l * l * l);
    ma + ra * x - if x > a { p * (x - a) } else { 0.0 }
}

/// Deflection under a point load at `a` of a fixed–fixed beam (per unit load):
/// a^3 b^3 / (3 EI L^3). The interior flexibility a wheel sees on top of the Hermite
/// interpolation of the nodal values.
#[inline]
pub fn fixed_fixed_flexibility(ei: f64, l: f64, a: f64) -> f64 {
    let b = l - a;
    (a * a * a) * (b * b * b) / (3.0 * ei * l * l * l)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn shape_functions_partition_rigid_motion() {
        // Rigid translation: N1 + N3 = 1; rigid rotation about x=0: N2 + l N3 = x.
        for &xi in &[0.0, 0.3, 0.7, 1.0] {
            let n = shape(xi, 0.4);
            assert!((n[0] + n[2] - 1.0).abs() < 1e-14);
            assert!((n[1] + n[3] + 0.4 * n[2] - 0.4 * xi).abs() < 1e-14);
        }
    }
    #[test]
    fn fixed_fixed_moment_closes() {
        // End moments: M(0) = -Pab^2/L^2, M(L) = -Pa^2b/L^2.
        let (l, a, p) = (2.0, 0.5, 10.0);
        let b = l - a;
        assert!((fixed_fixed_moment(l, a, p, 0.0) + p * a * b * b / (l * l)).abs() < 1e-12);
        assert!((fixed_fixed_moment(l, a, p, l) + p * a * a * b / (l * l)).abs() < 1e-12);
    }
}
