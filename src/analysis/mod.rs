//! Analysis: the static state, Newmark time integration, contact iteration.
pub mod band;
pub mod coupled;
pub mod linalg;
pub mod moving_load;
pub mod newmark;
pub(crate) mod pair;
pub mod split;
pub use coupled::{
    Adapt, AnalysisError, CoupledModel, NodeObserver, NodeView, Observer, RunConfig, Simulation,
    StaticState, StepView, Threads,
};
