//! Banded Cholesky factorisation for the time loop.
//!
//! The track's DOFs are numbered node by node, so its effective matrix is banded with a
//! small half-bandwidth (9 for the three-beam track). The matrix is factored once as a
//! dense band, A = L L^T, and stored in the unit form A = L1 D L1^T (L1 = L diag(L)^-1,
//! D = diag(L)^2). The unit form matters for speed, not accuracy: a triangular sweep is
//! bound by the chain from one solved unknown to the next, and with a unit diagonal that
//! chain is one multiply and one subtract instead of three operations
//! (docs/performance.md). For half-bandwidth 9 the sweeps go two rows at a time in 2x2
//! blocks, each row's partner eliminated beforehand (`pair_blocks`), so that the chain
//! runs from one pair of unknowns to the next instead of through every row: half the
//! time of the row-by-row sweeps. Two factors' sweeps, which do not depend on each
//! other, can run side by side in one AVX register where the machine has AVX (`Dual`,
//! for the two parts of the split solve on one thread): the chain of one, the results
//! of both, bit for bit. The factor is checked against faer's sparse Cholesky in the
//! tests.

use super::linalg::{FactorError, SymPattern};
#[cfg(target_arch = "x86_64")]
use super::pair::quad::F4;
#[cfg(target_arch = "x86_64")]
use super::pair::Lanes;
use super::pair::{at, F2};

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
    /// For half-bandwidth 9: the factor in 2x2 blocks for the paired forward and
    /// backward sweeps (`pair_blocks`).
    lp: Vec<f64>,
    up: Vec<f64>,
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
        let (lp, up) = if b == 9 {
            pair_blocks(n, &l, &inv_d)
        } else {
            (Vec::new(), Vec::new())
        };
        BandCholesky {
            n,
            b,
            l,
            u,
            inv_d,
            lp,
            up,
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

    /// A solve whose right-hand side is produced block by block: `push_pairs(k, block)`
    /// writes rows `k*BLOCK .. (k+1)*BLOCK`, in order, and the forward sweep runs over
    /// each block as soon as it is written, while its inputs are still in registers and
    /// the first-level cache (docs/performance.md); `finish` does the rest. The result is
    /// the same, bit for bit, as writing the whole vector and calling `solve_in_place`.
    pub fn streamed<'r, const BLOCK: usize>(&'r self, r: &'r mut [f64]) -> Streamed<'r, BLOCK> {
        let n = self.n;
        Streamed {
            f: self,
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
        if B == 9 {
            self.forward_pairs(&mut r[..n], 0, n, &mut st);
            self.backward_pairs(&mut r[..n], &mut ());
        } else {
            self.forward_rows::<B>(&mut r[..n], 0, n, &mut st);
            self.backward_fixed::<B>(&mut r[..n]);
        }
    }

    /// The forward sweep for half-bandwidth 9 in 2x2 blocks: rows i (even) and i+1 are
    /// solved together as one packed pair, row i+1 with z_i eliminated beforehand
    /// (`pair_blocks`), so both depend only on the nine unknowns before i. The nine are
    /// kept in registers, each duplicated in both lanes, and the pair is
    /// (z_i, z_i+1) = R - C9 z_i-9 - .. - C1 z_i-1, oldest first. The chain from one
    /// pair to the next is then one multiply and two subtracts (13 cycles for two rows,
    /// against 26 when row i+1 waited for z_i); the rest runs beside it. The lanes repeat
    /// the scalar operations in a fixed order, so the numbers do not depend on the
    /// machine. `i0` must be even; an odd `i1` must be the last row.
    #[inline(always)]
    fn forward_pairs(&self, r: &mut [f64], i0: usize, i1: usize, st: &mut ForwardState) {
        debug_assert!(i0.is_multiple_of(2));
        debug_assert!(i1.is_multiple_of(2) || i1 == self.n);
        if i0 >= i1 {
            return;
        }
        // dm = (z_i-m, z_i-m), in registers (written out: an array would live on the
        // stack).
        let [mut d1, mut d2, mut d3, mut d4, mut d5, mut d6, mut d7, mut d8, mut d9] =
            st.win.map(F2::splat);
        let end = i0 + ((i1 - i0) & !1);
        let blocks = self.lp[i0 * 10..end * 10].chunks_exact(FWD_BLOCK);
        for (c, zz) in blocks.zip(r[i0..end].chunks_exact_mut(2)) {
            let c: &[f64; FWD_BLOCK] = c.try_into().unwrap();
            let zz: &mut [f64; 2] = zz.try_into().unwrap();
            let rr = F2::load(zz);
            let acc = rr.sub(at(c, 18).mul(rr.dup_lo()));
            let acc = block_window(acc, c, &[d1, d2, d3, d4, d5, d6, d7, d8, d9]);
            acc.store(zz);
            (d9, d8, d7, d6, d5, d4, d3) = (d7, d6, d5, d4, d3, d2, d1);
            (d2, d1) = (acc.dup_lo(), acc.dup_hi());
        }
        let mut d = [d1, d2, d3, d4, d5, d6, d7, d8, d9];
        if end < i1 {
            // The last row alone: lane 0 of a block.
            let c = &self.lp[end * 10..end * 10 + 18];
            let mut z = r[end];
            for m in (1..=9).rev() {
                z -= c[2 * (9 - m)] * d[m - 1].lo();
            }
            r[end] = z;
            d = [F2::splat(z), d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7]];
        }
        st.win = d.map(|x| x.lo());
    }

    /// The backward sweep for half-bandwidth 9 in 2x2 blocks (see `forward_pairs`):
    /// rows i+1 and i (i even) together, row i with x_i+1 eliminated beforehand, from
    /// the last row to the first; each pair goes to `sink` as it is final.
    #[inline(always)]
    fn backward_pairs<S: SolvedRows>(&self, r: &mut [f64], sink: &mut S) {
        let n = self.n;
        let r = &mut r[..n];
        let mut win = [0.0; 9];
        let mut top = n;
        if !n.is_multiple_of(2) {
            let i = n - 1;
            let x = r[i] * self.inv_d[i];
            r[i] = x;
            sink.row(i, x);
            win[0] = x;
            top = i;
        }
        self.backward_pair_range(r, 0, top / 2, &mut win, sink);
    }

    /// The backward sweep over the pairs `p1 - 1` down to `p0` (pair p: rows 2p and
    /// 2p + 1), `win` the nine unknowns after them (x_2p1, x_2p1+1, ..), carried in and
    /// out.
    #[inline(always)]
    fn backward_pair_range<S: SolvedRows>(
        &self,
        r: &mut [f64],
        p0: usize,
        p1: usize,
        win: &mut [f64; 9],
        sink: &mut S,
    ) {
        if p0 >= p1 {
            return;
        }
        // dm = (x_i+1+m, x_i+1+m) for the pair (i, i+1), in registers.
        let [mut d1, mut d2, mut d3, mut d4, mut d5, mut d6, mut d7, mut d8, mut d9] =
            win.map(F2::splat);
        let blocks = self.up[p0 * BWD_BLOCK..p1 * BWD_BLOCK]
            .chunks_exact(BWD_BLOCK)
            .rev();
        let xs = r[2 * p0..2 * p1].chunks_exact_mut(2).rev();
        for (k, (c, xx)) in blocks.zip(xs).enumerate() {
            let c: &[f64; BWD_BLOCK] = c.try_into().unwrap();
            let xx: &mut [f64; 2] = xx.try_into().unwrap();
            let i = 2 * (p1 - 1 - k);
            let sc = F2::load(xx).mul(at(c, 18));
            let acc = sc.sub(at(c, 20).mul(sc.dup_hi()));
            let acc = block_window(acc, c, &[d1, d2, d3, d4, d5, d6, d7, d8, d9]);
            acc.store(xx);
            sink.pair(i, acc);
            (d9, d8, d7, d6, d5, d4, d3) = (d7, d6, d5, d4, d3, d2, d1);
            (d1, d2) = (acc.dup_lo(), acc.dup_hi());
        }
        *win = [d1, d2, d3, d4, d5, d6, d7, d8, d9].map(|x| x.lo());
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
    fixed9: bool,
    r: &'r mut [f64],
    st: ForwardState,
    /// Rows before this one have been through the forward sweep.
    swept: usize,
}

/// Rows a streamed forward sweep lets accumulate before it runs over them: few enough
/// that they are still in the first-level cache (64 rows are 512 bytes), enough that
/// the set-up of a sweep is paid rarely.
const STREAM_ROWS: usize = 64;

impl<'r, const BLOCK: usize> Streamed<'r, BLOCK> {
    /// Rows `k*BLOCK .. (k+1)*BLOCK` of the right-hand side, given as their `P` pairs
    /// (`2 P = BLOCK`) and stored straight from the registers; blocks come in order.
    #[inline(always)]
    pub fn push_pairs<const P: usize>(&mut self, k: usize, block: [F2; P]) {
        debug_assert_eq!(2 * P, BLOCK);
        let i0 = k * BLOCK;
        let (rows, _) = self.r[i0..i0 + BLOCK].as_chunks_mut::<2>();
        for (x, r) in block.into_iter().zip(rows) {
            x.store(r);
        }
        if self.fixed9 && i0 + BLOCK - self.swept >= STREAM_ROWS {
            self.sweep_to(i0 + BLOCK);
        }
    }

    /// Forward sweep over the rows pushed since the last one, up to row `end`.
    #[inline(always)]
    fn sweep_to(&mut self, end: usize) {
        if BLOCK.is_multiple_of(2) {
            self.f.forward_pairs(self.r, self.swept, end, &mut self.st);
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

    /// Finish the forward sweep over every row pushed (or already in place).
    pub fn forward_done(&mut self) {
        let n = self.r.len();
        if self.swept < n {
            if self.fixed9 {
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
        if self.fixed9 {
            self.f.backward_pairs(self.r, sink);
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
    /// The nine most recent unknowns, newest first (`forward_pairs`).
    win: [f64; 9],
}

/// The older unknowns' part of a 2x2 block: acc - C9 d9 - C8 d8 - .. - C1 d1, oldest
/// first, with Cm the coefficient pair at c[2 (9 - m)] and d = [d1, .., d9] the nine
/// unknowns before the block, each in both lanes. Inlined, the array stays in registers.
#[inline(always)]
fn block_window(acc: F2, c: &[f64], d: &[F2; 9]) -> F2 {
    let acc = acc.sub(at(c, 0).mul(d[8])).sub(at(c, 2).mul(d[7]));
    let acc = acc.sub(at(c, 4).mul(d[6])).sub(at(c, 6).mul(d[5]));
    let acc = acc.sub(at(c, 8).mul(d[4])).sub(at(c, 10).mul(d[3]));
    let acc = acc.sub(at(c, 12).mul(d[2])).sub(at(c, 14).mul(d[1]));
    acc.sub(at(c, 16).mul(d[0]))
}

/// Values a 2x2 block of the forward sweep reads (`pair_blocks`).
const FWD_BLOCK: usize = 20;
/// Values a 2x2 block of the backward sweep reads.
const BWD_BLOCK: usize = 22;

/// The factor of half-bandwidth 9 regrouped in 2x2 blocks for the paired sweeps, one
/// block for rows i = 2k and i + 1 (the last one alone if n is odd). With
/// a_m = L1[i][i-m], b_m = L1[i+1][i-m] and b1 = L1[i+1][i], the forward block is
/// (a_m, b_m - b1 a_m) for m = 9 down to 1, then (0, b1):
///   z_i   = r_i - sum a_m z_i-m,
///   z_i+1 = (r_i+1 - b1 r_i) - sum (b_m - b1 a_m) z_i-m.
/// With U = L1^T, alpha_m = U[i][i+1+m], beta_m = U[i+1][i+1+m], u1 = U[i][i+1] and
/// e = 1/D, the backward block is (alpha_m - u1 beta_m, beta_m) for m = 9 down to 1,
/// then (e_i, e_i+1) and (u1, 0):
///   x_i+1 = e_i+1 r_i+1 - sum beta_m x_i+1+m,
///   x_i   = (e_i r_i - u1 e_i+1 r_i+1) - sum (alpha_m - u1 beta_m) x_i+1+m.
/// Entries outside the matrix are zero, so the first and last blocks need no special
/// form.
fn pair_blocks(n: usize, l: &[f64], inv_d: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let np = n.div_ceil(2);
    let mut fp = vec![0.0; np * FWD_BLOCK];
    let mut bp = vec![0.0; np * BWD_BLOCK];
    // L1[i][j] for j < i within the band, zero elsewhere (rows from n on included).
    let l1 = |i: usize, j: usize| -> f64 {
        if i >= n || j >= i || i - j > 9 {
            0.0
        } else {
            l[i * 10 + (j + 9 - i)]
        }
    };
    for k in 0..np {
        let i = 2 * k;
        let f = &mut fp[k * FWD_BLOCK..(k + 1) * FWD_BLOCK];
        let b1 = l1(i + 1, i);
        for m in 1..=9 {
            let (a, b) = if i >= m {
                (l1(i, i - m), l1(i + 1, i - m))
            } else {
                (0.0, 0.0)
            };
            f[2 * (9 - m)] = a;
            f[2 * (9 - m) + 1] = b - b1 * a;
        }
        f[18] = 0.0;
        f[19] = b1;
        let g = &mut bp[k * BWD_BLOCK..(k + 1) * BWD_BLOCK];
        // U[p][q] = L1[q][p].
        let u1 = l1(i + 1, i);
        for m in 1..=9 {
            let alpha = l1(i + 1 + m, i);
            let beta = l1(i + 1 + m, i + 1);
            g[2 * (9 - m)] = alpha - u1 * beta;
            g[2 * (9 - m) + 1] = beta;
        }
        g[18] = inv_d[i];
        g[19] = if i + 1 < n { inv_d[i + 1] } else { 0.0 };
        g[20] = u1;
        g[21] = 0.0;
    }
    (fp, bp)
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

/// Two factors of half-bandwidth 9 swept side by side, on x86-64 with AVX: each step
/// of the loop does a 2x2 block of both in one 256-bit register, the first factor's
/// pair in the low half and the second's in the high half. A sweep is bound by the
/// chain from one block to the next (`forward_pairs`), and the two chains are
/// independent, so both sweeps take little more than the time of one
/// (docs/performance.md). The blocks the two factors have in common are stored here
/// once more, interleaved, so that each coefficient pair of both is one 256-bit load.
/// Lane by lane the operations are those of `forward_pairs` and `backward_pairs`, so the
/// results equal theirs bit for bit; where the factors differ in length, the longer
/// one's extra blocks go through those functions.
pub(crate) struct Dual {
    /// Blocks both factors have.
    np: usize,
    /// For block k, the forward block values of both, two of the first factor then two
    /// of the second: `lp[k*2*FWD_BLOCK + 4q ..]` = a[2q], a[2q+1], b[2q], b[2q+1].
    lp: Vec<f64>,
    /// The same for the backward blocks.
    up: Vec<f64>,
    na: usize,
    nb: usize,
}

impl Dual {
    /// The paired sweeps of `a` and `b`, if this machine has AVX and both factors
    /// have half-bandwidth 9 and an even number of rows.
    pub(crate) fn new(a: &BandCholesky, b: &BandCholesky) -> Option<Self> {
        let fits = |f: &BandCholesky| f.fixed_width_applies::<9>() && f.n.is_multiple_of(2);
        if !(avx_available() && fits(a) && fits(b)) {
            return None;
        }
        let np = a.n.min(b.n) / 2;
        let weave = |fa: &[f64], fb: &[f64], w: usize| -> Vec<f64> {
            let mut v = Vec::with_capacity(np * 2 * w);
            for (ba, bb) in fa[..np * w]
                .chunks_exact(w)
                .zip(fb[..np * w].chunks_exact(w))
            {
                for q in (0..w).step_by(2) {
                    v.extend_from_slice(&[ba[q], ba[q + 1], bb[q], bb[q + 1]]);
                }
            }
            v
        };
        Some(Dual {
            np,
            lp: weave(&a.lp, &b.lp, FWD_BLOCK),
            up: weave(&a.up, &b.up, BWD_BLOCK),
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
        let np = self.np;
        let z = F4::zero();
        let [mut d1, mut d2, mut d3, mut d4, mut d5, mut d6, mut d7, mut d8, mut d9] = [z; 9];
        // Nine blocks at a time with the window's names rotated (`nine_blocks`), then the
        // rest one by one with its values moved.
        let n9 = np / 9 * 9;
        let blocks = self.lp[..n9 * 2 * FWD_BLOCK].chunks_exact(9 * 2 * FWD_BLOCK);
        let zs = ra[..2 * n9]
            .chunks_exact_mut(18)
            .zip(rb[..2 * n9].chunks_exact_mut(18));
        for (c9, (za9, zb9)) in blocks.zip(zs) {
            let mut q = 0;
            macro_rules! block {
                ([$d1:ident, $d2:ident, $d3:ident, $d4:ident, $d5:ident, $d6:ident, $d7:ident, $d8:ident, $d9:ident]) => {{
                    q += 1;
                    let d = [$d1, $d2, $d3, $d4, $d5, $d6, $d7, $d8, $d9];
                    let acc = forward_block(c9, q - 1, [&mut *za9, &mut *zb9], &d);
                    // The next window is (hi, lo, d1, .., d7).
                    ($d8, $d9) = (acc.dup_hi(), acc.dup_lo());
                }};
            }
            nine_blocks!(block, d1, d2, d3, d4, d5, d6, d7, d8, d9);
        }
        for q in n9..np {
            let d = [d1, d2, d3, d4, d5, d6, d7, d8, d9];
            let acc = forward_block(&self.lp, q, [&mut *ra, &mut *rb], &d);
            (d9, d8, d7, d6, d5, d4, d3) = (d7, d6, d5, d4, d3, d2, d1);
            (d2, d1) = (acc.dup_lo(), acc.dup_hi());
        }
        let d = [d1, d2, d3, d4, d5, d6, d7, d8, d9];
        let mut sa = ForwardState {
            win: d.map(|x| x.first().lo()),
            ..ForwardState::default()
        };
        let mut sb = ForwardState {
            win: d.map(|x| x.second().lo()),
            ..ForwardState::default()
        };
        a.forward_pairs(ra, 2 * np, a.n, &mut sa);
        b.forward_pairs(rb, 2 * np, b.n, &mut sb);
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
        let np = self.np;
        // The longer factor's last blocks alone, then both together down to the first.
        let (mut wa, mut wb) = ([0.0; 9], [0.0; 9]);
        a.backward_pair_range(ra, np, a.n / 2, &mut wa, &mut FirstOf(&mut *sinks));
        b.backward_pair_range(rb, np, b.n / 2, &mut wb, &mut SecondOf(&mut *sinks));
        let [mut d1, mut d2, mut d3, mut d4, mut d5, mut d6, mut d7, mut d8, mut d9]: [F4; 9] =
            std::array::from_fn(|m| F4::pairs(F2::splat(wa[m]), F2::splat(wb[m])));
        // The blocks above the last multiple of nine one by one, then nine at a time
        // with the window's names rotated (`nine_blocks`).
        let n9 = np / 9 * 9;
        for q in (n9..np).rev() {
            let d = [d1, d2, d3, d4, d5, d6, d7, d8, d9];
            let acc = backward_block(&self.up, q, [&mut *ra, &mut *rb], &d);
            sinks.pairs(2 * q, acc);
            (d9, d8, d7, d6, d5, d4, d3) = (d7, d6, d5, d4, d3, d2, d1);
            (d1, d2) = (acc.dup_lo(), acc.dup_hi());
        }
        let blocks = self.up[..n9 * 2 * BWD_BLOCK]
            .chunks_exact(9 * 2 * BWD_BLOCK)
            .rev();
        let xs = ra[..2 * n9]
            .chunks_exact_mut(18)
            .zip(rb[..2 * n9].chunks_exact_mut(18))
            .rev();
        for (j, (c9, (xa9, xb9))) in blocks.zip(xs).enumerate() {
            let first = n9 - 9 * (j + 1);
            let mut q = 9;
            macro_rules! block {
                ([$d1:ident, $d2:ident, $d3:ident, $d4:ident, $d5:ident, $d6:ident, $d7:ident, $d8:ident, $d9:ident]) => {{
                    q -= 1;
                    let d = [$d1, $d2, $d3, $d4, $d5, $d6, $d7, $d8, $d9];
                    let acc = backward_block(c9, q, [&mut *xa9, &mut *xb9], &d);
                    sinks.pairs(2 * (first + q), acc);
                    // The next window is (lo, hi, d1, .., d7).
                    ($d8, $d9) = (acc.dup_lo(), acc.dup_hi());
                }};
            }
            nine_blocks!(block, d1, d2, d3, d4, d5, d6, d7, d8, d9);
        }
    }
}

/// Nine blocks of a paired sweep written out, `$block` called with the window's nine
/// names shifted by two each time. A block puts the new pair in the two names that
/// came last (the two oldest unknowns); after nine blocks every name is back in its
/// place, so the window moves through the loop without a register copy.
#[cfg(target_arch = "x86_64")]
macro_rules! nine_blocks {
    ($block:ident, $d1:ident, $d2:ident, $d3:ident, $d4:ident, $d5:ident, $d6:ident, $d7:ident, $d8:ident, $d9:ident) => {
        $block!([$d1, $d2, $d3, $d4, $d5, $d6, $d7, $d8, $d9]);
        $block!([$d8, $d9, $d1, $d2, $d3, $d4, $d5, $d6, $d7]);
        $block!([$d6, $d7, $d8, $d9, $d1, $d2, $d3, $d4, $d5]);
        $block!([$d4, $d5, $d6, $d7, $d8, $d9, $d1, $d2, $d3]);
        $block!([$d2, $d3, $d4, $d5, $d6, $d7, $d8, $d9, $d1]);
        $block!([$d9, $d1, $d2, $d3, $d4, $d5, $d6, $d7, $d8]);
        $block!([$d7, $d8, $d9, $d1, $d2, $d3, $d4, $d5, $d6]);
        $block!([$d5, $d6, $d7, $d8, $d9, $d1, $d2, $d3, $d4]);
        $block!([$d3, $d4, $d5, $d6, $d7, $d8, $d9, $d1, $d2]);
    };
}
#[cfg(target_arch = "x86_64")]
use nine_blocks;

/// Block `q` of the paired forward sweep (`forward_pairs` lane by lane): its
/// interleaved coefficients in `c`, the right-hand sides in `za` and `zb` (rows 2q,
/// 2q + 1 of each), the window `d`. Returns the new pair of both, stored in place.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx")]
fn forward_block(c: &[f64], q: usize, [za, zb]: [&mut [f64]; 2], d: &[F4; 9]) -> F4 {
    let c = &c[q * 2 * FWD_BLOCK..(q + 1) * 2 * FWD_BLOCK];
    let za: &mut [f64; 2] = (&mut za[2 * q..2 * q + 2]).try_into().unwrap();
    let zb: &mut [f64; 2] = (&mut zb[2 * q..2 * q + 2]).try_into().unwrap();
    let rr = F4::load2(za, zb);
    let acc = rr.sub(F4::at(c, 36).mul(rr.dup_lo()));
    let acc = dual_window(acc, c, d);
    acc.store2(za, zb);
    acc
}

/// Block `q` of the paired backward sweep (`backward_pairs` lane by lane), as
/// `forward_block`.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx")]
fn backward_block(c: &[f64], q: usize, [xa, xb]: [&mut [f64]; 2], d: &[F4; 9]) -> F4 {
    let c = &c[q * 2 * BWD_BLOCK..(q + 1) * 2 * BWD_BLOCK];
    let xa: &mut [f64; 2] = (&mut xa[2 * q..2 * q + 2]).try_into().unwrap();
    let xb: &mut [f64; 2] = (&mut xb[2 * q..2 * q + 2]).try_into().unwrap();
    let sc = F4::load2(xa, xb).mul(F4::at(c, 36));
    let acc = sc.sub(F4::at(c, 40).mul(sc.dup_hi()));
    let acc = dual_window(acc, c, d);
    acc.store2(xa, xb);
    acc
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

/// `block_window` for two interleaved blocks (`Dual`).
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx")]
fn dual_window(acc: F4, c: &[f64], d: &[F4; 9]) -> F4 {
    let acc = acc.sub(F4::at(c, 0).mul(d[8])).sub(F4::at(c, 4).mul(d[7]));
    let acc = acc.sub(F4::at(c, 8).mul(d[6])).sub(F4::at(c, 12).mul(d[5]));
    let acc = acc
        .sub(F4::at(c, 16).mul(d[4]))
        .sub(F4::at(c, 20).mul(d[3]));
    let acc = acc
        .sub(F4::at(c, 24).mul(d[2]))
        .sub(F4::at(c, 28).mul(d[1]));
    acc.sub(F4::at(c, 32).mul(d[0]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit band factor with off-diagonal entries uniform in +-scale/2 and pivots
    /// in 1.5..2.5, from a fixed linear congruential sequence.
    fn random_unit_factor(n: usize, b: usize, scale: f64, mut seed: u64) -> BandCholesky {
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
            for j in i.saturating_sub(b)..i {
                l[i * w + (j + b - i)] = scale * rnd();
            }
            l[i * w + b] = 1.0;
            inv_d[i] = 1.0 / (2.0 + rnd());
        }
        BandCholesky::with_unit_factor(n, b, l, inv_d)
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
