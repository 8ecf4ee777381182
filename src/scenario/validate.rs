//! Validation of a whole scenario before anything is allocated. Every problem is
//! reported, each as one line naming the dotted key, the value and what is allowed.

use super::*;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    Error,
    Warning,
}

#[derive(Clone, Debug, Serialize)]
pub struct Finding {
    pub severity: Severity,
    pub key: String,
    pub value: String,
    pub message: String,
}

impl std::fmt::Display for Finding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        write!(f, "{s}: {}", self.statement())
    }
}

impl Finding {
    /// `key = value: message`, or `key: message` for a finding on a key as a whole
    /// (no value).
    pub fn statement(&self) -> String {
        if self.value.is_empty() {
            format!("{}: {}", self.key, self.message)
        } else {
            format!(
                "{} = {}: {}",
                self.key,
                crate::format::value_text(&self.value),
                self.message
            )
        }
    }
}

/// The findings of the rules, as they are made.
pub struct V {
    pub out: Vec<Finding>,
}

impl V {
    pub fn err(&mut self, key: &str, value: impl std::fmt::Display, msg: impl Into<String>) {
        self.out.push(Finding {
            severity: Severity::Error,
            key: key.into(),
            value: value.to_string(),
            message: msg.into(),
        });
    }
    pub fn warn(&mut self, key: &str, value: impl std::fmt::Display, msg: impl Into<String>) {
        self.out.push(Finding {
            severity: Severity::Warning,
            key: key.into(),
            value: value.to_string(),
            message: msg.into(),
        });
    }
}

/// Lowest of three estimates of the track's critical speed (m/s): the rail on its
/// fasteners over a rigid slab, rail and slab on the softest mat over a rigid tunnel,
/// and the whole track on the tunnel foundation; each v = (4 k EI / m^2)^(1/4) for a
/// beam on a Winkler foundation (Hetényi 1946). An estimate, documented as such.
pub fn critical_speed_estimate(sc: &Scenario) -> f64 {
    let ts = sc.track_spec();
    let vcr = |k: f64, ei: f64, m: f64| (4.0 * k * ei / (m * m)).powf(0.25);
    let kf = ts.fastener.stiffness_n_per_m / ts.fastener.spacing_m;
    let kmat = ts
        .mat_zones
        .iter()
        .map(|z| z.stiffness_n_per_m3)
        .fold(f64::INFINITY, f64::min)
        * ts.slab_width_m;
    let a = vcr(kf, ts.rail.ei, ts.rail.mass_per_m);
    let b = vcr(
        kmat,
        ts.slab.ei + ts.rail.ei,
        ts.slab.mass_per_m + ts.rail.mass_per_m,
    );
    let c = vcr(
        ts.foundation.stiffness_n_per_m2,
        ts.tunnel.ei + ts.slab.ei + ts.rail.ei,
        ts.tunnel.mass_per_m + ts.slab.mass_per_m + ts.rail.mass_per_m,
    );
    a.min(b).min(c)
}

/// Shortest wavelength the scenario's irregularity contains.
pub fn shortest_wavelength_m(sc: &Scenario) -> Option<f64> {
    match &sc.irregularity {
        IrregularitySection::None => None,
        IrregularitySection::Harmonic { wavelength_m, .. } => Some(*wavelength_m),
        IrregularitySection::Profile { .. } => None,
        IrregularitySection::Random { spectra, .. } => spectra
            .iter()
            .map(|s| match s {
                SpectrumSection::GermanLow {
                    min_wavelength_m, ..
                }
                | SpectrumSection::GermanHigh {
                    min_wavelength_m, ..
                }
                | SpectrumSection::Sato {
                    min_wavelength_m, ..
                }
                | SpectrumSection::Table {
                    min_wavelength_m, ..
                }
                | SpectrumSection::OctaveTable {
                    min_wavelength_m, ..
                }
                | SpectrumSection::Iso3095 {
                    min_wavelength_m, ..
                } => *min_wavelength_m,
            })
            .reduce(f64::min),
    }
}

/// Steps per passing period of a wavelength below which the time step is too coarse:
/// at 8 steps a period Newmark's period error, (omega dt)^2 / 12, is 5 %.
pub const STEPS_PER_WAVE: f64 = 8.0;

/// Rail elements per bending wavelength below which the element size is too coarse for
/// the highest passing frequency: at 3 the cubic Hermite element with consistent mass
/// has a dispersion (frequency) error of 1.2 %, at 4 of 0.4 % (Bloch analysis of the
/// periodic mesh, docs/irregularity.md); below 3 the error grows and is not monotone.
pub const ELEMENTS_PER_BENDING_WAVE: f64 = 3.0;

/// The same for the Timoshenko rail, whose element converges at the second order where
/// shear dominates: in case 3 its rail acceleration is 35 % below the converged value
/// at 1.5 elements a wavelength of the 8.3 kHz wave, 12 % at 3, 4 % at 6
/// (docs/convergence.md, "The Timoshenko rail").
pub const ELEMENTS_PER_TIMOSHENKO_WAVE: f64 = 6.0;

/// Wavelength of the free bending wave of a beam (EI in N m^2, mass in kg/m) at
/// frequency `f_hz`: 2 pi (EI / (m omega^2))^(1/4). The fasteners and the layers below
/// only lengthen it, so the rule built on it is conservative.
pub fn rail_bending_wavelength_m(ei: f64, mass_per_m: f64, f_hz: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * f_hz;
    2.0 * std::f64::consts::PI * (ei / (mass_per_m * w * w)).powf(0.25)
}

/// Wavelength of the free bending wave of a beam section at `f_hz`: the
/// Euler–Bernoulli one, or for a Timoshenko section the propagating root of its
/// dispersion relation, kGA EI k^4 - w^2 (rho A EI + rho I kGA) k^2
/// + rho A rho I w^4 - rho A kGA w^2 = 0 (shorter: shear and rotary inertia soften it).
pub fn bending_wavelength_m(sec: &crate::track::BeamSection, f_hz: f64) -> f64 {
    let Some(t) = sec.timoshenko() else {
        return rail_bending_wavelength_m(sec.ei, sec.mass_per_m, f_hz);
    };
    let w2 = (2.0 * std::f64::consts::PI * f_hz).powi(2);
    let (ra, ri, ei, kga) = (t.mass_per_m, t.rotary_inertia_per_m, t.ei, t.kappa_ga);
    let b = w2 * (ra * ei + ri * kga);
    let c = ra * ri * w2 * w2 - ra * kga * w2;
    let k2 = (b + (b * b - 4.0 * kga * ei * c).sqrt()) / (2.0 * kga * ei);
    2.0 * std::f64::consts::PI / k2.sqrt()
}

/// The steepest slope of a rail defect, rad: the wheel–rail contact acts vertically
/// at the wheel's position, which holds while the profile's slope is small (at 0.1
/// rad the contact point moves 0.1 R = 43 mm along the wheel, and the slope's cosine
/// is 0.995). Dipped welds and joints in track have slopes of some 5-30 mrad.
pub const MAX_DEFECT_SLOPE: f64 = 0.1;

/// Every problem of the scenario: each value outside the range its key declares
/// (`schema`), then each rule between keys (`rules::ALL`), errors and warnings.
pub fn validate(sc: &Scenario) -> Vec<Finding> {
    let mut v = V {
        out: sc.check_ranges(),
    };
    for rule in super::rules::ALL {
        (rule.check)(sc, &mut v);
    }
    v.out
}
