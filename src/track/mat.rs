//! The continuous resilient layer under the slab (rubber mat or CA mortar), zoned along
//! the track, and its stress. Its stiffness per unit area (N/m^3) times the slab width
//! gives the per-length layer stiffness integrated consistently over each element.

/// One zone of the mat, in model units.
#[derive(Clone, Debug)]
pub struct MatZone {
    pub start_m: f64,
    pub end_m: f64,
    /// Stiffness per unit area, N/m^3.
    pub stiffness_n_per_m3: f64,
    /// Damping per unit area, N s/m^3.
    pub damping_n_s_per_m3: f64,
}

/// Compressive stress in the layer (Pa): stiffness times compression plus damping times
/// compression rate (the force the layer transmits per unit area).
#[inline]
pub fn stress(zone: &MatZone, compression: f64, rate: f64) -> f64 {
    stress_with(
        zone.stiffness_n_per_m3,
        zone.damping_n_s_per_m3,
        compression,
        rate,
    )
}

/// `stress` for the zone's stiffness `k` (N/m^3) and damping `c` (N s/m^3).
#[inline]
pub fn stress_with(k: f64, c: f64, compression: f64, rate: f64) -> f64 {
    k * compression + c * rate
}
