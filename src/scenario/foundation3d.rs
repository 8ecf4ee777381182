//! The 3D foundation model's file (`trackdyn calibrate-foundation [CONFIG]`): geometry,
//! materials and mesh controls of the slab track–tunnel–soil model. Every key has a
//! default; `trackdyn calibrate-foundation --init FILE` writes [`TEMPLATE`], which
//! comments each one.

use serde::{Deserialize, Serialize};

use super::diagnostic::{locate_findings, read_document_with_defaults, Diagnostic};
use super::validate::{Finding, Severity};
use super::Scenario;
use crate::continuum::mesh::{MeshControls, TunnelSection};
use crate::continuum::{Material, Model3dSpec};

/// The default file, with a comment on every key.
pub const TEMPLATE: &str = include_str!("../../scenarios/foundation/tunnel-3d.toml");

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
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

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LiningKeys {
    pub outer_radius_m: f64,
    pub thickness_m: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub youngs_modulus_gpa: Option<f64>,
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

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FillKeys {
    pub thickness_m: f64,
    pub youngs_modulus_gpa: f64,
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

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MatKeys {
    pub thickness_m: f64,
    pub poisson_ratio: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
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

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SlabKeys {
    pub poisson_ratio: f64,
}
impl Default for SlabKeys {
    fn default() -> Self {
        SlabKeys { poisson_ratio: 0.2 }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SoilKeys {
    pub youngs_modulus_mpa: f64,
    pub poisson_ratio: f64,
    pub density_kg_m3: f64,
    pub cover_m: f64,
    pub block_half_width_m: f64,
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

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelKeys {
    pub length_m: f64,
    pub rail_offset_m: f64,
    pub pad_width_m: f64,
    pub pad_length_m: f64,
    pub positions: usize,
    pub tunnel_measure: TunnelMeasureKey,
}

/// What of the 3D lining the 2D tunnel beam must reproduce.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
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

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeshKeys {
    pub refinement: usize,
    pub angular_elements: usize,
    pub lining_elements: usize,
    pub soil_radial_elements: usize,
    pub soil_growth: f64,
    pub fill_layers: usize,
    pub slab_across: usize,
    pub slab_layers: usize,
    pub mat_layers: usize,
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

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputKeys {
    pub vtk: bool,
    pub vtk_spacing_m: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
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
    let mut bad = vec![];
    let mut check = |ok: bool, key: &str, value: String, allowed: &str| {
        if !ok {
            bad.push(Finding {
                severity: Severity::Error,
                key: key.to_string(),
                value,
                message: allowed.to_string(),
            });
        }
    };
    let pos = |v: f64| v > 0.0 && v.is_finite();
    for (key, v) in [
        ("soil.youngs_modulus_mpa", f.soil.youngs_modulus_mpa),
        ("soil.density_kg_m3", f.soil.density_kg_m3),
        ("fill.youngs_modulus_gpa", f.fill.youngs_modulus_gpa),
        ("mat.thickness_m", f.mat.thickness_m),
        ("output.vtk_spacing_m", f.output.vtk_spacing_m),
    ] {
        check(pos(v), key, v.to_string(), "must be > 0");
    }
    check(
        (1..=1000).contains(&f.model.positions),
        "model.positions",
        f.model.positions.to_string(),
        "must be 1 to 1000",
    );
    check(
        (1..=16).contains(&f.mesh.refinement),
        "mesh.refinement",
        f.mesh.refinement.to_string(),
        "must be 1 to 16 (refinement 4 takes about 7 minutes and 1.1 GB, docs/foundation-3d.md)",
    );
    let planes = f.model.length_m / f.output.vtk_spacing_m;
    check(
        !(f.output.vtk && pos(f.output.vtk_spacing_m) && planes > 10_000.0),
        "output.vtk_spacing_m",
        f.output.vtk_spacing_m.to_string(),
        &format!(
            "must be at least model.length_m / 10000 = {} m (the VTK file writes a plane every spacing)",
            f.model.length_m / 10_000.0
        ),
    );
    if let Some(e) = f.lining.youngs_modulus_gpa {
        check(
            pos(e),
            "lining.youngs_modulus_gpa",
            e.to_string(),
            "must be > 0",
        );
    }
    if let Some(k) = f.mat.stiffness_n_per_mm3 {
        check(
            pos(k),
            "mat.stiffness_n_per_mm3",
            k.to_string(),
            "must be > 0",
        );
    }
    if let Some(m) = f.output.max_memory_gib {
        check(
            pos(m),
            "output.max_memory_gib",
            m.to_string(),
            "must be > 0",
        );
    }
    for (key, nu) in [
        ("lining.poisson_ratio", f.lining.poisson_ratio),
        ("fill.poisson_ratio", f.fill.poisson_ratio),
        ("mat.poisson_ratio", f.mat.poisson_ratio),
        ("slab.poisson_ratio", f.slab.poisson_ratio),
        ("soil.poisson_ratio", f.soil.poisson_ratio),
    ] {
        check(
            (0.0..0.5).contains(&nu),
            key,
            nu.to_string(),
            "must be from 0 up to (not including) 0.5",
        );
    }
    if bad.is_empty() {
        Ok(f)
    } else {
        Err(locate_findings(&bad, text, origin, sets))
    }
}

impl Foundation3dFile {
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
