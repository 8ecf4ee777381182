//! The coupled train–track analysis: static state, then Newmark steps with the
//! wheel–rail forces iterated to convergence in every step.
//!
//! # How a step is solved
//! The track is linear, so its new displacement is `u = u0 + sum_k P_k w_k`, where
//! `u0 = K_eff^-1 r` is the response to the known part of the right-hand side and
//! `w_k = K_eff^-1 N_k` the response to a unit force at wheel k's contact point
//! (`N_k`: the Hermite shape functions of the rail element under the wheel). `w_k` is a
//! combination of the four columns of `K_eff^-1` for that element's rail DOFs; they are
//! solved once when the wheel enters the element and kept in the workspace (a wheel
//! stays 30–150 steps in one element). Each vehicle is solved the same way with its
//! own (dense, 10x10) effective matrix. The wheel–rail forces then satisfy a small
//! nonlinear system, `P = h(d0 - A P)` with `h` the Hertz law and `A` the combined
//! vehicle, track and element-interior flexibility, which Newton's method solves to the
//! requested tolerance. One back-substitution a step, no allocation in the loop.

use std::sync::atomic::{AtomicBool, Ordering};

use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use nalgebra::DMatrix;

use std::sync::Arc;

use super::band::{BandCholesky, Dual};
use super::mass_damping;
use super::newmark::{Newmark, PredictorState};
use super::sparse_cholesky::FactorError;
use super::split::{helper, separator_rows, Exchange, Job, SplitSolver, SEP};
use crate::contact::Hertz;
use crate::irregularity::wheel_flat::WheelFlat;
use crate::irregularity::Profile;
use crate::track::TrackModel;
use crate::vehicle::Consist;

/// Everything the analysis needs, already assembled.
pub struct CoupledModel<'a> {
    pub track: &'a TrackModel,
    pub consist: &'a Consist,
    pub hertz: Hertz,
    pub profile: &'a Profile,
    /// Flats on the wheels (`irregularity::wheel_flat`), each added to the
    /// irregularity under its own wheel.
    pub wheel_flats: &'a [WheelFlat],
    pub speed_m_s: f64,
    /// Reference point (car body centre) of the leading vehicle at t = 0.
    pub lead_start_m: f64,
}

#[derive(Clone, Copy, Debug)]
pub struct RunConfig {
    pub dt: f64,
    pub steps: usize,
    /// Relative tolerance on the contact forces (max |dP| / static wheel load).
    pub contact_tolerance: f64,
    pub contact_max_iterations: usize,
    pub static_tolerance: f64,
}

#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    #[error(transparent)]
    Factor(#[from] FactorError),
    #[error("static state did not converge in {iterations} Newton iterations (last force change {change:.3e} of the wheel load); the train may not rest on the track")]
    StaticNotConverged { iterations: usize, change: f64 },
    #[error("contact forces did not converge at step {step} (t = {time_s:.6} s) under wheel {wheel} after {iterations} iterations (last relative change {change:.3e}); reduce run.time_step_s")]
    ContactNotConverged {
        step: usize,
        time_s: f64,
        wheel: usize,
        iterations: usize,
        change: f64,
    },
    #[error(
        "non-finite value at step {step} (t = {time_s:.6} s) in {what}; the integration diverged"
    )]
    NonFinite {
        step: usize,
        time_s: f64,
        what: String,
    },
    #[error(
        "wheel {wheel} left the track at step {step} (x = {x_m:.3} m, track is 0..{length_m} m)"
    )]
    OffTrack {
        step: usize,
        wheel: usize,
        x_m: f64,
        length_m: f64,
    },
    #[error("interrupted at step {step} (t = {time_s:.6} s)")]
    Interrupted { step: usize, time_s: f64 },
}

/// The static state at t = 0.
#[derive(Clone, Debug)]
pub struct StaticState {
    pub u: Vec<f64>,
    /// Vehicle DOFs, vehicle after vehicle.
    pub q: Vec<f64>,
    pub wheel_load_n: Vec<f64>,
    /// Rail displacement at each contact point (m, down positive).
    pub rail_displacement_m: Vec<f64>,
    pub iterations: usize,
}

/// What an observer sees after each step: the part a `NodeObserver` sees (`nodes`,
/// whose fields `s.u`, `s.track`, ... reach through `Deref`), the vehicles and the
/// contact.
pub struct StepView<'a> {
    pub nodes: NodeView<'a>,
    pub q: &'a [f64],
    pub qd: &'a [f64],
    pub qdd: &'a [f64],
    /// Rail displacement at each contact point, element interior included.
    pub rail_contact_m: &'a [f64],
    pub irregularity_m: &'a [f64],
    pub contact_iterations: usize,
}

pub trait Observer {
    fn observe(&mut self, s: &StepView<'_>);
    /// Hand the recording of the track nodes from `first` on to a `NodeObserver`, which
    /// the simulation runs on the thread that owns those nodes' rows in a two-thread run
    /// (so that no state moves between the cores' caches to be recorded); `observe` then
    /// leaves those nodes out until `take_back_nodes`. None (the default): `observe`
    /// records every node.
    fn hand_over_nodes(&mut self, _first: usize) -> Option<Box<dyn NodeObserver>> {
        None
    }
    /// Merge back what `hand_over_nodes` gave out; `observe` records every node again.
    fn take_back_nodes(&mut self, _part: Box<dyn NodeObserver>) {}
}

/// What a `NodeObserver` sees after each step: the track's state and the wheels.
#[derive(Clone, Copy)]
pub struct NodeView<'a> {
    pub step: usize,
    pub time_s: f64,
    pub u: &'a [f64],
    /// The track's velocities and accelerations (`PredictorState::velocity`,
    /// `acceleration`), and its state as the simulation keeps it.
    pub track: PredictorState<'a>,
    pub wheel_x_m: &'a [f64],
    pub contact_force_n: &'a [f64],
}

impl<'a> std::ops::Deref for StepView<'a> {
    type Target = NodeView<'a>;
    fn deref(&self) -> &NodeView<'a> {
        &self.nodes
    }
}

/// The node-wise part of an observer (`Observer::hand_over_nodes`): it owns what it
/// records, so it can run on the solver's second thread.
pub trait NodeObserver: Send + std::any::Any {
    fn observe_nodes(&mut self, s: &NodeView<'_>);
    /// For `take_back_nodes`, to recover the concrete type.
    fn into_any(self: Box<Self>) -> Box<dyn std::any::Any>;
}

struct WheelInfo {
    vehicle: usize,
    dof: usize, // global vehicle DOF index
    offset_m: f64,
}

fn wheels_of(consist: &Consist) -> Vec<WheelInfo> {
    let nv = consist.vehicle.ndof();
    consist
        .wheel_offsets()
        .into_iter()
        .map(|(v, w, off)| WheelInfo {
            vehicle: v,
            dof: v * nv + consist.vehicle.wheels[w].dof,
            offset_m: off,
        })
        .collect()
}

/// Mean static wheel load (N), the scale of the contact tolerance.
pub fn mean_wheel_load(consist: &Consist) -> f64 {
    consist.total_weight_n() / (consist.count * consist.vehicle.wheels.len()) as f64
}

impl<'a> CoupledModel<'a> {
    fn wheel_x(&self, w: &WheelInfo, t: f64) -> f64 {
        self.lead_start_m + w.offset_m + self.speed_m_s * t
    }

    /// The irregularity under wheel `j` at `x`: the rail's profile and the wheel's flats.
    #[inline]
    fn irregularity_m(&self, j: usize, x: f64) -> f64 {
        let z = self.profile.eval(x);
        if self.wheel_flats.is_empty() {
            return z;
        }
        self.wheel_flats
            .iter()
            .filter(|f| f.wheel == j)
            .fold(z, |z, f| z + f.drop_m(x))
    }

    /// Nonlinear static equilibrium of train and track under gravity and the
    /// irregularity under the wheels, by Newton's method on all DOFs.
    pub fn static_state(&self, tol: f64) -> Result<StaticState, AnalysisError> {
        let tr = self.track;
        let n = tr.ndof();
        let ntot = n + self.consist.count * self.consist.vehicle.ndof();
        let wheels = wheels_of(self.consist);
        let pref = mean_wheel_load(self.consist);
        let mut fixed = vec![false; n];
        for &d in &tr.constrained {
            fixed[d] = true;
        }
        let geo = self.contact_geometry(&wheels, &fixed);
        let base = self.base_triplets();
        let mut x = vec![0.0; ntot];
        let mut p: Vec<f64> = vec![0.0; wheels.len()];
        let mut iterations = 0;
        let mut last_change = f64::INFINITY;
        for it in 0..60 {
            iterations = it + 1;
            let (pc, kt) = self.static_contact(it, &x, &p, &geo, &wheels);
            if it > 0 {
                last_change = pc
                    .iter()
                    .zip(&p)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
                    / pref;
            }
            p.copy_from_slice(&pc);
            let r = self.static_residual(&x, &fixed, &geo, &wheels, &pc);
            if it > 1 && last_change < tol {
                break;
            }
            let dx = tangent_solve(&base, &geo, &wheels, &kt, &r, n, ntot)?;
            for i in 0..ntot {
                x[i] += dx[i];
            }
            if !x.iter().all(|v| v.is_finite()) {
                return Err(AnalysisError::NonFinite {
                    step: 0,
                    time_s: 0.0,
                    what: "static state".into(),
                });
            }
        }
        if last_change.is_nan() || last_change >= tol {
            return Err(AnalysisError::StaticNotConverged {
                iterations,
                change: last_change,
            });
        }
        let u = x[..n].to_vec();
        let rail: Vec<f64> = geo
            .iter()
            .zip(&p)
            .map(|((dofs, nn, floc, _), pj)| {
                (0..4).map(|a| nn[a] * u[dofs[a]]).sum::<f64>() + floc * pj
            })
            .collect();
        Ok(StaticState {
            u,
            q: x[n..].to_vec(),
            wheel_load_n: p,
            rail_displacement_m: rail,
            iterations,
        })
    }

    /// Where each wheel meets the rail at t = 0: the rail element's DOFs, their shape
    /// function values (zero on a constrained DOF), the rail's local flexibility there,
    /// and the irregularity under the wheel.
    fn contact_geometry(&self, wheels: &[WheelInfo], fixed: &[bool]) -> Vec<StaticContact> {
        let tr = self.track;
        let rail = tr.spec.rail;
        wheels
            .iter()
            .enumerate()
            .map(|(j, w)| {
                let x = self.wheel_x(w, 0.0);
                let (e, xi) = tr.locate(x);
                let mut nn = rail.shape(xi, tr.h);
                let dofs = tr.rail_dofs(e);
                for a in 0..4 {
                    if fixed[dofs[a]] {
                        nn[a] = 0.0;
                    }
                }
                (
                    dofs,
                    nn,
                    rail.point_flexibility(tr.h, xi * tr.h),
                    self.irregularity_m(j, x),
                )
            })
            .collect()
    }

    /// The track's and the vehicles' stiffness as upper triplets (the static tangent
    /// without contact).
    fn base_triplets(&self) -> Vec<Triplet<usize, usize, f64>> {
        let tr = self.track;
        let n = tr.ndof();
        let veh = &self.consist.vehicle;
        let (nvd, nv) = (veh.ndof(), self.consist.count);
        let mut base: Vec<Triplet<usize, usize, f64>> = Vec::new();
        let m = &tr.matrices;
        for i in 0..n {
            for p in m.row_ptr[i]..m.row_ptr[i + 1] {
                let j = m.col[p] as usize;
                if i <= j {
                    base.push(Triplet::new(i, j, m.k[p]));
                }
            }
        }
        for v in 0..nv {
            for i in 0..nvd {
                for j in i..nvd {
                    let kij = veh.stiffness[(i, j)];
                    if kij != 0.0 || i == j {
                        base.push(Triplet::new(n + v * nvd + i, n + v * nvd + j, kij));
                    }
                }
            }
        }
        base
    }

    /// Each wheel's contact force and tangent stiffness at the state `x`; `p` the forces
    /// of the last iteration.
    fn static_contact(
        &self,
        it: usize,
        x: &[f64],
        p: &[f64],
        geo: &[StaticContact],
        wheels: &[WheelInfo],
    ) -> (Vec<f64>, Vec<f64>) {
        let n = self.track.ndof();
        let pref = mean_wheel_load(self.consist);
        let dref = self.hertz.compression(pref);
        let kref = self.hertz.linear_stiffness(pref);
        // Contact force and tangent for the current state. First pass: linearised
        // about the reference load (gives a good start from x = 0).
        let mut kt = vec![0.0; wheels.len()];
        let mut pc = vec![0.0; wheels.len()];
        for (j, w) in wheels.iter().enumerate() {
            let (dofs, nn, floc, z0) = &geo[j];
            let zr: f64 = (0..4).map(|a| nn[a] * x[dofs[a]]).sum();
            let big = x[n + w.dof] - zr - z0;
            if it == 0 {
                pc[j] = pref + kref * (big - dref - floc * pref);
                kt[j] = kref / (1.0 + kref * floc);
            } else {
                // P = h(big - floc P): scalar Newton, monotone.
                let mut pj = p[j].max(0.0);
                for _ in 0..100 {
                    let d = big - floc * pj;
                    let f = pj - self.hertz.force(d);
                    let df = 1.0 + self.hertz.tangent(d) * floc;
                    let dp = f / df;
                    pj = (pj - dp).max(0.0);
                    if dp.abs() <= 1e-14 * pref {
                        break;
                    }
                }
                pc[j] = pj;
                let ht = self.hertz.tangent(big - floc * pj);
                // Keep the tangent positive so the vehicle is never a free body.
                kt[j] = (ht / (1.0 + ht * floc)).max(1e-6 * kref);
            }
        }
        (pc, kt)
    }

    /// The residual F - K x - the contact terms at the state `x` (zero on the
    /// constrained DOFs).
    fn static_residual(
        &self,
        x: &[f64],
        fixed: &[bool],
        geo: &[StaticContact],
        wheels: &[WheelInfo],
        pc: &[f64],
    ) -> Vec<f64> {
        let n = self.track.ndof();
        let m = &self.track.matrices;
        let veh = &self.consist.vehicle;
        let (nvd, nv) = (veh.ndof(), self.consist.count);
        let ntot = n + nv * nvd;
        let mut r = vec![0.0; ntot];
        let mut kx = vec![0.0; n];
        m.mul(crate::track::pattern::Which::K, &x[..n], &mut kx);
        for i in 0..n {
            r[i] = if fixed[i] { 0.0 } else { -kx[i] };
        }
        for v in 0..nv {
            for i in 0..nvd {
                let mut s = veh.gravity[i];
                for jj in 0..nvd {
                    s -= veh.stiffness[(i, jj)] * x[n + v * nvd + jj];
                }
                r[n + v * nvd + i] = s;
            }
        }
        for (j, w) in wheels.iter().enumerate() {
            let (dofs, nn, _, _) = &geo[j];
            r[n + w.dof] -= pc[j];
            for a in 0..4 {
                r[dofs[a]] += nn[a] * pc[j];
            }
        }
        r
    }
}

/// A wheel's contact at the static state: the rail element's DOFs, their shape function
/// values, the rail's local flexibility and the irregularity under the wheel.
type StaticContact = ([usize; 4], [f64; 4], f64, f64);

/// Newton's step of the static state: K_T dx = r, K_T the base stiffness with each
/// wheel's contact tangent kt (e_w - N)(e_w - N)^T added, by faer's sparse Cholesky.
fn tangent_solve(
    base: &[Triplet<usize, usize, f64>],
    geo: &[StaticContact],
    wheels: &[WheelInfo],
    kt: &[f64],
    r: &[f64],
    n: usize,
    ntot: usize,
) -> Result<faer::Col<f64>, AnalysisError> {
    let mut trip = base.to_vec();
    for (j, w) in wheels.iter().enumerate() {
        let (dofs, nn, _, _) = &geo[j];
        // kt (e_w - N)(e_w - N)^T, upper part.
        let mut idx: Vec<(usize, f64)> = vec![(n + w.dof, 1.0)];
        for a in 0..4 {
            idx.push((dofs[a], -nn[a]));
        }
        for &(i1, c1) in &idx {
            for &(i2, c2) in &idx {
                if i1 <= i2 {
                    trip.push(Triplet::new(i1, i2, kt[j] * c1 * c2));
                }
            }
        }
    }
    let kmat =
        SparseColMat::<usize, f64>::try_new_from_triplets(ntot, ntot, &trip).map_err(|e| {
            FactorError {
                what: "static",
                detail: format!("{e:?}"),
            }
        })?;
    let llt = kmat
        .sp_cholesky(faer::Side::Upper)
        .map_err(|e| FactorError {
            what: "static tangent",
            detail: format!("{e:?}"),
        })?;
    let rhs = faer::Col::<f64>::from_fn(ntot, |i| r[i]);
    let dx = llt.solve(&rhs);
    Ok(dx)
}

/// A vector whose data starts at a chosen address modulo 4096 bytes. The step streams
/// the state vectors while it writes r, node by node: if two of them started at nearly the same
/// address modulo 4 KiB, each load would look to the processor as if it depended on the
/// store just before it ("4K aliasing") and wait for it. Where the allocator puts them is
/// a matter of chance (in one build it made the run 8 % slower while the benchmark, with
/// another layout, was faster); staggering them by a quarter of 4 KiB takes chance out
/// of it (docs/performance.md).
struct Staggered {
    data: Vec<f64>,
    off: usize,
    n: usize,
}

impl Staggered {
    /// `init` placed `quarter` quarters of 4 KiB from a 4 KiB boundary.
    fn new(init: &[f64], quarter: usize) -> Self {
        let n = init.len();
        let mut data = vec![0.0; n + 512];
        let addr = data.as_ptr() as usize;
        let want = (quarter % 4) * 1024;
        let off = ((want + 4096 - addr % 4096) % 4096) / std::mem::size_of::<f64>();
        data[off..off + n].copy_from_slice(init);
        Staggered { data, off, n }
    }

    fn zeros(n: usize, quarter: usize) -> Self {
        Self::new(&vec![0.0; n], quarter)
    }
}

impl std::ops::Deref for Staggered {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.data[self.off..self.off + self.n]
    }
}

impl std::ops::DerefMut for Staggered {
    fn deref_mut(&mut self) -> &mut [f64] {
        &mut self.data[self.off..self.off + self.n]
    }
}

/// All memory the time loop needs, sized before the loop.
struct Workspace {
    // track
    u: Staggered,
    /// The velocity and acceleration in predictor form (`newmark::PredictorState`):
    /// x2 = a1 u + v, x1 = a0 u + a2 v + a.
    x2: Staggered,
    x1: Staggered,
    r: Staggered,
    fixed: Vec<bool>,
    cols: Vec<f64>, // nw * 4 * n: columns of K_eff^-1 per wheel
    col_elem: Vec<usize>,
    /// Per wheel and column: index range outside which the column is below 1e-18 of its peak.
    col_range: Vec<[(usize, usize); 4]>,
    // vehicles
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    q0: Vec<f64>,
    qold: Vec<f64>,
    // contact
    wx: Vec<f64>,
    welem: Vec<usize>,
    nshape: Vec<[f64; 4]>,
    floc: Vec<f64>,
    z0: Vec<f64>,
    p: Vec<f64>,
    d0: Vec<f64>,
    amat: Vec<f64>,
    jmat: Vec<f64>,
    g: Vec<f64>,
    rail_c: Vec<f64>,
}

/// A running simulation.
pub struct Simulation<'a> {
    model: &'a CoupledModel<'a>,
    cfg: RunConfig,
    nm: Newmark,
    factor: BandCholesky,
    /// The same matrix split in two parts (`analysis::split`), built by `enable_split`
    /// for every track long enough. Once present every step uses it, on one thread or
    /// two, with the same numbers; `factor` then serves the influence columns.
    split: Option<Arc<SplitSolver>>,
    veh_inv: DMatrix<f64>,
    wheels: Vec<WheelInfo>,
    ws: Workspace,
    step: usize,
    pref: f64,
    /// Contact iterations, summed and max.
    pub iterations_total: u64,
    pub iterations_max: usize,
    /// Back-substitutions spent on influence columns (for the performance report).
    pub column_solves: u64,
    /// Steps whose split solve had its bottom part on the second thread.
    pub two_thread_steps: u64,
    /// The last step done with the helper (0: none).
    helper_step: usize,
    /// One-thread split steps sweep both parts side by side (`set_paired_sweeps`).
    paired_sweeps: bool,
}

/// How the time loop uses the machine's cores.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Threads {
    /// One thread.
    One,
    /// The split solve (`analysis::split`) with its bottom part on a second thread in
    /// every step.
    Two,
    /// The split solve, its bottom part on a second thread while that is measured to be
    /// faster than doing it on this one (`Adapt`), and on this one otherwise: the
    /// numbers of `Two`, bit for bit, however the steps were shared. On a machine with one
    /// core, every step on this thread.
    Auto,
}

/// The choice of `Threads::Auto`, remade every `window` steps from the measured time a
/// step in each mode: the faster mode runs, and every `probe_every`-th window the other
/// one for two windows, of which the faster counts, so that a change of the machine's
/// load (a neighbour taking the second core, or leaving it) is noticed. A probe that
/// finds the other mode more than a fifth slower doubles the interval to the next one,
/// up to eight times `probe_every`.
#[derive(Clone, Copy, Debug)]
pub struct Adapt {
    pub window: usize,
    pub probe_every: usize,
}

impl Default for Adapt {
    /// 512 steps (about 50 ms of the reference run) a window, the slower mode every
    /// 16th: at most a sixteenth of the run in the slower mode.
    fn default() -> Self {
        Adapt {
            window: 512,
            probe_every: 16,
        }
    }
}

impl<'a> Simulation<'a> {
    pub fn new(
        model: &'a CoupledModel<'a>,
        cfg: RunConfig,
        st: &StaticState,
    ) -> Result<Self, AnalysisError> {
        let tr = model.track;
        let n = tr.ndof();
        let nm = Newmark::average_acceleration(cfg.dt);
        let factor = BandCholesky::new(&tr.matrices, 1.0, nm.a0, nm.a1, "track effective")?;
        let veh = &model.consist.vehicle;
        if veh.ndof() > 32 {
            return Err(AnalysisError::Factor(FactorError {
                what: "vehicle",
                detail: format!("{} DOF; at most 32 are supported", veh.ndof()),
            }));
        }
        let kv = &veh.stiffness + &veh.mass * nm.a0 + &veh.damping * nm.a1;
        let veh_inv = kv
            .clone()
            .cholesky()
            .ok_or(FactorError {
                what: "vehicle effective",
                detail: "not positive definite".into(),
            })?
            .inverse();
        let wheels = wheels_of(model.consist);
        let nw = wheels.len();
        let nvt = veh.ndof() * model.consist.count;
        let mut fixed = vec![false; n];
        for &d in &tr.constrained {
            fixed[d] = true;
        }
        // At rest: v = a = 0.
        let (x1, x2): (Vec<f64>, Vec<f64>) =
            st.u.iter().map(|&u| nm.to_predictors(u, 0.0, 0.0)).unzip();
        let ws = Workspace {
            u: Staggered::new(&st.u, 0),
            x2: Staggered::new(&x2, 1),
            x1: Staggered::new(&x1, 2),
            r: Staggered::zeros(n, 3),
            fixed,
            cols: vec![0.0; nw * 4 * n],
            col_elem: vec![usize::MAX; nw],
            col_range: vec![[(0, 0); 4]; nw],
            q: st.q.clone(),
            qd: vec![0.0; nvt],
            qdd: vec![0.0; nvt],
            q0: vec![0.0; nvt],
            qold: vec![0.0; nvt],
            wx: vec![0.0; nw],
            welem: vec![0; nw],
            nshape: vec![[0.0; 4]; nw],
            floc: vec![0.0; nw],
            z0: vec![0.0; nw],
            p: st.wheel_load_n.clone(),
            d0: vec![0.0; nw],
            amat: vec![0.0; nw * nw],
            jmat: vec![0.0; nw * nw],
            g: vec![0.0; nw],
            rail_c: st.rail_displacement_m.clone(),
        };
        let pref = mean_wheel_load(model.consist);
        let mut sim = Simulation {
            model,
            cfg,
            nm,
            factor,
            split: None,
            paired_sweeps: true,
            veh_inv,
            wheels,
            ws,
            step: 0,
            pref,
            iterations_total: 0,
            iterations_max: 0,
            column_solves: 0,
            two_thread_steps: 0,
            helper_step: 0,
        };
        // The track in two parts whenever it is long enough, on one thread or two: the
        // numbers then do not depend on the threads. On one thread the split solve costs
        // what the one-piece solve does (docs/performance.md).
        sim.enable_split();
        Ok(sim)
    }

    pub fn ndof(&self) -> usize {
        self.model.track.ndof()
    }

    /// One back-substitution of the factored effective matrix on the workspace's
    /// right-hand-side buffer (for the benchmark that compares a step with it).
    pub fn bench_back_substitution(&mut self) {
        self.factor.solve_in_place(&mut self.ws.r);
    }

    /// One back-substitution of the split factor (`analysis::split`) on one thread,
    /// its two parts one after the other or, with `side_by_side` and where the machine
    /// can, both at once (`band::Dual`). Benchmark of the sweeps a one-thread step does.
    pub fn bench_split_back_substitution(&mut self, side_by_side: bool) {
        self.enable_split();
        if let Some(sp) = &self.split {
            if !(side_by_side && sp.solve_in_place_dual(&mut self.ws.r)) {
                sp.solve_in_place(&mut self.ws.r);
            }
        }
    }

    /// The right-hand sides of a one-thread split step (`analysis::split`): top and
    /// bottom part one after the other or, with `side_by_side` and where the machine
    /// can, their nodes side by side in one AVX register (benchmark).
    #[doc(hidden)]
    pub fn bench_split_rhs(&mut self, side_by_side: bool) {
        self.enable_split();
        let Some(sp) = self.split.clone() else {
            return;
        };
        let tr = self.model.track;
        let ws = &mut self.ws;
        let (s, n) = (sp.s(), sp.n());
        let (rt, rest) = ws.r[..n].split_at_mut(s);
        let (rm, rb) = rest.split_at_mut(SEP);
        match sp.dual() {
            Some(dual) if side_by_side => {
                mass_damping::split_rhs_dual(tr, [&ws.x1, &ws.x2], &sp, [rt, rm, rb], dual)
            }
            _ => {
                mass_damping::split_top_rhs(tr, [&ws.x1, &ws.x2], &sp, rt, rm);
                let lo = (sp.node() + 1) * crate::track::DOF_PER_NODE;
                mass_damping::split_bottom_rhs(tr, [&ws.x1[lo..], &ws.x2[lo..]], &sp, rb, None);
            }
        }
    }

    /// The same with the row-by-row sweeps (benchmark of the node-by-node ones).
    #[doc(hidden)]
    pub fn bench_back_substitution_rowwise(&mut self) {
        self.factor.solve_rowwise(&mut self.ws.r);
    }

    /// The Newmark right-hand side product M x1 + C x2 alone (benchmark).
    pub fn bench_rhs_product(&mut self) {
        let ws = &mut self.ws;
        mass_damping::apply(self.model.track, &ws.x1, &ws.x2, &mut ws.r);
    }

    /// The right-hand side and its solve, fused (`fused`) as in the step or one after
    /// the other (benchmark).
    #[doc(hidden)]
    pub fn bench_rhs_solve(&mut self, fused: bool) {
        let ws = &mut self.ws;
        let tr = self.model.track;
        if fused {
            mass_damping::newmark_rhs_solve(tr, &ws.x1, &ws.x2, &self.factor, &mut ws.r);
        } else {
            mass_damping::apply(tr, &ws.x1, &ws.x2, &mut ws.r);
            self.factor.solve_in_place(&mut ws.r);
        }
    }

    pub fn half_bandwidth(&self) -> usize {
        self.factor.half_bandwidth()
    }

    pub fn time_s(&self) -> f64 {
        self.step as f64 * self.cfg.dt
    }

    /// Make sure wheel `j`'s cached columns belong to element `e`.
    fn ensure_columns(&mut self, j: usize, e: usize) {
        let n = self.ndof();
        if self.ws.col_elem[j] == e {
            return;
        }
        let dofs = self.model.track.rail_dofs(e);
        let base = j * 4 * n;
        let shift = self.ws.col_elem[j] != usize::MAX && self.ws.col_elem[j] + 1 == e;
        let first_new = if shift {
            // Right node of the old element is the left node of the new one.
            self.ws.cols.copy_within(base + 2 * n..base + 4 * n, base);
            self.ws.col_range[j][0] = self.ws.col_range[j][2];
            self.ws.col_range[j][1] = self.ws.col_range[j][3];
            2
        } else {
            0
        };
        for a in first_new..4 {
            let col = &mut self.ws.cols[base + a * n..base + (a + 1) * n];
            col.fill(0.0);
            if self.ws.fixed[dofs[a]] {
                self.ws.col_range[j][a] = (0, 0);
                continue;
            }
            // The column decays exponentially away from the wheel; entries below 1e-18
            // of its peak are below double-precision rounding of any sum they enter. The
            // solve itself stops where the column has fallen below 1e-24 of its peak.
            let (lo, hi) = self.factor.solve_unit_column(dofs[a], col, 1e-24);
            self.column_solves += 1;
            let col = &col[lo..hi];
            let peak = col.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let cut = peak * 1e-18;
            let first = col.iter().position(|v| v.abs() > cut).unwrap_or(0);
            let last = col.iter().rposition(|v| v.abs() > cut).map_or(0, |i| i + 1);
            self.ws.col_range[j][a] = (lo + first, lo + last);
        }
        self.ws.col_elem[j] = e;
    }

    /// End the run after `steps` steps (for runs driven piece by piece, as in tests).
    pub fn set_steps(&mut self, steps: usize) {
        self.cfg.steps = steps;
    }

    /// Steps done so far.
    pub fn steps_done(&self) -> usize {
        self.step
    }

    /// Advance one step.
    pub fn step(&mut self) -> Result<usize, AnalysisError> {
        self.step_with(None)
    }

    /// u0 = K_eff^-1 (M x1 + C x2) into r, with the provisional Newmark update of x1
    /// and x2: split in two parts when the track is long (on two threads if `ex` is
    /// given), else in one piece. Returns false if a new value is not finite.
    fn solve_track(&mut self, ex: Option<&Exchange>) -> bool {
        let Some(sp) = self.split.clone() else {
            let ws = &mut self.ws;
            return mass_damping::newmark_solve_update(
                self.model.track,
                &self.nm,
                &mut ws.x1,
                &mut ws.x2,
                &self.factor,
                &mut ws.r,
            );
        };
        match ex {
            Some(ex) => self.solve_split_two_threads(&sp, ex),
            None => self.solve_split(&sp),
        }
    }

    /// The split solve on this thread: top forward, bottom forward, separator, then the
    /// backward sweeps with the updates of the separator, the top and the bottom rows,
    /// in the order the two-thread version does them.
    fn solve_split(&mut self, sp: &SplitSolver) -> bool {
        if self.paired_sweeps {
            if let Some(dual) = sp.dual() {
                return self.solve_split_dual(sp, dual);
            }
        }
        let tr = self.model.track;
        let ws = &mut self.ws;
        let (s, n) = (sp.s(), sp.n());
        let (rt, rest) = ws.r[..n].split_at_mut(s);
        let (rm, rb) = rest.split_at_mut(SEP);
        // Only without the paired sweeps, so nothing here is paired either.
        let mut top = mass_damping::split_top_forward(tr, [&ws.x1, &ws.x2], sp, rt, rm, None);
        let lo = (sp.node() + 1) * crate::track::DOF_PER_NODE;
        let mut bot =
            mass_damping::split_bottom_forward(tr, [&ws.x1[lo..], &ws.x2[lo..]], sp, rb, None);
        let ct = sp.top_coupling(top.rows());
        let cb = sp.bottom_coupling(bot.rows());
        let xm = sp.separator(rm, &ct, &cb);
        rm.copy_from_slice(&xm);
        sp.correct_top(top.rows_mut(), &xm);
        let sb = s + SEP;
        let (x1tm, x1b) = ws.x1.split_at_mut(sb);
        let (x2tm, x2b) = ws.x2.split_at_mut(sb);
        let ok = finish_top(&self.nm, s, &xm, top, [x1tm, x2tm]);
        sp.correct_bottom(bot.rows_mut(), &xm);
        let mut upd = self.nm.provisional_update(x1b, x2b);
        sp.finish_bottom(bot, &mut upd);
        ok && upd.finite()
    }

    /// `solve_split` with both parts' sweeps side by side (`SplitSolver::solve_dual`):
    /// the right-hand sides of both parts first, then both sweeps at once. The same
    /// numbers.
    fn solve_split_dual(&mut self, sp: &SplitSolver, dual: &Dual) -> bool {
        let tr = self.model.track;
        let ws = &mut self.ws;
        let (s, n) = (sp.s(), sp.n());
        let (rt, rest) = ws.r[..n].split_at_mut(s);
        let (rm, rb) = rest.split_at_mut(SEP);
        mass_damping::split_rhs_dual(tr, [&ws.x1, &ws.x2], sp, [rt, rm, rb], dual);
        let sb = s + SEP;
        let (x1tm, x1b) = ws.x1[..n].split_at_mut(sb);
        let (x2tm, x2b) = ws.x2[..n].split_at_mut(sb);
        let (x1t, x1m) = x1tm.split_at_mut(s);
        let (x2t, x2m) = x2tm.split_at_mut(s);
        let mut upd_t = self.nm.provisional_update(x1t, x2t);
        let mut upd_b = self.nm.provisional_update(x1b, x2b);
        let xm = sp.solve_dual_update(dual, [rt, rm, rb], &mut upd_t, &mut upd_b);
        let mut upd_m = self.nm.provisional_update(x1m, x2m);
        separator_rows(&xm, &mut upd_m);
        upd_t.finite() && upd_b.finite() && upd_m.finite()
    }

    /// Whether one-thread split steps sweep both parts side by side where the machine
    /// can (`band::Dual`; the default). The numbers are the same either way; the switch
    /// is for benchmarks and tests.
    pub fn set_paired_sweeps(&mut self, on: bool) {
        self.paired_sweeps = on;
    }

    /// The split solve with the bottom part on the helper thread of `ex`.
    fn solve_split_two_threads(&mut self, sp: &SplitSolver, ex: &Exchange) -> bool {
        let tr = self.model.track;
        let step = self.step + 1;
        let ws = &mut self.ws;
        let n = sp.n();
        let job = Job {
            x1: ws.x1.as_mut_ptr(),
            x2: ws.x2.as_mut_ptr(),
            r: ws.r.as_mut_ptr(),
            n,
            paired: self.paired_sweeps,
        };
        let dual = sp.dual().filter(|_| self.paired_sweeps);
        ex.post(step, job);
        let s = sp.s();
        let hi = ((sp.node() + 3) * crate::track::DOF_PER_NODE).min(n);
        // SAFETY: rows 0..s+SEP of r are this thread's for the whole step. During the
        // forward phase nobody writes x1 or x2 (the helper writes its rows only after
        // `publish_separator`, once this phase is over); after it, rows 0..s+SEP of x1
        // and x2 are this thread's.
        let rt = unsafe { std::slice::from_raw_parts_mut(job.r, s) };
        let rm = unsafe { std::slice::from_raw_parts_mut(job.r.add(s), SEP) };
        let mut top = {
            let (x1, x2) = unsafe {
                (
                    std::slice::from_raw_parts(job.x1 as *const f64, hi),
                    std::slice::from_raw_parts(job.x2 as *const f64, hi),
                )
            };
            mass_damping::split_top_forward(tr, [x1, x2], sp, rt, rm, dual)
        };
        let ct = sp.top_coupling(top.rows());
        let cb = ex.bottom_coupling(step);
        let xm = sp.separator(rm, &ct, &cb);
        rm.copy_from_slice(&xm);
        ex.publish_separator(step, &xm);
        sp.correct_top(top.rows_mut(), &xm);
        let (x1, x2) = unsafe {
            (
                std::slice::from_raw_parts_mut(job.x1, s + SEP),
                std::slice::from_raw_parts_mut(job.x2, s + SEP),
            )
        };
        let ok = finish_top(&self.nm, s, &xm, top, [x1, x2]);
        ex.bottom_done(step) && ok
    }

    /// Solve the track in two parts from now on (`analysis::split`), if it is long
    /// enough; whether it is. `Simulation::new` calls it. Steps without a helper do both
    /// parts in turn, with the numbers of a two-thread run (which differ from the
    /// one-piece solve by rounding only).
    pub fn enable_split(&mut self) -> bool {
        if self.split.is_none() {
            let tr = self.model.track;
            let p = &tr.matrices;
            if let Some(node) = SplitSolver::middle_node(tr.n_nodes) {
                if BandCholesky::bandwidth(p) <= SEP {
                    // The diagonal blocks and the Schur complement of a positive definite
                    // matrix are positive definite; should a factor still fail, the track
                    // stays in one piece.
                    if let Ok(sp) = SplitSolver::new(p, node, 1.0, self.nm.a0, self.nm.a1) {
                        self.split = Some(Arc::new(sp));
                    }
                }
            }
        }
        self.split.is_some()
    }

    /// Run `f` with a second thread that takes the bottom part of every split step done
    /// through `step_with(Some(..))` (none if the track is too short to split).
    pub fn with_helper<R>(&mut self, f: impl FnOnce(&mut Self, Option<&Exchange>) -> R) -> R {
        self.enable_split();
        let Some(sp) = self.split.clone() else {
            return f(self, None);
        };
        let ex = Exchange::new();
        // Steps done with an earlier helper are not this one's to wait for.
        self.helper_step = 0;
        let (tr, nm) = (self.model.track, self.nm);
        std::thread::scope(|scope| {
            let (sp, exr) = (&*sp, &ex);
            scope.spawn(move || helper(tr, sp, nm, exr));
            // Stop the helper however `f` ends.
            struct StopOnDrop<'e>(&'e Exchange);
            impl Drop for StopOnDrop<'_> {
                fn drop(&mut self) {
                    self.0.stop();
                }
            }
            let _stop = StopOnDrop(&ex);
            f(self, Some(&ex))
        })
    }

    /// Advance one step, the split solve's bottom part on the helper of `ex` if given.
    /// One time step: the numbered stages below, each a method of its own, in this
    /// order (the same arithmetic in the same order as one function would do).
    pub fn step_with(&mut self, ex: Option<&Exchange>) -> Result<usize, AnalysisError> {
        let t = (self.step + 1) as f64 * self.cfg.dt;
        let step = self.step + 1;
        // 1. Contact geometry at t_{n+1}.
        self.locate_wheels(step, t)?;
        // 2. Track: u0 = K_eff^-1 (M x1 + C x2).
        // Constrained DOFs stay exactly zero in u, x1 and x2.
        // The right-hand side is formed node by node, then swept.
        // The Newmark update of x1 and x2 for u0 is done in the backward sweeps; step 5
        // adds the part of the contact forces.
        if ex.is_some() && self.split.is_some() {
            self.two_thread_steps += 1;
        }
        let ok_t = self.solve_track(ex);
        // 3. Vehicles: q0 = Kv_eff^-1 (F_g + M x1 + C x2).
        self.predict_vehicles();
        // 4. Contact: d0 and the flexibility matrix A; Newton on g(P) = P - h(d0 - A P).
        self.contact_flexibility();
        let iters = self.contact_forces(step, t)?;
        // 5. Superpose: u_new = u0 + sum P_k w_k (into r), q = q0 - Kv^-1 P.
        self.superpose(ex, step, t);
        // 6. The track's Newmark update is complete (steps 2 and 5): u_new in r, swap.
        self.finish_step(ok_t, step)?;
        self.step = step;
        if ex.is_some() && self.split.is_some() {
            self.helper_step = step;
        }
        Ok(iters)
    }

    /// Stage 1: each wheel's element, shape functions, local flexibility and
    /// irregularity at time `t`; the columns of the track's flexibility it needs.
    #[inline]
    fn locate_wheels(&mut self, step: usize, t: f64) -> Result<(), AnalysisError> {
        let model = self.model;
        let tr = model.track;
        let nw = self.wheels.len();
        for j in 0..nw {
            let x = model.lead_start_m + self.wheels[j].offset_m + model.speed_m_s * t;
            if x < 0.0 || x > tr.spec.length_m {
                return Err(AnalysisError::OffTrack {
                    step,
                    wheel: j + 1,
                    x_m: x,
                    length_m: tr.spec.length_m,
                });
            }
            let (e, xi) = tr.locate(x);
            self.ensure_columns(j, e);
            let ws = &mut self.ws;
            ws.wx[j] = x;
            ws.welem[j] = e;
            let mut nn = tr.spec.rail.shape(xi, tr.h);
            let dofs = tr.rail_dofs(e);
            for a in 0..4 {
                if ws.fixed[dofs[a]] {
                    nn[a] = 0.0;
                }
            }
            ws.nshape[j] = nn;
            ws.floc[j] = tr.spec.rail.point_flexibility(tr.h, xi * tr.h);
            ws.z0[j] = model.irregularity_m(j, x);
        }
        Ok(())
    }

    /// Stage 3: the vehicles' displacements without contact forces.
    #[inline]
    fn predict_vehicles(&mut self) {
        let model = self.model;
        let nm = self.nm;
        let ws = &mut self.ws;
        let veh = &model.consist.vehicle;
        let nvd = veh.ndof();
        for vi in 0..model.consist.count {
            let o = vi * nvd;
            let mut rv = [0.0f64; 32];
            for i in 0..nvd {
                let mut s = veh.gravity[i];
                for k in 0..nvd {
                    let x1 = nm.a0 * ws.q[o + k] + nm.a2 * ws.qd[o + k] + nm.a3 * ws.qdd[o + k];
                    let x2 = nm.a1 * ws.q[o + k] + nm.a4 * ws.qd[o + k] + nm.a5 * ws.qdd[o + k];
                    s += veh.mass[(i, k)] * x1 + veh.damping[(i, k)] * x2;
                }
                rv[i] = s;
            }
            for i in 0..nvd {
                let mut s = 0.0;
                for k in 0..nvd {
                    s += self.veh_inv[(i, k)] * rv[k];
                }
                ws.q0[o + i] = s;
            }
        }
    }

    /// Stage 4: each wheel's contact compression without contact forces, and the
    /// flexibility matrix A of rail, vehicles and contact between the wheels.
    #[inline]
    fn contact_flexibility(&mut self) {
        let model = self.model;
        let tr = model.track;
        let n = self.ndof();
        let nw = self.wheels.len();
        let nvd = model.consist.vehicle.ndof();
        let ws = &mut self.ws;
        for j in 0..nw {
            let dj = tr.rail_dofs(ws.welem[j]);
            let nj = ws.nshape[j];
            let zr0: f64 = (0..4).map(|a| nj[a] * ws.r[dj[a]]).sum();
            ws.d0[j] = ws.q0[self.wheels[j].dof] - zr0 - ws.z0[j];
            for k in 0..nw {
                let nk = ws.nshape[k];
                let base = k * 4 * n;
                let mut f = 0.0;
                for b in 0..4 {
                    if nk[b] == 0.0 {
                        continue;
                    }
                    let col = &ws.cols[base + b * n..base + (b + 1) * n];
                    let mut s = 0.0;
                    for a in 0..4 {
                        s += nj[a] * col[dj[a]];
                    }
                    f += nk[b] * s;
                }
                let mut h = 0.0;
                if self.wheels[j].vehicle == self.wheels[k].vehicle {
                    let o = self.wheels[j].vehicle * nvd;
                    h = self.veh_inv[(self.wheels[j].dof - o, self.wheels[k].dof - o)];
                }
                ws.amat[j * nw + k] = f + h + if j == k { ws.floc[j] } else { 0.0 };
            }
        }
    }

    /// Stage 4, Newton on g(P) = P - h(d0 - A P): the contact forces, to the tolerance,
    /// and the iterations it took.
    #[inline]
    fn contact_forces(&mut self, step: usize, t: f64) -> Result<usize, AnalysisError> {
        let model = self.model;
        let nw = self.wheels.len();
        let ws = &mut self.ws;
        let hz = model.hertz;
        let mut iters = 0;
        let mut change = f64::INFINITY;
        let mut worst = 0;
        while iters < self.cfg.contact_max_iterations {
            iters += 1;
            for j in 0..nw {
                let mut d = ws.d0[j];
                for k in 0..nw {
                    d -= ws.amat[j * nw + k] * ws.p[k];
                }
                ws.g[j] = -(ws.p[j] - hz.force(d));
                let ht = hz.tangent(d);
                for k in 0..nw {
                    ws.jmat[j * nw + k] = ht * ws.amat[j * nw + k] + if j == k { 1.0 } else { 0.0 };
                }
            }
            solve_dense(&mut ws.jmat, &mut ws.g, nw);
            change = 0.0;
            for j in 0..nw {
                let np = (ws.p[j] + ws.g[j]).max(0.0);
                let c = (np - ws.p[j]).abs();
                if c > change {
                    change = c;
                    worst = j;
                }
                ws.p[j] = np;
            }
            change /= self.pref;
            if !change.is_finite() {
                return Err(AnalysisError::NonFinite {
                    step,
                    time_s: t,
                    what: format!("contact force of wheel {}", worst + 1),
                });
            }
            if change <= self.cfg.contact_tolerance {
                break;
            }
        }
        if change > self.cfg.contact_tolerance {
            return Err(AnalysisError::ContactNotConverged {
                step,
                time_s: t,
                wheel: worst + 1,
                iterations: iters,
                change,
            });
        }
        self.iterations_total += iters as u64;
        self.iterations_max = self.iterations_max.max(iters);
        Ok(iters)
    }

    /// Stage 5: the track's and the vehicles' displacements with the contact forces
    /// (with a helper thread, it takes the rows of the bottom part, this thread the
    /// rest), and the rail under each wheel.
    #[inline]
    fn superpose(&mut self, ex: Option<&Exchange>, step: usize, t: f64) {
        let model = self.model;
        let tr = model.track;
        let n = self.ndof();
        let nm = self.nm;
        let nw = self.wheels.len();
        let nvd = model.consist.vehicle.ndof();
        let ws = &mut self.ws;
        let sup = Superposition {
            n,
            cols: &ws.cols,
            nshape: &ws.nshape,
            p: &ws.p,
            range: &ws.col_range,
        };
        match (ex, self.split.as_deref()) {
            (Some(ex), Some(sp)) => {
                let sb = sp.s() + SEP;
                ex.post_superposition(step, &sup, t, &ws.wx);
                sup.apply(
                    nm,
                    0..sb,
                    &mut ws.r[..sb],
                    &mut ws.x1[..sb],
                    &mut ws.x2[..sb],
                );
                ex.superposition_done(step);
            }
            _ => sup.apply(nm, 0..n, &mut ws.r, &mut ws.x1, &mut ws.x2),
        }
        for j in 0..nw {
            let dj = tr.rail_dofs(ws.welem[j]);
            let nj = ws.nshape[j];
            ws.rail_c[j] = (0..4).map(|a| nj[a] * ws.r[dj[a]]).sum::<f64>() + ws.floc[j] * ws.p[j];
        }
        ws.qold.copy_from_slice(&ws.q);
        ws.q.copy_from_slice(&ws.q0);
        for (j, w) in self.wheels.iter().enumerate() {
            let o = w.vehicle * nvd;
            let col = w.dof - o;
            for i in 0..nvd {
                ws.q[o + i] -= self.veh_inv[(i, col)] * ws.p[j];
            }
        }
    }

    /// Stage 6: u_new into u, the vehicles' Newmark update; a non-finite state is an
    /// error naming the DOF.
    #[inline]
    fn finish_step(&mut self, ok_t: bool, step: usize) -> Result<(), AnalysisError> {
        let t = step as f64 * self.cfg.dt;
        let nm = self.nm;
        let ws = &mut self.ws;
        std::mem::swap(&mut ws.u, &mut ws.r);
        let ok_v = nm.update(&ws.q, &ws.qold, &mut ws.qd, &mut ws.qdd);
        if !ok_t {
            let i = ws.x1.iter().position(|x| !x.is_finite()).unwrap_or(0);
            return Err(AnalysisError::NonFinite {
                step,
                time_s: t,
                what: format!("track DOF {} (node {})", i, i / crate::track::DOF_PER_NODE),
            });
        }
        if !ok_v {
            let i = ws.qdd.iter().position(|x| !x.is_finite()).unwrap_or(0);
            return Err(AnalysisError::NonFinite {
                step,
                time_s: t,
                what: format!("vehicle DOF {}", i),
            });
        }
        Ok(())
    }

    pub fn view(&self, iters: usize) -> StepView<'_> {
        let ws = &self.ws;
        StepView {
            nodes: NodeView {
                step: self.step,
                time_s: self.time_s(),
                u: &ws.u,
                track: PredictorState::new(&self.nm, &ws.u, &ws.x1, &ws.x2),
                wheel_x_m: &ws.wx,
                contact_force_n: &ws.p,
            },
            q: &ws.q,
            qd: &ws.qd,
            qdd: &ws.qdd,
            rail_contact_m: &ws.rail_c,
            irregularity_m: &ws.z0,
            contact_iterations: iters,
        }
    }

    /// Run all steps, reporting each to the observer. `stop` is polled every step.
    pub fn run(
        &mut self,
        obs: &mut dyn Observer,
        stop: &AtomicBool,
        progress: &mut dyn FnMut(usize),
    ) -> Result<(), AnalysisError> {
        self.run_threads(Threads::One, obs, stop, progress)
    }

    /// `run` with the threads of `threads` (`Threads::Auto` with `Adapt::default()`).
    pub fn run_threads(
        &mut self,
        threads: Threads,
        obs: &mut dyn Observer,
        stop: &AtomicBool,
        progress: &mut dyn FnMut(usize),
    ) -> Result<(), AnalysisError> {
        self.run_adapted(threads, Adapt::default(), obs, stop, progress)
    }

    /// `run_threads` with the windows of `Threads::Auto` given.
    pub fn run_adapted(
        &mut self,
        threads: Threads,
        adapt: Adapt,
        obs: &mut dyn Observer,
        stop: &AtomicBool,
        progress: &mut dyn FnMut(usize),
    ) -> Result<(), AnalysisError> {
        let end = self.cfg.steps;
        match threads {
            Threads::One => self.run_steps(end, None, None, obs, stop, progress),
            Threads::Two => self.with_helper(|sim, ex| match ex {
                Some(ex) => sim.with_node_part(ex, obs, |sim, obs| {
                    sim.run_steps(end, Some(ex), Some(ex), obs, stop, progress)
                }),
                None => sim.run_steps(end, None, None, obs, stop, progress),
            }),
            Threads::Auto => {
                let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
                if cores < 2 {
                    return self.run_steps(end, None, None, obs, stop, progress);
                }
                self.with_helper(|sim, ex| match ex {
                    Some(ex) => sim.with_node_part(ex, obs, |sim, obs| {
                        sim.run_auto(ex, adapt, obs, stop, progress)
                    }),
                    None => sim.run_steps(end, None, None, obs, stop, progress),
                })
            }
        }
    }

    /// Run `f` with the observer's nodes of the helper's rows handed to the helper of
    /// `ex` (`Observer::hand_over_nodes`: the helper records them after its part of
    /// each step, so that their state never moves to this thread's core), and taken
    /// back however `f` ends.
    fn with_node_part<R>(
        &mut self,
        ex: &Exchange,
        obs: &mut dyn Observer,
        f: impl FnOnce(&mut Self, &mut dyn Observer) -> R,
    ) -> R {
        // The helper's rows start at the separator's second node + 1; a node's moment
        // stencil reads its neighbours, so its nodes start one further on.
        let Some(first) = self.split.as_deref().map(|sp| sp.node() + 3) else {
            return f(self, obs);
        };
        if let Some(part) = obs.hand_over_nodes(first) {
            ex.set_nodes(part);
        }
        let r = f(self, obs);
        ex.wait_recorded(self.helper_step);
        if let Some(part) = ex.take_nodes() {
            obs.take_back_nodes(part);
        }
        r
    }

    /// `Threads::Auto` with its helper: windows of steps in the mode that measured
    /// faster, the other one probed now and then (`Adapt`).
    fn run_auto(
        &mut self,
        ex: &Exchange,
        adapt: Adapt,
        obs: &mut dyn Observer,
        stop: &AtomicBool,
        progress: &mut dyn FnMut(usize),
    ) -> Result<(), AnalysisError> {
        let (window, probe) = (adapt.window.max(1), adapt.probe_every.max(2));
        // Seconds a step: [this thread alone, two threads]. The mode that runs is
        // smoothed window by window; a probe replaces the other mode's value.
        let mut est = [f64::NAN; 2];
        let (mut k, mut interval, mut next_probe) = (0usize, probe, 2 * probe);
        let mut probe_best = f64::INFINITY;
        while self.step < self.cfg.steps {
            let best = if est[0] < est[1] { 0 } else { 1 };
            // Windows 0 and 1 on two threads, 2 and 3 on one; then the faster mode, the
            // other in probes of two windows. Of a probe, or of the first two windows of
            // a mode, the faster window counts: the first one after a switch pays for
            // it (the helper woken, its half of the state moved to the other core's
            // cache), and in a busy minute the minimum is the steadier measure.
            let probing = k >= 4 && (k == next_probe || k == next_probe + 1);
            let mode = match k {
                0 | 1 => 1,
                2 | 3 => 0,
                _ if probing => 1 - best,
                _ => best,
            };
            let (first, t) = (self.step, std::time::Instant::now());
            let end = (first + window).min(self.cfg.steps);
            let ex_mode = (mode == 1).then_some(ex);
            self.run_steps(end, ex_mode, Some(ex), obs, stop, progress)?;
            let dt = t.elapsed().as_secs_f64() / (end - first) as f64;
            if k < 4 || probing {
                probe_best = probe_best.min(dt);
                if (k < 4 && k % 2 == 1) || (probing && k == next_probe + 1) {
                    est[mode] = probe_best;
                    probe_best = f64::INFINITY;
                }
            } else {
                est[mode] = 0.5 * (est[mode] + dt);
            }
            if probing && k == next_probe + 1 {
                interval = if est[mode] > 1.2 * est[best] {
                    (2 * interval).min(8 * probe)
                } else {
                    probe
                };
                next_probe = k + interval;
            }
            k += 1;
        }
        Ok(())
    }

    /// Steps up to step `end`, the split solve's bottom part on the helper of `ex` if
    /// given. `nodes_ex`: the exchange that may hold the observer's handed-over nodes
    /// (`with_node_part`), which this thread records itself in steps without the helper.
    fn run_steps(
        &mut self,
        end: usize,
        ex: Option<&Exchange>,
        nodes_ex: Option<&Exchange>,
        obs: &mut dyn Observer,
        stop: &AtomicBool,
        progress: &mut dyn FnMut(usize),
    ) -> Result<(), AnalysisError> {
        let alone = if ex.is_none() { nodes_ex } else { None };
        if let Some(nx) = alone {
            // Steps on this thread write the helper's rows: its recording of the last
            // step it did must be over.
            nx.wait_recorded(self.helper_step);
        }
        while self.step < end {
            if stop.load(Ordering::Relaxed) {
                return Err(AnalysisError::Interrupted {
                    step: self.step,
                    time_s: self.time_s(),
                });
            }
            let it = self.step_with(ex)?;
            let view = self.view(it);
            obs.observe(&view);
            if let Some(nx) = alone {
                nx.record_here(&view.nodes);
            }
            if self.step.is_multiple_of(256) {
                progress(self.step);
            }
        }
        Ok(())
    }
}

/// The contact forces' part of a step's displacement, u = u0 + sum_k P_k w_k, with the
/// Newmark update it completes (`Newmark::add_displacement`).
pub(crate) struct Superposition<'w> {
    pub n: usize,
    /// Four columns of K_eff^-1 a wheel, each n long.
    pub cols: &'w [f64],
    pub nshape: &'w [[f64; 4]],
    pub p: &'w [f64],
    pub range: &'w [[(usize, usize); 4]],
}

impl Superposition<'_> {
    /// Apply to the DOFs in `rows`, given r, x1 and x2 on those rows.
    pub fn apply(
        &self,
        nm: Newmark,
        rows: std::ops::Range<usize>,
        r: &mut [f64],
        x1: &mut [f64],
        x2: &mut [f64],
    ) {
        let n = self.n;
        for k in 0..self.p.len() {
            let base = k * 4 * n;
            let nk = self.nshape[k];
            let pk = self.p[k];
            let rg = self.range[k];
            let lo = rg.iter().map(|r| r.0).min().unwrap_or(0).max(rows.start);
            let hi = rg.iter().map(|r| r.1).max().unwrap_or(0).min(rows.end);
            if hi <= lo {
                continue;
            }
            let c0 = &self.cols[base + lo..base + hi];
            let c1 = &self.cols[base + n + lo..base + n + hi];
            let c2 = &self.cols[base + 2 * n + lo..base + 2 * n + hi];
            let c3 = &self.cols[base + 3 * n + lo..base + 3 * n + hi];
            let (s0, s1, s2, s3) = (pk * nk[0], pk * nk[1], pk * nk[2], pk * nk[3]);
            let o = rows.start;
            let (x1, x2) = (&mut x1[lo - o..hi - o], &mut x2[lo - o..hi - o]);
            for (i, ri) in r[lo - o..hi - o].iter_mut().enumerate() {
                let du = s0 * c0[i] + s1 * c1[i] + s2 * c2[i] + s3 * c3[i];
                *ri += du;
                nm.add_displacement(du, &mut x1[i], &mut x2[i]);
            }
        }
    }
}

/// The first thread's end of a split step: the Newmark update of the separator rows,
/// then the top part's backward sweep with its update. `x1`, `x2` are rows
/// `0..s+SEP`. Whether every new value is finite.
fn finish_top(
    nm: &Newmark,
    s: usize,
    xm: &[f64; SEP],
    top: super::band::Streamed<'_, { crate::track::DOF_PER_NODE }>,
    [x1, x2]: [&mut [f64]; 2],
) -> bool {
    let (x1t, x1m) = x1.split_at_mut(s);
    let (x2t, x2m) = x2.split_at_mut(s);
    let mut upd = nm.provisional_update(x1m, x2m);
    separator_rows(xm, &mut upd);
    let ok = upd.finite();
    let mut upd = nm.provisional_update(x1t, x2t);
    top.finish_with(&mut upd);
    ok && upd.finite()
}

/// Gaussian elimination with partial pivoting, in place (small dense systems).
fn solve_dense(a: &mut [f64], b: &mut [f64], n: usize) {
    for c in 0..n {
        let mut piv = c;
        for r in c + 1..n {
            if a[r * n + c].abs() > a[piv * n + c].abs() {
                piv = r;
            }
        }
        if piv != c {
            for k in 0..n {
                a.swap(c * n + k, piv * n + k);
            }
            b.swap(c, piv);
        }
        let d = a[c * n + c];
        for r in c + 1..n {
            let f = a[r * n + c] / d;
            if f != 0.0 {
                for k in c..n {
                    a[r * n + k] -= f * a[c * n + k];
                }
                b[r] -= f * b[c];
            }
        }
    }
    for c in (0..n).rev() {
        let mut s = b[c];
        for k in c + 1..n {
            s -= a[c * n + k] * b[k];
        }
        b[c] = s / a[c * n + c];
    }
}
