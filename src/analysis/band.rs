//! Banded Cholesky factorisation for the time loop.
//!
//! The track's DOFs are numbered node by node, so its effective matrix is banded with a
//! small half-bandwidth (9 for the three-beam track). A dense-band L L^T factor then
//! solves in two contiguous sweeps, about twice as fast here as the general sparse
//! solver (docs/performance.md). The factor is checked against faer's sparse Cholesky
//! in the tests.

use super::linalg::{FactorError, SymPattern};

pub struct BandCholesky {
    n: usize,
    b: usize,
    /// Row i holds L[i][i-b ..= i] at l[i*(b+1) ..], the diagonal last.
    l: Vec<f64>,
    inv_diag: Vec<f64>,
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
        let mut inv_diag = vec![0.0; n];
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
                    if !(s > 0.0) || !s.is_finite() {
                        return Err(FactorError {
                            what,
                            detail: format!("pivot {s:.3e} at DOF {i}"),
                        });
                    }
                    let d = s.sqrt();
                    l[i * w + b] = d;
                    inv_diag[i] = 1.0 / d;
                } else {
                    l[i * w + (j + b - i)] = s * inv_diag[j];
                }
            }
        }
        Ok(BandCholesky { n, b, l, inv_diag })
    }

    pub fn n(&self) -> usize {
        self.n
    }

    pub fn half_bandwidth(&self) -> usize {
        self.b
    }

    /// Solve A x = r in place. Allocates nothing.
    pub fn solve_in_place(&self, r: &mut [f64]) {
        let (n, b) = (self.n, self.b);
        let w = b + 1;
        let l = &self.l;
        // Forward: L y = r. The partial sum over all but the last term does not depend on
        // the value computed just before, so consecutive rows overlap in the pipeline;
        // four accumulators break the floating-point add chain.
        for i in 0..n {
            let j0 = i.saturating_sub(b);
            let row = &l[i * w + (j0 + b - i)..i * w + b];
            let ys = &r[j0..i];
            let m = row.len();
            let mut s = r[i];
            if m > 0 {
                let (head, last) = (m - 1, row[m - 1] * ys[m - 1]);
                let mut acc = [0.0f64; 4];
                let mut k = 0;
                while k + 4 <= head {
                    acc[0] += row[k] * ys[k];
                    acc[1] += row[k + 1] * ys[k + 1];
                    acc[2] += row[k + 2] * ys[k + 2];
                    acc[3] += row[k + 3] * ys[k + 3];
                    k += 4;
                }
                while k < head {
                    acc[0] += row[k] * ys[k];
                    k += 1;
                }
                s -= (acc[0] + acc[1]) + (acc[2] + acc[3]);
                s -= last;
            }
            r[i] = s * self.inv_diag[i];
        }
        // Backward: L^T x = y, column-oriented so that row i of L is read contiguously.
        for i in (0..n).rev() {
            let xi = r[i] * self.inv_diag[i];
            r[i] = xi;
            let j0 = i.saturating_sub(b);
            let row = &l[i * w + (j0 + b - i)..i * w + b];
            for (lij, yj) in row.iter().zip(r[j0..i].iter_mut()) {
                *yj -= lij * xi;
            }
        }
    }
}
