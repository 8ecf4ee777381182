//! Model updating against measurements and the design question answered by search.
//!
//! - `spec`: the fit file and the design file, their schemas and checks;
//! - `objective`: the weighted residuals, the objective and the Gauss–Newton
//!   covariance at the optimum;
//! - `evaluate`: an evaluation, every case and seed run at one set of parameter
//!   values with the study's machinery, kept on disk and read back from it;
//! - `search`: `trackdyn fit` (Nelder–Mead in the unit cube of the bounds, the check at
//!   the own time step, the Jacobian);
//! - `report`: what a fit writes;
//! - `design`: `trackdyn design` (bracketing and Brent's method on common seeds).

pub mod design;
pub mod evaluate;
pub mod objective;
pub mod report;
pub mod search;
pub mod spec;

pub use spec::{DesignSpec, FitError, FitSpec};
