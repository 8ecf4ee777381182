//! One tunnel, two descriptions: the 2D model's tunnel beam (`track.tunnel`, half the
//! section: the track's centreline is a plane of symmetry) and the lining of a ground
//! file (`tunnel.*`, the ring itself). Where a run uses both (receivers through
//! `ground.config`, or the foundation through `track.foundation.ground_config`), they
//! are compared: the beam's area and second moment against half the ring's, its
//! Young's modulus and density against the lining's. A mismatch is a warning naming
//! both keys, not an error: a beam may stand for more than the lining on purpose (an
//! invert, a second lining), but then the user says so by the numbers.

use std::path::Path;

use crate::scenario::ground::{self as groundfile, GeometryKey, GroundFile};
use crate::scenario::Scenario;

/// The relative difference above which the two descriptions are said to differ: the
/// paper gives the section to two digits (13 m², 250 m⁴), which its ring (6.37 m,
/// 0.334 m) meets within 0.5 %; 5 % is ten times that and well below any deliberate
/// change of the section.
pub const TOLERANCE: f64 = 0.05;

/// The warnings of `file` (named by the scenario's `key`) against the scenario's tunnel
/// beam; none for a ground file without a tunnel.
pub fn mismatches(sc: &Scenario, file: &GroundFile, key: &str) -> Vec<String> {
    if file.model.geometry != GeometryKey::Tunnel {
        return Vec::new();
    }
    let t = &file.tunnel;
    let b = &sc.track.tunnel;
    let (ro, ri) = (
        t.lining_outer_radius_m,
        t.lining_outer_radius_m - t.lining_thickness_m,
    );
    let pi = std::f64::consts::PI;
    let ring = "tunnel.lining_outer_radius_m = {ro} and tunnel.lining_thickness_m = {th}";
    let ring = ring
        .replace("{ro}", &crate::format::input(ro))
        .replace("{th}", &crate::format::input(t.lining_thickness_m));
    let checks = [
        (
            "track.tunnel.area_m2",
            b.area_m2,
            0.5 * pi * (ro * ro - ri * ri),
            format!("half the ring's area from {ring}"),
            "m^2",
        ),
        (
            "track.tunnel.second_moment_m4",
            b.second_moment_m4,
            0.5 * pi / 4.0 * (ro.powi(4) - ri.powi(4)),
            format!("half the ring's second moment from {ring}"),
            "m^4",
        ),
        (
            "track.tunnel.youngs_modulus_gpa",
            b.youngs_modulus_gpa,
            t.lining_youngs_modulus_gpa,
            "tunnel.lining_youngs_modulus_gpa".to_string(),
            "GPa",
        ),
        (
            "track.tunnel.density_kg_m3",
            b.density_kg_m3,
            t.concrete_density_kg_m3,
            "tunnel.concrete_density_kg_m3".to_string(),
            "kg/m^3",
        ),
    ];
    checks
        .into_iter()
        .filter(|(_, beam, ring, _, _)| (beam / ring - 1.0).abs() > TOLERANCE)
        .map(|(bkey, beam, ring, what, unit)| {
            format!(
                "warning: {bkey} = {}: the ground file of {key} describes the same tunnel with {} {unit} ({what}), {:+.1} % off; the 2D model and the ground model then stand on two tunnels",
                crate::format::input(beam),
                crate::format::significant(ring, 4),
                100.0 * (beam / ring - 1.0)
            )
        })
        .collect()
}

/// The warnings of every ground file the scenario names (a file that cannot be read is
/// the business of the checks that read it, not of this one).
pub fn warnings(sc: &Scenario, base: &Path) -> Vec<String> {
    let mut out = Vec::new();
    for (key, config) in [
        ("ground.config", &sc.ground.config),
        (
            "track.foundation.ground_config",
            &sc.track.foundation.ground_config,
        ),
    ] {
        let Some(config) = config else { continue };
        let path = base.join(config);
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue;
        };
        if let Ok(file) = groundfile::parse(&text, &path.display().to_string(), &[]) {
            out.extend(mismatches(sc, &file, key));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's scenario and the paper's tunnel in the default ground file are one
    /// tunnel (its ring within 0.5 % of the beam's section); a beam of another area,
    /// modulus or density is warned of, with both keys; a half-space file has no tunnel.
    #[test]
    fn the_paper_tunnel_is_one_tunnel_and_a_changed_beam_is_warned_of() {
        let sc = Scenario::default();
        let file = GroundFile::default();
        assert!(mismatches(&sc, &file, "ground.config").is_empty());
        let mut other = sc.clone();
        other.track.tunnel.area_m2 = 10.0;
        other.track.tunnel.youngs_modulus_gpa = 30.0;
        let w = mismatches(&other, &file, "ground.config");
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(
            w[0].starts_with("warning: track.tunnel.area_m2 = 10:"),
            "{}",
            w[0]
        );
        assert!(
            w[0].contains("tunnel.lining_outer_radius_m = 6.37"),
            "{}",
            w[0]
        );
        assert!(w[0].contains("+53.6 %"), "{}", w[0]);
        assert!(
            w[1].contains("tunnel.lining_youngs_modulus_gpa"),
            "{}",
            w[1]
        );
        let mut half_space = file.clone();
        half_space.model.geometry = GeometryKey::HalfSpace;
        assert!(mismatches(&other, &half_space, "ground.config").is_empty());
    }
}
