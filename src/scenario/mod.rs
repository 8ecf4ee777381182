//! Scenario files: plain data, with the defaults and their sources listed in
//! docs/parameters.md (the paper's Tables 1 and 2 and the values it leaves out),
//! validated before anything is allocated.
//!
//! Units are in the key names. Every key has a default; a scenario file only states
//! what differs. Unknown keys are errors.

pub mod diagnostic;
pub mod embedded;
pub mod foundation3d;
pub mod validate;

use serde::{Deserialize, Serialize};

pub use diagnostic::Diagnostic;
pub use validate::{validate, Finding, Severity};

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    pub vehicle: VehicleSection,
    pub consist: ConsistSection,
    pub track: TrackSection,
    pub contact: ContactSection,
    pub irregularity: IrregularitySection,
    pub run: RunSection,
    pub evaluation: EvaluationSection,
    pub output: OutputSection,
    pub assessment: AssessmentSection,
    /// Discrete rail defects added to the irregularity (`irregularity::defects`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub defects: Vec<DefectSection>,
}

/// One discrete rail defect, at `position_m` or, with `spacing_m`, at every
/// `spacing_m` from there to the end of the evaluation window.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum DefectSection {
    /// A cosine dip of `depth_mm` over `length_m`, centred on the weld.
    DippedWeld {
        position_m: f64,
        depth_mm: f64,
        length_m: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        spacing_m: Option<f64>,
    },
    /// Both rail ends dipped towards the joint over `dip_length_m`, turning the wheel's
    /// path through the total dip angle `dip_angle_mrad` (2 alpha), and the gap between
    /// the rail ends, which the wheel bridges.
    Joint {
        position_m: f64,
        dip_angle_mrad: f64,
        #[serde(default = "d_joint_dip_length")]
        dip_length_m: f64,
        #[serde(default)]
        gap_mm: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        spacing_m: Option<f64>,
    },
    /// A flat on one wheel (`irregularity::wheel_flat`): `vehicle` and `wheel` count
    /// from 1 at the front; `position_m` is where that wheel is when the flat's middle
    /// is under it, and the flat meets the rail again every turn of the wheel before
    /// and after. A sharp flat's depth follows from its length and the wheel radius
    /// (`depth_mm`, if given, must agree with it); a rounded one needs `depth_mm`.
    WheelFlat {
        vehicle: usize,
        wheel: usize,
        position_m: f64,
        length_mm: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        depth_mm: Option<f64>,
        shape: crate::irregularity::wheel_flat::FlatShape,
    },
}

/// The length of a joint's dip on each rail end (British Rail's idealised dipped joint
/// is a V over about a metre in all).
fn d_joint_dip_length() -> f64 {
    0.5
}

impl DefectSection {
    pub fn position_m(&self) -> f64 {
        match self {
            DefectSection::DippedWeld { position_m, .. }
            | DefectSection::Joint { position_m, .. }
            | DefectSection::WheelFlat { position_m, .. } => *position_m,
        }
    }
    pub fn spacing_m(&self) -> Option<f64> {
        match self {
            DefectSection::DippedWeld { spacing_m, .. }
            | DefectSection::Joint { spacing_m, .. } => *spacing_m,
            DefectSection::WheelFlat { .. } => None,
        }
    }
    pub fn kind(&self) -> &'static str {
        match self {
            DefectSection::DippedWeld { .. } => "dipped-weld",
            DefectSection::Joint { .. } => "joint",
            DefectSection::WheelFlat { .. } => "wheel-flat",
        }
    }
    /// The defect at `x` (one of its instances), as the irregularity adds it; None for
    /// a wheel flat, which is the wheel's, not the rail's.
    pub fn at(
        &self,
        x: f64,
        wheel_radius_m: f64,
    ) -> Option<crate::irregularity::defects::RailDefect> {
        use crate::irregularity::defects::RailDefect;
        Some(match *self {
            DefectSection::DippedWeld {
                depth_mm, length_m, ..
            } => RailDefect::DippedWeld {
                position_m: x,
                depth_m: depth_mm * 1e-3,
                length_m,
            },
            DefectSection::Joint {
                dip_angle_mrad,
                dip_length_m,
                gap_mm,
                ..
            } => RailDefect::Joint {
                position_m: x,
                dip_angle_rad: dip_angle_mrad * 1e-3,
                dip_length_m,
                gap_m: gap_mm * 1e-3,
                wheel_radius_m,
            },
            DefectSection::WheelFlat { .. } => return None,
        })
    }
}

impl Scenario {
    /// Every instance of every rail defect: (index of its `[[defects]]` entry, the
    /// defect). A periodic one repeats from its position up to the end of the
    /// evaluation window.
    pub fn defect_instances(&self) -> Vec<(usize, crate::irregularity::defects::RailDefect)> {
        let mut out = Vec::new();
        let r = self.contact.wheel_radius_m;
        for (i, d) in self.defects.iter().enumerate() {
            let x0 = d.position_m();
            match d.spacing_m() {
                Some(s) if s > 0.0 => {
                    let mut k = 0usize;
                    while x0 + k as f64 * s <= self.evaluation.window_end_m && k < 100_000 {
                        out.extend(d.at(x0 + k as f64 * s, r).map(|d| (i, d)));
                        k += 1;
                    }
                }
                _ => out.extend(d.at(x0, r).map(|d| (i, d))),
            }
        }
        out
    }

    /// The wheel flats: (index of its `[[defects]]` entry, the flat), the wheel counted
    /// in the consist's order.
    pub fn wheel_flats(&self) -> Vec<(usize, crate::irregularity::wheel_flat::WheelFlat)> {
        use crate::irregularity::wheel_flat::WheelFlat;
        let per_vehicle = crate::vehicle::WHEELS_PER_VEHICLE;
        self.defects
            .iter()
            .enumerate()
            .filter_map(|(i, d)| match *d {
                DefectSection::WheelFlat {
                    vehicle,
                    wheel,
                    position_m,
                    length_mm,
                    depth_mm,
                    shape,
                } => Some((
                    i,
                    WheelFlat::new(
                        vehicle.saturating_sub(1) * per_vehicle + wheel.saturating_sub(1),
                        shape,
                        length_mm * 1e-3,
                        depth_mm.map(|d| d * 1e-3),
                        self.contact.wheel_radius_m,
                        position_m,
                    ),
                )),
                _ => None,
            })
            .collect()
    }
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            name: "custom".into(),
            description: String::new(),
            vehicle: Default::default(),
            consist: Default::default(),
            track: Default::default(),
            contact: Default::default(),
            irregularity: Default::default(),
            run: Default::default(),
            evaluation: Default::default(),
            output: Default::default(),
            assessment: Default::default(),
            defects: Vec::new(),
        }
    }
}

/// The 10-DOF vehicle, half-vehicle values (one rail).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleSection {
    pub car_body_mass_kg: f64,
    pub car_body_pitch_inertia_kg_m2: f64,
    pub bogie_mass_kg: f64,
    pub bogie_pitch_inertia_kg_m2: f64,
    pub wheelset_mass_kg: f64,
    pub primary_stiffness_n_per_m: f64,
    pub primary_damping_n_s_per_m: f64,
    pub secondary_stiffness_n_per_m: f64,
    pub secondary_damping_n_s_per_m: f64,
    pub wheelbase_m: f64,
    pub bogie_centre_distance_m: f64,
}

impl Default for VehicleSection {
    fn default() -> Self {
        VehicleSection {
            car_body_mass_kg: 21200.0,
            car_body_pitch_inertia_kg_m2: 685000.0,
            bogie_mass_kg: 1700.0,
            bogie_pitch_inertia_kg_m2: 1800.0,
            wheelset_mass_kg: 1100.0,
            primary_stiffness_n_per_m: 1.04e6,
            primary_damping_n_s_per_m: 3.5e4,
            secondary_stiffness_n_per_m: 4.0e5,
            secondary_damping_n_s_per_m: 3.5e4,
            wheelbase_m: 2.5,
            bogie_centre_distance_m: 17.375,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ConsistSection {
    pub vehicles: usize,
    pub car_length_m: f64,
}

impl Default for ConsistSection {
    fn default() -> Self {
        ConsistSection {
            vehicles: 1,
            car_length_m: 25.0,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackSection {
    pub length_m: f64,
    pub element_size_m: f64,
    pub rail: RailSection,
    pub fastener: FastenerSection,
    pub slab: SlabSection,
    pub mat: MatSection,
    pub tunnel: TunnelSection,
    pub foundation: FoundationSection,
}

impl Default for TrackSection {
    fn default() -> Self {
        TrackSection {
            length_m: 200.0,
            element_size_m: 0.15625,
            rail: Default::default(),
            fastener: Default::default(),
            slab: Default::default(),
            mat: Default::default(),
            tunnel: Default::default(),
            foundation: Default::default(),
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RailSection {
    pub area_cm2: f64,
    pub second_moment_cm4: f64,
    pub youngs_modulus_gpa: f64,
    pub density_kg_m3: f64,
}

impl Default for RailSection {
    fn default() -> Self {
        RailSection {
            area_cm2: 77.45,
            second_moment_cm4: 3217.0,
            youngs_modulus_gpa: 210.0,
            density_kg_m3: 7800.0,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FastenerModelKey {
    Discrete,
    Smeared,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FastenerSection {
    pub spacing_m: f64,
    pub first_position_m: f64,
    pub stiffness_kn_per_mm: f64,
    pub damping_kn_s_per_m: f64,
    pub model: FastenerModelKey,
}

impl Default for FastenerSection {
    fn default() -> Self {
        FastenerSection {
            spacing_m: 0.625,
            first_position_m: 0.0,
            stiffness_kn_per_mm: 30.0,
            damping_kn_s_per_m: 20.0,
            model: FastenerModelKey::Discrete,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SlabSection {
    pub width_m: f64,
    pub thickness_m: f64,
    pub youngs_modulus_gpa: f64,
    pub density_kg_m3: f64,
}

impl Default for SlabSection {
    fn default() -> Self {
        SlabSection {
            width_m: 1.2,
            thickness_m: 0.19,
            youngs_modulus_gpa: 36.0,
            density_kg_m3: 2500.0,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MatSection {
    /// Default damping per unit area for zones that do not set their own.
    pub damping_n_s_per_m3: f64,
    pub zones: Vec<MatZoneSection>,
}

impl Default for MatSection {
    fn default() -> Self {
        MatSection {
            damping_n_s_per_m3: 3.5e4,
            zones: vec![MatZoneSection {
                start_m: 0.0,
                end_m: None,
                stiffness_n_per_mm3: 0.04,
                damping_n_s_per_m3: None,
            }],
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MatZoneSection {
    pub start_m: f64,
    /// Omitted: to the end of the track.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_m: Option<f64>,
    pub stiffness_n_per_mm3: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_n_s_per_m3: Option<f64>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TunnelSection {
    /// "semi-infinite" (static end stiffness of an endless tunnel on its foundation)
    /// or "free".
    pub ends: TunnelEndsKey,
    pub area_m2: f64,
    pub second_moment_m4: f64,
    pub youngs_modulus_gpa: f64,
    pub density_kg_m3: f64,
}

impl Default for TunnelSection {
    fn default() -> Self {
        TunnelSection {
            ends: TunnelEndsKey::SemiInfinite,
            area_m2: 6.5,
            second_moment_m4: 125.0,
            youngs_modulus_gpa: 34.5,
            density_kg_m3: 2500.0,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TunnelEndsKey {
    SemiInfinite,
    Free,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FoundationSection {
    pub stiffness_n_per_m2: f64,
    pub damping_n_s_per_m2: f64,
    /// Length of the absorbing buffer at each end (0: none).
    pub absorbing_length_m: f64,
    /// Foundation damping reached at the track ends inside the buffers.
    pub absorbing_damping_n_s_per_m2: f64,
}

impl Default for FoundationSection {
    fn default() -> Self {
        FoundationSection {
            stiffness_n_per_m2: 6.0e6,
            damping_n_s_per_m2: 6.0e4,
            absorbing_length_m: 30.0,
            absorbing_damping_n_s_per_m2: 3.0e7,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactSection {
    /// G in m/N^(2/3); when omitted it follows from the wheel radius and tread.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub constant_m_per_n2_3: Option<f64>,
    pub wheel_radius_m: f64,
    pub tread: crate::contact::Tread,
    /// The contact filter on the irregularity each wheel meets
    /// (`irregularity::contact_filter`): "none" (the paper's), "averaging" or
    /// "remington".
    pub filter: ContactFilterKind,
    /// The contact patch's length along the rail; when omitted, the Hertz ellipse's
    /// at the static wheel load (`contact::contact_patch`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub patch_length_mm: Option<f64>,
    /// The wheel tread's transverse (profile) radius; omitted: flat across, as a
    /// conical tread.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wheel_transverse_radius_m: Option<f64>,
    /// The rail head's crown radius (0.3 m: CHN60 and UIC 60).
    pub rail_transverse_radius_m: f64,
}

/// The contact filter's model (`irregularity::contact_filter`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ContactFilterKind {
    /// The wheel follows the profile at the contact point (the paper's model).
    #[default]
    None,
    /// The profile's plain mean over the patch length: H = sin(ka) / (ka).
    Averaging,
    /// The mean over the patch's area for roughness uniform across it: H = 2 J1(ka) / (ka).
    Remington,
}

impl Default for ContactSection {
    fn default() -> Self {
        ContactSection {
            constant_m_per_n2_3: None,
            wheel_radius_m: 0.43,
            tread: crate::contact::Tread::Conical,
            filter: ContactFilterKind::None,
            patch_length_mm: None,
            wheel_transverse_radius_m: None,
            rail_transverse_radius_m: 0.3,
        }
    }
}

/// One spectrum of a random irregularity, with its wavelength band.
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum SpectrumSection {
    /// German vertical profile, low interference (Av = 4.032e-7 m rad).
    GermanLow {
        min_wavelength_m: f64,
        max_wavelength_m: f64,
    },
    /// German vertical profile, high interference (Av = 1.080e-6 m rad).
    GermanHigh {
        min_wavelength_m: f64,
        max_wavelength_m: f64,
    },
    /// Sato short-wave spectrum S = A / Omega^3.
    Sato {
        a: f64,
        min_wavelength_m: f64,
        max_wavelength_m: f64,
    },
    /// A table file: header names the columns, `wavenumber_rad_per_m` or `wavelength_m`,
    /// and `psd_m2_per_rad_per_m`; interpolated log-log.
    Table {
        file: String,
        min_wavelength_m: f64,
        max_wavelength_m: f64,
    },
    /// Roughness levels in one-third-octave wavelength bands, dB re 1 um (as EN 15610
    /// measurements are written): `wavelengths_m` the band centres, sorted, no gaps.
    /// The band defaults to the table's outer band edges.
    OctaveTable {
        wavelengths_m: Vec<f64>,
        levels_db: Vec<f64>,
        min_wavelength_m: f64,
        max_wavelength_m: f64,
    },
    /// The EN ISO 3095:2013 rail-roughness limit (`irregularity::spectra::iso3095`).
    Iso3095 {
        min_wavelength_m: f64,
        max_wavelength_m: f64,
    },
}
fn d_german_min() -> f64 {
    1.0
}
fn d_german_max() -> f64 {
    80.0
}
fn d_sato_a() -> f64 {
    3.15e-7
}
fn d_sato_min() -> f64 {
    0.01
}
fn d_sato_max() -> f64 {
    1.0
}
/// The ISO 3095 spectrum's default band: the wavelengths the paper's model resolves at
/// its default profile spacing and time step (those of the Sato band).
fn d_iso_min() -> f64 {
    0.01
}
fn d_iso_max() -> f64 {
    1.0
}
/// The outer band edges of a one-third-octave table (0 and 0 if it lists no valid
/// band: validation reports the table).
fn octave_table_range(wavelengths_m: &[f64]) -> (f64, f64) {
    let ks: Vec<i32> = wavelengths_m
        .iter()
        .filter_map(|&c| crate::irregularity::spectra::third_octave_band(c))
        .collect();
    match (ks.iter().min(), ks.iter().max()) {
        (Some(&lo), Some(&hi)) => (
            crate::irregularity::spectra::third_octave_centre_m(lo) * 10f64.powf(-0.05),
            crate::irregularity::spectra::third_octave_centre_m(hi) * 10f64.powf(0.05),
        ),
        _ => (0.0, 0.0),
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SynthesisMethod {
    Series,
    Ifft,
}

/// Which grid a random sample is drawn on (`irregularity::synthesis::Frame`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SampleFrame {
    /// The model's length and spacing set the grid (the paper scenarios').
    #[default]
    Model,
    /// A fixed grid of period 4000 m: the same profile at the same x on models of any
    /// length and spacing.
    Track,
}

#[derive(Clone, Debug, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum IrregularitySection {
    /// Smooth track.
    None,
    /// z0 = amplitude cos(2 pi x / wavelength).
    Harmonic {
        amplitude_mm: f64,
        wavelength_m: f64,
    },
    /// A CSV file with columns x_m,z_m (uniform spacing; z positive = dip).
    Profile { file: String },
    /// A random sample of the sum of the listed spectra.
    Random {
        spectra: Vec<SpectrumSection>,
        seed: u64,
        method: SynthesisMethod,
        /// Sample spacing of the profile; at most the shortest wavelength / 8.
        sample_spacing_m: f64,
        /// Length of the cosine taper at each end of the profile.
        taper_m: f64,
        /// The grid the sample is drawn on: the model's or the track's.
        frame: SampleFrame,
    },
}
fn d_spectra() -> Vec<SpectrumSection> {
    vec![
        SpectrumSection::GermanLow {
            min_wavelength_m: 1.0,
            max_wavelength_m: 80.0,
        },
        SpectrumSection::Sato {
            a: 3.15e-7,
            min_wavelength_m: 0.01,
            max_wavelength_m: 1.0,
        },
    ]
}
fn d_seed() -> u64 {
    2014
}
fn d_method() -> SynthesisMethod {
    SynthesisMethod::Series
}
fn d_dx() -> f64 {
    0.00125
}
fn d_taper() -> f64 {
    5.0
}

// The two tables with a `kind` are read through a table of every key of every kind
// (`IrregularityKeys`, `SpectrumKeys`): each key is then checked for its type under its
// own dotted path (`irregularity.seed`, `irregularity.spectra[0].min_wavelength_m`),
// which serde's internally tagged enums lose, and a key of another kind is an unknown
// key of this one.

#[derive(Deserialize)]
#[serde(rename_all = "kebab-case")]
enum IrregularityKind {
    None,
    Harmonic,
    Profile,
    Random,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct IrregularityKeys {
    kind: IrregularityKind,
    amplitude_mm: Option<f64>,
    wavelength_m: Option<f64>,
    file: Option<String>,
    spectra: Option<Vec<SpectrumSection>>,
    seed: Option<u64>,
    method: Option<SynthesisMethod>,
    sample_spacing_m: Option<f64>,
    taper_m: Option<f64>,
    frame: Option<SampleFrame>,
}

#[derive(Deserialize)]
#[serde(rename_all = "kebab-case")]
enum SpectrumKind {
    GermanLow,
    GermanHigh,
    Sato,
    Table,
    OctaveTable,
    Iso3095,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpectrumKeys {
    kind: SpectrumKind,
    a: Option<f64>,
    file: Option<String>,
    wavelengths_m: Option<Vec<f64>>,
    levels_db: Option<Vec<f64>>,
    min_wavelength_m: Option<f64>,
    max_wavelength_m: Option<f64>,
}

/// The error for the first key of `given` (name, present) that `allowed` lacks.
fn keys_of_kind<E: serde::de::Error>(
    given: &[(&'static str, bool)],
    allowed: &'static [&'static str],
) -> Result<(), E> {
    match given
        .iter()
        .find(|(k, there)| *there && !allowed.contains(k))
    {
        Some((k, _)) => Err(E::unknown_field(k, allowed)),
        None => Ok(()),
    }
}

fn required<T, E: serde::de::Error>(v: Option<T>, key: &'static str) -> Result<T, E> {
    v.ok_or_else(|| E::missing_field(key))
}

impl<'de> Deserialize<'de> for IrregularitySection {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let k = IrregularityKeys::deserialize(d)?;
        let given = [
            ("amplitude_mm", k.amplitude_mm.is_some()),
            ("wavelength_m", k.wavelength_m.is_some()),
            ("file", k.file.is_some()),
            ("spectra", k.spectra.is_some()),
            ("seed", k.seed.is_some()),
            ("method", k.method.is_some()),
            ("sample_spacing_m", k.sample_spacing_m.is_some()),
            ("taper_m", k.taper_m.is_some()),
            ("frame", k.frame.is_some()),
        ];
        Ok(match k.kind {
            IrregularityKind::None => {
                keys_of_kind(&given, &["kind"])?;
                IrregularitySection::None
            }
            IrregularityKind::Harmonic => {
                keys_of_kind(&given, &["kind", "amplitude_mm", "wavelength_m"])?;
                IrregularitySection::Harmonic {
                    amplitude_mm: required(k.amplitude_mm, "amplitude_mm")?,
                    wavelength_m: required(k.wavelength_m, "wavelength_m")?,
                }
            }
            IrregularityKind::Profile => {
                keys_of_kind(&given, &["kind", "file"])?;
                IrregularitySection::Profile {
                    file: required(k.file, "file")?,
                }
            }
            IrregularityKind::Random => {
                keys_of_kind(
                    &given,
                    &[
                        "kind",
                        "spectra",
                        "seed",
                        "method",
                        "sample_spacing_m",
                        "taper_m",
                        "frame",
                    ],
                )?;
                IrregularitySection::Random {
                    spectra: k.spectra.unwrap_or_else(d_spectra),
                    seed: k.seed.unwrap_or_else(d_seed),
                    method: k.method.unwrap_or_else(d_method),
                    sample_spacing_m: k.sample_spacing_m.unwrap_or_else(d_dx),
                    taper_m: k.taper_m.unwrap_or_else(d_taper),
                    frame: k.frame.unwrap_or_default(),
                }
            }
        })
    }
}

impl<'de> Deserialize<'de> for SpectrumSection {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let k = SpectrumKeys::deserialize(d)?;
        let given = [
            ("a", k.a.is_some()),
            ("file", k.file.is_some()),
            ("wavelengths_m", k.wavelengths_m.is_some()),
            ("levels_db", k.levels_db.is_some()),
            ("min_wavelength_m", k.min_wavelength_m.is_some()),
            ("max_wavelength_m", k.max_wavelength_m.is_some()),
        ];
        const GERMAN: &[&str] = &["kind", "min_wavelength_m", "max_wavelength_m"];
        Ok(match k.kind {
            SpectrumKind::GermanLow | SpectrumKind::GermanHigh => {
                keys_of_kind(&given, GERMAN)?;
                let min_wavelength_m = k.min_wavelength_m.unwrap_or_else(d_german_min);
                let max_wavelength_m = k.max_wavelength_m.unwrap_or_else(d_german_max);
                if matches!(k.kind, SpectrumKind::GermanLow) {
                    SpectrumSection::GermanLow {
                        min_wavelength_m,
                        max_wavelength_m,
                    }
                } else {
                    SpectrumSection::GermanHigh {
                        min_wavelength_m,
                        max_wavelength_m,
                    }
                }
            }
            SpectrumKind::Sato => {
                keys_of_kind(
                    &given,
                    &["kind", "a", "min_wavelength_m", "max_wavelength_m"],
                )?;
                SpectrumSection::Sato {
                    a: k.a.unwrap_or_else(d_sato_a),
                    min_wavelength_m: k.min_wavelength_m.unwrap_or_else(d_sato_min),
                    max_wavelength_m: k.max_wavelength_m.unwrap_or_else(d_sato_max),
                }
            }
            SpectrumKind::Table => {
                keys_of_kind(
                    &given,
                    &["kind", "file", "min_wavelength_m", "max_wavelength_m"],
                )?;
                SpectrumSection::Table {
                    file: required(k.file, "file")?,
                    min_wavelength_m: required(k.min_wavelength_m, "min_wavelength_m")?,
                    max_wavelength_m: required(k.max_wavelength_m, "max_wavelength_m")?,
                }
            }
            SpectrumKind::OctaveTable => {
                keys_of_kind(
                    &given,
                    &[
                        "kind",
                        "wavelengths_m",
                        "levels_db",
                        "min_wavelength_m",
                        "max_wavelength_m",
                    ],
                )?;
                let wavelengths_m = required(k.wavelengths_m, "wavelengths_m")?;
                let (lo, hi) = octave_table_range(&wavelengths_m);
                SpectrumSection::OctaveTable {
                    levels_db: required(k.levels_db, "levels_db")?,
                    min_wavelength_m: k.min_wavelength_m.unwrap_or(lo),
                    max_wavelength_m: k.max_wavelength_m.unwrap_or(hi),
                    wavelengths_m,
                }
            }
            SpectrumKind::Iso3095 => {
                keys_of_kind(&given, GERMAN)?;
                SpectrumSection::Iso3095 {
                    min_wavelength_m: k.min_wavelength_m.unwrap_or_else(d_iso_min),
                    max_wavelength_m: k.max_wavelength_m.unwrap_or_else(d_iso_max),
                }
            }
        })
    }
}

impl Default for IrregularitySection {
    fn default() -> Self {
        IrregularitySection::Random {
            spectra: d_spectra(),
            seed: d_seed(),
            method: d_method(),
            sample_spacing_m: d_dx(),
            taper_m: d_taper(),
            frame: SampleFrame::Model,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunSection {
    pub speed_km_h: f64,
    pub time_step_s: f64,
    /// Position of the leading vehicle's car-body centre at t = 0.
    pub start_position_m: f64,
    /// Distance the train travels.
    pub run_distance_m: f64,
    /// Convergence of the contact forces: max |dP| / static wheel load.
    pub contact_tolerance: f64,
    pub contact_max_iterations: usize,
    /// Convergence of the static state, same measure.
    pub static_tolerance: f64,
}

impl Default for RunSection {
    fn default() -> Self {
        RunSection {
            speed_km_h: 300.0,
            time_step_s: 8.0e-6,
            start_position_m: 40.0,
            run_distance_m: 110.0,
            contact_tolerance: 1e-10,
            contact_max_iterations: 50,
            static_tolerance: 1e-10,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvaluationSection {
    pub window_start_m: f64,
    pub window_end_m: f64,
    /// Steps before this time enter no maximum: the start-up transient of the sudden
    /// start from the static state (docs/model.md).
    pub start_time_s: f64,
}

impl Default for EvaluationSection {
    fn default() -> Self {
        EvaluationSection {
            window_start_m: 60.0,
            window_end_m: 140.0,
            start_time_s: 0.1,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSection {
    pub observation_points_m: Vec<f64>,
    pub timeseries: bool,
    /// Write every n-th step to timeseries.csv.
    pub timeseries_every_steps: usize,
    /// Write the envelope of the maxima along the track (envelope.csv).
    pub envelopes: bool,
}

impl Default for OutputSection {
    fn default() -> Self {
        OutputSection {
            observation_points_m: vec![100.0],
            timeseries: true,
            timeseries_every_steps: 5,
            envelopes: true,
        }
    }
}

/// The running-RMS window when none is given (ISO 2631-1's and GB 10071's 1 s).
pub const DEFAULT_RUNNING_RMS_WINDOW_S: f64 = 1.0;

/// Vibration assessment of the accelerations at the observation points, sampled as
/// the time series are (every `output.timeseries_every_steps` steps), from
/// `evaluation.start_time_s` to the end of the run (docs/assessment.md).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AssessmentSection {
    /// One-third-octave band levels (spectra.csv) and weighted levels (summary.json).
    pub bands: bool,
    /// Centre of the lowest band, Hz (nominal or exact).
    pub lowest_band_hz: f64,
    /// Centre of the highest band, Hz; None: the highest whose upper edge lies below a
    /// third of the sampling rate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub highest_band_hz: Option<f64>,
    /// Window of the running RMS, s; None: 1 s, or the whole record if it is shorter.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub running_rms_window_s: Option<f64>,
}

impl Default for AssessmentSection {
    fn default() -> Self {
        AssessmentSection {
            bands: true,
            lowest_band_hz: 1.0,
            highest_band_hz: None,
            running_rms_window_s: None,
        }
    }
}

impl Scenario {
    /// The sampling rate of the time series and of the assessment.
    pub fn output_sampling_hz(&self) -> f64 {
        1.0 / (self.run.time_step_s * self.output.timeseries_every_steps.max(1) as f64)
    }

    /// The assessment's settings in the library's terms, for a record of `record_s`.
    pub fn assessment_settings(&self, record_s: f64) -> crate::assess::Settings {
        use crate::units::FrequencyHz;
        crate::assess::Settings {
            lowest: FrequencyHz(self.assessment.lowest_band_hz),
            highest: self.assessment.highest_band_hz.map(FrequencyHz),
            window_s: self
                .assessment
                .running_rms_window_s
                .unwrap_or(DEFAULT_RUNNING_RMS_WINDOW_S.min(record_s)),
        }
    }
}

/// A problem reading a scenario.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// Every problem of the document (syntax, unknown keys, wrong types, overrides),
    /// rendered the rustc way by `Display`.
    #[error("{}", diagnostic::render_all(.0))]
    Input(Vec<Diagnostic>),
    #[error("unknown scenario '{0}': not a file and not an embedded scenario (see `trackdyn scenarios`)")]
    Unknown(String),
    #[error("cannot read {path}: {err}")]
    Io { path: String, err: std::io::Error },
}

impl ScenarioError {
    /// One line a problem: `file:line:column: key: message`.
    pub fn one_line(&self) -> String {
        match self {
            ScenarioError::Input(d) => d
                .iter()
                .map(Diagnostic::one_line)
                .collect::<Vec<_>>()
                .join("\n"),
            e => e.to_string(),
        }
    }
}

/// Parse scenario text (named `origin` in messages), apply `key=value` overrides, and
/// deserialize it; every problem is reported with its place (`diagnostic`).
pub fn parse(text: &str, origin: &str, sets: &[String]) -> Result<Scenario, ScenarioError> {
    diagnostic::read_document_with_defaults(text, origin, sets).map_err(ScenarioError::Input)
}

/// A scenario's text as read: from a file or an embedded scenario.
#[derive(Clone, Debug)]
pub struct Source {
    pub text: String,
    /// How messages name it: the path or the embedded name.
    pub origin: String,
    /// Where the files it names resolve.
    pub base: std::path::PathBuf,
}

impl Source {
    /// The scenario file `spec`, or the embedded scenario of that name (the default
    /// scenario when None).
    pub fn read(spec: Option<&str>) -> Result<Source, ScenarioError> {
        let spec = spec.unwrap_or(embedded::DEFAULT);
        let path = std::path::Path::new(spec);
        if path.exists() {
            let text = std::fs::read_to_string(path).map_err(|err| ScenarioError::Io {
                path: spec.into(),
                err,
            })?;
            let base = path.parent().map(|p| p.to_path_buf()).unwrap_or_default();
            return Ok(Source {
                text,
                origin: spec.into(),
                base,
            });
        }
        match embedded::get(spec) {
            Some(text) => Ok(Source {
                text: text.into(),
                origin: spec.into(),
                base: std::path::PathBuf::from("."),
            }),
            None => Err(ScenarioError::Unknown(spec.into())),
        }
    }

    /// The scenario, with the overrides `sets`.
    pub fn parse(&self, sets: &[String]) -> Result<Scenario, ScenarioError> {
        parse(&self.text, &self.origin, sets)
    }

    /// Validate `sc` (read from this text with the overrides `sets`): the errors and
    /// the warnings, each pointing at its value in this text.
    pub fn validate(&self, sc: &Scenario, sets: &[String]) -> (Vec<Diagnostic>, Vec<Diagnostic>) {
        let (errors, warnings): (Vec<_>, Vec<_>) = validate(sc)
            .into_iter()
            .partition(|f| f.severity == Severity::Error);
        let locate = |f: &[Finding]| diagnostic::locate_findings(f, &self.text, &self.origin, sets);
        (locate(&errors), locate(&warnings))
    }
}

/// Load a scenario by file path or embedded name.
pub fn load(
    spec: Option<&str>,
    sets: &[String],
) -> Result<(Scenario, std::path::PathBuf), ScenarioError> {
    let src = Source::read(spec)?;
    Ok((src.parse(sets)?, src.base))
}

impl Scenario {
    pub fn speed_m_s(&self) -> f64 {
        self.run.speed_km_h / 3.6
    }
    pub fn steps(&self) -> usize {
        (self.run.run_distance_m / self.speed_m_s() / self.run.time_step_s).round() as usize
    }
    /// Mat zones with the end of an open zone filled in.
    pub fn zones(&self) -> Vec<crate::track::MatZone> {
        let z = &self.track.mat.zones;
        z.iter()
            .map(|s| crate::track::MatZone {
                start_m: s.start_m,
                end_m: s.end_m.unwrap_or(self.track.length_m),
                stiffness_n_per_m3: s.stiffness_n_per_mm3 * 1e9,
                damping_n_s_per_m3: s
                    .damping_n_s_per_m3
                    .unwrap_or(self.track.mat.damping_n_s_per_m3),
            })
            .collect()
    }
    pub fn track_spec(&self) -> crate::track::TrackSpec {
        use crate::track::*;
        let t = &self.track;
        let rail = BeamSection {
            ei: t.rail.youngs_modulus_gpa * 1e9 * t.rail.second_moment_cm4 * 1e-8,
            mass_per_m: t.rail.density_kg_m3 * t.rail.area_cm2 * 1e-4,
        };
        let slab = BeamSection {
            ei: t.slab.youngs_modulus_gpa * 1e9 * t.slab.width_m * t.slab.thickness_m.powi(3)
                / 12.0,
            mass_per_m: t.slab.density_kg_m3 * t.slab.width_m * t.slab.thickness_m,
        };
        let tunnel = BeamSection {
            ei: t.tunnel.youngs_modulus_gpa * 1e9 * t.tunnel.second_moment_m4,
            mass_per_m: t.tunnel.density_kg_m3 * t.tunnel.area_m2,
        };
        TrackSpec {
            length_m: t.length_m,
            element_size_m: t.element_size_m,
            rail,
            slab,
            tunnel,
            slab_width_m: t.slab.width_m,
            fastener: FastenerSpec {
                spacing_m: t.fastener.spacing_m,
                first_m: t.fastener.first_position_m,
                stiffness_n_per_m: t.fastener.stiffness_kn_per_mm * 1e6,
                damping_n_s_per_m: t.fastener.damping_kn_s_per_m * 1e3,
                model: match t.fastener.model {
                    FastenerModelKey::Discrete => FastenerModel::Discrete,
                    FastenerModelKey::Smeared => FastenerModel::Smeared,
                },
            },
            mat_zones: self.zones(),
            foundation: Winkler {
                stiffness_n_per_m2: t.foundation.stiffness_n_per_m2,
                damping_n_s_per_m2: t.foundation.damping_n_s_per_m2,
            },
            rigid_base: false,
            constraints: vec![],
            tunnel_ends: match t.tunnel.ends {
                TunnelEndsKey::SemiInfinite => TunnelEnds::SemiInfinite,
                TunnelEndsKey::Free => TunnelEnds::Free,
            },
            absorbing_ends: (t.foundation.absorbing_length_m > 0.0).then_some(AbsorbingEnds {
                length_m: t.foundation.absorbing_length_m,
                max_damping_n_s_per_m2: t.foundation.absorbing_damping_n_s_per_m2,
            }),
        }
    }
    pub fn vehicle_params(&self) -> crate::vehicle::TenDofParams {
        let v = &self.vehicle;
        crate::vehicle::TenDofParams {
            car_body_mass_kg: v.car_body_mass_kg,
            car_body_pitch_inertia_kg_m2: v.car_body_pitch_inertia_kg_m2,
            bogie_mass_kg: v.bogie_mass_kg,
            bogie_pitch_inertia_kg_m2: v.bogie_pitch_inertia_kg_m2,
            wheelset_mass_kg: v.wheelset_mass_kg,
            primary_stiffness_n_per_m: v.primary_stiffness_n_per_m,
            primary_damping_n_s_per_m: v.primary_damping_n_s_per_m,
            secondary_stiffness_n_per_m: v.secondary_stiffness_n_per_m,
            secondary_damping_n_s_per_m: v.secondary_damping_n_s_per_m,
            wheelbase_m: v.wheelbase_m,
            bogie_centre_distance_m: v.bogie_centre_distance_m,
        }
    }
    pub fn hertz(&self) -> crate::contact::Hertz {
        match self.contact.constant_m_per_n2_3 {
            Some(g) => crate::contact::Hertz { g },
            None => {
                crate::contact::Hertz::from_radius(self.contact.tread, self.contact.wheel_radius_m)
            }
        }
    }
    /// Longitudinal extent of the train's wheels relative to the leading car centre.
    pub fn wheel_extent(&self) -> (f64, f64) {
        let lc = self.vehicle.bogie_centre_distance_m / 2.0;
        let lt = self.vehicle.wheelbase_m / 2.0;
        let rear =
            -lc - lt - (self.consist.vehicles.saturating_sub(1)) as f64 * self.consist.car_length_m;
        (rear, lc + lt)
    }
}
