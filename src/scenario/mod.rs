//! Scenario files: plain data, with the defaults and their sources listed in
//! docs/parameters.md (the paper's Tables 1 and 2 and the values it leaves out),
//! validated before anything is allocated.
//!
//! Units are in the key names. Every key has a default; a scenario file only states
//! what differs. Unknown keys are errors.

pub mod diagnostic;
pub mod embedded;
pub mod fit;
pub mod foundation3d;
pub mod ground;
pub mod rules;
pub mod schema;
pub mod study;
pub mod validate;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use schema::{poisson_ratio, positive};

pub use diagnostic::Diagnostic;
pub use validate::{validate, Finding, Severity};

/// A trackdyn scenario: a train of 10-DOF vehicles on the 2D slab track - tunnel model,
/// its excitation, the run and what is recorded. Every key has a default (paper case 3,
/// Xu et al. 2014); a file states only what differs. Half-track model: one rail and half
/// of the shared parts.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Label written to summary.json.
    pub name: String,
    /// One line on what the scenario is.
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
    pub ground: GroundSection,
    /// Discrete defects: dipped welds and joints added to the rail's irregularity, and
    /// flats on the wheels (`[[defects]]`, docs/irregularity.md).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub defects: Vec<DefectSection>,
}

/// One discrete rail defect, at `position_m` or, with `spacing_m`, at every
/// `spacing_m` from there to the end of the evaluation window.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum DefectSection {
    /// A cosine dip of `depth_mm` over `length_m`, centred on the weld.
    DippedWeld {
        /// Where the defect is, on the track (inside the evaluation window).
        #[schemars(example = 110.0)]
        position_m: f64,
        /// Depth of the dip.
        #[schemars(transform = positive, example = 0.3)]
        depth_mm: f64,
        /// Length of the dip.
        #[schemars(transform = positive, example = 0.8)]
        length_m: f64,
        /// Repeat the defect every `spacing_m` up to the end of the evaluation window;
        /// omitted: one defect.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[schemars(example = 15.0)]
        spacing_m: Option<f64>,
    },
    /// Both rail ends dipped towards the joint over `dip_length_m`, turning the wheel's
    /// path through the total dip angle `dip_angle_mrad` (2 alpha), and the gap between
    /// the rail ends, which the wheel bridges.
    Joint {
        /// Where the joint is, on the track (inside the evaluation window).
        #[schemars(example = 110.0)]
        position_m: f64,
        /// Total dip angle 2 alpha of the wheel's path (Jenkins et al. 1974).
        #[schemars(range(min = 0, max = 1e3 * validate::MAX_DEFECT_SLOPE), example = 10.0, extend("x-why" = "the vertical contact holds for slopes up to 0.1 rad"))]
        dip_angle_mrad: f64,
        /// Length of the dip on each rail end (British Rail's idealised dipped joint is
        /// a V over about a metre in all).
        #[serde(default = "d_joint_dip_length")]
        #[schemars(transform = positive)]
        dip_length_m: f64,
        /// Gap between the rail ends, which the wheel bridges.
        #[serde(default)]
        #[schemars(range(min = 0))]
        gap_mm: f64,
        /// Repeat the joint every `spacing_m` up to the end of the evaluation window;
        /// omitted: one joint.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[schemars(example = 25.0)]
        spacing_m: Option<f64>,
    },
    /// A flat on one wheel (`irregularity::wheel_flat`): `vehicle` and `wheel` count
    /// from 1 at the front; `position_m` is where that wheel is when the flat's middle
    /// is under it, and the flat meets the rail again every turn of the wheel before
    /// and after. A sharp flat's depth follows from its length and the wheel radius
    /// (`depth_mm`, if given, must agree with it); a rounded one needs `depth_mm`.
    WheelFlat {
        /// The vehicle, counted from 1 at the front.
        #[schemars(range(min = 1), example = 1)]
        vehicle: usize,
        /// The wheel of the vehicle, counted from 1 at the front.
        #[schemars(range(min = 1, max = 4), example = 1)]
        wheel: usize,
        /// Where that wheel is when the flat's middle is under it.
        #[schemars(example = 100.0)]
        position_m: f64,
        /// Length of the flat along the tread.
        #[schemars(transform = positive, example = 50.0)]
        length_mm: f64,
        /// Depth of the flat: a rounded flat needs it; a sharp one's follows from its
        /// length (if given, it must agree).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[schemars(transform = positive)]
        depth_mm: Option<f64>,
        /// "sharp" (a fresh chord) or "rounded" (a worn flat, a cosine radius deviation).
        #[schemars(example = crate::irregularity::wheel_flat::FlatShape::Sharp)]
        shape: crate::irregularity::wheel_flat::FlatShape,
    },
}

/// The length of a joint's dip on each rail end (British Rail's idealised dipped joint
/// is a V over about a metre in all).
fn d_joint_dip_length() -> f64 {
    0.5
}

/// A wheel flat's keys as the file gives them (`DefectSection::WheelFlat`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelFlatKeys {
    pub vehicle: usize,
    pub wheel: usize,
    pub position_m: f64,
    pub length_mm: f64,
    pub depth_mm: Option<f64>,
    pub shape: crate::irregularity::wheel_flat::FlatShape,
}

impl DefectSection {
    /// The keys of a wheel flat; None for a rail defect.
    pub fn wheel_flat(&self) -> Option<WheelFlatKeys> {
        match *self {
            DefectSection::WheelFlat {
                vehicle,
                wheel,
                position_m,
                length_mm,
                depth_mm,
                shape,
            } => Some(WheelFlatKeys {
                vehicle,
                wheel,
                position_m,
                length_mm,
                depth_mm,
                shape,
            }),
            _ => None,
        }
    }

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
            .filter_map(|(i, d)| {
                let f = d.wheel_flat()?;
                Some((
                    i,
                    WheelFlat::new(
                        f.vehicle.saturating_sub(1) * per_vehicle + f.wheel.saturating_sub(1),
                        f.shape,
                        f.length_mm * 1e-3,
                        f.depth_mm.map(|d| d * 1e-3),
                        self.contact.wheel_radius_m,
                        f.position_m,
                    ),
                ))
            })
            .collect()
    }
}

impl Scenario {
    /// The scenario file's JSON Schema (`trackdyn schema scenario`).
    pub fn schema() -> &'static serde_json::Value {
        static S: std::sync::OnceLock<serde_json::Value> = std::sync::OnceLock::new();
        schema::once::<Scenario>(&S, "https://trackdyn.dev/schema/scenario.json")
    }

    /// Every value outside the range its key declares, or not finite.
    pub fn check_ranges(&self) -> Vec<Finding> {
        schema::check_ranges(Self::schema(), self)
    }

    /// The default scenario with every key written out and described: `trackdyn init`
    /// writes it, and scenarios/paper-case3.toml is it.
    pub fn template() -> String {
        let sc = Scenario {
            name: embedded::DEFAULT.into(),
            description: "Case 3: 0.04 N/mm^3 mat, 300 km/h, German low + Sato irregularity".into(),
            ..Default::default()
        };
        let header =
            "trackdyn scenario: paper case 3 (Xu et al. 2014, Table 3): vibration-reduction \
            slab track with a 0.04 N/mm^3 rubber mat, 300 km/h, one vehicle, random irregularity. \
            Every value below is the default; a scenario file only needs the keys it changes. \
            Generated from the declarations of src/scenario/mod.rs (`trackdyn schema scenario \
            --format template`); sources of every value: docs/parameters.md.";
        schema::template(Self::schema(), &sc, header)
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
            ground: Default::default(),
            defects: Vec::new(),
        }
    }
}

/// The 10-DOF car, half-vehicle values (one rail; paper Table 1 halved).
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleSection {
    /// Car body mass (paper Table 1: 42 400 kg, halved).
    #[schemars(transform = positive)]
    pub car_body_mass_kg: f64,
    /// Car body pitch inertia (Table 1: 1 370 000 kg m^2, halved).
    #[schemars(transform = positive)]
    pub car_body_pitch_inertia_kg_m2: f64,
    /// Mass of one bogie frame (Table 1: 3 400 kg, halved).
    #[schemars(transform = positive)]
    pub bogie_mass_kg: f64,
    /// Pitch inertia of one bogie frame (Table 1: 3 600 kg m^2, halved).
    #[schemars(transform = positive)]
    pub bogie_pitch_inertia_kg_m2: f64,
    /// Mass of one wheelset, half (Table 1: 2 200 kg, halved).
    #[schemars(transform = positive)]
    pub wheelset_mass_kg: f64,
    /// Primary spring, per axle box (Table 1).
    #[schemars(transform = positive)]
    pub primary_stiffness_n_per_m: f64,
    /// Primary damper, per axle box (Table 1).
    #[schemars(range(min = 0))]
    pub primary_damping_n_s_per_m: f64,
    /// Secondary (air) spring, per bogie (Table 1).
    #[schemars(transform = positive)]
    pub secondary_stiffness_n_per_m: f64,
    /// Secondary damper, per bogie (Table 1).
    #[schemars(range(min = 0))]
    pub secondary_damping_n_s_per_m: f64,
    /// Axle distance within a bogie (Table 1).
    #[schemars(transform = positive)]
    pub wheelbase_m: f64,
    /// Distance between the two bogie centres (Table 1); more than the wheelbase.
    #[schemars(transform = positive)]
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

/// The train: how many cars, how far apart.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ConsistSection {
    /// Number of cars. Pinned: the paper does not state it; one car, because an 8-car
    /// train alone settles the tunnel by more than case 7's published maximum rail
    /// displacement (docs/validation.md, section 3).
    #[schemars(range(min = 1, max = 16))]
    pub vehicles: usize,
    /// Spacing of consecutive cars (pinned, CRH-type); at least one car's wheel spread.
    #[schemars(transform = positive)]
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

/// The 2D finite-element slab track - tunnel model: rail, slab and tunnel beams on
/// shared nodes, discrete fasteners, the mat and the tunnel's Winkler foundation.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct TrackSection {
    /// Model length; model choice, with `run.*` and `evaluation.*` keeping the wheels
    /// at least 30 m from the ends.
    #[schemars(transform = positive)]
    pub length_m: f64,
    /// Beam element size; it divides the track into whole elements and the fastener
    /// spacing into a whole number (at least 2) of them (4 a bay: docs/convergence.md).
    #[schemars(transform = positive)]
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

/// The beam theory of a track beam.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum BeamKind {
    /// Bending only (the paper's).
    EulerBernoulli,
    /// With shear deformation and rotary inertia (rail only).
    Timoshenko,
}

/// The rail (CHN60, paper Table 2): an Euler-Bernoulli beam as in the paper, or a
/// Timoshenko beam.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RailSection {
    /// "euler-bernoulli" (the paper's) or "timoshenko" (shear deformation and rotary
    /// inertia, which set the rail's response above about 500 Hz: docs/model.md). Use
    /// it where the rail or wheelset acceleration or the wheel-rail force is the
    /// question, with element_size_m = 0.0390625 (docs/convergence.md).
    pub beam: BeamKind,
    /// Cross-section area (Table 2, CHN60).
    #[schemars(transform = positive)]
    pub area_cm2: f64,
    /// Second moment of area (Table 2, CHN60).
    #[schemars(transform = positive)]
    pub second_moment_cm4: f64,
    /// Young's modulus (Table 2).
    #[schemars(transform = positive)]
    pub youngs_modulus_gpa: f64,
    /// Density (Table 2).
    #[schemars(transform = positive)]
    pub density_kg_m3: f64,
    /// Shear coefficient of the section in vertical bending (Timoshenko rail only):
    /// 0.4 for a 60 kg/m rail (Thompson, Railway Noise and Vibration, 2009).
    #[schemars(transform = positive)]
    pub shear_coefficient: f64,
    /// Poisson's ratio of the rail steel, for G = E / (2 (1 + nu)) (Timoshenko rail
    /// only): 0.3 for steel.
    #[schemars(transform = poisson_ratio)]
    pub poisson_ratio: f64,
}

impl Default for RailSection {
    fn default() -> Self {
        RailSection {
            beam: BeamKind::EulerBernoulli,
            area_cm2: 77.45,
            second_moment_cm4: 3217.0,
            youngs_modulus_gpa: 210.0,
            density_kg_m3: 7800.0,
            shear_coefficient: 0.4,
            poisson_ratio: 0.3,
        }
    }
}

impl RailSection {
    /// The rail's section in SI: with its shear stiffness kappa G A and rotary inertia
    /// rho I when it is a Timoshenko beam.
    pub fn section(&self) -> crate::track::BeamSection {
        let e = self.youngs_modulus_gpa * 1e9;
        let (area, second_moment) = (self.area_cm2 * 1e-4, self.second_moment_cm4 * 1e-8);
        // EI and rho A multiplied in the order they always were, so that an
        // Euler-Bernoulli rail gives the numbers it gave before the Timoshenko rail.
        let mut s = crate::track::BeamSection::euler_bernoulli(
            e * self.second_moment_cm4 * 1e-8,
            self.density_kg_m3 * self.area_cm2 * 1e-4,
        );
        if self.beam == BeamKind::Timoshenko {
            let g = e / (2.0 * (1.0 + self.poisson_ratio));
            s.shear = Some(crate::track::Shear {
                kappa_ga: self.shear_coefficient * g * area,
                rotary_inertia_per_m: self.density_kg_m3 * second_moment,
            });
        }
        s
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum FastenerModelKey {
    /// A spring and dashpot at each fastener (the paper's).
    Discrete,
    /// Spread along the rail.
    Smeared,
}

/// The discrete rail fasteners (paper Table 2).
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct FastenerSection {
    /// Fastener spacing (Table 2); a whole number (at least 2) of rail elements.
    #[schemars(transform = positive)]
    pub spacing_m: f64,
    /// Position of the first fastener, on a mesh node and less than the spacing.
    #[schemars(range(min = 0))]
    pub first_position_m: f64,
    /// Vertical stiffness of one fastener (Table 2).
    #[schemars(transform = positive)]
    pub stiffness_kn_per_mm: f64,
    /// Damping of one fastener (Table 2).
    #[schemars(range(min = 0))]
    pub damping_kn_s_per_m: f64,
    /// "discrete" (a spring at each fastener) or "smeared" (spread along the rail).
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

/// The track slab, half of the 2.4 m slab (paper Table 2).
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SlabSection {
    /// "euler-bernoulli" only ("timoshenko" is refused): below 200 Hz the slab's
    /// bending waves are more than 13 slab thicknesses long, where shear and rotary
    /// inertia lower its frequencies by less than 4 %.
    pub beam: BeamKind,
    /// Modelled slab width, half of Table 2's 2.4 m (moments per metre divide by it).
    #[schemars(transform = positive)]
    pub width_m: f64,
    /// Slab thickness (Table 2).
    #[schemars(transform = positive)]
    pub thickness_m: f64,
    /// Young's modulus (Table 2).
    #[schemars(transform = positive)]
    pub youngs_modulus_gpa: f64,
    /// Density (Table 2).
    #[schemars(transform = positive)]
    pub density_kg_m3: f64,
}

impl Default for SlabSection {
    fn default() -> Self {
        SlabSection {
            beam: BeamKind::EulerBernoulli,
            width_m: 1.2,
            thickness_m: 0.19,
            youngs_modulus_gpa: 36.0,
            density_kg_m3: 2500.0,
        }
    }
}

/// The rubber mat (or CA mortar) between slab and tunnel, by zone.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct MatSection {
    /// Damping per unit area for zones that set none. Pinned: the order of published
    /// CA-mortar damping, about 10 % of critical on a 0.04 N/mm^3 mat.
    #[schemars(range(min = 0))]
    pub damping_n_s_per_m3: f64,
    /// The zones, in order along the track: they cover it without gaps or overlaps,
    /// boundaries on mesh nodes.
    #[schemars(length(min = 1), extend("x-why" = "the zones cover the track from 0 to its end"))]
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

/// One mat zone.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MatZoneSection {
    /// Zone start.
    pub start_m: f64,
    /// Zone end; omitted: to the end of the track.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(example = 200.0)]
    pub end_m: Option<f64>,
    /// Stiffness per unit area (paper Tables 3 and 4; 0.04 in case 3).
    #[schemars(transform = positive)]
    pub stiffness_n_per_mm3: f64,
    /// The zone's own damping per unit area; omitted: `track.mat.damping_n_s_per_m3`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(range(min = 0), example = 3.5e4)]
    pub damping_n_s_per_m3: Option<f64>,
}

/// The tunnel structure, half section (paper Table 2 halved).
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct TunnelSection {
    /// "semi-infinite" (the static end stiffness of an endless tunnel on its
    /// foundation; model choice, docs/model.md) or "free".
    pub ends: TunnelEndsKey,
    /// Cross-section area (Table 2: 13 m^2, halved).
    #[schemars(transform = positive)]
    pub area_m2: f64,
    /// Second moment of area (Table 2: 250 m^4, halved).
    #[schemars(transform = positive)]
    pub second_moment_m4: f64,
    /// Young's modulus (pinned: C50 concrete).
    #[schemars(transform = positive)]
    pub youngs_modulus_gpa: f64,
    /// Density (Table 2).
    #[schemars(transform = positive)]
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

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum TunnelEndsKey {
    /// The static end stiffness of an endless tunnel on its foundation.
    SemiInfinite,
    /// Free ends.
    Free,
}

/// The Winkler foundation of the tunnel, per unit length.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct FoundationSection {
    /// Stiffness per unit length (Table 2: 12 MPa, halved); `trackdyn
    /// calibrate-foundation` derives it from the lining and the soil.
    #[schemars(transform = positive)]
    pub stiffness_n_per_m2: f64,
    /// Damping per unit length (pinned; the 60 MPa soil's radiation damping estimate is
    /// 2.18e6, docs/foundation-3d.md).
    #[schemars(range(min = 0))]
    pub damping_n_s_per_m2: f64,
    /// Absorbing buffer at each end, where the foundation damping is graded up (0:
    /// none); less than half the track, outside where the wheels run (numerical,
    /// docs/convergence.md).
    #[schemars(range(min = 0))]
    pub absorbing_length_m: f64,
    /// Foundation damping reached at the track ends inside the buffers (numerical:
    /// chosen against 800 m and 1600 m models, docs/convergence.md).
    #[schemars(range(min = 0))]
    pub absorbing_damping_n_s_per_m2: f64,
    /// A 2.5D ground model file (relative to this scenario; model.geometry "tunnel")
    /// whose spring and dashpot fitted to the tunnel's impedance over its
    /// impedance.fit_lowest_hz-fit_highest_hz (the fit of `trackdyn ground impedance`)
    /// stand in for stiffness_n_per_m2 and damping_n_s_per_m2, which are then left at
    /// their defaults; solved once and cached by its inputs (ground.cache_dir).
    /// Omitted: those two keys.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(example = "ground/paper-tunnel.toml")]
    pub ground_config: Option<String>,
    /// The spring and dashpot of `ground_config` once solved or read from the cache
    /// (`propagation::foundation::resolve`); never read from a file.
    #[serde(skip)]
    #[schemars(skip)]
    pub resolved: Option<ResolvedFoundation>,
}

/// The tunnel foundation taken from the ground model (`track.foundation.ground_config`).
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedFoundation {
    pub stiffness_n_per_m2: f64,
    pub damping_n_s_per_m2: f64,
    /// Where it came from (the fit, its cache file, whether solved or read back), as
    /// summary.json reports it (`propagation::foundation::FoundationReport`).
    pub report: serde_json::Value,
}

impl Default for FoundationSection {
    fn default() -> Self {
        FoundationSection {
            stiffness_n_per_m2: 6.0e6,
            damping_n_s_per_m2: 6.0e4,
            absorbing_length_m: 30.0,
            absorbing_damping_n_s_per_m2: 3.0e7,
            ground_config: None,
            resolved: None,
        }
    }
}

impl FoundationSection {
    /// The spring and dashpot the 2D model's tunnel stands on: the ground model's when
    /// resolved, the two keys' otherwise.
    pub fn winkler(&self) -> (f64, f64) {
        match &self.resolved {
            Some(r) => (r.stiffness_n_per_m2, r.damping_n_s_per_m2),
            None => (self.stiffness_n_per_m2, self.damping_n_s_per_m2),
        }
    }
}

/// Hertz wheel-rail contact, P = (delta / G)^1.5.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ContactSection {
    /// The Hertz constant G, given directly; omitted: from the wheel radius and tread.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(transform = positive, example = 5.18e-8)]
    pub constant_m_per_n2_3: Option<f64>,
    /// Wheel radius (pinned).
    #[schemars(transform = positive)]
    pub wheel_radius_m: f64,
    /// "conical" (Zhai's G = 4.57e-8 R^-0.149 = 5.18e-8 m/N^(2/3), pinned) or "worn"
    /// (G = 3.86e-8 R^-0.115).
    pub tread: crate::contact::Tread,
    /// The contact filter on the irregularity each wheel meets
    /// (`irregularity::contact_filter`): "none" (the paper's), "averaging" (H =
    /// sin(ka)/ka) or "remington" (H = 2 J1(ka)/ka).
    pub filter: ContactFilterKind,
    /// The contact patch's length along the rail (a wheel's is 10-15 mm); omitted: the
    /// Hertz ellipse's at the static wheel load (`contact::contact_patch`).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(transform = positive, range(max = 1000), example = 12.4)]
    pub patch_length_mm: Option<f64>,
    /// The wheel tread's transverse (profile) radius; omitted: flat across, as a
    /// conical tread.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(transform = positive, example = 0.5)]
    pub wheel_transverse_radius_m: Option<f64>,
    /// The rail head's crown radius (0.3 m: CHN60 and UIC 60).
    #[schemars(transform = positive)]
    pub rail_transverse_radius_m: f64,
}

/// The contact filter's model (`irregularity::contact_filter`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, JsonSchema)]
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
#[derive(Clone, Debug, Serialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum SpectrumSection {
    /// German vertical profile, low interference (paper section 2.4, Eq. 2: Av =
    /// 4.032e-7 m rad, Omega_c = 0.8246, Omega_r = 0.0206 rad/m). The band, 1-80 m, is
    /// not stated by the paper: the range the German spectra are usually applied over
    /// (1-30 m hardly changes the results: docs/validation.md, section 3).
    GermanLow {
        /// Shortest wavelength of this band.
        #[schemars(default = "d_german_min", transform = positive)]
        min_wavelength_m: f64,
        /// Longest wavelength of this band.
        #[schemars(default = "d_german_max")]
        max_wavelength_m: f64,
    },
    /// German vertical profile, high interference (Av = 1.080e-6 m rad).
    GermanHigh {
        /// Shortest wavelength of this band.
        #[schemars(default = "d_german_min", transform = positive)]
        min_wavelength_m: f64,
        /// Longest wavelength of this band.
        #[schemars(default = "d_german_max")]
        max_wavelength_m: f64,
    },
    /// Sato short-wave spectrum S = A / Omega^3 (paper Eq. 3 and its reference [16]).
    Sato {
        /// Roughness constant A, m rad (published range 4.15e-8 to 5.0e-7).
        #[schemars(default = "d_sato_a", transform = positive)]
        a: f64,
        /// Shortest wavelength of this band.
        #[schemars(default = "d_sato_min", transform = positive)]
        min_wavelength_m: f64,
        /// Longest wavelength of this band.
        #[schemars(default = "d_sato_max")]
        max_wavelength_m: f64,
    },
    /// A table file: header names the columns, `wavenumber_rad_per_m` or `wavelength_m`,
    /// and `psd_m2_per_rad_per_m`; interpolated log-log.
    Table {
        /// The table's file (CSV), relative to the scenario file.
        #[schemars(length(min = 1))]
        file: String,
        /// Shortest wavelength of this band.
        #[schemars(transform = positive)]
        min_wavelength_m: f64,
        /// Longest wavelength of this band.
        max_wavelength_m: f64,
    },
    /// Roughness levels in one-third-octave wavelength bands, dB re 1 um (as EN 15610
    /// measurements are written): `wavelengths_m` the band centres, sorted, no gaps.
    /// The band defaults to the table's outer band edges.
    #[schemars(transform = schema::band_from_table)]
    OctaveTable {
        /// The band centres, sorted, one-third octaves apart.
        wavelengths_m: Vec<f64>,
        /// The roughness level of each band, dB re 1 um.
        levels_db: Vec<f64>,
        /// Shortest wavelength of this band; omitted: the table's lowest band edge.
        #[schemars(transform = positive)]
        min_wavelength_m: f64,
        /// Longest wavelength of this band; omitted: the table's highest band edge.
        max_wavelength_m: f64,
    },
    /// The EN ISO 3095:2013 rail-roughness limit (`irregularity::spectra::iso3095`).
    Iso3095 {
        /// Shortest wavelength of this band (default: the Sato band's, which the
        /// paper's model resolves at its default spacing and time step).
        #[schemars(default = "d_iso_min", transform = positive)]
        min_wavelength_m: f64,
        /// Longest wavelength of this band.
        #[schemars(default = "d_iso_max")]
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

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum SynthesisMethod {
    /// A trigonometric series (docs/irregularity.md).
    Series,
    /// An inverse FFT of random amplitudes.
    Ifft,
}

/// Which grid a random sample is drawn on (`irregularity::synthesis::Frame`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum SampleFrame {
    /// The model's length and spacing set the grid (the paper scenarios').
    #[default]
    Model,
    /// A fixed grid of period 4000 m: the same profile at the same x on models of any
    /// length and spacing.
    Track,
}

/// The vertical rail irregularity (positive = dip of the rail).
#[derive(Clone, Debug, Serialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
#[schemars(extend("default" = {"kind": "random"}))]
pub enum IrregularitySection {
    /// Smooth track.
    None,
    /// z0 = amplitude cos(2 pi x / wavelength).
    Harmonic {
        /// Amplitude of the cosine.
        amplitude_mm: f64,
        /// Wavelength of the cosine.
        #[schemars(transform = positive)]
        wavelength_m: f64,
    },
    /// A measured profile.
    Profile {
        /// A CSV file with columns x_m,z_m (uniform spacing; z positive = dip),
        /// relative to the scenario file.
        #[schemars(length(min = 1), extend("x-why" = "name a CSV file with columns x_m,z_m"))]
        file: String,
    },
    /// A random sample of the sum of the listed spectra (the paper's).
    Random {
        /// The spectra, summed (default: German low interference, 1-80 m, and Sato, A =
        /// 3.15e-7 m rad, 0.01-1 m: paper section 2.4).
        #[schemars(default = "d_spectra", length(min = 1), extend("x-why" = "or use kind = \"none\""))]
        spectra: Vec<SpectrumSection>,
        /// Random seed (ChaCha8: the same profile on every machine); arbitrary, every
        /// run records it.
        #[schemars(default = "d_seed")]
        seed: u64,
        /// "series" (trigonometric series) or "ifft".
        #[schemars(default = "d_method")]
        method: SynthesisMethod,
        /// Profile sampling: at most the shortest wavelength / 8, at least the length /
        /// 2 097 151 (the sample's transform is at most 2^22 points).
        #[schemars(default = "d_dx", transform = positive)]
        sample_spacing_m: f64,
        /// Cosine taper at each end of the profile; at most half the track.
        #[schemars(default = "d_taper", range(min = 0))]
        taper_m: f64,
        /// "model" (the grid from this model's length; the paper's) or "track" (the
        /// same profile at the same x on any model up to 4000 m).
        #[schemars(default = "d_frame")]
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
fn d_frame() -> SampleFrame {
    SampleFrame::Model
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

/// The run: speed, time step, where the train starts and how far it goes.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RunSection {
    /// Train speed (paper section 5); below the track's estimated critical speed.
    #[schemars(transform = positive)]
    pub speed_km_h: f64,
    /// Newmark time step: the coarsest at which halving it moves every Table-5 maximum
    /// by less than 2 % (docs/convergence.md); at most 5e7 steps a run.
    #[schemars(transform = positive)]
    pub time_step_s: f64,
    /// Position of the leading car-body centre at t = 0 (model choice).
    pub start_position_m: f64,
    /// Distance the train travels (model choice); the wheels stay on the track.
    #[schemars(transform = positive)]
    pub run_distance_m: f64,
    /// Contact-force convergence, max |dP| / static wheel load, every step (reached in
    /// 2-3 Newton iterations at no measurable cost).
    #[schemars(transform = positive, range(max = 1e-8))]
    pub contact_tolerance: f64,
    /// Contact iterations a step may take; a step that needs more is an error.
    #[schemars(range(min = 1, max = 1000))]
    pub contact_max_iterations: usize,
    /// Static-state convergence, same measure.
    #[schemars(transform = positive, range(max = 1e-6))]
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

/// Where and when the maxima are taken: track nodes outside the window are excluded.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct EvaluationSection {
    /// Start of the evaluation window, on the track (model choice: at least 60 m from
    /// either end).
    pub window_start_m: f64,
    /// End of the evaluation window, after its start and on the track.
    pub window_end_m: f64,
    /// Steps before this time enter no maximum: the start-up transient of the sudden
    /// start from the static state (docs/convergence.md); less than the run's duration.
    #[schemars(range(min = 0))]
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

/// What is written besides summary.json.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSection {
    /// Time histories at these positions on the track (timeseries.csv); at most 64.
    #[schemars(length(max = 64))]
    pub observation_points_m: Vec<f64>,
    /// Write timeseries.csv.
    pub timeseries: bool,
    /// Write every n-th step (every 4e-5 s at the default step: 25 kHz, above twice the
    /// 8.3 kHz of the 0.01 m waves); it sets the assessment's sampling rate too.
    #[schemars(range(min = 1))]
    pub timeseries_every_steps: usize,
    /// Write envelope.csv: the maxima along the track.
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
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct AssessmentSection {
    /// One-third-octave band levels (spectra.csv) and weighted levels VAL, VLz
    /// (summary.json); about 5 % of a run's time (docs/performance.md).
    pub bands: bool,
    /// Centre of the lowest band (IEC 61260-1 base-10 series; nominal or exact): 1 Hz,
    /// the lowest of ISO 2631-1 and GB 10070/10071 assessment.
    #[schemars(range(min = crate::assess::LOWEST_SUPPORTED_HZ), extend("x-why" = "a band's filter rings out for 24 / (pi x bandwidth) s after the record, 330 s at 0.1 Hz"))]
    pub lowest_band_hz: f64,
    /// Centre of the highest band; omitted: the highest whose upper edge lies below a
    /// third of the sampling rate (6300 Hz at 25 kHz), where the bilinear transform's
    /// warping of its skirt stays small.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(example = 6300.0)]
    pub highest_band_hz: Option<f64>,
    /// Window of the running RMS (ISO 2631-1:1997's 1 s integration time, GB 10071's
    /// 1 s); omitted: 1 s, or the whole record if it is shorter.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(transform = positive, example = 1.0)]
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

/// Vibration at receivers in the ground beside and above the tunnel (docs/ground.md):
/// the forces the mat puts into the tunnel over the evaluation window, carried to each
/// receiver by the 2.5D ground model's transfer functions (computed once per ground
/// model and receiver set, and cached). Off without `config`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct GroundSection {
    /// The 2.5D ground model, a file of `trackdyn ground transfer` (relative to this
    /// scenario; model.geometry "tunnel", or "half-space" for a track at grade); its
    /// soil, tunnel, frequencies, mesh, PML and wavenumber keys are used, its source and
    /// receivers are not. Omitted: no prediction.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(example = "ground/paper-tunnel.toml")]
    pub config: Option<String>,
    /// Criteria every receiver is judged against (limits and sources: docs/ground.md):
    /// GB 10070-88 VLz by zone, day or night, and the FTA manual's VdB by land-use
    /// category and how often events occur.
    pub criteria: Vec<Criterion>,
    /// Where the transfer functions are kept, by their inputs; omitted:
    /// $TRACKDYN_CACHE_DIR, else $XDG_CACHE_HOME/trackdyn, else ~/.cache/trackdyn.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(example = "ground-cache")]
    pub cache_dir: Option<String>,
    /// The receivers, each a `[[ground.receivers]]` table with name, across_m, along_m,
    /// depth_m and building_correction_csv.
    pub receivers: Vec<GroundReceiver>,
}

/// A receiver: a point on the ground surface, below it, or at a building's foundation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GroundReceiver {
    /// Its name in the results.
    pub name: String,
    /// Across the track from its centreline (either side: the model is symmetric).
    pub across_m: f64,
    /// Where along the track (the track's coordinate, as `output.observation_points_m`);
    /// inside the evaluation window.
    pub along_m: f64,
    /// Below the ground surface (0: on it).
    #[serde(default)]
    pub depth_m: f64,
    /// A building's correction per one-third-octave band, a CSV (relative to this
    /// scenario) with header `band_hz,coupling_loss_db,floor_amplification_db` and a row
    /// for every band of the ground model: the level in the building is the level here
    /// less the coupling loss plus the floor amplification. Omitted: the ground's level.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub building_correction_csv: Option<String>,
}

/// A criterion a receiver's level is judged against (docs/ground.md gives each limit
/// and its source).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Criterion {
    Gb10070SpecialResidentialDay,
    Gb10070SpecialResidentialNight,
    Gb10070ResidentialDay,
    Gb10070ResidentialNight,
    Gb10070MixedDay,
    Gb10070MixedNight,
    Gb10070IndustrialDay,
    Gb10070IndustrialNight,
    Gb10070TrafficDay,
    Gb10070TrafficNight,
    Gb10070RailwayDay,
    Gb10070RailwayNight,
    #[serde(rename = "fta-category-1")]
    FtaCategory1,
    #[serde(rename = "fta-category-2-frequent")]
    FtaCategory2Frequent,
    #[serde(rename = "fta-category-2-occasional")]
    FtaCategory2Occasional,
    #[serde(rename = "fta-category-2-infrequent")]
    FtaCategory2Infrequent,
    #[serde(rename = "fta-category-3-frequent")]
    FtaCategory3Frequent,
    #[serde(rename = "fta-category-3-occasional")]
    FtaCategory3Occasional,
    #[serde(rename = "fta-category-3-infrequent")]
    FtaCategory3Infrequent,
}

/// What a criterion limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CriterionMeasure {
    /// VLz, ISO 2631:1985 vertical weighting, maximum 1 s running RMS, dB re 1e-6 m/s².
    Vlz,
    /// The velocity level, maximum 1 s running RMS, VdB re 1 µin/s.
    Vdb,
}

impl Criterion {
    /// Every criterion, in the order of docs/ground.md's table.
    pub const ALL: [Criterion; 19] = [
        Criterion::Gb10070SpecialResidentialDay,
        Criterion::Gb10070SpecialResidentialNight,
        Criterion::Gb10070ResidentialDay,
        Criterion::Gb10070ResidentialNight,
        Criterion::Gb10070MixedDay,
        Criterion::Gb10070MixedNight,
        Criterion::Gb10070IndustrialDay,
        Criterion::Gb10070IndustrialNight,
        Criterion::Gb10070TrafficDay,
        Criterion::Gb10070TrafficNight,
        Criterion::Gb10070RailwayDay,
        Criterion::Gb10070RailwayNight,
        Criterion::FtaCategory1,
        Criterion::FtaCategory2Frequent,
        Criterion::FtaCategory2Occasional,
        Criterion::FtaCategory2Infrequent,
        Criterion::FtaCategory3Frequent,
        Criterion::FtaCategory3Occasional,
        Criterion::FtaCategory3Infrequent,
    ];

    /// The measure and its limit: GB 10070-88 Table 1 (VLz, dB); FTA Transit Noise and
    /// Vibration Impact Assessment Manual (2018), Table 6-3 (VdB).
    pub fn limit(self) -> (CriterionMeasure, f64) {
        use Criterion::*;
        use CriterionMeasure::{Vdb, Vlz};
        match self {
            Gb10070SpecialResidentialDay | Gb10070SpecialResidentialNight => (Vlz, 65.0),
            Gb10070ResidentialDay => (Vlz, 70.0),
            Gb10070ResidentialNight => (Vlz, 67.0),
            Gb10070MixedDay | Gb10070IndustrialDay | Gb10070TrafficDay => (Vlz, 75.0),
            Gb10070MixedNight | Gb10070IndustrialNight | Gb10070TrafficNight => (Vlz, 72.0),
            Gb10070RailwayDay | Gb10070RailwayNight => (Vlz, 80.0),
            FtaCategory1 => (Vdb, 65.0),
            FtaCategory2Frequent => (Vdb, 72.0),
            FtaCategory2Occasional => (Vdb, 75.0),
            FtaCategory2Infrequent => (Vdb, 80.0),
            FtaCategory3Frequent => (Vdb, 75.0),
            FtaCategory3Occasional => (Vdb, 78.0),
            FtaCategory3Infrequent => (Vdb, 83.0),
        }
    }

    /// Its name in the scenario.
    pub fn name(self) -> String {
        serde_json::to_value(self)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default()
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
        let rail = t.rail.section();
        let slab = BeamSection::euler_bernoulli(
            t.slab.youngs_modulus_gpa * 1e9 * t.slab.width_m * t.slab.thickness_m.powi(3) / 12.0,
            t.slab.density_kg_m3 * t.slab.width_m * t.slab.thickness_m,
        );
        let tunnel = BeamSection::euler_bernoulli(
            t.tunnel.youngs_modulus_gpa * 1e9 * t.tunnel.second_moment_m4,
            t.tunnel.density_kg_m3 * t.tunnel.area_m2,
        );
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
                stiffness_n_per_m2: t.foundation.winkler().0,
                damping_n_s_per_m2: t.foundation.winkler().1,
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
