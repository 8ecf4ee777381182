//! The 2.5D tunnel–ground solver: for one frequency, the cross-section mesh's complex
//! symmetric K0 + ξ K1 + ξ² K2 − ω² M is assembled once, its sparsity pattern analysed
//! once, and factored and solved for each wavenumber ξ the quadrature asks for.
//!
//! The factorisation: A = R + iI complex symmetric is solved as the real symmetric
//! indefinite [[R, I], [I, −R]] (x, −y) = (b_r, b_i), interleaved per DOF, with faer's
//! supernodal Bunch–Kaufman LBLᵀ (AMD ordering, symbolic part once per mesh). faer's
//! complex sparse LU bounds its fill by the pattern of AᵀA (COLAMD); on the 240 000-DOF
//! full-space mesh at 80 Hz it took 33 s a factorisation against 5.8 s for this, with
//! the same displacements to four digits (docs/ground.md). The point response is the
//! inverse transform over ξ (`inverse_transform`), by an adaptive quadrature that splits
//! the intervals whose estimate moves until the whole moves by less than the tolerance.
//!
//! The source is a vertical harmonic point force, unit amplitude, at x = 0 along the
//! track: its transform is 1 at every ξ. By symmetry the vertical and across responses
//! are even in ξ and the along-track one is odd, so only ξ ≥ 0 is solved:
//! u(z) = (1/π) ∫₀^∞ Û(ξ) cos(ξz) dξ, u_along(z) = (1/π) ∫₀^∞ W(ξ) sin(ξz) dξ.

use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymmetricOrdering};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::Side;
use num_complex::Complex64 as C;
use std::collections::HashMap;

use crate::foundation3d::model::element::shape;
use crate::ground::model::element::{ElementMatrices, FoldedElement};
use crate::ground::model::section::GroundMesh;

/// Why a frequency could not be solved.
#[derive(Debug, thiserror::Error)]
pub enum GroundSolveError {
    #[error(transparent)]
    Folded(#[from] FoldedElement),
    #[error("the point ({x:.3}, {y:.3}) m of {what} is not in the mesh")]
    Outside { what: String, x: f64, y: f64 },
    #[error(
        "the sparse factorisation failed at {frequency_hz} Hz, xi = {xi_rad_m} rad/m: {detail}"
    )]
    Factor {
        frequency_hz: f64,
        xi_rad_m: f64,
        detail: String,
    },
    #[error("the factorisation at {frequency_hz} Hz needs about {need_gib:.2} GiB, more than the {limit_gib:.2} GiB allowed (output.max_memory_gib); use fewer elements per wavelength or a smaller domain")]
    Memory {
        frequency_hz: f64,
        need_gib: f64,
        limit_gib: f64,
    },
}

/// The assembled system of one mesh at one frequency (its PML depends on ω).
pub struct System {
    pub n: usize,
    /// Equation number of (node, component), `u32::MAX` where fixed.
    eq: Vec<[u32; 3]>,
    /// K0 − ω² M, K1, K2 on the pattern.
    a0: Vec<C>,
    k1: Vec<C>,
    k2: Vec<C>,
    /// The real symmetric equivalent [[Re A, Im A], [Im A, −Re A]] (per DOF), its
    /// upper triangle's entries as (complex entry, part: 0 Re, 1 Im, 2 −Re).
    real_map: Vec<(u32, u8)>,
    /// The complex pattern (full columns), for products.
    pattern: SymbolicSparseColMat<usize>,
    real_mat: SparseColMat<usize, f64>,
    real_symbolic: faer::sparse::linalg::cholesky::SymbolicCholesky<usize>,
    /// Nonzeros of L of a symmetric (AMD) ordering of the pattern: the fill estimate.
    pub fill_estimate: usize,
    /// The equation of the tied vertical components (`GroundMesh::tied`), if any.
    pub tied_equation: Option<u32>,
}

/// Where a section point is: the equations and shape-function weights of its element's
/// nodes, per component.
#[derive(Clone, Debug)]
pub struct PointWeights {
    pub entries: [Vec<(u32, f64)>; 3],
}

/// Locate a point in the mesh: its element and local coordinates (Newton's method on
/// the isoparametric map, from the centre of each element whose box holds the point).
pub fn locate(mesh: &GroundMesh, p: [f64; 2]) -> Option<(usize, f64, f64)> {
    let tol = 1e-9;
    for (e, el) in mesh.elements.iter().enumerate() {
        let xy: Vec<[f64; 2]> = el.nodes.iter().map(|&n| mesh.nodes[n]).collect();
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for q in &xy {
            x0 = x0.min(q[0]);
            x1 = x1.max(q[0]);
            y0 = y0.min(q[1]);
            y1 = y1.max(q[1]);
        }
        let pad = 1e-6 * (x1 - x0 + y1 - y0);
        if p[0] < x0 - pad || p[0] > x1 + pad || p[1] < y0 - pad || p[1] > y1 + pad {
            continue;
        }
        let (mut s, mut t) = (0.0, 0.0);
        for _ in 0..30 {
            let (n, ns, nt) = shape(s, t);
            let (mut fx, mut fy, mut j11, mut j12, mut j21, mut j22) =
                (-p[0], -p[1], 0.0, 0.0, 0.0, 0.0);
            for a in 0..9 {
                fx += n[a] * xy[a][0];
                fy += n[a] * xy[a][1];
                j11 += ns[a] * xy[a][0];
                j21 += ns[a] * xy[a][1];
                j12 += nt[a] * xy[a][0];
                j22 += nt[a] * xy[a][1];
            }
            let det = j11 * j22 - j12 * j21;
            if det.abs() < 1e-300 {
                break;
            }
            let ds = (j22 * fx - j12 * fy) / det;
            let dt = (-j21 * fx + j11 * fy) / det;
            s -= ds;
            t -= dt;
            if ds.abs() + dt.abs() < 1e-13 {
                break;
            }
        }
        if s.abs() <= 1.0 + tol && t.abs() <= 1.0 + tol {
            return Some((e, s.clamp(-1.0, 1.0), t.clamp(-1.0, 1.0)));
        }
    }
    None
}

/// The sparsity pattern (full columns, in equation order; the equations of a node are
/// consecutive, the tied equation last, its column the union of its nodes' neighbours).
fn pattern(
    mesh: &GroundMesh,
    eq: &[[u32; 3]],
    n: usize,
    tied_eq: Option<u32>,
) -> (Vec<usize>, Vec<usize>) {
    let nn = mesh.nodes.len();
    // node adjacency
    let mut adj: Vec<Vec<u32>> = vec![vec![]; nn];
    for el in &mesh.elements {
        for &a in &el.nodes {
            for &b in &el.nodes {
                adj[a].push(b as u32);
            }
        }
    }
    for v in adj.iter_mut() {
        v.sort_unstable();
        v.dedup();
    }
    // columns in equation order: equations of a node are consecutive
    let mut col_ptr = Vec::with_capacity(n + 1);
    let mut row_idx = Vec::new();
    col_ptr.push(0);
    let column = |nodes: &mut dyn Iterator<Item = usize>, row_idx: &mut Vec<usize>| {
        let start = row_idx.len();
        for node in nodes {
            for &m in &adj[node] {
                for &r in &eq[m as usize] {
                    if r != u32::MAX {
                        row_idx.push(r as usize);
                    }
                }
            }
        }
        row_idx[start..].sort_unstable();
        let mut w = start;
        for k in start..row_idx.len() {
            if k == start || row_idx[k] != row_idx[w - 1] {
                row_idx[w] = row_idx[k];
                w += 1;
            }
        }
        row_idx.truncate(w);
    };
    for (node, e) in eq.iter().enumerate() {
        for &c in e.iter() {
            if c == u32::MAX || Some(c) == tied_eq {
                continue;
            }
            column(&mut std::iter::once(node), &mut row_idx);
            col_ptr.push(row_idx.len());
        }
    }
    if tied_eq.is_some() {
        column(&mut mesh.tied.iter().copied(), &mut row_idx);
        col_ptr.push(row_idx.len());
    }
    (col_ptr, row_idx)
}

/// The pattern of the real symmetric equivalent [[Re A, Im A], [Im A, −Re A]] (per
/// unknown), upper triangle, and where each of its entries comes from: (the complex
/// entry, part 0 Re, 1 Im, 2 −Re).
fn real_equivalent(
    sym: &SymbolicSparseColMat<usize>,
) -> (SymbolicSparseColMat<usize>, Vec<(u32, u8)>) {
    // the real symmetric equivalent, upper triangle
    let n = sym.nrows();
    let (cp, ri) = (sym.col_ptr(), sym.row_idx());
    let mut rcol = vec![0usize];
    let mut rrow = vec![];
    let mut real_map = vec![];
    for c in 0..n {
        for half in 0..2 {
            for k in cp[c]..cp[c + 1] {
                let r = ri[k];
                if r > c {
                    break;
                }
                // column 2c: rows 2r (Re), 2r+1 (Im); column 2c+1: 2r (Im), 2r+1 (−Re)
                let parts: &[(usize, u8)] = match (half, r == c) {
                    (0, false) => &[(0, 0), (1, 1)],
                    (0, true) => &[(0, 0)],
                    (_, _) => &[(0, 1), (1, 2)],
                };
                for &(off, part) in parts {
                    rrow.push(2 * r + off);
                    real_map.push((k as u32, part));
                }
            }
            rcol.push(rrow.len());
        }
    }
    (
        SymbolicSparseColMat::new_checked(2 * n, 2 * n, rcol, None, rrow),
        real_map,
    )
}

impl System {
    /// Assemble the mesh's matrices at angular frequency `omega`.
    pub fn assemble(mesh: &GroundMesh, omega: f64) -> Result<Self, GroundSolveError> {
        let nn = mesh.nodes.len();
        let mut eq = vec![[0u32; 3]; nn];
        for &(node, c) in &mesh.fixed {
            eq[node][c as usize] = u32::MAX;
        }
        // the tied vertical components share the last equation
        const TIED: u32 = u32::MAX - 1;
        for &node in &mesh.tied {
            eq[node][1] = TIED;
        }
        let mut n = 0u32;
        for e in eq.iter_mut() {
            for c in e.iter_mut() {
                if *c != u32::MAX && *c != TIED {
                    *c = n;
                    n += 1;
                }
            }
        }
        let tied_eq = (!mesh.tied.is_empty()).then_some(n);
        if let Some(t) = tied_eq {
            for &node in &mesh.tied {
                eq[node][1] = t;
            }
            n += 1;
        }
        let n = n as usize;
        let (col_ptr, row_idx) = pattern(mesh, &eq, n, tied_eq);
        let nnz = row_idx.len();
        let z = C::new(0.0, 0.0);
        let (mut a0, mut k1, mut k2) = (vec![z; nnz], vec![z; nnz], vec![z; nnz]);
        // Elements of the same shape, medium and stretch have the same matrices: the
        // structured regions repeat a few shapes many times.
        let mut cache: HashMap<Vec<u64>, Box<ElementMatrices>> = HashMap::new();
        let w2 = omega * omega;
        for el in &mesh.elements {
            let mut xy = [[0.0; 2]; 9];
            for (a, &nd) in el.nodes.iter().enumerate() {
                xy[a] = mesh.nodes[nd];
            }
            let o = xy[0];
            let mut key: Vec<u64> = Vec::with_capacity(22);
            key.push(el.medium as u64);
            for q in &xy {
                key.push(((q[0] - o[0]) * 1e9).round() as i64 as u64);
                key.push(((q[1] - o[1]) * 1e9).round() as i64 as u64);
            }
            let c = xy[4];
            let (sx, sy) = mesh.pml.stretch(c[0], c[1]);
            let in_x = sx.im != 0.0 || mesh.pml.stretch(xy[2][0], c[1]).0.im != 0.0;
            let in_y = sy.im != 0.0
                || mesh.pml.stretch(c[0], xy[0][1]).1.im != 0.0
                || mesh.pml.stretch(c[0], xy[8][1]).1.im != 0.0;
            key.push(if in_x { o[0].to_bits() } else { 0 });
            key.push(if in_y { o[1].to_bits() } else { 0 });
            let em = match cache.get(&key) {
                Some(m) => m,
                None => {
                    let m = ElementMatrices::new(&xy, &mesh.media[el.medium], &mesh.pml)?;
                    cache.entry(key).or_insert(m)
                }
            };
            for (a, &na) in el.nodes.iter().enumerate() {
                for ca in 0..3 {
                    let r = eq[na][ca];
                    if r == u32::MAX {
                        continue;
                    }
                    for (b, &nb) in el.nodes.iter().enumerate() {
                        for cb in 0..3 {
                            let col = eq[nb][cb];
                            if col == u32::MAX {
                                continue;
                            }
                            let (p, q) = (3 * a + ca, 3 * b + cb);
                            let (s, t) = (col_ptr[col as usize], col_ptr[col as usize + 1]);
                            let k = s + row_idx[s..t]
                                .binary_search(&(r as usize))
                                .expect("in the pattern");
                            a0[k] += em.k0[p][q] - w2 * em.m[p][q];
                            k1[k] += em.k1[p][q];
                            k2[k] += em.k2[p][q];
                        }
                    }
                }
            }
        }
        let sym = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let (rsym, real_map) = real_equivalent(&sym);
        let real_symbolic = factorize_symbolic_cholesky(
            rsym.as_ref(),
            Side::Upper,
            SymmetricOrdering::Amd,
            Default::default(),
        )
        .map_err(|e| GroundSolveError::Factor {
            frequency_hz: omega / (2.0 * std::f64::consts::PI),
            xi_rad_m: 0.0,
            detail: format!("{e:?}"),
        })?;
        let fill_estimate = real_symbolic.len_val();
        let pattern = sym;
        let real_mat = SparseColMat::new(rsym, vec![0.0; real_map.len()]);
        Ok(System {
            pattern,
            real_map,
            real_mat,
            real_symbolic,
            n,
            eq,
            a0,
            k1,
            k2,
            fill_estimate,
            tied_equation: tied_eq,
        })
    }

    /// Bytes a frequency is expected to need: the factor of the real equivalent (its
    /// symbolic size, known before factoring) and as much again for faer's workspace,
    /// the system's own arrays, and a reduced basis of 40 vectors.
    pub fn memory_estimate_bytes(&self) -> f64 {
        let nnz = self.a0.len() as f64;
        2.0 * self.fill_estimate as f64 * 8.0
            + nnz * (3.0 * 16.0 + 8.0)
            + 2.0 * nnz * (8.0 + 8.0 + 8.0)
            + 40.0 * self.n as f64 * 16.0
    }

    /// The weights of a section point per component.
    pub fn point_weights(
        &self,
        mesh: &GroundMesh,
        p: [f64; 2],
        what: &str,
    ) -> Result<PointWeights, GroundSolveError> {
        let (e, s, t) = locate(mesh, p).ok_or_else(|| GroundSolveError::Outside {
            what: what.to_string(),
            x: p[0],
            y: p[1],
        })?;
        let (n, _, _) = shape(s, t);
        let mut entries: [Vec<(u32, f64)>; 3] = Default::default();
        for (a, &node) in mesh.elements[e].nodes.iter().enumerate() {
            if n[a].abs() < 1e-14 {
                continue;
            }
            for (c, list) in entries.iter_mut().enumerate() {
                let r = self.eq[node][c];
                if r != u32::MAX {
                    list.push((r, n[a]));
                }
            }
        }
        Ok(PointWeights { entries })
    }

    /// Factor at wavenumber ξ and solve for the right-hand sides in `rhs` (n × k,
    /// overwritten with the solutions).
    pub fn solve(&mut self, xi: f64, rhs: &mut faer::Mat<C>) -> Result<(), GroundSolveError> {
        let f = self.factor(xi);
        self.solve_factored(&f, rhs);
        Ok(())
    }

    /// Factor A(ξ) = K0 − ω²M + ξK1 + ξ²K2 as its real symmetric equivalent with faer's
    /// supernodal Bunch–Kaufman (intranode) LBLᵀ.
    pub fn factor(&mut self, xi: f64) -> Factored {
        use faer::dyn_stack::{MemBuffer, MemStack};
        let vals = self.real_mat.val_mut();
        for (v, &(k, part)) in vals.iter_mut().zip(&self.real_map) {
            let k = k as usize;
            let c = self.a0[k] + xi * self.k1[k] + (xi * xi) * self.k2[k];
            *v = match part {
                0 => c.re,
                1 => c.im,
                _ => -c.re,
            };
        }
        let sym = &self.real_symbolic;
        let n2 = 2 * self.n;
        let par = faer::Par::Seq;
        let mut f = Factored {
            l: vec![0.0f64; sym.len_val()],
            subdiag: vec![0.0f64; n2],
            fwd: vec![0usize; n2],
            inv: vec![0usize; n2],
        };
        let req = sym.factorize_numeric_intranode_lblt_scratch::<f64>(par, Default::default());
        let mut mem = MemBuffer::new(req);
        sym.factorize_numeric_intranode_lblt(
            &mut f.l,
            &mut f.subdiag,
            &mut f.fwd,
            &mut f.inv,
            self.real_mat.as_ref(),
            Side::Upper,
            par,
            MemStack::new(&mut mem),
            Default::default(),
        );
        f
    }

    /// Solve with a factorisation for the right-hand sides in `rhs` (n × k, overwritten
    /// with the solutions): (x, −y) of the real system for the solution x + iy.
    pub fn solve_factored(&self, f: &Factored, rhs: &mut faer::Mat<C>) {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::sparse::linalg::cholesky::IntranodeLbltRef;
        let sym = &self.real_symbolic;
        let n2 = 2 * self.n;
        let k = rhs.ncols();
        let par = faer::Par::Seq;
        let perm = faer::perm::PermRef::new_checked(&f.fwd, &f.inv, n2);
        let lblt = IntranodeLbltRef::new(sym, &f.l, &f.subdiag, perm);
        let mut mem = MemBuffer::new(sym.solve_in_place_scratch::<f64>(k, par));
        let mut b = faer::Mat::<f64>::zeros(n2, k);
        for j in 0..k {
            for i in 0..self.n {
                b[(2 * i, j)] = rhs[(i, j)].re;
                b[(2 * i + 1, j)] = rhs[(i, j)].im;
            }
        }
        lblt.solve_in_place_with_conj(faer::Conj::No, b.as_mut(), par, MemStack::new(&mut mem));
        for j in 0..k {
            for i in 0..self.n {
                rhs[(i, j)] = C::new(b[(2 * i, j)], -b[(2 * i + 1, j)]);
            }
        }
    }
}

/// A factorisation of one wavenumber's matrix (the real equivalent's LBLᵀ).
pub struct Factored {
    l: Vec<f64>,
    subdiag: Vec<f64>,
    fwd: Vec<usize>,
    inv: Vec<usize>,
}

/// A vertical point force at a section point, and its share in the half model (½ on
/// the centreline plane, where the mirror half takes the other half).
#[derive(Clone, Debug)]
pub struct SectionSource {
    pub point: [f64; 2],
    pub force_n: f64,
}

/// Samples of the receivers' responses over ξ: (ξ, per receiver (across, vertical, W)).
pub type Samples = Vec<(f64, Vec<[C; 3]>)>;

/// Options of the wavenumber solution and of the inverse transform over ξ.
#[derive(Clone, Copy, Debug)]
pub struct XiOptions {
    /// The quadrature stops when its estimated error at every receiver is below this
    /// fraction of that receiver's largest response.
    pub tolerance: f64,
    /// The most wavenumbers the quadrature evaluates (on the reduced model).
    pub max_evaluations: usize,
    /// Intervals of the quadrature's first pass.
    pub initial_intervals: usize,
    /// The reduced model over ξ: snapshots are added until the relative residual
    /// ‖F − A(ξ) V y‖ / ‖F‖ is below this at every candidate wavenumber.
    pub residual_tolerance: f64,
    /// The most snapshots (factorisations) per frequency.
    pub max_snapshots: usize,
    /// Candidate wavenumbers, evenly over [0, ξ_max], where the residual is checked.
    pub candidates: usize,
}

impl Default for XiOptions {
    fn default() -> Self {
        XiOptions {
            tolerance: 0.01,
            max_evaluations: 20_000,
            initial_intervals: 64,
            residual_tolerance: 1e-6,
            max_snapshots: 80,
            candidates: 1000,
        }
    }
}

/// A receiver in the section with the distances along the track to evaluate at.
#[derive(Clone, Debug)]
pub struct SectionReceiver {
    pub point: [f64; 2],
    pub along_m: Vec<f64>,
}

/// The response of one frequency: for each receiver and distance along the track,
/// (across, vertical, along) displacement per unit force, m/N.
#[derive(Clone, Debug)]
pub struct FrequencyResponse {
    pub frequency_hz: f64,
    pub u: Vec<Vec<[C; 3]>>,
    /// The wavenumbers the quadrature evaluated, the largest, and its estimated error
    /// (relative to each receiver's largest response, the worst receiver).
    pub evaluations: usize,
    pub xi_max_rad_m: f64,
    pub estimated_error: f64,
    pub converged: bool,
    /// The reduced model: its snapshots (factorisations) and its largest relative
    /// residual over the candidates.
    pub snapshots: Vec<f64>,
    pub max_residual: f64,
    pub dofs: usize,
    pub elements: usize,
    pub memory_estimate_bytes: f64,
    /// The samples: ξ and each receiver's Û (across, vertical, W along).
    pub samples: Samples,
    /// The field at every node, per distance along the track asked for (`respond`'s
    /// `field_along_m`): (across, vertical, along), m/N.
    pub field: Vec<Vec<[C; 3]>>,
}

/// Weights of ∫_a^b f(ξ) cos(ξx) dξ and ∫ f sin(ξx) dξ for f linear between f(a) and
/// f(b) (Filon's rule with a linear interpolant): ((wa_cos, wb_cos), (wa_sin, wb_sin)).
fn filon(a: f64, b: f64, x: f64) -> ((f64, f64), (f64, f64)) {
    let h = b - a;
    let th = x * h;
    // E0 = ∫₀¹ e^{iθt} dt, E1 = ∫₀¹ t e^{iθt} dt
    let (e0, e1) = if th.abs() < 1e-3 {
        let t2 = th * th;
        (
            C::new(1.0 - t2 / 6.0, th / 2.0 - th * t2 / 24.0),
            C::new(0.5 - t2 / 8.0, th / 3.0 - th * t2 / 30.0),
        )
    } else {
        let e = C::new(th.cos(), th.sin());
        let ith = C::new(0.0, th);
        let e0 = (e - 1.0) / ith;
        (e0, e / ith + (e - 1.0) / (th * th))
    };
    let ph = C::new((x * a).cos(), (x * a).sin());
    let wa = ph * (e0 - e1) * h;
    let wb = ph * e1 * h;
    ((wa.re, wb.re), (wa.im, wb.im))
}

/// The inverse transform of the samples (sorted by ξ) at distance `x` along the track:
/// (1/π)∫ Û cos for across and vertical, (1/π)∫ W sin for along.
pub fn inverse_transform(samples: &[(f64, Vec<[C; 3]>)], receiver: usize, x: f64) -> [C; 3] {
    let mut out = [C::new(0.0, 0.0); 3];
    for w in samples.windows(2) {
        let ((ca, cb), (sa, sb)) = filon(w[0].0, w[1].0, x);
        let (ua, ub) = (&w[0].1[receiver], &w[1].1[receiver]);
        out[0] += ua[0] * ca + ub[0] * cb;
        out[1] += ua[1] * ca + ub[1] * cb;
        out[2] += ua[2] * sa + ub[2] * sb;
    }
    for v in out.iter_mut() {
        *v /= std::f64::consts::PI;
    }
    out
}

/// The derivatives in ξ each snapshot adds to the reduced basis beside the solution.
const DERIVATIVES: usize = 4;

/// y = A x for a matrix on the system's pattern (full columns).
fn matvec(sys: &System, vals: &[C], x: &[C], y: &mut [C]) {
    let (cp, ri) = (sys.pattern.col_ptr(), sys.pattern.row_idx());
    y.iter_mut().for_each(|v| *v = C::new(0.0, 0.0));
    for (c, &xc) in x.iter().enumerate() {
        for k in cp[c]..cp[c + 1] {
            y[ri[k]] += vals[k] * xc;
        }
    }
}

fn dot(a: &[C], b: &[C]) -> C {
    a.iter().zip(b).map(|(x, y)| x.conj() * y).sum()
}

/// The minimal-residual reduced model over ξ: an orthonormal basis V of snapshots
/// A(ξ_k)⁻¹ F, and the Gram matrix of the products A_i v_k (A_0 = K0 − ω²M, A_1 = K1,
/// A_2 = K2), so that y(ξ) = argmin ‖F − A(ξ) V y‖ and its residual cost O(m³) for any
/// ξ. Only V is stored: a Gram entry (A_i v_k)ᴴ(A_j v_l) is v_kᴴ (A_iᴴ A_j v_l), and
/// A_iᴴ = conj(A_i) since A_i is complex symmetric.
pub(crate) struct Reduced {
    f: Vec<C>,
    ff: f64,
    v: Vec<Vec<C>>,
    /// A_iᴴ F.
    hf: [Vec<C>; 3],
    /// gram[q][q'] over q = 3 k + i; gf[q] = (A_i v_k)ᴴ F.
    gram: Vec<Vec<C>>,
    gf: Vec<C>,
    /// The receivers' values of each basis vector.
    at_receivers: Vec<Vec<[C; 3]>>,
}

/// y = conj(A) x = Aᴴ x for a complex symmetric A on the system's pattern.
fn matvec_conj(sys: &System, vals: &[C], x: &[C], y: &mut [C]) {
    let (cp, ri) = (sys.pattern.col_ptr(), sys.pattern.row_idx());
    y.iter_mut().for_each(|v| *v = C::new(0.0, 0.0));
    for (c, &xc) in x.iter().enumerate() {
        for k in cp[c]..cp[c + 1] {
            y[ri[k]] += vals[k].conj() * xc;
        }
    }
}

impl Reduced {
    fn new(sys: &System, f: Vec<C>) -> Self {
        let ff = dot(&f, &f).re;
        let mut hf: [Vec<C>; 3] = Default::default();
        for (h, vals) in hf.iter_mut().zip([&sys.a0, &sys.k1, &sys.k2]) {
            *h = vec![C::new(0.0, 0.0); sys.n];
            matvec_conj(sys, vals, &f, h);
        }
        Reduced {
            f,
            ff,
            v: vec![],
            hf,
            gram: vec![],
            gf: vec![],
            at_receivers: vec![],
        }
    }

    /// Add a snapshot to the basis (orthonormalised twice); false if it adds nothing.
    fn add(&mut self, sys: &System, u: &[C], recv: &[PointWeights]) -> bool {
        let mut w = u.to_vec();
        let norm0 = dot(&w, &w).re.sqrt();
        for _ in 0..2 {
            for v in &self.v {
                let c = dot(v, &w);
                w.iter_mut().zip(v).for_each(|(a, b)| *a -= c * b);
            }
        }
        let norm = dot(&w, &w).re.sqrt();
        if norm <= 1e-10 * norm0 || norm == 0.0 {
            return false;
        }
        w.iter_mut().for_each(|a| *a /= norm);
        let mats = [&sys.a0, &sys.k1, &sys.k2];
        let aw: Vec<Vec<C>> = mats
            .iter()
            .map(|vals| {
                let mut y = vec![C::new(0.0, 0.0); sys.n];
                matvec(sys, vals, &w, &mut y);
                y
            })
            .collect();
        let m = self.v.len();
        self.v.push(w);
        // new columns q' = 3 m + j: entries (3 k + i, 3 m + j) = v_kᴴ A_iᴴ (A_j w)
        let mut cols = vec![vec![C::new(0.0, 0.0); 3 * (m + 1)]; 3];
        let mut t = vec![C::new(0.0, 0.0); sys.n];
        for (j, awj) in aw.iter().enumerate() {
            for (i, vals) in mats.iter().enumerate() {
                matvec_conj(sys, vals, awj, &mut t);
                for (k, vk) in self.v.iter().enumerate() {
                    cols[j][3 * k + i] = dot(vk, &t);
                }
            }
        }
        for row in self.gram.iter_mut() {
            row.extend([C::new(0.0, 0.0); 3]);
        }
        for _ in 0..3 {
            self.gram.push(vec![C::new(0.0, 0.0); 3 * (m + 1)]);
        }
        for (j, col) in cols.iter().enumerate() {
            for (q, g) in col.iter().enumerate() {
                self.gram[q][3 * m + j] = *g;
                self.gram[3 * m + j][q] = g.conj();
            }
        }
        let vm = &self.v[m];
        for h in &self.hf {
            self.gf.push(dot(vm, h));
        }
        self.at_receivers.push(
            recv.iter()
                .map(|pw| {
                    let mut out = [C::new(0.0, 0.0); 3];
                    for (c, o) in out.iter_mut().enumerate() {
                        for &(r, x) in &pw.entries[c] {
                            *o += vm[r as usize] * x;
                        }
                    }
                    out
                })
                .collect(),
        );
        true
    }

    /// ‖F − A(ξ) V y‖ / ‖F‖, computed explicitly.
    fn explicit_residual(&self, sys: &System, xi: f64) -> f64 {
        let (y, _) = self.solve(xi);
        let mut u = vec![C::new(0.0, 0.0); sys.n];
        for (yk, vk) in y.iter().zip(&self.v) {
            u.iter_mut().zip(vk).for_each(|(a, b)| *a += yk * b);
        }
        let mut r = self.f.clone();
        let mut t = vec![C::new(0.0, 0.0); sys.n];
        for (ci, vals) in [1.0, xi, xi * xi].iter().zip([&sys.a0, &sys.k1, &sys.k2]) {
            matvec(sys, vals, &u, &mut t);
            r.iter_mut().zip(&t).for_each(|(a, b)| *a -= b * ci);
        }
        (dot(&r, &r).re / self.ff).sqrt()
    }

    /// The reduced solution at ξ and its relative residual.
    fn solve(&self, xi: f64) -> (Vec<C>, f64) {
        let m = self.v.len();
        let c = [1.0, xi, xi * xi];
        let mut a = nalgebra::DMatrix::<C>::zeros(m, m);
        let mut b = nalgebra::DVector::<C>::zeros(m);
        for k in 0..m {
            for i in 0..3 {
                b[k] += self.gf[3 * k + i] * c[i];
            }
            for l in 0..m {
                let mut s = C::new(0.0, 0.0);
                for i in 0..3 {
                    for j in 0..3 {
                        s += self.gram[3 * k + i][3 * l + j] * (c[i] * c[j]);
                    }
                }
                a[(k, l)] = s;
            }
        }
        let y = a
            .lu()
            .solve(&b)
            .unwrap_or_else(|| nalgebra::DVector::zeros(m));
        let yb: C = y.iter().zip(b.iter()).map(|(p, q)| p.conj() * q).sum();
        let r2 = (self.ff - yb.re).max(0.0);
        (y.iter().copied().collect(), (r2 / self.ff).sqrt())
    }

    fn receivers(&self, y: &[C]) -> Vec<[C; 3]> {
        let nr = self.at_receivers.first().map_or(0, |v| v.len());
        let mut out = vec![[C::new(0.0, 0.0); 3]; nr];
        for (k, yk) in y.iter().enumerate() {
            for (o, r) in out.iter_mut().zip(&self.at_receivers[k]) {
                for c in 0..3 {
                    o[c] += r[c] * yk;
                }
            }
        }
        out
    }
}

/// The reduced model over ξ being built: its snapshots (one factorisation each) and the
/// force and receivers it was built for.
pub(crate) struct ReducedModel<'a> {
    pub(crate) red: Reduced,
    pub(crate) snapshots: Vec<f64>,
    f: Vec<C>,
    recv: &'a [PointWeights],
}

impl<'a> ReducedModel<'a> {
    pub(crate) fn new(sys: &System, f: Vec<C>, recv: &'a [PointWeights]) -> Self {
        ReducedModel {
            red: Reduced::new(sys, f.clone()),
            snapshots: vec![],
            f,
            recv,
        }
    }

    /// A snapshot is one factorisation: the solution and its first DERIVATIVES
    /// derivatives in ξ (A u' = −A' u, A u'' = −2 A' u' − A'' u, ..., with
    /// A' = K1 + 2ξK2, A'' = 2K2), which cost a solve each.
    pub(crate) fn snapshot(
        &mut self,
        sys: &mut System,
        xi: f64,
        frequency_hz: f64,
    ) -> Result<(), GroundSolveError> {
        let t0 = std::time::Instant::now();
        let fac = sys.factor(xi);
        let t_factor = t0.elapsed();
        let n = sys.n;
        let mut rhs = faer::Mat::<C>::zeros(n, 1);
        for (i, v) in self.f.iter().enumerate() {
            rhs[(i, 0)] = *v;
        }
        sys.solve_factored(&fac, &mut rhs);
        let mut us: Vec<Vec<C>> = vec![(0..n).map(|i| rhs[(i, 0)]).collect()];
        let d1: Vec<C> = sys
            .k1
            .iter()
            .zip(&sys.k2)
            .map(|(k1, k2)| k1 + 2.0 * xi * k2)
            .collect();
        let (mut t, mut t2) = (vec![C::new(0.0, 0.0); n], vec![C::new(0.0, 0.0); n]);
        for k in 1..=DERIVATIVES {
            // A u⁽ᵏ⁾ = −k A' u⁽ᵏ⁻¹⁾ − C(k, 2) A'' u⁽ᵏ⁻²⁾, A'' = 2 K2
            matvec(sys, &d1, &us[k - 1], &mut t);
            let c2 = (k * (k - 1) / 2) as f64;
            if k >= 2 {
                matvec(sys, &sys.k2, &us[k - 2], &mut t2);
            }
            for i in 0..n {
                let mut v = -(k as f64) * t[i];
                if k >= 2 {
                    v -= 2.0 * c2 * t2[i];
                }
                rhs[(i, 0)] = v;
            }
            sys.solve_factored(&fac, &mut rhs);
            us.push((0..n).map(|i| rhs[(i, 0)]).collect());
        }
        let t1 = std::time::Instant::now();
        for v in &us {
            self.red.add(sys, v, self.recv);
        }
        if std::env::var("TRACKDYN_GROUND_TIMING").is_ok() {
            eprintln!(
                "{frequency_hz} Hz snapshot {xi:.4}: factor {t_factor:?}, solves {:?}, basis {:?}",
                t1 - t0 - t_factor,
                t1.elapsed()
            );
        }
        self.snapshots.push(xi);
        Ok(())
    }

    /// Greedy over [0, ξ_max]: the candidate of the largest estimated residual gets the
    /// next snapshot, until the residual there, computed explicitly (the Gram estimate
    /// loses half the digits), is below the tolerance. Returns that residual.
    pub(crate) fn refine(
        &mut self,
        sys: &mut System,
        xi_max: f64,
        opts: &XiOptions,
        frequency_hz: f64,
    ) -> Result<f64, GroundSolveError> {
        let nc = opts.candidates.max(8);
        loop {
            let (mut worst, mut at) = (-1.0f64, 0.0);
            for i in 0..=nc {
                let xi = xi_max * i as f64 / nc as f64;
                let (_, r) = self.red.solve(xi);
                if r > worst {
                    worst = r;
                    at = xi;
                }
            }
            let max_residual = self.red.explicit_residual(sys, at);
            if max_residual < opts.residual_tolerance || self.snapshots.len() >= opts.max_snapshots
            {
                return Ok(max_residual);
            }
            let before = self.red.v.len();
            self.snapshot(sys, at, frequency_hz)?;
            if self.red.v.len() == before {
                return Ok(max_residual);
            }
        }
    }

    /// The receivers' response at ξ.
    pub(crate) fn at(&self, xi: f64) -> Vec<[C; 3]> {
        self.red.receivers(&self.red.solve(xi).0)
    }
}

/// Solve one frequency: the response at the receivers to a unit vertical point force.
/// `xi_max` bounds the wavenumbers; `max_memory_bytes` refuses a factorisation
/// expected to need more.
pub fn frequency_response(
    mesh: &GroundMesh,
    frequency_hz: f64,
    source: &SectionSource,
    receivers: &[SectionReceiver],
    xi_max: f64,
    opts: &XiOptions,
    max_memory_bytes: f64,
) -> Result<FrequencyResponse, GroundSolveError> {
    let omega = 2.0 * std::f64::consts::PI * frequency_hz;
    let sys = System::assemble(mesh, omega)?;
    let need = sys.memory_estimate_bytes();
    if need > max_memory_bytes {
        return Err(GroundSolveError::Memory {
            frequency_hz,
            need_gib: need / 2f64.powi(30),
            limit_gib: max_memory_bytes / 2f64.powi(30),
        });
    }
    respond(
        sys,
        mesh,
        frequency_hz,
        source,
        receivers,
        xi_max,
        opts,
        &[],
    )
}

/// Solve one frequency on its assembled system (`System::assemble`): the reduced
/// model over ξ, then the inverse transform at the receivers.
#[allow(clippy::too_many_arguments)]
pub fn respond(
    sys: System,
    mesh: &GroundMesh,
    frequency_hz: f64,
    source: &SectionSource,
    receivers: &[SectionReceiver],
    xi_max: f64,
    opts: &XiOptions,
    field_along_m: &[f64],
) -> Result<FrequencyResponse, GroundSolveError> {
    respond_to(
        sys,
        mesh,
        frequency_hz,
        std::slice::from_ref(source),
        receivers,
        xi_max,
        opts,
        field_along_m,
    )
}

/// `respond` for several point forces at once (their loads summed): a strip load as
/// points across it.
#[allow(clippy::too_many_arguments)]
pub fn respond_to(
    mut sys: System,
    mesh: &GroundMesh,
    frequency_hz: f64,
    sources: &[SectionSource],
    receivers: &[SectionReceiver],
    xi_max: f64,
    opts: &XiOptions,
    field_along_m: &[f64],
) -> Result<FrequencyResponse, GroundSolveError> {
    let need = sys.memory_estimate_bytes();
    let mut f = vec![C::new(0.0, 0.0); sys.n];
    for source in sources {
        let src = sys.point_weights(mesh, source.point, "the source")?;
        let share = if source.point[0] == 0.0 { 0.5 } else { 1.0 };
        for &(r, w) in &src.entries[1] {
            f[r as usize] += C::from(w * share * source.force_n);
        }
    }
    let recv: Vec<PointWeights> = receivers
        .iter()
        .enumerate()
        .map(|(i, r)| sys.point_weights(mesh, r.point, &format!("receiver {}", i + 1)))
        .collect::<Result<_, _>>()?;
    let mut rm = ReducedModel::new(&sys, f, &recv);
    for xi in [0.0, 0.5 * xi_max, xi_max] {
        rm.snapshot(&mut sys, xi, frequency_hz)?;
    }
    let max_residual = rm.refine(&mut sys, xi_max, opts, frequency_hz)?;
    let ReducedModel { red, snapshots, .. } = rm;
    let eval = |xi: f64| red.receivers(&red.solve(xi).0);
    let (pts, estimated_error, converged) = quadrature(&eval, receivers, xi_max, opts);
    let u = receivers
        .iter()
        .enumerate()
        .map(|(r, rc)| {
            rc.along_m
                .iter()
                .map(|&x| inverse_transform(&pts, r, x))
                .collect()
        })
        .collect();
    Ok(FrequencyResponse {
        frequency_hz,
        u,
        evaluations: pts.len(),
        xi_max_rad_m: xi_max,
        estimated_error,
        converged,
        snapshots,
        max_residual,
        dofs: sys.n,
        elements: mesh.elements.len(),
        memory_estimate_bytes: need,
        field: field_along_m
            .iter()
            .map(|&x| field_at(&red, &sys, &pts, x, mesh.nodes.len()))
            .collect(),
        samples: pts,
    })
}

/// The displacement (across, vertical, along) at every node of the mesh, distance `x`
/// along the track from the source: the reduced solutions at the quadrature's samples,
/// weighted by Filon's rule and expanded in the basis (zero where fixed).
fn field_at(red: &Reduced, sys: &System, pts: &Samples, x: f64, nodes: usize) -> Vec<[C; 3]> {
    let m = red.v.len();
    let (mut yc, mut ys) = (vec![C::new(0.0, 0.0); m], vec![C::new(0.0, 0.0); m]);
    let ys_at: Vec<Vec<C>> = pts.iter().map(|p| red.solve(p.0).0).collect();
    for k in 0..pts.len().saturating_sub(1) {
        let ((ca, cb), (sa, sb)) = filon(pts[k].0, pts[k + 1].0, x);
        for j in 0..m {
            yc[j] += ys_at[k][j] * ca + ys_at[k + 1][j] * cb;
            ys[j] += ys_at[k][j] * sa + ys_at[k + 1][j] * sb;
        }
    }
    let mut out = vec![[C::new(0.0, 0.0); 3]; nodes];
    for (node, o) in out.iter_mut().enumerate() {
        for (c, v) in o.iter_mut().enumerate() {
            let e = sys.eq[node][c];
            if e == u32::MAX {
                continue;
            }
            let w = if c == 2 { &ys } else { &yc };
            let mut acc = C::new(0.0, 0.0);
            for (j, vj) in red.v.iter().enumerate() {
                acc += vj[e as usize] * w[j];
            }
            *v = acc / std::f64::consts::PI;
        }
    }
    out
}

/// Adaptive quadrature of the inverse transform: intervals [a, b] with their midpoint;
/// an interval's error is how much its two halves' integral differs from its own, at
/// every receiver and distance, relative to the receiver's largest response. Intervals
/// over their share of the tolerance are split until the sum over intervals is below
/// it. Returns the samples, the estimated error and whether it converged.
pub fn quadrature(
    eval: &dyn Fn(f64) -> Vec<[C; 3]>,
    receivers: &[SectionReceiver],
    xi_max: f64,
    opts: &XiOptions,
) -> (Samples, f64, bool) {
    let mut pts: Vec<(f64, Vec<[C; 3]>)> = vec![];
    let n0 = opts.initial_intervals.max(2);
    for i in 0..=2 * n0 {
        let xi = xi_max * i as f64 / (2 * n0) as f64;
        pts.push((xi, eval(xi)));
    }
    let scale = |p: &[(f64, Vec<[C; 3]>)]| -> Vec<f64> {
        receivers
            .iter()
            .enumerate()
            .map(|(r, rc)| {
                rc.along_m
                    .iter()
                    .map(|&x| {
                        inverse_transform(p, r, x)
                            .iter()
                            .map(|v| v.norm())
                            .fold(0.0, f64::max)
                    })
                    .fold(0.0, f64::max)
                    .max(1e-300)
            })
            .collect()
    };
    loop {
        let s = scale(&pts);
        // interval i spans pts[2i]..pts[2i+2] with midpoint pts[2i+1]: always so,
        // since every split inserts two points
        let nint = (pts.len() - 1) / 2;
        let mut errs = vec![0.0f64; nint];
        let mut worst = vec![0.0f64; receivers.len()];
        for (i, err) in errs.iter_mut().enumerate() {
            let seg = &pts[2 * i..=2 * i + 2];
            let coarse = [seg[0].clone(), seg[2].clone()];
            for (r, rc) in receivers.iter().enumerate() {
                let mut e = 0.0f64;
                for &x in &rc.along_m {
                    let a = inverse_transform(seg, r, x);
                    let b = inverse_transform(&coarse, r, x);
                    for c in 0..3 {
                        e = e.max((a[c] - b[c]).norm());
                    }
                }
                let rel = e / s[r];
                worst[r] += rel;
                *err = err.max(rel);
            }
        }
        let estimated = worst.iter().copied().fold(0.0, f64::max);
        if estimated < opts.tolerance {
            return (pts, estimated, true);
        }
        let budget = opts.tolerance / nint as f64;
        let split: Vec<usize> = (0..nint).filter(|&i| errs[i] > budget).collect();
        if split.is_empty() || pts.len() + 2 * split.len() > opts.max_evaluations {
            return (pts, estimated, false);
        }
        // insert the quarter points of each split interval, from the back
        for &i in split.iter().rev() {
            let (a, m, b) = (pts[2 * i].0, pts[2 * i + 1].0, pts[2 * i + 2].0);
            let (q1, q3) = (0.5 * (a + m), 0.5 * (m + b));
            let (u1, u3) = (eval(q1), eval(q3));
            pts.insert(2 * i + 2, (q3, u3));
            pts.insert(2 * i + 1, (q1, u1));
        }
    }
}

/// The response at section points to the unit source at one wavenumber ξ (a
/// cross-section problem; at ξ = 0 the plane-strain line load): (across, vertical, W
/// along) per point, m/(N/m).
pub fn wavenumber_response(
    mesh: &GroundMesh,
    frequency_hz: f64,
    xi: f64,
    sources: &[SectionSource],
    points: &[[f64; 2]],
) -> Result<Vec<Vec<[C; 3]>>, GroundSolveError> {
    let omega = 2.0 * std::f64::consts::PI * frequency_hz;
    let t0 = std::time::Instant::now();
    let mut sys = System::assemble(mesh, omega)?;
    if std::env::var("TRACKDYN_GROUND_TIMING").is_ok() {
        eprintln!(
            "assemble+symbolic {:?} n {} nnz {} fill {}",
            t0.elapsed(),
            sys.n,
            sys.a0.len(),
            sys.fill_estimate
        );
    }
    let mut rhs = faer::Mat::<C>::zeros(sys.n, sources.len());
    for (j, s) in sources.iter().enumerate() {
        let w = sys.point_weights(mesh, s.point, "the source")?;
        let share = if s.point[0] == 0.0 { 0.5 } else { 1.0 };
        for &(r, v) in &w.entries[1] {
            rhs[(r as usize, j)] += C::from(v * share * s.force_n);
        }
    }
    let pw: Vec<PointWeights> = points
        .iter()
        .map(|&p| sys.point_weights(mesh, p, "a receiver"))
        .collect::<Result<_, _>>()?;
    let t0 = std::time::Instant::now();
    sys.solve(xi, &mut rhs)?;
    if std::env::var("TRACKDYN_GROUND_TIMING").is_ok() {
        eprintln!("solve {:?}", t0.elapsed());
    }
    Ok((0..sources.len())
        .map(|j| {
            pw.iter()
                .map(|w| {
                    let mut u = [C::new(0.0, 0.0); 3];
                    for (c, v) in u.iter_mut().enumerate() {
                        for &(r, x) in &w.entries[c] {
                            *v += rhs[(r as usize, j)] * x;
                        }
                    }
                    u
                })
                .collect()
        })
        .collect())
}
