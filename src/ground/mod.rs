//! The ground around the tunnel in motion: the 2.5D tunnel–ground model, uniform along
//! the track and solved per frequency and wavenumber (docs/ground.md).
//!
//! - [`model`]: what the ground is: its materials, the nine-node 2.5D element with
//!   complex moduli and stretched coordinates, and the cross-section mesh of one
//!   frequency (the tunnel of the foundation model, the layered ground, the perfectly
//!   matched layers). It knows no solver.
//! - [`solver`]: how it is solved: the assembly of K0 + ξ K1 + ξ² K2 − ω² M and its
//!   factorisation, the reduced model over the wavenumber, the inverse transform's
//!   quadrature ([`solver::system`]); the tunnel's impedance and the equivalent Winkler
//!   foundation of the 2D model's tunnel beam ([`solver::impedance`]).
//! - [`reference`]: closed-form fundamental solutions of elastodynamics, the references
//!   the model is tested against (Stokes, Kelvin, the line load, the rigid cylinder).
//!
//! The path from a run's tunnel forces to receivers is the prediction's
//! (`propagation`), not the model's.

pub mod model;
pub mod reference;
pub mod solver;
