//! Discrete rail fasteners: a spring-damper between the rail and the slab at each
//! fastener position (a mesh node). Force positive in compression.

/// Fastener force (N), positive when the rail is pressed onto the slab.
#[inline]
pub fn force(k: f64, c: f64, w_rail: f64, w_slab: f64, v_rail: f64, v_slab: f64) -> f64 {
    k * (w_rail - w_slab) + c * (v_rail - v_slab)
}
