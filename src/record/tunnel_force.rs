//! The forces the mat (or CA mortar) puts into the tunnel, node by node over the
//! evaluation window, as time histories: the source of the vibration carried into the
//! ground (`propagation::path`). Recorded only when the scenario has ground
//! receivers.
//!
//! A node's force is the layer's stress there (`track::mat::stress_with`: stiffness
//! times compression plus damping times its rate) times the slab width and the node's
//! share of the track (h, h/2 at the window's ends), downwards positive. The path needs
//! no more than its highest band (80 Hz), so the force is not kept every step: each
//! sample is the average of the steps within ±T of it with a triangular weight (a
//! second-order moving average, response sinc²(fT), which the path divides out; it
//! lets through −39 dB of what lies at 1/T − f, where f is its top). The memory is
//! nodes × duration / T, reserved before the time loop.

use crate::analysis::{Observer, StepView};
use crate::track::{mat, TrackModel, SLAB, TUNNEL};

pub struct TunnelForceRecorder<'a> {
    track: &'a TrackModel,
    /// The window's nodes.
    first: usize,
    last: usize,
    /// Steps per sample, and the step of sample 0.
    every: usize,
    start_step: Option<usize>,
    start_time_s: f64,
    /// Stiffness and damping per unit area at each window node, times the slab width
    /// and the node's length.
    k: Vec<f64>,
    c: Vec<f64>,
    /// Node-major samples.
    forces: Vec<Vec<f64>>,
    samples: usize,
}

/// The steps per sample for a source whose highest frequency is `highest_hz`: the
/// sample spacing T about a tenth of its period, a whole number of steps.
pub fn steps_per_sample(dt: f64, highest_hz: f64) -> usize {
    ((1.0 / (10.0 * highest_hz * dt)).floor() as usize).max(1)
}

impl<'a> TunnelForceRecorder<'a> {
    /// A recorder of the nodes within [`window_start_m`, `window_end_m`] from
    /// `start_time_s`, every `every` steps, for a run of `steps` steps of `dt`.
    pub fn new(
        track: &'a TrackModel,
        window_m: (f64, f64),
        start_time_s: f64,
        every: usize,
        dt: f64,
        steps: usize,
    ) -> Self {
        let every = every.max(1);
        let first = track.node_x.partition_point(|&x| x < window_m.0 - 1e-9);
        let last = track.node_x.partition_point(|&x| x <= window_m.1 + 1e-9);
        let w = track.spec.slab_width_m;
        let h = track.h;
        let len = |i: usize| {
            if i == first || i + 1 == last {
                0.5 * h
            } else {
                h
            }
        };
        let k = (first..last)
            .map(|i| track.node_zone(i).stiffness_n_per_m3 * w * len(i))
            .collect();
        let c = (first..last)
            .map(|i| track.node_zone(i).damping_n_s_per_m3 * w * len(i))
            .collect();
        let first_step = (start_time_s / dt).ceil().max(0.0) as usize;
        let samples = steps.saturating_sub(first_step) / every + 2;
        TunnelForceRecorder {
            track,
            first,
            last,
            every,
            start_step: None,
            start_time_s,
            k,
            c,
            forces: vec![vec![0.0; samples]; last - first],
            samples: 0,
        }
    }

    /// The window's nodes along the track.
    pub fn node_along_m(&self) -> Vec<f64> {
        self.track.node_x[self.first..self.last].to_vec()
    }

    /// Each node's length along the track.
    pub fn node_length_m(&self) -> Vec<f64> {
        let h = self.track.h;
        (self.first..self.last)
            .map(|i| {
                if i == self.first || i + 1 == self.last {
                    0.5 * h
                } else {
                    h
                }
            })
            .collect()
    }

    pub fn every(&self) -> usize {
        self.every
    }

    /// The recorded forces, node-major, as many samples as were completed.
    pub fn into_forces(self) -> Vec<Vec<f64>> {
        let n = self.samples;
        self.forces
            .into_iter()
            .map(|mut f| {
                f.truncate(n);
                f
            })
            .collect()
    }
}

impl Observer for TunnelForceRecorder<'_> {
    fn observe(&mut self, s: &StepView<'_>) {
        if s.time_s < self.start_time_s {
            return;
        }
        let s0 = *self.start_step.get_or_insert(s.step);
        let i = s.step - s0;
        let (kl, r) = (i / self.every, i % self.every);
        if kl + 1 >= self.forces.first().map_or(0, Vec::len) {
            return;
        }
        let m = self.every as f64;
        let (w0, w1) = ((1.0 - r as f64 / m) / m, (r as f64 / m) / m);
        let (u, k) = (s.u, &s.track);
        let d = crate::track::DOF_PER_NODE;
        for (j, node) in (self.first..self.last).enumerate() {
            let b = node * d;
            let comp = u[b + SLAB] - u[b + TUNNEL];
            let rate = k.velocity(b + SLAB) - k.velocity(b + TUNNEL);
            let f = mat::stress_with(self.k[j], self.c[j], comp, rate);
            let row = &mut self.forces[j];
            row[kl] += w0 * f;
            row[kl + 1] += w1 * f;
        }
        // sample kl is complete once the last step before sample kl + 1 is in
        let done = if r + 1 == self.every { kl + 1 } else { kl };
        self.samples = self.samples.max(done);
    }
}
