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
use trackdyn::output;
use trackdyn::run::{self, RunError};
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
}

fn fail(code: u8, msg: &str) -> ExitCode {
    for l in msg.lines() {
        if l.starts_with("error") || l.starts_with("warning") {
            eprintln!("{l}");
        } else {
            eprintln!("error: {l}");
        }
    }
    ExitCode::from(code)
}

fn main() -> ExitCode {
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
        Cmd::Init { path, force } => {
            if path.exists() && !force {
                return fail(
                    2,
                    &format!("{} exists; pass --force to overwrite", path.display()),
                );
            }
            let text = embedded::get(embedded::DEFAULT).expect("default scenario is embedded");
            match std::fs::write(&path, text) {
                Ok(()) => {
                    println!("wrote {}", path.display());
                    ExitCode::SUCCESS
                }
                Err(e) => fail(1, &format!("cannot write {}: {e}", path.display())),
            }
        }
        Cmd::Run {
            scenario,
            out,
            sets,
            force,
            check,
        } => cmd_run(scenario.as_deref(), &out, &sets, force, check),
    }
}

fn cmd_run(
    spec: Option<&str>,
    out: &Path,
    sets: &[String],
    force: bool,
    check_only: bool,
) -> ExitCode {
    let (sc, base) = match scenario::load(spec, sets) {
        Ok(x) => x,
        Err(e) => return fail(2, &e.to_string()),
    };
    let warnings = match run::check(&sc) {
        Ok(w) => w,
        Err(e) => return fail(2, &e.to_string()),
    };
    if check_only {
        for w in &warnings {
            eprintln!("{w}");
        }
        println!("{}: valid ({} warnings)", sc.name, warnings.len());
        return ExitCode::SUCCESS;
    }
    for w in &warnings {
        eprintln!("{w}");
    }
    if let Err(e) = output::prepare_dir(out, force) {
        return fail(2, &e.to_string());
    }
    if let Err(e) = output::write_status(out, &sc, "incomplete", "running", Some(0.0)) {
        return fail(1, &e.to_string());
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
    let res = run::execute(&sc, &base, &stop, &mut |s, _| {
        if let Some(b) = &bar {
            b.set_position(s as u64);
        }
    });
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
