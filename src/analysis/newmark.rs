//! Newmark's method. The default is the average-acceleration rule (beta = 1/4,
//! gamma = 1/2): unconditionally stable, no numerical damping, second-order accurate,
//! and for a linear undamped system it conserves the discrete energy exactly, which the
//! tests use as a check of assembly and integration. Its period error, about
//! (omega dt)^2/12, sets the time step (docs/convergence.md).

use super::band::{DualSink, SolvedRows};
#[cfg(target_arch = "x86_64")]
use super::lanes::quad::F4;
use super::lanes::{Lanes, F2};

#[derive(Clone, Copy, Debug)]
pub struct Newmark {
    pub dt: f64,
    pub beta: f64,
    pub gamma: f64,
    pub a0: f64,
    pub a1: f64,
    pub a2: f64,
    pub a3: f64,
    pub a4: f64,
    pub a5: f64,
}

impl Newmark {
    pub fn average_acceleration(dt: f64) -> Self {
        Self::new(dt, 0.25, 0.5)
    }
    pub fn new(dt: f64, beta: f64, gamma: f64) -> Self {
        Newmark {
            dt,
            beta,
            gamma,
            a0: 1.0 / (beta * dt * dt),
            a1: gamma / (beta * dt),
            a2: 1.0 / (beta * dt),
            a3: 1.0 / (2.0 * beta) - 1.0,
            a4: gamma / beta - 1.0,
            a5: dt * (gamma / (2.0 * beta) - 1.0),
        }
    }
    /// Update acceleration and velocity in place once the new displacement is known.
    /// Returns false if a non-finite value appeared.
    #[inline]
    pub fn update(&self, u_new: &[f64], u_old: &[f64], v: &mut [f64], a: &mut [f64]) -> bool {
        let mut ok = true;
        let g1 = self.dt * (1.0 - self.gamma);
        let g2 = self.dt * self.gamma;
        for i in 0..u_new.len() {
            let an = self.a0 * (u_new[i] - u_old[i]) - self.a2 * v[i] - self.a3 * a[i];
            v[i] += g1 * a[i] + g2 * an;
            a[i] = an;
            ok &= an.is_finite();
        }
        ok
    }
    /// Whether this is the average-acceleration rule, the one whose state can be kept
    /// as its two predictors (`PredictorState`).
    pub fn is_average_acceleration(&self) -> bool {
        self.beta == 0.25 && self.gamma == 0.5
    }

    /// The track's state in predictor form (`PredictorState`) from displacement,
    /// velocity and acceleration.
    pub fn to_predictors(&self, u: f64, v: f64, a: f64) -> (f64, f64) {
        (self.a0 * u + self.a2 * v + a, self.a1 * u + v)
    }

    /// The Newmark update of the predictor state done in the backward sweep of the
    /// track solve, before the wheel–rail forces are known: with the response `x` to
    /// the known loads it sets x2 = 2 a1 x - x2, then x1 = a2 x2 - x1. The update is
    /// linear in the new displacement, so once the contact forces add `du` to `x` it is
    /// completed by `add_displacement` on the few DOFs that `du` reaches
    /// (docs/performance.md).
    pub(crate) fn provisional_update<'a>(
        &self,
        x1: &'a mut [f64],
        x2: &'a mut [f64],
    ) -> ProvisionalUpdate<'a> {
        debug_assert!(self.is_average_acceleration());
        // As pairs (w, theta) of one beam at one node: one bounds check a pair.
        let (x1, _) = x1.as_chunks_mut::<2>();
        let (x2, _) = x2.as_chunks_mut::<2>();
        let m = x1.len().min(x2.len());
        let (x1, x2) = (&mut x1[..m], &mut x2[..m]);
        ProvisionalUpdate {
            x1,
            x2,
            c2: F2::splat(2.0 * self.a1),
            c1: F2::splat(self.a2),
            check: F2::splat(0.0),
        }
    }

    /// Complete a provisional update for an added displacement: `du` at DOF i changes
    /// x2 by 2 a1 du and x1 by a2 times that.
    #[inline(always)]
    pub(crate) fn add_displacement(&self, du: f64, x1: &mut f64, x2: &mut f64) {
        let d2 = 2.0 * self.a1 * du;
        *x2 += d2;
        *x1 += self.a2 * d2;
    }

    /// The predictor vectors x1 = a0 u + a2 v + a3 a and x2 = a1 u + a4 v + a5 a, whose
    /// products with M and C form the right-hand side.
    #[inline]
    pub fn predictors(&self, u: &[f64], v: &[f64], a: &[f64], x1: &mut [f64], x2: &mut [f64]) {
        for i in 0..u.len() {
            x1[i] = self.a0 * u[i] + self.a2 * v[i] + self.a3 * a[i];
            x2[i] = self.a1 * u[i] + self.a4 * v[i] + self.a5 * a[i];
        }
    }
}

/// The track's state in predictor form, which the simulation keeps instead of the
/// velocity and the acceleration (average-acceleration rule): with u the displacement,
///
///   x1 = a0 u + a2 v + a   (multiplies M in the next right-hand side),
///   x2 = a1 u + v          (multiplies C),
///
/// so a step reads no velocity or acceleration and forms no predictor. After the solve
/// for the new displacement u', x2' = 2 a1 u' - x2 and x1' = a2 x2' - x1 (exact, from
/// a' = a0 (u' - u) - a2 v - a and v' = v + dt (a + a') / 2, with a1 a2 = 2 a0). The
/// velocity and the acceleration are recovered where they are recorded: v = x2 - a1 u,
/// a = x1 - a2 x2 + a0 u. That difference of terms of the order of a0 |u| carries a
/// rounding of about 1e-16 a0 |u| (1e-8 m/s^2 for the rail at the default step), far
/// below any acceleration reported; the map itself is Newmark's in other coordinates,
/// so its stability is Newmark's.
#[derive(Clone, Copy, Debug)]
pub struct PredictorState<'a> {
    pub u: &'a [f64],
    pub x1: &'a [f64],
    pub x2: &'a [f64],
    a0: f64,
    a1: f64,
    a2: f64,
}

impl<'a> PredictorState<'a> {
    pub fn new(nm: &Newmark, u: &'a [f64], x1: &'a [f64], x2: &'a [f64]) -> Self {
        debug_assert!(nm.is_average_acceleration());
        PredictorState {
            u,
            x1,
            x2,
            a0: nm.a0,
            a1: nm.a1,
            a2: nm.a2,
        }
    }
    /// Velocity of DOF i.
    #[inline]
    pub fn velocity(&self, i: usize) -> f64 {
        self.velocity_of(self.u[i], self.x2[i])
    }
    /// Acceleration of DOF i.
    #[inline]
    pub fn acceleration(&self, i: usize) -> f64 {
        self.acceleration_of(self.u[i], self.x1[i], self.x2[i])
    }
    /// The velocity of a DOF with displacement `u` and predictor `x2`.
    #[inline(always)]
    pub fn velocity_of(&self, u: f64, x2: f64) -> f64 {
        x2 - self.a1 * u
    }
    /// The acceleration of a DOF with displacement `u` and predictors `x1`, `x2`.
    #[inline(always)]
    pub fn acceleration_of(&self, u: f64, x1: f64, x2: f64) -> f64 {
        x1 - self.a2 * x2 + self.a0 * u
    }
    /// Every velocity (allocates; for tests and reports).
    pub fn velocities(&self) -> Vec<f64> {
        (0..self.u.len()).map(|i| self.velocity(i)).collect()
    }
    /// Every acceleration (allocates; for tests and reports).
    pub fn accelerations(&self) -> Vec<f64> {
        (0..self.u.len()).map(|i| self.acceleration(i)).collect()
    }
}

/// See `Newmark::provisional_update`.
pub(crate) struct ProvisionalUpdate<'a> {
    x1: &'a mut [[f64; 2]],
    x2: &'a mut [[f64; 2]],
    /// 2 a1 and a2.
    c2: F2,
    c1: F2,
    /// Sum of the new x1: not finite once any of them is not.
    check: F2,
}

impl ProvisionalUpdate<'_> {
    /// Whether every new state value is finite.
    pub fn finite(&self) -> bool {
        self.check.lo().is_finite() && self.check.hi().is_finite()
    }

    /// Put back the check of an update done elsewhere (`SplitUpdate::finish`).
    #[cfg(target_arch = "x86_64")]
    pub(crate) fn set_check(&mut self, check: F2) {
        self.check = check;
    }
}

/// The provisional update of one pair of rows (`F2`) or of two (`F4`): the new
/// (x1, x2) from the solved displacements `x`. The callers add the new x1 to their
/// check.
#[inline(always)]
fn update_lanes<L: Lanes>(x: L, [x1, x2]: [L; 2], [c2, c1]: [L; 2]) -> [L; 2] {
    let n2 = c2.mul(x).sub(x2);
    let n1 = c1.mul(n2).sub(x1);
    [n1, n2]
}

/// The provisional updates of both parts of a one-thread split solve, for the paired
/// backward sweeps (`band::Dual::backward`): the top part's rows in order, the bottom
/// part's `m` rows in reverse order (as `band::ReversedRows` hands them on), and where
/// both come at once, one AVX register for both pairs. Lane by lane the operations of
/// `ProvisionalUpdate::pair`. The state is held here, flat, so that the loop keeps it
/// in registers; `finish` hands the checks back.
#[cfg(target_arch = "x86_64")]
pub(crate) struct SplitUpdate<'u> {
    x1t: &'u mut [[f64; 2]],
    x2t: &'u mut [[f64; 2]],
    x1b: &'u mut [[f64; 2]],
    x2b: &'u mut [[f64; 2]],
    m: usize,
    c: [F2; 2],
    cq: [F4; 2],
    check_t: F2,
    check_b: F2,
    check_q: F4,
}

#[cfg(target_arch = "x86_64")]
impl<'u> SplitUpdate<'u> {
    /// `dual` vouches that the machine has AVX.
    pub(crate) fn new(
        _dual: &super::band::Dual,
        top: &'u mut ProvisionalUpdate<'_>,
        bottom: &'u mut ProvisionalUpdate<'_>,
        m: usize,
    ) -> Self {
        assert!(m.is_multiple_of(2), "a reversed block of {m} rows");
        let c = [top.c2, top.c1];
        // SAFETY: a `Dual` exists only where the machine has AVX.
        let (cq, check_q) = unsafe { (c.map(|v| F4::pairs(v, v)), F4::zero()) };
        SplitUpdate {
            check_t: top.check,
            check_b: bottom.check,
            x1t: &mut *top.x1,
            x2t: &mut *top.x2,
            x1b: &mut *bottom.x1,
            x2b: &mut *bottom.x2,
            m,
            c,
            cq,
            check_q,
        }
    }

    /// The checks of both parts, to be put back with `ProvisionalUpdate::set_check`.
    pub(crate) fn finish(self) -> [F2; 2] {
        // SAFETY: `check_q` is an `F4`, so the machine has AVX.
        let (qa, qb) = unsafe { (self.check_q.first(), self.check_q.second()) };
        [self.check_t.add(qa), self.check_b.add(qb)]
    }

    #[inline(always)]
    fn one(x1: &mut [[f64; 2]], x2: &mut [[f64; 2]], k: usize, x: F2, c: [F2; 2], check: &mut F2) {
        let (a, b) = (&mut x1[k], &mut x2[k]);
        let [n1, n2] = update_lanes(x, [F2::load(a), F2::load(b)], c);
        *check = check.add(n1);
        n2.store(b);
        n1.store(a);
    }
}

#[cfg(target_arch = "x86_64")]
impl DualSink for SplitUpdate<'_> {
    #[inline(always)]
    fn pair_a(&mut self, i: usize, x: F2) {
        Self::one(self.x1t, self.x2t, i / 2, x, self.c, &mut self.check_t);
    }
    #[inline(always)]
    fn pair_b(&mut self, i: usize, x: F2) {
        let k = (self.m - 2 - i) / 2;
        Self::one(self.x1b, self.x2b, k, x.swap(), self.c, &mut self.check_b);
    }
    #[inline(always)]
    fn nodes(&mut self, i: usize, x: [F4; 3]) {
        // The node's three pairs of either part, indexed once: the top part's in
        // order, the bottom part's reversed (pair i + 2m of the sweep is its pair
        // kb + 2 - m).
        let (ka, kb) = (i / 2, (self.m - 6 - i) / 2);
        let x1a: &mut [[f64; 2]; 3] = (&mut self.x1t[ka..ka + 3]).try_into().unwrap();
        let x2a: &mut [[f64; 2]; 3] = (&mut self.x2t[ka..ka + 3]).try_into().unwrap();
        let x1b: &mut [[f64; 2]; 3] = (&mut self.x1b[kb..kb + 3]).try_into().unwrap();
        let x2b: &mut [[f64; 2]; 3] = (&mut self.x2b[kb..kb + 3]).try_into().unwrap();
        let mut new = [self.check_q; 3];
        for (m, x) in x.into_iter().enumerate() {
            let b = 2 - m;
            // SAFETY: an `F4` exists only where the machine has AVX.
            unsafe {
                let old = [F4::load2(&x1a[m], &x1b[b]), F4::load2(&x2a[m], &x2b[b])];
                let [n1, n2] = update_lanes(x.swap_second(), old, self.cq);
                n2.store2(&mut x2a[m], &mut x2b[b]);
                n1.store2(&mut x1a[m], &mut x1b[b]);
                new[m] = n1;
            }
        }
        self.check_q = self.check_q.add(new[2].add(new[1]).add(new[0]));
    }
}

impl ProvisionalUpdate<'_> {
    /// `pair` without the check, which it returns: the new x1.
    #[inline(always)]
    fn pair_unchecked(&mut self, i: usize, x: F2) -> F2 {
        let k = i / 2;
        debug_assert!(i.is_multiple_of(2));
        assert!(k < self.x1.len());
        let (x1, x2) = (F2::load(&self.x1[k]), F2::load(&self.x2[k]));
        let [n1, n2] = update_lanes(x, [x1, x2], [self.c2, self.c1]);
        n2.store(&mut self.x2[k]);
        n1.store(&mut self.x1[k]);
        n1
    }
}

impl SolvedRows for ProvisionalUpdate<'_> {
    #[inline(always)]
    fn pair(&mut self, i: usize, x: F2) {
        let check = self.pair_unchecked(i, x);
        self.check = self.check.add(check);
    }
    #[inline(always)]
    fn node(&mut self, i: usize, x: [F2; 3]) {
        let k = i / 2;
        let x1: &mut [[f64; 2]; 3] = (&mut self.x1[k..k + 3]).try_into().unwrap();
        let x2: &mut [[f64; 2]; 3] = (&mut self.x2[k..k + 3]).try_into().unwrap();
        let mut new = [self.check; 3];
        for (m, x) in x.into_iter().enumerate() {
            let old = [F2::load(&x1[m]), F2::load(&x2[m])];
            let [n1, n2] = update_lanes(x, old, [self.c2, self.c1]);
            n2.store(&mut x2[m]);
            n1.store(&mut x1[m]);
            new[m] = n1;
        }
        self.check = self.check.add(new[2].add(new[1]).add(new[0]));
    }
    #[inline(always)]
    fn row(&mut self, i: usize, x: f64) {
        let (c2, c1) = (self.c2.lo(), self.c1.lo());
        let (k, l) = (i / 2, i % 2);
        let n2 = c2 * x - self.x2[k][l];
        let n1 = c1 * n2 - self.x1[k][l];
        self.x2[k][l] = n2;
        self.x1[k][l] = n1;
        if !n1.is_finite() {
            self.check = F2::splat(f64::NAN);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The predictor form (`PredictorState`) is Newmark's map in other coordinates. Two
    /// damped, forced single-DOF oscillators (one pair of lanes) integrated 5000 steps
    /// with `update` and with the simulation's two-part update in predictor form (the
    /// backward-sweep sink for part of the new displacement, `add_displacement` for the
    /// rest) agree in u, v and a to 1e-9 of their amplitudes. Rounding of the recovery
    /// is about 1e-16 a0 |u| / |a| = 1e-12 here; a wrong coefficient in the recursion
    /// is off by far more (a relative error of 1e-7 in one fails it).
    #[test]
    fn predictor_form_equals_newmark() {
        let (m, c) = (2.0, 0.8);
        let k = [3.0e3, 7.0e4];
        let dt = 1e-3;
        let nm = Newmark::average_acceleration(dt);
        let f = |t: f64, l: usize| 10.0 * ((7.0 + l as f64) * t).sin();
        let keff = k.map(|k| k + nm.a0 * m + nm.a1 * c);
        let (u0, v0) = ([0.01, -0.002], [0.2, 0.5]);
        let a0: [f64; 2] = std::array::from_fn(|l| (f(0.0, l) - c * v0[l] - k[l] * u0[l]) / m);
        let (mut u, mut v, mut a) = (u0, v0, a0);
        let (mut up, mut x1, mut x2) = (u0, [0.0; 2], [0.0; 2]);
        for l in 0..2 {
            (x1[l], x2[l]) = nm.to_predictors(u0[l], v0[l], a0[l]);
        }
        let (mut amp_u, mut amp_v, mut amp_a) = (0.0f64, 0.0f64, 0.0f64);
        for s in 1..=5000 {
            let t = s as f64 * dt;
            let (mut p1, mut p2) = ([0.0; 2], [0.0; 2]);
            nm.predictors(&u, &v, &a, &mut p1, &mut p2);
            let un: [f64; 2] = std::array::from_fn(|l| (f(t, l) + m * p1[l] + c * p2[l]) / keff[l]);
            let uo = u;
            nm.update(&un, &uo, &mut v, &mut a);
            u = un;
            // Predictor form: the "known loads" part from x1, x2, then the force part.
            let known: [f64; 2] = std::array::from_fn(|l| (m * x1[l] + c * x2[l]) / keff[l]);
            let forced: [f64; 2] = std::array::from_fn(|l| f(t, l) / keff[l]);
            {
                let mut upd = nm.provisional_update(&mut x1, &mut x2);
                upd.pair(0, F2::new(known[0], known[1]));
                assert!(upd.finite());
            }
            for l in 0..2 {
                let (y1, y2) = (&mut x1[l], &mut x2[l]);
                nm.add_displacement(forced[l], y1, y2);
                up[l] = known[l] + forced[l];
            }
            amp_u = amp_u.max(u[0].abs().max(u[1].abs()));
            amp_v = amp_v.max(v[0].abs().max(v[1].abs()));
            amp_a = amp_a.max(a[0].abs().max(a[1].abs()));
        }
        let st = PredictorState::new(&nm, &up, &x1, &x2);
        for l in 0..2 {
            assert!((st.u[l] - u[l]).abs() < 1e-9 * amp_u, "u lane {l}");
            assert!((st.velocity(l) - v[l]).abs() < 1e-9 * amp_v, "v lane {l}");
            assert!(
                (st.acceleration(l) - a[l]).abs() < 1e-9 * amp_a,
                "a lane {l}"
            );
        }
    }
    /// Single-DOF oscillator: no amplitude decay; period error ~ (omega dt)^2 / 12.
    #[test]
    fn sdof_amplitude_and_period() {
        let (m, k) = (1.0, (2.0 * std::f64::consts::PI).powi(2)); // 1 Hz
        let dt = 0.01;
        let nm = Newmark::average_acceleration(dt);
        let keff = k + nm.a0 * m;
        let (mut u, mut v, mut a) = ([1.0f64], [0.0f64], [-k]);
        let mut crossings = Vec::new();
        let mut umax: f64 = 0.0;
        for s in 1..=2000 {
            let (mut x1, mut x2) = ([0.0], [0.0]);
            nm.predictors(&u, &v, &a, &mut x1, &mut x2);
            let un = [m * x1[0] / keff];
            if u[0] > 0.0 && un[0] <= 0.0 {
                // linear interpolation of the down-crossing time
                crossings.push(dt * (s as f64 - 1.0 + u[0] / (u[0] - un[0])));
            }
            let uo = u;
            nm.update(&un, &uo, &mut v, &mut a);
            u = un;
            if s > 1000 {
                umax = umax.max(u[0].abs());
            }
        }
        // Energy conservation: amplitude stays 1 (to the sampling of the peak).
        assert!((umax - 1.0).abs() < 2e-3, "amplitude {umax}");
        let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
        let w_dt = 2.0 * std::f64::consts::PI * dt;
        let expected = 1.0 * (1.0 + w_dt * w_dt / 12.0);
        assert!(
            (period - expected).abs() < 2e-5,
            "period {period} expected {expected}"
        );
    }
}
