//! Analysis of the coupled 2D system in time: the static state, Newmark time integration, contact iteration, and the
//! time loop's kernels. It reads the track and vehicle models; they know nothing of it.
//!
//! - `coupled`: the coupled train–track analysis (static state, the time loop).
//! - `moving_load`: the track alone under prescribed moving loads.
//! - `newmark`: Newmark's scheme and its update of the state.
//! - `mass_damping`: the Newmark right-hand side `M x1 + C x2`, element by element.
//! - `band`: the banded Cholesky factor of the effective matrix and its sweeps.
//! - `split`: the solve in two parts, on one thread or two.
//! - `sparse_cholesky`: faer's sparse Cholesky (static state, reference in tests).
//! - `lanes`: the SIMD lane types the kernels compute with.
//! - `receptance`: the track's receptances in the frequency domain.
pub mod band;
pub mod coupled;
pub(crate) mod lanes;
pub mod mass_damping;
pub mod moving_load;
pub mod newmark;
pub mod receptance;
pub mod sparse_cholesky;
pub mod split;
pub use coupled::{
    mean_wheel_load, Adapt, AnalysisError, CoupledModel, NodeObserver, NodeView, Observer,
    RunConfig, Simulation, StaticState, StepView, Threads,
};
