//! Banded Cholesky factorisation for the time loop.
//!
//! The track's DOFs are numbered node by node, so its effective matrix is banded with a
//! small half-bandwidth (9 for the three-beam track). The matrix is factored once as a
//! dense band, A = L L^T, and stored in the unit form A = L1 D L1^T (L1 = L diag(L)^-1,
//! D = diag(L)^2). A triangular sweep is bound by the chain from one solved unknown to
//! the next (docs/performance.md). For the three-beam track the sweeps go a node at a
//! time (`node_blocks`): the band of a row reaches back only into the node before it, so
//! L1 is block bidiagonal in 6x6 blocks, and with each diagonal block's inverse
//! applied beforehand the chain from one node's six unknowns to the next is one 6x6
//! product (a multiply and three adds deep), against nine multiply-subtract pairs in a
//! row before. Two factors' sweeps, which do not depend on each other, can run side by
//! side in one AVX register where the machine has AVX (`Dual`, for the two parts of the
//! split solve on one thread): the results of both, bit for bit those of each alone.
//! The factor is checked against faer's sparse Cholesky in the tests.

#[cfg(target_arch = "x86_64")]
use super::lanes::quad::F4;
use super::lanes::{Lanes, F2};
use super::sparse_cholesky::FactorError;
use crate::track::pattern::SymPattern;

/// The order in which `BandCholesky::new_block` numbers the rows of its block.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RowOrder {
    Natural,
    Reversed,
}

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
    /// For the three-beam track (half-bandwidth 9, rows in nodes of six): the factor
    /// in node blocks for the node-by-node sweeps (`node_blocks`); empty otherwise.
    nodes: NodeBlocks,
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
        Self::new_block(p, 0..p.n, RowOrder::Natural, ak, am, ac, what)
    }

    /// Factor the diagonal block of `ak K + am M + ac C` on the rows and columns `rows`,
    /// numbered from 0 in the factor in the `order` given: with `RowOrder::Reversed`, row
    /// i of the factor is row `rows.end - 1 - i` of the matrix.
    pub fn new_block(
        p: &SymPattern,
        rows: std::ops::Range<usize>,
        order: RowOrder,
        ak: f64,
        am: f64,
        ac: f64,
        what: &'static str,
    ) -> Result<Self, FactorError> {
        let n = rows.len();
        let b = Self::bandwidth(p);
        let w = b + 1;
        let reversed = order == RowOrder::Reversed;
        let local = |g: usize| {
            if reversed {
                rows.end - 1 - g
            } else {
                g - rows.start
            }
        };
        let mut l = vec![0.0; n * w];
        for i in 0..n {
            let gi = if reversed {
                rows.end - 1 - i
            } else {
                rows.start + i
            };
            for q in p.row_ptr[gi]..p.row_ptr[gi + 1] {
                let gj = p.col[q] as usize;
                if rows.contains(&gj) && local(gj) <= i {
                    let j = local(gj);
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
        let nodes = if b == 9 {
            node_blocks(n, b, &l, &inv_d).unwrap_or_default()
        } else {
            NodeBlocks::default()
        };
        BandCholesky {
            n,
            b,
            l,
            u,
            inv_d,
            nodes,
        }
    }

    pub fn n(&self) -> usize {
        self.n
    }

    /// D_i (the pivots of the unit form).
    pub fn pivot(&self, i: usize) -> f64 {
        1.0 / self.inv_d[i]
    }

    /// z = D^-1 L1^-1 r in place, rows from `start` on (the rows before it must be zero
    /// in r and stay so). General and slow: for set-up.
    pub fn forward_scaled_from(&self, r: &mut [f64], start: usize) {
        let (n, b) = (self.n, self.b);
        let w = b + 1;
        for i in start..n {
            let j0 = i.saturating_sub(b).max(start);
            let row = &self.l[i * w + (j0 + b - i)..i * w + b];
            let s: f64 = row.iter().zip(&r[j0..i]).map(|(a, z)| a * z).sum();
            r[i] -= s;
        }
        for i in start..n {
            r[i] *= self.inv_d[i];
        }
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

    /// Column `k` of A^-1, for a band matrix whose inverse decays away from the diagonal
    /// (the effective matrix of a time step, mass-dominated): `col` must be zero on
    /// entry. The forward sweep starts at row k (the rows before it stay exactly zero)
    /// and stops once `b` consecutive entries are below `tol` times its largest; the
    /// backward sweep stops the same way left of k. What is left out is of order `tol`
    /// of the column's peak (tested against the full solve). Returns the rows written,
    /// `lo..hi`.
    pub fn solve_unit_column(&self, k: usize, col: &mut [f64], tol: f64) -> (usize, usize) {
        let (n, b) = (self.n, self.b);
        let w = b + 1;
        let (l, u, inv_d) = (&self.l, &self.u, &self.inv_d);
        let col = &mut col[..n];
        debug_assert!(col.iter().all(|x| *x == 0.0));
        // Forward: z = L1^-1 e_k, z_k = 1.
        col[k] = 1.0;
        let mut peak = 1.0f64;
        let mut quiet = 0;
        let mut hi = k + 1;
        while hi < n && quiet < b {
            let i = hi;
            let j0 = i.saturating_sub(b).max(k);
            let row = &l[i * w + (j0 + b - i)..i * w + b];
            let s: f64 = row.iter().zip(&col[j0..i]).map(|(a, z)| a * z).sum();
            let z = -s;
            col[i] = z;
            peak = peak.max(z.abs());
            quiet = if z.abs() < tol * peak { quiet + 1 } else { 0 };
            hi += 1;
        }
        for (x, d) in col[k..hi].iter_mut().zip(&inv_d[k..hi]) {
            *x *= d;
        }
        // Backward: x = L1^-T w on rows hi-1 down to lo, entries from hi on taken as zero.
        let mut peak = 0.0f64;
        let mut quiet = 0;
        let mut lo = hi;
        while lo > 0 && (lo > k || quiet < b) {
            let i = lo - 1;
            let m = b.min(hi - 1 - i);
            let row = &u[i * b..i * b + m];
            let s: f64 = row
                .iter()
                .zip(&col[i + 1..i + 1 + m])
                .map(|(a, x)| a * x)
                .sum();
            let x = col[i] - s;
            col[i] = x;
            peak = peak.max(x.abs());
            quiet = if x.abs() < tol * peak { quiet + 1 } else { 0 };
            lo -= 1;
        }
        (lo, hi)
    }

    /// The row-by-row sweeps that the paired ones replace, kept for the benchmark that
    /// compares them (and the test that they agree bit for bit).
    #[doc(hidden)]
    pub fn solve_rowwise(&self, r: &mut [f64]) {
        if !self.fixed_width_applies::<9>() {
            return self.solve_in_place(r);
        }
        let n = self.n;
        let mut st = ForwardState::default();
        self.forward_rows::<9>(&mut r[..n], 0, n, &mut st);
        self.backward_fixed::<9>(&mut r[..n]);
    }

    /// Whether `forward_rows::<B>` and `backward_fixed::<B>` apply to this factor.
    #[inline]
    pub fn fixed_width_applies<const B: usize>(&self) -> bool {
        self.b == B && self.n > 2 * B
    }

    /// A solve of the right-hand side in `r`, done in stages: `forward_done` (after which
    /// the rows hold z = L1^-1 r, for the split solve's separator to read and correct),
    /// then `finish_with`, which hands each unknown to a sink as the backward sweep makes
    /// it final. `BLOCK` is the rows a node; the node-by-node sweeps need whole nodes.
    /// The result is the same, bit for bit, as `solve_in_place`. (Streaming the
    /// right-hand side into the forward sweep block by block costs more than it saves
    /// with the node-by-node sweeps: the right-hand side is formed first.)
    pub fn streamed<'r, const BLOCK: usize>(&'r self, r: &'r mut [f64]) -> Streamed<'r, BLOCK> {
        let n = self.n;
        Streamed {
            f: self,
            nodes: self.nodes() && BLOCK.is_multiple_of(NODE),
            fixed9: self.fixed_width_applies::<9>(),
            r: &mut r[..n],
            st: ForwardState::default(),
            swept: 0,
        }
    }

    /// The sweeps of `solve_general` for a half-bandwidth known at compile time.
    fn solve_fixed<const B: usize>(&self, r: &mut [f64]) {
        if !self.fixed_width_applies::<B>() {
            return self.solve_general(r);
        }
        let n = self.n;
        let mut st = ForwardState::default();
        if self.nodes() {
            self.forward_nodes(&mut r[..n], 0, n, &mut st);
            self.backward_nodes(&mut r[..n], &mut ());
        } else {
            self.forward_rows::<B>(&mut r[..n], 0, n, &mut st);
            self.backward_fixed::<B>(&mut r[..n]);
        }
    }

    /// Whether the node-by-node sweeps apply (`node_blocks`).
    #[inline]
    fn nodes(&self) -> bool {
        !self.nodes.is_empty()
    }

    /// The forward sweep node by node over rows `i0..i1` (both multiples of six), the
    /// nodes before `i0` already solved (`st` carried from them): for node k,
    /// z_k = P_k r_k - G_k z_k-1 (`node_forward`). Only the product with G_k waits on
    /// the node before; P_k r_k runs beside the chain. The lanes repeat the scalar
    /// operations in a fixed order, so the numbers do not depend on the machine.
    #[inline(always)]
    fn forward_nodes(&self, r: &mut [f64], i0: usize, i1: usize, st: &mut ForwardState) {
        debug_assert!(i0.is_multiple_of(NODE) && i1.is_multiple_of(NODE));
        if i0 >= i1 {
            return;
        }
        // The previous node's unknowns, each in both lanes.
        let mut prev = st.node.map(F2::splat);
        for (k, rows) in (i0 / NODE..).zip(r[i0..i1].chunks_exact_mut(NODE)) {
            let c = self.nodes.fwd(k);
            let (p, _) = rows.as_chunks_mut::<2>();
            let z = node_forward(
                c,
                [F2::load(&p[0]), F2::load(&p[1]), F2::load(&p[2])],
                &prev,
            );
            for (x, s) in z.into_iter().zip(p) {
                x.store(s);
            }
            prev = spread(z);
        }
        st.node = prev.map(|x| x.lo());
    }

    /// The backward sweep node by node, from the last node to the first: for node k,
    /// x_k = E_k z_k - H_k x_k+1 (`node_backward`); each pair of unknowns goes to
    /// `sink` as it is final, in decreasing row order.
    #[inline(always)]
    fn backward_nodes<S: SolvedRows>(&self, r: &mut [f64], sink: &mut S) {
        let mut next = [0.0; NODE];
        self.backward_node_range(r, 0, self.n / NODE, &mut next, sink);
    }

    /// The backward sweep over the nodes `k1 - 1` down to `k0`, `next` the unknowns of
    /// node `k1` (zero past the last), carried in and out.
    #[inline(always)]
    fn backward_node_range<S: SolvedRows>(
        &self,
        r: &mut [f64],
        k0: usize,
        k1: usize,
        next: &mut [f64; NODE],
        sink: &mut S,
    ) {
        if k0 >= k1 {
            return;
        }
        let mut nx = next.map(F2::splat);
        let rows = r[k0 * NODE..k1 * NODE].chunks_exact_mut(NODE);
        for (k, rows) in (k0..k1).zip(rows).rev() {
            let i = k * NODE;
            let c = self.nodes.bwd(k);
            let (p, _) = rows.as_chunks_mut::<2>();
            let x = node_backward(c, [F2::load(&p[0]), F2::load(&p[1]), F2::load(&p[2])], &nx);
            for (v, s) in x.into_iter().zip(&mut *p) {
                v.store(s);
            }
            sink.node(i, x);
            nx = spread(x);
        }
        *next = nx.map(|x| x.lo());
    }

    /// Forward sweep L1 z = r over rows `i0..i1`, the rows before `i0` already solved
    /// (with `st` carried from them). The first B rows, whose band is cut by the matrix
    /// edge, take the general form. Only the last term of a row depends on the row just
    /// solved; the two most recent unknowns are kept in registers (`st`), so the chain
    /// from row to row is one multiply and one subtract: reloading a value stored one or
    /// two rows earlier, as part of a wide load, would stall on store forwarding. The
    /// rest of the row product runs in two lanes (even and odd columns), which the
    /// compiler maps to packed SSE2 operations.
    #[inline(always)]
    fn forward_rows<const B: usize>(
        &self,
        r: &mut [f64],
        i0: usize,
        i1: usize,
        st: &mut ForwardState,
    ) {
        let w = B + 1;
        let l = &self.l;
        let (mut p2, mut p1) = (st.p2, st.p1);
        for i in i0..i1 {
            let z = if i < B {
                let row = &l[i * w + (B - i)..i * w + B];
                let s: f64 = row.iter().zip(&r[..i]).map(|(a, b)| a * b).sum();
                r[i] - s
            } else {
                let row: &[f64; B] = l[i * w..i * w + B].try_into().unwrap();
                let old = &r[i - B..i - 2];
                let [a0, a1] = lanes_dot(&row[..B - 2], old);
                ((r[i] - (a0 + a1)) - row[B - 2] * p2) - row[B - 1] * p1
            };
            r[i] = z;
            p2 = p1;
            p1 = z;
        }
        st.p2 = p2;
        st.p1 = p1;
    }

    /// Diagonal w = D^-1 z and backward sweep L1^T x = w, row-oriented on the stored
    /// transpose, the same way as the forward sweep. The diagonal is applied as each row
    /// is read, off the chain from row to row.
    #[inline(always)]
    fn backward_fixed<const B: usize>(&self, r: &mut [f64]) {
        let n = self.n;
        let inv_d = &self.inv_d[..n];
        let u = &self.u[..n * B];
        for i in (n - B..n).rev() {
            let m = n - 1 - i;
            let row = &u[i * B..i * B + m];
            let s: f64 = row.iter().zip(&r[i + 1..n]).map(|(a, b)| a * b).sum();
            r[i] = r[i] * inv_d[i] - s;
        }
        let (mut p2, mut p1) = (r[n - B + 1], r[n - B]);
        for i in (0..n - B).rev() {
            let row: &[f64; B] = u[i * B..i * B + B].try_into().unwrap();
            let old = &r[i + 3..i + 1 + B];
            let [a0, a1] = lanes_dot(&row[2..], old);
            let x = ((r[i] * inv_d[i] - (a0 + a1)) - row[1] * p2) - row[0] * p1;
            r[i] = x;
            p2 = p1;
            p1 = x;
        }
    }

    fn solve_general(&self, r: &mut [f64]) {
        self.forward_general(r);
        self.backward_general(r);
    }

    fn forward_general(&self, r: &mut [f64]) {
        let (n, b) = (self.n, self.b);
        let w = b + 1;
        let l = &self.l;
        for i in 0..n {
            let j0 = i.saturating_sub(b);
            let row = &l[i * w + (j0 + b - i)..i * w + b];
            let s: f64 = row.iter().zip(&r[j0..i]).map(|(a, b)| a * b).sum();
            r[i] -= s;
        }
    }

    fn backward_general(&self, r: &mut [f64]) {
        let (n, b) = (self.n, self.b);
        let w = b + 1;
        let l = &self.l;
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

/// A solve in progress; see `BandCholesky::streamed`.
pub struct Streamed<'r, const BLOCK: usize> {
    f: &'r BandCholesky,
    /// The node-by-node sweeps apply (and the blocks are whole nodes).
    nodes: bool,
    /// Otherwise the fixed-width row-by-row sweeps apply.
    fixed9: bool,
    r: &'r mut [f64],
    st: ForwardState,
    /// Rows before this one have been through the forward sweep.
    swept: usize,
}

impl<'r, const BLOCK: usize> Streamed<'r, BLOCK> {
    /// Forward sweep over the rows not yet swept, up to row `end`.
    #[inline(always)]
    fn sweep_to(&mut self, end: usize) {
        if self.nodes {
            self.f.forward_nodes(self.r, self.swept, end, &mut self.st);
        } else {
            self.f
                .forward_rows::<9>(self.r, self.swept, end, &mut self.st);
        }
        self.swept = end;
    }

    /// Complete the solve once every block has been pushed.
    pub fn finish(self) {
        self.finish_with(&mut ());
    }

    /// Finish the forward sweep over every row.
    pub fn forward_done(&mut self) {
        let n = self.r.len();
        if self.swept < n {
            if self.nodes || self.fixed9 {
                self.sweep_to(n);
            } else {
                self.f.forward_general(self.r);
                self.swept = n;
            }
        }
    }

    /// The rows: after `forward_done`, the forward result z = L1^-1 r.
    pub fn rows(&self) -> &[f64] {
        self.r
    }

    pub fn rows_mut(&mut self) -> &mut [f64] {
        self.r
    }

    /// Complete the solve, handing each unknown to `sink` as soon as it is final, from
    /// the last row to the first, while it is still in a register.
    #[inline(always)]
    pub(crate) fn finish_with<S: SolvedRows>(self, sink: &mut S) {
        self.finish_with_rows(sink);
    }

    /// `finish_with`, giving back the solved rows.
    #[inline(always)]
    pub(crate) fn finish_with_rows<S: SolvedRows>(mut self, sink: &mut S) -> &'r mut [f64] {
        self.forward_done();
        if self.nodes {
            self.f.backward_nodes(self.r, sink);
        } else if self.fixed9 {
            self.f.backward_fixed::<9>(self.r);
            for (i, x) in self.r.iter().enumerate().rev() {
                sink.row(i, *x);
            }
        } else {
            self.f.backward_general(self.r);
            for (i, x) in self.r.iter().enumerate().rev() {
                sink.row(i, *x);
            }
        }
        self.r
    }
}

/// Receives the unknowns of a backward sweep as they become final, in decreasing row
/// order: `pair(i, x)` for rows i (even) and i + 1, `row(i, x)` for a row alone.
pub(crate) trait SolvedRows {
    fn pair(&mut self, i: usize, x: F2);
    fn row(&mut self, i: usize, x: f64);
    /// A node's three pairs at once, rows i .. i + 6 (`backward_nodes`): as the pairs
    /// i + 4, i + 2, i. A sink that keeps a running value overrides it to update that
    /// once a node (through memory, the update would chain the nodes' pairs).
    #[inline(always)]
    fn node(&mut self, i: usize, x: [F2; 3]) {
        self.pair(i + 4, x[2]);
        self.pair(i + 2, x[1]);
        self.pair(i, x[0]);
    }
}

/// A sink for the sweeps of a `RowOrder::Reversed` factor over `m` rows (m
/// even): it hands `inner` each unknown under its row in the block's own order, pairs
/// with their two rows swapped.
pub(crate) struct ReversedRows<'s, S> {
    inner: &'s mut S,
    m: usize,
}

impl<'s, S: SolvedRows> ReversedRows<'s, S> {
    pub(crate) fn new(inner: &'s mut S, m: usize) -> Self {
        assert!(m.is_multiple_of(2), "a reversed block of {m} rows");
        ReversedRows { inner, m }
    }
}

impl<S: SolvedRows> SolvedRows for ReversedRows<'_, S> {
    #[inline(always)]
    fn pair(&mut self, i: usize, x: F2) {
        self.inner.pair(self.m - 2 - i, x.swap());
    }
    #[inline(always)]
    fn row(&mut self, i: usize, x: f64) {
        self.inner.row(self.m - 1 - i, x);
    }
    #[inline(always)]
    fn node(&mut self, i: usize, x: [F2; 3]) {
        // Rows i .. i + 6 are the inner rows m - 6 - i .. m - i, in reverse.
        self.inner
            .node(self.m - 6 - i, [x[2].swap(), x[1].swap(), x[0].swap()]);
    }
}

/// No sink: a plain solve.
impl SolvedRows for () {
    #[inline(always)]
    fn pair(&mut self, _: usize, _: F2) {}
    #[inline(always)]
    fn row(&mut self, _: usize, _: f64) {}
}

/// What a forward sweep carries from one range of rows to the next.
#[derive(Default)]
struct ForwardState {
    /// The two most recent unknowns (`forward_rows`).
    p2: f64,
    p1: f64,
    /// The last node's unknowns (`forward_nodes`).
    node: [f64; NODE],
}

/// Rows of a node block: the six DOFs of one track node (rail, slab, tunnel; w, theta).
const NODE: usize = 6;
/// Values of one node's forward block (`node_blocks`): P in 12 pairs, then G in 18.
const FWD_NODE: usize = 60;
/// Values of one node's backward block: E in 12 pairs, then H in 18.
const BWD_NODE: usize = 60;

type Block6 = [[f64; NODE]; NODE];

/// The factor regrouped by nodes for the node-by-node sweeps, if its rows come in
/// nodes of six and the band of every row reaches back only into the node before
/// (true of the three-beam track: the farthest coupling, slab to tunnel over an
/// element, is 9 rows). Then L1 is block bidiagonal, with unit lower diagonal blocks
/// L_kk and blocks L_k,k-1 below them, and with P_k = L_kk^-1:
///   forward  z_k = P_k r_k - G_k z_k-1,          G_k = P_k L_k,k-1,
///   backward x_k = E_k z_k - H_k x_k+1,          E_k = P_k^T D_k^-1,
///                                                H_k = (L_k+1,k P_k)^T.
/// Each block is stored by pairs of rows (rows 2p, 2p + 1 of one column side by side):
/// P's columns 0..2p+2 for p = 0, 1, 2 (the lower triangle, unit diagonal included),
/// then G's six columns for each p; E's columns 2p..6 (the upper triangle), then H's.
/// Returns `None` where the structure does not hold (an entry left of the previous
/// node is not exactly zero; Cholesky fills only within each row's envelope, so there
/// such entries are exact zeros).
fn node_blocks(n: usize, b: usize, l: &[f64], inv_d: &[f64]) -> Option<NodeBlocks> {
    if !n.is_multiple_of(NODE) || n < 2 * NODE {
        return None;
    }
    let w = b + 1;
    let l1 = |i: usize, j: usize| -> f64 {
        if j > i || i - j > b {
            0.0
        } else if i == j {
            1.0
        } else {
            l[i * w + (j + b - i)]
        }
    };
    for i in 0..n {
        let first = (i / NODE).saturating_sub(1) * NODE;
        if (i.saturating_sub(b)..first).any(|j| l1(i, j) != 0.0) {
            return None;
        }
    }
    let block = |r0: usize, c0: usize| -> Block6 {
        std::array::from_fn(|a| std::array::from_fn(|c| l1(r0 + a, c0 + c)))
    };
    let product = |x: &Block6, y: &Block6| -> Block6 {
        std::array::from_fn(|a| std::array::from_fn(|c| (0..NODE).map(|k| x[a][k] * y[k][c]).sum()))
    };
    let zero = [[0.0; NODE]; NODE];
    let pairs = |out: &mut Vec<f64>, m: &Block6, cols: &dyn Fn(usize) -> std::ops::Range<usize>| {
        for p in 0..NODE / 2 {
            for c in cols(p) {
                out.extend_from_slice(&[m[2 * p][c], m[2 * p + 1][c]]);
            }
        }
    };
    let nn = n / NODE;
    let mut fwd = Vec::with_capacity(nn * FWD_NODE);
    let mut bwd = Vec::with_capacity(nn * BWD_NODE);
    for k in 0..nn {
        let o = k * NODE;
        let p = unit_lower_inverse(&block(o, o));
        let g = if k > 0 {
            product(&p, &block(o, o - NODE))
        } else {
            zero
        };
        let h = if k + 1 < nn {
            let t = product(&block(o + NODE, o), &p);
            std::array::from_fn(|a| std::array::from_fn(|c| t[c][a]))
        } else {
            zero
        };
        let e: Block6 = std::array::from_fn(|a| std::array::from_fn(|c| p[c][a] * inv_d[o + c]));
        pairs(&mut fwd, &p, &|p| 0..2 * p + 2);
        pairs(&mut fwd, &g, &|_| 0..NODE);
        pairs(&mut bwd, &e, &|p| 2 * p..NODE);
        pairs(&mut bwd, &h, &|_| 0..NODE);
    }
    debug_assert_eq!(fwd.len(), nn * FWD_NODE);
    debug_assert_eq!(bwd.len(), nn * BWD_NODE);
    Some(NodeBlocks::distinct(&fwd, &bwd))
}

/// The node blocks of a factor, each distinct pair of forward and backward blocks
/// stored once: along a uniform stretch of track the factor repeats with the fastener
/// pattern, in floating point exactly, so that of the reference track's 1 281 nodes
/// only about 420 have blocks of their own (the absorbing buffers, where the damping
/// is graded, and the first nodes of each factor). The sweeps then read a third of the
/// data, which fits the second-level cache (docs/performance.md). The blocks are those
/// of every node, bit for bit, so the numbers are the same as with one block a node.
#[derive(Default)]
struct NodeBlocks {
    /// The distinct forward blocks, `FWD_NODE` values each.
    fwd: Vec<f64>,
    /// The distinct backward blocks, `BWD_NODE` values each.
    bwd: Vec<f64>,
    /// For each node, the number of its blocks.
    of_node: Vec<u32>,
}

impl NodeBlocks {
    /// The blocks of every node (`fwd` and `bwd`, one block a node), each distinct
    /// pair kept once.
    fn distinct(fwd: &[f64], bwd: &[f64]) -> Self {
        let nn = fwd.len() / FWD_NODE;
        let mut seen = std::collections::HashMap::new();
        let mut out = NodeBlocks::default();
        for k in 0..nn {
            let (f, b) = (
                &fwd[k * FWD_NODE..(k + 1) * FWD_NODE],
                &bwd[k * BWD_NODE..(k + 1) * BWD_NODE],
            );
            let key: Vec<u64> = f.iter().chain(b).map(|x| x.to_bits()).collect();
            let next = seen.len() as u32;
            let q = *seen.entry(key).or_insert(next);
            if q == next {
                out.fwd.extend_from_slice(f);
                out.bwd.extend_from_slice(b);
            }
            out.of_node.push(q);
        }
        out
    }

    fn is_empty(&self) -> bool {
        self.of_node.is_empty()
    }

    /// Node `k`'s forward block.
    #[inline(always)]
    fn fwd(&self, k: usize) -> &[f64; FWD_NODE] {
        let q = self.of_node[k] as usize;
        self.fwd[q * FWD_NODE..(q + 1) * FWD_NODE]
            .try_into()
            .unwrap()
    }

    /// Node `k`'s backward block.
    #[inline(always)]
    fn bwd(&self, k: usize) -> &[f64; BWD_NODE] {
        let q = self.of_node[k] as usize;
        self.bwd[q * BWD_NODE..(q + 1) * BWD_NODE]
            .try_into()
            .unwrap()
    }
}

/// The inverse of a unit lower triangular 6x6 block.
fn unit_lower_inverse(l: &Block6) -> Block6 {
    let mut x = [[0.0; NODE]; NODE];
    for c in 0..NODE {
        x[c][c] = 1.0;
        for a in c + 1..NODE {
            x[a][c] = -(c..a).map(|k| l[a][k] * x[k][c]).sum::<f64>();
        }
    }
    x
}

/// A node's three pairs of unknowns as six values, each in both lanes of a pair.
#[inline(always)]
fn spread<L: Lanes>(v: [L; 3]) -> [L; NODE] {
    [
        v[0].dup_lo(),
        v[0].dup_hi(),
        v[1].dup_lo(),
        v[1].dup_hi(),
        v[2].dup_lo(),
        v[2].dup_hi(),
    ]
}

/// Group `m` of a node block times `d`.
#[inline(always)]
fn term<L: Lanes>(c: &[f64], m: usize, d: L) -> L {
    L::group(c, m).mul(d)
}

/// y - (the pair of rows of a 6x6 block whose six groups start at `o`) d, summed so
/// that the terms waiting on d are three additions deep:
/// (y - (t0 + t1)) - ((t2 + t3) + (t4 + t5)).
#[inline(always)]
fn minus_block<L: Lanes>(y: L, c: &[f64], o: usize, d: &[L; NODE]) -> L {
    let (t0, t1) = (term(c, o, d[0]), term(c, o + 1, d[1]));
    let (t2, t3) = (term(c, o + 2, d[2]), term(c, o + 3, d[3]));
    let (t4, t5) = (term(c, o + 4, d[4]), term(c, o + 5, d[5]));
    y.sub(t0.add(t1)).sub(t2.add(t3).add(t4.add(t5)))
}

/// One node of the forward sweep: z = P r - G prev (`node_blocks`), `r` and the
/// result as the node's three pairs of rows, `prev` the previous node's unknowns
/// spread (`spread`). `c` is the node's forward block (or two interleaved, `Dual`).
#[inline(always)]
fn node_forward<L: Lanes>(c: &[f64], r: [L; 3], prev: &[L; NODE]) -> [L; 3] {
    let s = spread(r);
    let y0 = term(c, 0, s[0]).add(term(c, 1, s[1]));
    let y1 = term(c, 2, s[0])
        .add(term(c, 3, s[1]))
        .add(term(c, 4, s[2]))
        .add(term(c, 5, s[3]));
    let y2 = term(c, 6, s[0])
        .add(term(c, 7, s[1]))
        .add(term(c, 8, s[2]))
        .add(term(c, 9, s[3]))
        .add(term(c, 10, s[4]))
        .add(term(c, 11, s[5]));
    [
        minus_block(y0, c, 12, prev),
        minus_block(y1, c, 18, prev),
        minus_block(y2, c, 24, prev),
    ]
}

/// One node of the backward sweep: x = E z - H next (`node_blocks`), as
/// `node_forward`.
#[inline(always)]
fn node_backward<L: Lanes>(c: &[f64], z: [L; 3], next: &[L; NODE]) -> [L; 3] {
    let s = spread(z);
    let w0 = term(c, 0, s[0])
        .add(term(c, 1, s[1]))
        .add(term(c, 2, s[2]))
        .add(term(c, 3, s[3]))
        .add(term(c, 4, s[4]))
        .add(term(c, 5, s[5]));
    let w1 = term(c, 6, s[2])
        .add(term(c, 7, s[3]))
        .add(term(c, 8, s[4]))
        .add(term(c, 9, s[5]));
    let w2 = term(c, 10, s[4]).add(term(c, 11, s[5]));
    [
        minus_block(w0, c, 12, next),
        minus_block(w1, c, 18, next),
        minus_block(w2, c, 24, next),
    ]
}

/// Two-lane dot product: lane 0 sums the even terms, lane 1 the odd ones, each in
/// order. Written on `[f64; 2]` so the compiler emits packed operations; the result is
/// the same on every machine because the order of every addition is fixed.
#[inline(always)]
fn lanes_dot(a: &[f64], b: &[f64]) -> [f64; 2] {
    let m = a.len().min(b.len());
    let mut acc = [0.0f64; 2];
    let mut k = 0;
    while k + 1 < m {
        acc[0] += a[k] * b[k];
        acc[1] += a[k + 1] * b[k + 1];
        k += 2;
    }
    if k < m {
        acc[0] += a[k] * b[k];
    }
    acc
}

/// Two factors of the three-beam track swept side by side, on x86-64 with AVX: each
/// step of the loop does a node of both in one 256-bit register per pair of rows, the
/// first factor's pair in the low half and the second's in the high half. A sweep is
/// bound by the chain from one node to the next (`forward_nodes`), and the two chains
/// are independent, so both sweeps take little more than the time of one
/// (docs/performance.md). The node blocks the two factors have in common are stored
/// here once more, interleaved, so that each coefficient pair of both is one 256-bit
/// load. Lane by lane the operations are those of `forward_nodes` and
/// `backward_nodes`, so the results equal theirs bit for bit; where the factors differ
/// in length, the longer one's extra nodes go through those functions.
pub(crate) struct Dual {
    /// Nodes both factors have.
    nn: usize,
    /// The distinct pairs of both factors' forward blocks (`NodeBlocks`), two values of
    /// the first factor then two of the second: `lp[j*2*FWD_NODE + 4q ..]` = a[2q],
    /// a[2q+1], b[2q], b[2q+1].
    lp: Vec<f64>,
    /// The same for the backward blocks.
    up: Vec<f64>,
    /// For each node, the number of its pair of blocks.
    of_node: Vec<u32>,
    na: usize,
    nb: usize,
}

impl Dual {
    /// The paired sweeps of `a` and `b`, if this machine has AVX and both factors
    /// have the node-by-node sweeps (`node_blocks`).
    pub(crate) fn new(a: &BandCholesky, b: &BandCholesky) -> Option<Self> {
        if !(avx_available() && a.nodes() && b.nodes()) {
            return None;
        }
        let nn = a.n.min(b.n) / NODE;
        let weave = |v: &mut Vec<f64>, fa: &[f64], fb: &[f64]| {
            for q in (0..fa.len()).step_by(2) {
                v.extend_from_slice(&[fa[q], fa[q + 1], fb[q], fb[q + 1]]);
            }
        };
        let (mut lp, mut up, mut of_node) = (Vec::new(), Vec::new(), Vec::with_capacity(nn));
        let mut seen = std::collections::HashMap::new();
        for k in 0..nn {
            let key = (a.nodes.of_node[k], b.nodes.of_node[k]);
            let next = seen.len() as u32;
            let q = *seen.entry(key).or_insert(next);
            if q == next {
                weave(&mut lp, a.nodes.fwd(k), b.nodes.fwd(k));
                weave(&mut up, a.nodes.bwd(k), b.nodes.bwd(k));
            }
            of_node.push(q);
        }
        Some(Dual {
            nn,
            lp,
            up,
            of_node,
            na: a.n,
            nb: b.n,
        })
    }

    /// The forward sweeps L1 z = r of both factors (the ones given to `new`) over all
    /// their rows.
    pub(crate) fn forward(
        &self,
        a: &BandCholesky,
        ra: &mut [f64],
        b: &BandCholesky,
        rb: &mut [f64],
    ) {
        assert!(
            a.n == self.na && b.n == self.nb,
            "paired sweeps of other factors"
        );
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Dual::new` checked that the machine has AVX.
        unsafe {
            self.forward_avx(a, &mut ra[..a.n], b, &mut rb[..b.n])
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = (ra, rb);
            unreachable!("no paired sweeps without AVX")
        }
    }

    /// The backward sweeps of both factors, handing each pair of unknowns to `sinks`
    /// as it is final (as `Streamed::finish_with` does): `Both` for two separate sinks.
    pub(crate) fn backward<D: DualSink>(
        &self,
        a: &BandCholesky,
        [ra, rb]: [&mut [f64]; 2],
        b: &BandCholesky,
        sinks: &mut D,
    ) {
        assert!(
            a.n == self.na && b.n == self.nb,
            "paired sweeps of other factors"
        );
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Dual::new` checked that the machine has AVX.
        unsafe {
            self.backward_avx(a, &mut ra[..a.n], b, &mut rb[..b.n], sinks)
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = (ra, rb, sinks);
            unreachable!("no paired sweeps without AVX")
        }
    }

    /// `forward`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn forward_avx(&self, a: &BandCholesky, ra: &mut [f64], b: &BandCholesky, rb: &mut [f64]) {
        let nn = self.nn;
        let mut prev = [F4::zero(); NODE];
        let rows = ra[..nn * NODE]
            .chunks_exact_mut(NODE)
            .zip(rb[..nn * NODE].chunks_exact_mut(NODE));
        for (&q, (xa, xb)) in self.of_node.iter().zip(rows) {
            let z = dual_node::<true>(node_block(&self.lp, q), xa, xb, &prev);
            prev = spread(z);
        }
        let mut sa = ForwardState {
            node: prev.map(|x| x.first().lo()),
            ..ForwardState::default()
        };
        let mut sb = ForwardState {
            node: prev.map(|x| x.second().lo()),
            ..ForwardState::default()
        };
        a.forward_nodes(ra, nn * NODE, a.n, &mut sa);
        b.forward_nodes(rb, nn * NODE, b.n, &mut sb);
    }

    /// `backward`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn backward_avx<D: DualSink>(
        &self,
        a: &BandCholesky,
        ra: &mut [f64],
        b: &BandCholesky,
        rb: &mut [f64],
        sinks: &mut D,
    ) {
        let nn = self.nn;
        // The longer factor's last nodes alone, then both together down to the first.
        let (mut wa, mut wb) = ([0.0; NODE], [0.0; NODE]);
        a.backward_node_range(ra, nn, a.n / NODE, &mut wa, &mut FirstOf(&mut *sinks));
        b.backward_node_range(rb, nn, b.n / NODE, &mut wb, &mut SecondOf(&mut *sinks));
        let mut next: [F4; NODE] =
            std::array::from_fn(|m| F4::pairs(F2::splat(wa[m]), F2::splat(wb[m])));
        let rows = ra[..nn * NODE]
            .chunks_exact_mut(NODE)
            .zip(rb[..nn * NODE].chunks_exact_mut(NODE));
        for (k, (&q, (xa, xb))) in self.of_node.iter().zip(rows).enumerate().rev() {
            let x = dual_node::<false>(node_block(&self.up, q), xa, xb, &next);
            sinks.nodes(k * NODE, x);
            next = spread(x);
        }
    }
}

/// Pair block `q` of `Dual`'s interleaved forward or backward blocks.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn node_block(v: &[f64], q: u32) -> &[f64; 2 * FWD_NODE] {
    const { assert!(FWD_NODE == BWD_NODE) };
    let q = q as usize;
    v[q * 2 * FWD_NODE..(q + 1) * 2 * FWD_NODE]
        .try_into()
        .unwrap()
}

/// One node of both factors' paired sweeps in place: the node's rows `xa` and `xb` of
/// either factor, loaded side by side, through `node_forward` (`FORWARD`) or
/// `node_backward` with the blocks `c` and the neighbouring node's unknowns `d`, and
/// stored back. Returns the node's new pairs.
/// Only called from the AVX functions of `Dual`, into which it is inlined.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn dual_node<const FORWARD: bool>(
    c: &[f64],
    xa: &mut [f64],
    xb: &mut [f64],
    d: &[F4; NODE],
) -> [F4; 3] {
    let (pa, _) = xa.as_chunks_mut::<2>();
    let (pb, _) = xb.as_chunks_mut::<2>();
    // SAFETY: an `F4` (here `d`) exists only where the machine has AVX.
    let r = unsafe {
        [
            F4::load2(&pa[0], &pb[0]),
            F4::load2(&pa[1], &pb[1]),
            F4::load2(&pa[2], &pb[2]),
        ]
    };
    let y = if FORWARD {
        node_forward(c, r, d)
    } else {
        node_backward(c, r, d)
    };
    for (m, v) in y.into_iter().enumerate() {
        // SAFETY: as above.
        unsafe { v.store2(&mut pa[m], &mut pb[m]) };
    }
    y
}

/// Receives the unknowns of `Dual::backward` as they become final: of each factor
/// alone (its extra blocks), or of both at once (`pairs`, the first factor's pair in
/// the low half), in decreasing row order.
pub(crate) trait DualSink {
    fn pair_a(&mut self, i: usize, x: F2);
    fn pair_b(&mut self, i: usize, x: F2);
    /// Both factors' pair of rows i and i + 1.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn pairs(&mut self, i: usize, x: F4) {
        // SAFETY: an `F4` exists only where the machine has AVX.
        let (xa, xb) = unsafe { (x.first(), x.second()) };
        self.pair_a(i, xa);
        self.pair_b(i, xb);
    }
    /// Both factors' node of rows i .. i + 6, as `SolvedRows::node`.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn nodes(&mut self, i: usize, x: [F4; 3]) {
        self.pairs(i + 4, x[2]);
        self.pairs(i + 2, x[1]);
        self.pairs(i, x[0]);
    }
}

/// Two separate sinks, one a factor.
pub(crate) struct Both<'s, SA, SB>(pub &'s mut SA, pub &'s mut SB);

impl<SA: SolvedRows, SB: SolvedRows> DualSink for Both<'_, SA, SB> {
    #[inline(always)]
    fn pair_a(&mut self, i: usize, x: F2) {
        self.0.pair(i, x);
    }
    #[inline(always)]
    fn pair_b(&mut self, i: usize, x: F2) {
        self.1.pair(i, x);
    }
}

/// One factor's side of a `DualSink`, as a `SolvedRows` (the factors of `Dual` have an
/// even number of rows, so no row comes alone).
struct FirstOf<'s, D>(&'s mut D);
struct SecondOf<'s, D>(&'s mut D);

impl<D: DualSink> SolvedRows for FirstOf<'_, D> {
    #[inline(always)]
    fn pair(&mut self, i: usize, x: F2) {
        self.0.pair_a(i, x);
    }
    fn row(&mut self, i: usize, _: f64) {
        unreachable!("row {i} alone in a paired sweep")
    }
}

impl<D: DualSink> SolvedRows for SecondOf<'_, D> {
    #[inline(always)]
    fn pair(&mut self, i: usize, x: F2) {
        self.0.pair_b(i, x);
    }
    fn row(&mut self, i: usize, _: f64) {
        unreachable!("row {i} alone in a paired sweep")
    }
}

/// Whether the paired sweeps of `Dual` can run here: x86-64 with AVX, detected once at
/// run time (the build itself targets baseline x86-64). `TRACKDYN_NO_AVX=1` turns them
/// off, to compare both paths on one machine.
pub(crate) fn avx_available() -> bool {
    use std::sync::OnceLock;
    static AVX: OnceLock<bool> = OnceLock::new();
    *AVX.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        let has = std::is_x86_feature_detected!("avx");
        #[cfg(not(target_arch = "x86_64"))]
        let has = false;
        has && std::env::var_os("TRACKDYN_NO_AVX").is_none_or(|v| v.is_empty() || v == "0")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit band factor with off-diagonal entries uniform in +-scale/2 and pivots
    /// in 1.5..2.5, from a fixed linear congruential sequence.
    fn random_unit_factor(n: usize, b: usize, scale: f64, seed: u64) -> BandCholesky {
        random_factor(n, b, scale, seed, Shape::Band)
    }

    /// The pattern of a random test factor.
    #[derive(Clone, Copy, PartialEq)]
    enum Shape {
        /// Every entry of the band.
        Band,
        /// Only entries within a row's node (of six rows) and the node before: the
        /// three-beam track's structure, for the node-by-node sweeps.
        Nodes,
        /// `Nodes`, with every node's rows equal to those of node 1 (and node 0 cut by
        /// the matrix edge): a uniform track, whose node blocks repeat.
        Periodic,
    }

    fn random_factor(n: usize, b: usize, scale: f64, mut seed: u64, shape: Shape) -> BandCholesky {
        let w = b + 1;
        let mut l = vec![0.0; n * w];
        let mut inv_d = vec![0.0; n];
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for i in 0..n {
            let first = match shape {
                Shape::Band => 0,
                _ => (i / NODE).saturating_sub(1) * NODE,
            };
            for j in i.saturating_sub(b)..i {
                let v = scale * rnd();
                l[i * w + (j + b - i)] = if j < first { 0.0 } else { v };
            }
            l[i * w + b] = 1.0;
            inv_d[i] = 1.0 / (2.0 + rnd());
            if shape == Shape::Periodic && i >= 2 * NODE {
                let src = i - NODE;
                for q in 0..w {
                    l[i * w + q] = l[src * w + q];
                }
                inv_d[i] = inv_d[src];
            }
        }
        BandCholesky::with_unit_factor(n, b, l, inv_d)
    }

    /// r = L1 D L1^T x for a factor.
    fn product(f: &BandCholesky, x: &[f64]) -> Vec<f64> {
        let (n, b) = (f.n, f.b);
        let w = b + 1;
        let l1 = |i: usize, j: usize| -> f64 {
            if j > i || i - j > b {
                0.0
            } else {
                f.l[i * w + (j + b - i)]
            }
        };
        let y: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|k| l1(k, i) * x[k]).sum::<f64>() / f.inv_d[i])
            .collect();
        (0..n)
            .map(|i| (0..n).map(|k| l1(i, k) * y[k]).sum())
            .collect()
    }

    /// The node-by-node sweeps invert L1 D L1^T for a factor of the track's structure
    /// (to 1e-10, as the other sweeps: the factor's entries are up to 0.5 and its
    /// pivots 1.5..2.5, so the solve's rounding is some 1e-15 times a modest growth),
    /// agree with the general sweeps to rounding (1e-12), and a solve whose forward sweep
    /// goes in pieces (the state carried from one to the next, as the paired sweeps do
    /// for the longer factor's last nodes) gives the same numbers bit for bit.
    #[test]
    fn node_sweeps_solve_the_track_structure() {
        for shape in [Shape::Nodes, Shape::Periodic] {
            let n = 120;
            let f = random_factor(n, 9, 1.0, 4242, shape);
            assert!(f.nodes(), "node blocks apply");
            let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let r = product(&f, &x);
            let mut r1 = r.clone();
            f.solve_in_place(&mut r1);
            let mut r2 = r.clone();
            f.solve_general(&mut r2);
            for i in 0..n {
                assert!(
                    (r1[i] - x[i]).abs() < 1e-10,
                    "row {i}: {} vs {}",
                    r1[i],
                    x[i]
                );
                assert!((r1[i] - r2[i]).abs() < 1e-12, "nodes vs general at {i}");
            }
            let mut r3 = r.clone();
            let mut st = ForwardState::default();
            for (a, b) in [(0, 42), (42, 48), (48, n)] {
                f.forward_nodes(&mut r3, a, b, &mut st);
            }
            f.backward_nodes(&mut r3, &mut ());
            assert_eq!(r1, r3, "forward sweep in pieces, bit for bit");
        }
    }

    /// A uniform stretch stores its repeated node blocks once: of the 20 nodes of a
    /// periodic factor only the first two, the last and one for the rest are distinct
    /// (the first has no node before it, the second follows a node cut by the edge, the
    /// last has none after it). A factor without repeats keeps one a node.
    #[test]
    fn repeated_node_blocks_are_stored_once() {
        let f = random_factor(120, 9, 1.0, 99, Shape::Periodic);
        assert_eq!(f.nodes.of_node.len(), 20);
        let distinct = f.nodes.fwd.len() / FWD_NODE;
        assert!(distinct <= 4, "{distinct} distinct node blocks");
        let g = random_factor(120, 9, 1.0, 99, Shape::Nodes);
        assert_eq!(g.nodes.fwd.len() / FWD_NODE, 20);
        // A full band does not have the structure.
        assert!(!random_unit_factor(120, 9, 1.0, 99).nodes());
    }

    /// A truncated column of the inverse equals the full solve of a unit vector to
    /// rounding (1e-15 of the peak; the sums run in another order, and what the cut at
    /// 1e-24 leaves out is far smaller), and is truncated: for a
    /// factor whose inverse decays (off-diagonal entries of L1 scaled by 0.02, as in a
    /// mass-dominated effective matrix), the rows written are a small part of n.
    #[test]
    fn unit_column_matches_full_solve() {
        let (n, b) = (1000usize, 9usize);
        let f = random_unit_factor(n, b, 0.02, 777);
        for k in [0usize, 1, 8, 9, 10, 501, 990, 998, 999] {
            let mut full = vec![0.0; n];
            full[k] = 1.0;
            f.solve_in_place(&mut full);
            let mut col = vec![0.0; n];
            let (lo, hi) = f.solve_unit_column(k, &mut col, 1e-24);
            assert!(lo <= k && k < hi && hi <= n);
            let peak = full.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for i in 0..n {
                let d = (col[i] - full[i]).abs();
                assert!(
                    d <= 1e-15 * peak,
                    "k {k} row {i}: {} vs {}",
                    col[i],
                    full[i]
                );
                if i < lo || i >= hi {
                    assert_eq!(col[i], 0.0);
                }
            }
            assert!(hi - lo < n / 4, "k {k}: rows {lo}..{hi} not truncated");
        }
    }

    /// The unrolled fixed-width sweeps equal the general ones, and both invert
    /// L1 D L1^T for a random unit band factor.
    #[test]
    fn fixed_width_solve_equals_general() {
        for &(n, b) in &[(40usize, 9usize), (19, 9), (30, 5), (25, 3), (12, 4)] {
            let w = b + 1;
            let f = random_unit_factor(n, b, 1.0, 12345);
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
