//! The track solve split in two halves that two cores do at once (docs/performance.md).
//!
//! The DOFs are cut at a node into a top part T (rows `0..s`), a separator M of two
//! nodes (12 rows, more than the half-bandwidth, so that T and the bottom part B do not
//! couple) and B (rows `s+12..n`). With the block factorisation
//!
//! ```text
//! L = [L_T 0 0; 0 L_B 0; L_MT L_MB L_M],  D = diag(D_T, D_B, D_M)   (unit L)
//! ```
//!
//! a solve is: the forward sweeps of T and B, each on its own; the separator's 12 x 12
//! system `S x_M = r_M - L_MT z_T - L_MB z_B` with the Schur complement
//! `S = A_MM - L_MT D_T L_MT^T - L_MB D_B L_MB^T`; and the backward sweeps of T and B,
//! each on its own, once the rows next to M have been corrected with x_M. The result is
//! the exact solve, with other rounding (tested against the plain one).
//!
//! T is eliminated towards M, so L_MT has only the half-bandwidth's columns. B is
//! eliminated towards M as well, from the end of the track: its factor is that of B in
//! reverse order (`RowOrder::Reversed`), so L_MB also has only the
//! half-bandwidth's columns, with no fill. B's right-hand side is therefore laid out in
//! reverse row order for its sweeps (`mass_damping::split_bottom_forward`) and put back in
//! order once solved (`SplitSolver::finish_bottom`).
//!
//! The numbers do not depend on the number of threads: one thread does the same
//! operations in the same order, each part's in turn or, where the machine has AVX,
//! both parts' side by side in one register (`band::Dual`, `SplitSolver::solve_dual`),
//! lane by lane the same operations.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

use super::band::{
    BandCholesky, Both, Dual, DualSink, ReversedRows, RowOrder, SolvedRows, Streamed,
};
use super::coupled::Superposition;
use super::coupled::{NodeObserver, NodeView};
use super::lanes::{at, F2};
use super::newmark::Newmark;
use super::newmark::PredictorState;
use super::newmark::ProvisionalUpdate;
#[cfg(target_arch = "x86_64")]
use super::newmark::SplitUpdate;
use super::sparse_cholesky::FactorError;
use crate::track::pattern::SymPattern;
use crate::track::{TrackModel, DOF_PER_NODE};

/// Rows of the separator: two nodes.
pub const SEP: usize = 2 * DOF_PER_NODE;

pub struct SplitSolver {
    /// First separator row; the separator's first node is `s / DOF_PER_NODE`.
    s: usize,
    n: usize,
    b: usize,
    top: BandCholesky,
    bot: BandCholesky,
    /// L_MT: SEP rows of b values, for the T rows s-b .. s.
    lmt: Vec<f64>,
    /// L_MB, row by row of B's reversed factor: `lb` rows of SEP values, for its rows
    /// `m - lb .. m` (m = n - s - SEP; they are the B rows next to the separator, last in
    /// the reversed order), so that both uses read it in order.
    lmb: Vec<f64>,
    lb: usize,
    /// S^-1, row-major.
    s_inv: Vec<f64>,
    /// D of the T rows s-b .. s and of the reversed B rows m-lb .. m.
    d_t: Vec<f64>,
    d_b: Vec<f64>,
    /// Both parts' factors interleaved for the one-thread paired sweeps, where the
    /// machine has AVX.
    dual: Option<Dual>,
}

impl SplitSolver {
    /// Split `ak K + am M + ac C` at node `node` (the separator is nodes `node` and
    /// `node + 1`). Needs at least a half-bandwidth of rows on each side.
    pub fn new(
        p: &SymPattern,
        node: usize,
        ak: f64,
        am: f64,
        ac: f64,
    ) -> Result<Self, FactorError> {
        let n = p.n;
        let s = node * DOF_PER_NODE;
        let b = BandCholesky::bandwidth(p);
        assert!(
            b <= SEP && s >= 2 * b && s + SEP + 2 * b <= n,
            "split at node {node}"
        );
        let (what_t, what_b) = ("track effective (top)", "track effective (bottom)");
        let top = BandCholesky::new_block(p, 0..s, RowOrder::Natural, ak, am, ac, what_t)?;
        let bot = BandCholesky::new_block(p, s + SEP..n, RowOrder::Reversed, ak, am, ac, what_b)?;
        let sb = s + SEP;
        let m = n - sb;
        // Rows of the separator: A_MT, A_MB, A_MM.
        let mut a_mm = vec![0.0; SEP * SEP];
        let mut a_mt = vec![vec![0.0; s]; SEP];
        let mut a_mb = vec![vec![0.0; n - sb]; SEP];
        for i in 0..SEP {
            let gi = s + i;
            for q in p.row_ptr[gi]..p.row_ptr[gi + 1] {
                let j = p.col[q] as usize;
                let v = ak * p.k[q] + am * p.m[q] + ac * p.c[q];
                if j < s {
                    a_mt[i][j] = v;
                } else if j < sb {
                    a_mm[i * SEP + (j - s)] = v;
                } else {
                    // B in reverse order.
                    a_mb[i][n - 1 - j] = v;
                }
            }
        }
        // L_MT^T = D_T^-1 L_T^-1 A_TM and L_MB^T = D_B^-1 L_B^-1 A_BM, row by row. A_TM
        // and A_BM are zero before the last b rows of T and of reversed B, and so are their
        // sweeps: both couplings have b columns.
        let mut lmt = vec![0.0; SEP * b];
        for (i, row) in a_mt.iter_mut().enumerate() {
            top.forward_scaled_from(row, s - b);
            lmt[i * b..(i + 1) * b].copy_from_slice(&row[s - b..]);
        }
        let lb = b;
        let mut lmb = vec![0.0; SEP * lb];
        for (i, row) in a_mb.iter_mut().enumerate() {
            bot.forward_scaled_from(row, m - lb);
            for j in 0..lb {
                lmb[j * SEP + i] = row[m - lb + j];
            }
        }
        let d_t: Vec<f64> = (s - b..s).map(|j| top.pivot(j)).collect();
        let d_b: Vec<f64> = (m - lb..m).map(|j| bot.pivot(j)).collect();
        let mut sm = nalgebra::DMatrix::<f64>::zeros(SEP, SEP);
        for i in 0..SEP {
            for k in 0..SEP {
                let mut v = a_mm[i * SEP + k];
                for j in 0..b {
                    v -= lmt[i * b + j] * d_t[j] * lmt[k * b + j];
                }
                for j in 0..lb {
                    v -= lmb[j * SEP + i] * d_b[j] * lmb[j * SEP + k];
                }
                sm[(i, k)] = v;
            }
        }
        // Symmetric to rounding; use the mean of both triangles.
        let sm = (&sm + sm.transpose()) * 0.5;
        let s_inv = sm
            .cholesky()
            .ok_or(FactorError {
                what: "track effective (separator)",
                detail: "Schur complement not positive definite".into(),
            })?
            .inverse();
        let s_inv = (0..SEP * SEP).map(|q| s_inv[(q / SEP, q % SEP)]).collect();
        let dual = Dual::new(&top, &bot);
        Ok(SplitSolver {
            s,
            n,
            b,
            top,
            bot,
            lmt,
            lmb,
            lb,
            s_inv,
            d_t,
            d_b,
            dual,
        })
    }

    /// The split point for a track of `n_nodes` nodes: the middle node, or None if the
    /// track is too short for a split to pay.
    pub fn middle_node(n_nodes: usize) -> Option<usize> {
        (n_nodes >= 200).then_some(n_nodes / 2 - 1)
    }

    pub fn n(&self) -> usize {
        self.n
    }

    /// First separator row.
    pub fn s(&self) -> usize {
        self.s
    }

    /// First node of the separator.
    pub fn node(&self) -> usize {
        self.s / DOF_PER_NODE
    }

    /// Rows of L_MB (B rows next to the separator that its solution corrects): the
    /// half-bandwidth.
    pub fn coupled_bottom_rows(&self) -> usize {
        self.lb
    }

    /// Rows of the bottom part.
    fn m(&self) -> usize {
        self.n - self.s - SEP
    }

    /// A streamed solve of the top part, rows `0..s`.
    pub(crate) fn top_streamed<'r>(&'r self, rt: &'r mut [f64]) -> Streamed<'r, DOF_PER_NODE> {
        self.top.streamed::<DOF_PER_NODE>(rt)
    }

    /// A streamed solve of the bottom part, rows `s+SEP..n`, whose right-hand side `rb`
    /// holds them in reverse order (row `n - 1` first).
    pub(crate) fn bottom_streamed<'r>(&'r self, rb: &'r mut [f64]) -> Streamed<'r, DOF_PER_NODE> {
        self.bot.streamed::<DOF_PER_NODE>(rb)
    }

    /// The backward sweep of the bottom part, handing `sink` each unknown under its row
    /// counted from `s + SEP` in order; the rows are then put back in order.
    #[inline(always)]
    pub(crate) fn finish_bottom<S: SolvedRows>(
        &self,
        bot: Streamed<'_, DOF_PER_NODE>,
        sink: &mut S,
    ) {
        let rb = bot.finish_with_rows(&mut ReversedRows::new(sink, self.m()));
        rb.reverse();
    }

    /// L_MT z_T from the forward result of the top part.
    pub fn top_coupling(&self, zt: &[f64]) -> [f64; SEP] {
        let (s, b) = (self.s, self.b);
        let z = &zt[s - b..s];
        std::array::from_fn(|i| {
            let row = &self.lmt[i * b..(i + 1) * b];
            row.iter().zip(z).map(|(l, z)| l * z).sum()
        })
    }

    /// L_MB z_B from the forward result of the bottom part (reversed rows): SEP sums over
    /// its last `lb` rows, in pairs of separator rows.
    pub fn bottom_coupling(&self, zb: &[f64]) -> [f64; SEP] {
        let m = self.m();
        let mut acc = [F2::splat(0.0); SEP / 2];
        for (row, &z) in self.lmb.chunks_exact(SEP).zip(&zb[m - self.lb..m]) {
            let z = F2::splat(z);
            for (k, c) in acc.iter_mut().enumerate() {
                *c = c.add(at(row, 2 * k).mul(z));
            }
        }
        std::array::from_fn(|i| {
            if i % 2 == 0 {
                acc[i / 2].lo()
            } else {
                acc[i / 2].hi()
            }
        })
    }

    /// The separator's unknowns from its right-hand side and both couplings.
    pub fn separator(&self, rm: &[f64], ct: &[f64; SEP], cb: &[f64; SEP]) -> [f64; SEP] {
        let g: [f64; SEP] = std::array::from_fn(|i| rm[i] - ct[i] - cb[i]);
        std::array::from_fn(|i| {
            let row = &self.s_inv[i * SEP..(i + 1) * SEP];
            row.iter().zip(&g).map(|(a, g)| a * g).sum()
        })
    }

    /// Correct the top part's forward result for the separator, z_T -= D_T L_MT^T x_M,
    /// before its backward sweep.
    pub fn correct_top(&self, zt: &mut [f64], xm: &[f64; SEP]) {
        let (s, b) = (self.s, self.b);
        for j in 0..b {
            let c: f64 = (0..SEP).map(|i| self.lmt[i * b + j] * xm[i]).sum();
            zt[s - b + j] -= self.d_t[j] * c;
        }
    }

    /// The same for the bottom part, z_B -= D_B L_MB^T x_M.
    pub fn correct_bottom(&self, zb: &mut [f64], xm: &[f64; SEP]) {
        let x: [F2; SEP / 2] = std::array::from_fn(|k| at(xm, 2 * k));
        let m = self.m();
        let rows = self.lmb.chunks_exact(SEP).zip(&self.d_b);
        for ((row, d), z) in rows.zip(&mut zb[m - self.lb..m]) {
            let mut c = F2::splat(0.0);
            for (k, xk) in x.iter().enumerate() {
                c = c.add(at(row, 2 * k).mul(*xk));
            }
            *z -= d * (c.lo() + c.hi());
        }
    }

    /// Both parts' sweeps side by side in one thread (`band::Dual`), where the machine
    /// can: the same numbers as the parts one after the other.
    pub(crate) fn dual(&self) -> Option<&Dual> {
        self.dual.as_ref()
    }

    /// A one-thread solve with both parts swept side by side (`dual`): `rt`, `rm` and
    /// `rb` hold the right-hand side of the top, separator and bottom rows, the bottom
    /// ones in reverse order (`mass_damping::split_bottom_rhs`). Each pair of top unknowns
    /// goes to `sink_t` and each pair of bottom ones to `sink_b`, under its row counted
    /// from `s + SEP`, as it is final; the separator's unknowns are returned (and left in
    /// `rm`), and `rb` is put back in order. The same numbers as `solve_in_place`.
    pub(crate) fn solve_dual<ST: SolvedRows, SB: SolvedRows>(
        &self,
        dual: &Dual,
        r: [&mut [f64]; 3],
        sink_t: &mut ST,
        sink_b: &mut SB,
    ) -> [f64; SEP] {
        let mut sink_b = ReversedRows::new(sink_b, self.m());
        self.solve_dual_with(dual, r, &mut Both(sink_t, &mut sink_b))
    }

    /// `solve_dual` for a step: the Newmark updates `upd_t` of the top rows and
    /// `upd_b` of the bottom rows (counted from `s + SEP`) done in the backward sweep
    /// with both parts' pairs at once (`newmark::SplitUpdate`). The same numbers as
    /// `solve_dual` with the updates as sinks.
    pub(crate) fn solve_dual_update(
        &self,
        dual: &Dual,
        r: [&mut [f64]; 3],
        upd_t: &mut ProvisionalUpdate<'_>,
        upd_b: &mut ProvisionalUpdate<'_>,
    ) -> [f64; SEP] {
        #[cfg(target_arch = "x86_64")]
        {
            let mut sinks = SplitUpdate::new(dual, upd_t, upd_b, self.m());
            let xm = self.solve_dual_with(dual, r, &mut sinks);
            let [ct, cb] = sinks.finish();
            upd_t.set_check(ct);
            upd_b.set_check(cb);
            xm
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.solve_dual(dual, r, upd_t, upd_b)
    }

    /// The solve of `solve_dual` with the backward sweep's pairs going to `sinks`
    /// (the bottom ones under their reversed row, as the sweep makes them).
    fn solve_dual_with<D: DualSink>(
        &self,
        dual: &Dual,
        [rt, rm, rb]: [&mut [f64]; 3],
        sinks: &mut D,
    ) -> [f64; SEP] {
        dual.forward(&self.top, rt, &self.bot, rb);
        let ct = self.top_coupling(rt);
        let cb = self.bottom_coupling(rb);
        let xm = self.separator(rm, &ct, &cb);
        rm.copy_from_slice(&xm);
        self.correct_top(rt, &xm);
        self.correct_bottom(rb, &xm);
        dual.backward(&self.top, [rt, rb], &self.bot, sinks);
        rb.reverse();
        xm
    }

    /// `solve_in_place` with both parts swept side by side, if the machine can (false:
    /// `r` untouched).
    pub fn solve_in_place_dual(&self, r: &mut [f64]) -> bool {
        let Some(dual) = self.dual() else {
            return false;
        };
        let (rt, rest) = r[..self.n].split_at_mut(self.s);
        let (rm, rb) = rest.split_at_mut(SEP);
        rb.reverse();
        self.solve_dual(dual, [rt, rm, rb], &mut (), &mut ());
        true
    }

    /// Solve A x = r in place, one thread (for tests and set-up).
    pub fn solve_in_place(&self, r: &mut [f64]) {
        let (s, n) = (self.s, self.n);
        let (rt, rest) = r[..n].split_at_mut(s);
        let (rm, rb) = rest.split_at_mut(SEP);
        rb.reverse();
        let mut top = self.top_streamed(rt);
        let mut bot = self.bottom_streamed(rb);
        // Whole vectors pushed as one block each: the forward sweeps over all rows.
        top.forward_done();
        bot.forward_done();
        let ct = self.top_coupling(top.rows());
        let cb = self.bottom_coupling(bot.rows());
        let xm = self.separator(rm, &ct, &cb);
        rm.copy_from_slice(&xm);
        self.correct_top(top.rows_mut(), &xm);
        self.correct_bottom(bot.rows_mut(), &xm);
        top.finish_with(&mut ());
        self.finish_bottom(bot, &mut ());
    }
}

/// Sink for the separator rows of a solve.
pub(crate) fn separator_rows<S: SolvedRows>(xm: &[f64; SEP], sink: &mut S) {
    for i in (0..SEP).step_by(2).rev() {
        sink.pair(i, super::lanes::F2::new(xm[i], xm[i + 1]));
    }
}

/// What the two threads of a split step exchange (`Simulation::with_helper`). Every
/// field is written by one thread and read by the other after the counter that guards
/// it shows the step's number (release / acquire).
pub struct Exchange {
    /// Step posted by the first thread; `STOP` ends the helper.
    go: AtomicUsize,
    /// Step whose bottom coupling L_MB z_B is in `cb`.
    cb_ready: AtomicUsize,
    /// Step whose separator solution is in `xm`.
    xm_ready: AtomicUsize,
    /// Step whose bottom part is finished (`ok`: its accelerations are finite).
    done: AtomicUsize,
    ok: AtomicBool,
    cb: [AtomicU64; SEP],
    xm: [AtomicU64; SEP],
    job: Mutex<Job>,
    /// Step whose contact forces are in `sup` (the helper superposes its rows), and
    /// step whose superposition the helper has finished.
    sup_go: AtomicUsize,
    sup_done: AtomicUsize,
    sup: Mutex<SupJob>,
    /// The helper panicked.
    failed: AtomicBool,
    /// The observer's nodes of the helper's rows (`Observer::hand_over_nodes`), which
    /// the helper records after its part of each step; `nodes_done`: the last step it
    /// has recorded (or had nothing to record).
    nodes: Mutex<Option<Box<dyn NodeObserver>>>,
    has_nodes: AtomicBool,
    nodes_done: AtomicUsize,
    /// The helper is asleep on `wake`, waiting for `go` to change: set when it has spun
    /// for `IDLE_SPIN` without a step (the first thread then does its steps alone,
    /// `Threads::Auto`).
    sleeping: AtomicBool,
    park: Mutex<()>,
    wake: Condvar,
}

/// How long the helper spins for the next step before it sleeps. Between the steps of
/// a two-thread run it waits for the first thread's contact part, tens of microseconds.
const IDLE_SPIN: Duration = Duration::from_micros(200);

/// The contact part of a step for the helper: the columns (read-only until the next
/// step) and copies of the small per-wheel arrays, in buffers kept from step to step.
struct SupJob {
    cols: *const f64,
    n: usize,
    /// The step's time and wheel positions, for the helper's recording.
    time_s: f64,
    wx: Vec<f64>,
    nshape: Vec<[f64; 4]>,
    p: Vec<f64>,
    range: Vec<[(usize, usize); 4]>,
}

// SAFETY: `cols` is only read, between `sup_go` and `sup_done`, while the first thread
// does not write it.
unsafe impl Send for SupJob {}

const STOP: usize = usize::MAX;

/// The state vectors of a step, as raw pointers: each thread makes slices of only the
/// rows it may touch in each phase (see `Simulation::solve_track_two_threads`).
#[derive(Clone, Copy)]
pub(crate) struct Job {
    /// The state in predictor form (`newmark::PredictorState`).
    pub x1: *mut f64,
    pub x2: *mut f64,
    pub r: *mut f64,
    pub n: usize,
    /// The right-hand sides with node pairs side by side where the machine can
    /// (`Simulation::set_paired_sweeps`).
    pub paired: bool,
}

// SAFETY: the pointers are only dereferenced under the phase protocol of `Exchange`,
// which keeps the rows each thread writes disjoint from those the other reads or
// writes at the same time.
unsafe impl Send for Job {}

impl Exchange {
    pub(crate) fn new() -> Self {
        Exchange {
            go: AtomicUsize::new(0),
            cb_ready: AtomicUsize::new(0),
            xm_ready: AtomicUsize::new(0),
            done: AtomicUsize::new(0),
            ok: AtomicBool::new(true),
            cb: std::array::from_fn(|_| AtomicU64::new(0)),
            xm: std::array::from_fn(|_| AtomicU64::new(0)),
            job: Mutex::new(Job {
                x1: std::ptr::null_mut(),
                x2: std::ptr::null_mut(),
                r: std::ptr::null_mut(),
                n: 0,
                paired: false,
            }),
            sup_go: AtomicUsize::new(0),
            sup_done: AtomicUsize::new(0),
            failed: AtomicBool::new(false),
            nodes: Mutex::new(None),
            has_nodes: AtomicBool::new(false),
            nodes_done: AtomicUsize::new(0),
            sleeping: AtomicBool::new(false),
            park: Mutex::new(()),
            wake: Condvar::new(),
            sup: Mutex::new(SupJob {
                cols: std::ptr::null(),
                n: 0,
                time_s: 0.0,
                wx: Vec::new(),
                nshape: Vec::new(),
                p: Vec::new(),
                range: Vec::new(),
            }),
        }
    }

    /// Hand the helper the contact forces of `step` (no allocation once the buffers
    /// have the number of wheels).
    pub(crate) fn post_superposition(
        &self,
        step: usize,
        sup: &Superposition<'_>,
        time_s: f64,
        wx: &[f64],
    ) {
        {
            let mut j = self.sup.lock().unwrap_or_else(|e| e.into_inner());
            j.cols = sup.cols.as_ptr();
            j.n = sup.n;
            j.time_s = time_s;
            j.wx.clear();
            j.wx.extend_from_slice(wx);
            j.nshape.clear();
            j.nshape.extend_from_slice(sup.nshape);
            j.p.clear();
            j.p.extend_from_slice(sup.p);
            j.range.clear();
            j.range.extend_from_slice(sup.range);
        }
        self.sup_go.store(step, Ordering::Release);
    }

    pub(crate) fn superposition_done(&self, step: usize) {
        self.wait_helper(&self.sup_done, step);
    }

    /// Give the helper the observer's nodes of its rows to record.
    pub(crate) fn set_nodes(&self, part: Box<dyn NodeObserver>) {
        *self.nodes.lock().unwrap_or_else(|e| e.into_inner()) = Some(part);
        self.has_nodes.store(true, Ordering::Release);
    }

    /// Take the nodes back (wait for `wait_recorded` first).
    pub(crate) fn take_nodes(&self) -> Option<Box<dyn NodeObserver>> {
        self.has_nodes.store(false, Ordering::Release);
        self.nodes.lock().unwrap_or_else(|e| e.into_inner()).take()
    }

    /// Wait until the helper has recorded step `step` or a later one (0: nothing to
    /// wait for). Panics, like `wait_helper`, if the helper has failed.
    pub(crate) fn wait_recorded(&self, step: usize) {
        if step > 0 {
            let c = &self.nodes_done;
            spin_until(|| c.load(Ordering::Acquire) >= step || self.failed.load(Ordering::Acquire));
            assert!(
                c.load(Ordering::Acquire) >= step,
                "the solver's helper thread failed"
            );
        }
    }

    /// Record the handed-over nodes on this thread (a step done without the helper).
    pub(crate) fn record_here(&self, view: &NodeView<'_>) {
        if self.has_nodes.load(Ordering::Acquire) {
            if let Some(part) = self
                .nodes
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .as_mut()
            {
                part.observe_nodes(view);
            }
        }
    }

    /// The first thread's wait for the helper: panics (with the helper's panic then
    /// reported by the scope) rather than waiting forever if the helper has failed.
    fn wait_helper(&self, c: &AtomicUsize, v: usize) {
        spin_until(|| c.load(Ordering::Acquire) == v || self.failed.load(Ordering::Acquire));
        assert!(
            c.load(Ordering::Acquire) == v,
            "the solver's helper thread failed"
        );
    }

    pub(crate) fn post(&self, step: usize, job: Job) {
        *self.job.lock().unwrap_or_else(|e| e.into_inner()) = job;
        self.set_go(step);
    }

    pub(crate) fn stop(&self) {
        self.set_go(STOP);
    }

    /// Publish `go` and wake the helper if it sleeps. Both sides use sequentially
    /// consistent order on `go` and `sleeping`, so either the helper sees the new `go`
    /// before it sleeps or this thread sees it asleep and wakes it.
    fn set_go(&self, v: usize) {
        self.go.store(v, Ordering::SeqCst);
        if self.sleeping.load(Ordering::SeqCst) {
            let _g = self.park.lock().unwrap_or_else(|e| e.into_inner());
            self.wake.notify_one();
        }
    }

    /// The helper's wait for the next step: spin for `IDLE_SPIN`, then sleep until
    /// `set_go`. Returns the new value of `go`.
    fn wait_go(&self, last: usize) -> usize {
        let t = Instant::now();
        let mut spins = 0u32;
        loop {
            let x = self.go.load(Ordering::Acquire);
            if x != last {
                return x;
            }
            spins = spins.wrapping_add(1);
            if !spins.is_multiple_of(1024) {
                std::hint::spin_loop();
                continue;
            }
            if t.elapsed() < IDLE_SPIN {
                if spins.is_multiple_of(4096) {
                    std::thread::yield_now();
                }
                continue;
            }
            let g = self.park.lock().unwrap_or_else(|e| e.into_inner());
            self.sleeping.store(true, Ordering::SeqCst);
            let g = self
                .wake
                .wait_while(g, |_| self.go.load(Ordering::SeqCst) == last)
                .unwrap_or_else(|e| e.into_inner());
            self.sleeping.store(false, Ordering::SeqCst);
            drop(g);
            return self.go.load(Ordering::Acquire);
        }
    }

    pub(crate) fn publish_separator(&self, step: usize, xm: &[f64; SEP]) {
        for (a, x) in self.xm.iter().zip(xm) {
            a.store(x.to_bits(), Ordering::Relaxed);
        }
        self.xm_ready.store(step, Ordering::Release);
    }

    pub(crate) fn bottom_coupling(&self, step: usize) -> [f64; SEP] {
        self.wait_helper(&self.cb_ready, step);
        std::array::from_fn(|i| f64::from_bits(self.cb[i].load(Ordering::Relaxed)))
    }

    /// Wait for the bottom part; whether its accelerations are finite.
    pub(crate) fn bottom_done(&self, step: usize) -> bool {
        self.wait_helper(&self.done, step);
        self.ok.load(Ordering::Relaxed)
    }
}

/// Spin until `done()`; yield now and then so that an oversubscribed machine does not
/// starve the other thread.
fn spin_until(mut done: impl FnMut() -> bool) {
    let mut spins = 0u32;
    while !done() {
        spins = spins.wrapping_add(1);
        if spins.is_multiple_of(4096) {
            std::thread::yield_now();
        } else {
            std::hint::spin_loop();
        }
    }
}

/// The second thread of a two-thread run: the bottom part of every posted step, until
/// stopped.
pub(crate) fn helper(tr: &TrackModel, sp: &SplitSolver, nm: Newmark, ex: &Exchange) {
    // Should this thread panic, the first one must not wait for it forever.
    struct Failed<'e>(&'e Exchange);
    impl Drop for Failed<'_> {
        fn drop(&mut self) {
            if std::thread::panicking() {
                self.0.failed.store(true, Ordering::Release);
            }
        }
    }
    let _failed = Failed(ex);
    let mut last = 0;
    loop {
        let step = ex.wait_go(last);
        if step == STOP {
            return;
        }
        last = step;
        let job = *ex.job.lock().unwrap_or_else(|e| e.into_inner());
        let n = job.n;
        let lo = (sp.node() + 1) * DOF_PER_NODE;
        let sb = sp.s() + SEP;
        // SAFETY: rows sb..n of r belong to this thread for the whole step; during the
        // forward phase nobody writes x1 or x2 (the first thread writes its rows before
        // sb only after `cb_ready`, once this phase is over).
        let rb = unsafe { std::slice::from_raw_parts_mut(job.r.add(sb), n - sb) };
        let mut bot = {
            let (x1, x2) = unsafe {
                (
                    std::slice::from_raw_parts(job.x1.add(lo) as *const f64, n - lo),
                    std::slice::from_raw_parts(job.x2.add(lo) as *const f64, n - lo),
                )
            };
            super::mass_damping::split_bottom_forward(
                tr,
                [x1, x2],
                sp,
                rb,
                sp.dual().filter(|_| job.paired),
            )
        };
        let cb = sp.bottom_coupling(bot.rows());
        for (a, x) in ex.cb.iter().zip(&cb) {
            a.store(x.to_bits(), Ordering::Relaxed);
        }
        ex.cb_ready.store(step, Ordering::Release);
        if !wait_for_or_stop(&ex.xm_ready, step, &ex.go) {
            return;
        }
        let xm: [f64; SEP] =
            std::array::from_fn(|i| f64::from_bits(ex.xm[i].load(Ordering::Relaxed)));
        sp.correct_bottom(bot.rows_mut(), &xm);
        // SAFETY: rows sb..n of x1 and x2 are this thread's until `done`.
        let (x1, x2) = unsafe {
            (
                std::slice::from_raw_parts_mut(job.x1.add(sb), n - sb),
                std::slice::from_raw_parts_mut(job.x2.add(sb), n - sb),
            )
        };
        let mut update = nm.provisional_update(x1, x2);
        sp.finish_bottom(bot, &mut update);
        ex.ok.store(update.finite(), Ordering::Relaxed);
        ex.done.store(step, Ordering::Release);
        // The contact forces' part on the bottom rows, unless the step failed after
        // the solve (the first thread then stops the helper instead).
        if !wait_for_or_stop(&ex.sup_go, step, &ex.go) {
            return;
        }
        {
            let j = ex.sup.lock().unwrap_or_else(|e| e.into_inner());
            let j = &*j;
            // SAFETY: the columns are not written between `sup_go` and `sup_done`; rows
            // sb..n of r, x1 and x2 are this thread's until `sup_done`.
            let cols = unsafe { std::slice::from_raw_parts(j.cols, j.nshape.len() * 4 * j.n) };
            let (r, x1, x2) = unsafe {
                (
                    std::slice::from_raw_parts_mut(job.r.add(sb), n - sb),
                    std::slice::from_raw_parts_mut(job.x1.add(sb), n - sb),
                    std::slice::from_raw_parts_mut(job.x2.add(sb), n - sb),
                )
            };
            let sup = Superposition {
                n: j.n,
                cols,
                nshape: &j.nshape,
                p: &j.p,
                range: &j.range,
            };
            sup.apply(nm, sb..n, r, x1, x2);
            ex.sup_done.store(step, Ordering::Release);
            // The observer's nodes of this thread's rows, while the first thread goes
            // on to record its own and to start the next step.
            if ex.has_nodes.load(Ordering::Acquire) {
                let mut g = ex.nodes.lock().unwrap_or_else(|e| e.into_inner());
                if let Some(part) = g.as_mut() {
                    // SAFETY: until this thread posts the next step's `cb_ready`, nobody
                    // writes this step's displacement (r) or x1 and x2: the first thread
                    // only reads them (its next forward sweep writes the other
                    // displacement buffer).
                    let (u, x1, x2) = unsafe {
                        (
                            std::slice::from_raw_parts(job.r as *const f64, n),
                            std::slice::from_raw_parts(job.x1 as *const f64, n),
                            std::slice::from_raw_parts(job.x2 as *const f64, n),
                        )
                    };
                    let view = NodeView {
                        step,
                        time_s: j.time_s,
                        u,
                        track: PredictorState::new(&nm, u, x1, x2),
                        wheel_x_m: &j.wx,
                        contact_force_n: &j.p,
                    };
                    part.observe_nodes(&view);
                }
            }
            ex.nodes_done.store(step, Ordering::Release);
        }
    }
}

/// Wait until `c` holds `v` (true) or `stop` holds `STOP` (false).
fn wait_for_or_stop(c: &AtomicUsize, v: usize, stop: &AtomicUsize) -> bool {
    spin_until(|| c.load(Ordering::Acquire) == v || stop.load(Ordering::Acquire) == STOP);
    c.load(Ordering::Acquire) == v
}
