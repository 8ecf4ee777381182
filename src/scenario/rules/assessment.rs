//! Rules of `[assessment]`: the bands against the sampling rate, the window against
//! the record.

use super::{duration_s, finite, positive, V};
use crate::assess::{self, AssessError};
use crate::scenario::Scenario;
use crate::units::FrequencyHz;

/// The lowest and highest bands are band centres whose bands lie below a third of the
/// sampling rate, the highest not below the lowest.
pub fn bands_are_sampled(sc: &Scenario, v: &mut V) {
    let a = &sc.assessment;
    let lo_ok = finite(a.lowest_band_hz) && a.lowest_band_hz >= assess::LOWEST_SUPPORTED_HZ;
    let hi_ok = a.highest_band_hz.is_none_or(finite);
    let fs_ok = positive(sc.run.time_step_s) && sc.output.timeseries_every_steps > 0;
    if !(a.bands && lo_ok && hi_ok && fs_ok) {
        return;
    }
    let fs = sc.output_sampling_hz();
    let how = format!(
        "the time series are sampled at {} Hz (1 / (run.time_step_s x output.timeseries_every_steps))",
        crate::format::input(fs)
    );
    let top = assess::highest_supported(FrequencyHz(fs));
    let mut chosen = Vec::new();
    for (key, f) in [
        ("assessment.lowest_band_hz", Some(a.lowest_band_hz)),
        ("assessment.highest_band_hz", a.highest_band_hz),
    ] {
        let Some(f) = f else { continue };
        match assess::Band::at(FrequencyHz(f)) {
            Err(AssessError::NotABand { nearest_hz, .. }) => v.err(
                key,
                f,
                format!("not a one-third-octave band centre (1, 1.25, 1.6, 2, 2.5, 3.15, 4, 5, 6.3 or 8 Hz times a power of ten); nearest: {nearest_hz} Hz"),
            ),
            Err(e) => v.err(key, f, e.to_string()),
            Ok(b) if b.upper.0 >= fs / 3.0 => v.err(
                key,
                f,
                format!(
                    "its band reaches above a third of the sampling rate: {how}, which supports bands up to {} Hz; choose a lower band or sample more often",
                    top.map(|t| t.nominal_hz()).unwrap_or(0.0)
                ),
            ),
            Ok(b) => chosen.push(b),
        }
    }
    if let [lo, hi] = chosen[..] {
        if hi.index < lo.index {
            v.err(
                "assessment.highest_band_hz",
                a.highest_band_hz.unwrap_or(0.0),
                format!(
                    "must be at least assessment.lowest_band_hz = {}",
                    a.lowest_band_hz
                ),
            );
        }
    }
}

/// The running-RMS window fits in the record the assessment reads.
pub fn running_rms_fits_the_record(sc: &Scenario, v: &mut V) {
    let Some(w) = sc.assessment.running_rms_window_s.filter(|w| positive(*w)) else {
        return;
    };
    let record = duration_s(sc) - sc.evaluation.start_time_s.max(0.0);
    if sc.assessment.bands && record.is_finite() && w > record {
        v.err(
            "assessment.running_rms_window_s",
            w,
            format!(
                "longer than the record the assessment reads ({} s: the run's duration less evaluation.start_time_s); shorten the window or lengthen run.run_distance_m",
                crate::format::input(record)
            ),
        );
    }
}
