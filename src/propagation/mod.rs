//! Vibration where people live: the forces a run's track puts into the tunnel
//! (`record::tunnel_force`), carried by the 2.5D ground model (`ground`,
//! `ground::solver::system`) to receivers on the ground surface and at buildings beside the
//! line (`propagation::path`), and judged against the criteria engineers use.
//!
//! - `solve`: the ground model's frequencies, each its own mesh, in parallel under a
//!   memory budget.
//! - `predict`: the scenario's receivers, checked before the run and predicted after it.
//! - `building`: a building's correction per band, from the user's CSV.
//! - `cache`: what is solved for a run, kept on disk by its inputs.
//! - `impedance`: the tunnel's impedance and the spring and dashpot fitted to it.
//! - `foundation`: a scenario's tunnel foundation from that fit.
//! - `transfer`: the receivers' transfer functions, solved once and cached.
//! - `tunnel`: the 2D model's tunnel beam against a ground file's lining.

pub mod building;
pub mod cache;
pub mod foundation;
pub mod impedance;
pub mod path;
pub mod predict;
pub mod solve;
pub mod transfer;
pub mod tunnel;

/// Why the ground model or the prediction cannot go on.
#[derive(Debug, thiserror::Error)]
pub enum GroundRunError {
    /// Invalid input: exit code 2.
    #[error("{0}")]
    Invalid(String),
    /// Reading or writing failed: exit code 1.
    #[error("{0}")]
    Io(String),
}
