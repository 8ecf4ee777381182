//! The 2.5D ground model's solution.
//!
//! - `system`: for one frequency, the assembly of the section's complex symmetric
//!   matrices, their factorisation for each wavenumber, the reduced model over the
//!   wavenumber and the adaptive quadrature of the inverse transform;
//! - `impedance`: the tunnel's impedance on that reduced model, the equivalent Winkler
//!   foundation of the 2D model's tunnel beam, and the spring and dashpot fitted to it.

pub mod impedance;
pub mod system;
