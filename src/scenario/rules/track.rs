//! Rules of `[track]`: the mesh, the fasteners on it, the mat zones.

use super::{finite, mesh_ok, on_grid, positive, V};
use crate::scenario::{BeamKind, FastenerModelKey, Scenario};

/// The element size divides the track into a whole number of elements, at most 200 000.
pub fn elements_divide_the_track(sc: &Scenario, v: &mut V) {
    let t = &sc.track;
    if !mesh_ok(sc) {
        return;
    }
    let ne = t.length_m / t.element_size_m;
    if !on_grid(t.length_m, t.element_size_m) {
        v.err(
            "track.element_size_m",
            t.element_size_m,
            format!(
                "must divide track.length_m = {} into a whole number of elements",
                t.length_m
            ),
        );
    } else if ne.round() > 2.0e5 {
        v.err(
            "track.element_size_m",
            t.element_size_m,
            format!("gives {} elements; at most 200000 are allowed", ne.round()),
        );
    }
}

/// The fastener spacing is a whole number (at least 2) of elements, and the first
/// fastener stands on a node within the first spacing.
pub fn fasteners_stand_on_the_mesh(sc: &Scenario, v: &mut V) {
    let (t, f) = (&sc.track, &sc.track.fastener);
    if !mesh_ok(sc) || !positive(f.spacing_m) {
        return;
    }
    let per = f.spacing_m / t.element_size_m;
    if !on_grid(f.spacing_m, t.element_size_m) || per.round() < 2.0 {
        v.err(
            "track.fastener.spacing_m",
            f.spacing_m,
            format!(
                "must be a whole number (at least 2) of rail elements of track.element_size_m = {}",
                t.element_size_m
            ),
        );
    }
    if !(finite(f.first_position_m) && f.first_position_m >= 0.0) {
        return;
    }
    if f.model == FastenerModelKey::Discrete && f.first_position_m >= f.spacing_m {
        v.err(
            "track.fastener.first_position_m",
            f.first_position_m,
            format!(
                "must be less than track.fastener.spacing_m = {}: the fasteners repeat from it to the track's end, and none stands before it",
                f.spacing_m
            ),
        );
    } else if !on_grid(f.first_position_m, t.element_size_m) {
        v.err(
            "track.fastener.first_position_m",
            f.first_position_m,
            "must be at a mesh node (a multiple of track.element_size_m)",
        );
    }
}

/// The mat zones follow each other without gaps or overlaps from 0 to the track's end,
/// each longer than nothing, their boundaries on mesh nodes.
pub fn zones_cover_the_track(sc: &Scenario, v: &mut V) {
    let t = &sc.track;
    let zones = &t.mat.zones;
    let mut expect = 0.0;
    for (i, z) in zones.iter().enumerate() {
        let key = format!("track.mat.zones[{i}]");
        let end = z.end_m.unwrap_or(t.length_m);
        if !finite(z.start_m) || !finite(end) {
            continue;
        }
        if (z.start_m - expect).abs() > 1e-6 {
            let why = if z.start_m > expect {
                format!("leaves a gap: the previous zone ends at {expect} m; zones must cover the track without gaps")
            } else {
                format!("overlaps the previous zone, which ends at {expect} m")
            };
            v.err(&format!("{key}.start_m"), z.start_m, why);
        }
        if end <= z.start_m {
            v.err(
                &format!("{key}.end_m"),
                end,
                format!("must be greater than start_m = {}", z.start_m),
            );
        }
        if mesh_ok(sc) {
            for (k2, x) in [("start_m", z.start_m), ("end_m", end)] {
                if !on_grid(x, t.element_size_m) {
                    v.err(&format!("{key}.{k2}"), x, format!("zone boundaries must lie on mesh nodes (multiples of track.element_size_m = {})", t.element_size_m));
                }
            }
        }
        if i + 1 == zones.len() && (end - t.length_m).abs() > 1e-6 {
            v.err(
                &format!("{key}.end_m"),
                end,
                format!("the last zone must end at track.length_m = {}", t.length_m),
            );
        }
        expect = end;
    }
}

/// Only the rail can be a Timoshenko beam: the slab's element, its mat layer and the
/// mass–damping kernel are written for the Hermite element.
pub fn only_the_rail_is_a_timoshenko_beam(sc: &Scenario, v: &mut V) {
    if sc.track.slab.beam == BeamKind::Timoshenko {
        v.err(
            "track.slab.beam",
            "\"timoshenko\"",
            "only the rail can be a Timoshenko beam; the slab is an Euler-Bernoulli beam (\"euler-bernoulli\"): below 200 Hz its bending waves are more than 13 slab thicknesses long, where shear and rotary inertia lower its frequencies by less than 4 %",
        );
    }
}

/// A Timoshenko rail stands on discrete fasteners: the smeared fastener layer is
/// written for the Hermite rail element (and has no pinned-pinned resonance, where
/// the Timoshenko rail matters).
pub fn timoshenko_rail_stands_on_discrete_fasteners(sc: &Scenario, v: &mut V) {
    let t = &sc.track;
    if t.rail.beam == BeamKind::Timoshenko && t.fastener.model == FastenerModelKey::Smeared {
        v.err(
            "track.rail.beam",
            "\"timoshenko\"",
            "needs track.fastener.model = \"discrete\": the smeared fastener layer is written for the Euler-Bernoulli rail element, and a smeared rail has no pinned-pinned resonance, where the shear of the rail matters",
        );
    }
}

/// The tunnel's foundation comes from one place: the ground model's fit
/// (`track.foundation.ground_config`) or the two keys, not both.
pub fn foundation_comes_from_one_place(sc: &Scenario, v: &mut V) {
    let f = &sc.track.foundation;
    let Some(config) = &f.ground_config else {
        return;
    };
    let d = crate::scenario::FoundationSection::default();
    for (key, value, default) in [
        (
            "stiffness_n_per_m2",
            f.stiffness_n_per_m2,
            d.stiffness_n_per_m2,
        ),
        (
            "damping_n_s_per_m2",
            f.damping_n_s_per_m2,
            d.damping_n_s_per_m2,
        ),
    ] {
        if value != default {
            v.err(
                &format!("track.foundation.{key}"),
                value,
                format!(
                    "cannot be given with track.foundation.ground_config = {config:?}, whose fit to the ground model's impedance stands in for it; remove one of the two"
                ),
            );
        }
    }
}
