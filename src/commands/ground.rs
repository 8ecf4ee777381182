//! `trackdyn ground transfer`: the 2.5D tunnel–ground model's transfer functions from
//! a unit vertical point force to the receivers, per frequency, and the point and
//! line-source transfer mobilities per one-third-octave band.
//!
//! Each frequency has its own mesh (`ground::model::section`), solved over the wavenumber by
//! the reduced model of `ground::solver::system`; the frequencies run in parallel (rayon).
//! Nothing is written until every frequency is solved; `transfer.json` is written last.

use std::path::PathBuf;

use num_complex::Complex64 as C;
use serde::Serialize;

use super::calibrate::{export_vtu, unstructured_grid, vtk_scalar, vtk_vector};
use super::irregularity::CommandError;
use crate::assess::bands::Band;
use crate::ground::model::section::{Domain, GroundMesh};
use crate::ground::solver::system::{
    respond, FrequencyResponse, SectionReceiver, SectionSource, System, XiOptions,
};
use crate::output::write_atomic;
use crate::plot;
pub(crate) use crate::propagation::solve::{
    domain, frequency_mesh, geometry_name, solve_in_parallel, Budget,
};
use crate::scenario::ground::{GeometryKey, GroundFile, SourceAt};

/// How `ground transfer` runs.
pub struct Options {
    pub out: PathBuf,
    pub force: bool,
    pub progress: bool,
    pub plots: bool,
}

/// One frequency's numbers, as transfer.json reports them.
#[derive(Clone, Debug, Serialize)]
pub struct FrequencyReport {
    pub frequency_hz: f64,
    pub band_hz: Option<f64>,
    pub element_m: f64,
    pub pml_thickness_m: f64,
    pub elements: usize,
    pub dofs: usize,
    pub memory_estimate_gib: f64,
    pub factorisations: usize,
    pub reduced_model_residual: f64,
    pub xi_max_rad_m: f64,
    pub quadrature_points: usize,
    pub quadrature_error: f64,
    pub quadrature_converged: bool,
    pub wall_s: f64,
}

/// A receiver as placed: x along the track from the source, y across, z up.
#[derive(Clone, Debug, Serialize)]
pub struct ReceiverReport {
    pub name: String,
    pub x_m: f64,
    pub y_m: f64,
    pub z_m: f64,
}

/// transfer.json.
#[derive(Clone, Debug, Serialize)]
pub struct TransferReport {
    pub status: &'static str,
    pub config: String,
    pub geometry: GeometryKey,
    pub source: SourceAt,
    /// The source's height (z, up from the ground surface; from the origin for the
    /// full space), at x = 0, y = 0 (or y = ±rail offset for the rail seats).
    pub source_z_m: f64,
    pub source_y_m: f64,
    pub receivers: Vec<ReceiverReport>,
    pub domain_half_width_m: f64,
    pub domain_depth_m: f64,
    pub frequencies: Vec<FrequencyReport>,
    pub line_source_length_m: f64,
    pub wall_s: f64,
    pub units: &'static str,
}

pub(crate) fn io(e: impl std::fmt::Display) -> CommandError {
    CommandError::Io(format!("error: {e}"))
}

pub(crate) fn invalid(s: String) -> CommandError {
    CommandError::Invalid(format!("error: {s}"))
}

/// The section's source point (x across ≥ 0, y up) for a mesh.
fn source_point(file: &GroundFile, mesh: &GroundMesh) -> Result<[f64; 2], CommandError> {
    let lm = mesh.landmarks;
    let need = |what: &str| {
        invalid(format!(
            "source.at = \"{what}\" needs model.geometry = \"tunnel\" (it is \"{}\")",
            geometry_name(file.model.geometry)
        ))
    };
    Ok(match file.source.at {
        SourceAt::SlabCentre => [0.0, lm.ok_or_else(|| need("slab-centre"))?.slab_top_y_m],
        SourceAt::RailSeats => [
            file.source.rail_offset_m,
            lm.ok_or_else(|| need("rail-seats"))?.slab_top_y_m,
        ],
        SourceAt::Invert => [
            0.0,
            lm.ok_or_else(|| need("invert"))?.lining_inner_invert_y_m,
        ],
        SourceAt::Surface => {
            if file.model.geometry == GeometryKey::FullSpace {
                return Err(invalid(
                    "source.at = \"surface\": the full space has no surface; use \"origin\"".into(),
                ));
            }
            [0.0, 0.0]
        }
        SourceAt::Origin => {
            if file.model.geometry != GeometryKey::FullSpace {
                return Err(invalid(format!(
                    "source.at = \"origin\" is the full space's source; with model.geometry = \"{}\" use \"surface\", \"slab-centre\", \"rail-seats\" or \"invert\"",
                    geometry_name(file.model.geometry)
                )));
            }
            [0.0, 0.0]
        }
    })
}

/// The line source's offsets along the track: 0, Δ, ... up to half its length.
fn line_offsets(file: &GroundFile) -> Vec<f64> {
    let half = 0.5 * file.output.line_source_length_m;
    let dx = file.output.line_source_spacing_m.min(half);
    let n = (half / dx).round().max(1.0) as usize;
    (0..=n).map(|k| half * k as f64 / n as f64).collect()
}

/// What one frequency gives: its report and the responses (receiver × offset).
struct Solved {
    report: FrequencyReport,
    source: [f64; 2],
    /// The mesh, kept when its field is written as VTK.
    mesh: Option<GroundMesh>,
    response: FrequencyResponse,
}

fn solve_frequency(
    file: &GroundFile,
    f_hz: f64,
    dom: Domain,
    offsets: &[f64],
    budget: &Budget,
) -> Result<Solved, CommandError> {
    let t0 = std::time::Instant::now();
    let ground = file.ground();
    let (mesh, z) = frequency_mesh(file, f_hz, dom)?;
    let sp = source_point(file, &mesh)?;
    let receivers: Vec<SectionReceiver> = file
        .receivers
        .iter()
        .map(|r| {
            let mut along = vec![r.along_m.abs()];
            along.extend_from_slice(offsets);
            SectionReceiver {
                point: [r.across_m.abs(), -r.depth_m],
                along_m: along,
            }
        })
        .collect();
    let omega = 2.0 * std::f64::consts::PI * f_hz;
    let c_r = crate::propagation::solve::slowest_rayleigh_speed(&ground);
    let d_min = receivers
        .iter()
        .map(|r| ((r.point[0] - sp[0]).powi(2) + (r.point[1] - sp[1]).powi(2)).sqrt())
        .fold(f64::INFINITY, f64::min)
        .max(z.element_m);
    let xi_max = crate::propagation::solve::xi_max(omega, c_r, d_min);
    let w = &file.wavenumbers;
    let opts = XiOptions {
        tolerance: w.tolerance,
        residual_tolerance: w.residual_tolerance,
        max_snapshots: w.max_snapshots,
        ..Default::default()
    };
    let src = SectionSource {
        point: sp,
        force_n: if file.source.at == SourceAt::RailSeats {
            0.5
        } else {
            1.0
        },
    };
    budget.refuse_mesh(f_hz, &mesh)?;
    let sys = System::assemble(&mesh, omega).map_err(|e| invalid(e.to_string()))?;
    let need = sys.memory_estimate_bytes();
    let _held = budget.reserve(f_hz, need)?;
    let vtk = file
        .output
        .vtk_frequencies_hz
        .iter()
        .any(|&v| (v / f_hz - 1.0).abs() < 0.02);
    let along: &[f64] = if vtk {
        std::slice::from_ref(&file.output.vtk_along_m)
    } else {
        &[]
    };
    let r = respond(sys, &mesh, f_hz, &src, &receivers, xi_max, &opts, along)
        .map_err(|e| invalid(e.to_string()))?;
    let band = Band::at(crate::units::FrequencyHz(f_hz))
        .ok()
        .map(|b| b.nominal_hz());
    Ok(Solved {
        report: FrequencyReport {
            frequency_hz: f_hz,
            band_hz: band,
            element_m: z.element_m,
            pml_thickness_m: z.pml_thickness_m,
            elements: mesh.elements.len(),
            dofs: r.dofs,
            memory_estimate_gib: r.memory_estimate_bytes / 2f64.powi(30),
            factorisations: r.snapshots.len(),
            reduced_model_residual: r.max_residual,
            xi_max_rad_m: r.xi_max_rad_m,
            quadrature_points: r.evaluations,
            quadrature_error: r.estimated_error,
            quadrature_converged: r.converged,
            wall_s: t0.elapsed().as_secs_f64(),
        },
        mesh: vtk.then_some(mesh),
        response: r,
        source: sp,
    })
}

/// The point mobility (dB re 1 (m/s)/N) and the line-source mobility (dB re 1
/// (m/s)/(N/m^0.5)) of the vertical response: 20 log10(ω|u_z(x_r)|) and
/// 10 log10(∫ ω²|u_z(x)|² dx) over the line (trapezoid, both halves).
fn mobilities(f_hz: f64, own: &[C; 3], line: &[[C; 3]], offsets: &[f64]) -> (f64, f64) {
    let omega = 2.0 * std::f64::consts::PI * f_hz;
    let point = 20.0 * (omega * own[1].norm()).log10();
    let mut e = 0.0;
    for k in 1..offsets.len() {
        let (a, b) = (line[k - 1][1].norm_sqr(), line[k][1].norm_sqr());
        e += 0.5 * (a + b) * (offsets[k] - offsets[k - 1]);
    }
    let line = 10.0 * (2.0 * omega * omega * e).log10();
    (point, line)
}

/// Run the transfer functions of a ground file and write them into `opts.out`.
pub fn transfer(
    file: &GroundFile,
    origin: &str,
    opts: &Options,
) -> Result<TransferReport, CommandError> {
    let t0 = std::time::Instant::now();
    if opts.out.join("transfer.json").exists() && !opts.force {
        return Err(invalid(format!(
            "{} holds results already; pass --force to overwrite",
            opts.out.display()
        )));
    }
    std::fs::create_dir_all(&opts.out).map_err(|e| io(format!("{}: {e}", opts.out.display())))?;
    // nothing stale may look current: transfer.json (the marker of a complete run) first
    for f in [
        "transfer.json",
        "transfer.csv",
        "mobility.csv",
        "mobility.png",
        "mobility.svg",
    ] {
        let _ = std::fs::remove_file(opts.out.join(f));
    }
    let freqs = file.frequencies_hz();
    let dom = domain(file);
    let offsets = line_offsets(file);
    let solved = solve_in_parallel(
        file,
        &freqs,
        opts.progress,
        "ground transfer",
        |i, budget| solve_frequency(file, freqs[i], dom, &offsets, budget),
    )?;
    let solved: Vec<(usize, Solved)> = solved.into_iter().enumerate().collect();
    let (tcsv, mcsv, lines_point, lines_line) = tables(file, &solved, &offsets);
    write_atomic(&opts.out, "transfer.csv", tcsv.as_bytes()).map_err(io)?;
    write_fields(file, &solved, &opts.out)?;
    write_atomic(&opts.out, "mobility.csv", mcsv.as_bytes()).map_err(io)?;
    if opts.plots {
        mobility_plots(file, freqs.len() > 1, &lines_point, &lines_line, &opts.out)?;
    }
    let sp = solved[0].1.source;
    let report = TransferReport {
        status: "complete",
        config: origin.to_string(),
        geometry: file.model.geometry,
        source: file.source.at,
        source_z_m: sp[1],
        source_y_m: sp[0],
        receivers: file
            .receivers
            .iter()
            .map(|r| ReceiverReport {
                name: r.name.clone(),
                x_m: r.along_m,
                y_m: r.across_m,
                z_m: 0.0 - r.depth_m,
            })
            .collect(),
        domain_half_width_m: dom.half_width_m,
        domain_depth_m: dom.depth_m,
        frequencies: solved.iter().map(|s| s.1.report.clone()).collect(),
        line_source_length_m: file.output.line_source_length_m,
        wall_s: t0.elapsed().as_secs_f64(),
        units: "displacement per unit force, m/N; x along the track from the source, y across from the centreline, z up from the ground surface (the full space: from the source)",
    };
    let json = serde_json::to_string_pretty(&report).map_err(io)?;
    write_atomic(&opts.out, "transfer.json", json.as_bytes()).map_err(io)?;
    Ok(report)
}

/// Points of the two mobility plots: one line a receiver.
type Lines = Vec<Vec<(f64, f64)>>;

/// transfer.csv and mobility.csv, and the points of the mobility plots.
fn tables(
    file: &GroundFile,
    solved: &[(usize, Solved)],
    offsets: &[f64],
) -> (String, String, Lines, Lines) {
    let mut tcsv =
        String::from("frequency_hz,receiver,x_m,y_m,z_m,ux_re,ux_im,uy_re,uy_im,uz_re,uz_im\n");
    let mut mcsv =
        String::from("band_hz,frequency_hz,receiver,point_mobility_db,line_source_mobility_db\n");
    let mut lines_point: Vec<Vec<(f64, f64)>> = vec![vec![]; file.receivers.len()];
    let mut lines_line: Vec<Vec<(f64, f64)>> = vec![vec![]; file.receivers.len()];
    for (_, s) in solved {
        let f = s.report.frequency_hz;
        for (ri, r) in file.receivers.iter().enumerate() {
            let u = &s.response.u[ri];
            let sign = if r.across_m < 0.0 { -1.0 } else { 1.0 };
            let along_sign = if r.along_m < 0.0 { -1.0 } else { 1.0 };
            // model components: 0 across, 1 vertical, 2 along
            let (ux, uy, uz) = (u[0][2] * along_sign, u[0][0] * sign, u[0][1]);
            tcsv += &format!(
                "{f},{},{},{},{},{:e},{:e},{:e},{:e},{:e},{:e}\n",
                r.name,
                r.along_m,
                r.across_m,
                0.0 - r.depth_m,
                ux.re,
                ux.im,
                uy.re,
                uy.im,
                uz.re,
                uz.im
            );
            let (p, l) = mobilities(f, &u[0], &u[1..], offsets);
            let band = s.report.band_hz.map_or(String::new(), |b| b.to_string());
            mcsv += &format!("{band},{f},{},{p:.3},{l:.3}\n", r.name);
            lines_point[ri].push((f, p));
            lines_line[ri].push((f, l));
        }
    }
    (tcsv, mcsv, lines_point, lines_line)
}

/// The field at the frequencies asked for, as VTK.
fn write_fields(
    file: &GroundFile,
    solved: &[(usize, Solved)],
    out: &std::path::Path,
) -> Result<(), CommandError> {
    for (_, s) in solved {
        if let (Some(mesh), Some(field)) = (&s.mesh, s.response.field.first()) {
            let name = format!(
                "ground-field-{}Hz.vtu",
                format_hz(s.report.band_hz.unwrap_or(s.report.frequency_hz))
            );
            write_vtu(
                mesh,
                field,
                s.report.frequency_hz,
                file.output.vtk_along_m,
                &out.join(name),
            )?;
        }
    }
    Ok(())
}

/// The point and line-source mobilities against frequency, one line a receiver.
fn mobility_plots(
    file: &GroundFile,
    x_log: bool,
    lines_point: &[Vec<(f64, f64)>],
    lines_line: &[Vec<(f64, f64)>],
    out: &std::path::Path,
) -> Result<(), CommandError> {
    let chart = |title: &str, y: &str, data: &[Vec<(f64, f64)>]| plot::Chart {
        title: title.into(),
        x_label: "frequency (Hz)".into(),
        y_label: y.into(),
        x_log,
        lines: file
            .receivers
            .iter()
            .zip(data)
            .enumerate()
            .map(|(i, (r, d))| plot::Line {
                label: r.name.clone(),
                points: d.clone(),
                color: i,
                markers: true,
            })
            .collect(),
        legend_lower_left: true,
        ..Default::default()
    };
    plot::save(
        &out.join("mobility"),
        &[
            chart(
                "Point transfer mobility, vertical (unit force at the source)",
                "dB re 1 (m/s)/N",
                lines_point,
            ),
            chart(
                &format!(
                    "Line-source transfer mobility ({} m line of incoherent point forces)",
                    file.output.line_source_length_m
                ),
                "dB re 1 (m/s)/(N/m^0.5)",
                lines_line,
            ),
        ],
        1000,
        900,
    )
    .map_err(io)?;
    Ok(())
}

/// The terminal's summary: each frequency's cost and each receiver's point mobility.
pub fn terminal_table(r: &TransferReport) -> String {
    let mut out = format!(
        "2.5D ground model ({}, {}): source {:?} at z = {:.3} m; domain {} m across, {} m deep, then the PML\n",
        r.config,
        geometry_name(r.geometry),
        r.source,
        r.source_z_m,
        r.domain_half_width_m,
        r.domain_depth_m
    );
    out += &format!(
        "{:>9} {:>8} {:>9} {:>6} {:>8} {:>7} {:>8}\n",
        "f (Hz)", "h (m)", "DOFs", "fact.", "residual", "quad.", "time (s)"
    );
    for f in &r.frequencies {
        out += &format!(
            "{:>9.3} {:>8.3} {:>9} {:>6} {:>8.1e} {:>7.1e} {:>8.1}{}\n",
            f.frequency_hz,
            f.element_m,
            f.dofs,
            f.factorisations,
            f.reduced_model_residual,
            f.quadrature_error,
            f.wall_s,
            if f.quadrature_converged {
                ""
            } else {
                "  (quadrature not converged)"
            }
        );
    }
    out += &format!("total {:.1} s\n", r.wall_s);
    out
}

/// A frequency in a file name: 31.5, 80, 2.512.
pub(crate) fn format_hz(f: f64) -> String {
    let t = format!("{f:.3}");
    t.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The field at one frequency as a VTK unstructured grid of the half section: points
/// (x across, y up, 0), the four bilinear quarters of every nine-node element, the
/// displacement's real and imaginary parts and its amplitude (across, vertical, along
/// in the grid's x, y, z), the medium and whether the cell is in the PML.
fn write_vtu(
    mesh: &GroundMesh,
    field: &[[C; 3]],
    f_hz: f64,
    along_m: f64,
    path: &std::path::Path,
) -> Result<(), CommandError> {
    use vtkio::model::*;
    let mut points = Vec::with_capacity(3 * mesh.nodes.len());
    let (mut re, mut im, mut amp) = (vec![], vec![], vec![]);
    for (p, u) in mesh.nodes.iter().zip(field) {
        points.extend_from_slice(&[p[0], p[1], 0.0]);
        re.extend(u.iter().map(|v| v.re));
        im.extend(u.iter().map(|v| v.im));
        amp.push(u[1].norm());
    }
    const QUARTERS: [[usize; 4]; 4] = [[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7]];
    let (mut conn, mut offsets, mut medium, mut pml) = (vec![], vec![], vec![], vec![]);
    for e in &mesh.elements {
        let c = mesh.nodes[e.nodes[4]];
        for q in QUARTERS {
            conn.extend(q.iter().map(|&a| e.nodes[a] as u64));
            offsets.push(conn.len() as u64);
            medium.push(e.medium as i32);
            pml.push(i32::from(mesh.pml.contains(c[0], c[1])));
        }
    }
    let media = mesh
        .media_names
        .iter()
        .enumerate()
        .map(|(i, n)| format!("{i} {n}"))
        .collect::<Vec<_>>()
        .join(", ");
    let vtk = unstructured_grid(
        format!(
            "trackdyn 2.5D ground model, {f_hz} Hz, {along_m} m along the track from the unit force (m/N)"
        ),
        (points, conn, offsets, CellType::Quad),
        vec![
            vtk_vector("displacement_re_m_per_n", re),
            vtk_vector("displacement_im_m_per_n", im),
            vtk_scalar("vertical_amplitude_m_per_n".into(), IOBuffer::F64(amp)),
        ],
        vec![
            vtk_scalar(format!("medium ({media})"), IOBuffer::I32(medium)),
            vtk_scalar("pml".into(), IOBuffer::I32(pml)),
        ],
    );
    export_vtu(vtk, path)
}

// The command line: the options, what the command prints and its exit code.

/// `ground WHAT`.
#[derive(clap::Subcommand)]
pub enum GroundCmd {
    /// Transfer functions from a unit vertical point force (on the slab, at the invert,
    /// on the surface) to the receivers: transfer.csv, the point and line-source
    /// transfer mobilities per one-third-octave band (mobility.csv, plots), transfer.json.
    Transfer {
        /// The ground model's file (TOML; default: the paper's tunnel in the paper's
        /// soil, `--init` writes it).
        config: Option<std::path::PathBuf>,
        /// Write the default file, with a comment on every key, and stop.
        #[arg(long, value_name = "FILE")]
        init: Option<std::path::PathBuf>,
        /// Override a key, e.g. --set soil.halfspace.loss_factor=0.1 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Output directory.
        #[arg(long, default_value = "ground")]
        out: std::path::PathBuf,
        /// Overwrite results already in the output directory (or the --init file).
        #[arg(long)]
        force: bool,
        /// Skip the plots.
        #[arg(long)]
        no_plots: bool,
    },
    /// The tunnel's dynamic impedance per unit length (the ring as a rigid body, the
    /// invert) against frequency and wavenumber, the equivalent Winkler foundation of the
    /// 2D model's tunnel beam, and the spring and dashpot fitted over a band as scenario
    /// lines: impedance.csv, winkler.csv, plots, impedance.json.
    Impedance {
        /// The ground model's file (TOML; default: the paper's tunnel in the paper's
        /// soil, `--init` writes it; its `[impedance]` table).
        config: Option<std::path::PathBuf>,
        /// Write the default file, with a comment on every key, and stop.
        #[arg(long, value_name = "FILE")]
        init: Option<std::path::PathBuf>,
        /// Override a key, e.g. --set impedance.fit_lowest_hz=20 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Output directory.
        #[arg(long, default_value = "impedance")]
        out: std::path::PathBuf,
        /// Also write this scenario (a file or an embedded name; default: paper-case3)
        /// with the fitted spring and dashpot as its tunnel foundation.
        #[arg(long, value_name = "FILE")]
        write_scenario: Option<std::path::PathBuf>,
        /// The scenario --write-scenario starts from.
        #[arg(long, requires = "write_scenario")]
        scenario: Option<String>,
        /// Overwrite results already in the output directory (or the --init file).
        #[arg(long)]
        force: bool,
        /// Skip the plots.
        #[arg(long)]
        no_plots: bool,
    },
}

/// `trackdyn ground transfer|impedance`.
pub fn main(what: GroundCmd) -> std::process::ExitCode {
    match what {
        GroundCmd::Transfer {
            config,
            init,
            sets,
            out,
            force,
            no_plots,
        } => cmd_ground(
            GroundWhat::Transfer,
            config.as_deref(),
            init.as_deref(),
            &sets,
            out,
            (force, no_plots),
        ),
        GroundCmd::Impedance {
            config,
            init,
            sets,
            out,
            write_scenario,
            scenario,
            force,
            no_plots,
        } => cmd_ground(
            GroundWhat::Impedance {
                write_scenario,
                scenario,
            },
            config.as_deref(),
            init.as_deref(),
            &sets,
            out,
            (force, no_plots),
        ),
    }
}

enum GroundWhat {
    Transfer,
    Impedance {
        write_scenario: Option<std::path::PathBuf>,
        scenario: Option<String>,
    },
}

fn cmd_ground(
    what: GroundWhat,
    config: Option<&std::path::Path>,
    init: Option<&std::path::Path>,
    sets: &[String],
    out: std::path::PathBuf,
    (force, no_plots): (bool, bool),
) -> std::process::ExitCode {
    use super::{fail, read_config, read_scenario, refuse_existing, write_init};
    use crate::commands::ground as gr;
    use crate::commands::ground_impedance as gi;
    use crate::scenario::diagnostic::render_all;
    use crate::scenario::ground;
    if let Some(path) = init {
        return write_init(path, &ground::template(), force);
    }
    let (text, origin) = match read_config(config, ground::TEMPLATE) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let file = match ground::parse(&text, &origin, sets) {
        Ok(f) => f,
        Err(d) => return fail(2, &render_all(&d)),
    };
    let marker = match what {
        GroundWhat::Transfer => "transfer.json",
        GroundWhat::Impedance { .. } => "impedance.json",
    };
    // the scenario to write is read and checked before the run
    let start = match &what {
        GroundWhat::Impedance {
            write_scenario: Some(_),
            scenario,
        } => match read_scenario(scenario.as_deref(), &[]) {
            Ok((src, sc)) => {
                let (errors, _) = src.validate(&sc, &[]);
                if !errors.is_empty() {
                    return fail(2, &render_all(&errors));
                }
                Some((src, sc))
            }
            Err(code) => return code,
        },
        _ => None,
    };
    if let Err(code) = refuse_existing(&out, marker, force) {
        return code;
    }
    let opts = gr::Options {
        out: out.clone(),
        force: true,
        progress: std::io::IsTerminal::is_terminal(&std::io::stderr()),
        plots: !no_plots,
    };
    let result = match &what {
        GroundWhat::Transfer => gr::transfer(&file, &origin, &opts).map(|r| gr::terminal_table(&r)),
        GroundWhat::Impedance { write_scenario, .. } => {
            gi::run(&file, &origin, &opts).and_then(|r| {
                let mut table = gi::terminal_table(&r);
                if let (Some(path), Some((src, sc))) = (write_scenario, &start) {
                    let mut sc2 = sc.clone();
                    sc2.track.foundation.stiffness_n_per_m2 = r.fit.stiffness_n_per_m2;
                    sc2.track.foundation.damping_n_s_per_m2 = r.fit.damping_n_s_per_m2;
                    let header = format!(
                        "# Written by trackdyn ground impedance: {} with the tunnel foundation\n# fitted over {}-{} Hz from the 2.5D ground model {origin}:\n# {}\n# {}\n",
                        src.origin,
                        r.fit.lowest_hz,
                        r.fit.highest_hz,
                        r.fit.scenario_lines[0],
                        r.fit.scenario_lines[1]
                    );
                    crate::commands::calibrate::write_scenario_file(path, &sc2, &header)?;
                    table += &format!("scenario with this foundation in {}\n", path.display());
                }
                Ok(table)
            })
        }
    };
    match result {
        Ok(table) => {
            print!("{table}");
            println!("wrote {}", out.display());
            std::process::ExitCode::SUCCESS
        }
        Err(e) => super::command_failure(e),
    }
}
