//! One-sided vertical-profile PSDs, S(Omega) in m^2/(rad/m) over the wavenumber Omega
//! in rad/m (paper Eqs. 2 and 3). To convert to cycles/m:
//! S(f) = 2 pi S(Omega).

use crate::units::Wavenumber;

#[derive(Clone, Debug)]
pub enum Spectrum {
    /// S = Av Oc^2 / ((O^2 + Or^2)(O^2 + Oc^2)).
    German { av: f64, omega_c: f64, omega_r: f64 },
    /// S = A / O^3.
    Sato { a: f64 },
    /// Tabulated (wavenumber rad/m, PSD m^2/(rad/m)), interpolated log-log.
    Table { omega: Vec<f64>, psd: Vec<f64> },
}

pub const GERMAN_LOW_AV: f64 = 4.032e-7;
pub const GERMAN_HIGH_AV: f64 = 1.080e-6;
pub const GERMAN_OMEGA_C: f64 = 0.8246;
pub const GERMAN_OMEGA_R: f64 = 0.0206;

impl Spectrum {
    pub fn german_low() -> Self {
        Spectrum::German {
            av: GERMAN_LOW_AV,
            omega_c: GERMAN_OMEGA_C,
            omega_r: GERMAN_OMEGA_R,
        }
    }
    pub fn german_high() -> Self {
        Spectrum::German {
            av: GERMAN_HIGH_AV,
            omega_c: GERMAN_OMEGA_C,
            omega_r: GERMAN_OMEGA_R,
        }
    }
    pub fn psd(&self, w: Wavenumber) -> f64 {
        let o = w.rad_per_m();
        match self {
            Spectrum::German {
                av,
                omega_c,
                omega_r,
            } => {
                av * omega_c * omega_c / ((o * o + omega_r * omega_r) * (o * o + omega_c * omega_c))
            }
            Spectrum::Sato { a } => a / (o * o * o),
            Spectrum::Table { omega, psd } => {
                if o <= omega[0] {
                    return psd[0];
                }
                if o >= omega[omega.len() - 1] {
                    return psd[psd.len() - 1];
                }
                let i = omega.partition_point(|&x| x <= o) - 1;
                let t = (o.ln() - omega[i].ln()) / (omega[i + 1].ln() - omega[i].ln());
                (psd[i].ln() + t * (psd[i + 1].ln() - psd[i].ln())).exp()
            }
        }
    }
}

/// A spectrum restricted to a wavelength band.
#[derive(Clone, Debug)]
pub struct Band {
    pub spectrum: Spectrum,
    pub min_wavelength_m: f64,
    pub max_wavelength_m: f64,
    pub label: String,
}

impl Band {
    pub fn omega_range(&self) -> (Wavenumber, Wavenumber) {
        (
            Wavenumber::from_wavelength_m(self.max_wavelength_m),
            Wavenumber::from_wavelength_m(self.min_wavelength_m),
        )
    }
    pub fn contains(&self, w: Wavenumber) -> bool {
        let (lo, hi) = self.omega_range();
        w.0 >= lo.0 && w.0 < hi.0
    }
    /// Integral of S over the band (the variance of a sample), by composite Simpson on
    /// a log grid (4000 intervals: relative error far below 1e-6 for these spectra).
    pub fn variance_m2(&self) -> f64 {
        let (lo, hi) = self.omega_range();
        let n = 4000;
        let (a, b) = (lo.0.ln(), hi.0.ln());
        let h = (b - a) / n as f64;
        let f = |s: f64| {
            let o = s.exp();
            self.spectrum.psd(Wavenumber(o)) * o
        };
        let mut sum = f(a) + f(b);
        for i in 1..n {
            sum += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        sum * h / 3.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    /// Known answers: German low over 0.5–80 m gives 2.07 mm, Sato (A = 3.15e-7) over
    /// 0.01–1 m gives 0.063 mm.
    #[test]
    fn band_standard_deviations() {
        let g = Band {
            spectrum: Spectrum::german_low(),
            min_wavelength_m: 0.5,
            max_wavelength_m: 80.0,
            label: "g".into(),
        };
        let sd = g.variance_m2().sqrt();
        assert!((sd - 2.07e-3).abs() / 2.07e-3 < 0.01, "German sd {sd}");
        let s = Band {
            spectrum: Spectrum::Sato { a: 3.15e-7 },
            min_wavelength_m: 0.01,
            max_wavelength_m: 1.0,
            label: "s".into(),
        };
        let sd = s.variance_m2().sqrt();
        assert!((sd - 0.063e-3).abs() / 0.063e-3 < 0.02, "Sato sd {sd}");
        // Closed form for Sato: A/2 (1/O1^2 - 1/O2^2).
        let (o1, o2) = (2.0 * std::f64::consts::PI, 200.0 * std::f64::consts::PI);
        let exact = 3.15e-7 / 2.0 * (1.0 / (o1 * o1) - 1.0 / (o2 * o2));
        assert!((s.variance_m2() - exact).abs() / exact < 1e-8);
    }
}
