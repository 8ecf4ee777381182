//! Newmark's method. The default is the average-acceleration rule (beta = 1/4,
//! gamma = 1/2): unconditionally stable, no numerical damping, second-order accurate,
//! and for a linear undamped system it conserves the discrete energy exactly, which the
//! tests use as a check of assembly and integration. Its period error, about
//! (omega dt)^2/12, sets the time step (docs/convergence.md).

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
