//! Unit-typed frequencies: spatial (rad/m) and temporal (Hz) frequencies never mix.

/// Spatial angular frequency (wavenumber), rad/m.
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
pub struct Wavenumber(pub f64);

/// Temporal frequency, Hz.
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
pub struct FrequencyHz(pub f64);

impl Wavenumber {
    pub fn from_wavelength_m(l: f64) -> Self {
        Wavenumber(2.0 * std::f64::consts::PI / l)
    }
    pub fn rad_per_m(self) -> f64 {
        self.0
    }
    pub fn wavelength_m(self) -> f64 {
        2.0 * std::f64::consts::PI / self.0
    }
    /// The temporal frequency at which a wheel at `speed_m_s` meets this wave.
    pub fn at_speed(self, speed_m_s: f64) -> FrequencyHz {
        FrequencyHz(self.0 * speed_m_s / (2.0 * std::f64::consts::PI))
    }
}
