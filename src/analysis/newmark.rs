//! Newmark's method. The default is the average-acceleration rule (beta = 1/4,
//! gamma = 1/2): unconditionally stable, no numerical damping, second-order accurate,
//! and for a linear undamped system it conserves the discrete energy exactly, which the
//! tests use as a check of assembly and integration. Its period error, about
//! (omega dt)^2/12, sets the time step (docs/convergence.md).

use super::band::SolvedRows;
use super::pair::F2;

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
    /// The Newmark update done in the backward sweep of the track solve, before the
    /// wheel–rail forces are known: with the response `u0` to the known loads, it sets
    /// `a = a0 (u0 - u) - a2 v - a3 a` and `v += dt (1 - gamma) a_old + dt gamma a`. The
    /// update is linear in the new displacement, so once the contact forces add `du` to
    /// `u0` it is completed by `add_displacement` on the few DOFs that `du` reaches
    /// (docs/performance.md).
    pub(crate) fn provisional_update<'a>(
        &self,
        u_old: &'a [f64],
        v: &'a mut [f64],
        a: &'a mut [f64],
    ) -> ProvisionalUpdate<'a> {
        // As pairs (w, theta) of one beam at one node: one bounds check a pair.
        let (u, _) = u_old.as_chunks::<2>();
        let (v, _) = v.as_chunks_mut::<2>();
        let (a, _) = a.as_chunks_mut::<2>();
        let m = u.len().min(v.len()).min(a.len());
        let (u, v, a) = (&u[..m], &mut v[..m], &mut a[..m]);
        ProvisionalUpdate {
            u,
            v,
            a,
            a0: F2::splat(self.a0),
            a2: F2::splat(self.a2),
            a3: F2::splat(self.a3),
            g1: F2::splat(self.dt * (1.0 - self.gamma)),
            g2: F2::splat(self.dt * self.gamma),
            check: F2::splat(0.0),
        }
    }

    /// Complete a provisional update for an added displacement: `du` at DOF i changes the
    /// acceleration by a0 du and the velocity by dt gamma a0 du.
    #[inline(always)]
    pub(crate) fn add_displacement(&self, du: f64, v: &mut f64, a: &mut f64) {
        let da = self.a0 * du;
        *a += da;
        *v += self.dt * self.gamma * da;
    }

    /// The predictor coefficients for `TrackModel::newmark_rhs`.
    pub fn predictor(&self) -> crate::track::Predictor {
        crate::track::Predictor {
            m: [self.a0, self.a2, self.a3],
            c: [self.a1, self.a4, self.a5],
        }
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

/// See `Newmark::provisional_update`.
pub(crate) struct ProvisionalUpdate<'a> {
    u: &'a [[f64; 2]],
    v: &'a mut [[f64; 2]],
    a: &'a mut [[f64; 2]],
    a0: F2,
    a2: F2,
    a3: F2,
    g1: F2,
    g2: F2,
    /// Sum of the new accelerations: not finite once any of them is not (physical
    /// accelerations are far too small for the sum to overflow).
    check: F2,
}

impl ProvisionalUpdate<'_> {
    /// Whether every new acceleration is finite.
    pub fn finite(&self) -> bool {
        self.check.lo().is_finite() && self.check.hi().is_finite()
    }
}

impl SolvedRows for ProvisionalUpdate<'_> {
    #[inline(always)]
    fn pair(&mut self, i: usize, x: F2) {
        let k = i / 2;
        debug_assert!(i.is_multiple_of(2));
        assert!(k < self.u.len());
        let (u, v, a) = (
            F2::load(&self.u[k]),
            F2::load(&self.v[k]),
            F2::load(&self.a[k]),
        );
        let an = self
            .a0
            .mul(x.sub(u))
            .sub(self.a2.mul(v))
            .sub(self.a3.mul(a));
        let vn = v.add(self.g1.mul(a).add(self.g2.mul(an)));
        self.check = self.check.add(an);
        vn.store(&mut self.v[k]);
        an.store(&mut self.a[k]);
    }
    #[inline(always)]
    fn row(&mut self, i: usize, x: f64) {
        let (a0, a2, a3) = (self.a0.lo(), self.a2.lo(), self.a3.lo());
        let (g1, g2) = (self.g1.lo(), self.g2.lo());
        let (k, l) = (i / 2, i % 2);
        let (u, v, a) = (self.u[k][l], self.v[k][l], self.a[k][l]);
        let an = a0 * (x - u) - a2 * v - a3 * a;
        self.v[k][l] = v + (g1 * a + g2 * an);
        self.a[k][l] = an;
        if !an.is_finite() {
            self.check = F2::splat(f64::NAN);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
