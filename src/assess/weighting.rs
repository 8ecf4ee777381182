//! Frequency weightings of whole-body vertical vibration.
//!
//! - **Wk** of ISO 2631-1:1997, with the filter definition of ISO 8041 (band limiting
//!   0.4–100 Hz, an acceleration–velocity transition at 12.5 Hz and an upward step
//!   between 2.37 and 3.35 Hz), as a time-domain filter: its four analogue second-order
//!   sections mapped by the bilinear transform.
//! - The **vertical (z) weighting of ISO 2631:1985**, the one GB 10070 and GB 10071
//!   use for the Z-vibration level VLz: weighting factors in dB of the one-third-octave
//!   bands 1–80 Hz (0 dB from 4 to 8 Hz, 1 dB a band less below, 2 dB a band less
//!   above), applied to band levels.

use std::f64::consts::PI;

use crate::units::FrequencyHz;

/// Parameters of an ISO 8041 weighting filter (frequencies in Hz).
#[derive(Clone, Copy, Debug)]
pub struct Iso8041 {
    /// High-pass and low-pass band limits (second-order Butterworth, Q = 1/√2).
    pub f1: f64,
    pub f2: f64,
    /// Acceleration–velocity transition: (1 + s/ω3) / (1 + s/(Q4 ω4) + s²/ω4²).
    pub f3: f64,
    pub f4: f64,
    pub q4: f64,
    /// Upward step: (s² + s ω5/Q5 + ω5²) / (s² + s ω6/Q6 + ω6²).
    pub f5: f64,
    pub q5: f64,
    pub f6: f64,
    pub q6: f64,
}

/// Wk, vertical whole-body vibration (ISO 2631-1:1997 Table A.2, ISO 8041).
pub const WK: Iso8041 = Iso8041 {
    f1: 0.4,
    f2: 100.0,
    f3: 12.5,
    f4: 12.5,
    q4: 0.63,
    f5: 2.37,
    q5: 0.91,
    f6: 3.35,
    q6: 0.91,
};

/// An analogue second-order section (b2 s² + b1 s + b0) / (a2 s² + a1 s + a0).
#[derive(Clone, Copy, Debug)]
struct Analogue {
    b: [f64; 3],
    a: [f64; 3],
}

impl Analogue {
    fn gain(&self, w: f64) -> f64 {
        let ev = |c: &[f64; 3]| (c[0] - c[2] * w * w).hypot(c[1] * w);
        ev(&self.b) / ev(&self.a)
    }
}

impl Iso8041 {
    /// The analogue sections, their frequencies pre-warped for the bilinear transform
    /// at `fs` (None: the definition itself).
    fn sections(&self, fs: Option<f64>) -> [Analogue; 4] {
        let w = |f: f64| match fs {
            Some(fs) => 2.0 * fs * (PI * f / fs).tan(),
            None => 2.0 * PI * f,
        };
        let q1 = std::f64::consts::FRAC_1_SQRT_2;
        let (w1, w2, w3, w4, w5, w6) = (
            w(self.f1),
            w(self.f2),
            w(self.f3),
            w(self.f4),
            w(self.f5),
            w(self.f6),
        );
        [
            Analogue {
                b: [0.0, 0.0, 1.0],
                a: [w1 * w1, w1 / q1, 1.0],
            },
            Analogue {
                b: [w2 * w2, 0.0, 0.0],
                a: [w2 * w2, w2 / q1, 1.0],
            },
            Analogue {
                b: [1.0, 1.0 / w3, 0.0],
                a: [1.0, 1.0 / (self.q4 * w4), 1.0 / (w4 * w4)],
            },
            Analogue {
                b: [w5 * w5, w5 / self.q5, 1.0],
                a: [w6 * w6, w6 / self.q6, 1.0],
            },
        ]
    }

    /// |W(f)| of the analogue definition.
    pub fn analogue_magnitude(&self, f: FrequencyHz) -> f64 {
        let w = 2.0 * PI * f.0;
        self.sections(None).iter().map(|s| s.gain(w)).product()
    }

    /// The weighting as a digital filter at sampling rate `fs`: each section's
    /// frequencies pre-warped, then mapped by the bilinear transform.
    pub fn digital(&self, fs: FrequencyHz) -> WeightingFilter {
        let k = 2.0 * fs.0;
        let sections = self
            .sections(Some(fs.0))
            .iter()
            .map(|s| {
                // s -> k (1 - z^-1) / (1 + z^-1), then normalised by the z^0 term.
                let (b, a) = (s.b, s.a);
                let num = [
                    b[0] + b[1] * k + b[2] * k * k,
                    2.0 * b[0] - 2.0 * b[2] * k * k,
                    b[0] - b[1] * k + b[2] * k * k,
                ];
                let den = [
                    a[0] + a[1] * k + a[2] * k * k,
                    2.0 * a[0] - 2.0 * a[2] * k * k,
                    a[0] - a[1] * k + a[2] * k * k,
                ];
                [
                    num[0] / den[0],
                    num[1] / den[0],
                    num[2] / den[0],
                    den[1] / den[0],
                    den[2] / den[0],
                ]
            })
            .collect();
        WeightingFilter { sections, fs: fs.0 }
    }
}

/// A weighting as cascaded digital biquads `[b0, b1, b2, a1, a2]`.
#[derive(Clone, Debug)]
pub struct WeightingFilter {
    sections: Vec<[f64; 5]>,
    fs: f64,
}

impl WeightingFilter {
    /// |H(e^{iω})| at `f`.
    pub fn magnitude(&self, f: FrequencyHz) -> f64 {
        let w = 2.0 * PI * f.0 / self.fs;
        let (c1, s1, c2, s2) = (w.cos(), w.sin(), (2.0 * w).cos(), (2.0 * w).sin());
        self.sections
            .iter()
            .map(|c| {
                let num = (c[0] + c[1] * c1 + c[2] * c2, -c[1] * s1 - c[2] * s2);
                let den = (1.0 + c[3] * c1 + c[4] * c2, -c[3] * s1 - c[4] * s2);
                num.0.hypot(num.1) / den.0.hypot(den.1)
            })
            .product()
    }

    /// The weighted signal of `x` followed by `tail` zeros.
    pub fn apply_with_tail(&self, x: &[f64], tail: usize) -> Vec<f64> {
        let mut y = x.to_vec();
        y.resize(x.len() + tail, 0.0);
        for c in &self.sections {
            let (mut s1, mut s2) = (0.0, 0.0);
            for v in y.iter_mut() {
                let xi = *v;
                let out = c[0] * xi + s1;
                s1 = c[1] * xi - c[3] * out + s2;
                s2 = c[2] * xi - c[4] * out;
                *v = out;
            }
        }
        y
    }

    /// Samples over which the weighting rings out after a record: its slowest pole is
    /// the 0.4 Hz high-pass (decay rate ω1 / √2); 60 dB of decay take 6.9 √2 / ω1 s.
    pub fn ring_out_samples(&self, weighting: &Iso8041) -> usize {
        let w1 = 2.0 * PI * weighting.f1;
        (6.91 * std::f64::consts::SQRT_2 / w1 * self.fs).ceil() as usize
    }
}

/// The ISO 2631:1985 vertical weighting of the one-third-octave band with centre `f`
/// (dB), or None outside 1–80 Hz (the standard's range; GB 10070 and GB 10071).
pub fn iso2631_1985_vertical_db(band_index: i32) -> Option<f64> {
    // Band index x: f = 1000 Hz · 10^(x/10); 1 Hz is x = -30, 4 Hz -24, 8 Hz -21,
    // 80 Hz -11.
    match band_index {
        -30..=-24 => Some((band_index + 24) as f64),
        -23..=-21 => Some(0.0),
        -20..=-11 => Some(-2.0 * (band_index + 21) as f64),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ISO 2631-1:1997 Table 3: Wk at the nominal one-third-octave frequencies (the
    /// weighting factor times 1000), 0.1–400 Hz.
    const WK_TABLE: &[(f64, f64)] = &[
        (0.1, 31.2),
        (0.125, 48.6),
        (0.16, 79.0),
        (0.2, 121.0),
        (0.25, 182.0),
        (0.315, 263.0),
        (0.4, 352.0),
        (0.5, 418.0),
        (0.63, 459.0),
        (0.8, 477.0),
        (1.0, 482.0),
        (1.25, 484.0),
        (1.6, 494.0),
        (2.0, 531.0),
        (2.5, 631.0),
        (3.15, 804.0),
        (4.0, 967.0),
        (5.0, 1039.0),
        (6.3, 1054.0),
        (8.0, 1036.0),
        (10.0, 988.0),
        (12.5, 902.0),
        (16.0, 768.0),
        (20.0, 636.0),
        (25.0, 513.0),
        (31.5, 405.0),
        (40.0, 314.0),
        (50.0, 246.0),
        (63.0, 186.0),
        (80.0, 132.0),
        (100.0, 88.7),
        (125.0, 54.0),
        (160.0, 28.5),
        (200.0, 15.2),
        (250.0, 7.9),
        (315.0, 3.98),
        (400.0, 1.95),
    ];

    /// The digital Wk at the output sampling rates trackdyn uses (25 kHz for the
    /// reference scenario; 8 and 2 kHz as coarser ones, up to a fortieth of the
    /// sampling rate (at 25 kHz: every tabulated frequency), where the bilinear transform's distortion of the steep roll-off
    /// above 100 Hz stays below 1 %) against the tabulated factors within
    /// 1 % (0.09 dB). The table gives three significant figures (up to 0.6 % of
    /// rounding), so 1 % is what the table can tell; it is well inside the tolerances
    /// ISO 8041 sets on an instrument's weighting at every tabulated frequency.
    #[test]
    fn wk_matches_the_tabulated_factors() {
        for fs in [25_000.0, 8_000.0, 2_000.0] {
            let d = WK.digital(FrequencyHz(fs));
            for &(f, want) in WK_TABLE {
                if f > fs / 40.0 {
                    continue;
                }
                let got = 1000.0 * d.magnitude(FrequencyHz(f));
                let ana = 1000.0 * WK.analogue_magnitude(FrequencyHz(f));
                assert!(
                    (got / want - 1.0).abs() < 0.01,
                    "fs {fs}: {f} Hz: {got} against {want}"
                );
                assert!((ana / want - 1.0).abs() < 0.01, "{f} Hz analogue {ana}");
            }
        }
    }

    /// The filter in the time domain: a steady sine comes out scaled by |W(f)|.
    #[test]
    fn a_sine_through_wk_is_scaled_by_its_factor() {
        let fs = 4000.0;
        let d = WK.digital(FrequencyHz(fs));
        for f in [1.0, 5.0, 40.0] {
            let n = (30.0 * fs) as usize;
            let x: Vec<f64> = (0..n)
                .map(|i| (2.0 * PI * f * i as f64 / fs).sin())
                .collect();
            let y = d.apply_with_tail(&x, 0);
            let tail = &y[n / 2..];
            let rms = (tail.iter().map(|v| v * v).sum::<f64>() / tail.len() as f64).sqrt();
            let want = d.magnitude(FrequencyHz(f)) / 2f64.sqrt();
            assert!(
                (rms / want - 1.0).abs() < 2e-3,
                "{f} Hz: {rms} against {want}"
            );
        }
    }

    /// ISO 2631:1985 z-axis factors: 0.5 at 1 Hz (−6 dB), 1 from 4 to 8 Hz, 0.1 at
    /// 80 Hz (−20 dB); the dB values are 20 log10 of 0.5 √f below 4 Hz and 8/f above
    /// 8 Hz, rounded to whole decibels.
    #[test]
    fn the_1985_vertical_weighting() {
        assert_eq!(iso2631_1985_vertical_db(-30), Some(-6.0));
        assert_eq!(iso2631_1985_vertical_db(-24), Some(0.0));
        assert_eq!(iso2631_1985_vertical_db(-21), Some(0.0));
        assert_eq!(iso2631_1985_vertical_db(-20), Some(-2.0));
        assert_eq!(iso2631_1985_vertical_db(-11), Some(-20.0));
        assert_eq!(iso2631_1985_vertical_db(-31), None);
        assert_eq!(iso2631_1985_vertical_db(-10), None);
        for x in -30..=-11 {
            let f = 1000.0 * 10f64.powf(x as f64 / 10.0);
            let factor = if f < 4.0 {
                0.5 * f.sqrt()
            } else if f <= 8.0 {
                1.0
            } else {
                8.0 / f
            };
            let db = iso2631_1985_vertical_db(x).unwrap();
            assert!((db - 20.0 * factor.log10()).abs() < 0.5, "{f} Hz: {db}");
        }
    }
}
