//! trackdyn command-line interface: it parses the arguments and dispatches to the
//! subcommand's file in `trackdyn::commands`, which does the work, prints and returns
//! the exit code.
//!
//! Exit codes: 0 success, 2 invalid input or usage, 1 a run that failed numerically or
//! on I/O, 130 interrupted.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use trackdyn::commands::{calibrate, ground, irregularity, receptance, run, schema, search, study};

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

#[derive(Subcommand)]
enum Cmd {
    /// Run a scenario (a TOML file or an embedded name; default: paper-case3).
    Run(run::RunArgs),
    /// Write the default scenario, with a comment on every key.
    Init(run::InitArgs),
    /// List the embedded reference scenarios.
    Scenarios,
    /// Write the JSON Schema (draft 2020-12) of an input file kind, for editors (taplo,
    /// Even Better TOML: README.md), or the template or parameter reference made from it.
    Schema(schema::SchemaArgs),
    /// Run a study: several cases (and seeds) side by side, condensed into Table 5.
    /// `study plan`, `study task` and `study collect` spread it over a Slurm job array
    /// (docs/cluster.md).
    #[command(args_conflicts_with_subcommands = true)]
    Study(study::StudyArgs),
    /// Fit scenario keys to measured or published values: the cases run at every trial
    /// set of values on the same seeds, Nelder-Mead on the uncertainty-weighted
    /// log-ratios, the covariance at the optimum (docs/fit.md).
    Fit(search::FitArgs),
    /// Find the value of one key at which a statistic over seeds of one maximum meets a
    /// limit (the paper's softest mat for 2 mm), by bracketing and Brent's method
    /// (docs/fit.md).
    Design(search::DesignArgs),
    /// The track's receptances: rail point and rail-to-slab and rail-to-tunnel transfer
    /// receptances for a unit harmonic force on the rail above a fastener and at
    /// mid-span, with the resonances found (CSV, JSON and a plot).
    Receptance(receptance::ReceptanceArgs),
    /// Calibrate the tunnel's Winkler foundation from the static 3D slab track–tunnel–soil
    /// model (paper section 2.2): the stiffness at which the 2D model's maximum tunnel
    /// settlement under the scenario's static train equals the 3D model's, to 1e-6.
    CalibrateFoundation(calibrate::CalibrateArgs),
    /// The 2.5D tunnel–ground model (docs/ground.md): the ground around the tunnel in
    /// motion, uniform along the track, solved per frequency and wavenumber.
    Ground {
        #[command(subcommand)]
        what: ground::GroundCmd,
    },
    /// Draw a random irregularity sample; write it, its PSD against the target and plots.
    Irregularity(irregularity::IrregularityArgs),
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
        Cmd::Run(a) => run::main(a),
        Cmd::Init(a) => run::init(a),
        Cmd::Scenarios => run::scenarios(),
        Cmd::Schema(a) => schema::main(a),
        Cmd::Study(a) => study::main(a),
        Cmd::Fit(a) => search::fit(a),
        Cmd::Design(a) => search::design(a),
        Cmd::Receptance(a) => receptance::main(a),
        Cmd::CalibrateFoundation(a) => calibrate::main(a),
        Cmd::Ground { what } => ground::main(what),
        Cmd::Irregularity(a) => irregularity::main(a),
    }
}
