//! trackdyn command-line interface.
//!
//! Exit codes: 0 success, 2 invalid input or usage, 1 a run that failed numerically or
//! on I/O, 130 interrupted.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use clap::{Parser, Subcommand};

use trackdyn::analysis::AnalysisError;
use trackdyn::format;
use trackdyn::output;
use trackdyn::run::{self, RunError};
use trackdyn::scenario::diagnostic::render_all;
use trackdyn::scenario::{self, embedded};

#[derive(Parser)]
#[command(
    name = "trackdyn",
    version,
    about = "Vertical train - slab track - tunnel coupled dynamics",
    long_about = "Vertical train - slab track - tunnel coupled dynamics: 10-DOF vehicles on a 2D finite-element rail/slab/tunnel model with Hertz contact, after Xu et al. (2014).\n\nQuick start:\n  trackdyn run                      run the default scenario (paper case 3) into ./out\n  trackdyn scenarios                list the embedded reference scenarios\n  trackdyn run paper-case7          run one by name\n  trackdyn init my.toml             write the default scenario, every key commented\n  trackdyn run my.toml --set run.speed_km_h=250 --out out250\n\nExit codes: 0 success, 2 invalid input or usage, 1 numerical or I/O failure, 130 interrupted."
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

/// `run --threads`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum ThreadsArg {
    #[value(name = "auto")]
    Auto,
    #[value(name = "1")]
    One,
    #[value(name = "2")]
    Two,
}

impl From<ThreadsArg> for run::Threads {
    fn from(t: ThreadsArg) -> Self {
        match t {
            ThreadsArg::Auto => run::Threads::Auto,
            ThreadsArg::One => run::Threads::One,
            ThreadsArg::Two => run::Threads::Two,
        }
    }
}

/// The options `fit` and `design` share.
#[derive(clap::Args)]
struct SearchArgs {
    /// Runs in parallel, 1 to 1024 (default: all cores). Results do not depend on it.
    #[arg(long)]
    jobs: Option<usize>,
    /// Continue an interrupted search: its complete runs are read back, not rerun.
    #[arg(long)]
    resume: bool,
    /// Start again over an existing search in the output directory.
    #[arg(long)]
    force: bool,
    /// Skip the plots.
    #[arg(long)]
    no_plots: bool,
}

/// `ground WHAT`.
#[derive(Subcommand)]
enum GroundCmd {
    /// Transfer functions from a unit vertical point force (on the slab, at the invert,
    /// on the surface) to the receivers: transfer.csv, the point and line-source
    /// transfer mobilities per one-third-octave band (mobility.csv, plots), transfer.json.
    Transfer {
        /// The ground model's file (TOML; default: the paper's tunnel in the paper's
        /// soil, `--init` writes it).
        config: Option<PathBuf>,
        /// Write the default file, with a comment on every key, and stop.
        #[arg(long, value_name = "FILE")]
        init: Option<PathBuf>,
        /// Override a key, e.g. --set soil.halfspace.loss_factor=0.1 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Output directory.
        #[arg(long, default_value = "ground")]
        out: PathBuf,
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
        config: Option<PathBuf>,
        /// Write the default file, with a comment on every key, and stop.
        #[arg(long, value_name = "FILE")]
        init: Option<PathBuf>,
        /// Override a key, e.g. --set impedance.fit_lowest_hz=20 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Output directory.
        #[arg(long, default_value = "impedance")]
        out: PathBuf,
        /// Also write this scenario (a file or an embedded name; default: paper-case3)
        /// with the fitted spring and dashpot as its tunnel foundation.
        #[arg(long, value_name = "FILE")]
        write_scenario: Option<PathBuf>,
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

/// `schema KIND`: the input file kinds.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum SchemaKind {
    /// A scenario (`trackdyn run`).
    Scenario,
    /// A study (`trackdyn study`).
    Study,
    /// The 3D foundation model (`trackdyn calibrate-foundation`).
    Foundation,
    /// The 2.5D ground model (`trackdyn ground transfer`).
    Ground,
    /// A fit (`trackdyn fit`).
    Fit,
    /// A design question (`trackdyn design`).
    Design,
}

/// `schema --format`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum SchemaFormat {
    Json,
    Template,
    Markdown,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scenario (a TOML file or an embedded name; default: paper-case3).
    Run {
        /// Scenario file or embedded scenario name.
        scenario: Option<String>,
        /// Output directory.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Override a key, e.g. --set run.speed_km_h=250 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Overwrite results already in the output directory.
        #[arg(long)]
        force: bool,
        /// Validate the scenario and print the warnings, without running.
        #[arg(long)]
        check: bool,
        /// Threads of the time loop. The track is solved in two halves; auto: the second
        /// half on a second core while that is measured to be faster (it is on a quiet
        /// two-core machine, by about a quarter), else on the first; 2: always on a second
        /// core; 1: one core. The numbers are the same bit for bit (docs/performance.md).
        #[arg(long, value_enum, default_value_t = ThreadsArg::Auto)]
        threads: ThreadsArg,
    },
    /// Write the default scenario, with a comment on every key.
    Init {
        /// Where to write it.
        #[arg(default_value = "scenario.toml")]
        path: PathBuf,
        /// Overwrite an existing file.
        #[arg(long)]
        force: bool,
    },
    /// List the embedded reference scenarios.
    Scenarios,
    /// Write the JSON Schema (draft 2020-12) of an input file kind, for editors (taplo,
    /// Even Better TOML: README.md), or the template or parameter reference made from it.
    Schema {
        /// The kind of file.
        #[arg(value_enum, default_value_t = SchemaKind::Scenario)]
        kind: SchemaKind,
        /// json: the JSON Schema; template: the default file, every key described (as
        /// `init` writes it); markdown: the parameter table of docs/parameters.md.
        #[arg(long, value_enum, default_value_t = SchemaFormat::Json)]
        format: SchemaFormat,
        /// Write to this file instead of standard output.
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
        /// Overwrite an existing file.
        #[arg(long)]
        force: bool,
    },
    /// Run a study: several cases (and seeds) side by side, condensed into Table 5.
    /// `study plan`, `study task` and `study collect` spread it over a Slurm job array
    /// (docs/cluster.md).
    #[command(args_conflicts_with_subcommands = true)]
    Study {
        #[command(subcommand)]
        action: Option<StudyCmd>,
        /// Study file (TOML); default: the paper's cases 1-9 (`paper`).
        study: Option<String>,
        /// Output directory.
        #[arg(long, default_value = "study")]
        out: PathBuf,
        /// Irregularity samples per random case (default: the study file's `seeds`, 1).
        #[arg(long)]
        seeds: Option<usize>,
        /// Cases run in parallel, 1 to 1024 (default: all cores; with 1, each run may use two cores as
        /// `run --threads auto` does). Results do not depend on it.
        #[arg(long)]
        jobs: Option<usize>,
        /// Finish an interrupted study: re-run only the runs without a complete result.
        #[arg(long)]
        resume: bool,
        /// Run again over an existing study.
        #[arg(long)]
        force: bool,
        /// Skip the plots.
        #[arg(long)]
        no_plots: bool,
    },
    /// Fit scenario keys to measured or published values: the cases run at every trial
    /// set of values on the same seeds, Nelder-Mead on the uncertainty-weighted
    /// log-ratios, the covariance at the optimum (docs/fit.md).
    Fit {
        /// The fit file (TOML; `--init` writes one with every key described).
        fit: Option<PathBuf>,
        /// Write an example fit file, every key described, and stop.
        #[arg(long, value_name = "FILE")]
        init: Option<PathBuf>,
        /// Output directory (every evaluation's runs are kept there).
        #[arg(long, default_value = "fit")]
        out: PathBuf,
        #[command(flatten)]
        search: SearchArgs,
    },
    /// Find the value of one key at which a statistic over seeds of one maximum meets a
    /// limit (the paper's softest mat for 2 mm), by bracketing and Brent's method
    /// (docs/fit.md).
    Design {
        /// The design file (TOML; `--init` writes one with every key described).
        design: Option<PathBuf>,
        /// Write the paper's design question as a design file, every key described, and stop.
        #[arg(long, value_name = "FILE")]
        init: Option<PathBuf>,
        /// Output directory (every evaluation's runs are kept there).
        #[arg(long, default_value = "design")]
        out: PathBuf,
        #[command(flatten)]
        search: SearchArgs,
    },
    /// The track's receptances: rail point and rail-to-slab and rail-to-tunnel transfer
    /// receptances for a unit harmonic force on the rail above a fastener and at
    /// mid-span, with the resonances found (CSV, JSON and a plot).
    Receptance {
        /// Scenario file or embedded scenario name (default: paper-case3).
        scenario: Option<String>,
        /// Where to load the rail, m: the fastener nearest it and the mid-span after it
        /// (default: the first observation point).
        #[arg(long)]
        at: Option<f64>,
        /// Frequency range LOW:HIGH, Hz.
        #[arg(long, default_value = "1:5000")]
        band: String,
        /// Frequencies a decade (logarithmic grid).
        #[arg(long, default_value_t = 200)]
        per_decade: usize,
        /// Override a scenario key, e.g. --set track.mat.zones[0].stiffness_n_per_mm3=0.02.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Output directory.
        #[arg(long, default_value = "receptance")]
        out: PathBuf,
        /// Overwrite results already in the output directory.
        #[arg(long)]
        force: bool,
    },
    /// Calibrate the tunnel's Winkler foundation from the static 3D slab track–tunnel–soil
    /// model (paper section 2.2): the stiffness at which the 2D model's maximum tunnel
    /// settlement under the scenario's static train equals the 3D model's, to 1e-6.
    CalibrateFoundation {
        /// The 3D model's file (TOML; default: the paper's tunnel, `--init` writes it).
        config: Option<PathBuf>,
        /// Write the default 3D model file, with a comment on every key, and stop.
        #[arg(long, value_name = "FILE")]
        init: Option<PathBuf>,
        /// Scenario whose track, train and mat are used (default: paper-case3).
        #[arg(long)]
        scenario: Option<String>,
        /// Override a key of the 3D model file, e.g. --set soil.poisson_ratio=0.3.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Output directory.
        #[arg(long, default_value = "calibration")]
        out: PathBuf,
        /// Also write the scenario with the calibrated stiffness to this file.
        #[arg(long, value_name = "FILE")]
        write_scenario: Option<PathBuf>,
        /// In the written scenario, replace the foundation damping by the soil's
        /// radiation damping estimate (docs/foundation-3d.md).
        #[arg(long, requires = "write_scenario")]
        with_soil_damping: bool,
        /// Overwrite results already in the output directory (or the --init file).
        #[arg(long)]
        force: bool,
    },
    /// The 2.5D tunnel–ground model (docs/ground.md): the ground around the tunnel in
    /// motion, uniform along the track, solved per frequency and wavenumber.
    Ground {
        #[command(subcommand)]
        what: GroundCmd,
    },
    /// Draw a random irregularity sample; write it, its PSD against the target and plots.
    Irregularity {
        /// Spectra to sum, each optionally with its wavelength band in m:
        /// german-low, german-high, sato, iso3095 (the EN ISO 3095:2013 rail-roughness limit), table=FILE:MIN-MAX (e.g. german-low:1-80,sato:0.01-1).
        #[arg(long, value_delimiter = ',', default_value = "german-low,sato")]
        spectrum: Vec<String>,
        /// Sato roughness constant A, m rad.
        #[arg(long, default_value_t = 3.15e-7)]
        sato_a: f64,
        /// Sample length, m.
        #[arg(long, default_value_t = 200.0)]
        length: f64,
        /// Sample spacing, m (at most the shortest wavelength / 8).
        #[arg(long, default_value_t = 0.00125)]
        dx: f64,
        /// Random seed.
        #[arg(long, default_value_t = 2014)]
        seed: u64,
        /// Synthesis method.
        #[arg(long, value_enum, default_value = "series")]
        method: MethodArg,
        /// Cosine taper at each end, m.
        #[arg(long, default_value_t = 0.0)]
        taper: f64,
        /// Output directory.
        #[arg(long, default_value = "irregularity")]
        out: PathBuf,
        /// Overwrite an existing output directory.
        #[arg(long)]
        force: bool,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum MethodArg {
    /// Trigonometric series: deterministic amplitudes, random phases.
    Series,
    /// Inverse FFT of Gaussian spectral coefficients.
    Ifft,
}

/// Print `msg` as errors and return `code`. A message that starts as an error or a
/// warning is printed as it is (rendered diagnostics, with their `-->` and `|` lines);
/// in any other, each line becomes an error.
/// The steps of a study on a cluster (docs/cluster.md).
#[derive(Subcommand)]
enum StudyCmd {
    /// Write a study directory for a Slurm job array: plan.json (every run, its scenario
    /// and seed) and trackdyn-study.sbatch, one array task per K runs.
    Plan {
        /// Study file (TOML); default: the paper's cases 1-9 (`paper`).
        study: Option<String>,
        /// The study directory (on a filesystem every node sees).
        #[arg(long)]
        out: PathBuf,
        /// Irregularity samples per random case (default: the study file's `seeds`, 1).
        #[arg(long)]
        seeds: Option<usize>,
        /// Runs an array task does, one after the other (or side by side over its cpus).
        #[arg(long, default_value_t = 1)]
        per_task: usize,
        /// Cores an array task asks for (`#SBATCH --cpus-per-task`).
        #[arg(long, default_value_t = 1)]
        cpus_per_task: usize,
        /// At most this many array tasks at once (`--array=0-M%P`).
        #[arg(long)]
        throttle: Option<usize>,
        /// The Slurm partition (`#SBATCH --partition`).
        #[arg(long)]
        partition: Option<String>,
        /// A task's time limit in minutes, instead of the estimate.
        #[arg(long)]
        time_min: Option<u64>,
        /// A task's memory in MB, instead of the estimate.
        #[arg(long)]
        mem_mb: Option<u64>,
        /// The trackdyn the tasks start (default: this one). `TRACKDYN` in the job's
        /// environment overrides it.
        #[arg(long)]
        binary: Option<PathBuf>,
        /// Submit the array with sbatch once the plan is written.
        #[arg(long)]
        submit: bool,
        /// Plan again over an existing study directory.
        #[arg(long)]
        force: bool,
    },
    /// Run the runs of one array task of a planned study, skipping those complete.
    Task {
        /// The study directory `study plan` wrote.
        dir: PathBuf,
        /// The task (default: SLURM_ARRAY_TASK_ID).
        #[arg(long)]
        index: Option<usize>,
        /// Cores to use, 1 to 1024 (default: SLURM_CPUS_PER_TASK, else 1).
        #[arg(long)]
        jobs: Option<usize>,
    },
    /// Check that every run of a planned study is complete and write table5.csv/md,
    /// study.json and the plots; else list the missing runs and the sbatch line that
    /// reruns their tasks.
    Collect {
        /// The study directory.
        dir: PathBuf,
        /// Skip the plots.
        #[arg(long)]
        no_plots: bool,
    },
}

fn fail(code: u8, msg: &str) -> ExitCode {
    let rendered = msg.starts_with("error") || msg.starts_with("warning");
    for l in msg.lines() {
        if rendered || l.starts_with("error") || l.starts_with("warning") {
            eprintln!("{l}");
        } else {
            eprintln!("error: {l}");
        }
    }
    ExitCode::from(code)
}

fn main() -> ExitCode {
    // Output into a pipe that closes early (`trackdyn receptance | head -3`) ends the
    // program quietly, as other Unix tools do, instead of a panic in println!.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match cli.cmd {
        Cmd::Scenarios => {
            for (n, t) in embedded::ALL {
                let mark = if *n == embedded::DEFAULT {
                    " (default)"
                } else {
                    ""
                };
                println!("{n:<24} {}{mark}", embedded::summary(t));
            }
            ExitCode::SUCCESS
        }
        Cmd::Schema {
            kind,
            format,
            out,
            force,
        } => cmd_schema(kind, format, out.as_deref(), force),
        Cmd::Init { path, force } => {
            if path.exists() && !force {
                return fail(
                    2,
                    &format!("{} exists; pass --force to overwrite", path.display()),
                );
            }
            let text = trackdyn::scenario::Scenario::template();
            match std::fs::write(&path, text) {
                Ok(()) => {
                    println!("wrote {}", path.display());
                    ExitCode::SUCCESS
                }
                Err(e) => fail(1, &format!("cannot write {}: {e}", path.display())),
            }
        }
        Cmd::Study {
            action: Some(a), ..
        } => cmd_study_cluster(a),
        Cmd::Study {
            action: None,
            study,
            out,
            seeds,
            jobs,
            resume,
            force,
            no_plots,
        } => cmd_study(study.as_deref(), out, seeds, jobs, resume, force, !no_plots),
        Cmd::Irregularity {
            spectrum,
            sato_a,
            length,
            dx,
            seed,
            method,
            taper,
            out,
            force,
        } => cmd_irregularity(
            spectrum, sato_a, length, dx, seed, method, taper, out, force,
        ),
        Cmd::Ground {
            what:
                GroundCmd::Transfer {
                    config,
                    init,
                    sets,
                    out,
                    force,
                    no_plots,
                },
        } => cmd_ground(
            GroundWhat::Transfer,
            config.as_deref(),
            init.as_deref(),
            &sets,
            out,
            (force, no_plots),
        ),
        Cmd::Ground {
            what:
                GroundCmd::Impedance {
                    config,
                    init,
                    sets,
                    out,
                    write_scenario,
                    scenario,
                    force,
                    no_plots,
                },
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
        Cmd::CalibrateFoundation {
            config,
            init,
            scenario,
            sets,
            out,
            write_scenario,
            with_soil_damping,
            force,
        } => cmd_calibrate(
            config.as_deref(),
            init.as_deref(),
            scenario.as_deref(),
            &sets,
            out,
            (write_scenario, with_soil_damping),
            force,
        ),
        Cmd::Fit {
            fit,
            init,
            out,
            search,
        } => cmd_search(
            SearchKind::Fit,
            fit.as_deref(),
            init.as_deref(),
            out,
            search,
        ),
        Cmd::Design {
            design,
            init,
            out,
            search,
        } => cmd_search(
            SearchKind::Design,
            design.as_deref(),
            init.as_deref(),
            out,
            search,
        ),
        Cmd::Receptance {
            scenario,
            at,
            band,
            per_decade,
            sets,
            out,
            force,
        } => cmd_receptance(
            scenario.as_deref(),
            at,
            &band,
            per_decade,
            &sets,
            out,
            force,
        ),
        Cmd::Run {
            scenario,
            out,
            sets,
            force,
            check,
            threads,
        } => cmd_run(
            scenario.as_deref(),
            &out,
            &sets,
            force,
            check,
            threads.into(),
        ),
    }
}

/// `trackdyn irregularity`: a sample, its PSD check and plots.
#[allow(clippy::too_many_arguments)]
fn cmd_irregularity(
    spectrum: Vec<String>,
    sato_a: f64,
    length: f64,
    dx: f64,
    seed: u64,
    method: MethodArg,
    taper: f64,
    out: PathBuf,
    force: bool,
) -> ExitCode {
    use trackdyn::commands::irregularity as ic;
    if let Err(code) = refuse_existing(&out, "summary.json", force) {
        return code;
    }
    let o = ic::Options {
        spectra: spectrum,
        sato_a,
        length_m: length,
        dx_m: dx,
        seed,
        method: match method {
            MethodArg::Series => trackdyn::irregularity::Method::Series,
            MethodArg::Ifft => trackdyn::irregularity::Method::Ifft,
        },
        taper_m: taper,
        out: out.clone(),
    };
    match ic::execute(&o) {
        Ok(r) => {
            for w in &r.warnings {
                eprintln!("{w}");
            }
            println!(
                "{} points at {} m, generated in {:.3} s (seed {seed})",
                r.points, dx, r.generation_s
            );
            println!(
                "{:<12} {:>18} {:>16} {:>16} {:>8}",
                "band", "wavelengths (m)", "target sd (mm)", "sample sd (mm)", "ratio"
            );
            for b in &r.bands {
                println!(
                    "{:<12} {:>18} {:>16} {:>16} {:>8}",
                    b.label,
                    format!(
                        "{} - {}",
                        format::input(b.min_wavelength_m),
                        format::input(b.max_wavelength_m)
                    ),
                    format::result(b.target_sd_mm),
                    format::result(b.sample_sd_mm),
                    format::result(b.sample_sd_mm / b.target_sd_mm)
                );
            }
            let worst = r
                .third_octaves
                .iter()
                .map(|t| t.difference_db.abs())
                .fold(0.0, f64::max);
            println!(
                "PSD estimate against target: {} third-octave bands, largest difference {} dB",
                r.third_octaves.len(),
                format::result(worst)
            );
            println!("wrote {}", out.display());
            ExitCode::SUCCESS
        }
        Err(ic::CommandError::Invalid(m)) => fail(2, &m),
        Err(ic::CommandError::Io(m)) => fail(1, &m),
    }
}

/// A command's output directory that holds its results (`marker`) already is not
/// overwritten without --force: exit code 2.
fn refuse_existing(out: &Path, marker: &str, force: bool) -> Result<(), ExitCode> {
    if out.join(marker).exists() && !force {
        return Err(fail(
            2,
            &format!(
                "{} holds results already; pass --force to overwrite",
                out.display()
            ),
        ));
    }
    Ok(())
}

/// Read a scenario (a file or an embedded name) with its overrides; a reading error is
/// printed and becomes exit code 2.
fn read_scenario(
    spec: Option<&str>,
    sets: &[String],
) -> Result<(scenario::Source, scenario::Scenario), ExitCode> {
    let src = scenario::Source::read(spec).map_err(|e| fail(2, &e.to_string()))?;
    let sc = src.parse(sets).map_err(|e| fail(2, &e.to_string()))?;
    Ok((src, sc))
}

fn cmd_schema(kind: SchemaKind, format: SchemaFormat, out: Option<&Path>, force: bool) -> ExitCode {
    use trackdyn::fit::{DesignSpec, FitSpec};
    use trackdyn::scenario::{foundation3d, schema, Scenario};
    use trackdyn::study::spec::StudySpec;
    let root = match kind {
        SchemaKind::Scenario => Scenario::schema(),
        SchemaKind::Study => StudySpec::schema(),
        SchemaKind::Foundation => foundation3d::schema(),
        SchemaKind::Ground => trackdyn::scenario::ground::schema(),
        SchemaKind::Fit => FitSpec::schema(),
        SchemaKind::Design => DesignSpec::schema(),
    };
    let text = match (format, kind) {
        (SchemaFormat::Json, _) => {
            serde_json::to_string_pretty(root).expect("a schema is JSON") + "\n"
        }
        (SchemaFormat::Template, SchemaKind::Scenario) => Scenario::template(),
        (SchemaFormat::Template, SchemaKind::Foundation) => foundation3d::template(),
        (SchemaFormat::Template, SchemaKind::Ground) => trackdyn::scenario::ground::template(),
        (SchemaFormat::Template, SchemaKind::Fit) => FitSpec::template(),
        (SchemaFormat::Template, SchemaKind::Design) => DesignSpec::template(),
        (SchemaFormat::Markdown, SchemaKind::Fit | SchemaKind::Design) => {
            return fail(
                2,
                "--format markdown: only a scenario and the 3D foundation file have parameter tables; `--format template` describes every key",
            )
        }
        (SchemaFormat::Markdown, SchemaKind::Scenario) => {
            schema::reference_table(root, &Scenario::default())
        }
        (SchemaFormat::Markdown, SchemaKind::Foundation) => {
            schema::reference_table(root, &foundation3d::Foundation3dFile::default())
        }
        (SchemaFormat::Markdown, SchemaKind::Ground) => {
            schema::reference_table(root, &trackdyn::scenario::ground::GroundFile::default())
        }
        (_, SchemaKind::Study) => {
            return fail(
                2,
                "--format: a study has no defaults to write; `--format json` gives its schema (studies/paper.toml is an example)",
            )
        }
    };
    let Some(path) = out else {
        print!("{text}");
        return ExitCode::SUCCESS;
    };
    if path.exists() && !force {
        return fail(
            2,
            &format!("{} exists; pass --force to overwrite", path.display()),
        );
    }
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    match trackdyn::output::write_atomic(dir, &name, text.as_bytes()) {
        Ok(()) => {
            println!("wrote {}", path.display());
            ExitCode::SUCCESS
        }
        Err(e) => fail(1, &format!("cannot write {}: {e}", path.display())),
    }
}

/// `--init FILE`: write a default file with every key described (refused over an
/// existing file without --force).
fn write_init(path: &Path, text: &str, force: bool) -> ExitCode {
    if path.exists() && !force {
        return fail(
            2,
            &format!("{} exists; pass --force to overwrite", path.display()),
        );
    }
    match std::fs::write(path, text) {
        Ok(()) => {
            println!("wrote {}", path.display());
            ExitCode::SUCCESS
        }
        Err(e) => fail(1, &format!("cannot write {}: {e}", path.display())),
    }
}

/// A model file's text and the name its messages give it: the file, or the default
/// (the paper's tunnel) when none is named.
fn read_config(config: Option<&Path>, default: &str) -> Result<(String, String), ExitCode> {
    match config {
        None => Ok((default.to_string(), "paper tunnel (default)".to_string())),
        Some(p) => match std::fs::read_to_string(p) {
            Ok(t) => Ok((t, p.display().to_string())),
            Err(e) => Err(fail(2, &format!("cannot read {}: {e}", p.display()))),
        },
    }
}

enum GroundWhat {
    Transfer,
    Impedance {
        write_scenario: Option<PathBuf>,
        scenario: Option<String>,
    },
}

fn cmd_ground(
    what: GroundWhat,
    config: Option<&Path>,
    init: Option<&Path>,
    sets: &[String],
    out: PathBuf,
    (force, no_plots): (bool, bool),
) -> ExitCode {
    use trackdyn::commands::ground as gr;
    use trackdyn::commands::ground_impedance as gi;
    use trackdyn::commands::irregularity::CommandError;
    use trackdyn::scenario::ground;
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
        progress: std::io::stderr().is_terminal(),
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
                    trackdyn::commands::calibrate::write_scenario_file(path, &sc2, &header)?;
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
            ExitCode::SUCCESS
        }
        Err(CommandError::Invalid(m)) => fail(2, &m),
        Err(CommandError::Io(m)) => fail(1, &m),
    }
}

fn cmd_calibrate(
    config: Option<&Path>,
    init: Option<&Path>,
    scenario: Option<&str>,
    sets: &[String],
    out: PathBuf,
    (write_scenario, with_soil_damping): (Option<PathBuf>, bool),
    force: bool,
) -> ExitCode {
    use trackdyn::commands::calibrate as cal;
    use trackdyn::commands::irregularity::CommandError;
    use trackdyn::scenario::foundation3d;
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
        progress: std::io::stderr().is_terminal(),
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
            ExitCode::SUCCESS
        }
        Err(CommandError::Invalid(e)) => fail(2, &e),
        Err(CommandError::Io(e)) => fail(1, &e),
    }
}

fn cmd_receptance(
    spec: Option<&str>,
    at: Option<f64>,
    band: &str,
    per_decade: usize,
    sets: &[String],
    out: PathBuf,
    force: bool,
) -> ExitCode {
    use trackdyn::commands::irregularity::CommandError;
    use trackdyn::commands::receptance as rc;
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
    if let Err(e) =
        trackdyn::propagation::foundation::resolve(&mut sc, &base, std::io::stderr().is_terminal())
    {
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
            ExitCode::SUCCESS
        }
        Err(CommandError::Invalid(m)) => fail(2, &m),
        Err(CommandError::Io(m)) => fail(1, &m),
    }
}

fn env_usize(name: &str) -> Result<Option<usize>, String> {
    match std::env::var(name) {
        Ok(v) => v
            .trim()
            .parse::<usize>()
            .map(Some)
            .map_err(|_| format!("error: {name} = {v:?}: not a non-negative integer")),
        Err(_) => Ok(None),
    }
}

fn cmd_study_cluster(a: StudyCmd) -> ExitCode {
    use trackdyn::study::cluster::{self, CollectError, PlanOptions};
    use trackdyn::study::{self, StudyError};
    let failure = |e: StudyError| match e {
        StudyError::Invalid(m) => fail(2, &m),
        StudyError::Io(m) => fail(1, &m),
    };
    match a {
        StudyCmd::Plan {
            study,
            out,
            seeds,
            per_task,
            cpus_per_task,
            throttle,
            partition,
            time_min,
            mem_mb,
            binary,
            submit,
            force,
        } => {
            let (spec, dir) = match study::spec::load(study.as_deref()) {
                Ok(x) => x,
                Err(e) => return failure(e),
            };
            let binary = match binary.map(Ok).unwrap_or_else(std::env::current_exe) {
                Ok(b) => std::path::absolute(&b).unwrap_or(b),
                Err(e) => return fail(1, &format!("error: cannot tell this binary's path: {e}")),
            };
            let opts = PlanOptions {
                out: out.clone(),
                seeds,
                per_task,
                cpus_per_task,
                throttle,
                partition,
                time_limit_s: time_min.map(|m| m * 60),
                memory_mb: mem_mb,
                binary,
                force,
            };
            if submit {
                // Before anything is written: sbatch must be there.
                if let Err(e) = cluster::sbatch_available() {
                    return failure(e);
                }
            }
            let p = match cluster::write_plan(&spec, &dir, &opts) {
                Ok(p) => p,
                Err(e) => return failure(e),
            };
            let m = &p.manifest;
            println!(
                "planned study {}: {} runs in {} array tasks (0-{}), {} cpu, {} min, {} MB a task",
                m.study.name,
                m.runs.len(),
                m.tasks.len(),
                m.tasks.len().saturating_sub(1),
                m.resources.cpus_per_task,
                m.resources.time_limit_s / 60,
                m.resources.memory_mb
            );
            println!("plan: {}", p.dir.join(cluster::PLAN_FILE).display());
            println!("batch script: {}", p.script.display());
            if submit {
                match cluster::submit(&p.script, None) {
                    Ok(id) => {
                        println!("submitted job array {id}");
                        println!(
                            "when it is done: trackdyn study collect {}",
                            p.dir.display()
                        );
                    }
                    Err(e) => {
                        // Nothing half-written: the plan goes, as if never made.
                        cluster::remove_plan(&p.dir);
                        return failure(e);
                    }
                }
            } else {
                println!("submit: sbatch {}", p.script.display());
            }
            ExitCode::SUCCESS
        }
        StudyCmd::Task { dir, index, jobs } => {
            let index = match index.map(Ok).unwrap_or_else(|| {
                env_usize("SLURM_ARRAY_TASK_ID")?.ok_or_else(|| {
                    "error: no --index and no SLURM_ARRAY_TASK_ID: which task?".to_string()
                })
            }) {
                Ok(i) => i,
                Err(m) => return fail(2, &m),
            };
            let jobs = match jobs
                .map(Ok)
                .unwrap_or_else(|| env_usize("SLURM_CPUS_PER_TASK").map(|c| c.unwrap_or(1)))
            {
                Ok(j) => j,
                Err(m) => return fail(2, &m),
            };
            let stop = Arc::new(AtomicBool::new(false));
            {
                let s = stop.clone();
                let _ = ctrlc::set_handler(move || s.store(true, Ordering::SeqCst));
            }
            match cluster::task(&dir, index, jobs, &stop, &|l| eprintln!("{l}")) {
                Ok(r) => {
                    println!(
                        "task {}: {} runs: {} done, {} complete earlier, {} failed, {} interrupted",
                        r.index,
                        r.runs,
                        r.done,
                        r.reused,
                        r.failed.len(),
                        r.interrupted
                    );
                    for f in &r.failed {
                        eprintln!("error: {f}");
                    }
                    if r.interrupted > 0 {
                        ExitCode::from(130)
                    } else if !r.failed.is_empty() {
                        ExitCode::from(1)
                    } else {
                        ExitCode::SUCCESS
                    }
                }
                Err(e) => failure(e),
            }
        }
        StudyCmd::Collect { dir, no_plots } => match cluster::collect(&dir, !no_plots) {
            Ok(r) => {
                println!(
                    "study {} ({} runs, {} seeds per random case)",
                    r.spec.name,
                    r.runs.len(),
                    r.seeds
                );
                print!("{}", study::table::terminal_table(&r));
                if let Some(d) = &r.design_rule {
                    println!(
                        "design rule: {}",
                        study::table::design_rule_sentence(d, &r.spec.reference)
                    );
                }
                println!("results in {}", dir.display());
                ExitCode::SUCCESS
            }
            Err(CollectError::Study(e)) => failure(e),
            Err(CollectError::Missing { missing, rerun }) => {
                eprintln!(
                    "error: {} of the study's runs are not complete:",
                    missing.len()
                );
                for m in &missing {
                    eprintln!(
                        "  run {} (task {}), {} {}: {}",
                        m.run, m.task, m.case, m.dir, m.status
                    );
                }
                eprintln!("rerun their tasks with:\n  {rerun}");
                ExitCode::from(1)
            }
        },
    }
}

fn cmd_study(
    study: Option<&str>,
    out: PathBuf,
    seeds: Option<usize>,
    jobs: Option<usize>,
    resume: bool,
    force: bool,
    plots: bool,
) -> ExitCode {
    use trackdyn::study::{self, StudyError};
    let (spec, dir) = match study::spec::load(study) {
        Ok(x) => x,
        Err(e) => return fail(2, &e.to_string()),
    };
    let stop = Arc::new(AtomicBool::new(false));
    {
        let s = stop.clone();
        let _ = ctrlc::set_handler(move || s.store(true, Ordering::SeqCst));
    }
    let opts = study::Options {
        out: out.clone(),
        seeds,
        jobs,
        resume,
        force,
        plots,
    };
    let res = study::execute(spec, &dir, &opts, &stop, &|l| eprintln!("{l}"));
    match res {
        Ok(r) if r.status == "complete" => {
            println!(
                "study {} ({} seeds per random case, {} threads, {:.1} s)",
                r.spec.name, r.seeds, r.jobs, r.wall_time_s
            );
            print!("{}", study::table::terminal_table(&r));
            if let Some(d) = &r.design_rule {
                println!(
                    "design rule: {}",
                    study::table::design_rule_sentence(d, &r.spec.reference)
                );
            }
            println!("results in {}", out.display());
            ExitCode::SUCCESS
        }
        Ok(r) => {
            let bad: Vec<String> = r
                .runs
                .iter()
                .filter(|x| x.status != "complete")
                .map(|x| {
                    format!(
                        "{} {}: {}",
                        x.case,
                        x.status,
                        x.message.clone().unwrap_or_default()
                    )
                })
                .collect();
            for b in &bad {
                eprintln!("error: {b}");
            }
            if r.status == "incomplete" {
                eprintln!(
                    "error: study interrupted; `trackdyn study --resume --out {}` finishes it",
                    out.display()
                );
                ExitCode::from(130)
            } else {
                eprintln!(
                    "error: study failed: {} runs failed (study.json lists them)",
                    bad.len()
                );
                ExitCode::from(1)
            }
        }
        Err(StudyError::Invalid(m)) => fail(2, &m),
        Err(StudyError::Io(m)) => fail(1, &m),
    }
}

/// Write a template (`fit --init`, `design --init`), unless the file exists.
fn write_template(path: &Path, text: &str) -> ExitCode {
    if path.exists() {
        return fail(
            2,
            &format!("{} exists; remove it or name another file", path.display()),
        );
    }
    match std::fs::write(path, text) {
        Ok(()) => {
            println!("wrote {}", path.display());
            ExitCode::SUCCESS
        }
        Err(e) => fail(1, &format!("cannot write {}: {e}", path.display())),
    }
}

/// The exit code of a fit's or a design's error.
fn fit_failure(e: trackdyn::fit::FitError, out: &Path, what: &str) -> ExitCode {
    use trackdyn::fit::FitError;
    match e {
        FitError::Invalid(m) => fail(2, &m),
        FitError::Io(m) | FitError::Failed(m) => fail(1, &m),
        FitError::Interrupted(m) => {
            eprintln!("error: {m}");
            eprintln!(
                "error: {what} interrupted; the same command with --resume --out {} continues it without rerunning any complete run",
                out.display()
            );
            ExitCode::from(130)
        }
    }
}

fn stop_flag() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let _ = ctrlc::set_handler(move || s.store(true, Ordering::SeqCst));
    stop
}

/// `fit` or `design`.
#[derive(Clone, Copy, PartialEq, Eq)]
enum SearchKind {
    Fit,
    Design,
}

fn cmd_search(
    kind: SearchKind,
    file: Option<&Path>,
    init: Option<&Path>,
    out: PathBuf,
    a: SearchArgs,
) -> ExitCode {
    use trackdyn::fit::{design, report, search, spec, DesignSpec, FitSpec, Options};
    let name = match kind {
        SearchKind::Fit => "fit",
        SearchKind::Design => "design",
    };
    if let Some(path) = init {
        let text = match kind {
            SearchKind::Fit => FitSpec::template(),
            SearchKind::Design => DesignSpec::template(),
        };
        return write_template(path, &text);
    }
    let Some(file) = file else {
        return fail(
            2,
            &format!("a {name} file is needed: `trackdyn {name} FILE.toml`; `trackdyn {name} --init {name}.toml` writes an example"),
        );
    };
    let stop = stop_flag();
    let opts = Options {
        out: out.clone(),
        jobs: a.jobs,
        resume: a.resume,
        force: a.force,
        plots: !a.no_plots,
    };
    let progress = |l: &str| eprintln!("{l}");
    let done = match kind {
        SearchKind::Fit => spec::load_fit(file)
            .and_then(|(f, dir)| search::execute(f, &dir, &opts, &stop, &progress))
            .map(|r| report::terminal(&r)),
        SearchKind::Design => spec::load_design(file)
            .and_then(|(d, dir)| design::execute(d, &dir, &opts, &stop, &progress))
            .map(|r| design::sentence(&r) + "\n"),
    };
    match done {
        Ok(text) => {
            print!("{text}");
            println!("results in {}", out.display());
            ExitCode::SUCCESS
        }
        Err(e) => fit_failure(e, &out, name),
    }
}

/// The exit code of a ground model's failure: 2 for invalid input, 1 for reading or
/// writing.
fn ground_exit(e: &trackdyn::propagation::GroundRunError) -> u8 {
    if matches!(e, trackdyn::propagation::GroundRunError::Invalid(_)) {
        2
    } else {
        1
    }
}

fn cmd_run(
    spec: Option<&str>,
    out: &Path,
    sets: &[String],
    force: bool,
    check_only: bool,
    threads: run::Threads,
) -> ExitCode {
    let (src, mut sc) = match read_scenario(spec, sets) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let base = src.base.clone();
    // The validation's findings point at their values in the file: errors first, then
    // the warnings.
    let (errors, warnings) = src.validate(&sc, sets);
    if !errors.is_empty() {
        let all: Vec<_> = errors.into_iter().chain(warnings).collect();
        return fail(2, &render_all(&all));
    }
    // Then the files the scenario names.
    if let Err(e) = run::check_inputs(&sc, Some(&base)) {
        return fail(2, &e.to_string());
    }
    if !warnings.is_empty() {
        eprintln!("{}", render_all(&warnings));
    }
    if check_only {
        println!("{}: valid ({} warnings)", sc.name, warnings.len());
        return ExitCode::SUCCESS;
    }
    if let Err(e) = output::prepare_dir(out, force) {
        return fail(2, &e.to_string());
    }
    if let Err(e) = output::write_status(out, &sc, "incomplete", "running", Some(0.0)) {
        return fail(1, &e.to_string());
    }
    // the receivers' transfer functions first (solved, or found in the cache), with
    // their own progress
    if let Ok(Some(g)) = trackdyn::propagation::predict::setup(&sc, &base) {
        if let Err(e) =
            trackdyn::propagation::predict::ensure(&sc, &g, std::io::stderr().is_terminal())
        {
            let _ = output::write_status(out, &sc, "failed", &e.to_string(), None);
            return fail(ground_exit(&e), &e.to_string());
        }
    }
    // the tunnel's foundation from the ground model (solved, or found in the cache)
    match trackdyn::propagation::foundation::resolve(
        &mut sc,
        &base,
        std::io::stderr().is_terminal(),
    ) {
        Ok(Some(f)) => eprintln!(
            "tunnel foundation from {} (impedance fit {}-{} Hz, {}): k = {:.4e} N/m^2, c = {:.4e} N s/m^2",
            f.ground_config,
            f.fit.lowest_hz,
            f.fit.highest_hz,
            if f.from_cache { "from the cache" } else { "solved" },
            f.fit.stiffness_n_per_m2,
            f.fit.damping_n_s_per_m2
        ),
        Ok(None) => {}
        Err(e) => {
            let _ = output::write_status(out, &sc, "failed", &e.to_string(), None);
            return fail(ground_exit(&e), &e.to_string());
        }
    }
    let stop = Arc::new(AtomicBool::new(false));
    {
        let s = stop.clone();
        let _ = ctrlc::set_handler(move || s.store(true, Ordering::SeqCst));
    }
    let bar = if std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new(sc.steps() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} {msg} [{bar:40}] {pos}/{len} steps, {eta} left",
            )
            .expect("template")
            .progress_chars("=> "),
        );
        b.set_message(sc.name.clone());
        Some(b)
    } else {
        None
    };
    let res = run::execute_threads(
        &sc,
        &base,
        &stop,
        &mut |s, _| {
            if let Some(b) = &bar {
                b.set_position(s as u64);
            }
        },
        threads,
    );
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    match res {
        Ok(r) => {
            if let Err(e) = output::write_results(out, &sc, &r) {
                let _ = output::write_status(out, &sc, "failed", &e.to_string(), None);
                return fail(1, &e.to_string());
            }
            println!(
                "{} ({} DOF, {} steps, {:.2} s)",
                sc.name, r.solver.dof, r.solver.steps, r.solver.wall_time_s
            );
            print!("{}", output::maxima_table(&r));
            println!(
                "contact iterations per step: mean {:.2}, max {}; contact loss: {} events, {:.4} s{}",
                r.solver.contact_iterations_mean,
                r.solver.contact_iterations_max,
                r.contact_loss.events,
                r.contact_loss.duration_s,
                if r.contact_loss.worst_wheel > 0 { format!(", worst wheel {}", r.contact_loss.worst_wheel) } else { String::new() }
            );
            if let Some(a) = &r.assessment {
                print!("{}", output::assessment_lines(a));
            }
            if let Some(g) = &r.receivers {
                print!("{}", trackdyn::propagation::predict::receivers_table(g));
            }
            println!("results in {}", out.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            let (status, code, t) = match &e {
                RunError::Analysis(AnalysisError::Interrupted { time_s, .. }) => {
                    ("incomplete", 130u8, Some(*time_s))
                }
                e if e.is_input() => ("failed", 2, None),
                RunError::Analysis(AnalysisError::ContactNotConverged { time_s, .. })
                | RunError::Analysis(AnalysisError::NonFinite { time_s, .. }) => {
                    ("failed", 1, Some(*time_s))
                }
                _ => ("failed", 1, None),
            };
            let _ = output::write_status(out, &sc, status, &e.to_string(), t);
            fail(code, &e.to_string())
        }
    }
}
