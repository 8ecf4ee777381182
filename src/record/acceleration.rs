//! The accelerations of rail, slab and tunnel at the observation points, for the
//! vibration assessment (the `assess` module reads them): sampled as the time series are (every n-th
//! step) from a start time on, kept in memory (points x 3 x samples).

use super::timeseries::at_point;
use crate::analysis::{Observer, StepView};
use crate::track::{TrackModel, RAIL, SLAB, TUNNEL};

/// The beams whose accelerations are assessed, in the order of the series.
pub const QUANTITIES: [(&str, usize); 3] = [("rail", RAIL), ("slab", SLAB), ("tunnel", TUNNEL)];

pub struct AccelerationRecorder<'a> {
    track: &'a TrackModel,
    points: Vec<(usize, f64)>,
    every: usize,
    start_time_s: f64,
    /// Samples, one row of `3 x points` values (point by point: rail, slab, tunnel).
    rows: Vec<f64>,
}

impl<'a> AccelerationRecorder<'a> {
    /// A recorder for a run of `steps` steps; its memory is reserved here, so that the
    /// time loop allocates nothing.
    pub fn new(
        track: &'a TrackModel,
        points_m: &[f64],
        every: usize,
        start_time_s: f64,
        steps: usize,
    ) -> Self {
        let every = every.max(1);
        AccelerationRecorder {
            track,
            points: points_m.iter().map(|&x| track.locate(x)).collect(),
            every,
            start_time_s,
            rows: Vec::with_capacity(3 * points_m.len() * (steps / every + 1)),
        }
    }

    /// Samples recorded so far.
    pub fn samples(&self) -> usize {
        self.rows.len() / (3 * self.points.len()).max(1)
    }

    /// The series of point `p` and quantity `q` (index into [`QUANTITIES`]), m/s².
    pub fn series(&self, p: usize, q: usize) -> Vec<f64> {
        let ncol = 3 * self.points.len();
        self.rows
            .iter()
            .skip(3 * p + q)
            .step_by(ncol)
            .copied()
            .collect()
    }
}

impl Observer for AccelerationRecorder<'_> {
    fn observe(&mut self, s: &StepView<'_>) {
        if !s.step.is_multiple_of(self.every) || s.time_s < self.start_time_s {
            return;
        }
        for &(e, xi) in &self.points {
            for (_, off) in QUANTITIES {
                self.rows.push(at_point(self.track, s, e, xi, off).1);
            }
        }
    }
}
