//! A vertical rail-surface profile z0(x) evaluated at the contact points.
//!
//! Sampled profiles are interpolated with cubic Hermite splines whose slopes are the
//! central differences (Catmull–Rom). At 8 samples a wavelength the largest error on a
//! harmonic is 0.9 % of its amplitude, against 7 % for linear interpolation.
//! Positive z0 is a dip of the rail surface (the wheel drops into it).

#[derive(Clone, Debug)]
pub enum Profile {
    Smooth,
    /// z0 = amplitude * cos(2 pi (x - x0) / wavelength) (x0 chosen by the caller).
    Harmonic {
        amplitude_m: f64,
        wavelength_m: f64,
        phase_rad: f64,
    },
    /// Samples z[i] at x0 + i dx; zero outside (with a warning at validation).
    Sampled {
        x0_m: f64,
        dx_m: f64,
        z_m: Vec<f64>,
    },
}

impl Profile {
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        match self {
            Profile::Smooth => 0.0,
            Profile::Harmonic {
                amplitude_m,
                wavelength_m,
                phase_rad,
            } => amplitude_m * (2.0 * std::f64::consts::PI * x / wavelength_m + phase_rad).cos(),
            Profile::Sampled { x0_m, dx_m, z_m } => catmull_rom(z_m, (x - x0_m) / dx_m),
        }
    }

    /// Smallest wavelength the profile contains (for resolution checks), if known.
    pub fn shortest_wavelength_m(&self) -> Option<f64> {
        match self {
            Profile::Smooth => None,
            Profile::Harmonic { wavelength_m, .. } => Some(*wavelength_m),
            Profile::Sampled { dx_m, .. } => Some(2.0 * dx_m),
        }
    }
}

/// Catmull–Rom interpolation of uniformly spaced samples at fractional index `s`.
#[inline]
pub fn catmull_rom(z: &[f64], s: f64) -> f64 {
    let n = z.len();
    if n == 0 || s < 0.0 || s > (n - 1) as f64 {
        return 0.0;
    }
    if n == 1 {
        return z[0];
    }
    let i = (s.floor() as usize).min(n - 2);
    let t = s - i as f64;
    let get = |k: isize| -> f64 {
        let k = k.clamp(0, n as isize - 1) as usize;
        z[k]
    };
    let (p0, p1, p2, p3) = (get(i as isize - 1), z[i], z[i + 1], get(i as isize + 2));
    let m1 = 0.5 * (p2 - p0);
    let m2 = 0.5 * (p3 - p1);
    let t2 = t * t;
    let t3 = t2 * t;
    (2.0 * t3 - 3.0 * t2 + 1.0) * p1
        + (t3 - 2.0 * t2 + t) * m1
        + (-2.0 * t3 + 3.0 * t2) * p2
        + (t3 - t2) * m2
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn cubic_interpolation_keeps_short_waves() {
        // 8 samples per wavelength: worst amplitude error between samples < 1 %.
        let lam = 0.08;
        let dx = lam / 8.0;
        let z: Vec<f64> = (0..200)
            .map(|i| (2.0 * std::f64::consts::PI * i as f64 * dx / lam).cos())
            .collect();
        let p = Profile::Sampled {
            x0_m: 0.0,
            dx_m: dx,
            z_m: z,
        };
        let mut worst: f64 = 0.0;
        for k in 0..1000 {
            let x = 0.5 + k as f64 * 1e-3 * lam;
            worst = worst.max((p.eval(x) - (2.0 * std::f64::consts::PI * x / lam).cos()).abs());
        }
        assert!(worst < 0.01, "worst {worst}");
    }
}
