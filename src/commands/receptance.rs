//! `trackdyn receptance`: the track's point and transfer receptances for a unit
//! harmonic force on the rail above a fastener and at mid-span, on a logarithmic
//! frequency grid; CSV, JSON with the resonances found and their hand estimates, and a
//! plot. Beside them, on discrete fasteners, the rail's point receptances with the
//! Euler–Bernoulli and with the Timoshenko rail, each with its pinned–pinned and
//! rail-on-pads resonances, in one plot.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use crate::analysis::receptance::{self, Estimates, Peak, PointReceptance, BEAMS};
use crate::commands::irregularity::CommandError;
use crate::output::write_atomic;
use crate::plot;
use crate::scenario::{BeamKind, Scenario};
use crate::track::{FastenerModel, TrackModel};
use crate::units::FrequencyHz;

#[derive(Clone, Debug)]
pub struct Options {
    /// Where to load the rail (the nearest fastener and the mid-span after it); None:
    /// the first observation point.
    pub at_m: Option<f64>,
    pub band_hz: (f64, f64),
    pub per_decade: usize,
    pub out: PathBuf,
}

/// A resonance found on one curve, named after the nearest hand estimate.
#[derive(Clone, Debug, Serialize)]
pub struct Resonance {
    pub load: String,
    pub response: String,
    #[serde(flatten)]
    pub peak: Peak,
    /// The estimate it lies nearest to (within a factor 1.5), or None.
    pub nearest_estimate: Option<String>,
}

/// One rail beam's point receptances and the two resonances that tell the rails apart.
#[derive(Clone, Debug, Serialize)]
pub struct RailResonances {
    /// "euler-bernoulli" or "timoshenko".
    pub beam: &'static str,
    /// The beam the scenario itself asks for.
    pub scenario_beam: bool,
    /// The pinned–pinned resonance: the peak of the mid-span point receptance nearest
    /// its estimate (within a factor 1.5); None when the band holds none.
    pub pinned_pinned_hz: Option<f64>,
    pub pinned_pinned_estimate_hz: f64,
    /// The rail-on-pads resonance: the peak of the point receptance above the fastener
    /// nearest the rail-on-fasteners estimate.
    pub rail_on_pads_hz: Option<f64>,
    pub rail_on_pads_estimate_hz: f64,
    #[serde(skip)]
    pub fastener: Vec<faer::c64>,
    #[serde(skip)]
    pub mid_span: Vec<faer::c64>,
}

#[derive(Debug, Serialize)]
pub struct Report {
    pub scenario: String,
    pub fastener_x_m: f64,
    pub mid_span_x_m: f64,
    pub frequencies: usize,
    pub band_hz: (f64, f64),
    pub estimates: Estimates,
    pub resonances: Vec<Resonance>,
    /// Both rails side by side (discrete fasteners only; empty otherwise).
    pub rails: Vec<RailResonances>,
    pub wall_time_s: f64,
    #[serde(skip)]
    pub files: Vec<PathBuf>,
}

/// Parse `LOW:HIGH` (Hz).
pub fn parse_band(s: &str) -> Result<(f64, f64), CommandError> {
    let bad = || {
        CommandError::Invalid(format!(
            "error: --band = {s}: must be LOW:HIGH in Hz with 0 < LOW < HIGH, for example 1:5000"
        ))
    };
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let lo: f64 = a.trim().parse().map_err(|_| bad())?;
    let hi: f64 = b.trim().parse().map_err(|_| bad())?;
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        return Err(bad());
    }
    Ok((lo, hi))
}

/// Check the options against the scenario, before anything is computed.
pub fn check(sc: &Scenario, opts: &Options) -> Result<f64, CommandError> {
    let len = sc.track.length_m;
    let x = opts
        .at_m
        .or_else(|| sc.output.observation_points_m.first().copied())
        .unwrap_or(len / 2.0);
    if !(x.is_finite() && (0.0..=len).contains(&x)) {
        return Err(CommandError::Invalid(format!(
            "error: --at = {x}: off the track; the rail runs from 0 to {len} m"
        )));
    }
    if opts.per_decade < 10 || opts.per_decade > 10_000 {
        return Err(CommandError::Invalid(format!(
            "error: --per-decade = {}: must be 10 to 10000",
            opts.per_decade
        )));
    }
    Ok(x)
}

/// The name of the estimate nearest `f` within a factor 1.5.
fn nearest(e: &Estimates, f: f64) -> Option<String> {
    [
        ("track on foundation", e.track_on_foundation_hz),
        ("slab on mat", e.slab_on_mat_hz),
        ("rail on fasteners", e.rail_on_fasteners_hz),
        ("pinned-pinned", e.pinned_pinned_hz),
    ]
    .iter()
    .map(|(n, v)| (n, (f / v).ln().abs()))
    .filter(|(_, d)| *d < 1.5f64.ln())
    .min_by(|a, b| a.1.total_cmp(&b.1))
    .map(|(n, _)| n.to_string())
}

/// The receptances of a scenario's track at its two load positions, with the hand
/// estimates and the resonances found: what `run` writes, and the Python package
/// returns.
pub struct Analysis {
    pub frequencies: Vec<FrequencyHz>,
    /// The names of the two loads ("fastener", "mid_span"; "load1", "load2" on
    /// smeared fasteners), in the order of `receptances`.
    pub loads: [&'static str; 2],
    pub receptances: Vec<PointReceptance>,
    pub estimates: Estimates,
    pub resonances: Vec<Resonance>,
    /// The Euler–Bernoulli and the Timoshenko rail (discrete fasteners only).
    pub rails: Vec<RailResonances>,
}

fn beam_name(b: BeamKind) -> &'static str {
    match b {
        BeamKind::EulerBernoulli => "euler-bernoulli",
        BeamKind::Timoshenko => "timoshenko",
    }
}

/// The peak of `values` nearest `estimate` within a factor 1.5 (3 dB prominence).
fn peak_near(freqs: &[FrequencyHz], values: &[faer::c64], estimate: f64) -> Option<f64> {
    receptance::peaks(freqs, values, 3.0)
        .into_iter()
        .map(|p| (p.frequency_hz, (p.frequency_hz / estimate).ln().abs()))
        .filter(|(_, d)| *d < 1.5f64.ln())
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(f, _)| f)
}

/// The rail's point receptances above the fastener and at mid-span with each beam,
/// the scenario's own from `own`, the other computed here.
fn both_rails(
    sc: &Scenario,
    own: &[PointReceptance],
    freqs: &[FrequencyHz],
) -> Result<Vec<RailResonances>, CommandError> {
    let mut out = Vec::new();
    for beam in [BeamKind::EulerBernoulli, BeamKind::Timoshenko] {
        let mine = beam == sc.track.rail.beam;
        let mut other = sc.clone();
        other.track.rail.beam = beam;
        let track = TrackModel::build(&other.track_spec())
            .map_err(|e| CommandError::Invalid(format!("error: {e}")))?;
        let r = if mine {
            own.to_vec()
        } else {
            receptance::receptances(&track, &[own[0].x_m, own[1].x_m], freqs)
                .map_err(|e| CommandError::Io(format!("error: {e}")))?
        };
        let est = receptance::estimates(&track, r[0].x_m);
        out.push(RailResonances {
            beam: beam_name(beam),
            scenario_beam: mine,
            pinned_pinned_hz: peak_near(freqs, &r[1].values[0], est.pinned_pinned_hz),
            pinned_pinned_estimate_hz: est.pinned_pinned_hz,
            rail_on_pads_hz: peak_near(freqs, &r[0].values[0], est.rail_on_fasteners_hz),
            rail_on_pads_estimate_hz: est.rail_on_fasteners_hz,
            fastener: r[0].values[0].clone(),
            mid_span: r[1].values[0].clone(),
        });
    }
    Ok(out)
}

pub fn analyse(sc: &Scenario, opts: &Options) -> Result<Analysis, CommandError> {
    let x = check(sc, opts)?;
    let track = TrackModel::build(&sc.track_spec())
        .map_err(|e| CommandError::Invalid(format!("error: {e}")))?;
    let (xf, xm) = receptance::load_positions(&track, x);
    let freqs = receptance::log_grid(
        FrequencyHz(opts.band_hz.0),
        FrequencyHz(opts.band_hz.1),
        opts.per_decade,
    );
    let r = receptance::receptances(&track, &[xf, xm], &freqs)
        .map_err(|e| CommandError::Io(format!("error: {e}")))?;
    let est = receptance::estimates(&track, r[0].x_m);
    let loads = if track.spec.fastener.model == FastenerModel::Discrete {
        ["fastener", "mid_span"]
    } else {
        ["load1", "load2"]
    };
    let mut resonances = Vec::new();
    for (j, p) in r.iter().enumerate() {
        for (b, (name, _)) in BEAMS.iter().enumerate() {
            // Peaks of at least 3 dB, within 40 dB of the curve's largest value.
            let top = p.values[b].iter().map(|v| v.norm()).fold(0.0, f64::max);
            for peak in receptance::peaks(&freqs, &p.values[b], 3.0)
                .into_iter()
                .filter(|k| k.magnitude_m_per_n >= 1e-2 * top)
            {
                resonances.push(Resonance {
                    load: loads[j].into(),
                    response: name.to_string(),
                    nearest_estimate: nearest(&est, peak.frequency_hz),
                    peak,
                });
            }
        }
    }
    let rails = if track.spec.fastener.model == FastenerModel::Discrete {
        both_rails(sc, &r, &freqs)?
    } else {
        Vec::new()
    };
    Ok(Analysis {
        frequencies: freqs,
        loads,
        receptances: r,
        estimates: est,
        resonances,
        rails,
    })
}

/// Analyse and write receptance.csv, the plot and receptance.json into `opts.out`.
pub fn run(sc: &Scenario, opts: &Options) -> Result<Report, CommandError> {
    let t0 = Instant::now();
    let Analysis {
        frequencies: freqs,
        loads,
        receptances: r,
        estimates: est,
        resonances,
        rails,
    } = analyse(sc, opts)?;
    std::fs::create_dir_all(&opts.out).map_err(|e| {
        CommandError::Io(format!("error: cannot create {}: {e}", opts.out.display()))
    })?;
    let mut files = Vec::new();
    let io = |e: crate::output::OutputError| CommandError::Io(format!("error: {e}"));
    write_atomic(
        &opts.out,
        "receptance.csv",
        csv(&freqs, &r, &loads).as_bytes(),
    )
    .map_err(io)?;
    files.push(opts.out.join("receptance.csv"));
    files.extend(draw(&opts.out, &freqs, &r, &loads, &resonances)?);
    if !rails.is_empty() {
        write_atomic(
            &opts.out,
            "receptance-rails.csv",
            rails_csv(&freqs, &rails).as_bytes(),
        )
        .map_err(io)?;
        files.push(opts.out.join("receptance-rails.csv"));
        files.extend(draw_rails(&opts.out, &freqs, &rails)?);
    }
    let mut report = Report {
        scenario: sc.name.clone(),
        fastener_x_m: r[0].x_m,
        mid_span_x_m: r[1].x_m,
        frequencies: freqs.len(),
        band_hz: opts.band_hz,
        estimates: est,
        resonances,
        rails,
        wall_time_s: 0.0,
        files,
    };
    report.wall_time_s = t0.elapsed().as_secs_f64();
    let js = serde_json::to_string_pretty(&report).expect("json");
    write_atomic(&opts.out, "receptance.json", js.as_bytes()).map_err(io)?;
    report.files.push(opts.out.join("receptance.json"));
    Ok(report)
}

fn csv(freqs: &[FrequencyHz], r: &[PointReceptance], loads: &[&str; 2]) -> String {
    let mut s = String::from("frequency_hz");
    for l in loads {
        for (b, _) in BEAMS {
            s.push_str(&format!(",{l}_{b}_magnitude_m_per_n,{l}_{b}_phase_deg"));
        }
    }
    s.push('\n');
    for (i, f) in freqs.iter().enumerate() {
        s.push_str(&format!("{:.6e}", f.0));
        for p in r {
            for b in 0..3 {
                let v = p.values[b][i];
                s.push_str(&format!(",{:.6e},{:.3}", v.norm(), v.arg().to_degrees()));
            }
        }
        s.push('\n');
    }
    s
}

/// An empty log-log chart of receptance magnitudes against frequency.
fn magnitude_chart(title: &str) -> plot::Chart {
    plot::Chart {
        title: title.into(),
        x_label: "frequency (Hz)".into(),
        y_label: "|displacement / force| (m/N)".into(),
        x_log: true,
        y_log: true,
        legend_lower_left: true,
        ..Default::default()
    }
}

fn draw(
    dir: &Path,
    freqs: &[FrequencyHz],
    r: &[PointReceptance],
    loads: &[&str; 2],
    res: &[Resonance],
) -> Result<Vec<PathBuf>, CommandError> {
    let mut mag = magnitude_chart("Receptance for a unit force on the rail");
    let mut phase = plot::Chart {
        title: "Phase of the rail point receptance".into(),
        x_label: "frequency (Hz)".into(),
        y_label: "phase (degrees)".into(),
        x_log: true,
        ..Default::default()
    };
    for (j, p) in r.iter().enumerate() {
        for (b, (name, _)) in BEAMS.iter().enumerate() {
            mag.lines.push(plot::Line {
                label: format!("{name}, force at {}", loads[j].replace('_', "-")),
                points: freqs
                    .iter()
                    .zip(&p.values[b])
                    .map(|(f, v)| (f.0, v.norm()))
                    .collect(),
                color: 3 * j + b,
                markers: false,
            });
        }
        phase.lines.push(plot::Line {
            label: format!("rail, force at {}", loads[j].replace('_', "-")),
            points: freqs
                .iter()
                .zip(&p.values[0])
                .map(|(f, v)| (f.0, v.arg().to_degrees()))
                .collect(),
            color: 3 * j,
            markers: false,
        });
    }
    // One marker series a named resonance, its name and frequencies in the legend.
    let mut names: Vec<&str> = res
        .iter()
        .filter_map(|x| x.nearest_estimate.as_deref())
        .collect();
    names.sort();
    names.dedup();
    for (i, name) in names.iter().enumerate() {
        let found: Vec<&Resonance> = res
            .iter()
            .filter(|x| x.nearest_estimate.as_deref() == Some(*name))
            .collect();
        let mut freqs_hz: Vec<String> = Vec::new();
        for x in &found {
            let f = crate::format::result(x.peak.frequency_hz);
            if !freqs_hz.contains(&f) {
                freqs_hz.push(f);
            }
        }
        mag.lines.push(plot::Line {
            label: format!("{name}: {} Hz", freqs_hz.join(", ")),
            points: found
                .iter()
                .map(|x| (x.peak.frequency_hz, x.peak.magnitude_m_per_n))
                .collect(),
            color: 6 + (i % 2),
            markers: true,
        });
    }
    plot::save(&dir.join("receptance"), &[mag, phase], 1000, 520)
        .map_err(|e| CommandError::Io(format!("error: {e}")))
}

fn rails_csv(freqs: &[FrequencyHz], rails: &[RailResonances]) -> String {
    let mut s = String::from("frequency_hz");
    for r in rails {
        let b = r.beam.replace('-', "_");
        for load in ["fastener", "mid_span"] {
            s.push_str(&format!(
                ",{b}_{load}_rail_magnitude_m_per_n,{b}_{load}_rail_phase_deg"
            ));
        }
    }
    s.push('\n');
    for (i, f) in freqs.iter().enumerate() {
        s.push_str(&format!("{:.6e}", f.0));
        for r in rails {
            for v in [r.fastener[i], r.mid_span[i]] {
                s.push_str(&format!(",{:.6e},{:.3}", v.norm(), v.arg().to_degrees()));
            }
        }
        s.push('\n');
    }
    s
}

/// The rail's point receptances with both beams in one plot, each rail's pinned-pinned
/// and rail-on-pads resonances marked and named with their frequencies.
fn draw_rails(
    dir: &Path,
    freqs: &[FrequencyHz],
    rails: &[RailResonances],
) -> Result<Vec<PathBuf>, CommandError> {
    let mut mag = magnitude_chart("Rail point receptance: Euler-Bernoulli and Timoshenko rail");
    let at = |v: &[faer::c64], f: f64| -> f64 {
        // The curve's value at the grid point nearest f (for the marker).
        let i = freqs
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 .0 / f).ln().abs().total_cmp(&(b.1 .0 / f).ln().abs()))
            .map(|(i, _)| i)
            .unwrap_or(0);
        v[i].norm()
    };
    for (k, r) in rails.iter().enumerate() {
        for (j, (load, v)) in [("above a fastener", &r.fastener), ("mid-span", &r.mid_span)]
            .into_iter()
            .enumerate()
        {
            mag.lines.push(plot::Line {
                label: format!("{} rail, {load}", r.beam),
                points: freqs.iter().zip(v).map(|(f, v)| (f.0, v.norm())).collect(),
                color: 3 * k + j,
                markers: false,
            });
        }
        let mut marks = Vec::new();
        let mut names = Vec::new();
        if let Some(f) = r.pinned_pinned_hz {
            marks.push((f, at(&r.mid_span, f)));
            names.push(format!("pinned-pinned {} Hz", crate::format::result(f)));
        }
        if let Some(f) = r.rail_on_pads_hz {
            marks.push((f, at(&r.fastener, f)));
            names.push(format!("rail on pads {} Hz", crate::format::result(f)));
        }
        if !marks.is_empty() {
            mag.lines.push(plot::Line {
                label: format!("{}: {}", r.beam, names.join(", ")),
                points: marks,
                color: 3 * k + 2,
                markers: true,
            });
        }
    }
    plot::save(&dir.join("receptance-rails"), &[mag], 1000, 560)
        .map_err(|e| CommandError::Io(format!("error: {e}")))
}

// The command line: the options, what the command prints and its exit code.

#[derive(clap::Args)]
pub struct ReceptanceArgs {
    /// Scenario file or embedded scenario name (default: paper-case3).
    pub scenario: Option<String>,
    /// Where to load the rail, m: the fastener nearest it and the mid-span after it
    /// (default: the first observation point).
    #[arg(long)]
    pub at: Option<f64>,
    /// Frequency range LOW:HIGH, Hz.
    #[arg(long, default_value = "1:5000")]
    pub band: String,
    /// Frequencies a decade (logarithmic grid).
    #[arg(long, default_value_t = 200)]
    pub per_decade: usize,
    /// Override a scenario key, e.g. --set track.mat.zones[0].stiffness_n_per_mm3=0.02.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Output directory.
    #[arg(long, default_value = "receptance")]
    pub out: std::path::PathBuf,
    /// Overwrite results already in the output directory.
    #[arg(long)]
    pub force: bool,
}

/// `trackdyn receptance`.
pub fn main(a: ReceptanceArgs) -> std::process::ExitCode {
    cmd_receptance(
        a.scenario.as_deref(),
        a.at,
        &a.band,
        a.per_decade,
        &a.sets,
        a.out,
        a.force,
    )
}

fn cmd_receptance(
    spec: Option<&str>,
    at: Option<f64>,
    band: &str,
    per_decade: usize,
    sets: &[String],
    out: std::path::PathBuf,
    force: bool,
) -> std::process::ExitCode {
    use super::{fail, ground_exit, read_scenario, refuse_existing};
    use crate::commands::receptance as rc;
    use crate::format;
    use crate::scenario::diagnostic::render_all;
    let (src, mut sc) = match read_scenario(spec, sets) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let (errors, _) = src.validate(&sc, sets);
    if !errors.is_empty() {
        return fail(2, &render_all(&errors));
    }
    let band_hz = match rc::parse_band(band) {
        Ok(b) => b,
        Err(e) => return fail(2, &e.to_string()),
    };
    let opts = rc::Options {
        at_m: at,
        band_hz,
        per_decade,
        out: out.clone(),
    };
    if let Err(e) = rc::check(&sc, &opts) {
        return fail(2, &e.to_string());
    }
    if let Err(code) = refuse_existing(&out, "receptance.json", force) {
        return code;
    }
    let base = src.base.clone();
    if let Err(e) = crate::propagation::foundation::resolve(
        &mut sc,
        &base,
        std::io::IsTerminal::is_terminal(&std::io::stderr()),
    ) {
        return fail(ground_exit(&e), &e.to_string());
    }
    let _ = std::fs::remove_file(out.join("receptance.json"));
    match rc::run(&sc, &opts) {
        Ok(r) => {
            println!(
                "{}: receptances for a unit force on the rail at {} m (fastener) and {} m (mid-span), {} frequencies, {:.2} s",
                r.scenario,
                format::input(r.fastener_x_m),
                format::input(r.mid_span_x_m),
                r.frequencies,
                r.wall_time_s
            );
            let e = &r.estimates;
            println!(
                "hand estimates: track on foundation {} Hz, slab on mat {} Hz, rail on fasteners {} Hz, pinned-pinned {} Hz",
                format::result(e.track_on_foundation_hz),
                format::result(e.slab_on_mat_hz),
                format::result(e.rail_on_fasteners_hz),
                format::result(e.pinned_pinned_hz)
            );
            println!(
                "{:<10} {:<8} {:>12} {:>14} {:>16}  nearest estimate",
                "force at", "response", "peak (Hz)", "|x/F| (m/N)", "prominence (dB)"
            );
            for x in &r.resonances {
                println!(
                    "{:<10} {:<8} {:>12} {:>14} {:>16}  {}",
                    x.load,
                    x.response,
                    format::result(x.peak.frequency_hz),
                    format!("{:.3e}", x.peak.magnitude_m_per_n),
                    format::result(x.peak.prominence_db),
                    x.nearest_estimate.as_deref().unwrap_or("-")
                );
            }
            if !r.rails.is_empty() {
                println!(
                    "{:<16} {:>22} {:>22}",
                    "rail beam", "pinned-pinned (Hz)", "rail on pads (Hz)"
                );
                let found = |f: Option<f64>, e: f64| {
                    format!(
                        "{} (est. {})",
                        f.map(format::result).unwrap_or_else(|| "-".into()),
                        format::result(e)
                    )
                };
                for x in &r.rails {
                    println!(
                        "{:<16} {:>22} {:>22}{}",
                        x.beam,
                        found(x.pinned_pinned_hz, x.pinned_pinned_estimate_hz),
                        found(x.rail_on_pads_hz, x.rail_on_pads_estimate_hz),
                        if x.scenario_beam {
                            "  (the scenario's)"
                        } else {
                            ""
                        }
                    );
                }
            }
            println!("results in {}", out.display());
            std::process::ExitCode::SUCCESS
        }
        Err(e) => super::command_failure(e),
    }
}
