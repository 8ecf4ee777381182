//! The 3D foundation model's file (`trackdyn calibrate-foundation [CONFIG]`): geometry,
//! materials and mesh controls of the slab track–tunnel–soil model. Every key has a
//! default; `trackdyn calibrate-foundation --init FILE` writes [`TEMPLATE`], which
//! comments each one.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::schema::positive;

use super::diagnostic::{locate_findings, read_document_with_defaults, Diagnostic};
use super::validate::{Finding, Severity};
use super::Scenario;
use crate::foundation3d::model::mesh::{MeshControls, TunnelSection};
use crate::foundation3d::model::{Material, Model3dSpec};

/// The default file, with a comment on every key.
pub const TEMPLATE: &str = include_str!("../../scenarios/foundation/tunnel-3d.toml");

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// The 3D slab track - tunnel - soil model of `trackdyn calibrate-foundation` (paper
/// section 2.2). Half model on the track's centreline plane: x across the track, y up
/// from the tunnel's centre, z along the track. The rail, the fasteners, the slab's
/// width, thickness and modulus and the mat's stiffness come from the scenario (default
/// paper-case3); docs/foundation-3d.md explains each value and shows the calibrated
/// stiffness's sensitivity to the uncertain ones.
pub struct Foundation3dFile {
    pub lining: LiningKeys,
    pub fill: FillKeys,
    pub mat: MatKeys,
    pub slab: SlabKeys,
    pub soil: SoilKeys,
    pub model: ModelKeys,
    pub mesh: MeshKeys,
    pub output: OutputKeys,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// The circular tunnel lining, linear-elastic volume elements.
pub struct LiningKeys {
    /// Outer radius: from the paper's full ring A = 13 m^2, I = 250 m^4 the mean radius
    /// is sqrt(2 I / A) = 6.20 m, plus half the thickness (docs/parameters.md).
    #[schemars(transform = positive)]
    pub outer_radius_m: f64,
    /// Thickness, A / (2 pi R_mean) = 0.334 m; less than the outer radius.
    #[schemars(transform = positive)]
    pub thickness_m: f64,
    /// Young's modulus; omitted: the scenario's `track.tunnel.youngs_modulus_gpa` (C50
    /// concrete).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(transform = positive, example = 34.5)]
    pub youngs_modulus_gpa: Option<f64>,
    /// Poisson's ratio (concrete).
    #[schemars(range(min = 0), extend("exclusiveMaximum" = 0.5))]
    pub poisson_ratio: f64,
}
impl Default for LiningKeys {
    fn default() -> Self {
        LiningKeys {
            outer_radius_m: 6.37,
            thickness_m: 0.334,
            youngs_modulus_gpa: None,
            poisson_ratio: 0.2,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// The concrete fill between the lining's invert and the mat (the slab's flat bed).
pub struct FillKeys {
    /// On the centreline, from the lining's inner invert to the mat (assumed, not in the
    /// paper; 0.5 and 2 m in the sensitivity table); less than the inner radius.
    #[schemars(transform = positive)]
    pub thickness_m: f64,
    /// Young's modulus (C30 concrete, assumed).
    #[schemars(transform = positive)]
    pub youngs_modulus_gpa: f64,
    /// Poisson's ratio (concrete).
    #[schemars(range(min = 0), extend("exclusiveMaximum" = 0.5))]
    pub poisson_ratio: f64,
}
impl Default for FillKeys {
    fn default() -> Self {
        FillKeys {
            thickness_m: 1.0,
            youngs_modulus_gpa: 30.0,
            poisson_ratio: 0.2,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// The vibration-reduction mat under the slab, volume elements.
pub struct MatKeys {
    /// Thickness (assumed); its modulus is the stiffness per area times it (0.06 m
    /// changes k by 0.02 %).
    #[schemars(transform = positive)]
    pub thickness_m: f64,
    /// Poisson's ratio; 0: the modulus is the constrained modulus, so the stiffness per
    /// area is E / thickness, the 2D model's mat stiffness.
    #[schemars(range(min = 0), extend("exclusiveMaximum" = 0.5))]
    pub poisson_ratio: f64,
    /// Stiffness per area; omitted: the scenario's mat stiffness at the middle of the
    /// track (paper Table 3).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(transform = positive, example = 0.04)]
    pub stiffness_n_per_mm3: Option<f64>,
}
impl Default for MatKeys {
    fn default() -> Self {
        MatKeys {
            thickness_m: 0.03,
            poisson_ratio: 0.0,
            stiffness_n_per_mm3: None,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// The slab; its width, thickness and modulus are the scenario's `track.slab`.
pub struct SlabKeys {
    /// Poisson's ratio (concrete).
    #[schemars(range(min = 0), extend("exclusiveMaximum" = 0.5))]
    pub poisson_ratio: f64,
}
impl Default for SlabKeys {
    fn default() -> Self {
        SlabKeys { poisson_ratio: 0.2 }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// The block of soil around the lining.
pub struct SoilKeys {
    /// Young's modulus: the paper's dynamic modulus of the tunnel foundation (Table 2).
    #[schemars(transform = positive)]
    pub youngs_modulus_mpa: f64,
    /// Poisson's ratio (assumed for sand and soft soil; 0.25-0.45 in the sensitivity
    /// table).
    #[schemars(range(min = 0), extend("exclusiveMaximum" = 0.5))]
    pub poisson_ratio: f64,
    /// Density (assumed); for the radiation damping estimate only (the static model has
    /// no mass).
    #[schemars(transform = positive)]
    pub density_kg_m3: f64,
    /// Soil above the lining's crown (assumed: the paper's tunnel runs under the
    /// Shiziyang river; 5 and 20 m in the sensitivity table).
    #[schemars(transform = positive)]
    pub cover_m: f64,
    /// From the centreline to the far side, rollers there (assumed: about 6 lining
    /// radii); more than the lining's outer radius.
    #[schemars(transform = positive)]
    pub block_half_width_m: f64,
    /// From the lining's outer invert to the fixed base (assumed: about 5 radii; the
    /// input that matters most, docs/foundation-3d.md).
    #[schemars(transform = positive)]
    pub depth_below_invert_m: f64,
}
impl Default for SoilKeys {
    fn default() -> Self {
        SoilKeys {
            youngs_modulus_mpa: 60.0,
            poisson_ratio: 0.35,
            density_kg_m3: 1900.0,
            cover_m: 10.0,
            block_half_width_m: 40.0,
            depth_below_invert_m: 30.0,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// The model along the track and the loads.
pub struct ModelKeys {
    /// Along the track, rollers at both ends; an even number of fastener spacings
    /// (numerical: 200 and 450 m give the same stiffness within 0.1 %).
    #[schemars(transform = positive)]
    pub length_m: f64,
    /// Rail centre from the track's centreline (half of about 1.5 m between the rails'
    /// centres: 1435 mm gauge plus a rail head).
    #[schemars(transform = positive)]
    pub rail_offset_m: f64,
    /// The fastener's bearing on the slab across the track (a 60 kg/m rail's foot
    /// width).
    #[schemars(transform = positive)]
    pub pad_width_m: f64,
    /// The bearing along the track (a rail pad's length, assumed; 0.30 m changes k by
    /// 0.01 %).
    #[schemars(transform = positive)]
    pub pad_length_m: f64,
    /// Train positions tried over half a fastener bay (the maximum is taken).
    #[schemars(range(min = 1, max = 1000))]
    pub positions: usize,
    /// What the 2D tunnel beam must match: "lining-maximum" (any lining node's maximum
    /// settlement, the paper's "maximum vertical displacement of tunnel") or
    /// "section-mean" (the ring's mean settlement).
    pub tunnel_measure: TunnelMeasureKey,
}

/// What of the 3D lining the 2D tunnel beam must reproduce.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum TunnelMeasureKey {
    /// The maximum vertical displacement of any lining node (the paper's measure).
    LiningMaximum,
    /// The maximum over the track of the mean vertical displacement of the lining's
    /// cross-section (the ring's rigid-body settlement, the 2D beam's kinematics).
    SectionMean,
}
impl Default for ModelKeys {
    fn default() -> Self {
        ModelKeys {
            length_m: 300.0,
            rail_offset_m: 0.75,
            pad_width_m: 0.15,
            pad_length_m: 0.18,
            positions: 5,
            tunnel_measure: TunnelMeasureKey::LiningMaximum,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// Element counts at refinement 1; `refinement` multiplies every count (the defaults
/// are within 0.5 % of the Richardson extrapolation, docs/foundation-3d.md).
pub struct MeshKeys {
    /// Multiplies every count and halves the shortest wavelength at 2.
    #[schemars(range(min = 1, max = 16), extend("x-why" = "refinement 4 takes about 7 minutes and 1.1 GB, docs/foundation-3d.md"))]
    pub refinement: usize,
    /// Nine-node elements around the half ring.
    #[schemars(range(min = 1, max = 1000))]
    pub angular_elements: usize,
    /// Elements through the lining's thickness.
    #[schemars(range(min = 1, max = 1000))]
    pub lining_elements: usize,
    /// Elements from the lining to the block's edges.
    #[schemars(range(min = 1, max = 1000))]
    pub soil_radial_elements: usize,
    /// Ratio of one soil element's radial size to the one before.
    #[schemars(transform = positive)]
    pub soil_growth: f64,
    /// Element layers through the fill.
    #[schemars(range(min = 1, max = 1000))]
    pub fill_layers: usize,
    /// Elements across the half slab.
    #[schemars(range(min = 1, max = 1000))]
    pub slab_across: usize,
    /// Element layers through the slab.
    #[schemars(range(min = 1, max = 1000))]
    pub slab_layers: usize,
    /// Element layers through the mat.
    #[schemars(range(min = 1, max = 1000))]
    pub mat_layers: usize,
    /// Harmonics along the track down to this wavelength (2 L / it of them, at most
    /// 100 000); divided by the refinement.
    #[schemars(transform = positive)]
    pub shortest_wavelength_m: f64,
}
impl Default for MeshKeys {
    fn default() -> Self {
        MeshKeys {
            refinement: 1,
            angular_elements: 24,
            lining_elements: 1,
            soil_radial_elements: 10,
            soil_growth: 1.25,
            fill_layers: 2,
            slab_across: 4,
            slab_layers: 1,
            mat_layers: 1,
            shortest_wavelength_m: 1.25,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
/// What is written besides calibration.json.
pub struct OutputKeys {
    /// Write the mesh and the displacement field as foundation-3d.vtu (ParaView).
    pub vtk: bool,
    /// Spacing of the displacement planes along the track in the VTK file (at most
    /// 10 000 planes).
    #[schemars(transform = positive)]
    pub vtk_spacing_m: f64,
    /// Memory the solver may take; omitted: 80 % of the memory available when the run
    /// starts.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(transform = positive, example = 8.0)]
    pub max_memory_gib: Option<f64>,
}
impl Default for OutputKeys {
    fn default() -> Self {
        OutputKeys {
            vtk: true,
            vtk_spacing_m: 5.0,
            max_memory_gib: None,
        }
    }
}

/// Read the file (`origin` names it in messages), with `--set` overrides.
pub fn parse(
    text: &str,
    origin: &str,
    sets: &[String],
) -> Result<Foundation3dFile, Vec<Diagnostic>> {
    let f: Foundation3dFile = read_document_with_defaults(text, origin, sets)?;
    let mut bad = f.check_ranges();
    bad.extend(vtk_planes_fit(&f));
    if bad.is_empty() {
        Ok(f)
    } else {
        Err(locate_findings(&bad, text, origin, sets))
    }
}

/// The file's JSON Schema (`trackdyn schema foundation`).
pub fn schema() -> &'static serde_json::Value {
    static S: std::sync::OnceLock<serde_json::Value> = std::sync::OnceLock::new();
    super::schema::once::<Foundation3dFile>(&S, "https://trackdyn.dev/schema/foundation.json")
}

/// The default file, every key described (`calibrate-foundation --init`).
pub fn template() -> String {
    let header = "trackdyn 3D foundation model. Every key below is at its default; delete any you \
        keep. Generated from the declarations of src/scenario/foundation3d.rs (`trackdyn schema \
        foundation --format template`); sources: docs/parameters.md.";
    super::schema::template(schema(), &Foundation3dFile::default(), header)
}

/// The VTK file writes a plane every `output.vtk_spacing_m`: at most 10 000.
fn vtk_planes_fit(f: &Foundation3dFile) -> Option<Finding> {
    let planes = f.model.length_m / f.output.vtk_spacing_m;
    (f.output.vtk && f.output.vtk_spacing_m > 0.0 && planes > 10_000.0).then(|| Finding {
        severity: Severity::Error,
        key: "output.vtk_spacing_m".into(),
        value: f.output.vtk_spacing_m.to_string(),
        message: format!(
            "must be at least model.length_m / 10000 = {} m (the VTK file writes a plane every spacing)",
            f.model.length_m / 10_000.0
        ),
    })
}

impl Foundation3dFile {
    /// Every value outside the range its key declares.
    pub fn check_ranges(&self) -> Vec<Finding> {
        super::schema::check_ranges(schema(), self)
    }

    /// The mat stiffness per area used (N/m^3): the file's, or the scenario's at the
    /// middle of the track.
    pub fn mat_stiffness_n_per_m3(&self, sc: &Scenario) -> f64 {
        match self.mat.stiffness_n_per_mm3 {
            Some(k) => k * 1e9,
            None => {
                let mid = 0.5 * sc.track.length_m;
                let zones = sc.zones();
                zones
                    .iter()
                    .find(|z| mid >= z.start_m && mid <= z.end_m)
                    .unwrap_or(&zones[0])
                    .stiffness_n_per_m3
            }
        }
    }

    /// The 3D model of this file for the scenario's track.
    pub fn model_spec(&self, sc: &Scenario) -> Model3dSpec {
        let t = &sc.track;
        let mat = |e_pa: f64, nu: f64| Material {
            youngs_modulus_pa: e_pa,
            poisson_ratio: nu,
        };
        let m = &self.mesh;
        let section = TunnelSection {
            lining_outer_radius_m: self.lining.outer_radius_m,
            lining_thickness_m: self.lining.thickness_m,
            lining: mat(
                self.lining
                    .youngs_modulus_gpa
                    .unwrap_or(t.tunnel.youngs_modulus_gpa)
                    * 1e9,
                self.lining.poisson_ratio,
            ),
            fill_thickness_m: self.fill.thickness_m,
            fill: mat(self.fill.youngs_modulus_gpa * 1e9, self.fill.poisson_ratio),
            mat_thickness_m: self.mat.thickness_m,
            mat: mat(
                self.mat_stiffness_n_per_m3(sc) * self.mat.thickness_m,
                self.mat.poisson_ratio,
            ),
            slab_half_width_m: t.slab.width_m,
            slab_thickness_m: t.slab.thickness_m,
            slab: mat(t.slab.youngs_modulus_gpa * 1e9, self.slab.poisson_ratio),
            soil: mat(self.soil.youngs_modulus_mpa * 1e6, self.soil.poisson_ratio),
            cover_m: self.soil.cover_m,
            block_half_width_m: self.soil.block_half_width_m,
            depth_below_invert_m: self.soil.depth_below_invert_m,
            mesh: MeshControls {
                angular: m.angular_elements,
                lining: m.lining_elements,
                soil_radial: m.soil_radial_elements,
                soil_growth: m.soil_growth,
                fill_layers: m.fill_layers,
                slab_across: m.slab_across,
                slab_layers: m.slab_layers,
                mat_layers: m.mat_layers,
                refinement: m.refinement,
            },
        };
        let spec = sc.track_spec();
        Model3dSpec {
            section,
            length_m: self.model.length_m,
            rail_ei_n_m2: spec.rail.ei,
            fastener_spacing_m: t.fastener.spacing_m,
            fastener_stiffness_n_per_m: spec.fastener.stiffness_n_per_m,
            rail_offset_m: self.model.rail_offset_m,
            pad_width_m: self.model.pad_width_m,
            pad_length_m: self.model.pad_length_m,
            shortest_wavelength_m: m.shortest_wavelength_m / m.refinement.max(1) as f64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_template_is_the_default() {
        let f = parse(TEMPLATE, "tunnel-3d.toml", &[]).unwrap();
        assert_eq!(f, Foundation3dFile::default());
    }

    #[test]
    fn an_unknown_key_and_a_bad_value_are_named() {
        let e = parse("[soil]\nmodulus = 3\n", "x.toml", &[]).unwrap_err();
        let text = super::super::diagnostic::render_all(&e);
        assert!(text.contains("modulus"), "{text}");
        let e = parse("[soil]\npoisson_ratio = 0.5\n", "x.toml", &[]).unwrap_err();
        let text = super::super::diagnostic::render_all(&e);
        assert!(text.contains("soil.poisson_ratio = 0.5"), "{text}");
    }
}
