//! Vibration assessment from time histories: one-third-octave band levels.
//!
//! Not yet wired into runs or studies (it will read the recorders' time histories, never
//! the time loop); weighted levels, insertion loss and the track receptance are still
//! to come.
pub mod bands;
