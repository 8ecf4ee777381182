//! The cross-section of the 2.5D tunnel–ground model: the tunnel of
//! `calibrate-foundation` (its mesh generator and nine-node elements) in a layered
//! ground, surrounded by perfectly matched layers (PML), meshed for one frequency.
//!
//! Half model on the track's centreline plane, as the 3D foundation model: x across the
//! track (x ≥ 0), y up with the ground surface at y = 0 (the full space has no surface
//! and its source at the origin), z along the track. The loads are symmetric about the
//! centreline plane, where u_x = 0.
//!
//! The mesh is built per frequency so that every element is at most a given fraction
//! of the shortest shear wavelength (docs/ground.md):
//! - the tunnel and a soil annulus out to a square box `near_field_m` beyond the
//!   lining: the generator's O-grid (lining, invert fill, mat, slab, soil);
//! - structured grids above the box (to the surface), below it and to its side, whose
//!   edges take the box's edge nodes, so every region joins node to node;
//! - the PML: further columns beyond the far side and rows below the base (and above
//!   the top for the full space), whose elements integrate in stretched coordinates
//!   ([`Pml`]); the PML's outer edges are fixed.
//!
//! The soil's layers are horizontal; an element takes the layer of its centre, so an
//! interface is resolved to an element (at most a sixth of a wavelength by default).

use super::material::Solid;
use crate::foundation3d::model::mesh::{self as cmesh, MeshControls, TunnelSection};
use crate::foundation3d::model::{Material, MeshBuilder, Region};

/// A horizontal soil layer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layer {
    pub thickness_m: f64,
    pub solid: Solid,
}

/// The ground: layers from the surface down, over a homogeneous half-space (which
/// also fills the full space of the benchmark).
#[derive(Clone, Debug, PartialEq)]
pub struct Ground {
    pub layers: Vec<Layer>,
    pub halfspace: Solid,
}

impl Ground {
    /// The medium index (layers first, then the half-space) at a depth below the surface.
    pub fn medium_at_depth(&self, depth_m: f64) -> usize {
        let mut top = 0.0;
        for (i, l) in self.layers.iter().enumerate() {
            if depth_m < top + l.thickness_m {
                return i;
            }
            top += l.thickness_m;
        }
        self.layers.len()
    }

    pub fn solids(&self) -> impl Iterator<Item = &Solid> {
        self.layers
            .iter()
            .map(|l| &l.solid)
            .chain(std::iter::once(&self.halfspace))
    }

    /// The slowest shear speed of the ground (real part), m/s.
    pub fn slowest_shear_speed(&self) -> f64 {
        self.solids()
            .map(|s| s.shear_speed().re)
            .fold(f64::INFINITY, f64::min)
    }

    /// The fastest compression speed of the ground (real part), m/s.
    pub fn fastest_compression_speed(&self) -> f64 {
        self.solids()
            .map(|s| s.compression_speed().re)
            .fold(0.0, f64::max)
    }
}

/// The tunnel: the geometry of `calibrate-foundation`'s section, every body a damped solid.
#[derive(Clone, Debug, PartialEq)]
pub struct Tunnel {
    pub lining_outer_radius_m: f64,
    pub lining_thickness_m: f64,
    pub lining: Solid,
    pub fill_thickness_m: f64,
    pub fill: Solid,
    pub mat_thickness_m: f64,
    pub mat: Solid,
    pub slab_half_width_m: f64,
    pub slab_thickness_m: f64,
    pub slab: Solid,
    /// Soil above the lining's crown.
    pub cover_m: f64,
    /// The O-grid's square box around the lining: this far beyond its outer radius.
    pub near_field_m: f64,
}

/// What is in the ground.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// No surface, no tunnel: the ground's half-space everywhere, the source at the origin.
    FullSpace,
    /// The ground with its surface at y = 0 and no tunnel.
    HalfSpace,
    /// The ground with the tunnel.
    Tunnel(Tunnel),
    /// The tunnel in the ground's half-space everywhere, no surface: `cover_m` of soil
    /// above the crown and then the PML (the benchmark of the ring's impedance against
    /// the closed form of a rigid cylinder in a full space).
    TunnelFullSpace(Tunnel),
}

impl Geometry {
    /// The tunnel, if the geometry has one.
    pub fn tunnel(&self) -> Option<&Tunnel> {
        match self {
            Geometry::Tunnel(t) | Geometry::TunnelFullSpace(t) => Some(t),
            _ => None,
        }
    }

    /// Whether the ground has no surface (PML above as well as below).
    pub fn full_space(&self) -> bool {
        matches!(self, Geometry::FullSpace | Geometry::TunnelFullSpace(_))
    }
}

/// The PML: stretched coordinates x̃ = ∫ s dx with s = 1 − i α t², t the depth into the
/// layer as a fraction of its thickness, and α = 3 N / (k L) for the longest wave
/// (k = ω / the fastest compression speed), so that every wave that enters normally
/// loses at least N nepers on its way to the fixed outer edge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pml {
    /// Where the PML begins beyond the far side (x) and its thickness.
    pub x_start_m: f64,
    pub thickness_m: f64,
    /// Where the PML begins below the base (y), and above the top (full space only).
    pub y_low_start_m: f64,
    pub y_high_start_m: Option<f64>,
    /// α of the stretch (dimensionless), for this frequency.
    pub alpha: f64,
}

impl Pml {
    /// The stretch factors (s_x, s_y) at a point.
    pub fn stretch(&self, x: f64, y: f64) -> (num_complex::Complex64, num_complex::Complex64) {
        let s = |t: f64| {
            if t <= 0.0 {
                num_complex::Complex64::new(1.0, 0.0)
            } else {
                let t = t.min(1.0);
                num_complex::Complex64::new(1.0, -self.alpha * t * t)
            }
        };
        let tx = (x - self.x_start_m) / self.thickness_m;
        let ty_low = (self.y_low_start_m - y) / self.thickness_m;
        let ty_high = self
            .y_high_start_m
            .map_or(-1.0, |y0| (y - y0) / self.thickness_m);
        (s(tx), s(ty_low.max(ty_high)))
    }

    /// Whether a point lies in the PML.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x > self.x_start_m + 1e-9
            || y < self.y_low_start_m - 1e-9
            || self.y_high_start_m.is_some_and(|y0| y > y0 + 1e-9)
    }
}

/// Sizes of one frequency's mesh, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sizing {
    /// The largest element edge in the soil.
    pub element_m: f64,
    /// The PML's thickness and its elements through it.
    pub pml_thickness_m: f64,
    pub pml_elements: usize,
    /// The PML's α for this frequency.
    pub pml_alpha: f64,
}

/// The physical domain: from the centreline to the far side, and from the surface (or
/// for the full space, from the source) down to the base, before the PML.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    pub half_width_m: f64,
    pub depth_m: f64,
}

/// One element of the ground mesh.
#[derive(Clone, Copy, Debug)]
pub struct GroundElement {
    pub nodes: [usize; 9],
    pub medium: usize,
}

/// Where the source and the tunnel's named points are, once meshed.
#[derive(Clone, Copy, Debug, Default)]
pub struct Landmarks {
    /// The slab's top on the centreline, and at its edge.
    pub slab_top_y_m: f64,
    /// The lining's inner surface at the invert, the crown, and the outer radius and
    /// centre of the lining.
    pub lining_inner_invert_y_m: f64,
    pub lining_inner_crown_y_m: f64,
    pub tunnel_centre_y_m: f64,
    pub lining_outer_radius_m: f64,
    pub lining_inner_radius_m: f64,
    /// The first of the tunnel's media (lining, fill, mat, slab) in `GroundMesh::media`.
    pub first_tunnel_medium: usize,
}

/// The mesh of one frequency.
#[derive(Clone, Debug)]
pub struct GroundMesh {
    pub nodes: Vec<[f64; 2]>,
    pub elements: Vec<GroundElement>,
    /// The media: the ground's (layers, half-space), then the tunnel's bodies.
    pub media: Vec<Solid>,
    pub media_names: Vec<String>,
    pub pml: Pml,
    /// Components held at zero: (node, component 0 = x, 1 = y, 2 = z).
    pub fixed: Vec<(usize, u8)>,
    /// Nodes whose vertical components are one shared unknown (the rigid ring of
    /// [`rigid_ring`]); empty otherwise.
    pub tied: Vec<usize>,
    pub sizing: Sizing,
    pub landmarks: Option<Landmarks>,
}

/// Element counts and sizes chosen for a frequency.
pub fn sizing(
    ground: &Ground,
    frequency_hz: f64,
    elements_per_wavelength: f64,
    max_element_m: f64,
    pml_wavelengths: f64,
    pml_nepers: f64,
) -> Sizing {
    let lambda_s = ground.slowest_shear_speed() / frequency_hz;
    let element_m = (lambda_s / elements_per_wavelength).min(max_element_m);
    let pml_thickness_m = pml_wavelengths * lambda_s;
    // At least six elements through the PML, none longer than the wavelength allows
    // (the soil's elements may be smaller, for the geometry, at low frequencies).
    let pml_elements =
        ((pml_thickness_m * elements_per_wavelength / lambda_s).ceil() as usize).max(6);
    let k = 2.0 * std::f64::consts::PI * frequency_hz / ground.fastest_compression_speed();
    let pml_alpha = 3.0 * pml_nepers / (k * pml_thickness_m);
    Sizing {
        element_m,
        pml_thickness_m,
        pml_elements,
        pml_alpha,
    }
}

/// `n` equal steps from a to b with the mid points (2 n + 1 values), the ends exact.
fn steps(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..=2 * n)
        .map(|i| {
            if i == 0 {
                a
            } else if i == 2 * n {
                b
            } else {
                a + (b - a) * i as f64 / (2 * n) as f64
            }
        })
        .collect()
}

/// The PML's element ends from `a` (the physical domain's edge) to `b`, with their mid
/// points: `n` equal elements, unless they would be more than twice the soil's
/// element `h`; then elements graded geometrically from `h` at `a` (growth at most
/// 1.3, at least `n` of them), so that the slowly decaying near fields of low
/// frequencies (which reach some 1/ξ into the layer) are resolved where they are.
fn pml_steps(a: f64, b: f64, n: usize, h: f64) -> Vec<f64> {
    let len = (b - a).abs();
    if len / n as f64 <= 2.0 * h {
        return steps(a, b, n);
    }
    // the fewest elements m >= n whose growth r solving h (r^m − 1)/(r − 1) = len is <= 1.3
    let sum = |r: f64, m: usize| h * (r.powi(m as i32) - 1.0) / (r - 1.0);
    let mut m = n;
    while sum(1.3, m) < len {
        m += 1;
    }
    let (mut lo, mut hi) = (1.0 + 1e-12, 1.3);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if sum(mid, m) < len {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let r = 0.5 * (lo + hi);
    let dir = (b - a).signum();
    let mut ends = vec![0.0];
    let mut size = h;
    for _ in 0..m {
        let last = *ends.last().unwrap();
        ends.push(last + size);
        size *= r;
    }
    let scale = len / ends[m];
    let mut out = Vec::with_capacity(2 * m + 1);
    for i in 0..m {
        out.push(a + dir * ends[i] * scale);
        out.push(a + dir * 0.5 * (ends[i] + ends[i + 1]) * scale);
    }
    out.push(b);
    out
}

/// Append `more` to `v`, whose last value is `more`'s first.
fn extend(v: &mut Vec<f64>, more: &[f64]) {
    if let Some(&last) = v.last() {
        debug_assert_eq!(last, more[0]);
        v.extend_from_slice(&more[1..]);
    } else {
        v.extend_from_slice(more);
    }
}

/// Elements of at most `h` over a length.
fn count(length: f64, h: f64) -> usize {
    ((length / h - 1e-9).ceil() as usize).max(1)
}

/// A tensor grid of points over the given columns and rows.
fn grid(cols: &[f64], rows: &[f64]) -> Vec<Vec<[f64; 2]>> {
    cols.iter()
        .map(|&x| rows.iter().map(|&y| [x, y]).collect())
        .collect()
}

struct Builder {
    mb: MeshBuilder,
    elements: Vec<GroundElement>,
}

impl Builder {
    /// Add the elements of a grid of (2 na + 1) x (2 nb + 1) points, `g[i][j]`, each
    /// taking its medium from `medium(x, y)` at its centre node.
    fn add(&mut self, g: &[Vec<[f64; 2]>], medium: &dyn Fn(f64, f64) -> usize) {
        let (ni, nj) = (g.len(), g[0].len());
        debug_assert!(ni % 2 == 1 && nj % 2 == 1 && ni >= 3 && nj >= 3);
        let ids: Vec<Vec<usize>> = g
            .iter()
            .map(|col| col.iter().map(|&p| self.mb.node(p)).collect())
            .collect();
        for bb in 0..(nj - 1) / 2 {
            for a in 0..(ni - 1) / 2 {
                let mut nodes = [0; 9];
                for j in 0..3 {
                    for i in 0..3 {
                        nodes[3 * j + i] = ids[2 * a + i][2 * bb + j];
                    }
                }
                let c = g[2 * a + 1][2 * bb + 1];
                self.elements.push(GroundElement {
                    nodes,
                    medium: medium(c[0], c[1]),
                });
            }
        }
    }
}

/// The fixed components: u_x on the centreline plane (the loads' symmetry), every
/// component on the PML's outer edges (the far side, the base, the top of the full
/// space).
fn boundary(nodes: &[[f64; 2]], x_end: f64, y_bottom: f64, y_top: Option<f64>) -> Vec<(usize, u8)> {
    let mut fixed = vec![];
    for (i, p) in nodes.iter().enumerate() {
        if p[0] == 0.0 {
            fixed.push((i, 0u8));
        }
        if p[0] == x_end || p[1] == y_bottom || y_top == Some(p[1]) {
            fixed.extend([(i, 0u8), (i, 1), (i, 2)]);
        }
    }
    fixed.sort_unstable();
    fixed.dedup();
    fixed
}

/// The mesh of the ground (and tunnel) for one frequency's sizes.
pub fn build(
    geometry: &Geometry,
    ground: &Ground,
    domain: Domain,
    z: Sizing,
) -> Result<GroundMesh, cmesh::MeshError> {
    let h = z.element_m;
    let lp = z.pml_thickness_m;
    let np = z.pml_elements;
    let w_far = domain.half_width_m;
    let mut media: Vec<Solid> = ground.solids().copied().collect();
    let mut names: Vec<String> = (0..ground.layers.len())
        .map(|i| format!("layer {}", i + 1))
        .chain(std::iter::once("half-space".to_string()))
        .collect();
    let soil_at = |_x: f64, y: f64| ground.medium_at_depth(-y);
    let full = geometry.full_space();
    let (y_low, y_high) = match geometry {
        Geometry::FullSpace => (-domain.depth_m, Some(domain.depth_m)),
        Geometry::TunnelFullSpace(_) => (-domain.depth_m, Some(0.0)),
        _ => (-domain.depth_m, None),
    };
    let halfspace = ground.layers.len();
    let medium_soil = |x: f64, y: f64| if full { halfspace } else { soil_at(x, y) };
    let mut b = Builder {
        mb: MeshBuilder::default(),
        elements: vec![],
    };
    // columns beyond the far side, rows below the base and above the top: the PML
    let pml_cols = pml_steps(w_far, w_far + lp, np, h);
    let mut pml_low = pml_steps(y_low, y_low - lp, np, h);
    pml_low.reverse();
    let mut landmarks = None;
    let (cols, rows);
    match geometry {
        Geometry::FullSpace | Geometry::HalfSpace => {
            let mut c = steps(0.0, w_far, count(w_far, h));
            extend(&mut c, &pml_cols);
            let mut r = pml_low.clone();
            if full {
                // a row through the source at y = 0
                extend(&mut r, &steps(y_low, 0.0, count(-y_low, h)));
                let top = y_high.unwrap();
                extend(&mut r, &steps(0.0, top, count(top, h)));
                extend(&mut r, &pml_steps(top, top + lp, np, h));
            } else {
                extend(&mut r, &steps(y_low, 0.0, count(-y_low, h)));
            }
            cols = c;
            rows = r;
            b.add(&grid(&cols, &rows), &medium_soil);
        }
        Geometry::Tunnel(t) | Geometry::TunnelFullSpace(t) => {
            let pml_high = full.then(|| pml_steps(0.0, lp, np, h));
            let (c, r, lm) = tunnel_regions(
                &mut b,
                t,
                ground,
                &mut media,
                &mut names,
                domain,
                &z,
                (&pml_cols, &pml_low, pml_high.as_deref()),
            )?;
            landmarks = Some(lm);
            cols = c;
            rows = r;
        }
    }
    let nodes = b.mb.finish().nodes;
    let fixed = boundary(
        &nodes,
        *cols.last().unwrap(),
        rows[0],
        full.then(|| *rows.last().unwrap()),
    );
    Ok(GroundMesh {
        nodes,
        elements: b.elements,
        media,
        media_names: names,
        pml: Pml {
            x_start_m: w_far,
            thickness_m: lp,
            y_low_start_m: y_low,
            y_high_start_m: y_high,
            alpha: z.pml_alpha,
        },
        fixed,
        tied: vec![],
        sizing: z,
        landmarks,
    })
}

/// The soil alone around a rigid ring: the mesh of a tunnel with the tunnel's bodies
/// (lining, fill, mat, slab) taken out, and the soil's nodes on the lining's outer
/// surface moving together vertically (one shared unknown, `tied`), with no across or
/// along-track motion (a rigid cross-section, bonded to the soil). The force on that
/// unknown per its displacement is the soil's impedance to the tunnel moving as a rigid
/// body, what the 2D model's foundation spring and dashpot stand for. None without a
/// tunnel.
pub fn rigid_ring(mesh: &GroundMesh) -> Option<GroundMesh> {
    let first = mesh.landmarks?.first_tunnel_medium;
    let mut used_soil = vec![false; mesh.nodes.len()];
    let mut used_tunnel = vec![false; mesh.nodes.len()];
    for el in &mesh.elements {
        let used = if el.medium >= first {
            &mut used_tunnel
        } else {
            &mut used_soil
        };
        for &n in &el.nodes {
            used[n] = true;
        }
    }
    let mut fixed = mesh.fixed.clone();
    let mut tied = vec![];
    for n in 0..mesh.nodes.len() {
        match (used_soil[n], used_tunnel[n]) {
            (false, _) => fixed.extend([(n, 0u8), (n, 1), (n, 2)]),
            (true, true) => {
                fixed.extend([(n, 0u8), (n, 2)]);
                tied.push(n);
            }
            _ => {}
        }
    }
    fixed.sort_unstable();
    fixed.dedup();
    Some(GroundMesh {
        elements: mesh
            .elements
            .iter()
            .filter(|e| e.medium < first)
            .copied()
            .collect(),
        fixed,
        tied,
        ..mesh.clone()
    })
}

/// The tunnel and the ground without the track: the mesh of a tunnel with the mat and
/// the slab taken out (the media after the lining and the fill), their nodes that no
/// other body holds fixed. The receivers' transfer functions start here, at the fill's
/// top, because the 2D model's track (slab, mat) gives the forces on it: the track kept
/// in both models would be counted twice. None without a tunnel.
pub fn without_track(mesh: &GroundMesh) -> Option<GroundMesh> {
    let first_track = mesh.landmarks?.first_tunnel_medium + 2;
    let keep = |e: &GroundElement| e.medium < first_track;
    let mut used = vec![false; mesh.nodes.len()];
    for el in mesh.elements.iter().filter(|e| keep(e)) {
        for &n in &el.nodes {
            used[n] = true;
        }
    }
    let mut fixed = mesh.fixed.clone();
    for (n, _) in used.iter().enumerate().filter(|(_, u)| !**u) {
        fixed.extend([(n, 0u8), (n, 1), (n, 2)]);
    }
    fixed.sort_unstable();
    fixed.dedup();
    Some(GroundMesh {
        elements: mesh.elements.iter().filter(|e| keep(e)).copied().collect(),
        fixed,
        ..mesh.clone()
    })
}

/// The tunnel's regions: the generator's O-grid box (lining, fill, mat, slab, soil),
/// the structured soil above and below it and the strip beside it to the far side and
/// the PML. Returns the strip's columns and rows (the mesh's outer lines) and where
/// the tunnel's points are.
#[allow(clippy::too_many_arguments)]
fn tunnel_regions(
    b: &mut Builder,
    t: &Tunnel,
    ground: &Ground,
    media: &mut Vec<Solid>,
    names: &mut Vec<String>,
    domain: Domain,
    z: &Sizing,
    pml: (&[f64], &[f64], Option<&[f64]>),
) -> Result<(Vec<f64>, Vec<f64>, Landmarks), cmesh::MeshError> {
    let h = z.element_m;
    let (pml_cols, pml_low, pml_high) = pml;
    let w_far = domain.half_width_m;
    let y_low = -domain.depth_m;
    let soil_at = |_x: f64, y: f64| ground.medium_at_depth(-y);
    let medium_soil = soil_at;
    let ro = t.lining_outer_radius_m;
    let ri = ro - t.lining_thickness_m;
    let m = t.near_field_m;
    let wb = ro + m;
    // The O-grid's corner spacing is about 2 wb dφ; its rays at most
    // (√2 wb − ro) long.
    let angular = ((std::f64::consts::PI * 2.0 * wb / h).ceil() as usize).max(24);
    let radial = count(std::f64::consts::SQRT_2 * wb - ro, h);
    let mat = |s: &Solid| Material {
        youngs_modulus_pa: s.youngs_modulus_pa,
        poisson_ratio: s.poisson_ratio,
    };
    let centre_soil = media[soil_at(0.0, -(t.cover_m + ro))];
    let sec = TunnelSection {
        lining_outer_radius_m: ro,
        lining_thickness_m: t.lining_thickness_m,
        lining: mat(&t.lining),
        fill_thickness_m: t.fill_thickness_m,
        fill: mat(&t.fill),
        mat_thickness_m: t.mat_thickness_m,
        mat: mat(&t.mat),
        slab_half_width_m: t.slab_half_width_m,
        slab_thickness_m: t.slab_thickness_m,
        slab: mat(&t.slab),
        soil: mat(&centre_soil),
        cover_m: m,
        block_half_width_m: wb,
        depth_below_invert_m: m,
        mesh: MeshControls {
            angular,
            lining: 1,
            soil_radial: radial,
            soil_growth: 1.0,
            fill_layers: count(t.fill_thickness_m, h).max(2),
            slab_across: count(t.slab_half_width_m, h).max(4),
            slab_layers: 1,
            mat_layers: 1,
            refinement: 1,
        },
    };
    let tm = cmesh::generate(&sec)?;
    // the tunnel's centre at y = -(cover + ro): shift so the surface is y = 0
    let yc = -(t.cover_m + ro);
    let shifted: Vec<[f64; 2]> = tm.mesh.nodes.iter().map(|p| [p[0], p[1] + yc]).collect();
    let base_of = |r: Region| match r {
        Region::Lining => 0,
        Region::Fill => 1,
        Region::Mat => 2,
        Region::Slab => 3,
        Region::Soil => 4,
    };
    let first_tunnel = media.len();
    media.extend([t.lining, t.fill, t.mat, t.slab]);
    names.extend(["lining", "fill", "mat", "slab"].map(String::from));
    for e in &tm.mesh.elements {
        let mut nodes = [0; 9];
        for (a, &n) in e.nodes.iter().enumerate() {
            nodes[a] = b.mb.node(shifted[n]);
        }
        let c = shifted[e.nodes[4]];
        let medium = match base_of(e.region) {
            4 => soil_at(c[0], c[1]),
            k => first_tunnel + k,
        };
        b.elements.push(GroundElement { nodes, medium });
    }
    // the box's edges as the shifted nodes have them (yc + (ro + m) need not round to
    // the same double as the generator's edge shifted by yc)
    let (x_box, y_top, y_base) = shifted
        .iter()
        .fold((f64::MIN, f64::MIN, f64::MAX), |(x, t, b), p| {
            (x.max(p[0]), t.max(p[1]), b.min(p[1]))
        });
    let on = |pred: &dyn Fn([f64; 2]) -> bool, by: usize| {
        let mut v: Vec<[f64; 2]> = shifted.iter().copied().filter(|p| pred(*p)).collect();
        v.sort_by(|a, b| a[by].total_cmp(&b[by]));
        v.dedup();
        v
    };
    let side = on(&|p| p[0] == x_box, 1);
    let top = on(&|p| p[1] == y_top, 0);
    let base = on(&|p| p[1] == y_base, 0);
    let side_y: Vec<f64> = side.iter().map(|p| p[1]).collect();
    let top_x: Vec<f64> = top.iter().map(|p| p[0]).collect();
    let base_x: Vec<f64> = base.iter().map(|p| p[0]).collect();
    if -y_top <= 0.0 || y_base <= y_low {
        return Err(cmesh::MeshError::Geometry {
            key: "tunnel.near_field_m",
            value: m,
            why: format!(
                "the box around the lining ({} m beyond it) must lie below the surface and above the domain's base at {} m depth",
                m, domain.depth_m
            ),
        });
    }
    let mut above = steps(y_top, 0.0, count(-y_top, h));
    if let Some(p) = pml_high {
        extend(&mut above, p);
    }
    let below = {
        let mut r = pml_low.to_vec();
        extend(&mut r, &steps(y_low, y_base, count(y_base - y_low, h)));
        r
    };
    // above and below the box
    b.add(&grid(&top_x, &above), &medium_soil);
    b.add(&grid(&base_x, &below), &medium_soil);
    // the strip beside, full height
    let mut r = below.clone();
    extend(&mut r, &side_y);
    extend(&mut r, &above);
    let mut c = steps(x_box, w_far, count(w_far - x_box, h));
    extend(&mut c, pml_cols);
    if w_far <= x_box {
        return Err(cmesh::MeshError::Geometry {
            key: "domain.half_width_m",
            value: w_far,
            why: format!("must exceed the box around the lining, {x_box} m"),
        });
    }
    b.add(&grid(&c, &r), &medium_soil);
    let landmarks = Landmarks {
        slab_top_y_m: tm.slab_top_y_m + yc,
        lining_inner_invert_y_m: yc - ri,
        lining_inner_crown_y_m: yc + ri,
        tunnel_centre_y_m: yc,
        lining_outer_radius_m: ro,
        lining_inner_radius_m: ri,
        first_tunnel_medium: first_tunnel,
    };
    Ok((c, r, landmarks))
}
