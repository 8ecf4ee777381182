//! Rules of `[ground]`: the receivers beside the line. What needs the ground model's
//! file (a receiver inside its domain, its bands against the run) is checked where the
//! file is read (`propagation::check`).

use super::{finite, V};
use crate::scenario::Scenario;

/// Receivers need a ground model, and a ground model receivers; each receiver has its
/// own name, lies below the surface and faces the evaluation window.
pub fn receivers_face_the_window(sc: &Scenario, v: &mut V) {
    let g = &sc.ground;
    match (&g.config, g.receivers.is_empty()) {
        (None, false) => v.err(
            "ground.receivers",
            format!("{} receivers", g.receivers.len()),
            "need ground.config, the 2.5D ground model that carries the vibration to them",
        ),
        (Some(c), true) => v.err(
            "ground.config",
            format!("{c:?}"),
            "has no receivers: add [[ground.receivers]] tables (name, across_m, along_m, depth_m)",
        ),
        _ => {}
    }
    if g.config.is_none() && !g.criteria.is_empty() {
        v.err(
            "ground.criteria",
            format!("{} criteria", g.criteria.len()),
            "judge receivers, which need ground.config",
        );
    }
    let (w0, w1) = (sc.evaluation.window_start_m, sc.evaluation.window_end_m);
    let mut names = std::collections::HashSet::new();
    for (i, r) in g.receivers.iter().enumerate() {
        let key = |k: &str| format!("ground.receivers[{i}].{k}");
        if r.name.trim().is_empty() {
            v.err(&key("name"), format!("{:?}", r.name), "must not be empty");
        } else if !names.insert(r.name.clone()) {
            v.err(
                &key("name"),
                format!("{:?}", r.name),
                "is the name of another receiver",
            );
        }
        if !finite(r.across_m) {
            v.err(&key("across_m"), r.across_m, "must be a number");
        }
        if !finite(r.depth_m) || r.depth_m < 0.0 {
            v.err(
                &key("depth_m"),
                r.depth_m,
                "must be a depth >= 0 m below the ground surface: a receiver above the surface is outside the ground",
            );
        }
        if !finite(r.along_m) {
            v.err(&key("along_m"), r.along_m, "must be a number");
        } else if finite(w0) && finite(w1) && (r.along_m < w0 || r.along_m > w1) {
            v.err(
                &key("along_m"),
                r.along_m,
                format!(
                    "must face the evaluation window, {w0} to {w1} m (evaluation.window_start_m, window_end_m): the source is the tunnel's forces there"
                ),
            );
        }
    }
}
