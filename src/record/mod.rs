//! Recording: what the analysis emits is turned here into maxima over the evaluation
//! window, envelopes along the track and time histories at observation points. Element
//! forces come from the track's physics modules (track::beam, track::fastener,
//! track::mat); this layer only decides where and when to look.

pub mod acceleration;
pub mod defects;
pub mod maxima;
pub mod timeseries;
pub mod tunnel_force;
pub use acceleration::AccelerationRecorder;
pub use maxima::{Maxima, MaximaRecorder};
pub use timeseries::TimeseriesRecorder;
