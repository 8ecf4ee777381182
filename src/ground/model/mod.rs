//! The 2.5D ground model: materials, the element and the cross-section mesh. It knows no
//! solver (`ground::solver` reads it).
//!
//! - `material`: the homogeneous isotropic solids with hysteretic damping, and the
//!   Rayleigh wave's speed on a half-space of one;
//! - `element`: the nine-node 2.5D element with complex moduli and stretched
//!   coordinates;
//! - `section`: the cross-section mesh of one frequency (the tunnel of the foundation
//!   model, the layered ground, the perfectly matched layers).

pub mod element;
pub mod material;
pub mod section;
