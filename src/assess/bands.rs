//! One-third-octave band levels of a time history (IEC 61260-1:2014, base-10 bands).
//!
//! Band x has the exact mid-band frequency f_m = 1000 Hz · 10^(x/10) and the edges
//! f_m · 10^(∓1/20); x = −30 is the 1 Hz band. Each band is filtered in the time domain
//! by an 8-pole Butterworth band-pass (a 4th-order low-pass prototype, four second-order
//! sections, the edges pre-warped for the bilinear transform), which has 0 dB at f_m,
//! −3 dB at the edges and 49 dB of attenuation two bands away. Levels are in dB re
//! 1e-6 m/s² (ISO 1683), as RMS over the whole record and as the maximum of a running
//! RMS over a window (1 s by default).

use crate::units::FrequencyHz;

/// Reference value of acceleration levels, m/s² (ISO 1683).
pub const REFERENCE_M_S2: f64 = 1e-6;

/// One band of the base-10 one-third-octave series.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Band {
    /// The band number x: f_m = 1000 Hz · 10^(x/10).
    pub index: i32,
    pub centre: FrequencyHz,
    pub lower: FrequencyHz,
    pub upper: FrequencyHz,
}

impl Band {
    pub fn new(index: i32) -> Band {
        let fm = 1000.0 * 10f64.powf(index as f64 / 10.0);
        Band {
            index,
            centre: FrequencyHz(fm),
            lower: FrequencyHz(fm * 10f64.powf(-0.05)),
            upper: FrequencyHz(fm * 10f64.powf(0.05)),
        }
    }

    /// The bands from the one centred at `lowest` (or the next above it) up to the
    /// highest whose upper edge lies below a third of the sampling rate `fs`.
    pub fn series(lowest: FrequencyHz, fs: FrequencyHz) -> Vec<Band> {
        let first = (10.0 * (lowest.0 / 1000.0).log10() - 1e-6).ceil() as i32;
        (first..)
            .map(Band::new)
            .take_while(|b| b.upper.0 < fs.0 / 3.0)
            .collect()
    }
}

/// A second-order section, transposed direct form II.
#[derive(Clone, Copy, Debug)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
}

impl Biquad {
    fn run(&self, x: &[f64], y: &mut [f64]) {
        let (mut s1, mut s2) = (0.0, 0.0);
        for (xi, yi) in x.iter().zip(y.iter_mut()) {
            let out = self.b[0] * xi + s1;
            s1 = self.b[1] * xi - self.a[0] * out + s2;
            s2 = self.b[2] * xi - self.a[1] * out;
            *yi = out;
        }
    }

    /// |H(e^{iω})|.
    fn gain(&self, w: f64) -> f64 {
        let (c1, s1, c2, s2) = (w.cos(), w.sin(), (2.0 * w).cos(), (2.0 * w).sin());
        let num = (
            self.b[0] + self.b[1] * c1 + self.b[2] * c2,
            -self.b[1] * s1 - self.b[2] * s2,
        );
        let den = (
            1.0 + self.a[0] * c1 + self.a[1] * c2,
            -self.a[0] * s1 - self.a[1] * s2,
        );
        (num.0.hypot(num.1)) / (den.0.hypot(den.1))
    }
}

/// Order of the low-pass prototype: the band-pass has twice as many poles.
const PROTOTYPE_ORDER: usize = 4;

/// The band-pass filter of one band at sampling rate `fs`: its sections and overall gain.
#[derive(Clone, Debug)]
pub struct BandFilter {
    sections: Vec<Biquad>,
    gain: f64,
}

impl BandFilter {
    pub fn new(band: &Band, fs: FrequencyHz) -> BandFilter {
        let t = 1.0 / fs.0;
        let k = 2.0 / t;
        // Pre-warped analogue edges, centre and bandwidth (rad/s).
        let warp = |f: f64| k * (std::f64::consts::PI * f * t).tan();
        let (w1, w2) = (warp(band.lower.0), warp(band.upper.0));
        let (w0sq, bw) = (w1 * w2, w2 - w1);
        let n = PROTOTYPE_ORDER;
        let mut sections = Vec::with_capacity(n);
        // Butterworth prototype poles in the upper half plane; each with its conjugate
        // gives, through s -> (s² + w0²) / (B s), two conjugate band-pass pole pairs.
        for j in 0..n / 2 {
            let theta = std::f64::consts::PI * (2 * j + n + 1) as f64 / (2 * n) as f64;
            let p = (theta.cos(), theta.sin()); // p = -sin + i cos form; Re < 0
                                                // Roots of s² - p B s + w0² = 0: s = (p B ± sqrt(p² B² - 4 w0²)) / 2.
            let pb = (p.0 * bw, p.1 * bw);
            let disc = (pb.0 * pb.0 - pb.1 * pb.1 - 4.0 * w0sq, 2.0 * pb.0 * pb.1);
            let r = disc.0.hypot(disc.1).sqrt();
            let phi = disc.1.atan2(disc.0) / 2.0;
            let sq = (r * phi.cos(), r * phi.sin());
            for sign in [1.0, -1.0] {
                let q = ((pb.0 + sign * sq.0) / 2.0, (pb.1 + sign * sq.1) / 2.0);
                // Section s / (s² - 2 Re q s + |q|²), by the bilinear transform.
                let a1 = -2.0 * q.0;
                let a0 = q.0 * q.0 + q.1 * q.1;
                let d0 = k * k + a1 * k + a0;
                sections.push(Biquad {
                    b: [k / d0, 0.0, -k / d0],
                    a: [(2.0 * a0 - 2.0 * k * k) / d0, (k * k - a1 * k + a0) / d0],
                });
            }
        }
        let w0 = 2.0 * std::f64::consts::PI * band.centre.0 * t;
        let g: f64 = sections.iter().map(|s| s.gain(w0)).product();
        BandFilter {
            sections,
            gain: 1.0 / g,
        }
    }

    /// |H| at frequency `f` (1 at the band's centre).
    pub fn magnitude(&self, f: FrequencyHz, fs: FrequencyHz) -> f64 {
        let w = 2.0 * std::f64::consts::PI * f.0 / fs.0;
        self.gain * self.sections.iter().map(|s| s.gain(w)).product::<f64>()
    }

    /// The band-limited signal.
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        let mut y: Vec<f64> = x.iter().map(|v| v * self.gain).collect();
        let mut tmp = vec![0.0; x.len()];
        for s in &self.sections {
            s.run(&y, &mut tmp);
            std::mem::swap(&mut y, &mut tmp);
        }
        y
    }
}

/// A level in dB re `REFERENCE_M_S2` of a root-mean-square acceleration.
pub fn level_db(rms_m_s2: f64) -> f64 {
    20.0 * (rms_m_s2 / REFERENCE_M_S2).log10()
}

/// The root mean square of `x`.
pub fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt()
}

/// The largest RMS over `window` consecutive samples (`None` if the record is shorter).
pub fn max_running_rms(x: &[f64], window: usize) -> Option<f64> {
    if window == 0 || window > x.len() {
        return None;
    }
    let mut sum: f64 = x[..window].iter().map(|v| v * v).sum();
    let mut best = sum;
    for i in window..x.len() {
        sum += x[i] * x[i] - x[i - window] * x[i - window];
        best = best.max(sum);
    }
    Some((best.max(0.0) / window as f64).sqrt())
}

/// The levels of one time history in each band.
#[derive(Clone, Debug)]
pub struct BandLevels {
    pub bands: Vec<Band>,
    /// RMS over the whole record, dB re 1e-6 m/s².
    pub rms_db: Vec<f64>,
    /// The maximum of the running RMS over the window, dB re 1e-6 m/s².
    pub max_running_db: Vec<f64>,
}

/// Why band levels cannot be formed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum BandError {
    #[error("running RMS window = {window_s} s: longer than the record ({record_s} s)")]
    WindowTooLong { window_s: f64, record_s: f64 },
    #[error("no one-third-octave band from {lowest_hz} Hz lies below a third of the sampling rate ({fs_hz} Hz)")]
    NoBand { lowest_hz: f64, fs_hz: f64 },
}

/// The band levels of the acceleration `x` (m/s²) sampled at `fs`, from the band at
/// `lowest` up, with a running-RMS window of `window_s`.
pub fn band_levels(
    x: &[f64],
    fs: FrequencyHz,
    lowest: FrequencyHz,
    window_s: f64,
) -> Result<BandLevels, BandError> {
    let window = (window_s * fs.0).round() as usize;
    let record_s = x.len() as f64 / fs.0;
    if window == 0 || window > x.len() {
        return Err(BandError::WindowTooLong { window_s, record_s });
    }
    let bands = Band::series(lowest, fs);
    if bands.is_empty() {
        return Err(BandError::NoBand {
            lowest_hz: lowest.0,
            fs_hz: fs.0,
        });
    }
    let (mut rms_db, mut max_running_db) = (Vec::new(), Vec::new());
    for b in &bands {
        let y = BandFilter::new(b, fs).apply(x);
        rms_db.push(level_db(rms(&y)));
        max_running_db.push(level_db(max_running_rms(&y, window).unwrap_or(0.0)));
    }
    Ok(BandLevels {
        bands,
        rms_db,
        max_running_db,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    const FS: FrequencyHz = FrequencyHz(4096.0);

    fn sine(f: f64, amplitude: f64, seconds: f64) -> Vec<f64> {
        let n = (seconds * FS.0) as usize;
        (0..n)
            .map(|i| amplitude * (2.0 * std::f64::consts::PI * f * i as f64 / FS.0).sin())
            .collect()
    }

    #[test]
    fn the_base_ten_series() {
        let b = Band::new(-30);
        assert!((b.centre.0 - 1.0).abs() < 1e-12);
        assert!((Band::new(0).centre.0 - 1000.0).abs() < 1e-9);
        // Adjacent bands share their edges; the ratio of centres is 10^(1/10).
        let (a, c) = (Band::new(10), Band::new(11));
        assert!((a.upper.0 - c.lower.0).abs() < 1e-9 * a.upper.0);
        assert!((c.centre.0 / a.centre.0 - 10f64.powf(0.1)).abs() < 1e-12);
        let s = Band::series(FrequencyHz(1.0), FS);
        assert_eq!(s[0].index, -30);
        let last = s.last().unwrap();
        assert!(last.upper.0 < FS.0 / 3.0 && Band::new(last.index + 1).upper.0 >= FS.0 / 3.0);
    }

    /// The filter's shape: 0 dB at the centre, −3 dB at the edges (Butterworth), and the
    /// attenuation of an 8-pole Butterworth band-pass, 10 log10(1 + Ω^8) with
    /// Ω the band-pass transform of the (pre-warped) frequency, two bands away (49 dB).
    #[test]
    fn the_filters_are_butterworth_band_passes() {
        for x in [-30, -20, -10, -2, 0] {
            let b = Band::new(x);
            let f = BandFilter::new(&b, FS);
            let db = |fr: f64| 20.0 * f.magnitude(FrequencyHz(fr), FS).log10();
            assert!(db(b.centre.0).abs() < 1e-9, "band {x} centre");
            assert!(
                (db(b.lower.0) + 3.0103).abs() < 0.01,
                "band {x} lower edge {}",
                db(b.lower.0)
            );
            assert!((db(b.upper.0) + 3.0103).abs() < 0.01, "band {x} upper edge");
            // The bilinear transform maps f to tan(pi f / fs): in those frequencies the
            // digital filter is the analogue Butterworth exactly.
            let w = |fr: f64| (std::f64::consts::PI * fr / FS.0).tan();
            let (w1, w2) = (w(b.lower.0), w(b.upper.0));
            let w0 = (w1 * w2).sqrt();
            for two in [b.centre.0 * 10f64.powf(0.2), b.centre.0 * 10f64.powf(-0.2)] {
                let omega = (w(two) / w0 - w0 / w(two)) / ((w2 - w1) / w0);
                let want = -10.0 * (1.0 + omega.powi(8)).log10();
                assert!(
                    (db(two) - want).abs() < 1e-4,
                    "band {x}: {} against {want}",
                    db(two)
                );
                assert!(want < -40.0, "band {x}: {want}");
            }
        }
    }

    /// A sine at a band's centre, switched on over 2 s (so that no start-up transient
    /// spreads over the other bands): its RMS level in that band within 0.1 dB, at
    /// least 40 dB less two bands away, and a running RMS that equals the steady sine's.
    #[test]
    fn a_sine_at_a_centre_gives_its_rms_there_and_40_db_less_two_bands_away() {
        for x in [-20, -10, -5, -2] {
            let b = Band::new(x);
            let ramp = 2.0 * FS.0;
            let s: Vec<f64> = sine(b.centre.0, 2.0, 40.0)
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    let r = (i as f64 / ramp).min(1.0);
                    v * (0.5 - 0.5 * (std::f64::consts::PI * r).cos())
                })
                .collect();
            let want = level_db(rms(&s));
            let l = band_levels(&s, FS, Band::new(x - 2).centre, 1.0).unwrap();
            let at = |ix: i32| l.bands.iter().position(|c| c.index == ix).unwrap();
            let got = l.rms_db[at(x)];
            assert!((got - want).abs() < 0.1, "band {x}: {got} against {want}");
            for other in [x - 2, x + 2] {
                let o = l.rms_db[at(other)];
                assert!(o < want - 40.0, "band {other}: {o} against {want}");
            }
            let steady = level_db(2.0 / 2f64.sqrt());
            let run = l.max_running_db[at(x)];
            assert!(
                (run - steady).abs() < 0.1,
                "band {x}: running {run} against {steady}"
            );
        }
    }

    #[test]
    fn white_noise_rises_by_the_bandwidth_ratio() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let n = (120.0 * FS.0) as usize;
        let x: Vec<f64> = (0..n).map(|_| StandardNormal.sample(&mut rng)).collect();
        let l = band_levels(&x, FS, FrequencyHz(20.0), 1.0).unwrap();
        // 1 dB a band (10 log10 of the ratio of bandwidths, 10^0.1), from 20 Hz to 1 kHz.
        for i in 1..l.bands.len() {
            if l.bands[i].centre.0 > 1000.0 {
                break;
            }
            let rise = l.rms_db[i] - l.rms_db[i - 1];
            assert!(
                (rise - 1.0).abs() < 0.5,
                "band {}: rise {rise}",
                l.bands[i].index
            );
        }
    }

    #[test]
    fn the_running_rms_of_a_steady_sine_is_its_rms() {
        let s = sine(50.0, 3.0, 4.0);
        let r = max_running_rms(&s, FS.0 as usize).unwrap();
        assert!((r - 3.0 / 2f64.sqrt()).abs() < 1e-3 * r);
        assert_eq!(max_running_rms(&s, s.len() + 1), None);
    }

    #[test]
    fn bad_input_is_named() {
        let s = sine(50.0, 1.0, 0.5);
        assert_eq!(
            band_levels(&s, FS, FrequencyHz(1.0), 1.0).unwrap_err(),
            BandError::WindowTooLong {
                window_s: 1.0,
                record_s: 0.5
            }
        );
        assert!(matches!(
            band_levels(&s, FS, FrequencyHz(5000.0), 0.1),
            Err(BandError::NoBand { .. })
        ));
    }
}
