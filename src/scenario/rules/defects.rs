//! Rules of `[[defects]]`: rail defects the vertical contact can follow, inside the
//! evaluation window; wheel flats on a wheel of the train that meets them and can
//! carry them.

use super::{finite, positive, V};
use crate::irregularity::wheel_flat::FlatShape;
use crate::scenario::validate::{MAX_DEFECT_SLOPE, STEPS_PER_WAVE};
use crate::scenario::{DefectSection, Scenario, WheelFlatKeys};

/// Half the defect's length along the rail, m.
fn half_length(d: &DefectSection) -> f64 {
    match *d {
        DefectSection::DippedWeld { length_m, .. } => 0.5 * length_m,
        DefectSection::Joint {
            dip_length_m,
            gap_mm,
            ..
        } => dip_length_m.max(0.5e-3 * gap_mm),
        DefectSection::WheelFlat { length_mm, .. } => 0.5e-3 * length_mm,
    }
}

/// A weld's steepest slope and a joint's angle within what the vertical contact
/// follows; a joint's gap shorter than the wheel's diameter, and a dip or a gap to it.
pub fn sizes_suit_the_contact(sc: &Scenario, v: &mut V) {
    for (i, d) in sc.defects.iter().enumerate() {
        let key = format!("defects[{i}]");
        match *d {
            DefectSection::DippedWeld {
                depth_mm, length_m, ..
            } => {
                let slope = std::f64::consts::PI * depth_mm * 1e-3 / length_m;
                if positive(length_m) && slope > MAX_DEFECT_SLOPE {
                    v.err(
                        &format!("{key}.depth_mm"),
                        depth_mm,
                        format!("with length_m = {length_m} gives a steepest slope pi d / L of {slope:.3} rad; the vertical contact holds for slopes up to {MAX_DEFECT_SLOPE} rad"),
                    );
                }
            }
            DefectSection::Joint {
                dip_angle_mrad,
                gap_mm,
                ..
            } => {
                if gap_mm >= 2e3 * sc.contact.wheel_radius_m {
                    v.err(
                        &format!("{key}.gap_mm"),
                        gap_mm,
                        "must be smaller than the wheel's diameter",
                    );
                }
                if dip_angle_mrad == 0.0 && gap_mm == 0.0 {
                    v.err(
                        &format!("{key}.dip_angle_mrad"),
                        dip_angle_mrad,
                        "a joint without dip angle and without gap is no defect: give one of them",
                    );
                }
            }
            DefectSection::WheelFlat { .. } => {}
        }
    }
}

/// A defect lies on the track and inside the evaluation window, where its forces are
/// recorded, not in the start-up region before it.
pub fn defects_lie_in_the_window(sc: &Scenario, v: &mut V) {
    let (w0, w1) = (sc.evaluation.window_start_m, sc.evaluation.window_end_m);
    let len = sc.track.length_m;
    for (i, d) in sc.defects.iter().enumerate() {
        let (x, half) = (d.position_m(), half_length(d));
        if !(finite(x) && half.is_finite()) {
            continue;
        }
        let pk = format!("defects[{i}].position_m");
        if x - half < 0.0 || x + half > len {
            v.err(
                &pk,
                x,
                format!("the defect (±{half} m) lies outside the track, 0 to {len} m"),
            );
        } else if x - half < w0 {
            v.err(&pk, x, format!("the defect (±{half} m) lies in the start-up region before the evaluation window (evaluation.window_start_m = {w0} m), where no force is recorded"));
        } else if x + half > w1 {
            v.err(&pk, x, format!("the defect (±{half} m) reaches beyond the evaluation window (evaluation.window_end_m = {w1} m), where no force is recorded"));
        }
    }
}

/// A repeated defect's spacing exceeds its length.
pub fn repetitions_do_not_overlap(sc: &Scenario, v: &mut V) {
    for (i, d) in sc.defects.iter().enumerate() {
        let half = half_length(d);
        if let Some(sp) = d.spacing_m().filter(|s| finite(*s)) {
            if sp <= 2.0 * half {
                v.err(&format!("defects[{i}].spacing_m"), sp, format!("must exceed the defect's length, {} m, so that its repetitions do not overlap", 2.0 * half));
            }
        }
    }
}

/// The wheel flats, each with the key of its `[[defects]]` entry.
fn flats(sc: &Scenario) -> impl Iterator<Item = (String, WheelFlatKeys)> + '_ {
    sc.defects
        .iter()
        .enumerate()
        .filter_map(|(i, d)| Some((format!("defects[{i}]"), d.wheel_flat()?)))
}

/// A flat's vehicle is one of the consist, its wheel one of the vehicle's.
pub fn flats_are_on_wheels_of_the_consist(sc: &Scenario, v: &mut V) {
    let (n, per) = (sc.consist.vehicles, crate::vehicle::WHEELS_PER_VEHICLE);
    for (key, WheelFlatKeys { vehicle, wheel, .. }) in flats(sc) {
        if vehicle < 1 || vehicle > n {
            v.err(&format!("{key}.vehicle"), vehicle, format!("must be a vehicle of the consist, 1 to {n} (consist.vehicles), counted from the front"));
        }
        if wheel < 1 || wheel > per {
            v.err(
                &format!("{key}.wheel"),
                wheel,
                format!("must be a wheel of the vehicle, 1 to {per}, counted from the front"),
            );
        }
    }
}

/// The flat's wheel reaches the flat's position during the run, or the flat would be
/// recorded nowhere. Where the wheel starts follows from the vehicle's geometry alone.
pub fn flats_are_met_during_the_run(sc: &Scenario, v: &mut V) {
    let (n, per) = (sc.consist.vehicles, crate::vehicle::WHEELS_PER_VEHICLE);
    for (key, f) in flats(sc) {
        let (vehicle, wheel, x) = (f.vehicle, f.wheel, f.position_m);
        if !((1..=n).contains(&vehicle) && (1..=per).contains(&wheel)) {
            continue;
        }
        let veh = crate::vehicle::ten_dof(&sc.vehicle_params(), 9.81);
        let start = sc.run.start_position_m + veh.wheels[wheel - 1].offset_m
            - (vehicle - 1) as f64 * sc.consist.car_length_m;
        let end = start + sc.run.run_distance_m;
        if start.is_finite() && end.is_finite() && x.is_finite() && (x < start || x > end) {
            v.err(&format!("{key}.position_m"), x, format!("vehicle {vehicle}'s wheel {wheel} runs from {start:.3} m to {end:.3} m in this run (run.start_position_m, run.run_distance_m) and never meets a flat there"));
        }
    }
}

/// A sharp flat is a chord of the wheel of its own depth; a rounded one is shorter than
/// the circumference, has a depth, and keeps the tread convex.
pub fn flats_fit_their_wheel(sc: &Scenario, v: &mut V) {
    let r = sc.contact.wheel_radius_m;
    for (key, f) in flats(sc) {
        let (length_mm, depth_mm, shape) = (f.length_mm, f.depth_mm, f.shape);
        if !(positive(length_mm) && positive(r)) {
            continue;
        }
        let circumference_mm = 2e3 * std::f64::consts::PI * r;
        let (l, lk, dk) = (
            length_mm * 1e-3,
            format!("{key}.length_mm"),
            format!("{key}.depth_mm"),
        );
        match shape {
            FlatShape::Sharp if length_mm >= 2e3 * r => {
                let why = if length_mm > circumference_mm {
                    format!("is longer than the wheel's circumference, {circumference_mm:.0} mm")
                } else {
                    "is no chord of the wheel".to_string()
                };
                v.err(&lk, length_mm, format!("a sharp flat is a chord of the wheel and must be shorter than its diameter, {:.0} mm (contact.wheel_radius_m = {r}); this one {why}", 2e3 * r));
            }
            FlatShape::Sharp => {
                let d = FlatShape::sharp_depth_m(l, r) * 1e3;
                if let Some(dm) = depth_mm.filter(|d| finite(*d)) {
                    if (dm - d).abs() > 0.02 * d {
                        v.err(&dk, dm, format!("a sharp flat of {length_mm} mm on a wheel of radius {r} m is {d:.3} mm deep (a chord's depth); omit depth_mm, or give shape = \"rounded\" for a worn flat of free depth"));
                    }
                }
            }
            FlatShape::Rounded if length_mm >= circumference_mm => {
                v.err(&lk, length_mm, format!("must be shorter than the wheel's circumference, {circumference_mm:.0} mm (contact.wheel_radius_m = {r})"));
            }
            FlatShape::Rounded => match depth_mm {
                None => v.err(&dk, "(missing)", "a rounded flat needs its depth, in mm"),
                // Its range is declared beside the key and already checked.
                Some(dm) if !positive(dm) => {}
                Some(dm) => {
                    let dmax = FlatShape::max_rounded_depth_m(l, r) * 1e3;
                    if dm > dmax {
                        v.err(&dk, dm, format!("a rounded flat of {length_mm} mm on a wheel of radius {r} m can be at most {dmax:.3} mm deep (L^2 / (2 pi^2 R)), where its tread stops being convex and the wheel would bridge it"));
                    }
                }
            },
        }
    }
}

/// A warning when the wheel crosses a flat in fewer than 8 time steps.
pub fn flats_are_resolved_in_time(sc: &Scenario, v: &mut V) {
    let (dt, speed) = (sc.run.time_step_s, sc.speed_m_s());
    for (key, f) in flats(sc) {
        let (length_mm, l) = (f.length_mm, f.length_mm * 1e-3);
        if positive(l) && dt > 0.0 && speed > 0.0 && l / (speed * dt) < STEPS_PER_WAVE {
            v.warn(&format!("{key}.length_mm"), length_mm, format!("the wheel crosses the flat in {:.1} time steps (fewer than {STEPS_PER_WAVE}); the impact is under-resolved: reduce run.time_step_s", l / (speed * dt)));
        }
    }
}
