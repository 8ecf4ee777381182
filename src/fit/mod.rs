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

use std::path::{Path, PathBuf};

/// Options of a fit or a design search.
#[derive(Clone, Debug)]
pub struct Options {
    pub out: PathBuf,
    /// Runs side by side (None: all cores).
    pub jobs: Option<usize>,
    pub resume: bool,
    pub force: bool,
    pub plots: bool,
}

/// Write `file` (fit.json, design.json) with a status and the file the search runs
/// under `key`: what an unfinished search leaves.
pub(crate) fn write_status<T: serde::Serialize>(
    out: &Path,
    file: &str,
    key: &str,
    spec: &T,
    status: &str,
    reason: &str,
) -> Result<(), FitError> {
    let mut v = serde_json::json!({
        "status": status,
        "reason": reason,
        "trackdyn_version": env!("CARGO_PKG_VERSION"),
    });
    v[key] = serde_json::to_value(spec).expect("json");
    crate::output::write_atomic(
        out,
        file,
        serde_json::to_string_pretty(&v).expect("json").as_bytes(),
    )
    .map_err(|e| FitError::Io(format!("error: {e}")))
}
