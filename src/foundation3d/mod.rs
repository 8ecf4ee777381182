//! The static 3D slab track–tunnel–soil model of the tunnel's foundation (paper section
//! 2.2; docs/foundation-3d.md), and the Winkler stiffness of the 2D model's tunnel
//! foundation that reproduces its maximum tunnel displacement.
//!
//! - [`model`]: the continuum (slab, mat layer, invert fill, lining and soil as
//!   linear-elastic volume elements on a cross-section mesh, a Fourier series along the
//!   track) and the rail on its fasteners. It knows no solver.
//! - [`solver`]: the section solved harmonic by harmonic ([`solver::harmonic`]), the
//!   rail coupled to it at the fasteners, the static train and the calibration of the
//!   2D model's foundation ([`solver::calibration`]).
//!
//! The 2.5D ground model (`ground`) meshes its tunnel with this model's section.

pub mod model;
pub mod solver;
