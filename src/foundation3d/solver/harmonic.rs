//! The cross-section continuum solved harmonic by harmonic along the track.
//!
//! For the harmonic k = n pi / L the section's stiffness is K0 + k K1 + k^2 K2 (see
//! `foundation3d::model::element`); integrated along the track it is weighted by L/2 (L for
//! n = 0, where u_z = 0 and only the plane-strain part remains). Each harmonic is an
//! independent sparse SPD system of three unknowns a node: one symbolic Cholesky
//! factorisation (faer, AMD ordering, supernodal where faer's flop ratio chooses it)
//! serves them all, and the harmonics are factored and solved in parallel (rayon).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par, Side};
use rayon::prelude::*;

use crate::analysis::sparse_cholesky::FactorError;
use crate::foundation3d::model::element::{BadElement, Q9Matrices};
use crate::foundation3d::model::{Component, SectionMesh};

/// The assembled section: free-DOF numbering, the upper-triangle pattern and the four
/// parts of the stiffness on it.
pub struct SectionSystem {
    /// Free DOF of (node, component) at 3 node + component, or None where fixed.
    pub dof: Vec<Option<usize>>,
    pub n: usize,
    pattern: SymbolicSparseColMat<usize>,
    k0_cos: Vec<f64>,
    k0_sin: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    /// Positions of the u_z diagonal entries (held at zero for n = 0).
    uz_diag: Vec<usize>,
    symbolic: SymbolicCholesky<usize>,
}

/// Assembly or factorisation failed.
#[derive(Debug, thiserror::Error)]
pub enum HarmonicError {
    #[error(transparent)]
    Element(#[from] BadElement),
    #[error(transparent)]
    Factor(#[from] FactorError),
}

impl SectionSystem {
    pub fn assemble(mesh: &SectionMesh) -> Result<Self, HarmonicError> {
        let nn = mesh.nodes.len();
        let mut fixed = vec![false; 3 * nn];
        for &(node, c) in &mesh.fixed {
            fixed[3 * node + c as usize] = true;
        }
        let mut dof = vec![None; 3 * nn];
        let mut n = 0;
        for (i, f) in fixed.iter().enumerate() {
            if !f {
                dof[i] = Some(n);
                n += 1;
            }
        }
        // pattern: rows <= col of every element coupling
        let mut cols: Vec<Vec<usize>> = vec![vec![]; n];
        let gdofs = |e: &crate::foundation3d::model::Element| -> [Option<usize>; 27] {
            let mut g = [None; 27];
            for a in 0..9 {
                for c in 0..3 {
                    g[3 * a + c] = dof[3 * e.nodes[a] + c];
                }
            }
            g
        };
        for e in &mesh.elements {
            let g = gdofs(e);
            for p in g.iter().flatten() {
                for q in g.iter().flatten() {
                    if p <= q {
                        cols[*q].push(*p);
                    }
                }
            }
        }
        let mut col_ptr = vec![0];
        let mut row_idx = vec![];
        for c in cols.iter_mut() {
            c.sort_unstable();
            c.dedup();
            row_idx.extend_from_slice(c);
            col_ptr.push(row_idx.len());
        }
        drop(cols);
        let nnz = row_idx.len();
        let mut parts = [
            vec![0.0; nnz],
            vec![0.0; nnz],
            vec![0.0; nnz],
            vec![0.0; nnz],
        ];
        let pos = |row: usize, col: usize| -> usize {
            let s = &row_idx[col_ptr[col]..col_ptr[col + 1]];
            col_ptr[col] + s.binary_search(&row).expect("in the pattern")
        };
        for (ei, e) in mesh.elements.iter().enumerate() {
            let m = Q9Matrices::new(&mesh.element_xy(ei), &e.material)?;
            let g = gdofs(e);
            for p in 0..27 {
                let Some(gp) = g[p] else { continue };
                for q in 0..27 {
                    let Some(gq) = g[q] else { continue };
                    if gp <= gq {
                        let k = pos(gp, gq);
                        parts[0][k] += m.k0_cos[p][q];
                        parts[1][k] += m.k0_sin[p][q];
                        parts[2][k] += m.k1[p][q];
                        parts[3][k] += m.k2[p][q];
                    }
                }
            }
        }
        let uz_diag: Vec<usize> = (0..nn)
            .filter_map(|i| dof[3 * i + Component::Z as usize])
            .map(|d| pos(d, d))
            .collect();
        let pattern = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let symbolic = factorize_symbolic_cholesky(
            pattern.as_ref(),
            Side::Upper,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| FactorError {
            what: "section",
            detail: format!("{e:?}"),
        })?;
        let [k0_cos, k0_sin, k1, k2] = parts;
        Ok(SectionSystem {
            dof,
            n,
            pattern,
            k0_cos,
            k0_sin,
            k1,
            k2,
            uz_diag,
            symbolic,
        })
    }

    /// Entries of the factor (the numeric factorisation stores this many f64).
    pub fn factor_len(&self) -> usize {
        self.symbolic.len_val()
    }

    /// Whether faer chose its supernodal factorisation for this pattern.
    pub fn is_supernodal(&self) -> bool {
        matches!(
            self.symbolic.raw(),
            faer::sparse::linalg::cholesky::SymbolicCholeskyRaw::Supernodal(_)
        )
    }

    /// Bytes one factorisation needs at once: the factor and faer's scratch.
    pub fn factor_bytes(&self) -> usize {
        let scratch = self
            .symbolic
            .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
            .size_bytes()
            .max(
                self.symbolic
                    .solve_in_place_scratch::<f64>(1, Par::Seq)
                    .size_bytes(),
            );
        8 * self.factor_len() + scratch + 8 * self.k0_cos.len()
    }

    /// Stiffness values of the harmonic of wavenumber `k` (rad/m), not yet weighted by
    /// the integral along the track; `k == 0` is the plane-strain harmonic with u_z held.
    fn values(&self, k: f64, out: &mut [f64]) {
        if k == 0.0 {
            out.copy_from_slice(&self.k0_cos);
            for &p in &self.uz_diag {
                out[p] += 1.0;
            }
        } else {
            let k2 = k * k;
            for i in 0..out.len() {
                out[i] = self.k0_cos[i] + self.k0_sin[i] + k * self.k1[i] + k2 * self.k2[i];
            }
        }
    }

    /// Solve each harmonic of `wavenumbers` (rad/m) for the load `rhs` (free DOFs):
    /// returns `K(k)^-1 rhs` for each, unweighted. `tick` is called once a harmonic.
    pub fn solve_harmonics(
        &self,
        wavenumbers: &[f64],
        rhs: &[f64],
        tick: &(dyn Fn() + Sync),
    ) -> Result<Vec<Vec<f64>>, HarmonicError> {
        assert_eq!(rhs.len(), self.n);
        let nnz = self.k0_cos.len();
        wavenumbers
            .par_iter()
            .map_init(
                || {
                    let fs = self
                        .symbolic
                        .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default());
                    let ss = self.symbolic.solve_in_place_scratch::<f64>(1, Par::Seq);
                    (
                        vec![0.0; nnz],
                        vec![0.0; self.factor_len()],
                        MemBuffer::new(fs.or(ss)),
                    )
                },
                |(a, l, buf), &k| {
                    self.values(k, a);
                    let mat = SparseColMatRef::new(self.pattern.as_ref(), a);
                    self.symbolic
                        .factorize_numeric_llt::<f64>(
                            l,
                            mat,
                            Side::Upper,
                            Default::default(),
                            Par::Seq,
                            MemStack::new(buf),
                            Default::default(),
                        )
                        .map_err(|e| FactorError {
                            what: "section harmonic",
                            detail: format!("k = {k} rad/m: {e:?}"),
                        })?;
                    let mut x = rhs.to_vec();
                    LltRef::new(&self.symbolic, l).solve_in_place_with_conj(
                        Conj::No,
                        MatMut::from_column_major_slice_mut(&mut x, self.n, 1),
                        Par::Seq,
                        MemStack::new(buf),
                    );
                    tick();
                    Ok(x)
                },
            )
            .collect()
    }

    /// The full nodal value of component `c` of node `i` from a free-DOF vector.
    pub fn value(&self, x: &[f64], node: usize, c: Component) -> f64 {
        self.dof[3 * node + c as usize].map_or(0.0, |d| x[d])
    }

    /// Add a nodal force to a free-DOF load vector (ignored where the DOF is fixed).
    pub fn add_force(&self, rhs: &mut [f64], node: usize, c: Component, f: f64) {
        if let Some(d) = self.dof[3 * node + c as usize] {
            rhs[d] += f;
        }
    }
}

/// The track-length weight of a harmonic's energy: the integral of cos^2 (or sin^2)
/// over [0, L]: L for n = 0, L/2 otherwise.
pub fn length_weight(n: usize, length_m: f64) -> f64 {
    if n == 0 {
        length_m
    } else {
        0.5 * length_m
    }
}
