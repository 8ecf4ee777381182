//! The path from the tunnel to a receiver: the forces the mat (or CA mortar) puts into
//! the tunnel, node by node, carried to the receiver by the 2.5D ground model's
//! transfer functions (`ground::solver::system`), which, the model being uniform along the
//! track, depend only on each node's distance along the track from the receiver.
//!
//! - [`PathTable`]: one receiver's transfer functions H(d, f) (vertical displacement per
//!   newton of the track's vertical force), at the solved frequencies and the distances
//!   the nodes need; between solved frequencies H is interpolated in magnitude (log-log)
//!   and phase after removing the delay of a wave from the source at the slowest
//!   Rayleigh speed ([`PathTable::at`]).
//! - [`node_spectra`]: the record's node forces, tapered, zero-padded and transformed.
//! - [`coherent`]: U(f) = Σₙ Fₙ(f) H(|x_r − xₙ|, f), every node's phase kept.
//! - [`to_time`]: back to the time domain, as displacement, velocity or acceleration.
//! - [`fta_estimate`]: the FTA-style estimate (force density level plus line-source
//!   transfer mobility, the sources incoherent), the cross-check.
//!
//! Time convention e^{iωt}, as the ground model's (hysteretic moduli E(1 + iη)).

use num_complex::Complex64 as C;
use realfft::RealFftPlanner;
use std::f64::consts::PI;

use crate::assess::bands::Band;

/// One receiver's transfer functions from the track's vertical force (both rails, the
/// whole slab width) to its vertical displacement, m/N.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct PathTable {
    /// Solved frequencies, ascending.
    pub frequencies_hz: Vec<f64>,
    /// Distances along the track from the receiver, ascending.
    pub distances_m: Vec<f64>,
    /// H per frequency, per distance: [re, im] (serialised as pairs).
    pub h: Vec<Vec<[f64; 2]>>,
    /// The receiver's distance in the cross-section from the source.
    pub section_distance_m: f64,
    /// The speed of the delay removed before interpolating in frequency (the slowest
    /// Rayleigh speed of the ground).
    pub reference_speed_m_s: f64,
    /// The frequency up to which H is held at the highest solved frequency's values
    /// (the upper edge of the highest band); above it H rolls off to zero over one
    /// one-third octave (a raised cosine, so that the receivers' time histories do not
    /// ring as behind a brick wall). Below the lowest solved frequency H is held (the
    /// quasi-static response of the lowest, towards 0 Hz).
    pub highest_hz: f64,
}

/// The roll-off above `highest_hz` spans this ratio of frequencies: one third of an
/// octave.
pub const ROLL_OFF_RATIO: f64 = 1.259_921_049_894_873_2;

impl PathTable {
    /// The index of distance `d` in the table (within 1 µm), if it holds it.
    pub fn distance_index(&self, d: f64) -> Option<usize> {
        let i = self.distances_m.partition_point(|&x| x < d - 1e-6);
        (i < self.distances_m.len() && (self.distances_m[i] - d).abs() <= 1e-6).then_some(i)
    }

    fn delay_s(&self, d: f64) -> f64 {
        (d * d + self.section_distance_m * self.section_distance_m).sqrt()
            / self.reference_speed_m_s
    }

    /// The highest frequency at which H is not zero.
    pub fn top_hz(&self) -> f64 {
        self.highest_hz * ROLL_OFF_RATIO
    }

    /// H at frequency `f_hz` at every distance of the table, into `out`.
    ///
    /// Between two solved frequencies f₀ < f < f₁, with the delay τ(d) = r/c_R removed
    /// (r the distance from the source), the magnitude is interpolated linearly in log
    /// |H| against log f and the remaining phase linearly in f (its step taken within
    /// ±π). At the solved frequencies it is H itself. Outside the solved range it
    /// holds the end value's magnitude and remaining phase, rolled off above
    /// `highest_hz` (`ROLL_OFF_RATIO`).
    pub fn at(&self, f_hz: f64, out: &mut [C]) {
        let fs = &self.frequencies_hz;
        let zero = C::new(0.0, 0.0);
        if f_hz < 0.0 || f_hz >= self.top_hz() || fs.is_empty() {
            out.iter_mut().for_each(|v| *v = zero);
            return;
        }
        let roll = if f_hz > self.highest_hz {
            let t = (f_hz - self.highest_hz) / (self.top_hz() - self.highest_hz);
            0.5 * (1.0 + (PI * t).cos())
        } else {
            1.0
        };
        let k = fs.partition_point(|&x| x <= f_hz);
        let omega = 2.0 * PI * f_hz;
        let h = |i: usize, j: usize| C::new(self.h[i][j][0], self.h[i][j][1]);
        if k > 0 && fs[k - 1] == f_hz {
            for (j, o) in out.iter_mut().enumerate().take(self.distances_m.len()) {
                *o = h(k - 1, j) * roll;
            }
            return;
        }
        for (j, o) in out.iter_mut().enumerate().take(self.distances_m.len()) {
            let tau = self.delay_s(self.distances_m[j]);
            // the residual of solved frequency i: H e^{iωτ}
            let res = |i: usize| h(i, j) * C::from_polar(1.0, 2.0 * PI * fs[i] * tau);
            let r = if k == 0 {
                res(0)
            } else if k == fs.len() {
                res(fs.len() - 1)
            } else {
                let (r0, r1) = (res(k - 1), res(k));
                let t = (f_hz - fs[k - 1]) / (fs[k] - fs[k - 1]);
                let tl = (f_hz / fs[k - 1]).ln() / (fs[k] / fs[k - 1]).ln();
                let (a0, a1) = (r0.norm(), r1.norm());
                let mag = if a0 > 0.0 && a1 > 0.0 {
                    (a0.ln() + tl * (a1.ln() - a0.ln())).exp()
                } else {
                    a0 + t * (a1 - a0)
                };
                let (p0, mut dp) = (r0.arg(), r1.arg() - r0.arg());
                if dp > PI {
                    dp -= 2.0 * PI;
                } else if dp < -PI {
                    dp += 2.0 * PI;
                }
                C::from_polar(mag, p0 + t * dp)
            };
            *o = r * C::from_polar(roll, -omega * tau);
        }
    }
}

/// The forces a run's track put into the tunnel, node by node: what the path needs.
#[derive(Clone, Debug)]
pub struct SourceRecord {
    /// Samples per second.
    pub sampling_hz: f64,
    /// Each node's position along the track, m.
    pub node_along_m: Vec<f64>,
    /// Each node's share of the slab's width, m along the track (its tributary length).
    pub node_length_m: Vec<f64>,
    /// Force into the tunnel (downwards positive) per node, per sample, N; node-major.
    pub forces_n: Vec<Vec<f64>>,
    /// The samples are averages with a triangular weight over ±this (0: point
    /// samples); the spectra divide its response sinc²(f T) out.
    pub averaging_s: f64,
}

impl SourceRecord {
    pub fn samples(&self) -> usize {
        self.forces_n.first().map_or(0, Vec::len)
    }

    pub fn duration_s(&self) -> f64 {
        self.samples() as f64 / self.sampling_hz
    }
}

/// The node forces in the frequency domain: lines k·Δf up to the highest frequency
/// of the path, for every node.
#[derive(Clone, Debug)]
pub struct NodeSpectra {
    /// The transform's length (the record zero-padded).
    pub n_fft: usize,
    pub sampling_hz: f64,
    /// Samples of the record itself (before the padding).
    pub record_samples: usize,
    /// [node][line] for lines 0..lines.
    pub lines: Vec<Vec<C>>,
}

impl NodeSpectra {
    pub fn line_hz(&self, k: usize) -> f64 {
        k as f64 * self.sampling_hz / self.n_fft as f64
    }
    pub fn line_count(&self) -> usize {
        self.lines.first().map_or(0, Vec::len)
    }
}

/// A cosine taper over `n` samples at each end of `x`.
pub fn taper(x: &mut [f64], n: usize) {
    let len = x.len();
    let n = n.min(len / 2);
    for i in 0..n {
        let w = 0.5 * (1.0 - (PI * (i as f64 + 0.5) / n as f64).cos());
        x[i] *= w;
        x[len - 1 - i] *= w;
    }
}

/// The spectra of the record's node forces: each tapered over `taper_s` at both ends,
/// zero-padded by at least `pad_s` to a power of two, transformed, and kept up to
/// `highest_hz`; the samples' triangular averaging divided out.
pub fn node_spectra(rec: &SourceRecord, taper_s: f64, pad_s: f64, highest_hz: f64) -> NodeSpectra {
    let n = rec.samples();
    let pad = (pad_s * rec.sampling_hz).ceil() as usize;
    let n_fft = (n + pad).next_power_of_two().max(2);
    let lines =
        ((highest_hz * n_fft as f64 / rec.sampling_hz).floor() as usize + 1).min(n_fft / 2 + 1);
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n_fft);
    let mut buf = fft.make_input_vec();
    let mut spec = fft.make_output_vec();
    let nt = (taper_s * rec.sampling_hz).round() as usize;
    let t = rec.averaging_s;
    let correction: Vec<f64> = (0..lines)
        .map(|k| {
            let x = PI * k as f64 * rec.sampling_hz / n_fft as f64 * t;
            if x == 0.0 {
                1.0
            } else {
                let s = x.sin() / x;
                1.0 / (s * s)
            }
        })
        .collect();
    let out = rec
        .forces_n
        .iter()
        .map(|f| {
            buf.iter_mut().for_each(|v| *v = 0.0);
            buf[..n].copy_from_slice(f);
            taper(&mut buf[..n], nt);
            fft.process(&mut buf, &mut spec).expect("lengths match");
            (0..lines)
                .map(|k| C::new(spec[k].re, spec[k].im) * correction[k])
                .collect()
        })
        .collect();
    NodeSpectra {
        n_fft,
        sampling_hz: rec.sampling_hz,
        record_samples: n,
        lines: out,
    }
}

/// The receiver's displacement spectrum on the spectra's lines: U(f) = Σₙ Fₙ(f) H(dₙ,
/// f), dₙ = |x_r − xₙ| (each must be in the table). `scale` multiplies the forces (2
/// for the half-track model's forces: the track's other half).
pub fn coherent(
    spectra: &NodeSpectra,
    node_along_m: &[f64],
    receiver_along_m: f64,
    table: &PathTable,
    scale: f64,
) -> Result<Vec<C>, String> {
    let idx = distance_indices(node_along_m, receiver_along_m, table)?;
    let mut h = vec![C::new(0.0, 0.0); table.distances_m.len()];
    let mut u = vec![C::new(0.0, 0.0); spectra.line_count()];
    for (k, uk) in u.iter_mut().enumerate() {
        table.at(spectra.line_hz(k), &mut h);
        let mut acc = C::new(0.0, 0.0);
        for (n, &j) in idx.iter().enumerate() {
            acc += spectra.lines[n][k] * h[j];
        }
        *uk = acc * scale;
    }
    Ok(u)
}

/// Each node's distance index in the table.
fn distance_indices(
    node_along_m: &[f64],
    receiver_along_m: f64,
    table: &PathTable,
) -> Result<Vec<usize>, String> {
    node_along_m
        .iter()
        .map(|&x| {
            let d = (receiver_along_m - x).abs();
            table.distance_index(d).ok_or_else(|| {
                format!("the transfer table holds no distance {d} m (a node at {x} m)")
            })
        })
        .collect()
}

/// The time history of a spectrum on `n_fft`-point lines, differentiated `order`
/// times (0: displacement, 1: velocity, 2: acceleration), all `n_fft` samples.
pub fn to_time(u: &[C], n_fft: usize, sampling_hz: f64, order: u32) -> Vec<f64> {
    let mut planner = RealFftPlanner::<f64>::new();
    let ifft = planner.plan_fft_inverse(n_fft);
    let mut spec = ifft.make_input_vec();
    for (k, s) in spec.iter_mut().enumerate() {
        *s = match u.get(k) {
            Some(&v) => {
                let iw = C::new(0.0, 2.0 * PI * k as f64 * sampling_hz / n_fft as f64);
                v * iw.powu(order)
            }
            None => C::new(0.0, 0.0),
        };
    }
    // the Nyquist and zero lines of a real signal are real
    spec[0].im = 0.0;
    let last = spec.len() - 1;
    spec[last].im = 0.0;
    let mut out = ifft.make_output_vec();
    ifft.process(&mut spec, &mut out).expect("lengths match");
    out.iter_mut().for_each(|v| *v /= n_fft as f64);
    out
}

/// The mean square over the record of the part of a spectrum in `band` (Parseval on
/// the lines inside the band's edges, divided by the record's samples).
pub fn band_mean_square(
    lines: &[C],
    n_fft: usize,
    sampling_hz: f64,
    record_samples: usize,
    band: &Band,
) -> f64 {
    let df = sampling_hz / n_fft as f64;
    let mut e = 0.0;
    for (k, v) in lines.iter().enumerate().skip(1) {
        let f = k as f64 * df;
        if f >= band.lower.0 && f < band.upper.0 {
            e += 2.0 * v.norm_sqr();
        }
    }
    e / (n_fft as f64 * record_samples.max(1) as f64)
}

/// One band of the FTA-style estimate.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct FtaBand {
    pub band_hz: f64,
    /// Force density level, dB re 1 N/√m: the mean square of the band's total force
    /// into the tunnel over the record, per metre of the source.
    pub force_density_db: f64,
    /// Line-source transfer mobility at the band centre, dB re 1 (m/s)/(N/√m).
    pub line_mobility_db: f64,
    /// Their sum: the velocity level, dB re 1e-9 m/s.
    pub velocity_db: f64,
}

/// The FTA-style estimate (FTA Transit Noise and Vibration Impact Assessment Manual,
/// 2018, section 6.4): per band, the velocity level is the force density level plus
/// the line-source transfer mobility, as if the source were incoherent point forces
/// along its length L. The force density q² is the mean square of the band's total
/// force into the tunnel (its record mean removed) divided by L, the mobility
/// TM² = Σₙ (ω|H(dₙ, f_c)|)² ℓₙ over the nodes at the band centre f_c.
pub fn fta_estimate(
    spectra: &NodeSpectra,
    node_along_m: &[f64],
    node_length_m: &[f64],
    receiver_along_m: f64,
    table: &PathTable,
    scale: f64,
    bands: &[Band],
) -> Result<Vec<FtaBand>, String> {
    let idx = distance_indices(node_along_m, receiver_along_m, table)?;
    let length: f64 = node_length_m.iter().sum();
    // the total force's spectrum; its mean (line 0) is left out by the bands
    let total: Vec<C> = (0..spectra.line_count())
        .map(|k| spectra.lines.iter().map(|l| l[k]).sum::<C>() * scale)
        .collect();
    let mut h = vec![C::new(0.0, 0.0); table.distances_m.len()];
    Ok(bands
        .iter()
        .map(|b| {
            let q2 = band_mean_square(
                &total,
                spectra.n_fft,
                spectra.sampling_hz,
                spectra.record_samples,
                b,
            ) / length;
            let fc = b.centre.0;
            table.at(fc, &mut h);
            let w = 2.0 * PI * fc;
            let tm2: f64 = idx
                .iter()
                .zip(node_length_m)
                .map(|(&j, &l)| (w * h[j].norm()).powi(2) * l)
                .sum();
            let fd = 10.0 * q2.log10();
            let tm = 10.0 * tm2.log10();
            FtaBand {
                band_hz: b.nominal_hz(),
                force_density_db: fd,
                line_mobility_db: tm,
                velocity_db: 10.0 * (q2 * tm2 / 1e-18).log10(),
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A table of a wave travelling at c from the source with a smooth amplitude: the
    /// interpolation removes the delay it models, so it is exact for such a wave.
    fn travelling(c: f64, freqs: &[f64], ds: &[f64]) -> PathTable {
        let r0 = 5.0;
        PathTable {
            frequencies_hz: freqs.to_vec(),
            distances_m: ds.to_vec(),
            h: freqs
                .iter()
                .map(|&f| {
                    ds.iter()
                        .map(|&d| {
                            let r = (d * d + r0 * r0).sqrt();
                            let v = C::from_polar(1e-9 / r / f, -2.0 * PI * f * r / c);
                            [v.re, v.im]
                        })
                        .collect()
                })
                .collect(),
            section_distance_m: r0,
            reference_speed_m_s: c,
            highest_hz: 100.0,
        }
    }

    #[test]
    fn interpolation_is_exact_at_solved_frequencies_and_for_the_modelled_delay() {
        let ds = [0.0, 1.0, 10.0, 40.0];
        let t = travelling(100.0, &[10.0, 20.0, 40.0], &ds);
        let mut h = vec![C::new(0.0, 0.0); ds.len()];
        for (i, &f) in [10.0, 20.0, 40.0].iter().enumerate() {
            t.at(f, &mut h);
            for j in 0..ds.len() {
                assert_eq!([h[j].re, h[j].im], t.h[i][j]);
            }
        }
        // between them: amplitude 1/f is a power law, the phase the delay: exact
        t.at(27.0, &mut h);
        let e = travelling(100.0, &[27.0], &ds);
        for j in 0..ds.len() {
            let want = C::new(e.h[0][j][0], e.h[0][j][1]);
            assert!((h[j] - want).norm() < 1e-12 * want.norm(), "{j}");
        }
        // above the roll-off: zero; half way through it: half of |H| held at the
        // highest solved frequency (40 Hz; |H| goes as 1/f); below the lowest: held
        t.at(200.0, &mut h);
        assert!(h.iter().all(|v| v.norm() == 0.0));
        let mid = 0.5 * (t.highest_hz + t.top_hz());
        t.at(mid, &mut h);
        let e = travelling(100.0, &[mid], &ds);
        assert!(
            (h[0].norm() / (C::new(e.h[0][0][0], e.h[0][0][1]).norm() * mid / 40.0) - 0.5).abs()
                < 1e-9
        );
        t.at(5.0, &mut h);
        assert!((h[0].norm() - 1e-9 / 5.0 / 10.0).abs() < 1e-20);
    }

    #[test]
    fn a_harmonic_node_force_gives_h_times_the_force() {
        // one node forced at a line frequency: the steady response is H F
        let fs = 512.0;
        let n = 4096; // 8 s
        let f0 = 16.0; // a line: 16 / (512 / 8192) after padding
        let ds: Vec<f64> = (0..3).map(|i| i as f64 * 0.5).collect();
        let t = travelling(100.0, &[8.0, 16.0, 32.0], &ds);
        let rec = SourceRecord {
            sampling_hz: fs,
            node_along_m: vec![0.0, 0.5, 1.0],
            node_length_m: vec![0.5; 3],
            forces_n: vec![
                vec![0.0; n],
                (0..n)
                    .map(|i| 1000.0 * (2.0 * PI * f0 * i as f64 / fs).cos())
                    .collect(),
                vec![0.0; n],
            ],
            averaging_s: 0.0,
        };
        let sp = node_spectra(&rec, 0.25, 1.0, 60.0);
        let u = coherent(&sp, &rec.node_along_m, 1.0, &t, 1.0).unwrap();
        let x = to_time(&u, sp.n_fft, fs, 0);
        // the middle of the record, away from the tapers
        let hj = C::new(t.h[1][1][0], t.h[1][1][1]);
        for i in (n / 2..n / 2 + 64).step_by(7) {
            let want = 1000.0 * (hj * C::from_polar(1.0, 2.0 * PI * f0 * i as f64 / fs)).re;
            assert!((x[i] - want).abs() < 1e-3 * 1000.0 * hj.norm(), "{i}");
        }
    }
}
