//! Model updating against measurements and the design question answered by search.
//!
//! The fit file and the design file are declared with the other input files
//! (`scenario::fit`); they are read here, with their problems located in the file.
//!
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

pub use crate::scenario::fit::{DesignSpec, FitSpec};

use std::path::{Path, PathBuf};

use crate::record::maxima::Maxima;
use crate::scenario::diagnostic::{locate_findings, read_document, render_all};
use crate::scenario::Finding;

/// What a bad fit or design file gives: every problem found, one a line.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// Bad file or options (exit code 2).
    #[error("{0}")]
    Invalid(String),
    /// I/O (exit code 1).
    #[error("{0}")]
    Io(String),
    /// A run failed numerically (exit code 1).
    #[error("{0}")]
    Failed(String),
    /// Problems of the fit or design file, each on its key (exit code 2): the command
    /// that read the file points each at its value there (`FitSource::render`).
    #[error("{}", .0.iter().map(|f| f.to_string()).collect::<Vec<_>>().join("\n"))]
    Findings(Vec<Finding>),
    /// The search spent its budget of evaluations (`optimiser.max_evaluations`,
    /// `max_evaluations`): how a search stops, not a failure; it never leaves the search.
    #[error("{}", BUDGET_SPENT)]
    BudgetSpent,
    /// Ctrl-C: the directory is resumable (exit code 130).
    #[error("{0}")]
    Interrupted(String),
}

/// The keys of summary.json's `maxima`.
pub fn maxima_keys() -> Vec<String> {
    match serde_json::to_value(Maxima::default()) {
        Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
        _ => Vec::new(),
    }
}

/// Why a search stopped when its budget ran out (fit.json's and design.json's
/// `stopped_by`).
pub const BUDGET_SPENT: &str = "the budget of evaluations is spent";

/// A fit or design file as read: its text, its name in messages and the overrides
/// given with it, to point a problem at its value.
#[derive(Clone, Debug)]
pub struct FitSource {
    pub text: String,
    pub origin: String,
    pub sets: Vec<String>,
}

impl FitSource {
    /// `f` rendered the rustc way, each at its value in the file (or on one line for a
    /// default or an override).
    pub fn render(&self, f: &[Finding]) -> String {
        render_all(&locate_findings(f, &self.text, &self.origin, &self.sets))
    }
}

/// Read a fit or design file with the overrides `sets` (`--set`), check it by itself,
/// and give it with the directory its relative paths are resolved in.
fn read<T: serde::de::DeserializeOwned>(
    path: &Path,
    sets: &[String],
    validate: impl Fn(&T, &[String]) -> Vec<Finding>,
) -> Result<(T, PathBuf, FitSource), FitError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| FitError::Invalid(format!("error: {}: cannot read: {e}", path.display())))?;
    let dir = path.parent().map(|d| d.to_path_buf()).unwrap_or_default();
    let source = FitSource {
        text,
        origin: path.display().to_string(),
        sets: sets.to_vec(),
    };
    let v: T = read_document(&source.text, &source.origin, sets)
        .map_err(|d| FitError::Invalid(render_all(&d)))?;
    let bad = validate(&v, &maxima_keys());
    if !bad.is_empty() {
        return Err(FitError::Invalid(source.render(&bad)));
    }
    Ok((v, dir, source))
}

/// Read a fit file (`trackdyn fit FILE --set KEY=VALUE`).
pub fn load_fit(path: &Path, sets: &[String]) -> Result<(FitSpec, PathBuf, FitSource), FitError> {
    read(path, sets, FitSpec::validate)
}

/// Read a design file (`trackdyn design FILE --set KEY=VALUE`).
pub fn load_design(
    path: &Path,
    sets: &[String],
) -> Result<(DesignSpec, PathBuf, FitSource), FitError> {
    read(path, sets, DesignSpec::validate)
}

/// A file's own problems as an error.
pub(crate) fn findings(bad: Vec<Finding>) -> Result<(), FitError> {
    if bad.is_empty() {
        Ok(())
    } else {
        Err(FitError::Findings(bad))
    }
}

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
