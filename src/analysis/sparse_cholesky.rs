//! faer's sparse Cholesky factorisation, for the static state (track and vehicles
//! coupled, AMD ordering) and as the reference the banded solver is tested against.
//! The Newmark effective matrix `K + a0 M + a1 C` is formed from the track's pattern
//! (`upper_csc`) and factored once; a solve allocates nothing
//! (`Factor::solve_in_place`).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, LltRef, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par, Side};

use crate::track::pattern::SymPattern;

/// Upper triangle of `ak K + am M + ac C` as a faer column-major sparse matrix: column
/// j holds rows i <= j, which by symmetry are row j's entries with col <= j.
pub fn upper_csc(p: &SymPattern, ak: f64, am: f64, ac: f64) -> SparseColMat<usize, f64> {
    let mut col_ptr = Vec::with_capacity(p.n + 1);
    let mut row_idx = Vec::new();
    let mut vals = Vec::new();
    col_ptr.push(0usize);
    for j in 0..p.n {
        for q in p.row_ptr[j]..p.row_ptr[j + 1] {
            let i = p.col[q] as usize;
            if i <= j {
                row_idx.push(i);
                vals.push(ak * p.k[q] + am * p.m[q] + ac * p.c[q]);
            }
        }
        col_ptr.push(row_idx.len());
    }
    let sym = SymbolicSparseColMat::new_checked(p.n, p.n, col_ptr, None, row_idx);
    SparseColMat::new(sym, vals)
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
