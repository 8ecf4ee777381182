//! The ground model's file (`trackdyn ground transfer [CONFIG]`): the soil's layers
//! over a half-space, the tunnel in it, the source, the receivers, the frequencies and
//! the numerical controls of the 2.5D model. Every key has a default (the paper's
//! tunnel in the paper's soil); `trackdyn ground transfer --init FILE` writes
//! [`TEMPLATE`], which comments each one.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::diagnostic::{locate_findings, read_document_with_defaults, Diagnostic};
use super::schema::positive;
use super::validate::{Finding, Severity};
use crate::ground::model::material::Solid;
use crate::ground::model::section::{Ground, Layer, Tunnel};

/// The default file, with a comment on every key.
pub const TEMPLATE: &str = include_str!("../../scenarios/ground/paper-tunnel.toml");

/// The least PML thickness, in shear wavelengths of the lowest frequency: below it the
/// layer cannot absorb the longest waves without reflecting (docs/ground.md).
pub const MIN_PML_WAVELENGTHS: f64 = 0.25;

/// The most elements a frequency's mesh may have (the paper's tunnel at 80 Hz has
/// 37 000 and needs 6.6 GiB; a million would need some 150 GiB).
pub const MAX_ELEMENTS: f64 = 1e6;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// The 2.5D tunnel-ground model of `trackdyn ground transfer`: the tunnel and the
/// ground uniform along the track, solved as one cross-section problem per frequency and
/// wavenumber, with perfectly matched layers for the unbounded ground
/// (docs/ground.md). Half model on the track's centreline plane: the loads are
/// symmetric about it. Coordinates of the results: x along the track from the source,
/// y across from the centreline, z up from the ground surface.
pub struct GroundFile {
    pub model: ModelKeys,
    pub soil: SoilKeys,
    pub tunnel: TunnelKeys,
    pub source: SourceKeys,
    pub receivers: Vec<ReceiverKeys>,
    pub frequencies: FrequencyKeys,
    pub mesh: MeshKeys,
    pub pml: PmlKeys,
    pub wavenumbers: WavenumberKeys,
    pub output: OutputKeys,
    pub impedance: ImpedanceKeys,
}

impl Default for GroundFile {
    fn default() -> Self {
        let r = |name: &str, across: f64| ReceiverKeys {
            name: name.into(),
            across_m: across,
            depth_m: 0.0,
            along_m: 0.0,
        };
        GroundFile {
            model: ModelKeys::default(),
            soil: SoilKeys::default(),
            tunnel: TunnelKeys::default(),
            source: SourceKeys::default(),
            receivers: vec![
                r("surface-0m", 0.0),
                r("surface-10m", 10.0),
                r("surface-20m", 20.0),
                r("surface-30m", 30.0),
                r("surface-40m", 40.0),
            ],
            frequencies: FrequencyKeys::default(),
            mesh: MeshKeys::default(),
            pml: PmlKeys::default(),
            wavenumbers: WavenumberKeys::default(),
            output: OutputKeys::default(),
            impedance: ImpedanceKeys::default(),
        }
    }
}

/// What is in the ground.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum GeometryKey {
    /// The tunnel of `[tunnel]` in the layered ground with its surface.
    Tunnel,
    /// The ground with its surface and no tunnel (the half-space benchmark when there
    /// are no layers).
    HalfSpace,
    /// The half-space's material everywhere, no surface, no tunnel (the full-space
    /// benchmark); the source at the origin.
    FullSpace,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// What the model holds.
pub struct ModelKeys {
    pub geometry: GeometryKey,
}
impl Default for ModelKeys {
    fn default() -> Self {
        ModelKeys {
            geometry: GeometryKey::Tunnel,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
/// A linear-elastic solid with hysteretic damping (complex moduli E(1 + i loss_factor)).
pub struct SolidKeys {
    #[schemars(transform = positive)]
    pub youngs_modulus_mpa: f64,
    #[schemars(transform = super::schema::poisson_ratio)]
    pub poisson_ratio: f64,
    #[schemars(transform = positive)]
    pub density_kg_m3: f64,
    /// Loss factor, twice the damping ratio.
    #[schemars(range(min = 0, max = 1))]
    pub loss_factor: f64,
}

impl SolidKeys {
    pub fn solid(&self) -> Solid {
        Solid {
            youngs_modulus_pa: self.youngs_modulus_mpa * 1e6,
            poisson_ratio: self.poisson_ratio,
            density_kg_m3: self.density_kg_m3,
            loss_factor: self.loss_factor,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
/// A horizontal soil layer, from the one above it (the first from the surface).
pub struct LayerKeys {
    #[schemars(transform = positive)]
    pub thickness_m: f64,
    #[schemars(transform = positive)]
    pub youngs_modulus_mpa: f64,
    #[schemars(transform = super::schema::poisson_ratio)]
    pub poisson_ratio: f64,
    #[schemars(transform = positive)]
    pub density_kg_m3: f64,
    /// Loss factor, twice the damping ratio.
    #[schemars(range(min = 0, max = 1))]
    pub loss_factor: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// The ground: horizontal layers from the surface down (none by default) over a
/// homogeneous half-space.
pub struct SoilKeys {
    /// Layers from the surface down, each a `[[soil.layers]]` table with thickness_m,
    /// youngs_modulus_mpa, poisson_ratio, density_kg_m3 and loss_factor; none: the
    /// half-space reaches the surface.
    pub layers: Vec<LayerKeys>,
    /// The paper's soil: E = 60 MPa (Table 2), density 1900 kg/m^3 and Poisson 0.35
    /// (assumed, as in the 3D foundation model), loss factor 0.05 (assumed: a damping
    /// ratio of 2.5 %, typical of sand and soft soil at small strain; docs/ground.md).
    pub halfspace: SolidKeys,
}
impl Default for SoilKeys {
    fn default() -> Self {
        SoilKeys {
            layers: vec![],
            halfspace: SolidKeys {
                youngs_modulus_mpa: 60.0,
                poisson_ratio: 0.35,
                density_kg_m3: 1900.0,
                loss_factor: 0.05,
            },
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// The tunnel: the section of `calibrate-foundation` (scenarios/foundation/tunnel-3d.toml
/// and docs/parameters.md give the sources of the geometry), every body a damped solid.
pub struct TunnelKeys {
    /// Outer radius of the lining (the paper's ring, A = 13 m^2, I = 250 m^4).
    #[schemars(transform = positive)]
    pub lining_outer_radius_m: f64,
    /// Thickness of the lining; less than the outer radius.
    #[schemars(transform = positive)]
    pub lining_thickness_m: f64,
    /// Young's modulus of the lining (C50 concrete, paper Table 2).
    #[schemars(transform = positive)]
    pub lining_youngs_modulus_gpa: f64,
    /// The invert fill's thickness on the centreline (assumed, as in the 3D model).
    #[schemars(transform = positive)]
    pub fill_thickness_m: f64,
    /// Young's modulus of the fill (C30 concrete, assumed).
    #[schemars(transform = positive)]
    pub fill_youngs_modulus_gpa: f64,
    /// Half the slab's width (the 3D model's slab spans this from the centreline).
    #[schemars(transform = positive)]
    pub slab_half_width_m: f64,
    /// The slab's thickness (paper Table 2).
    #[schemars(transform = positive)]
    pub slab_thickness_m: f64,
    /// Young's modulus of the slab (C60 concrete, paper Table 2).
    #[schemars(transform = positive)]
    pub slab_youngs_modulus_gpa: f64,
    /// Poisson's ratio of the concrete bodies.
    #[schemars(transform = super::schema::poisson_ratio)]
    pub concrete_poisson_ratio: f64,
    /// Density of the concrete bodies.
    #[schemars(transform = positive)]
    pub concrete_density_kg_m3: f64,
    /// Loss factor of the concrete bodies (assumed: 0.02, a damping ratio of 1 %).
    #[schemars(range(min = 0, max = 1))]
    pub concrete_loss_factor: f64,
    /// The mat's thickness (assumed, as in the 3D model).
    #[schemars(transform = positive)]
    pub mat_thickness_m: f64,
    /// The mat's stiffness per area (paper Table 3, the mid-track zone of case 3); its
    /// modulus is this times the thickness, with Poisson 0 (constrained modulus).
    #[schemars(transform = positive)]
    pub mat_stiffness_n_per_mm3: f64,
    /// The mat's density (assumed: rubber).
    #[schemars(transform = positive)]
    pub mat_density_kg_m3: f64,
    /// The mat's loss factor (assumed: 0.2, within the 0.1-0.3 of elastomer mats).
    #[schemars(range(min = 0, max = 1))]
    pub mat_loss_factor: f64,
    /// Soil above the lining's crown (assumed, as in the 3D model).
    #[schemars(transform = positive)]
    pub cover_m: f64,
    /// The O-grid box around the lining reaches this far beyond it; the rest of the
    /// soil is a structured grid.
    #[schemars(transform = positive)]
    pub near_field_m: f64,
}
impl Default for TunnelKeys {
    fn default() -> Self {
        TunnelKeys {
            lining_outer_radius_m: 6.37,
            lining_thickness_m: 0.334,
            lining_youngs_modulus_gpa: 34.5,
            fill_thickness_m: 1.0,
            fill_youngs_modulus_gpa: 30.0,
            slab_half_width_m: 1.2,
            slab_thickness_m: 0.19,
            slab_youngs_modulus_gpa: 36.0,
            concrete_poisson_ratio: 0.2,
            concrete_density_kg_m3: 2500.0,
            concrete_loss_factor: 0.02,
            mat_thickness_m: 0.03,
            mat_stiffness_n_per_mm3: 0.04,
            mat_density_kg_m3: 1000.0,
            mat_loss_factor: 0.2,
            cover_m: 10.0,
            near_field_m: 1.5,
        }
    }
}

/// Where the unit vertical force acts (at x = 0 along the track).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum SourceAt {
    /// The slab's top on the centreline.
    SlabCentre,
    /// The two rail seats on the slab's top at +/- `rail_offset_m`, half the force each.
    RailSeats,
    /// The lining's inner surface at the invert (for a tunnel without a slab on it,
    /// the fill's bottom on the centreline).
    Invert,
    /// The ground surface on the centreline (the half-space benchmark).
    Surface,
    /// The origin (the full-space benchmark).
    Origin,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// The source: a unit harmonic vertical force (1 N in total).
pub struct SourceKeys {
    pub at: SourceAt,
    /// The rail seats' distance from the centreline (half the distance between the
    /// rails' centres, as in the 3D model).
    #[schemars(transform = positive)]
    pub rail_offset_m: f64,
}
impl Default for SourceKeys {
    fn default() -> Self {
        SourceKeys {
            at: SourceAt::SlabCentre,
            rail_offset_m: 0.75,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
/// A receiver: a point in the ground, the tunnel or on the surface.
pub struct ReceiverKeys {
    /// Its name in the results.
    pub name: String,
    /// Across the track from the centreline (either side: the model is symmetric).
    pub across_m: f64,
    /// Below the ground surface (0: on it; for the full space, below the source).
    pub depth_m: f64,
    /// Along the track from the source.
    #[serde(default)]
    pub along_m: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// The frequencies: the one-third-octave centres from the lowest to the highest band
/// (the VLz range, 1-80 Hz, by default), or a list.
pub struct FrequencyKeys {
    #[schemars(transform = positive)]
    pub lowest_band_hz: f64,
    #[schemars(transform = positive)]
    pub highest_band_hz: f64,
    /// Frequencies to solve instead of the band centres; empty: the bands.
    pub list_hz: Vec<f64>,
}
impl Default for FrequencyKeys {
    fn default() -> Self {
        FrequencyKeys {
            lowest_band_hz: 1.0,
            highest_band_hz: 80.0,
            list_hz: vec![],
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// The mesh of each frequency (docs/ground.md: the convergence table).
pub struct MeshKeys {
    /// Nine-node elements per shear wavelength of the slowest soil (6: the
    /// full-space line load within 1 % in magnitude at 20 m and 80 Hz).
    #[schemars(range(min = 2, max = 40))]
    pub elements_per_wavelength: f64,
    /// The largest soil element at low frequencies.
    #[schemars(transform = positive)]
    pub max_element_m: f64,
    /// The physical domain beyond the farthest receiver, across and below, before the
    /// PML.
    #[schemars(range(min = 0))]
    pub margin_m: f64,
    /// The domain's depth below the lowest of the tunnel's invert, the source and the
    /// receivers.
    #[schemars(transform = positive)]
    pub depth_below_m: f64,
    /// The physical domain's half-width (from the centreline to the PML) instead of the
    /// farthest receiver plus the margin; every receiver must lie within it.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(transform = positive, example = 50.0)]
    pub half_width_m: Option<f64>,
    /// The physical domain's depth (from the surface to the PML; for the full space,
    /// from the source each way) instead of the one above; every receiver must lie
    /// within it.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(transform = positive, example = 40.0)]
    pub depth_m: Option<f64>,
}
impl Default for MeshKeys {
    fn default() -> Self {
        MeshKeys {
            elements_per_wavelength: 6.0,
            max_element_m: 2.0,
            margin_m: 2.0,
            depth_below_m: 6.0,
            half_width_m: None,
            depth_m: None,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// The perfectly matched layers beyond the far side and below the base.
pub struct PmlKeys {
    /// Thickness in shear wavelengths of the slowest soil at each frequency; at least
    /// 0.25 (docs/ground.md).
    #[schemars(transform = positive)]
    pub thickness_wavelengths: f64,
    /// Nepers a normally incident compression wave loses on its way to the fixed
    /// outer edge (a shear wave loses more).
    #[schemars(transform = positive)]
    pub nepers: f64,
}
impl Default for PmlKeys {
    fn default() -> Self {
        PmlKeys {
            thickness_wavelengths: 0.5,
            nepers: 4.0,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// The wavenumber solution and the inverse transform over it.
pub struct WavenumberKeys {
    /// The transform's quadrature is refined until its estimated error is below this
    /// fraction of each receiver's largest response.
    #[schemars(range(min = 1e-6, max = 0.5))]
    pub tolerance: f64,
    /// The reduced model over the wavenumber gains snapshots until its relative
    /// residual is below this at every candidate wavenumber.
    #[schemars(range(min = 1e-12, max = 0.1))]
    pub residual_tolerance: f64,
    /// The most snapshots (factorisations) per frequency.
    #[schemars(range(min = 3, max = 1000))]
    pub max_snapshots: usize,
}
impl Default for WavenumberKeys {
    fn default() -> Self {
        WavenumberKeys {
            tolerance: 0.01,
            residual_tolerance: 1e-6,
            max_snapshots: 80,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// What is written.
pub struct OutputKeys {
    /// The line source of the line-source transfer mobility (incoherent point sources
    /// along the track, as in the FTA detailed method): its length, centred on the
    /// receivers.
    #[schemars(transform = positive)]
    pub line_source_length_m: f64,
    /// The spacing of the point sources along it.
    #[schemars(transform = positive)]
    pub line_source_spacing_m: f64,
    /// Frequencies whose displacement field is written as VTK for ParaView
    /// (ground-field-<f>Hz.vtu): each must be one of those solved (a band's nominal or
    /// exact centre, or a listed frequency).
    pub vtk_frequencies_hz: Vec<f64>,
    /// The field's distance along the track from the source.
    pub vtk_along_m: f64,
    /// The memory the frequencies solved at once may take together, GiB; omitted: the
    /// memory available.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(transform = positive, example = 8.0)]
    pub max_memory_gib: Option<f64>,
}
impl Default for OutputKeys {
    fn default() -> Self {
        OutputKeys {
            line_source_length_m: 100.0,
            line_source_spacing_m: 2.0,
            vtk_frequencies_hz: vec![],
            vtk_along_m: 0.0,
            max_memory_gib: None,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// The tunnel's impedance (`trackdyn ground impedance`): the soil's force per unit
/// length per displacement of the tunnel as a rigid ring and of the invert, against
/// frequency and wavenumber, and the spring and dashpot of the 2D model's foundation
/// that they give (docs/ground.md). Solved at `[frequencies]` and at the low frequencies
/// below.
pub struct ImpedanceKeys {
    /// Wavenumbers along the track at which the impedances are tabulated (the tunnel
    /// beam of the 2D model bends over some 30 m: 0.05 rad/m).
    pub wavenumbers_rad_m: Vec<f64>,
    /// The band over which the spring and dashpot are fitted (default: the bands that
    /// carry the 2D model's tunnel acceleration, within 12 dB of its peak band in paper
    /// case 3, docs/ground.md): its lowest frequency.
    #[schemars(transform = positive)]
    pub fit_lowest_hz: f64,
    /// The fit band's highest frequency.
    #[schemars(transform = positive)]
    pub fit_highest_hz: f64,
    /// Low frequencies solved besides `[frequencies]`, to show the limit ω → 0 (the
    /// PML needs ω > 0).
    pub static_limit_hz: Vec<f64>,
    /// A calibration.json of `trackdyn calibrate-foundation` whose static stiffness the
    /// limit is compared with (relative to this file); omitted: no comparison.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(example = "calibration/calibration.json")]
    pub calibration_json: Option<String>,
}
impl Default for ImpedanceKeys {
    fn default() -> Self {
        ImpedanceKeys {
            wavenumbers_rad_m: vec![0.0, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0],
            fit_lowest_hz: 25.0,
            fit_highest_hz: 80.0,
            static_limit_hz: vec![0.02, 0.05, 0.1],
            calibration_json: None,
        }
    }
}

/// The exact one-third-octave band centres (base 10, 1000 Hz · 10^(x/10)) from the
/// band of `lo` to the band of `hi`.
pub fn band_centres(lo: f64, hi: f64) -> Vec<f64> {
    let ok = |f: f64| f.is_finite() && f > 0.0;
    if !(ok(lo) && ok(hi)) || hi > 1e6 {
        return vec![];
    }
    let idx = |f: f64| (10.0 * (f / 1000.0).log10()).round() as i32;
    (idx(lo)..=idx(hi))
        .map(|x| crate::assess::bands::Band::new(x).centre.0)
        .collect()
}

/// Read the file (`origin` names it in messages), with `--set` overrides.
pub fn parse(text: &str, origin: &str, sets: &[String]) -> Result<GroundFile, Vec<Diagnostic>> {
    let f: GroundFile = read_document_with_defaults(text, origin, sets)?;
    let mut bad = f.check_ranges();
    bad.extend(f.check_consistency());
    if bad.is_empty() {
        Ok(f)
    } else {
        Err(locate_findings(&bad, text, origin, sets))
    }
}

/// The file's JSON Schema (`trackdyn schema ground`).
pub fn schema() -> &'static serde_json::Value {
    static S: std::sync::OnceLock<serde_json::Value> = std::sync::OnceLock::new();
    super::schema::once::<GroundFile>(&S, "https://trackdyn.dev/schema/ground.json")
}

/// The default file, every key described (`ground transfer --init`).
pub fn template() -> String {
    let header =
        "trackdyn 2.5D ground model: the paper's tunnel in the paper's soil. Every key below \
        is at its default; delete any you keep. Generated from the declarations of \
        src/scenario/ground.rs (`trackdyn schema ground --format template`); sources: \
        docs/ground.md.";
    super::schema::template(schema(), &GroundFile::default(), header)
}

fn err(key: String, value: String, message: String) -> Finding {
    Finding {
        severity: Severity::Error,
        key,
        value,
        message,
    }
}

/// A finding for each entry of a list of frequencies that is not > 0 Hz.
fn positive_frequencies(key: &str, values: &[f64], why: &str) -> Vec<Finding> {
    values
        .iter()
        .enumerate()
        .filter(|(_, v)| !(v.is_finite() && **v > 0.0))
        .map(|(k, v)| {
            err(
                format!("{key}[{k}]"),
                v.to_string(),
                format!("must be a frequency > 0 Hz{why}"),
            )
        })
        .collect()
}

impl GroundFile {
    /// Every value outside the range its key declares.
    pub fn check_ranges(&self) -> Vec<Finding> {
        super::schema::check_ranges(schema(), self)
    }

    /// The physical domain (half-width, depth) before the PML: the keys', or the
    /// farthest receiver plus the margin across, and the deepest of the receivers, the
    /// source and the tunnel plus `depth_below_m` down.
    pub fn domain(&self) -> (f64, f64) {
        let m = &self.mesh;
        let far = self
            .receivers
            .iter()
            .map(|r| r.across_m.abs())
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max)
            .max(self.source.rail_offset_m);
        let deepest = self
            .receivers
            .iter()
            .map(|r| r.depth_m.abs())
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        let t = &self.tunnel;
        let (w_min, d_tunnel) = match self.model.geometry {
            GeometryKey::Tunnel => (
                t.lining_outer_radius_m + t.near_field_m + m.margin_m,
                t.cover_m + 2.0 * t.lining_outer_radius_m + t.near_field_m,
            ),
            _ => (0.0, 0.0),
        };
        (
            m.half_width_m
                .unwrap_or_else(|| (far + m.margin_m).max(w_min).max(m.margin_m.max(1.0))),
            m.depth_m.unwrap_or(deepest.max(d_tunnel) + m.depth_below_m),
        )
    }

    /// The index of the solved frequency a VTK frequency names (within 2 %).
    pub fn vtk_index(&self, f_hz: f64) -> Option<usize> {
        self.frequencies_hz()
            .iter()
            .position(|&g| f_hz.is_finite() && (f_hz / g - 1.0).abs() < 0.02)
    }

    /// The frequencies to solve, Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        if self.frequencies.list_hz.is_empty() {
            band_centres(
                self.frequencies.lowest_band_hz,
                self.frequencies.highest_band_hz,
            )
        } else {
            self.frequencies.list_hz.clone()
        }
    }

    pub fn ground(&self) -> Ground {
        Ground {
            layers: self
                .soil
                .layers
                .iter()
                .map(|l| Layer {
                    thickness_m: l.thickness_m,
                    solid: Solid {
                        youngs_modulus_pa: l.youngs_modulus_mpa * 1e6,
                        poisson_ratio: l.poisson_ratio,
                        density_kg_m3: l.density_kg_m3,
                        loss_factor: l.loss_factor,
                    },
                })
                .collect(),
            halfspace: self.soil.halfspace.solid(),
        }
    }

    pub fn tunnel(&self) -> Tunnel {
        let t = &self.tunnel;
        let conc = |e_gpa: f64| Solid {
            youngs_modulus_pa: e_gpa * 1e9,
            poisson_ratio: t.concrete_poisson_ratio,
            density_kg_m3: t.concrete_density_kg_m3,
            loss_factor: t.concrete_loss_factor,
        };
        Tunnel {
            lining_outer_radius_m: t.lining_outer_radius_m,
            lining_thickness_m: t.lining_thickness_m,
            lining: conc(t.lining_youngs_modulus_gpa),
            fill_thickness_m: t.fill_thickness_m,
            fill: conc(t.fill_youngs_modulus_gpa),
            mat_thickness_m: t.mat_thickness_m,
            mat: Solid {
                youngs_modulus_pa: t.mat_stiffness_n_per_mm3 * 1e9 * t.mat_thickness_m,
                poisson_ratio: 0.0,
                density_kg_m3: t.mat_density_kg_m3,
                loss_factor: t.mat_loss_factor,
            },
            slab_half_width_m: t.slab_half_width_m,
            slab_thickness_m: t.slab_thickness_m,
            slab: conc(t.slab_youngs_modulus_gpa),
            cover_m: t.cover_m,
            near_field_m: t.near_field_m,
        }
    }

    /// What the ranges cannot say: the frequencies, the PML, the receivers' places.
    pub fn check_consistency(&self) -> Vec<Finding> {
        let mut out = self.check_frequencies();
        out.extend(self.check_source_and_mesh());
        out.extend(self.check_receivers());
        out.extend(self.check_impedance());
        out
    }

    /// The impedance's wavenumbers, its fit band and its low frequencies.
    fn check_impedance(&self) -> Vec<Finding> {
        let mut out = vec![];
        let i = &self.impedance;
        if i.wavenumbers_rad_m.is_empty() {
            out.push(err(
                "impedance.wavenumbers_rad_m".into(),
                "[]".into(),
                "name at least one wavenumber (0: the plane-strain section)".into(),
            ));
        }
        for (k, &v) in i.wavenumbers_rad_m.iter().enumerate() {
            if !(v.is_finite() && v >= 0.0) {
                out.push(err(
                    format!("impedance.wavenumbers_rad_m[{k}]"),
                    v.to_string(),
                    "must be a wavenumber >= 0 rad/m".into(),
                ));
            }
        }
        out.extend(positive_frequencies(
            "impedance.static_limit_hz",
            &i.static_limit_hz,
            " (the PML needs it)",
        ));
        if i.fit_highest_hz < i.fit_lowest_hz {
            out.push(err(
                "impedance.fit_highest_hz".into(),
                i.fit_highest_hz.to_string(),
                format!(
                    "must be at least impedance.fit_lowest_hz = {}",
                    i.fit_lowest_hz
                ),
            ));
        }
        out
    }

    /// The frequencies, the PML's thickness, that there are receivers, the VTK frequencies.
    fn check_frequencies(&self) -> Vec<Finding> {
        let mut out = vec![];
        let f = &self.frequencies;
        out.extend(positive_frequencies("frequencies.list_hz", &f.list_hz, ""));
        if f.list_hz.is_empty() && f.highest_band_hz < f.lowest_band_hz {
            out.push(err(
                "frequencies.highest_band_hz".into(),
                f.highest_band_hz.to_string(),
                format!(
                    "must be at least frequencies.lowest_band_hz = {}",
                    f.lowest_band_hz
                ),
            ));
        }
        if self.pml.thickness_wavelengths < MIN_PML_WAVELENGTHS {
            out.push(err(
                "pml.thickness_wavelengths".into(),
                self.pml.thickness_wavelengths.to_string(),
                format!(
                    "must be at least {MIN_PML_WAVELENGTHS}: a thinner layer reflects the longest waves (docs/ground.md)"
                ),
            ));
        }
        if self.receivers.is_empty() {
            out.push(err(
                "receivers".into(),
                "[]".into(),
                "name at least one receiver ([[receivers]] with name, across_m, depth_m)".into(),
            ));
        }
        let solved = self.frequencies_hz();
        for (i, &v) in self.output.vtk_frequencies_hz.iter().enumerate() {
            if self.vtk_index(v).is_none() {
                out.push(err(
                    format!("output.vtk_frequencies_hz[{i}]"),
                    v.to_string(),
                    format!(
                        "must be one of the frequencies solved (within 2 %): {}",
                        solved
                            .iter()
                            .map(|f| format!("{f:.4}"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
        }
        if !self.output.vtk_along_m.is_finite() {
            out.push(err(
                "output.vtk_along_m".into(),
                self.output.vtk_along_m.to_string(),
                "must be a distance in metres".into(),
            ));
        }
        out
    }

    /// The source for the geometry, and the finest mesh's size.
    fn check_source_and_mesh(&self) -> Vec<Finding> {
        let mut out = vec![];
        let g = self.model.geometry;
        let fits = match self.source.at {
            SourceAt::SlabCentre | SourceAt::RailSeats | SourceAt::Invert => {
                g == GeometryKey::Tunnel
            }
            SourceAt::Surface => g != GeometryKey::FullSpace,
            SourceAt::Origin => g == GeometryKey::FullSpace,
        };
        if !fits {
            let allowed = match g {
                GeometryKey::Tunnel => "\"slab-centre\", \"rail-seats\", \"invert\" or \"surface\"",
                GeometryKey::HalfSpace => "\"surface\"",
                GeometryKey::FullSpace => "\"origin\"",
            };
            out.push(err(
                "source.at".into(),
                serde_json::to_value(self.source.at).map_or(String::new(), |v| v.to_string()),
                format!(
                    "with model.geometry = {} the source is {allowed}",
                    serde_json::to_value(g).map_or(String::new(), |v| v.to_string())
                ),
            ));
        }
        let (w, d) = self.domain();
        // the finest mesh, at the highest frequency: refused before it is built when
        // it could not be solved (80 Hz, the default, has 37 000 elements)
        let f_max = self.frequencies_hz().into_iter().fold(0.0, f64::max);
        let c_s = self.ground().slowest_shear_speed();
        if f_max > 0.0 && c_s.is_finite() && c_s > 0.0 && self.mesh.elements_per_wavelength > 0.0 {
            let h = (c_s / f_max / self.mesh.elements_per_wavelength).min(self.mesh.max_element_m);
            let extent = |l: f64| l + self.pml.thickness_wavelengths * c_s / f_max;
            let height = if g == GeometryKey::FullSpace {
                2.0 * extent(d)
            } else {
                extent(d)
            };
            let elements = extent(w) / h * height / h;
            if elements > MAX_ELEMENTS {
                let (key, value) = if self.frequencies.list_hz.is_empty() {
                    (
                        "frequencies.highest_band_hz".to_string(),
                        self.frequencies.highest_band_hz,
                    )
                } else {
                    ("frequencies.list_hz".to_string(), f_max)
                };
                out.push(err(
                    key,
                    value.to_string(),
                    format!(
                        "needs about {elements:.2e} elements at {f_max:.1} Hz ({h:.3} m over {:.0} m x {height:.0} m), more than {MAX_ELEMENTS:.0e}: lower the frequency, mesh.elements_per_wavelength or the domain",
                        extent(w)
                    ),
                ));
            }
        }
        out
    }

    /// Each receiver: its name, its numbers, inside the physical domain, not in the
    /// lining or the tunnel's air.
    fn check_receivers(&self) -> Vec<Finding> {
        let mut out = vec![];
        let (w, d) = self.domain();
        let mut names = std::collections::HashSet::new();
        let full = self.model.geometry == GeometryKey::FullSpace;
        let t = &self.tunnel;
        let tunnel = self.model.geometry == GeometryKey::Tunnel;
        let (ro, ri) = (
            t.lining_outer_radius_m,
            t.lining_outer_radius_m - t.lining_thickness_m,
        );
        let yc = t.cover_m + ro; // the tunnel centre's depth
        for (i, r) in self.receivers.iter().enumerate() {
            let key = |k: &str| format!("receivers[{i}].{k}");
            if !names.insert(r.name.clone()) {
                out.push(err(
                    key("name"),
                    r.name.clone(),
                    "is used by another receiver".into(),
                ));
            }
            if !r.across_m.is_finite() {
                out.push(err(
                    key("across_m"),
                    r.across_m.to_string(),
                    "must be a number".into(),
                ));
            }
            if !r.along_m.is_finite() {
                out.push(err(
                    key("along_m"),
                    r.along_m.to_string(),
                    "must be a number".into(),
                ));
            }
            if !r.depth_m.is_finite() || (!full && r.depth_m < 0.0) {
                out.push(err(
                    key("depth_m"),
                    r.depth_m.to_string(),
                    "must be a depth >= 0 m below the ground surface: a receiver above the surface is outside the ground".into(),
                ));
                continue;
            }
            if r.across_m.abs() > w + 1e-9 || r.depth_m.abs() > d + 1e-9 {
                out.push(err(
                    key(if r.across_m.abs() > w + 1e-9 { "across_m" } else { "depth_m" }),
                    if r.across_m.abs() > w + 1e-9 { r.across_m.to_string() } else { r.depth_m.to_string() },
                    format!(
                        "puts the receiver in the absorbing layer (PML): the physical domain reaches {w} m across and {d} m down (mesh.half_width_m, mesh.depth_m)"
                    ),
                ));
                continue;
            }
            if tunnel {
                let d = (r.across_m.powi(2) + (r.depth_m - yc).powi(2)).sqrt();
                if d > ri + 1e-9 && d < ro - 1e-9 {
                    out.push(err(
                        key("depth_m"),
                        r.depth_m.to_string(),
                        format!(
                            "puts the receiver inside the lining ({ri:.3} m to {ro:.3} m from the tunnel's centre, it is {d:.3} m): put it on the lining's inner or outer surface"
                        ),
                    ));
                } else if d < ri - 1e-9 {
                    // inside: solid in the fill (below its flat top) and in the mat and
                    // slab on it (within the slab's half-width); air elsewhere
                    let fill_top = yc + ri - t.fill_thickness_m;
                    let slab_top = fill_top - t.mat_thickness_m - t.slab_thickness_m;
                    let solid = r.depth_m >= fill_top - 1e-9
                        || (r.across_m.abs() <= t.slab_half_width_m + 1e-9
                            && r.depth_m >= slab_top - 1e-9);
                    if !solid {
                        out.push(err(
                            key("depth_m"),
                            r.depth_m.to_string(),
                            format!(
                                "puts the receiver in the tunnel's air ({d:.3} m from its centre, inside the lining's inner radius {ri:.3} m, above the slab and the fill); the slab's top is at depth {slab_top:.3} m, the lining's inner crown at {:.3} m",
                                yc - ri
                            ),
                        ));
                    }
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_template_is_the_default() {
        let f = parse(TEMPLATE, "paper-tunnel.toml", &[]).unwrap();
        assert_eq!(f, GroundFile::default());
    }

    #[test]
    fn the_bands_are_the_preferred_centres() {
        // 1 Hz to 80 Hz: 20 bands, centres within 1.3 % of the nominal 1, 31.5, 80 Hz
        let b = band_centres(1.0, 80.0);
        assert_eq!(b.len(), 20);
        for (i, nominal) in [(0, 1.0), (15, 31.5), (19, 80.0)] {
            assert!(
                (b[i] / nominal - 1.0).abs() < 0.013,
                "{} against {nominal}",
                b[i]
            );
        }
    }
}
