//! The 3D foundation model's solution.
//!
//! - `harmonic`: the cross-section continuum, one sparse SPD system a harmonic along the
//!   track, factored and solved in parallel;
//! - `calibration`: the rail on its fasteners coupled to the continuum at the rail pads,
//!   solved under the static train, and the 2D model's Winkler stiffness matched to its
//!   maximum tunnel displacement; the soil's radiation damping estimate.

pub mod calibration;
pub mod harmonic;
