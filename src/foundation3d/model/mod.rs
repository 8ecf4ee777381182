//! The slab track–tunnel–soil continuum of the 3D foundation model: slab, mat layer,
//! invert fill, tunnel lining and soil as linear-elastic volume elements.
//!
//! None of these changes along the track, so the 3D model is a cross-section mesh
//! ([`SectionMesh`], nine-node quadrilaterals) whose displacement varies along the track
//! as a Fourier series (one harmonic at a time, [`element`]). The discrete rail and
//! fasteners, which do change along the track, are coupled to it in the analysis
//! (`foundation3d::solver::calibration`). This module is the model only: geometry, mesh and element
//! matrices; it knows no solver.

pub mod element;
pub mod mesh;

use std::collections::HashMap;

/// The 3D model: the cross-section and the rail on its fasteners, SI.
#[derive(Clone, Debug)]
pub struct Model3dSpec {
    pub section: mesh::TunnelSection,
    /// Length along the track; a whole, even number of fastener spacings.
    pub length_m: f64,
    pub rail_ei_n_m2: f64,
    pub fastener_spacing_m: f64,
    pub fastener_stiffness_n_per_m: f64,
    /// The rail's distance from the track's centreline.
    pub rail_offset_m: f64,
    /// The rail pad (the fastener's bearing on the slab): across and along the track.
    pub pad_width_m: f64,
    pub pad_length_m: f64,
    /// Shortest wavelength of the series along the track: harmonics up to 2 L / this.
    pub shortest_wavelength_m: f64,
}

/// An isotropic linear-elastic material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    pub youngs_modulus_pa: f64,
    pub poisson_ratio: f64,
}

impl Material {
    /// Constrained (oedometric) modulus E (1 - nu) / ((1 + nu)(1 - 2 nu)).
    pub fn constrained_modulus_pa(&self) -> f64 {
        let (e, nu) = (self.youngs_modulus_pa, self.poisson_ratio);
        e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu))
    }
    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))
    }
}

/// The body an element belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Region {
    Slab,
    Mat,
    Fill,
    Lining,
    Soil,
}

impl Region {
    pub const ALL: [Region; 5] = [
        Region::Slab,
        Region::Mat,
        Region::Fill,
        Region::Lining,
        Region::Soil,
    ];
    pub fn name(self) -> &'static str {
        match self {
            Region::Slab => "slab",
            Region::Mat => "mat",
            Region::Fill => "fill",
            Region::Lining => "lining",
            Region::Soil => "soil",
        }
    }
    pub fn id(self) -> u8 {
        self as u8
    }
}

/// A nine-node element: node numbers (local node 3 j + i at xi = i - 1, eta = j - 1)
/// and its body and material.
#[derive(Clone, Debug)]
pub struct Element {
    pub nodes: [usize; 9],
    pub region: Region,
    pub material: Material,
}

/// A displacement component of a node in the cross-section: x across the track
/// (horizontal), y vertical (up), z along the track.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Component {
    X = 0,
    Y = 1,
    Z = 2,
}

/// The cross-section mesh with its fixed displacement components.
#[derive(Clone, Debug, Default)]
pub struct SectionMesh {
    pub nodes: Vec<[f64; 2]>,
    pub elements: Vec<Element>,
    /// Components held at zero for every harmonic: (node, component).
    pub fixed: Vec<(usize, Component)>,
}

impl SectionMesh {
    /// Element node coordinates.
    pub fn element_xy(&self, e: usize) -> [[f64; 2]; 9] {
        let mut xy = [[0.0; 2]; 9];
        for (a, &n) in self.elements[e].nodes.iter().enumerate() {
            xy[a] = self.nodes[n];
        }
        xy
    }

    /// The nodes of the elements of a region.
    pub fn region_nodes(&self, r: Region) -> Vec<usize> {
        let mut v: Vec<usize> = self
            .elements
            .iter()
            .filter(|e| e.region == r)
            .flat_map(|e| e.nodes)
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// Fix `comps` at every node where `pred(x, y)` holds.
    pub fn fix_where(&mut self, comps: &[Component], pred: impl Fn(f64, f64) -> bool) {
        for (i, p) in self.nodes.iter().enumerate() {
            if pred(p[0], p[1]) {
                for &c in comps {
                    self.fixed.push((i, c));
                }
            }
        }
        self.fixed.sort_by_key(|&(n, c)| (n, c as u8));
        self.fixed.dedup();
    }
}

/// Builds a mesh from structured node grids, merging nodes that coincide exactly
/// (shared region boundaries are computed once and reused, so they match bit for bit).
#[derive(Default)]
pub struct MeshBuilder {
    mesh: SectionMesh,
    index: HashMap<(u64, u64), usize>,
}

fn key(p: [f64; 2]) -> (u64, u64) {
    // +0.0 and -0.0 are the same point
    ((p[0] + 0.0).to_bits(), (p[1] + 0.0).to_bits())
}

impl MeshBuilder {
    pub fn node(&mut self, p: [f64; 2]) -> usize {
        let k = key(p);
        if let Some(&i) = self.index.get(&k) {
            return i;
        }
        let i = self.mesh.nodes.len();
        self.mesh.nodes.push([p[0] + 0.0, p[1] + 0.0]);
        self.index.insert(k, i);
        i
    }

    /// Add the elements of a grid of (2 na + 1) x (2 nb + 1) points, `grid[i][j]`;
    /// returns the element numbers, row by row (`nb` rows of `na`).
    pub fn add_grid(&mut self, grid: &[Vec<[f64; 2]>], region: Region, m: Material) -> Vec<usize> {
        let ni = grid.len();
        let nj = grid[0].len();
        assert!(ni % 2 == 1 && nj % 2 == 1 && ni >= 3 && nj >= 3);
        let ids: Vec<Vec<usize>> = grid
            .iter()
            .map(|col| col.iter().map(|&p| self.node(p)).collect())
            .collect();
        let mut out = vec![];
        for b in 0..(nj - 1) / 2 {
            for a in 0..(ni - 1) / 2 {
                let mut nodes = [0; 9];
                for j in 0..3 {
                    for i in 0..3 {
                        nodes[3 * j + i] = ids[2 * a + i][2 * b + j];
                    }
                }
                out.push(self.mesh.elements.len());
                self.mesh.elements.push(Element {
                    nodes,
                    region,
                    material: m,
                });
            }
        }
        out
    }

    pub fn finish(self) -> SectionMesh {
        self.mesh
    }
}

/// A rectangle [x0, x1] x [y0, y1] as a grid of `nx` x `ny` nine-node elements (tests
/// and simple layers).
pub fn rectangle_grid(x: [f64; 2], y: [f64; 2], nx: usize, ny: usize) -> Vec<Vec<[f64; 2]>> {
    (0..=2 * nx)
        .map(|i| {
            let xi = x[0] + (x[1] - x[0]) * i as f64 / (2 * nx) as f64;
            (0..=2 * ny)
                .map(|j| [xi, y[0] + (y[1] - y[0]) * j as f64 / (2 * ny) as f64])
                .collect()
        })
        .collect()
}
