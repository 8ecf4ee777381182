//! The ground around the tunnel in motion (issue 32): the 2.5D tunnel–ground model.
//!
//! - `fundamental`: closed-form fundamental solutions of elastodynamics, the references
//!   the model is tested against;
//! - `section`: the cross-section mesh of one frequency (the tunnel of the foundation
//!   model, the layered ground, the perfectly matched layers);
//! - `element`: the nine-node 2.5D element with complex moduli and stretched coordinates.
//!
//! The solver is `analysis::ground`; this module is the model only.

pub mod element;
pub mod fundamental;
pub mod section;
