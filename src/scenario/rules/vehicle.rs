//! Rules of `[vehicle]` and `[consist]`.

use super::{finite, V};
use crate::scenario::Scenario;

/// The bogie centres lie farther apart than a bogie's axles.
pub fn bogies_stand_outside_the_wheelbase(sc: &Scenario, v: &mut V) {
    let ve = &sc.vehicle;
    if finite(ve.bogie_centre_distance_m)
        && finite(ve.wheelbase_m)
        && ve.bogie_centre_distance_m <= ve.wheelbase_m
    {
        v.err(
            "vehicle.bogie_centre_distance_m",
            ve.bogie_centre_distance_m,
            format!("must exceed vehicle.wheelbase_m = {}", ve.wheelbase_m),
        );
    }
}

/// In a train, a car is at least as long as its wheels are spread.
pub fn cars_hold_their_wheels(sc: &Scenario, v: &mut V) {
    let ve = &sc.vehicle;
    let spread = ve.bogie_centre_distance_m + ve.wheelbase_m;
    if sc.consist.vehicles > 1 && sc.consist.car_length_m < spread {
        v.err(
            "consist.car_length_m",
            sc.consist.car_length_m,
            format!("must be at least the wheel spread of one car ({spread} m)"),
        );
    }
}
