//! Sparse symmetric matrices of the structure and the factored effective matrix.
//!
//! The structure's mass, damping and stiffness matrices share one compressed-row
//! pattern (`SymPattern`), built once from element triplets. The Newmark effective
//! matrix `K + a0 M + a1 C` is factored once with faer's sparse Cholesky; the time loop
//! only back-substitutes, with scratch memory allocated up front (`Factor::solve_in_place`
//! allocates nothing).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, LltRef, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par, Side};

/// One entry of an element matrix, before assembly.
#[derive(Clone, Copy, Debug)]
pub struct Entry {
    pub row: usize,
    pub col: usize,
    pub k: f64,
    pub m: f64,
    pub c: f64,
}

/// Full (both triangles) compressed-row storage of K, M and C on one pattern.
#[derive(Clone, Debug)]
pub struct SymPattern {
    pub n: usize,
    pub row_ptr: Vec<usize>,
    pub col: Vec<u32>,
    pub k: Vec<f64>,
    pub m: Vec<f64>,
    pub c: Vec<f64>,
}

impl SymPattern {
    /// Assemble from entries (duplicates are summed). Entries are given for both
    /// triangles by the element routines (they add full symmetric element matrices).
    pub fn from_entries(n: usize, entries: &[Entry]) -> Self {
        let mut rows: Vec<Vec<(usize, f64, f64, f64)>> = vec![Vec::new(); n];
        for e in entries {
            rows[e.row].push((e.col, e.k, e.m, e.c));
        }
        let mut row_ptr = Vec::with_capacity(n + 1);
        let mut col = Vec::new();
        let (mut k, mut m, mut c) = (Vec::new(), Vec::new(), Vec::new());
        row_ptr.push(0);
        for r in rows.iter_mut() {
            r.sort_by_key(|e| e.0);
            let mut last: Option<usize> = None;
            for &(j, kv, mv, cv) in r.iter() {
                if last == Some(j) {
                    let l = col.len() - 1;
                    k[l] += kv;
                    m[l] += mv;
                    c[l] += cv;
                } else {
                    col.push(j as u32);
                    k.push(kv);
                    m.push(mv);
                    c.push(cv);
                    last = Some(j);
                }
            }
            row_ptr.push(col.len());
        }
        SymPattern {
            n,
            row_ptr,
            col,
            k,
            m,
            c,
        }
    }

    pub fn nnz(&self) -> usize {
        self.col.len()
    }

    /// Value of one matrix at (i, j), 0 if outside the pattern (for tests).
    pub fn get(&self, which: Which, i: usize, j: usize) -> f64 {
        let v = match which {
            Which::K => &self.k,
            Which::M => &self.m,
            Which::C => &self.c,
        };
        for p in self.row_ptr[i]..self.row_ptr[i + 1] {
            if self.col[p] as usize == j {
                return v[p];
            }
        }
        0.0
    }

    /// `y = A x` for one of the matrices.
    pub fn mul(&self, which: Which, x: &[f64], y: &mut [f64]) {
        let v = match which {
            Which::K => &self.k,
            Which::M => &self.m,
            Which::C => &self.c,
        };
        for i in 0..self.n {
            let mut s = 0.0;
            for p in self.row_ptr[i]..self.row_ptr[i + 1] {
                s += v[p] * x[self.col[p] as usize];
            }
            y[i] = s;
        }
    }

    /// Fused `y = M x1 + C x2` (the Newmark right-hand side), one pass over the pattern.
    #[inline]
    pub fn mul_mc(&self, x1: &[f64], x2: &[f64], y: &mut [f64]) {
        let (rp, col, m, c) = (&self.row_ptr, &self.col, &self.m, &self.c);
        // Separate accumulators for M and C, two each: rows are independent, and short
        // add chains let consecutive rows overlap.
        for i in 0..self.n {
            let (a, b) = (rp[i], rp[i + 1]);
            let (cc, mm, dd) = (&col[a..b], &m[a..b], &c[a..b]);
            let mut s = [0.0f64; 4];
            let len = cc.len();
            let mut t = 0;
            while t + 2 <= len {
                let (j0, j1) = (cc[t] as usize, cc[t + 1] as usize);
                s[0] += mm[t] * x1[j0];
                s[1] += dd[t] * x2[j0];
                s[2] += mm[t + 1] * x1[j1];
                s[3] += dd[t + 1] * x2[j1];
                t += 2;
            }
            if t < len {
                let j = cc[t] as usize;
                s[0] += mm[t] * x1[j];
                s[1] += dd[t] * x2[j];
            }
            y[i] = (s[0] + s[2]) + (s[1] + s[3]);
        }
    }

    /// Largest relative asymmetry |A_ij - A_ji| / max|A| over the three matrices.
    pub fn max_asymmetry(&self) -> f64 {
        let mut worst: f64 = 0.0;
        for which in [Which::K, Which::M, Which::C] {
            let v = match which {
                Which::K => &self.k,
                Which::M => &self.m,
                Which::C => &self.c,
            };
            let scale = v.iter().fold(0.0f64, |a, b| a.max(b.abs())).max(1e-300);
            for i in 0..self.n {
                for p in self.row_ptr[i]..self.row_ptr[i + 1] {
                    let j = self.col[p] as usize;
                    let d = (v[p] - self.get(which, j, i)).abs() / scale;
                    worst = worst.max(d);
                }
            }
        }
        worst
    }

    /// Upper triangle of `ak K + am M + ac C` as a faer column-major sparse matrix
    /// (for a symmetric matrix, row i's entries with j >= i are column i's upper part
    /// read transposed, so the CSR upper triangle is the CSC of the lower... we build
    /// the CSC of the upper triangle directly: column j holds rows i <= j, which by
    /// symmetry are row j's entries with col <= j).
    pub fn upper_csc(&self, ak: f64, am: f64, ac: f64) -> SparseColMat<usize, f64> {
        let mut col_ptr = Vec::with_capacity(self.n + 1);
        let mut row_idx = Vec::new();
        let mut vals = Vec::new();
        col_ptr.push(0usize);
        for j in 0..self.n {
            for p in self.row_ptr[j]..self.row_ptr[j + 1] {
                let i = self.col[p] as usize;
                if i <= j {
                    row_idx.push(i);
                    vals.push(ak * self.k[p] + am * self.m[p] + ac * self.c[p]);
                }
            }
            col_ptr.push(row_idx.len());
        }
        let sym = SymbolicSparseColMat::new_checked(self.n, self.n, col_ptr, None, row_idx);
        SparseColMat::new(sym, vals)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Which {
    K,
    M,
    C,
}

/// Factorisation failed: the matrix is not positive definite (a zero or negative
/// stiffness, a mechanism, or an unsupported structure).
#[derive(Debug, thiserror::Error)]
#[error("the {what} matrix is not positive definite ({detail}); check for a mechanism or a non-positive stiffness")]
pub struct FactorError {
    pub what: &'static str,
    pub detail: String,
}

/// A factored SPD matrix with the scratch memory for solves with up to `max_rhs`
/// right-hand sides.
pub struct Factor {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    scratch: MemBuffer,
    max_rhs: usize,
    n: usize,
}

impl Factor {
    /// Factor an upper-triangle CSC matrix. The natural (node-interleaved) DOF order of
    /// the track is banded, so no reordering is needed; `amd` selects AMD instead (for
    /// matrices with extra couplings, like the static system with vehicle DOFs).
    pub fn new(
        a: &SparseColMat<usize, f64>,
        amd: bool,
        max_rhs: usize,
        what: &'static str,
    ) -> Result<Self, FactorError> {
        let n = a.nrows();
        let ord = if amd {
            SymmetricOrdering::Amd
        } else {
            SymmetricOrdering::Identity
        };
        let symbolic =
            factorize_symbolic_cholesky(a.symbolic(), Side::Upper, ord, Default::default())
                .map_err(|e| FactorError {
                    what,
                    detail: format!("{e:?}"),
                })?;
        let mut values = vec![0.0; symbolic.len_val()];
        let par = Par::Seq;
        {
            let req = symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default());
            let mut buf = MemBuffer::new(req);
            let stack = MemStack::new(&mut buf);
            symbolic
                .factorize_numeric_llt::<f64>(
                    &mut values,
                    a.as_ref(),
                    Side::Upper,
                    Default::default(),
                    par,
                    stack,
                    Default::default(),
                )
                .map_err(|e| FactorError {
                    what,
                    detail: format!("{e:?}"),
                })?;
        }
        let scratch = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(max_rhs, par));
        Ok(Factor {
            symbolic,
            values,
            scratch,
            max_rhs,
            n,
        })
    }

    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of non-zeros stored in the factor.
    pub fn factor_len(&self) -> usize {
        self.values.len()
    }

    /// Solve in place for `ncols` right-hand sides stored column-major in `rhs`
    /// (`rhs.len() == n * ncols`, `ncols <= max_rhs`). Allocates nothing.
    pub fn solve_in_place(&mut self, rhs: &mut [f64], ncols: usize) {
        assert!(ncols <= self.max_rhs && rhs.len() == self.n * ncols);
        let mat = MatMut::from_column_major_slice_mut(rhs, self.n, ncols);
        let stack = MemStack::new(&mut self.scratch);
        LltRef::new(&self.symbolic, &self.values).solve_in_place_with_conj(
            Conj::No,
            mat,
            Par::Seq,
            stack,
        );
    }
}
