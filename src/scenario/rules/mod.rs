//! The rules between keys of a scenario, one function a rule, grouped by the section
//! whose key they name. A key's own range is declared beside the key (`schema`) and
//! checked before any rule; a rule reads only values that passed it, and skips what
//! another rule or the range check reports.

mod assessment;
mod defects;
mod ground;
mod irregularity;
mod run;
mod track;
mod vehicle;

use super::validate::V;
use super::Scenario;

/// One rule: the section it belongs to, its name, and its check.
pub struct Rule {
    pub section: &'static str,
    pub name: &'static str,
    pub check: fn(&Scenario, &mut V),
}

macro_rules! rules {
    ($($section:ident :: $name:ident),* $(,)?) => {
        /// Every rule, in the order they run.
        pub const ALL: &[Rule] = &[
            $(Rule { section: stringify!($section), name: stringify!($name), check: $section::$name }),*
        ];
    };
}

rules![
    defects::sizes_suit_the_contact,
    defects::defects_lie_in_the_window,
    defects::repetitions_do_not_overlap,
    defects::flats_are_on_wheels_of_the_consist,
    defects::flats_are_met_during_the_run,
    defects::flats_fit_their_wheel,
    defects::flats_are_resolved_in_time,
    vehicle::bogies_stand_outside_the_wheelbase,
    vehicle::cars_hold_their_wheels,
    track::elements_divide_the_track,
    track::fasteners_stand_on_the_mesh,
    track::zones_cover_the_track,
    track::only_the_rail_is_a_timoshenko_beam,
    track::timoshenko_rail_stands_on_discrete_fasteners,
    track::foundation_comes_from_one_place,
    run::steps_are_not_too_many,
    run::wheels_stay_on_the_track,
    run::buffers_fit_the_track,
    run::start_time_lies_in_the_run,
    run::window_lies_on_the_track,
    run::observation_points_lie_on_the_track,
    ground::receivers_face_the_window,
    assessment::bands_are_sampled,
    assessment::running_rms_fits_the_record,
    irregularity::track_frame_has_its_grid,
    irregularity::sample_fits_the_transform,
    irregularity::sato_level_is_published,
    irregularity::octave_tables_are_tables,
    irregularity::iso3095_band_lies_in_its_table,
    irregularity::bands_are_ordered,
    irregularity::spacing_resolves_the_shortest_wave,
    irregularity::time_step_resolves_the_shortest_wave,
    irregularity::elements_resolve_the_bending_wave,
    run::speed_is_below_critical,
];

/// A finite number (a value the range check has not reported as not finite).
fn finite(x: f64) -> bool {
    x.is_finite()
}

/// A finite number above zero.
fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

/// The run's duration, s; infinite if the speed is not a positive number.
fn duration_s(sc: &Scenario) -> f64 {
    let r = &sc.run;
    if positive(r.speed_km_h) {
        r.run_distance_m / (r.speed_km_h / 3.6)
    } else {
        f64::INFINITY
    }
}

/// The track's length and element size are usable (both positive and finite).
fn mesh_ok(sc: &Scenario) -> bool {
    positive(sc.track.length_m) && positive(sc.track.element_size_m)
}

/// Whether `x` is a whole multiple of `step` (to 1e-6 of a step).
fn on_grid(x: f64, step: f64) -> bool {
    let r = x / step;
    (r - r.round()).abs() <= 1e-6
}
