//! The static 3D slab track–tunnel–soil model under a static train, and the Winkler
//! stiffness of the 2D model's tunnel foundation that reproduces its maximum tunnel
//! displacement (paper section 2.2).
//!
//! The 3D model: the rail as Euler–Bernoulli beams on discrete fastener springs; the
//! slab, mat, fill, lining and soil as volume elements ([`crate::foundation3d::model`]), half
//! model on the track's centreline, rollers at both ends along the track (z = 0, L),
//! on the far side, fixed at the base. The continuum is solved by a cosine/sine series
//! along the track, which meets the end rollers exactly ([`super::harmonic`]); its
//! flexibility at the fasteners' rail pads couples it to the rail in physical space:
//!
//! F_ij = sum_n g_n / w_n sinc_n^2 cos(k_n z_i) cos(k_n z_j),
//!
//! where g_n is the pad-averaged settlement of the section under a unit pad load for
//! harmonic n, w_n the harmonic's length weight and sinc_n = sin(k_n b/2)/(k_n b/2) the
//! pad's length b along the track. The rail sees the fasteners and the continuum as one
//! dense stiffness S = (F + I/k_f)^-1 at the fastener nodes.

use faer::linalg::solvers::{DenseSolveCore, Solve};
use faer::{Mat, Side};

use super::harmonic::{length_weight, HarmonicError, SectionSystem};
use crate::foundation3d::model::mesh::{generate, MeshError, TunnelMesh};
use crate::foundation3d::model::{Component, Region};
use crate::track::beam;

pub use crate::foundation3d::model::Model3dSpec;

/// The 3D model meshed and assembled, not yet solved.
pub struct Prepared3d {
    pub spec: Model3dSpec,
    pub mesh: TunnelMesh,
    pub system: SectionSystem,
    pub n_fasteners: usize,
    /// Wavenumbers k_n = n pi / L, n = 0 ..= N.
    pub wavenumbers: Vec<f64>,
}

/// The most harmonics along the track a 3D model may have (the default has 481).
pub const MAX_HARMONICS: usize = 100_000;

/// The 3D model failed.
#[derive(Debug, thiserror::Error)]
pub enum Model3dError {
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error(transparent)]
    Harmonic(#[from] HarmonicError),
    #[error("{key} = {}: {why}", crate::format::value_text(&value.to_string()))]
    Input {
        key: &'static str,
        value: f64,
        why: String,
    },
    #[error("the rail–fastener system is not positive definite")]
    Rail,
    #[error(
        "the 3D model needs more than {:.2} GiB ({harmonics} harmonics of a {nodes}-node section), more than the {:.2} GiB allowed (output.max_memory_gib, or 80 % of the memory available); lower mesh.refinement, raise mesh.shortest_wavelength_m or shorten model.length_m",
        *need as f64 / 1073741824.0,
        *max as f64 / 1073741824.0
    )]
    Memory {
        need: usize,
        max: usize,
        nodes: usize,
        harmonics: usize,
    },
}

impl Prepared3d {
    pub fn new(spec: &Model3dSpec) -> Result<Self, Model3dError> {
        Self::new_within(spec, None)
    }

    /// As [`Prepared3d::new`], refusing before the assembly a mesh whose harmonic
    /// responses alone (8 bytes x 3 unknowns a node x harmonics) would exceed `max_bytes`.
    pub fn new_within(spec: &Model3dSpec, max_bytes: Option<usize>) -> Result<Self, Model3dError> {
        let s = spec.fastener_spacing_m;
        let nf = (spec.length_m / s).round() as usize;
        if nf < 4 || !nf.is_multiple_of(2) || ((nf as f64) * s - spec.length_m).abs() > 1e-6 * s {
            return Err(Model3dError::Input {
                key: "model.length_m",
                value: spec.length_m,
                why: format!("must be an even number (>= 4) of fastener spacings of {s} m"),
            });
        }
        if !(spec.rail_offset_m - 0.5 * spec.pad_width_m > 0.0
            && spec.rail_offset_m + 0.5 * spec.pad_width_m < spec.section.slab_half_width_m)
        {
            return Err(Model3dError::Input {
                key: "model.rail_offset_m",
                value: spec.rail_offset_m,
                why: format!(
                    "the rail pad ({} m wide) must lie on the slab (0 to {} m from the centreline)",
                    spec.pad_width_m, spec.section.slab_half_width_m
                ),
            });
        }
        for (key, value) in [
            ("model.pad_width_m", spec.pad_width_m),
            ("model.pad_length_m", spec.pad_length_m),
        ] {
            if !(value > 0.0 && value < s) {
                return Err(Model3dError::Input {
                    key,
                    value,
                    why: format!("must be > 0 and less than the fastener spacing {s} m"),
                });
            }
        }
        if !(spec.shortest_wavelength_m > 0.0 && spec.shortest_wavelength_m < spec.length_m) {
            return Err(Model3dError::Input {
                key: "mesh.shortest_wavelength_m",
                value: spec.shortest_wavelength_m,
                why: "must be > 0 and less than the model length".into(),
            });
        }
        let nh = (2.0 * spec.length_m / spec.shortest_wavelength_m).ceil();
        if nh > MAX_HARMONICS as f64 {
            return Err(Model3dError::Input {
                key: "mesh.shortest_wavelength_m",
                value: spec.shortest_wavelength_m,
                why: format!(
                    "must be at least {} m: a shorter one needs more than {MAX_HARMONICS} harmonics over the {} m model",
                    2.0 * spec.length_m / MAX_HARMONICS as f64,
                    spec.length_m
                ),
            });
        }
        let nh = nh as usize;
        let mesh = generate(&spec.section)?;
        let at_least = 8 * 3 * mesh.mesh.nodes.len() * (nh + 1);
        if let Some(max) = max_bytes {
            if at_least > max {
                return Err(Model3dError::Memory {
                    need: at_least,
                    max,
                    nodes: mesh.mesh.nodes.len(),
                    harmonics: nh + 1,
                });
            }
        }
        let system = SectionSystem::assemble(&mesh.mesh)?;
        let wavenumbers = (0..=nh)
            .map(|n| n as f64 * std::f64::consts::PI / spec.length_m)
            .collect();
        Ok(Prepared3d {
            spec: spec.clone(),
            mesh,
            system,
            n_fasteners: nf,
            wavenumbers,
        })
    }

    pub fn harmonics(&self) -> usize {
        self.wavenumbers.len()
    }

    /// Memory the solve needs: the stored harmonic responses, one factorisation per
    /// thread, and the dense fastener flexibility and rail system.
    pub fn memory_bytes(&self, threads: usize) -> usize {
        let responses = 8 * self.harmonics() * self.system.n;
        let nr = 2 * (self.n_fasteners + 2);
        responses
            + threads * self.system.factor_bytes()
            + 8 * 3 * self.n_fasteners * self.n_fasteners
            + 8 * 2 * nr * nr
    }

    /// The section's load vector of a unit downward force spread evenly over the rail
    /// pad's width on the slab's top (exact: three Gauss points on each covered part).
    fn pad_load(&self) -> Vec<f64> {
        let sys = &self.system;
        let m = &self.mesh.mesh;
        let x0 = self.spec.rail_offset_m - 0.5 * self.spec.pad_width_m;
        let x1 = self.spec.rail_offset_m + 0.5 * self.spec.pad_width_m;
        let q = 1.0 / self.spec.pad_width_m;
        let mut f = vec![0.0; sys.n];
        for &e in &self.mesh.slab_top {
            let xy = m.element_xy(e);
            let (xa, xb) = (xy[6][0], xy[8][0]);
            let (a, b) = (xa.max(x0), xb.min(x1));
            if b <= a {
                continue;
            }
            // the top edge is straight with its middle node in the middle: x linear in xi
            let to_xi = |x: f64| -1.0 + 2.0 * (x - xa) / (xb - xa);
            let (ta, tb) = (to_xi(a), to_xi(b));
            for &(g, wg) in &crate::foundation3d::model::element::GAUSS3 {
                let t = 0.5 * (ta + tb) + 0.5 * (tb - ta) * g;
                let (n, _) = crate::foundation3d::model::element::lagrange3(t);
                let jac = 0.5 * (b - a);
                for i in 0..3 {
                    let node = m.elements[e].nodes[6 + i];
                    sys.add_force(&mut f, node, Component::Y, -q * wg * jac * n[i]);
                }
            }
        }
        f
    }

    /// Solve every harmonic for the unit pad load and form the fastener flexibility.
    pub fn solve(self, tick: &(dyn Fn() + Sync)) -> Result<Solved3d, Model3dError> {
        let e = self.pad_load();
        let mut resp = self.system.solve_harmonics(&self.wavenumbers, &e, tick)?;
        let l = self.spec.length_m;
        let b = self.spec.pad_length_m;
        let mut g = Vec::with_capacity(resp.len());
        let mut sinc = Vec::with_capacity(resp.len());
        for (n, r) in resp.iter_mut().enumerate() {
            let w = length_weight(n, l);
            for v in r.iter_mut() {
                *v /= w;
            }
            // settlement (downward) averaged over the pad: the load vector is downward
            g.push(e.iter().zip(r.iter()).map(|(a, b)| a * b).sum::<f64>());
            let k = self.wavenumbers[n];
            let h = 0.5 * k * b;
            sinc.push(if h == 0.0 { 1.0 } else { h.sin() / h });
        }
        let s = self.spec.fastener_spacing_m;
        let z: Vec<f64> = (0..self.n_fasteners)
            .map(|j| (j as f64 + 0.5) * s)
            .collect();
        let nf = z.len();
        let nh = self.wavenumbers.len();
        // cos(k_n z_j) table, n-major
        let mut cz = vec![0.0; nh * nf];
        for n in 0..nh {
            for j in 0..nf {
                cz[n * nf + j] = (self.wavenumbers[n] * z[j]).cos();
            }
        }
        let mut flex = Mat::<f64>::zeros(nf, nf);
        for n in 0..nh {
            let c = g[n] * sinc[n] * sinc[n];
            let row = &cz[n * nf..(n + 1) * nf];
            for j in 0..nf {
                let cj = c * row[j];
                for i in j..nf {
                    flex[(i, j)] += cj * row[i];
                }
            }
        }
        for j in 0..nf {
            for i in 0..j {
                flex[(i, j)] = flex[(j, i)];
            }
        }
        Ok(Solved3d {
            prepared: self,
            responses: resp,
            pad_settlement: g,
            sinc,
            fastener_z: z,
            cos_table: cz,
            flexibility: flex,
        })
    }
}

/// The 3D model with the continuum's harmonic responses.
pub struct Solved3d {
    pub prepared: Prepared3d,
    /// Free-DOF response of each harmonic to the unit pad load, divided by its length weight.
    pub responses: Vec<Vec<f64>>,
    /// Pad-averaged settlement under a unit pad load, per harmonic (length weight included).
    pub pad_settlement: Vec<f64>,
    pub sinc: Vec<f64>,
    pub fastener_z: Vec<f64>,
    cos_table: Vec<f64>,
    /// Slab flexibility at the fasteners' pads (m/N).
    pub flexibility: Mat<f64>,
}

/// What of the 3D lining is compared with the 2D model's tunnel beam.
#[derive(Clone, Debug)]
pub enum TunnelMeasure {
    /// One node's settlement (the lining node of the maximum).
    Node(usize),
    /// The mean vertical displacement of the lining's cross-section: its rigid-body
    /// settlement, without the ovalisation (node weights from
    /// [`Solved3d::section_mean_weights`]).
    SectionMean(Vec<(usize, f64)>),
}

/// The 3D model under a set of static loads on the rail.
pub struct Static3d {
    /// Rail nodes (z) and their settlement, downward.
    pub rail_z: Vec<f64>,
    pub rail_w: Vec<f64>,
    /// Force of each fastener on the slab, downward.
    pub fastener_force_n: Vec<f64>,
    /// Harmonic amplitude of the load on the section, per harmonic (already weighted).
    pub amplitude: Vec<f64>,
}

impl Solved3d {
    /// Rail on its fasteners on the continuum under point loads (z, P), P downward.
    pub fn static_loads(&self, loads: &[(f64, f64)]) -> Result<Static3d, Model3dError> {
        let p = &self.prepared;
        let nf = self.fastener_z.len();
        // fasteners and continuum: S = (F + I/kf)^-1 on the fastener w's
        let mut a = self.flexibility.clone();
        for j in 0..nf {
            a[(j, j)] += 1.0 / p.spec.fastener_stiffness_n_per_m;
        }
        let s = a
            .llt(Side::Lower)
            .map_err(|_| Model3dError::Rail)?
            .inverse();
        let RailSolution {
            z: rail_z,
            w: rail_w,
            support_force_n: q,
        } = rail_on_supports(
            p.spec.rail_ei_n_m2,
            p.spec.length_m,
            &self.fastener_z,
            &s,
            loads,
        )?;
        let nh = p.wavenumbers.len();
        let amplitude = (0..nh)
            .map(|n| {
                let row = &self.cos_table[n * nf..(n + 1) * nf];
                self.sinc[n] * row.iter().zip(&q).map(|(c, q)| c * q).sum::<f64>()
            })
            .collect();
        Ok(Static3d {
            rail_z,
            rail_w,
            fastener_force_n: q,
            amplitude,
        })
    }

    /// Displacement component `c` of section node `node` at `z` (x across, y up, z along).
    pub fn displacement(&self, st: &Static3d, node: usize, c: Component, z: f64) -> f64 {
        let sys = &self.prepared.system;
        let mut u = 0.0;
        for (n, &k) in self.prepared.wavenumbers.iter().enumerate() {
            let along = if c == Component::Z {
                (k * z).sin()
            } else {
                (k * z).cos()
            };
            u += st.amplitude[n] * sys.value(&self.responses[n], node, c) * along;
        }
        u
    }

    /// Vertical settlement (downward positive) of a node along `zs`.
    pub fn settlement_along(&self, st: &Static3d, node: usize, zs: &[f64]) -> Vec<f64> {
        let sys = &self.prepared.system;
        let v: Vec<f64> = (0..self.responses.len())
            .map(|n| -st.amplitude[n] * sys.value(&self.responses[n], node, Component::Y))
            .collect();
        zs.iter()
            .map(|&z| {
                self.prepared
                    .wavenumbers
                    .iter()
                    .zip(&v)
                    .map(|(k, a)| a * (k * z).cos())
                    .sum()
            })
            .collect()
    }

    /// Maximum vertical settlement of the lining: over its nodes and over `zs`.
    /// Returns (settlement, node, z).
    pub fn lining_max(&self, st: &Static3d, zs: &[f64]) -> (f64, usize, f64) {
        let mut best = (f64::NEG_INFINITY, 0, 0.0);
        for &node in &self.prepared.mesh.lining_nodes {
            let s = self.settlement_along(st, node, zs);
            for (i, &v) in s.iter().enumerate() {
                if v > best.0 {
                    best = (v, node, zs[i]);
                }
            }
        }
        best
    }

    /// Weights of the lining's nodes in the mean vertical displacement of the lining's
    /// cross-section (the integral of each shape function over the lining, over its area).
    pub fn section_mean_weights(&self) -> Vec<(usize, f64)> {
        let m = &self.prepared.mesh.mesh;
        let mut w = std::collections::BTreeMap::new();
        let mut area = 0.0;
        for (e, el) in m.elements.iter().enumerate() {
            if el.region != Region::Lining {
                continue;
            }
            let xy = m.element_xy(e);
            for &(xi, wx) in &crate::foundation3d::model::element::GAUSS3 {
                for &(eta, wy) in &crate::foundation3d::model::element::GAUSS3 {
                    let sa = crate::foundation3d::model::element::shape_at(&xy, xi, eta)
                        .expect("checked when assembled");
                    let da = wx * wy * sa.det.abs();
                    area += da;
                    for a in 0..9 {
                        *w.entry(el.nodes[a]).or_insert(0.0) += sa.n[a] * da;
                    }
                }
            }
        }
        w.into_iter().map(|(n, v)| (n, v / area)).collect()
    }

    /// The tunnel's settlement by `measure` along `zs`.
    pub fn tunnel_settlement_along(
        &self,
        st: &Static3d,
        measure: &TunnelMeasure,
        zs: &[f64],
    ) -> Vec<f64> {
        match measure {
            TunnelMeasure::Node(n) => self.settlement_along(st, *n, zs),
            TunnelMeasure::SectionMean(w) => {
                let mut out = vec![0.0; zs.len()];
                for &(n, wn) in w {
                    for (o, v) in out.iter_mut().zip(self.settlement_along(st, n, zs)) {
                        *o += wn * v;
                    }
                }
                out
            }
        }
    }
}

/// An Euler–Bernoulli rail over [0, L] on supports at `support_z` whose stiffness
/// matrix (on the supports' settlements, N/m) is `support`, under point loads (z, P)
/// downward. Rail nodes at z = 0, at every support and at z = L; the rail's slope is
/// zero at both ends (the end planes are planes of symmetry of the rollers). Returns
/// the nodes, their settlements and the support forces (downward on the support).
pub fn rail_on_supports(
    ei: f64,
    length_m: f64,
    support_z: &[f64],
    support: &Mat<f64>,
    loads: &[(f64, f64)],
) -> Result<RailSolution, Model3dError> {
    let nf = support_z.len();
    let mut rail_z = vec![0.0];
    rail_z.extend_from_slice(support_z);
    rail_z.push(length_m);
    let nn = rail_z.len();
    // DOFs: w_i at 2 i, theta_i at 2 i + 1; the end slopes are removed
    let mut map = vec![None; 2 * nn];
    let mut nd = 0;
    for i in 0..2 * nn {
        if i != 1 && i != 2 * nn - 1 {
            map[i] = Some(nd);
            nd += 1;
        }
    }
    let mut k = Mat::<f64>::zeros(nd, nd);
    let mut f = Mat::<f64>::zeros(nd, 1);
    for e in 0..nn - 1 {
        let h = rail_z[e + 1] - rail_z[e];
        let ke = beam::stiffness(ei, h);
        let g = [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3];
        for a in 0..4 {
            for b in 0..4 {
                if let (Some(i), Some(j)) = (map[g[a]], map[g[b]]) {
                    k[(i, j)] += ke[a][b];
                }
            }
        }
    }
    for &(z, force) in loads {
        let e = match rail_z.binary_search_by(|v| v.total_cmp(&z)) {
            Ok(i) => i.min(nn - 2),
            Err(i) => i.saturating_sub(1).min(nn - 2),
        };
        let h = rail_z[e + 1] - rail_z[e];
        let n = beam::shape(((z - rail_z[e]) / h).clamp(0.0, 1.0), h);
        let g = [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3];
        for a in 0..4 {
            if let Some(i) = map[g[a]] {
                f[(i, 0)] += force * n[a];
            }
        }
    }
    let wdof = |j: usize| map[2 * (j + 1)].unwrap();
    for j in 0..nf {
        for i in 0..nf {
            k[(wdof(i), wdof(j))] += support[(i, j)];
        }
    }
    let llt = k.llt(Side::Lower).map_err(|_| Model3dError::Rail)?;
    llt.solve_in_place(f.as_mut());
    let rail_w: Vec<f64> = (0..nn)
        .map(|i| map[2 * i].map_or(0.0, |d| f[(d, 0)]))
        .collect();
    let q: Vec<f64> = (0..nf)
        .map(|i| (0..nf).map(|j| support[(i, j)] * rail_w[j + 1]).sum())
        .collect();
    Ok(RailSolution {
        z: rail_z,
        w: rail_w,
        support_force_n: q,
    })
}

/// The rail's nodes (z), their settlements (downward) and the support forces (downward
/// on the supports).
pub struct RailSolution {
    pub z: Vec<f64>,
    pub w: Vec<f64>,
    pub support_force_n: Vec<f64>,
}

/// The 2D model's maximum tunnel settlement under each load set: (settlement, x, set).
pub fn tunnel_max_2d(
    spec: &crate::track::TrackSpec,
    sets: &[Vec<(f64, f64)>],
) -> Result<(f64, f64, usize), CalibrationError> {
    let track = crate::track::TrackModel::build(spec)
        .map_err(|e| CalibrationError::Track(e.to_string()))?;
    let us = crate::analysis::moving_load::static_track_sets(&track, sets)
        .map_err(|e| CalibrationError::Track(e.to_string()))?;
    let mut best = (f64::NEG_INFINITY, 0.0, 0);
    for (s, u) in us.iter().enumerate() {
        for i in 0..track.n_nodes {
            let w = u[track.dof(i, crate::track::TUNNEL)];
            if w > best.0 {
                best = (w, track.node_x[i], s);
            }
        }
    }
    Ok(best)
}

/// The Winkler stiffness found.
#[derive(Clone, Debug)]
pub struct Calibration {
    pub stiffness_n_per_m2: f64,
    /// The 2D model's maximum tunnel settlement with it, where and under which load set.
    pub settlement_2d_m: f64,
    pub x_2d_m: f64,
    pub load_set_2d: usize,
    /// |w_2D / w_3D - 1| at the stiffness found.
    pub relative_error: f64,
    /// How finely the 2D model resolves its foundation stiffness in double precision
    /// (`foundation_resolution`): the agreement accepted is this or
    /// `CALIBRATION_TOLERANCE`, the larger.
    pub resolution: f64,
    /// Evaluations of the 2D model by the root finder (the bracket's two included).
    pub evaluations: usize,
}

#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    #[error("the 2D track model: {0}")]
    Track(String),
    #[error("no foundation stiffness from {lo:e} to {hi:e} N/m^2 gives the 3D settlement {target:e} m (the 2D model gives {w_lo:e} to {w_hi:e} m there)")]
    NoBracket {
        lo: f64,
        hi: f64,
        target: f64,
        w_lo: f64,
        w_hi: f64,
    },
    #[error("the root finder did not converge: {0}")]
    Root(String),
}

/// Relative tolerance of the calibration, as the paper sets it (section 2.2).
pub const CALIBRATION_TOLERANCE: f64 = 1e-6;

/// Find the foundation stiffness per unit length of the 2D model (`spec`, whose
/// foundation stiffness is replaced) at which its maximum tunnel settlement under
/// `sets` equals `target_m`, by Brent's method on ln k over [1e3, 1e12] N/m^2.
/// The settlement falls monotonically as k grows, so the root is unique.
pub fn calibrate_winkler(
    spec: &crate::track::TrackSpec,
    sets: &[Vec<(f64, f64)>],
    target_m: f64,
    mut tick: impl FnMut(f64, f64),
) -> Result<Calibration, CalibrationError> {
    let eval = |k: f64| -> Result<(f64, f64, usize), CalibrationError> {
        let mut s = spec.clone();
        s.foundation.stiffness_n_per_m2 = k;
        tunnel_max_2d(&s, sets)
    };
    let (lo, hi) = (1e3_f64, 1e12_f64);
    let w_lo = eval(lo)?.0;
    let w_hi = eval(hi)?.0;
    if !(w_lo > target_m && w_hi < target_m) {
        return Err(CalibrationError::NoBracket {
            lo,
            hi,
            target: target_m,
            w_lo,
            w_hi,
        });
    }
    // Brent's method (argmin's BrentRoot, Brent 1973) on ln k: the bracket spans nine
    // decades; the tolerance 1e-10 on ln k is 1e-10 relative on k, far inside 1e-6 on
    // the settlement (the settlement is about proportional to k^-1/4 .. k^-1).
    struct Mismatch<'a, T: FnMut(f64, f64)> {
        eval: &'a dyn Fn(f64) -> Result<(f64, f64, usize), CalibrationError>,
        target: f64,
        evaluations: std::cell::Cell<usize>,
        tick: std::cell::RefCell<T>,
    }
    impl<T: FnMut(f64, f64)> argmin::core::CostFunction for Mismatch<'_, T> {
        type Param = f64;
        type Output = f64;
        fn cost(&self, lnk: &f64) -> Result<f64, argmin::core::Error> {
            self.evaluations.set(self.evaluations.get() + 1);
            match (self.eval)(lnk.exp()) {
                Ok((w, _, _)) => {
                    let r = w / self.target - 1.0;
                    (self.tick.borrow_mut())(lnk.exp(), r);
                    Ok(r)
                }
                Err(e) => Err(argmin::core::Error::msg(e.to_string())),
            }
        }
    }
    let problem = Mismatch {
        eval: &eval,
        target: target_m,
        evaluations: std::cell::Cell::new(2),
        tick: std::cell::RefCell::new(&mut tick),
    };
    let solver = argmin::solver::brent::BrentRoot::new(lo.ln(), hi.ln(), 1e-10);
    // no Ctrl-C handler of argmin's: the caller's (the binary's, Python's) keeps it
    let done = argmin::core::Executor::new(problem, solver)
        .configure(|st| st.max_iters(200))
        .ctrlc(false)
        .run();
    let (lnk, evaluations) = match done {
        Ok(res) => {
            use argmin::core::State;
            let lnk = *res
                .state()
                .get_param()
                .expect("BrentRoot sets its estimate");
            let n = res
                .problem()
                .problem
                .as_ref()
                .map_or(0, |p| p.evaluations.get());
            (lnk, n)
        }
        Err(e) => return Err(CalibrationError::Root(e.to_string())),
    };
    let k = lnk.exp();
    let (w, x, set) = eval(k)?;
    let relative_error = (w / target_m - 1.0).abs();
    let resolution = foundation_resolution(spec, k)?;
    if relative_error > CALIBRATION_TOLERANCE.max(resolution) {
        return Err(CalibrationError::Root(format!(
            "at k = {k:e} N/m^2 the settlements differ by {relative_error:e}, more than {CALIBRATION_TOLERANCE:e} and than the 2D model's resolution of its foundation stiffness there, {resolution:.1e}"
        )));
    }
    Ok(Calibration {
        stiffness_n_per_m2: k,
        settlement_2d_m: w,
        x_2d_m: x,
        load_set_2d: set,
        relative_error,
        resolution,
        evaluations: evaluations + 1,
    })
}

/// The relative step in which the 2D model `spec`, with foundation stiffness `k`,
/// can change its foundation stiffness at all: a node's foundation stiffness is added
/// to the tunnel beam's bending stiffness on the same diagonal entry of K, some 1e10
/// times larger (24 EI / h^3 against k h on the 0.156 m elements), so the sum keeps
/// only its last digits: one unit in the last place of that entry, against the
/// foundation's share of it. The settlement, about proportional to k^-1/4 to k^-1,
/// moves in steps no larger, so below it no stiffness matches a target more closely:
/// 1.3e-6 for the paper's tunnel on its 60 MPa soil, 8e-5 on 0.5 MPa soil.
pub fn foundation_resolution(
    spec: &crate::track::TrackSpec,
    k: f64,
) -> Result<f64, CalibrationError> {
    let diagonal = |k: f64| -> Result<f64, CalibrationError> {
        let mut s = spec.clone();
        s.foundation.stiffness_n_per_m2 = k;
        let t = crate::track::TrackModel::build(&s)
            .map_err(|e| CalibrationError::Track(e.to_string()))?;
        let d = t.dof(t.n_nodes / 2, crate::track::TUNNEL);
        Ok(t.matrices.get(crate::track::pattern::Which::K, d, d))
    };
    let (with, without) = (diagonal(k)?, diagonal(0.0)?);
    let ulp = f64::from_bits(with.to_bits() + 1) - with;
    Ok(ulp / (with - without))
}

/// Radiation damping of the tunnel's foundation per unit length (N s/m^2), for the
/// whole section: the high-frequency dashpot of a strip foundation of the tunnel's
/// width D on an elastic half-space, c = rho V_La D, with Lysmer's analogue wave
/// velocity V_La = 3.4 V_s / (pi (1 - nu)) (Gazetas 1991, "Formulas and charts for
/// impedances of surface and embedded foundations", J. Geotech. Eng. 117(9), the strip
/// of table 1; Lysmer & Kuhlemeyer 1969 for the dashpot rho V per area). A buried
/// tunnel radiates from its sides too, so this is the low end of its radiation damping.
pub fn radiation_damping_n_s_per_m2(
    soil: &crate::foundation3d::model::Material,
    density_kg_m3: f64,
    width_m: f64,
) -> f64 {
    let vs = (soil.shear_modulus_pa() / density_kg_m3).sqrt();
    let vla = 3.4 * vs / (std::f64::consts::PI * (1.0 - soil.poisson_ratio));
    density_kg_m3 * vla * width_m
}
