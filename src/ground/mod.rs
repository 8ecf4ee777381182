//! The ground around the tunnel in motion (issue 32).
//!
//! Built so far: `fundamental`, the closed-form fundamental solutions of
//! elastodynamics the 2.5D tunnel–ground model is to be tested against. The model
//! itself, its transfer functions and the tunnel's impedance are not built yet, and no
//! command uses this module.

pub mod fundamental;
