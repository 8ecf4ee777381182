//! Banded Cholesky factorisation for the time loop.
//!
//! The track's DOFs are numbered node by node, so its effective matrix is banded with a
//! small half-bandwidth (9 for the three-beam track). The matrix is factored once as a
//! dense band, A = L L^T, and stored in the unit form A = L1 D L1^T (L1 = L diag(L)^-1,
//! D = diag(L)^2). The unit form matters for speed, not accuracy: a triangular sweep is
//! bound by the chain from one solved unknown to the next, and with a unit diagonal that
//! chain is one multiply and one subtract instead of three operations
//! (docs/performance.md). The factor is checked against faer's sparse Cholesky in the
//! tests.

use super::linalg::{FactorError, SymPattern};

pub struct BandCholesky {
    n: usize,
    b: usize,
    /// Row i holds L1[i][i-b .. i] at l[i*(b+1) ..]; the last slot of the row (the unit
    /// diagonal) is unused.
    l: Vec<f64>,
    /// Row i holds L1[i+1 ..= i+b][i] (row i of L1^T right of the diagonal) at
    /// u[i*b ..], so that the backward sweep also reads rows contiguously.
    u: Vec<f64>,
    /// 1 / D_i.
    inv_d: Vec<f64>,
}

impl BandCholesky {
    /// Half-bandwidth of a pattern.
    pub fn bandwidth(p: &SymPattern) -> usize {
        let mut b = 0;
        for i in 0..p.n {
            for q in p.row_ptr[i]..p.row_ptr[i + 1] {
                let j = p.col[q] as usize;
                b = b.max(i.abs_diff(j));
            }
        }
        b
    }

    /// Factor `ak K + am M + ac C`.
    pub fn new(
        p: &SymPattern,
        ak: f64,
        am: f64,
        ac: f64,
        what: &'static str,
    ) -> Result<Self, FactorError> {
        let n = p.n;
        let b = Self::bandwidth(p);
        let w = b + 1;
        let mut l = vec![0.0; n * w];
        for i in 0..n {
            for q in p.row_ptr[i]..p.row_ptr[i + 1] {
                let j = p.col[q] as usize;
                if j <= i {
                    l[i * w + (j + b - i)] = ak * p.k[q] + am * p.m[q] + ac * p.c[q];
                }
            }
        }
        let mut diag = vec![0.0; n];
        for i in 0..n {
            let j0 = i.saturating_sub(b);
            for j in j0..=i {
                // s = A_ij - sum_k L_ik L_jk, k from max(i,j)-b .. j-1
                let k0 = j0.max(j.saturating_sub(b));
                let mut s = l[i * w + (j + b - i)];
                for k in k0..j {
                    s -= l[i * w + (k + b - i)] * l[j * w + (k + b - j)];
                }
                if j == i {
                    if s.is_nan() || s <= 0.0 || !s.is_finite() {
                        return Err(FactorError {
                            what,
                            detail: format!("pivot {s:.3e} at DOF {i}"),
                        });
                    }
                    let d = s.sqrt();
                    l[i * w + b] = d;
                    diag[i] = d;
                } else {
                    l[i * w + (j + b - i)] = s / diag[j];
                }
            }
        }
        // To the unit form: L1_ij = L_ij / L_jj, D_i = L_ii^2.
        let mut inv_d = vec![0.0; n];
        for i in 0..n {
            for j in i.saturating_sub(b)..i {
                l[i * w + (j + b - i)] /= diag[j];
            }
            l[i * w + b] = 1.0;
            inv_d[i] = 1.0 / (diag[i] * diag[i]);
        }
        Ok(Self::with_unit_factor(n, b, l, inv_d))
    }

    fn with_unit_factor(n: usize, b: usize, l: Vec<f64>, inv_d: Vec<f64>) -> Self {
        let w = b + 1;
        let mut u = vec![0.0; n * b];
        for i in 0..n {
            for k in 1..=b {
                if i + k < n {
                    let r = i + k;
                    u[i * b + (k - 1)] = l[r * w + (i + b - r)];
                }
            }
        }
        BandCholesky { n, b, l, u, inv_d }
    }

    pub fn n(&self) -> usize {
        self.n
    }

    pub fn half_bandwidth(&self) -> usize {
        self.b
    }

    /// Solve A x = r in place. Allocates nothing.
    pub fn solve_in_place(&self, r: &mut [f64]) {
        // The three-beam track has half-bandwidth 9; a compile-time width lets the
        // compiler unroll the row products and drop the bounds checks.
        match self.b {
            9 => self.solve_fixed::<9>(r),
            5 => self.solve_fixed::<5>(r),
            3 => self.solve_fixed::<3>(r),
            _ => self.solve_general(r),
        }
    }

    /// The sweeps of `solve_general` for a half-bandwidth known at compile time. The
    /// first B rows, whose band is cut by the matrix edge, take the general form.
    fn solve_fixed<const B: usize>(&self, r: &mut [f64]) {
        let n = self.n;
        if n <= 2 * B {
            return self.solve_general(r);
        }
        let w = B + 1;
        let l = &self.l[..n * w];
        let inv_d = &self.inv_d[..n];
        let r = &mut r[..n];
        // Forward: L1 z = r. Only the last term of a row depends on the row just solved;
        // it is kept in a register (`prev`) so the chain from row to row is one multiply
        // and one subtract. Two partial sums break the add chain of the rest.
        for i in 0..B {
            let row = &l[i * w + (B - i)..i * w + B];
            let s: f64 = row.iter().zip(&r[..i]).map(|(a, b)| a * b).sum();
            r[i] -= s;
        }
        // The two most recent unknowns stay in registers: reloading a value stored one
        // or two rows earlier, as part of a wide load, would stall on store forwarding.
        let (mut p2, mut p1) = (r[B - 2], r[B - 1]);
        for i in B..n {
            let row: &[f64; B] = l[i * w..i * w + B].try_into().unwrap();
            let old = &r[i - B..i - 2];
            let (mut a0, mut a1) = (0.0, 0.0);
            let mut k = 0;
            while k + 1 < B - 2 {
                a0 += row[k] * old[k];
                a1 += row[k + 1] * old[k + 1];
                k += 2;
            }
            if k < B - 2 {
                a0 += row[k] * old[k];
            }
            let z = ((r[i] - (a0 + a1)) - row[B - 2] * p2) - row[B - 1] * p1;
            r[i] = z;
            p2 = p1;
            p1 = z;
        }
        // Diagonal: w = D^-1 z.
        for (ri, di) in r.iter_mut().zip(inv_d) {
            *ri *= di;
        }
        // Backward: L1^T x = w, row-oriented on the stored transpose, the same way.
        let u = &self.u[..n * B];
        for i in (n - B..n).rev() {
            let m = n - 1 - i;
            let row = &u[i * B..i * B + m];
            let s: f64 = row.iter().zip(&r[i + 1..n]).map(|(a, b)| a * b).sum();
            r[i] -= s;
        }
        let (mut p2, mut p1) = (r[n - B + 1], r[n - B]);
        for i in (0..n - B).rev() {
            let row: &[f64; B] = u[i * B..i * B + B].try_into().unwrap();
            let old = &r[i + 3..i + 1 + B];
            let (mut a0, mut a1) = (0.0, 0.0);
            let mut k = 0;
            while k + 1 < B - 2 {
                a0 += row[k + 2] * old[k];
                a1 += row[k + 3] * old[k + 1];
                k += 2;
            }
            if k < B - 2 {
                a0 += row[k + 2] * old[k];
            }
            let x = ((r[i] - (a0 + a1)) - row[1] * p2) - row[0] * p1;
            r[i] = x;
            p2 = p1;
            p1 = x;
        }
    }

    fn solve_general(&self, r: &mut [f64]) {
        let (n, b) = (self.n, self.b);
        let w = b + 1;
        let l = &self.l;
        for i in 0..n {
            let j0 = i.saturating_sub(b);
            let row = &l[i * w + (j0 + b - i)..i * w + b];
            let s: f64 = row.iter().zip(&r[j0..i]).map(|(a, b)| a * b).sum();
            r[i] -= s;
        }
        for (ri, di) in r[..n].iter_mut().zip(&self.inv_d) {
            *ri *= di;
        }
        for i in (0..n).rev() {
            let xi = r[i];
            let j0 = i.saturating_sub(b);
            let row = &l[i * w + (j0 + b - i)..i * w + b];
            for (lij, yj) in row.iter().zip(r[j0..i].iter_mut()) {
                *yj -= lij * xi;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unrolled fixed-width sweeps equal the general ones, and both invert
    /// L1 D L1^T for a random unit band factor.
    #[test]
    fn fixed_width_solve_equals_general() {
        for &(n, b) in &[(40usize, 9usize), (19, 9), (30, 5), (25, 3), (12, 4)] {
            let w = b + 1;
            let mut l = vec![0.0; n * w];
            let mut inv_d = vec![0.0; n];
            let mut seed = 12345u64;
            let mut rnd = || {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            };
            for i in 0..n {
                for j in i.saturating_sub(b)..i {
                    l[i * w + (j + b - i)] = rnd();
                }
                l[i * w + b] = 1.0;
                inv_d[i] = 1.0 / (2.0 + rnd());
            }
            let f = BandCholesky::with_unit_factor(n, b, l, inv_d);
            let l1 = |i: usize, j: usize| -> f64 {
                if j > i || i - j > b {
                    0.0
                } else {
                    f.l[i * w + (j + b - i)]
                }
            };
            let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            // r = L1 D L1^T x
            let y: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|k| l1(k, i) * x[k]).sum::<f64>() / f.inv_d[i])
                .collect();
            let r: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|k| l1(i, k) * y[k]).sum())
                .collect();
            let mut r1 = r.clone();
            let mut r2 = r.clone();
            f.solve_in_place(&mut r1);
            f.solve_general(&mut r2);
            for i in 0..n {
                assert!(
                    (r1[i] - x[i]).abs() < 1e-10,
                    "n {n} b {b} i {i}: {} vs {}",
                    r1[i],
                    x[i]
                );
                assert!((r1[i] - r2[i]).abs() < 1e-12, "fixed vs general at {i}");
            }
        }
    }
}
