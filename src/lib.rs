//! trackdyn: vertical train – slab track – tunnel coupled dynamics.
//!
//! Layers: [`scenario`] (plain data, validated) -> [`track`] and [`vehicle`] (models and
//! matrices) -> [`analysis`] (static state, time integration, contact) -> [`record`]
//! (maxima, time series, summaries).
// Numeric kernels index several arrays in lockstep by the same DOF or node number;
// index loops say that more plainly than zipped iterators.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod assess;
pub mod commands;
pub mod contact;
pub mod files;
pub mod fit;
pub mod format;
pub mod foundation3d;
pub mod ground;
pub mod irregularity;
pub mod output;
pub mod plot;
pub mod propagation;
pub mod record;
pub mod run;
pub mod scenario;
pub mod study;
pub mod track;
pub mod units;
pub mod vehicle;
