//! Rules of `[run]` and `[evaluation]`, and where the train runs on the track.

use super::{duration_s, finite, mesh_ok, positive, V};
use crate::scenario::validate::{critical_speed_estimate, Severity};
use crate::scenario::Scenario;

/// At most 5e7 time steps a run.
pub fn steps_are_not_too_many(sc: &Scenario, v: &mut V) {
    let r = &sc.run;
    if positive(r.speed_km_h) && positive(r.time_step_s) && positive(r.run_distance_m) {
        let steps = r.run_distance_m / (r.speed_km_h / 3.6) / r.time_step_s;
        if steps > 5.0e7 {
            let shown = if steps >= 1e12 {
                format!("{steps:.3e}")
            } else {
                format!("{steps:.0}")
            };
            v.err(
                "run.time_step_s",
                r.time_step_s,
                format!("gives {shown} steps; at most 5e7 are allowed"),
            );
        }
    }
}

/// The rear wheel starts on the track and the leading wheel ends on it.
pub fn wheels_stay_on_the_track(sc: &Scenario, v: &mut V) {
    let (r, t) = (&sc.run, &sc.track);
    if !(mesh_ok(sc) && finite(r.start_position_m) && finite(r.run_distance_m)) {
        return;
    }
    let (rear, front) = sc.wheel_extent();
    if r.start_position_m + rear < 0.0 {
        v.err(
            "run.start_position_m",
            r.start_position_m,
            format!(
                "puts the rear wheel at {:.3} m, before the start of the track (must be >= {:.3})",
                r.start_position_m + rear,
                -rear
            ),
        );
    }
    let end_front = r.start_position_m + r.run_distance_m + front;
    if end_front > t.length_m {
        v.err(
            "run.run_distance_m",
            r.run_distance_m,
            format!("takes the leading wheel to {end_front:.3} m, off the track (length {} m); at most {:.3} is allowed", t.length_m, t.length_m - front - r.start_position_m),
        );
    }
}

/// The absorbing buffers take less than half the track; a warning where they reach
/// the wheels, whose damping there is not physical.
pub fn buffers_fit_the_track(sc: &Scenario, v: &mut V) {
    let (r, t, fd) = (&sc.run, &sc.track, &sc.track.foundation);
    let len = fd.absorbing_length_m;
    if !(finite(len) && len >= 0.0 && mesh_ok(sc)) {
        return;
    }
    if len >= 0.5 * t.length_m {
        v.err(
            "track.foundation.absorbing_length_m",
            len,
            format!("must be less than half the track, {} m", 0.5 * t.length_m),
        );
    } else if len > 0.0 && finite(r.start_position_m) && finite(r.run_distance_m) {
        let (rear, front) = sc.wheel_extent();
        let lo = r.start_position_m + rear;
        let hi = r.start_position_m + r.run_distance_m + front;
        if lo < len - 1e-9 || hi > t.length_m - len + 1e-9 {
            v.warn(
                "track.foundation.absorbing_length_m",
                len,
                format!(
                    "the buffers (0 to {len} m and {} to {} m) reach where the wheels run ({lo:.2} to {hi:.2} m); their damping is not physical",
                    t.length_m - len,
                    t.length_m
                ),
            );
        }
    }
}

/// The start-up time ends before the run does.
pub fn start_time_lies_in_the_run(sc: &Scenario, v: &mut V) {
    let t0 = sc.evaluation.start_time_s;
    let dur = duration_s(sc);
    if finite(t0) && t0 >= 0.0 && t0 >= dur {
        v.err(
            "evaluation.start_time_s",
            t0,
            format!("must be >= 0 and less than the run's duration, {dur:.4} s"),
        );
    }
}

/// The evaluation window lies on the track, its end after its start.
pub fn window_lies_on_the_track(sc: &Scenario, v: &mut V) {
    let (e, len) = (&sc.evaluation, sc.track.length_m);
    if !(finite(e.window_start_m) && finite(e.window_end_m) && mesh_ok(sc)) {
        return;
    }
    if e.window_start_m < 0.0 || e.window_start_m >= len {
        v.err(
            "evaluation.window_start_m",
            e.window_start_m,
            format!("must lie on the track, 0 to {len} m"),
        );
    }
    if e.window_end_m <= e.window_start_m || e.window_end_m > len {
        v.err(
            "evaluation.window_end_m",
            e.window_end_m,
            format!(
                "must be greater than window_start_m = {} and at most track.length_m = {len}",
                e.window_start_m
            ),
        );
    }
}

/// The observation points lie on the track.
pub fn observation_points_lie_on_the_track(sc: &Scenario, v: &mut V) {
    let len = sc.track.length_m;
    for (i, &x) in sc.output.observation_points_m.iter().enumerate() {
        if finite(x) && mesh_ok(sc) && (x < 0.0 || x > len) {
            v.err(
                &format!("output.observation_points_m[{i}]"),
                x,
                format!("must lie on the track, 0 to {len} m"),
            );
        }
    }
}

/// The speed lies below the track's estimated critical speed (a warning within 20 % of
/// it); checked last, on a scenario without other errors, whose track can be built.
pub fn speed_is_below_critical(sc: &Scenario, v: &mut V) {
    let speed = sc.run.speed_km_h;
    if !positive(speed) || v.out.iter().any(|f| f.severity == Severity::Error) {
        return;
    }
    let vcr = critical_speed_estimate(sc) * 3.6;
    if speed >= vcr {
        v.err(
            "run.speed_km_h",
            speed,
            format!("is at or above the estimated critical speed of the track, {vcr:.0} km/h"),
        );
    } else if speed >= 0.8 * vcr {
        v.warn(
            "run.speed_km_h",
            speed,
            format!("is within 20 % of the estimated critical speed of the track, {vcr:.0} km/h"),
        );
    }
}
