//! Solving the 2.5D ground model's frequencies: the mesh of each, the memory budget
//! they share, and the parallel loop over them (rayon), for `ground transfer`,
//! `ground impedance` and the receivers' transfer functions.

use rayon::prelude::*;

use super::GroundRunError;
use crate::ground::model::section::{build, sizing, Domain, Geometry, GroundMesh, Sizing};
use crate::scenario::ground::{GeometryKey, GroundFile};

fn invalid(s: String) -> GroundRunError {
    GroundRunError::Invalid(format!("error: {s}"))
}

/// The memory available (MemAvailable of /proc/meminfo), bytes.
pub fn available_bytes() -> Option<usize> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: usize = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// A progress bar on stderr, or a hidden one.
pub fn bar(show: bool, len: u64, what: &str) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new(len);
    b.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} {msg} [{bar:40}] {pos}/{len}, {eta} left",
        )
        .expect("template")
        .progress_chars("=> "),
    );
    b.set_message(what.to_string());
    b
}

/// The file's geometry's name, as in the file.
pub fn geometry_name(g: GeometryKey) -> &'static str {
    match g {
        GeometryKey::Tunnel => "tunnel",
        GeometryKey::HalfSpace => "half-space",
        GeometryKey::FullSpace => "full-space",
    }
}

/// The physical domain of a ground file.
pub fn domain(file: &GroundFile) -> Domain {
    let (half_width_m, depth_m) = file.domain();
    Domain {
        half_width_m,
        depth_m,
    }
}

/// The memory the frequencies solved at once may take together: a frequency waits
/// until its estimate fits beside the others', and one that cannot fit alone is refused.
pub struct Budget {
    limit_bytes: f64,
    used: std::sync::Mutex<f64>,
    freed: std::sync::Condvar,
}

/// A reservation, returned when dropped.
pub struct Held<'a> {
    budget: &'a Budget,
    bytes: f64,
}

impl Drop for Held<'_> {
    fn drop(&mut self) {
        let mut u = self.budget.used.lock().unwrap_or_else(|e| e.into_inner());
        *u -= self.bytes;
        self.budget.freed.notify_all();
    }
}

impl Budget {
    pub fn new(limit_bytes: f64) -> Self {
        Budget {
            limit_bytes,
            used: std::sync::Mutex::new(0.0),
            freed: std::sync::Condvar::new(),
        }
    }

    /// Refuse a mesh before it is assembled when its size alone says it cannot fit:
    /// about 220 kB an element (the paper's tunnel: 6.6 GiB estimated for the 37 000
    /// elements at 80 Hz, 10.7 GiB for 58 000 at 100 Hz, 186 and 193 kB each), so that a
    /// frequency far too high is refused in a second, not after assembling for minutes.
    pub fn refuse_mesh(&self, f_hz: f64, mesh: &GroundMesh) -> Result<(), GroundRunError> {
        let bytes = 2.2e5 * mesh.elements.len() as f64;
        if bytes > self.limit_bytes {
            return Err(invalid(format!(
                "the model at {f_hz:.3} Hz ({} elements) needs about {:.1} GiB, more than the {:.2} GiB allowed (output.max_memory_gib, or the memory available); use fewer mesh.elements_per_wavelength, a lower frequency or a smaller domain",
                mesh.elements.len(),
                bytes / 2f64.powi(30),
                self.limit_bytes / 2f64.powi(30)
            )));
        }
        Ok(())
    }

    pub fn reserve(&self, f_hz: f64, bytes: f64) -> Result<Held<'_>, GroundRunError> {
        if bytes > self.limit_bytes {
            return Err(invalid(format!(
                "the model at {f_hz:.3} Hz needs about {:.2} GiB, more than the {:.2} GiB allowed (output.max_memory_gib, or the memory available); use fewer mesh.elements_per_wavelength, a lower frequencies.highest_band_hz or a smaller domain",
                bytes / 2f64.powi(30),
                self.limit_bytes / 2f64.powi(30)
            )));
        }
        let mut u = self.used.lock().unwrap_or_else(|e| e.into_inner());
        while *u + bytes > self.limit_bytes {
            u = self.freed.wait(u).unwrap_or_else(|e| e.into_inner());
        }
        *u += bytes;
        Ok(Held {
            budget: self,
            bytes,
        })
    }
}

/// Solve every frequency, two at a time (rayon), the highest first (they cost most),
/// within the file's memory budget (`output.max_memory_gib`, or what is available),
/// with a progress bar; the results in the frequencies' order, or the first error.
pub fn solve_in_parallel<T: Send, E: Send>(
    file: &GroundFile,
    freqs: &[f64],
    progress: bool,
    what: &str,
    solve: impl Fn(usize, &Budget) -> Result<T, E> + Sync,
) -> Result<Vec<T>, E> {
    let limit = file
        .output
        .max_memory_gib
        .map(|g| g * 2f64.powi(30))
        .or_else(|| available_bytes().map(|b| b as f64))
        .unwrap_or(f64::INFINITY);
    let pb = bar(
        progress,
        freqs.len() as u64,
        &format!("{what}: frequencies"),
    );
    let mut order: Vec<usize> = (0..freqs.len()).collect();
    order.sort_by(|&a, &b| freqs[b].total_cmp(&freqs[a]));
    let budget = Budget::new(limit);
    let mut solved: Vec<(usize, Result<T, E>)> = order
        .par_iter()
        .map(|&i| {
            let r = solve(i, &budget);
            pb.inc(1);
            (i, r)
        })
        .collect();
    pb.finish_and_clear();
    solved.sort_by_key(|s| s.0);
    solved.into_iter().map(|(_, r)| r).collect()
}

/// The mesh of one frequency and its sizes.
pub fn frequency_mesh(
    file: &GroundFile,
    f_hz: f64,
    dom: Domain,
) -> Result<(GroundMesh, Sizing), GroundRunError> {
    let ground = file.ground();
    let z = sizing(
        &ground,
        f_hz,
        file.mesh.elements_per_wavelength,
        file.mesh.max_element_m,
        file.pml.thickness_wavelengths,
        file.pml.nepers,
    );
    let geometry = match file.model.geometry {
        GeometryKey::Tunnel => Geometry::Tunnel(file.tunnel()),
        GeometryKey::HalfSpace => Geometry::HalfSpace,
        GeometryKey::FullSpace => Geometry::FullSpace,
    };
    let mesh = build(&geometry, &ground, dom, z).map_err(|e| invalid(e.to_string()))?;
    Ok((mesh, z))
}

/// The slowest Rayleigh speed of the ground's media, m/s.
pub fn slowest_rayleigh_speed(ground: &crate::ground::model::section::Ground) -> f64 {
    ground
        .solids()
        .map(|s| {
            crate::ground::model::material::rayleigh_speed(s.poisson_ratio) * s.shear_speed().re
        })
        .fold(f64::INFINITY, f64::min)
}

/// The largest wavenumber of the inverse transform at ω: beyond the slowest Rayleigh
/// wave's by 10 %, and by 10/d for the near field of the closest receiver, d from the
/// source.
pub fn xi_max(omega: f64, rayleigh_speed_m_s: f64, closest_m: f64) -> f64 {
    1.1 * omega / rayleigh_speed_m_s + 10.0 / closest_m
}
