//! The slab track–tunnel model: three beams (rail, slab, tunnel) on shared nodes —
//! Euler–Bernoulli, or for the rail optionally Timoshenko (`section`) — discrete fasteners between rail and slab, a zoned continuous mat
//! between slab and tunnel, and a Winkler foundation under the tunnel.
//!
//! DOF layout (node-interleaved, so the matrices are banded with half-bandwidth 9):
//! node i carries `[rail w, rail theta, slab w, slab theta, tunnel w, tunnel theta]` at
//! `6 i + 0 .. 6 i + 5`. Displacements are positive downward, theta = dw/dx.
//!
//! End conditions: all three beams have free ends (the rail rests on its fasteners, the
//! slab on the mat, the tunnel on its foundation); the model is made long enough that
//! the evaluation window does not see the ends (see docs/model.md).

pub mod beam;
pub mod fastener;
pub mod foundation;
pub mod mat;

pub mod pattern;
pub mod section;
pub mod timoshenko;
use pattern::{Entry, SymPattern};

pub use foundation::Winkler;
pub use mat::MatZone;
pub use section::{BeamSection, Shear};

pub const DOF_PER_NODE: usize = 6;
pub const RAIL: usize = 0;
pub const SLAB: usize = 2;
pub const TUNNEL: usize = 4;

/// The uniform mesh of the track: node spacing and number of nodes, with the geometry
/// that needs nothing else (a small copy, for recorders that run apart from the model).
#[derive(Clone, Copy, Debug)]
pub struct Mesh {
    pub h: f64,
    pub n_nodes: usize,
}

impl Mesh {
    /// The element containing x and the local coordinate xi in [0, 1].
    pub fn locate(&self, x: f64) -> (usize, f64) {
        let ne = self.n_nodes - 1;
        let e = ((x / self.h).floor().max(0.0) as usize).min(ne - 1);
        let xi = (x - e as f64 * self.h) / self.h;
        (e, xi.clamp(0.0, 1.0))
    }

    /// The four DOFs of element `e` of the beam at offset `off` (RAIL, SLAB, TUNNEL).
    #[inline]
    pub fn beam_dofs(e: usize, off: usize) -> [usize; 4] {
        let i = e * DOF_PER_NODE + off;
        [i, i + 1, i + DOF_PER_NODE, i + DOF_PER_NODE + 1]
    }

    #[inline]
    pub fn beam_values(u: &[f64], e: usize, off: usize) -> [f64; 4] {
        Self::beam_dofs(e, off).map(|i| u[i])
    }

    /// Sagging moment at node `i` of the beam at offset `off` with section `sec`,
    /// averaged over the adjacent elements (each from its element's interpolation).
    pub fn nodal_moment(&self, sec: &BeamSection, u: &[f64], i: usize, off: usize) -> f64 {
        let ne = self.n_nodes - 1;
        let mut s = 0.0;
        let mut cnt = 0.0;
        if i > 0 {
            s += sec.moment(self.h, 1.0, &Self::beam_values(u, i - 1, off));
            cnt += 1.0;
        }
        if i < ne {
            s += sec.moment(self.h, 0.0, &Self::beam_values(u, i, off));
            cnt += 1.0;
        }
        s / cnt
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FastenerModel {
    /// A spring-damper at every fastener position.
    Discrete,
    /// The fastener stiffness spread uniformly along the rail (k / spacing per metre).
    Smeared,
}

#[derive(Clone, Debug)]
pub struct FastenerSpec {
    pub spacing_m: f64,
    /// Position of the first fastener from the start of the model.
    pub first_m: f64,
    pub stiffness_n_per_m: f64,
    pub damping_n_s_per_m: f64,
    pub model: FastenerModel,
}

/// Plain SI description of a track model, built from a scenario (or directly in tests).
#[derive(Clone, Debug)]
pub struct TrackSpec {
    pub length_m: f64,
    pub element_size_m: f64,
    pub rail: BeamSection,
    pub slab: BeamSection,
    pub tunnel: BeamSection,
    pub slab_width_m: f64,
    pub fastener: FastenerSpec,
    pub mat_zones: Vec<MatZone>,
    pub foundation: Winkler,
    /// Fix every slab and tunnel DOF (a rail on a rigid base: closed-form tests).
    pub rigid_base: bool,
    /// Extra constrained DOFs, as (node, local dof) pairs (for example pinned ends).
    pub constraints: Vec<(usize, usize)>,
    /// End condition of the tunnel beam.
    pub tunnel_ends: TunnelEnds,
    /// Graded extra foundation damping near both ends, to absorb the waves the tunnel
    /// would otherwise reflect there (docs/model.md). None: uniform damping.
    pub absorbing_ends: Option<AbsorbingEnds>,
}

/// Absorbing buffers at both track ends: over `length_m` from each end the foundation
/// damping rises quadratically from its physical value to `max_damping_n_s_per_m2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AbsorbingEnds {
    pub length_m: f64,
    pub max_damping_n_s_per_m2: f64,
}

impl TrackSpec {
    /// Foundation damping per unit length (N s/m^2) at position x.
    pub fn foundation_damping_at(&self, x: f64) -> f64 {
        let c = self.foundation.damping_n_s_per_m2;
        match self.absorbing_ends {
            Some(a) if a.length_m > 0.0 => {
                let d = x.min(self.length_m - x).max(0.0);
                let s = ((a.length_m - d) / a.length_m).clamp(0.0, 1.0);
                c + (a.max_damping_n_s_per_m2 - c).max(0.0) * s * s
            }
            _ => c,
        }
    }
}

/// End condition of the tunnel beam. Its characteristic length on the foundation,
/// 1/beta = (4 EI / k)^(1/4), is about 41 m for the reference tunnel: free ends within
/// a few of those lengths would soften the track under the train.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TunnelEnds {
    Free,
    /// The static end stiffness of a semi-infinite beam on the Winkler foundation:
    /// the model behaves, quasi-statically, as if the tunnel went on for ever.
    SemiInfinite,
}

/// The meshed, assembled track: matrices and everything needed to compute element
/// forces from a state.
#[derive(Clone, Debug)]
pub struct TrackModel {
    pub spec: TrackSpec,
    pub n_nodes: usize,
    pub h: f64,
    pub node_x: Vec<f64>,
    /// Nodes carrying a discrete fastener.
    pub fastener_nodes: Vec<usize>,
    /// Mat zone index of each element.
    pub element_zone: Vec<usize>,
    /// Mat damping of each element per unit length of beam (N s/m^2), zone value times
    /// the slab width; precomputed so the time loop allocates nothing.
    pub element_mat_damping: Vec<f64>,
    /// Foundation damping of each element per unit length (N s/m^2).
    pub element_foundation_damping: Vec<f64>,
    pub matrices: SymPattern,
    /// Constrained global DOFs (rows and columns replaced by the identity in K).
    pub constrained: Vec<usize>,
}

/// Mesh or assembly problems found while building the model.
#[derive(Debug, thiserror::Error)]
pub enum TrackError {
    #[error("track.element_size_m = {h}: must divide track.length_m = {l} into a whole number of elements")]
    Length { h: f64, l: f64 },
    #[error(
        "track.fastener.spacing_m = {s}: must be a whole number (>= 2) of rail elements of {h} m"
    )]
    Spacing { s: f64, h: f64 },
    #[error(
        "track.mat.zones: no zone covers x = {x} m (zones must cover the whole track without gaps)"
    )]
    ZoneGap { x: f64 },
    #[error("track.{beam}.beam = \"timoshenko\": only the rail can be a Timoshenko beam (the slab and the tunnel are Euler-Bernoulli beams)")]
    TimoshenkoBeam { beam: &'static str },
    #[error("track.rail.beam = \"timoshenko\" needs track.fastener.model = \"discrete\": the smeared fastener layer is written for the Hermite rail element")]
    TimoshenkoSmeared,
}

fn whole(a: f64, b: f64) -> Option<usize> {
    let r = a / b;
    let n = r.round();
    if n >= 1.0 && (r - n).abs() < 1e-6 {
        Some(n as usize)
    } else {
        None
    }
}

/// The nodes of the discrete fasteners: every `spacing_m` from `first_m` (none for a
/// smeared layer).
fn fastener_nodes(spec: &TrackSpec, n_nodes: usize) -> Result<Vec<usize>, TrackError> {
    let h = spec.element_size_m;
    let per_bay = whole(spec.fastener.spacing_m, h)
        .filter(|&n| n >= 2 || spec.fastener.model == FastenerModel::Smeared)
        .ok_or(TrackError::Spacing {
            s: spec.fastener.spacing_m,
            h,
        })?;
    let first = (spec.fastener.first_m / h).round() as usize;
    let mut fastener_nodes = Vec::new();
    if spec.fastener.model == FastenerModel::Discrete {
        let mut i = first;
        while i < n_nodes {
            fastener_nodes.push(i);
            i += per_bay;
        }
    }
    Ok(fastener_nodes)
}

/// The mat zone of each element, by its centre.
fn element_zones(spec: &TrackSpec, ne: usize) -> Result<Vec<usize>, TrackError> {
    let h = spec.element_size_m;
    let mut element_zone = Vec::with_capacity(ne);
    for e in 0..ne {
        let xm = (e as f64 + 0.5) * h;
        let z = spec
            .mat_zones
            .iter()
            .position(|z| xm >= z.start_m - 1e-9 && xm <= z.end_m + 1e-9)
            .ok_or(TrackError::ZoneGap { x: xm })?;
        element_zone.push(z);
    }
    Ok(element_zone)
}

/// The global DOFs of element `e` of the beam at offset `off`: w and θ at both nodes.
fn beam_dofs(e: usize, off: usize) -> [usize; 4] {
    let i = e * DOF_PER_NODE + off;
    [i, i + 1, i + DOF_PER_NODE, i + DOF_PER_NODE + 1]
}

/// A 4x4 element's stiffness, mass and damping at `dofs`.
fn add4(
    entries: &mut Vec<Entry>,
    dofs: [usize; 4],
    k: &[[f64; 4]; 4],
    m: &[[f64; 4]; 4],
    c: &[[f64; 4]; 4],
) {
    for a in 0..4 {
        for b in 0..4 {
            entries.push(Entry {
                row: dofs[a],
                col: dofs[b],
                k: k[a][b],
                m: m[a][b],
                c: c[a][b],
            });
        }
    }
}

/// A continuous layer of stiffness `k` and damping `c` a metre under element `e`,
/// between beam `top` and beam `bot` (bot = None: to the ground).
fn layer(
    entries: &mut Vec<Entry>,
    h: f64,
    e: usize,
    top: usize,
    bot: Option<usize>,
    k: f64,
    c: f64,
) {
    let kk = beam::consistent(k, h);
    let cc = beam::consistent(c, h);
    // the (a, b) entry of the layer's matrices at (row, col), times `sign`
    let mut push = |row: usize, col: usize, a: usize, b: usize, sign: f64| {
        entries.push(Entry {
            row,
            col,
            k: sign * kk[a][b],
            m: 0.0,
            c: sign * cc[a][b],
        })
    };
    let dt = beam_dofs(e, top);
    for a in 0..4 {
        for b in 0..4 {
            push(dt[a], dt[b], a, b, 1.0);
        }
    }
    if let Some(bot) = bot {
        let db = beam_dofs(e, bot);
        for a in 0..4 {
            for b in 0..4 {
                push(db[a], db[b], a, b, 1.0);
                push(dt[a], db[b], a, b, -1.0);
                push(db[a], dt[b], a, b, -1.0);
            }
        }
    }
}

/// Every element's entries, element by element: the three beams, the smeared
/// fastener layer if asked, the mat (by the element's zone) and the foundation.
fn element_entries(spec: &TrackSpec, element_zone: &[usize]) -> Vec<Entry> {
    let h = spec.element_size_m;
    let ne = element_zone.len();
    let mut entries: Vec<Entry> = Vec::with_capacity(ne * 200);
    let zero = [[0.0; 4]; 4];
    for e in 0..ne {
        for (off, sec) in [(RAIL, spec.rail), (SLAB, spec.slab), (TUNNEL, spec.tunnel)] {
            let k = sec.stiffness(h);
            let m = sec.mass(h);
            add4(&mut entries, beam_dofs(e, off), &k, &m, &zero);
        }
        if spec.fastener.model == FastenerModel::Smeared {
            let s = spec.fastener.spacing_m;
            layer(
                &mut entries,
                h,
                e,
                RAIL,
                Some(SLAB),
                spec.fastener.stiffness_n_per_m / s,
                spec.fastener.damping_n_s_per_m / s,
            );
        }
        let z = &spec.mat_zones[element_zone[e]];
        let w = spec.slab_width_m;
        layer(
            &mut entries,
            h,
            e,
            SLAB,
            Some(TUNNEL),
            z.stiffness_n_per_m3 * w,
            z.damping_n_s_per_m3 * w,
        );
        layer(
            &mut entries,
            h,
            e,
            TUNNEL,
            None,
            spec.foundation.stiffness_n_per_m2,
            spec.foundation_damping_at((e as f64 + 0.5) * h),
        );
    }
    entries
}

/// The constrained DOFs (the spec's, and the slab and tunnel on a rigid base): their
/// entries replaced by a unit diagonal.
fn constrain(spec: &TrackSpec, n_nodes: usize, entries: &mut Vec<Entry>) -> Vec<usize> {
    let n = n_nodes * DOF_PER_NODE;
    let mut constrained: Vec<usize> = spec
        .constraints
        .iter()
        .map(|&(i, d)| i * DOF_PER_NODE + d)
        .collect();
    if spec.rigid_base {
        for i in 0..n_nodes {
            for d in [SLAB, SLAB + 1, TUNNEL, TUNNEL + 1] {
                constrained.push(i * DOF_PER_NODE + d);
            }
        }
    }
    constrained.sort_unstable();
    constrained.dedup();
    let mut is_fixed = vec![false; n];
    for &d in &constrained {
        is_fixed[d] = true;
    }
    entries.retain(|e| !(is_fixed[e.row] || is_fixed[e.col]));
    for &d in &constrained {
        entries.push(Entry {
            row: d,
            col: d,
            k: 1.0,
            m: 0.0,
            c: 0.0,
        });
    }
    constrained
}

impl TrackModel {
    pub fn build(spec: &TrackSpec) -> Result<TrackModel, TrackError> {
        let h = spec.element_size_m;
        let ne = whole(spec.length_m, h).ok_or(TrackError::Length {
            h,
            l: spec.length_m,
        })?;
        check_beams(spec)?;
        let n_nodes = ne + 1;
        let node_x: Vec<f64> = (0..n_nodes).map(|i| i as f64 * h).collect();
        let fastener_nodes = fastener_nodes(spec, n_nodes)?;
        let element_zone = element_zones(spec, ne)?;
        let n = n_nodes * DOF_PER_NODE;
        let mut entries = element_entries(spec, &element_zone);
        if spec.tunnel_ends == TunnelEnds::SemiInfinite {
            semi_infinite_ends(spec, n_nodes, &mut entries);
        }
        fastener_springs(spec, &fastener_nodes, &mut entries);
        let constrained = constrain(spec, n_nodes, &mut entries);
        let matrices = SymPattern::from_entries(n, &entries);
        let element_mat_damping = element_zone
            .iter()
            .map(|&z| spec.mat_zones[z].damping_n_s_per_m3 * spec.slab_width_m)
            .collect();
        let element_foundation_damping = (0..ne)
            .map(|e| spec.foundation_damping_at((e as f64 + 0.5) * h))
            .collect();
        Ok(TrackModel {
            element_mat_damping,
            element_foundation_damping,
            spec: spec.clone(),
            n_nodes,
            h,
            node_x,
            fastener_nodes,
            element_zone,
            matrices,
            constrained,
        })
    }

    pub fn ndof(&self) -> usize {
        self.n_nodes * DOF_PER_NODE
    }

    #[inline]
    pub fn dof(&self, node: usize, local: usize) -> usize {
        node * DOF_PER_NODE + local
    }

    /// Element containing `x` and the local coordinate in [0, 1].
    #[inline]
    pub fn locate(&self, x: f64) -> (usize, f64) {
        self.mesh().locate(x)
    }

    /// The uniform mesh: what the node-wise quantities need of the model.
    pub fn mesh(&self) -> Mesh {
        Mesh {
            h: self.h,
            n_nodes: self.n_nodes,
        }
    }

    /// The four global rail DOFs of element `e`.
    #[inline]
    pub fn rail_dofs(&self, e: usize) -> [usize; 4] {
        self.beam_dofs(e, RAIL)
    }

    /// The four DOFs of element `e` of the beam at offset `off` (RAIL, SLAB, TUNNEL).
    #[inline]
    pub fn beam_dofs(&self, e: usize, off: usize) -> [usize; 4] {
        Mesh::beam_dofs(e, off)
    }

    #[inline]
    pub fn beam_values(&self, u: &[f64], e: usize, off: usize) -> [f64; 4] {
        Mesh::beam_values(u, e, off)
    }

    pub fn section(&self, off: usize) -> BeamSection {
        match off {
            RAIL => self.spec.rail,
            SLAB => self.spec.slab,
            _ => self.spec.tunnel,
        }
    }

    /// Sagging moment at node `i` of beam `off`, averaged over the adjacent elements
    /// (each evaluated from its element's interpolation).
    pub fn nodal_moment(&self, u: &[f64], i: usize, off: usize) -> f64 {
        self.mesh().nodal_moment(&self.section(off), u, i, off)
    }

    /// Zone of the mat at node `i` (the zone of the element to its right, or left at the end).
    #[inline]
    pub fn node_zone(&self, i: usize) -> &MatZone {
        let e = i.min(self.n_nodes - 2);
        &self.spec.mat_zones[self.element_zone[e]]
    }

    /// Nodes whose x lies in [a, b].
    pub fn nodes_in(&self, a: f64, b: f64) -> std::ops::Range<usize> {
        let lo = ((a / self.h) - 1e-9).ceil().max(0.0) as usize;
        let hi = (((b / self.h) + 1e-9).floor() as usize).min(self.n_nodes - 1);
        lo..(hi + 1).max(lo)
    }
}

/// Only the rail can be a Timoshenko beam, and on discrete fasteners: the slab's and
/// the tunnel's layers, the smeared fastener layer and the mass kernel are written for
/// the Hermite element.
fn check_beams(spec: &TrackSpec) -> Result<(), TrackError> {
    for (beam, sec) in [("slab", &spec.slab), ("tunnel", &spec.tunnel)] {
        if sec.is_timoshenko() {
            return Err(TrackError::TimoshenkoBeam { beam });
        }
    }
    if spec.rail.is_timoshenko() && spec.fastener.model == FastenerModel::Smeared {
        return Err(TrackError::TimoshenkoSmeared);
    }
    Ok(())
}

/// The static end stiffness of a semi-infinite tunnel on its foundation at both ends.
fn semi_infinite_ends(spec: &TrackSpec, n_nodes: usize, entries: &mut Vec<Entry>) {
    // [F; M] = [[4 EI b^3, s 2 EI b^2], [s 2 EI b^2, 2 EI b]] [w; theta], with
    // s = -1 at the left end (beam continuing to -x) and +1 at the right end.
    let ei = spec.tunnel.ei;
    let b = (spec.foundation.stiffness_n_per_m2 / (4.0 * ei)).powf(0.25);
    for (node, sg) in [(0usize, -1.0), (n_nodes - 1, 1.0)] {
        let w = node * DOF_PER_NODE + TUNNEL;
        let t = w + 1;
        let kww = 4.0 * ei * b * b * b;
        let kwt = sg * 2.0 * ei * b * b;
        let ktt = 2.0 * ei * b;
        for (a, c, v) in [(w, w, kww), (w, t, kwt), (t, w, kwt), (t, t, ktt)] {
            entries.push(Entry {
                row: a,
                col: c,
                k: v,
                m: 0.0,
                c: 0.0,
            });
        }
    }
}

/// A spring-damper between rail and slab at every fastener node.
fn fastener_springs(spec: &TrackSpec, fastener_nodes: &[usize], entries: &mut Vec<Entry>) {
    for &i in fastener_nodes {
        let r = i * DOF_PER_NODE + RAIL;
        let s = i * DOF_PER_NODE + SLAB;
        let (k, c) = (
            spec.fastener.stiffness_n_per_m,
            spec.fastener.damping_n_s_per_m,
        );
        for (a, b, sg) in [(r, r, 1.0), (s, s, 1.0), (r, s, -1.0), (s, r, -1.0)] {
            entries.push(Entry {
                row: a,
                col: b,
                k: sg * k,
                m: 0.0,
                c: sg * c,
            });
        }
    }
}

impl TrackModel {
    /// Strain energy of the track (J), element by element: bending from the curvature,
    /// layers from their compression, fasteners from theirs. Exact (4-point Gauss for
    /// the cubic-squared layer terms, 2-point for the linear-squared curvature) and free
    /// of the cancellation of u'Ku with stiff beams.
    pub fn strain_energy(&self, u: &[f64]) -> f64 {
        let h = self.h;
        let s = &self.spec;
        let g2 = [0.5 - 0.5 / 3f64.sqrt(), 0.5 + 0.5 / 3f64.sqrt()];
        let (a, b) = (
            (3.0 / 7.0 - 2.0 / 7.0 * (6.0f64 / 5.0).sqrt()).sqrt(),
            (3.0 / 7.0 + 2.0 / 7.0 * (6.0f64 / 5.0).sqrt()).sqrt(),
        );
        let (wa, wb) = ((18.0 + 30f64.sqrt()) / 36.0, (18.0 - 30f64.sqrt()) / 36.0);
        let g4 = [
            (0.5 - 0.5 * b, wb),
            (0.5 - 0.5 * a, wa),
            (0.5 + 0.5 * a, wa),
            (0.5 + 0.5 * b, wb),
        ];
        let interp = |d: &[f64; 4], xi: f64| -> f64 {
            let n = beam::shape(xi, h);
            n[0] * d[0] + n[1] * d[1] + n[2] * d[2] + n[3] * d[3]
        };
        let smeared = s.fastener.model == FastenerModel::Smeared;
        let mut e = 0.0;
        for el in 0..self.n_nodes - 1 {
            for off in [RAIL, SLAB, TUNNEL] {
                let d = self.beam_values(u, el, off);
                let sec = self.section(off);
                for &xi in &g2 {
                    let c = curvature_at(&sec, &d, xi, h);
                    e += 0.5 * sec.ei * c * c * 0.5 * h;
                }
                e += sec.shear_energy(h, &d);
            }
            let (dr, ds, dt) = (
                self.beam_values(u, el, RAIL),
                self.beam_values(u, el, SLAB),
                self.beam_values(u, el, TUNNEL),
            );
            let km = s.mat_zones[self.element_zone[el]].stiffness_n_per_m3 * s.slab_width_m;
            let kf = s.foundation.stiffness_n_per_m2;
            let kfs = if smeared {
                s.fastener.stiffness_n_per_m / s.fastener.spacing_m
            } else {
                0.0
            };
            for &(xi, w) in &g4 {
                let (wr, ws, wt) = (interp(&dr, xi), interp(&ds, xi), interp(&dt, xi));
                // 1/2 (energy) x h/2 (Jacobian of the Gauss rule on [-1, 1]) x weight
                e += 0.25
                    * h
                    * w
                    * (km * (ws - wt).powi(2) + kf * wt * wt + kfs * (wr - ws).powi(2));
            }
        }
        for &i in &self.fastener_nodes {
            let c = u[self.dof(i, RAIL)] - u[self.dof(i, SLAB)];
            e += 0.5 * s.fastener.stiffness_n_per_m * c * c;
        }
        if s.tunnel_ends == TunnelEnds::SemiInfinite {
            let ei = s.tunnel.ei;
            let b = (s.foundation.stiffness_n_per_m2 / (4.0 * ei)).powf(0.25);
            for (node, sg) in [(0usize, -1.0), (self.n_nodes - 1, 1.0)] {
                let (w, t) = (u[self.dof(node, TUNNEL)], u[self.dof(node, TUNNEL + 1)]);
                e += 0.5
                    * (4.0 * ei * b * b * b * w * w
                        + 2.0 * sg * 2.0 * ei * b * b * w * t
                        + 2.0 * ei * b * t * t);
            }
        }
        e
    }
}

#[inline]
fn curvature_at(sec: &BeamSection, d: &[f64; 4], xi: f64, h: f64) -> f64 {
    let b = sec.curvature_shape(xi, h);
    b[0] * d[0] + b[1] * d[1] + b[2] * d[2] + b[3] * d[3]
}
