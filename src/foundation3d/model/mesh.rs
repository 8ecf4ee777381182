//! The mesh generator of the tunnel cross-section (half model, x >= 0 from the track's
//! centreline; y up from the tunnel's centre).
//!
//! - the lining: a polar grid over the half ring (angle from the invert, phi = 0, to the
//!   crown, phi = pi), `lining` elements through the thickness;
//! - the soil: an O-grid from the lining's outer circle to the block's edges along rays
//!   from the tunnel's centre, graded geometrically; the rays through the block's two
//!   corners are grid lines, so the base, the far side and the ground surface are
//!   straight element edges;
//! - the invert fill: a four-sided Coons patch between the lining's inner arc (phi from
//!   0 to the fill's edge), the fill's flat top and the centreline;
//! - the mat and the slab: rectangular layers on the fill's top, from the centreline to
//!   the slab's edge.
//!
//! Every shared boundary is computed once and reused, so the regions join node to node.

use super::{Component, Material, MeshBuilder, Region, SectionMesh};

/// Geometry and materials of the half cross-section, SI.
#[derive(Clone, Debug)]
pub struct TunnelSection {
    pub lining_outer_radius_m: f64,
    pub lining_thickness_m: f64,
    pub lining: Material,
    /// Fill thickness on the centreline, from the lining's invert to the mat.
    pub fill_thickness_m: f64,
    pub fill: Material,
    pub mat_thickness_m: f64,
    pub mat: Material,
    /// Half the slab's width (the slab spans x from 0 to this).
    pub slab_half_width_m: f64,
    pub slab_thickness_m: f64,
    pub slab: Material,
    pub soil: Material,
    /// Soil above the lining's crown.
    pub cover_m: f64,
    /// From the centreline to the block's far side.
    pub block_half_width_m: f64,
    /// From the lining's outer invert down to the block's base.
    pub depth_below_invert_m: f64,
    pub mesh: MeshControls,
}

/// Element counts of the section mesh at refinement 1; `refinement` multiplies each.
#[derive(Clone, Copy, Debug)]
pub struct MeshControls {
    /// Elements around the half ring (the fill's arc gets at least what it needs).
    pub angular: usize,
    pub lining: usize,
    pub soil_radial: usize,
    /// Ratio of one soil element's radial size to the one before.
    pub soil_growth: f64,
    pub fill_layers: usize,
    pub slab_across: usize,
    pub slab_layers: usize,
    pub mat_layers: usize,
    pub refinement: usize,
}

/// The generated mesh with the places the analysis needs.
#[derive(Clone, Debug)]
pub struct TunnelMesh {
    pub mesh: SectionMesh,
    /// Slab elements along the slab's top (their local edge 6-7-8 is the top).
    pub slab_top: Vec<usize>,
    /// The nodes of the lining.
    pub lining_nodes: Vec<usize>,
    /// Levels (y) of the slab's top, the fill's top and the block's edges.
    pub slab_top_y_m: f64,
    pub fill_top_y_m: f64,
    pub ground_y_m: f64,
    pub base_y_m: f64,
}

/// The geometry cannot be meshed.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("{key} = {}: {why}", crate::format::value_text(&value.to_string()))]
    Geometry {
        key: &'static str,
        value: f64,
        why: String,
    },
}

/// The largest element count (or refinement) a mesh key may give.
pub const MAX_COUNT: usize = 1000;
/// The most elements the cross-section may have (the default has 315; refinement 4,
/// 6.6 minutes and 1.1 GB, about 5 000).
pub const MAX_SECTION_ELEMENTS: usize = 200_000;

fn geo(key: &'static str, value: f64, why: impl Into<String>) -> MeshError {
    MeshError::Geometry {
        key,
        value,
        why: why.into(),
    }
}

/// Angles (with the mid-element angles) of `n` equal elements from a to b.
fn angles(a: f64, b: f64, n: usize, out: &mut Vec<f64>) {
    let start = if out.is_empty() { 0 } else { 1 };
    for i in start..=2 * n {
        out.push(if i == 2 * n {
            b
        } else {
            a + (b - a) * i as f64 / (2 * n) as f64
        });
    }
}

/// Geometric grading on [0, 1] in `n` elements with growth `q`, with mid points.
fn graded(n: usize, q: f64) -> Vec<f64> {
    let ends: Vec<f64> = (0..=n)
        .map(|e| {
            if (q - 1.0).abs() < 1e-12 {
                e as f64 / n as f64
            } else {
                (q.powi(e as i32) - 1.0) / (q.powi(n as i32) - 1.0)
            }
        })
        .collect();
    let mut t = vec![0.0];
    for e in 0..n {
        t.push(0.5 * (ends[e] + ends[e + 1]));
        t.push(if e + 1 == n { 1.0 } else { ends[e + 1] });
    }
    t
}

/// A finite value above zero (NaN is not).
fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

pub fn check(s: &TunnelSection) -> Result<(), MeshError> {
    let ro = s.lining_outer_radius_m;
    let t = s.lining_thickness_m;
    if !positive(ro) {
        return Err(geo("lining.outer_radius_m", ro, "must be > 0"));
    }
    if !(t > 0.0 && t < ro) {
        return Err(geo(
            "lining.thickness_m",
            t,
            format!("must be > 0 and less than the outer radius {ro} m"),
        ));
    }
    let ri = ro - t;
    let hf = s.fill_thickness_m;
    if !(hf > 0.0 && hf < ri) {
        return Err(geo(
            "fill.thickness_m",
            hf,
            format!("must be > 0 (the mat needs a flat bed) and less than the inner radius {ri} m"),
        ));
    }
    let xf = (ri * ri - (ri - hf).powi(2)).sqrt();
    if !(s.slab_half_width_m > 0.0 && s.slab_half_width_m < xf) {
        return Err(geo(
            "slab half width",
            s.slab_half_width_m,
            format!("must be > 0 and less than the fill's half width at its top, {xf:.3} m"),
        ));
    }
    for (k, v) in [
        ("mat.thickness_m", s.mat_thickness_m),
        ("slab thickness", s.slab_thickness_m),
        ("soil.cover_m", s.cover_m),
    ] {
        if !positive(v) {
            return Err(geo(k, v, "must be > 0"));
        }
    }
    if !positive(s.block_half_width_m - ro) {
        return Err(geo(
            "soil.block_half_width_m",
            s.block_half_width_m,
            format!("must be more than the lining's outer radius {ro} m"),
        ));
    }
    if !positive(s.depth_below_invert_m) {
        return Err(geo(
            "soil.depth_below_invert_m",
            s.depth_below_invert_m,
            "must be > 0",
        ));
    }
    let m = &s.mesh;
    for (k, v) in [
        ("mesh.angular_elements", m.angular),
        ("mesh.lining_elements", m.lining),
        ("mesh.soil_radial_elements", m.soil_radial),
        ("mesh.fill_layers", m.fill_layers),
        ("mesh.slab_across", m.slab_across),
        ("mesh.slab_layers", m.slab_layers),
        ("mesh.mat_layers", m.mat_layers),
        ("mesh.refinement", m.refinement),
    ] {
        if v == 0 {
            return Err(geo(k, 0.0, "must be at least 1"));
        }
        if v > MAX_COUNT {
            return Err(geo(k, v as f64, format!("must be at most {MAX_COUNT}")));
        }
    }
    // Elements of the section, about: every ring of the angular grid times the layers
    // through the lining, the soil, the fill, the slab and the mat, at the refinement.
    let layers = m.lining + m.soil_radial + m.fill_layers + m.slab_layers + m.mat_layers;
    let estimate = (m.angular * m.refinement) as f64 * (layers * m.refinement) as f64;
    if estimate > MAX_SECTION_ELEMENTS as f64 {
        return Err(geo(
            "mesh.refinement",
            m.refinement as f64,
            format!(
                "with these element counts gives about {estimate:.0} section elements, more than the {MAX_SECTION_ELEMENTS} allowed"
            ),
        ));
    }
    if !(m.soil_growth >= 1.0 && m.soil_growth <= 2.0) {
        return Err(geo(
            "mesh.soil_growth",
            m.soil_growth,
            "must be from 1 to 2",
        ));
    }
    Ok(())
}

/// Generate the half cross-section mesh, with its boundary conditions: u_x = 0 on the
/// centreline (symmetry) and on the far side (rollers), everything fixed at the base;
/// the ground surface is free.
pub fn generate(s: &TunnelSection) -> Result<TunnelMesh, MeshError> {
    check(s)?;
    let ro = s.lining_outer_radius_m;
    let ground = ro + s.cover_m;
    let base = -(ro + s.depth_below_invert_m);
    let w = s.block_half_width_m;
    let g = AngularGrid::new(s);
    let (nk, sc) = (g.phi.len(), &g.sc);
    let on_circle = |rad: f64, k: usize| [rad * sc[k].0, -rad * sc[k].1];

    let mut mb = MeshBuilder::default();

    // Lining: grid[k][j], j radial from the inner surface.
    let r = s.mesh.refinement;
    let ri = ro - s.lining_thickness_m;
    let nl = s.mesh.lining * r;
    let radii: Vec<f64> = (0..=2 * nl)
        .map(|j| {
            if j == 2 * nl {
                ro
            } else {
                ri + (ro - ri) * j as f64 / (2 * nl) as f64
            }
        })
        .collect();
    let ring: Vec<Vec<[f64; 2]>> = (0..nk)
        .map(|k| radii.iter().map(|&rad| on_circle(rad, k)).collect())
        .collect();
    mb.add_grid(&ring, Region::Lining, s.lining);

    let soil = soil_rays(s, &g, &ring, nl);
    mb.add_grid(&soil, Region::Soil, s.soil);

    let (fill, chord_x, y_fill) = fill_patch(s, &g, &ring);
    mb.add_grid(&fill, Region::Fill, s.fill);

    // Mat and slab on the chord from x = 0 to the slab's edge.
    let nm = s.mesh.mat_layers * r;
    let ns = s.mesh.slab_layers * r;
    let y_mat_top = y_fill + s.mat_thickness_m;
    let y_slab_top = y_mat_top + s.slab_thickness_m;
    let level = |a: f64, b: f64, n: usize, j: usize| {
        if j == 0 {
            a
        } else if j == 2 * n {
            b
        } else {
            a + (b - a) * j as f64 / (2 * n) as f64
        }
    };
    let layer = |ya: f64, yb: f64, n: usize| -> Vec<Vec<[f64; 2]>> {
        chord_x[..=2 * g.a_slab]
            .iter()
            .map(|&x| (0..=2 * n).map(|j| [x, level(ya, yb, n, j)]).collect())
            .collect()
    };
    mb.add_grid(&layer(y_fill, y_mat_top, nm), Region::Mat, s.mat);
    let slab_elems = mb.add_grid(&layer(y_mat_top, y_slab_top, ns), Region::Slab, s.slab);
    let slab_top = slab_elems[slab_elems.len() - g.a_slab..].to_vec();

    let mut mesh = mb.finish();
    mesh.fix_where(&[Component::X], |x, _| x == 0.0 || x == w);
    mesh.fix_where(&[Component::X, Component::Y, Component::Z], |_, y| {
        y == base
    });
    let lining_nodes = mesh.region_nodes(Region::Lining);
    Ok(TunnelMesh {
        mesh,
        slab_top,
        lining_nodes,
        slab_top_y_m: y_slab_top,
        fill_top_y_m: y_fill,
        ground_y_m: ground,
        base_y_m: base,
    })
}

/// The angles of the section's rays from the downward vertical: the fill's edge and
/// the block's two corners on rays of their own, with the element counts across the
/// fill and the slab.
struct AngularGrid {
    phi: Vec<f64>,
    /// (sin, cos) of each angle, the ends exact (the centreline is x = 0 to the bit).
    sc: Vec<(f64, f64)>,
    /// The rays of the fill's edge and of the block's lower and upper corners.
    k_f: usize,
    k_c1: usize,
    k_c2: usize,
    /// Elements across the fill (along the chord) and up its side; across the slab.
    a_fill: usize,
    b_fill: usize,
    a_slab: usize,
}

impl AngularGrid {
    fn new(s: &TunnelSection) -> AngularGrid {
        let r = s.mesh.refinement;
        let ro = s.lining_outer_radius_m;
        let ri = ro - s.lining_thickness_m;
        let ground = ro + s.cover_m;
        let base = -(ro + s.depth_below_invert_m);
        let w = s.block_half_width_m;
        let pi = std::f64::consts::PI;

        // Fill: its top is a chord of the inner circle at phi_f.
        let phi_f = ((ri - s.fill_thickness_m) / ri).acos();
        // Corners of the block seen from the centre, as angles from the downward vertical.
        let phi_c1 = w.atan2(-base);
        let phi_c2 = pi - w.atan2(ground);
        let n_ang = s.mesh.angular * r;
        let per = |span: f64| ((span / pi * n_ang as f64).round() as usize).max(r);
        let b_fill = s.mesh.fill_layers * r;
        let a_slab = s.mesh.slab_across * r;
        let a_fill = per(phi_f).saturating_sub(b_fill).max(a_slab + r);
        // Break points of the angular grid: the fill's edge and the two corner rays, in
        // whatever order the geometry puts them. The fill's arc [0, phi_f] gets its
        // a_fill + b_fill elements shared among the pieces a corner ray may cut it into.
        let mut breaks = vec![0.0, phi_f, phi_c1, phi_c2, pi];
        breaks.sort_by(f64::total_cmp);
        breaks.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        let n_fill = a_fill + b_fill;
        let mut phi = vec![];
        let mut given = 0;
        for w2 in breaks.windows(2) {
            let (a, b) = (w2[0], w2[1]);
            let n = if b <= phi_f + 1e-9 {
                let last = (b - phi_f).abs() < 1e-9;
                let n = if last {
                    n_fill - given
                } else {
                    (((b - a) / phi_f * n_fill as f64).round() as usize)
                        .clamp(1, n_fill - given - 1)
                };
                given += n;
                n
            } else {
                per(b - a)
            };
            angles(a, b, n, &mut phi);
        }
        let index_of = |x: f64| {
            phi.iter()
                .position(|&p| (p - x).abs() < 1e-9)
                .expect("a break point")
        };
        let (k_f, k_c1, k_c2) = (index_of(phi_f), index_of(phi_c1), index_of(phi_c2));
        let nk = phi.len();
        // (sin, cos) with the ends exact, so the centreline is x = 0 to the bit
        let sc: Vec<(f64, f64)> = phi
            .iter()
            .enumerate()
            .map(|(k, &p)| {
                if k == 0 {
                    (0.0, 1.0)
                } else if k == nk - 1 {
                    (0.0, -1.0)
                } else {
                    (p.sin(), p.cos())
                }
            })
            .collect();
        AngularGrid {
            phi,
            sc,
            k_f,
            k_c1,
            k_c2,
            a_fill,
            b_fill,
            a_slab,
        }
    }
}

/// The soil's grid: along each ray from the lining's outer circle (`ring`, `nl` its
/// radial elements) to the block's edge, graded outwards.
fn soil_rays(
    s: &TunnelSection,
    g: &AngularGrid,
    ring: &[Vec<[f64; 2]>],
    nl: usize,
) -> Vec<Vec<[f64; 2]>> {
    let r = s.mesh.refinement;
    let ro = s.lining_outer_radius_m;
    let ground = ro + s.cover_m;
    let base = -(ro + s.depth_below_invert_m);
    let w = s.block_half_width_m;
    let (nk, sc, k_c1, k_c2) = (g.phi.len(), &g.sc, g.k_c1, g.k_c2);
    let t = graded(s.mesh.soil_radial * r, s.mesh.soil_growth);
    (0..nk)
        .map(|k| {
            let c = ring[k][2 * nl];
            let (sn, cs) = sc[k];
            let d = [sn, -cs];
            let edge = if k == k_c1 {
                [w, base]
            } else if k == k_c2 {
                [w, ground]
            } else if k < k_c1 {
                [d[0] * (base / d[1]), base]
            } else if k < k_c2 {
                [w, d[1] * (w / d[0])]
            } else {
                [d[0] * (ground / d[1]), ground]
            };
            t.iter()
                .enumerate()
                .map(|(j, &tj)| {
                    if j == 0 {
                        c
                    } else if j == t.len() - 1 {
                        edge
                    } else {
                        [c[0] + (edge[0] - c[0]) * tj, c[1] + (edge[1] - c[1]) * tj]
                    }
                })
                .collect()
        })
        .collect()
}

/// The fill's grid, a Coons patch inside the lining's inner arc (`ring[k][0]`) below the
/// chord; with the chord's x and its level.
fn fill_patch(
    s: &TunnelSection,
    g: &AngularGrid,
    ring: &[Vec<[f64; 2]>],
) -> (Vec<Vec<[f64; 2]>>, Vec<f64>, f64) {
    let (k_f, a_fill, b_fill, a_slab) = (g.k_f, g.a_fill, g.b_fill, g.a_slab);
    // Fill: Coons patch. bottom = inner arc 0..=2a, right = inner arc 2a..=2a+2b,
    // top = chord, left = centreline.
    let inner: Vec<[f64; 2]> = (0..=k_f).map(|k| ring[k][0]).collect();
    let (ia, ib) = (2 * a_fill, 2 * b_fill);
    let p11 = inner[ia + ib];
    let y_fill = p11[1];
    let x_fill = p11[0];
    let chord_x: Vec<f64> = {
        let mut v = vec![];
        let (bs, xs) = (s.slab_half_width_m, x_fill);
        for i in 0..=2 * a_slab {
            v.push(if i == 2 * a_slab {
                bs
            } else {
                bs * i as f64 / (2 * a_slab) as f64
            });
        }
        let rest = a_fill - a_slab;
        for i in 1..=2 * rest {
            v.push(if i == 2 * rest {
                xs
            } else {
                bs + (xs - bs) * i as f64 / (2 * rest) as f64
            });
        }
        v
    };
    let bottom: Vec<[f64; 2]> = inner[..=ia].to_vec();
    let right: Vec<[f64; 2]> = inner[ia..=ia + ib].to_vec();
    let top: Vec<[f64; 2]> = chord_x.iter().map(|&x| [x, y_fill]).collect();
    let y0 = inner[0][1];
    let left: Vec<[f64; 2]> = (0..=ib)
        .map(|j| {
            if j == 0 {
                inner[0]
            } else if j == ib {
                top[0]
            } else {
                [0.0, y0 + (y_fill - y0) * j as f64 / ib as f64]
            }
        })
        .collect();
    let (p00, p10, p01) = (bottom[0], bottom[ia], top[0]);
    let fill: Vec<Vec<[f64; 2]>> = (0..=ia)
        .map(|i| {
            (0..=ib)
                .map(|j| {
                    if j == 0 {
                        bottom[i]
                    } else if j == ib {
                        top[i]
                    } else if i == 0 {
                        left[j]
                    } else if i == ia {
                        right[j]
                    } else {
                        let (u, v) = (i as f64 / ia as f64, j as f64 / ib as f64);
                        let mut p = [0.0; 2];
                        for c in 0..2 {
                            p[c] = (1.0 - v) * bottom[i][c]
                                + v * top[i][c]
                                + (1.0 - u) * left[j][c]
                                + u * right[j][c]
                                - ((1.0 - u) * (1.0 - v) * p00[c]
                                    + u * (1.0 - v) * p10[c]
                                    + (1.0 - u) * v * p01[c]
                                    + u * v * p11[c]);
                        }
                        p
                    }
                })
                .collect()
        })
        .collect();
    (fill, chord_x, y_fill)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foundation3d::model::element::{shape_at, GAUSS3};

    pub fn reference() -> TunnelSection {
        let concrete = |e_gpa: f64| Material {
            youngs_modulus_pa: e_gpa * 1e9,
            poisson_ratio: 0.2,
        };
        TunnelSection {
            lining_outer_radius_m: 6.37,
            lining_thickness_m: 0.334,
            lining: concrete(34.5),
            fill_thickness_m: 1.0,
            fill: concrete(30.0),
            mat_thickness_m: 0.03,
            mat: Material {
                youngs_modulus_pa: 1.2e6,
                poisson_ratio: 0.0,
            },
            slab_half_width_m: 1.2,
            slab_thickness_m: 0.19,
            slab: concrete(36.0),
            soil: Material {
                youngs_modulus_pa: 60e6,
                poisson_ratio: 0.35,
            },
            cover_m: 10.0,
            block_half_width_m: 40.0,
            depth_below_invert_m: 30.0,
            mesh: MeshControls {
                angular: 24,
                lining: 1,
                soil_radial: 10,
                soil_growth: 1.25,
                fill_layers: 2,
                slab_across: 4,
                slab_layers: 1,
                mat_layers: 1,
                refinement: 1,
            },
        }
    }

    #[test]
    fn the_regions_fill_their_areas_and_no_element_folds() {
        // the reference at two refinements, and a deep block whose corner ray cuts the
        // fill's arc (the corner's angle below the fill's edge)
        for (refinement, depth) in [(1, 30.0), (2, 30.0), (1, 70.0)] {
            let mut s = reference();
            s.mesh.refinement = refinement;
            s.depth_below_invert_m = depth;
            let m = generate(&s).unwrap();
            let mut area = std::collections::HashMap::new();
            for e in 0..m.mesh.elements.len() {
                let xy = m.mesh.element_xy(e);
                let mut a = 0.0;
                for &(xi, wx) in &GAUSS3 {
                    for &(eta, wy) in &GAUSS3 {
                        let sa = shape_at(&xy, xi, eta).unwrap();
                        a += wx * wy * sa.det;
                    }
                }
                // each element's orientation is that of its region's grid: one sign
                *area.entry(m.mesh.elements[e].region).or_insert(0.0) += a;
            }
            let ro = s.lining_outer_radius_m;
            let ri = ro - s.lining_thickness_m;
            let pi = std::f64::consts::PI;
            let ring = 0.5 * pi * (ro * ro - ri * ri);
            let block = s.block_half_width_m * (m.ground_y_m - m.base_y_m) - 0.5 * pi * ro * ro;
            let phi = ((ri - s.fill_thickness_m) / ri).acos();
            let segment = 0.5 * ri * ri * (phi - phi.sin() * phi.cos());
            let rel = |r: Region, exact: f64| area[&r].abs() / exact - 1.0;
            // quadratic elements on circular arcs: the area error is of order (h/R)^4
            assert!(
                rel(Region::Lining, ring).abs() < 1e-5,
                "{}",
                rel(Region::Lining, ring)
            );
            assert!(
                rel(Region::Soil, block).abs() < 1e-5,
                "{}",
                rel(Region::Soil, block)
            );
            assert!(
                rel(Region::Fill, segment).abs() < 1e-4,
                "{}",
                rel(Region::Fill, segment)
            );
            assert!(rel(Region::Slab, 1.2 * 0.19).abs() < 1e-12);
            assert!(rel(Region::Mat, 1.2 * 0.03).abs() < 1e-12);
            // every element: the Jacobian keeps one sign at all Gauss points (checked
            // by the element) and the nodes are shared: no duplicate coordinates
            let mut seen = std::collections::HashSet::new();
            for p in &m.mesh.nodes {
                assert!(seen.insert(((p[0] * 1e6).round() as i64, (p[1] * 1e6).round() as i64)));
            }
            for e in 0..m.mesh.elements.len() {
                let mat = m.mesh.elements[e].material;
                crate::foundation3d::model::element::Q9Matrices::new(&m.mesh.element_xy(e), &mat)
                    .unwrap();
            }
        }
    }
}
