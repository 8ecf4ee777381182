//! `trackdyn calibrate-foundation`: solve the static 3D slab track–tunnel–soil model
//! under the scenario's train and find the 2D model's Winkler foundation stiffness that
//! gives the same maximum tunnel settlement (paper section 2.2). Writes
//! calibration.json (last, so a run that fails leaves none), tunnel-settlement.csv and
//! its plot, foundation-3d.vtu for ParaView and, on request, the scenario with the
//! stiffness found.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use crate::analysis::coupled::mean_wheel_load;
use crate::commands::irregularity::CommandError;
use crate::foundation3d::model::{Component, Region};
use crate::foundation3d::solver::calibration::{
    calibrate_winkler, Calibration, Model3dSpec, Prepared3d, Solved3d, Static3d, TunnelMeasure,
    CALIBRATION_TOLERANCE,
};
use crate::output::write_atomic;
use crate::plot;
use crate::scenario::foundation3d::Foundation3dFile;
use crate::scenario::foundation3d::TunnelMeasureKey;
use crate::scenario::Scenario;

#[derive(Clone, Debug)]
pub struct Options {
    pub out: PathBuf,
    /// Also write the scenario with the stiffness found to this file.
    pub write_scenario: Option<PathBuf>,
    /// Show progress bars (on a terminal).
    pub progress: bool,
    /// Also put the soil's radiation damping estimate in the written scenario.
    pub with_soil_damping: bool,
}

#[derive(Debug, Serialize)]
pub struct Position3d {
    /// What is compared: "lining-maximum" or "section-mean".
    pub measure: TunnelMeasureKey,
    /// Along the track from the train's centre.
    pub z_from_train_centre_m: f64,
    /// The lining node of the maximum (null for the section's mean).
    pub x_m: Option<f64>,
    pub y_m: Option<f64>,
}

#[derive(Debug, Serialize)]
pub struct RootFinder {
    pub method: &'static str,
    pub bracket_n_per_m2: (f64, f64),
    pub evaluations: usize,
    pub tolerance: f64,
}

#[derive(Debug, Serialize)]
pub struct MeshReport {
    pub section_nodes: usize,
    pub section_elements: usize,
    pub dof_per_harmonic: usize,
    pub harmonics: usize,
    /// Unknowns of the equivalent 3D model (DOF per harmonic times harmonics).
    pub dof_3d: usize,
    pub factor_entries_per_harmonic: usize,
    pub supernodal: bool,
    pub length_m: f64,
    pub shortest_wavelength_m: f64,
    pub fasteners: usize,
}

#[derive(Debug, Serialize)]
pub struct WallTime {
    pub mesh_s: f64,
    pub harmonics_s: f64,
    pub train_s: f64,
    pub calibration_s: f64,
    pub total_s: f64,
}

#[derive(Debug, Serialize)]
pub struct Report {
    pub scenario: String,
    pub config: String,
    /// Half model (the 2D model's value).
    pub stiffness_n_per_m2: f64,
    /// The whole tunnel section (both halves), as the paper states it (MPa = N/mm^2 = 1e6 N/m^2).
    pub stiffness_whole_section_mpa: f64,
    /// The line to put in a scenario.
    pub scenario_line: String,
    pub settlement_3d_mm: f64,
    pub settlement_3d_at: Position3d,
    pub settlement_2d_mm: f64,
    pub settlement_2d_x_from_train_centre_m: f64,
    pub relative_error: f64,
    /// The relative step in which the 2D model resolves its foundation stiffness
    /// (`foundation::foundation_resolution`); the agreement accepted is this or the
    /// root finder's tolerance, the larger.
    pub resolution: f64,
    /// Where the train stands for the maximum: its centre's distance past a fastener.
    pub train_offset_from_fastener_m: f64,
    pub rail_settlement_3d_mm: f64,
    pub rail_settlement_2d_mm: f64,
    pub wheel_load_kn: f64,
    pub wheels: usize,
    /// Radiation damping of the foundation estimated from the soil (half model, N s/m^2;
    /// `foundation3d::solver::calibration::radiation_damping_n_s_per_m2`), and its scenario line.
    pub soil_damping_n_s_per_m2: f64,
    pub soil_damping_line: String,
    pub soil_shear_wave_speed_m_s: f64,
    pub soil_youngs_modulus_mpa: f64,
    pub soil_poisson_ratio: f64,
    pub mat_stiffness_n_per_mm3: f64,
    pub root_finder: RootFinder,
    pub mesh: MeshReport,
    pub memory_estimated_bytes: usize,
    pub memory_limit_bytes: Option<usize>,
    pub wall_time_s: WallTime,
}

/// Everything the command computed, before files.
pub struct Analysis {
    pub report: Report,
    pub solved: Solved3d,
    pub static3d: Static3d,
    /// The 3D model's train centre (z) and the 2D model's (x).
    pub centre_3d_m: f64,
    pub centre_2d_m: f64,
    /// The 2D track at the calibrated stiffness and its settlement under the train.
    pub track_2d: crate::track::TrackModel,
    pub u_2d: Vec<f64>,
    /// What of the lining is compared (the node of the maximum, or the section's mean).
    pub measure: TunnelMeasure,
}

fn invalid(s: String) -> CommandError {
    CommandError::Invalid(format!("error: {s}"))
}

/// Memory available to the process (MemAvailable of /proc/meminfo), if known.
pub(crate) use crate::propagation::solve::{available_bytes, bar};

/// Wheel offsets from the train's centre (the mean of the wheel positions).
fn wheel_offsets(consist: &crate::vehicle::Consist) -> Vec<f64> {
    let offs: Vec<f64> = consist.wheel_offsets().iter().map(|w| w.2).collect();
    let c = offs.iter().sum::<f64>() / offs.len() as f64;
    offs.iter().map(|o| o - c).collect()
}

/// Solve the 3D model and calibrate.
pub fn analyse(
    sc: &Scenario,
    scenario_origin: &str,
    file: &Foundation3dFile,
    config_origin: &str,
    progress: bool,
) -> Result<Analysis, CommandError> {
    let t0 = Instant::now();
    let spec: Model3dSpec = file.model_spec(sc);
    let (prepared, limit, need, mesh) = prepare(&spec, file, config_origin, progress)?;
    let mesh_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let b = bar(
        progress,
        prepared.harmonics() as u64,
        "3D model: harmonics factored and solved",
    );
    let solved = prepared
        .solve(&|| b.inc(1))
        .map_err(|e| CommandError::Io(format!("error: {config_origin}: {e}")))?;
    b.finish_and_clear();
    let harmonics_s = t1.elapsed().as_secs_f64();

    // The train at its static wheel loads (the 10-DOF car is symmetric: the lever rule
    // gives every wheel the same share), centred on the models, at `positions` offsets
    // over half a fastener bay (the train is symmetric: that covers every position).
    let t2 = Instant::now();
    let consist = crate::run::consist(sc);
    let offs = wheel_offsets(&consist);
    let p = mean_wheel_load(&consist);
    let s = spec.fastener_spacing_m;
    let np = file.model.positions;
    let deltas: Vec<f64> = (0..np)
        .map(|i| {
            if np == 1 {
                0.0
            } else {
                0.5 * s * i as f64 / (np - 1) as f64
            }
        })
        .collect();
    let zf = solved.fastener_z[solved.fastener_z.len() / 2];
    let reach = offs.iter().fold(0.0f64, |a, o| a.max(o.abs())) + 0.5 * s;
    if zf - reach < 0.0 || zf + reach > spec.length_m {
        return Err(invalid(format!(
            "{config_origin}: model.length_m = {}: shorter than the train ({:.1} m)",
            spec.length_m,
            2.0 * reach
        )));
    }
    let worst = worst_position(
        &solved,
        file,
        &spec,
        (&offs, p),
        &deltas,
        (zf, reach),
        progress,
    )?;
    let (w3, z3, ibest, st, measure) = (
        worst.settlement_m,
        worst.z_m,
        worst.index,
        worst.static3d,
        worst.measure,
    );
    let train_s = t2.elapsed().as_secs_f64();

    let t3 = Instant::now();
    let (cal, xf, track_2d, u_2d) = calibrate_2d(sc, s, &deltas, (&offs, p), w3, progress)?;
    let calibration_s = t3.elapsed().as_secs_f64();
    let rail_2d = (0..track_2d.n_nodes)
        .map(|i| u_2d[track_2d.dof(i, crate::track::RAIL)])
        .fold(f64::NEG_INFINITY, f64::max);
    let rail_3d = st.rail_w.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let centre_3d = zf + deltas[ibest];
    let centre_2d = xf + deltas[cal.load_set_2d];
    let node_xy = match measure {
        TunnelMeasure::Node(n) => solved.prepared.mesh.mesh.nodes[n],
        TunnelMeasure::SectionMean(_) => [f64::NAN, f64::NAN],
    };
    let k = cal.stiffness_n_per_m2;
    let soil = spec.section.soil;
    // the half model radiates from half the tunnel's width
    let c_soil = 0.5
        * crate::foundation3d::solver::calibration::radiation_damping_n_s_per_m2(
            &soil,
            file.soil.density_kg_m3,
            2.0 * spec.section.lining_outer_radius_m,
        );
    let report = Report {
        scenario: scenario_origin.to_string(),
        config: config_origin.to_string(),
        stiffness_n_per_m2: k,
        stiffness_whole_section_mpa: 2.0 * k / 1e6,
        scenario_line: format!("track.foundation.stiffness_n_per_m2 = {k:.6e}"),
        settlement_3d_mm: w3 * 1e3,
        settlement_3d_at: Position3d {
            measure: file.model.tunnel_measure,
            z_from_train_centre_m: z3 - centre_3d,
            x_m: node_xy[0].is_finite().then_some(node_xy[0]),
            y_m: node_xy[1].is_finite().then_some(node_xy[1]),
        },
        settlement_2d_mm: cal.settlement_2d_m * 1e3,
        settlement_2d_x_from_train_centre_m: cal.x_2d_m - centre_2d,
        relative_error: cal.relative_error,
        resolution: cal.resolution,
        train_offset_from_fastener_m: deltas[ibest],
        rail_settlement_3d_mm: rail_3d * 1e3,
        rail_settlement_2d_mm: rail_2d * 1e3,
        wheel_load_kn: p / 1e3,
        wheels: offs.len(),
        soil_damping_n_s_per_m2: c_soil,
        soil_damping_line: format!("track.foundation.damping_n_s_per_m2 = {c_soil:.4e}"),
        soil_shear_wave_speed_m_s: (soil.shear_modulus_pa() / file.soil.density_kg_m3).sqrt(),
        soil_youngs_modulus_mpa: file.soil.youngs_modulus_mpa,
        soil_poisson_ratio: file.soil.poisson_ratio,
        mat_stiffness_n_per_mm3: file.mat_stiffness_n_per_m3(sc) / 1e9,
        root_finder: RootFinder {
            method: "Brent on ln k (argmin's BrentRoot)",
            bracket_n_per_m2: (1e3, 1e12),
            evaluations: cal.evaluations,
            tolerance: CALIBRATION_TOLERANCE,
        },
        mesh,
        memory_estimated_bytes: need,
        memory_limit_bytes: limit,
        wall_time_s: WallTime {
            mesh_s,
            harmonics_s,
            train_s,
            calibration_s,
            total_s: t0.elapsed().as_secs_f64(),
        },
    };
    Ok(Analysis {
        report,
        solved,
        static3d: st,
        centre_3d_m: centre_3d,
        centre_2d_m: centre_2d,
        track_2d,
        u_2d,
        measure,
    })
}

/// The 3D model meshed, assembled and ordered, refused if its factors would not fit in
/// the memory allowed; with that limit, the memory it needs and its size.
fn prepare(
    spec: &Model3dSpec,
    file: &Foundation3dFile,
    config_origin: &str,
    progress: bool,
) -> Result<(Prepared3d, Option<usize>, usize, MeshReport), CommandError> {
    let mb = indicatif::ProgressBar::new_spinner();
    if !progress {
        mb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    mb.set_message("3D model: meshing, assembling, ordering");
    mb.tick();
    let limit = match file.output.max_memory_gib {
        Some(g) => Some((g * 1024.0 * 1024.0 * 1024.0) as usize),
        None => available_bytes().map(|b| b / 10 * 8),
    };
    let prepared = Prepared3d::new_within(spec, limit)
        .map_err(|e| invalid(format!("{config_origin}: {e}")))?;
    mb.finish_and_clear();
    let threads = rayon::current_num_threads();
    let need = prepared.memory_bytes(threads);
    if let Some(lim) = limit {
        if need > lim {
            let gib = |b: usize| b as f64 / 1024f64.powi(3);
            return Err(invalid(format!(
                "{config_origin}: the 3D model needs about {:.2} GiB ({} harmonics of {} unknowns, \
                 {} factor entries each, on {threads} threads), more than the {:.2} GiB allowed \
                 (output.max_memory_gib, or 80 % of the memory available); lower mesh.refinement, \
                 raise mesh.shortest_wavelength_m or shorten model.length_m",
                gib(need),
                prepared.harmonics(),
                prepared.system.n,
                prepared.system.factor_len(),
                gib(lim)
            )));
        }
    }
    let mesh = MeshReport {
        section_nodes: prepared.mesh.mesh.nodes.len(),
        section_elements: prepared.mesh.mesh.elements.len(),
        dof_per_harmonic: prepared.system.n,
        harmonics: prepared.harmonics(),
        dof_3d: prepared.system.n * prepared.harmonics(),
        factor_entries_per_harmonic: prepared.system.factor_len(),
        supernodal: prepared.system.is_supernodal(),
        length_m: spec.length_m,
        shortest_wavelength_m: spec.shortest_wavelength_m,
        fasteners: prepared.n_fasteners,
    };
    Ok((prepared, limit, need, mesh))
}

/// The train position of the largest tunnel settlement in the 3D model.
struct Worst {
    settlement_m: f64,
    /// Where along the track (the lining's maximum, or the section mean's).
    z_m: f64,
    /// Which of the positions `deltas`.
    index: usize,
    static3d: Static3d,
    measure: TunnelMeasure,
}

/// The train (wheel offsets from its centre and the wheel load) at each offset of
/// `deltas` past the fastener `zf`, the lining searched within `reach` + 30 m of it.
fn worst_position(
    solved: &Solved3d,
    file: &Foundation3dFile,
    spec: &Model3dSpec,
    (offs, p): (&[f64], f64),
    deltas: &[f64],
    (zf, reach): (f64, f64),
    progress: bool,
) -> Result<Worst, CommandError> {
    let s = spec.fastener_spacing_m;
    let np = deltas.len();
    // the maximum is under the train: search the lining every half bay over the train
    // and 30 m beyond each end (the settlement falls steadily away from the train)
    let zs: Vec<f64> = {
        let n = (spec.length_m / (0.5 * s)).round() as usize;
        (0..=n)
            .map(|i| i as f64 * 0.5 * s)
            .filter(|z| (z - zf).abs() <= reach + 30.0)
            .collect()
    };
    let section_mean = match file.model.tunnel_measure {
        TunnelMeasureKey::SectionMean => {
            Some(TunnelMeasure::SectionMean(solved.section_mean_weights()))
        }
        TunnelMeasureKey::LiningMaximum => None,
    };
    let tb = bar(progress, np as u64, "3D model: train positions");
    let mut best: Option<(f64, usize, f64, usize, Static3d)> = None;
    for (i, d) in deltas.iter().enumerate() {
        let loads: Vec<(f64, f64)> = offs.iter().map(|o| (zf + d + o, p)).collect();
        let st = solved
            .static_loads(&loads)
            .map_err(|e| CommandError::Io(format!("error: {e}")))?;
        let (w, node, z) = match &section_mean {
            None => solved.lining_max(&st, &zs),
            Some(m) => {
                let v = solved.tunnel_settlement_along(&st, m, &zs);
                let (i, w) = v
                    .iter()
                    .enumerate()
                    .fold(
                        (0, f64::NEG_INFINITY),
                        |b, (i, &w)| if w > b.1 { (i, w) } else { b },
                    );
                (w, usize::MAX, zs[i])
            }
        };
        if best.as_ref().is_none_or(|b| w > b.0) {
            best = Some((w, node, z, i, st));
        }
        tb.inc(1);
    }
    tb.finish_and_clear();
    let (settlement_m, max_node, z_m, index, static3d) = best.expect("at least one position");
    Ok(Worst {
        settlement_m,
        z_m,
        index,
        static3d,
        measure: section_mean.unwrap_or(TunnelMeasure::Node(max_node)),
    })
}

/// The 2D model's foundation stiffness at which its tunnel settles as much as the 3D
/// model's (`w3`) under the same train at the same offsets past the fastener nearest
/// its middle; that fastener's position, the 2D track at that stiffness and its
/// displacements under the train.
fn calibrate_2d(
    sc: &Scenario,
    s: f64,
    deltas: &[f64],
    (offs, p): (&[f64], f64),
    w3: f64,
    progress: bool,
) -> Result<(Calibration, f64, crate::track::TrackModel, Vec<f64>), CommandError> {
    let spec2 = sc.track_spec();
    let f0 = spec2.fastener.first_m;
    let j = ((0.5 * spec2.length_m - f0) / s).round();
    let xf = f0 + j * s;
    let sets: Vec<Vec<(f64, f64)>> = deltas
        .iter()
        .map(|d| offs.iter().map(|o| (xf + d + o, p)).collect())
        .collect();
    let rb = indicatif::ProgressBar::new_spinner();
    if !progress {
        rb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let cal: Calibration = calibrate_winkler(&spec2, &sets, w3, |k, r| {
        rb.set_message(format!(
            "2D model: root finding, k = {k:.6e} N/m^2, mismatch {r:+.2e}"
        ));
        rb.tick();
    })
    .map_err(|e| CommandError::Io(format!("error: {e}")))?;
    rb.finish_and_clear();
    let mut spec_cal = spec2.clone();
    spec_cal.foundation.stiffness_n_per_m2 = cal.stiffness_n_per_m2;
    let track_2d = crate::track::TrackModel::build(&spec_cal)
        .map_err(|e| CommandError::Io(format!("error: {e}")))?;
    let u_2d = crate::analysis::moving_load::static_track_sets(
        &track_2d,
        &sets[cal.load_set_2d..=cal.load_set_2d],
    )
    .map_err(|e| CommandError::Io(format!("error: {e}")))?
    .remove(0);
    Ok((cal, xf, track_2d, u_2d))
}

/// Points (z from the train's centre in m, settlement in mm).
pub type Profile = Vec<(f64, f64)>;

/// The tunnel's settlement along the track from the train's centre: 3D (the lining
/// node of the maximum) and 2D (the tunnel beam at the calibrated stiffness).
pub fn settlement_profiles(a: &Analysis) -> (Profile, Profile) {
    let sv = &a.solved;
    let l = sv.prepared.spec.length_m;
    let h = 0.5 * sv.prepared.spec.fastener_spacing_m;
    let zs: Vec<f64> = (0..=(l / h).round() as usize)
        .map(|i| i as f64 * h)
        .collect();
    let w3 = sv.tunnel_settlement_along(&a.static3d, &a.measure, &zs);
    let p3 = zs
        .iter()
        .zip(&w3)
        .map(|(z, w)| (z - a.centre_3d_m, w * 1e3))
        .collect();
    let t = &a.track_2d;
    let p2 = (0..t.n_nodes)
        .map(|i| {
            (
                t.node_x[i] - a.centre_2d_m,
                a.u_2d[t.dof(i, crate::track::TUNNEL)] * 1e3,
            )
        })
        .collect();
    (p3, p2)
}

fn io(e: impl std::fmt::Display) -> CommandError {
    CommandError::Io(format!("error: {e}"))
}

/// Write the mesh and the displacement field (planes every `spacing` along the track)
/// as an unstructured grid of hexahedra: each nine-node quadrilateral drawn as its four
/// bilinear quarters, extruded between planes.
/// A VTK XML unstructured grid: points (x, y, z), the cells' connectivity and offsets
/// (all of one type), and the point and cell data.
pub(crate) fn unstructured_grid(
    title: String,
    (points, conn, offsets, cell_type): (Vec<f64>, Vec<u64>, Vec<u64>, vtkio::model::CellType),
    point: Vec<vtkio::model::Attribute>,
    cell: Vec<vtkio::model::Attribute>,
) -> vtkio::model::Vtk {
    use vtkio::model::*;
    let ncells = offsets.len();
    Vtk {
        version: Version::new_xml(1, 0),
        title,
        byte_order: ByteOrder::LittleEndian,
        file_path: None,
        data: DataSet::inline(UnstructuredGridPiece {
            points: IOBuffer::F64(points),
            cells: Cells {
                cell_verts: VertexNumbers::XML {
                    connectivity: conn,
                    offsets,
                },
                types: vec![cell_type; ncells],
            },
            data: Attributes { point, cell },
        }),
    }
}

/// A scalar data array of a VTK grid.
pub(crate) fn vtk_scalar(name: String, data: vtkio::model::IOBuffer) -> vtkio::model::Attribute {
    use vtkio::model::*;
    Attribute::DataArray(DataArrayBase {
        name,
        elem: ElementType::Scalars {
            num_comp: 1,
            lookup_table: None,
        },
        data,
    })
}

/// A vector data array (three components a point) of a VTK grid.
pub(crate) fn vtk_vector(name: &str, data: Vec<f64>) -> vtkio::model::Attribute {
    use vtkio::model::*;
    Attribute::DataArray(DataArrayBase {
        name: name.into(),
        elem: ElementType::Vectors,
        data: IOBuffer::F64(data),
    })
}

pub fn write_vtu(a: &Analysis, path: &Path, spacing_m: f64) -> Result<(), CommandError> {
    use vtkio::model::*;
    let sv = &a.solved;
    let mesh = &sv.prepared.mesh.mesh;
    let l = sv.prepared.spec.length_m;
    let nz = ((l / spacing_m).round() as usize).max(1);
    let zs: Vec<f64> = (0..=nz).map(|i| l * i as f64 / nz as f64).collect();
    let nn = mesh.nodes.len();
    let mut points = Vec::with_capacity(3 * nn * zs.len());
    let mut disp = Vec::with_capacity(3 * nn * zs.len());
    let mut settle = Vec::with_capacity(nn * zs.len());
    for &z in &zs {
        for (i, p) in mesh.nodes.iter().enumerate() {
            points.extend_from_slice(&[p[0], p[1], z]);
            let ux = sv.displacement(&a.static3d, i, Component::X, z);
            let uy = sv.displacement(&a.static3d, i, Component::Y, z);
            let uz = sv.displacement(&a.static3d, i, Component::Z, z);
            disp.extend_from_slice(&[ux, uy, uz]);
            settle.push(-uy * 1e3);
        }
    }
    let mut conn = vec![];
    let mut offsets = vec![];
    let mut region = vec![];
    // the four bilinear quarters of a nine-node element, counter-clockwise in (i, j)
    const QUARTERS: [[usize; 4]; 4] = [[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7]];
    for s in 0..zs.len() - 1 {
        for e in &mesh.elements {
            for q in QUARTERS {
                for plane in [s, s + 1] {
                    for &a in &q {
                        conn.push((plane * nn + e.nodes[a]) as u64);
                    }
                }
                offsets.push(conn.len() as u64);
                region.push(e.region.id() as i32);
            }
        }
    }
    let region_name = format!(
        "region ({})",
        Region::ALL
            .iter()
            .map(|r| format!("{} {}", r.id(), r.name()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let vtk = unstructured_grid(
        "trackdyn 3D slab track-tunnel-soil model, static train".into(),
        (points, conn, offsets, CellType::Hexahedron),
        vec![
            vtk_vector("displacement_m", disp),
            vtk_scalar("settlement_mm".into(), IOBuffer::F64(settle)),
        ],
        vec![vtk_scalar(region_name, IOBuffer::I32(region))],
    );
    export_vtu(vtk, path)
}

/// Export a VTK file through a temporary name, so an interrupted export leaves no file
/// that looks complete.
pub(crate) fn export_vtu(vtk: vtkio::Vtk, path: &Path) -> Result<(), CommandError> {
    let tmp = path.with_extension("tmp.vtu");
    vtk.export(&tmp)
        .map_err(|e| io(format!("{}: {e}", path.display())))?;
    std::fs::rename(&tmp, path).map_err(|e| io(format!("{}: {e}", path.display())))?;
    Ok(())
}

/// Run the command: analyse, then write the files (calibration.json last).
/// Write a scenario to `path` (`--write-scenario`) after a header of comments, in one
/// piece (a temporary name renamed when complete).
pub fn write_scenario_file(path: &Path, sc: &Scenario, header: &str) -> Result<(), CommandError> {
    let body = toml::to_string(sc).map_err(io)?;
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).ok_or_else(|| {
        invalid(format!(
            "--write-scenario {}: not a file name",
            path.display()
        ))
    })?;
    write_atomic(parent, name, format!("{header}{body}").as_bytes()).map_err(io)
}

pub fn run(
    sc: &Scenario,
    scenario_origin: &str,
    file: &Foundation3dFile,
    config_origin: &str,
    opts: &Options,
) -> Result<Report, CommandError> {
    let a = analyse(sc, scenario_origin, file, config_origin, opts.progress)?;
    std::fs::create_dir_all(&opts.out).map_err(|e| io(format!("{}: {e}", opts.out.display())))?;
    let dir = &opts.out;
    let (p3, p2) = settlement_profiles(&a);
    let mut csv = String::from("# z from the train centre (m), tunnel settlement (mm): 3D lining node of the maximum; 2D tunnel beam at the calibrated stiffness\nmodel,z_m,settlement_mm\n");
    for (z, w) in &p3 {
        csv += &format!("3d,{z},{w}\n");
    }
    for (z, w) in &p2 {
        csv += &format!("2d,{z},{w}\n");
    }
    write_atomic(dir, "tunnel-settlement.csv", csv.as_bytes()).map_err(io)?;
    let r = &a.report;
    let window = 100.0;
    let clip = |v: &[(f64, f64)]| -> Vec<(f64, f64)> {
        v.iter().filter(|p| p.0.abs() <= window).cloned().collect()
    };
    let chart = plot::Chart {
        title: format!(
            "Tunnel settlement under the static train: 3D model and the calibrated 2D model (k = {:.4e} N/m^2)",
            r.stiffness_n_per_m2
        ),
        x_label: "along the track from the train's centre (m)".into(),
        y_label: "settlement (mm)".into(),
        lines: vec![
            plot::Line {
                label: match (r.settlement_3d_at.x_m, r.settlement_3d_at.y_m) {
                    (Some(x), Some(y)) => format!(
                        "3D: lining at x = {x:.2} m, y = {y:.2} m (max {:.4} mm)",
                        r.settlement_3d_mm
                    ),
                    _ => format!("3D: mean of the lining's section (max {:.4} mm)", r.settlement_3d_mm),
                },
                points: clip(&p3),
                color: 0,
                markers: false,
            },
            plot::Line {
                label: format!("2D: tunnel beam (max {:.4} mm)", r.settlement_2d_mm),
                points: clip(&p2),
                color: 1,
                markers: false,
            },
        ],
        legend_lower_left: true,
        ..Default::default()
    };
    plot::save(&dir.join("tunnel-settlement"), &[chart], 1000, 520).map_err(io)?;
    if file.output.vtk {
        write_vtu(
            &a,
            &dir.join("foundation-3d.vtu"),
            file.output.vtk_spacing_m,
        )?;
    }
    if let Some(path) = &opts.write_scenario {
        let mut sc2 = sc.clone();
        sc2.track.foundation.stiffness_n_per_m2 = r.stiffness_n_per_m2;
        let mut lines = r.scenario_line.clone();
        if opts.with_soil_damping {
            sc2.track.foundation.damping_n_s_per_m2 = r.soil_damping_n_s_per_m2;
            lines += &format!("\n# {}", r.soil_damping_line);
        }
        let header = format!(
            "# Written by trackdyn calibrate-foundation: {scenario_origin} with\n# {lines}\n# (the 3D model {config_origin}, soil {} MPa, Poisson {}).\n",
            r.soil_youngs_modulus_mpa, r.soil_poisson_ratio
        );
        write_scenario_file(path, &sc2, &header)?;
    }
    let json = serde_json::to_string_pretty(&a.report).map_err(io)?;
    write_atomic(dir, "calibration.json", json.as_bytes()).map_err(io)?;
    Ok(a.report)
}

// The command line: the options, what the command prints and its exit code.

#[derive(clap::Args)]
pub struct CalibrateArgs {
    /// The 3D model's file (TOML; default: the paper's tunnel, `--init` writes it).
    pub config: Option<std::path::PathBuf>,
    /// Write the default 3D model file, with a comment on every key, and stop.
    #[arg(long, value_name = "FILE")]
    pub init: Option<std::path::PathBuf>,
    /// Scenario whose track, train and mat are used (default: paper-case3).
    #[arg(long)]
    pub scenario: Option<String>,
    /// Override a key of the 3D model file, e.g. --set soil.poisson_ratio=0.3.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Output directory.
    #[arg(long, default_value = "calibration")]
    pub out: std::path::PathBuf,
    /// Also write the scenario with the calibrated stiffness to this file.
    #[arg(long, value_name = "FILE")]
    pub write_scenario: Option<std::path::PathBuf>,
    /// In the written scenario, replace the foundation damping by the soil's
    /// radiation damping estimate (docs/foundation-3d.md).
    #[arg(long, requires = "write_scenario")]
    pub with_soil_damping: bool,
    /// Overwrite results already in the output directory (or the --init file).
    #[arg(long)]
    pub force: bool,
}

/// `trackdyn calibrate-foundation`.
pub fn main(a: CalibrateArgs) -> std::process::ExitCode {
    cmd_calibrate(
        a.config.as_deref(),
        a.init.as_deref(),
        a.scenario.as_deref(),
        &a.sets,
        a.out,
        (a.write_scenario, a.with_soil_damping),
        a.force,
    )
}

fn cmd_calibrate(
    config: Option<&std::path::Path>,
    init: Option<&std::path::Path>,
    scenario: Option<&str>,
    sets: &[String],
    out: std::path::PathBuf,
    (write_scenario, with_soil_damping): (Option<std::path::PathBuf>, bool),
    force: bool,
) -> std::process::ExitCode {
    use super::{fail, read_config, read_scenario, refuse_existing, write_init};
    use crate::commands::calibrate as cal;
    use crate::format;
    use crate::scenario::diagnostic::render_all;
    use crate::scenario::foundation3d;
    if let Some(path) = init {
        return write_init(path, &foundation3d::template(), force);
    }
    let (src, sc) = match read_scenario(scenario, &[]) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let (errors, _) = src.validate(&sc, &[]);
    if !errors.is_empty() {
        return fail(2, &render_all(&errors));
    }
    let (text, origin) = match read_config(config, foundation3d::TEMPLATE) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let file = match foundation3d::parse(&text, &origin, sets) {
        Ok(f) => f,
        Err(d) => return fail(2, &render_all(&d)),
    };
    if let Err(code) = refuse_existing(&out, "calibration.json", force) {
        return code;
    }
    let _ = std::fs::remove_file(out.join("calibration.json"));
    let opts = cal::Options {
        out: out.clone(),
        write_scenario: write_scenario.clone(),
        progress: std::io::IsTerminal::is_terminal(&std::io::stderr()),
        with_soil_damping,
    };
    match cal::run(&sc, &sc.name, &file, &origin, &opts) {
        Ok(r) => {
            let m = &r.mesh;
            println!(
                "3D model ({}): {} section nodes, {} elements, {} unknowns a harmonic x {} harmonics = {} unknowns ({} factor entries a harmonic, {}), {:.2} s",
                r.config,
                m.section_nodes,
                m.section_elements,
                m.dof_per_harmonic,
                m.harmonics,
                m.dof_3d,
                m.factor_entries_per_harmonic,
                if m.supernodal { "supernodal" } else { "simplicial" },
                r.wall_time_s.mesh_s + r.wall_time_s.harmonics_s
            );
            println!(
                "static train: {} wheels at {} kN; maximum tunnel settlement 3D {} mm ({}, {} m from the train's centre)",
                r.wheels,
                format::result(r.wheel_load_kn),
                format::significant(r.settlement_3d_mm, 6),
                match (r.settlement_3d_at.x_m, r.settlement_3d_at.y_m) {
                    (Some(x), Some(y)) => format!(
                        "lining at x = {} m, y = {} m",
                        format::to_places(x, 2),
                        format::to_places(y, 2)
                    ),
                    _ => "mean of the lining's section".to_string(),
                },
                format::to_places(r.settlement_3d_at.z_from_train_centre_m, 2)
            );
            println!(
                "2D model at the calibrated stiffness: {} mm (relative difference {:.1e}, its foundation stiffness resolved to {:.1e}, {} evaluations of Brent's method); rail settlement 3D {} mm, 2D {} mm",
                format::significant(r.settlement_2d_mm, 6),
                r.relative_error,
                r.resolution,
                r.root_finder.evaluations,
                format::result(r.rail_settlement_3d_mm),
                format::result(r.rail_settlement_2d_mm)
            );
            println!(
                "foundation stiffness: {:.4e} N/m^2 for the half model, {} MPa for the whole section (soil {} MPa, Poisson {})",
                r.stiffness_n_per_m2,
                format::result(r.stiffness_whole_section_mpa),
                format::input(r.soil_youngs_modulus_mpa),
                format::input(r.soil_poisson_ratio)
            );
            println!("{}", r.scenario_line);
            println!(
                "radiation damping from the soil (Lysmer's analogue, V_s = {} m/s): {} N s/m^2 for the half model, against the scenario's {}:",
                format::result(r.soil_shear_wave_speed_m_s),
                format::result(r.soil_damping_n_s_per_m2),
                format::input(sc.track.foundation.damping_n_s_per_m2)
            );
            println!("{}", r.soil_damping_line);
            if let Some(p) = &write_scenario {
                println!("wrote {}", p.display());
            }
            println!("results in {}", out.display());
            std::process::ExitCode::SUCCESS
        }
        Err(e) => super::command_failure(e),
    }
}
