//! `trackdyn run` (one scenario end to end), `trackdyn init` (the default scenario,
//! every key described) and `trackdyn scenarios` (the embedded ones).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use super::{fail, ground_exit, read_scenario, stop_flag};
use crate::analysis::AnalysisError;
use crate::output;
use crate::run::{self, RunError};
use crate::scenario::diagnostic::render_all;
use crate::scenario::embedded;

/// `run --threads`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum ThreadsArg {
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

#[derive(clap::Args)]
pub struct RunArgs {
    /// Scenario file or embedded scenario name.
    pub scenario: Option<String>,
    /// Output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Override a key, e.g. --set run.speed_km_h=250 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Overwrite results already in the output directory.
    #[arg(long)]
    pub force: bool,
    /// Validate the scenario and print the warnings, without running.
    #[arg(long)]
    pub check: bool,
    /// Threads of the time loop. The track is solved in two halves; auto: the second
    /// half on a second core while that is measured to be faster (it is on a quiet
    /// two-core machine, by about a quarter), else on the first; 2: always on a second
    /// core; 1: one core. The numbers are the same bit for bit (docs/performance.md).
    #[arg(long, value_enum, default_value_t = ThreadsArg::Auto)]
    pub threads: ThreadsArg,
}

/// `trackdyn run`.
pub fn main(a: RunArgs) -> ExitCode {
    cmd_run(
        a.scenario.as_deref(),
        &a.out,
        &a.sets,
        a.force,
        a.check,
        a.threads.into(),
    )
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
    // the 2D model's tunnel against the ground files' (a warning each, both keys named)
    let tunnel = crate::propagation::tunnel::warnings(&sc, &base);
    for w in &tunnel {
        eprintln!("{w}");
    }
    if check_only {
        println!(
            "{}: valid ({} warnings)",
            sc.name,
            warnings.len() + tunnel.len()
        );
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
    if let Ok(Some(g)) = crate::propagation::predict::setup(&sc, &base) {
        if let Err(e) =
            crate::propagation::predict::ensure(&sc, &g, std::io::stderr().is_terminal())
        {
            let _ = output::write_status(out, &sc, "failed", &e.to_string(), None);
            return fail(ground_exit(&e), &e.to_string());
        }
    }
    // the tunnel's foundation from the ground model (solved, or found in the cache)
    match crate::propagation::foundation::resolve(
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
    let stop = stop_flag();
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
                print!("{}", crate::propagation::predict::receivers_table(g));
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

#[derive(clap::Args)]
pub struct InitArgs {
    /// Where to write it.
    #[arg(default_value = "scenario.toml")]
    pub path: PathBuf,
    /// Overwrite an existing file.
    #[arg(long)]
    pub force: bool,
}

/// `trackdyn init`: the default scenario, every key described.
pub fn init(a: InitArgs) -> ExitCode {
    let InitArgs { path, force } = a;
    if path.exists() && !force {
        return fail(
            2,
            &format!("{} exists; pass --force to overwrite", path.display()),
        );
    }
    let text = crate::scenario::Scenario::template();
    match std::fs::write(&path, text) {
        Ok(()) => {
            println!("wrote {}", path.display());
            ExitCode::SUCCESS
        }
        Err(e) => fail(1, &format!("cannot write {}: {e}", path.display())),
    }
}

/// `trackdyn scenarios`: the embedded reference scenarios, a line each.
pub fn scenarios() -> ExitCode {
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
