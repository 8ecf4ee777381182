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

    /// The band whose centre `f` is, nominal or exact (within 2 %: the nominal
    /// centres differ from the exact ones by at most 1.3 %).
    pub fn at(f: FrequencyHz) -> Result<Band, crate::assess::AssessError> {
        let x = if f.0 > 0.0 && f.0.is_finite() {
            (10.0 * (f.0 / 1000.0).log10()).round() as i32
        } else {
            -30
        };
        let b = Band::new(x);
        if (f.0 / b.nominal_hz() - 1.0).abs() < 0.02 || (f.0 / b.centre.0 - 1.0).abs() < 0.02 {
            Ok(b)
        } else {
            Err(crate::assess::AssessError::NotABand {
                f_hz: f.0,
                nearest_hz: b.nominal_hz(),
            })
        }
    }

    /// The nominal centre (IEC 61260-1 Annex E: the R10 series), the name of the band.
    pub fn nominal_hz(&self) -> f64 {
        const R10: [f64; 10] = [1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0];
        let k = self.index + 30;
        R10[k.rem_euclid(10) as usize] * 10f64.powi(k.div_euclid(10))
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

    /// The band-limited signal of `x` followed by `tail` zeros: the filter's output
    /// over the record and while it rings out after it.
    pub fn apply_with_tail(&self, x: &[f64], tail: usize) -> Vec<f64> {
        let mut y: Vec<f64> = x.iter().map(|v| v * self.gain).collect();
        y.resize(x.len() + tail, 0.0);
        let mut tmp = vec![0.0; y.len()];
        for s in &self.sections {
            s.run(&y, &mut tmp);
            std::mem::swap(&mut y, &mut tmp);
        }
        y
    }
}

/// Samples after the end of a record over which a band's filter is followed while it
/// rings out: 24 / (pi B) seconds for a band B Hz wide. The slowest poles of the
/// 8-pole Butterworth band-pass decay as exp(-sin(pi/8) pi B t), so its impulse
/// response has lost more than 60 dB by then (tested: less than 1e-6 of its energy
/// lies beyond), and the band keeps the energy the filter's delay would otherwise
/// push past the end of the record.
pub fn ring_out_samples(band: &Band, fs: FrequencyHz) -> usize {
    let b = band.upper.0 - band.lower.0;
    (24.0 / (std::f64::consts::PI * b) * fs.0).ceil() as usize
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    const FS: FrequencyHz = FrequencyHz(4096.0);

    fn levels(x: &[f64], lowest: FrequencyHz) -> crate::assess::Levels {
        let s = crate::assess::Settings {
            lowest,
            highest: None,
            window_s: 1.0,
        };
        crate::assess::assess(x, FS, &s).unwrap()
    }

    fn sine(f: f64, amplitude: f64, seconds: f64) -> Vec<f64> {
        let n = (seconds * FS.0) as usize;
        (0..n)
            .map(|i| amplitude * (2.0 * std::f64::consts::PI * f * i as f64 / FS.0).sin())
            .collect()
    }

    /// `x` switched on and off by half-cosine ramps of `ramp` samples.
    pub(crate) fn switched(x: &[f64], ramp: f64) -> Vec<f64> {
        let n = x.len();
        x.iter()
            .enumerate()
            .map(|(i, v)| {
                let r = (i.min(n - 1 - i) as f64 / ramp).min(1.0);
                v * (0.5 - 0.5 * (std::f64::consts::PI * r).cos())
            })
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

    /// A sine at a band's centre, switched on and off over 2 s (so that no switching
    /// transient spreads over the other bands): its RMS level in that band within 0.1 dB, at
    /// least 40 dB less two bands away, and a running RMS that equals the steady sine's.
    #[test]
    fn a_sine_at_a_centre_gives_its_rms_there_and_40_db_less_two_bands_away() {
        for x in [-20, -10, -5, -2] {
            let b = Band::new(x);
            let s = switched(&sine(b.centre.0, 2.0, 40.0), 2.0 * FS.0);
            let want = level_db(rms(&s));
            let l = levels(&s, Band::new(x - 2).centre);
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
        let n = (400.0 * FS.0) as usize;
        let x: Vec<f64> = (0..n).map(|_| StandardNormal.sample(&mut rng)).collect();
        let l = levels(&x, FrequencyHz(20.0));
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

    /// The class-1 mask of IEC 61260:1995 (ANSI S1.11-2004) for one-third-octave
    /// filters: the relative attenuation at the breakpoints of the octave mask (G^0,
    /// G^(1/8), G^(1/4), G^(3/8), G^(1/2), G, G², G³, G⁴) mapped to one-third octaves
    /// by the standard's formula 1 + (G^(1/6) − 1)/(G^(1/2) − 1) (Ω − 1) above the
    /// centre and its reciprocal below. IEC 61260-1:2014 keeps these breakpoints. Every
    /// band of the reference output rate (25 kHz, 1 Hz to 6.3 kHz) and of a coarse one.
    #[test]
    fn every_band_filter_meets_the_class_1_mask() {
        let g = 10f64.powf(0.3);
        // (octave exponent, least and largest relative attenuation in dB)
        let mask: [(f64, f64, f64); 10] = [
            (0.0, -0.3, 0.3),
            (0.125, -0.3, 0.4),
            (0.25, -0.3, 0.6),
            (0.375, -0.3, 1.3),
            (0.5, -0.3, 5.0),
            (0.5, 2.0, 5.0),
            (1.0, 17.5, f64::INFINITY),
            (2.0, 42.0, f64::INFINITY),
            (3.0, 61.0, f64::INFINITY),
            (4.0, 70.0, f64::INFINITY),
        ];
        let k = (g.powf(1.0 / 6.0) - 1.0) / (g.sqrt() - 1.0);
        for fs in [FrequencyHz(25_000.0), FrequencyHz(2_000.0)] {
            let bands = Band::series(FrequencyHz(1.0), fs);
            for b in &bands {
                let f = BandFilter::new(b, fs);
                for (i, &(e, lo, hi)) in mask.iter().enumerate() {
                    let mut omega = 1.0 + k * (g.powf(e) - 1.0);
                    // At the band edge itself the pass-band limit applies just inside
                    // and the stop-band limit just outside.
                    if i == 4 {
                        omega /= 1.0 + 1e-9;
                    } else if i == 5 {
                        omega *= 1.0 + 1e-9;
                    }
                    for r in [omega, 1.0 / omega] {
                        let fr = b.centre.0 * r;
                        if fr >= fs.0 / 2.0 {
                            continue;
                        }
                        let att = -20.0 * f.magnitude(FrequencyHz(fr), fs).log10();
                        assert!(
                            att >= lo - 1e-6 && att <= hi + 1e-6,
                            "fs {} band {} Hz at {fr} Hz: {att} dB outside [{lo}, {hi}]",
                            fs.0,
                            b.nominal_hz()
                        );
                    }
                }
            }
        }
    }

    /// The ring-out: less than 1e-6 of the impulse response's energy lies beyond it.
    #[test]
    fn the_filters_ring_out_within_the_tail() {
        let fs = FrequencyHz(2_000.0);
        for b in [Band::new(-30), Band::new(-20), Band::new(-10)] {
            let tail = ring_out_samples(&b, fs);
            let y = BandFilter::new(&b, fs).apply_with_tail(&[1.0], 3 * tail);
            let total: f64 = y.iter().map(|v| v * v).sum();
            let beyond: f64 = y[tail..].iter().map(|v| v * v).sum();
            assert!(
                beyond < 1e-6 * total,
                "band {}: {}",
                b.index,
                beyond / total
            );
        }
    }

    #[test]
    fn nominal_centres() {
        let names: Vec<f64> = (-30..=-20).map(|x| Band::new(x).nominal_hz()).collect();
        assert_eq!(
            names,
            [1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0]
        );
        assert_eq!(Band::new(8).nominal_hz(), 6300.0);
        assert_eq!(Band::at(FrequencyHz(3.15)).unwrap().index, -25);
        assert_eq!(Band::at(FrequencyHz(1000.0)).unwrap().index, 0);
        assert!(Band::at(FrequencyHz(1.12)).is_err());
    }

    #[test]
    fn the_running_rms_of_a_steady_sine_is_its_rms() {
        let s = sine(50.0, 3.0, 4.0);
        let r = max_running_rms(&s, FS.0 as usize).unwrap();
        assert!((r - 3.0 / 2f64.sqrt()).abs() < 1e-3 * r);
        assert_eq!(max_running_rms(&s, s.len() + 1), None);
    }
}
