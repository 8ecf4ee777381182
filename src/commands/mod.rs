//! The application layer: one file a subcommand, each with its command-line options
//! (`clap::Args`), the work it asks of the library, what it prints and its exit code.
//! The binary (`src/bin/trackdyn.rs`) only parses the arguments and dispatches.
//!
//! Exit codes: 0 success, 2 invalid input or usage, 1 a run that failed numerically or
//! on I/O, 130 interrupted.
//!
//! - `run`: `run`, `init`, `scenarios`; `study`: `study` and `study plan|task|collect`;
//!   `schema`; `search`: `fit` and `design`; `receptance`; `calibrate`:
//!   `calibrate-foundation`; `ground` and `ground_impedance`: `ground transfer` and
//!   `ground impedance`; `irregularity`.
pub mod calibrate;
pub mod ground;
pub mod ground_impedance;
pub mod irregularity;
pub mod receptance;
pub mod run;
pub mod schema;
pub mod search;
pub mod study;

use std::path::Path;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::scenario;

/// Print `msg` as errors and return `code`. A message that starts as an error or a
/// warning is printed as it is (rendered diagnostics, with their `-->` and `|` lines);
/// in any other, each line becomes an error.
pub fn fail(code: u8, msg: &str) -> ExitCode {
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

/// A command's output directory that holds its results (`marker`) already is not
/// overwritten without --force: exit code 2.
pub(crate) fn refuse_existing(out: &Path, marker: &str, force: bool) -> Result<(), ExitCode> {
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
pub(crate) fn read_scenario(
    spec: Option<&str>,
    sets: &[String],
) -> Result<(scenario::Source, scenario::Scenario), ExitCode> {
    let src = scenario::Source::read(spec).map_err(|e| fail(2, &e.to_string()))?;
    let sc = src.parse(sets).map_err(|e| fail(2, &e.to_string()))?;
    Ok((src, sc))
}

/// `--init FILE`: write a default file with every key described (refused over an
/// existing file without --force).
pub(crate) fn write_init(path: &Path, text: &str, force: bool) -> ExitCode {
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
pub(crate) fn read_config(
    config: Option<&Path>,
    default: &str,
) -> Result<(String, String), ExitCode> {
    match config {
        None => Ok((default.to_string(), "paper tunnel (default)".to_string())),
        Some(p) => match std::fs::read_to_string(p) {
            Ok(t) => Ok((t, p.display().to_string())),
            Err(e) => Err(fail(2, &format!("cannot read {}: {e}", p.display()))),
        },
    }
}

pub(crate) fn env_usize(name: &str) -> Result<Option<usize>, String> {
    match std::env::var(name) {
        Ok(v) => v
            .trim()
            .parse::<usize>()
            .map(Some)
            .map_err(|_| format!("error: {name} = {v:?}: not a non-negative integer")),
        Err(_) => Ok(None),
    }
}

pub(crate) fn stop_flag() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let _ = ctrlc::set_handler(move || s.store(true, Ordering::SeqCst));
    stop
}

/// A command's error printed, with its exit code: 2 for invalid input, 1 for reading
/// or writing.
pub(crate) fn command_failure(e: irregularity::CommandError) -> ExitCode {
    match e {
        irregularity::CommandError::Invalid(m) => fail(2, &m),
        irregularity::CommandError::Io(m) => fail(1, &m),
    }
}

/// The exit code of a ground model's failure: 2 for invalid input, 1 for reading or
/// writing.
pub(crate) fn ground_exit(e: &crate::propagation::GroundRunError) -> u8 {
    if matches!(e, crate::propagation::GroundRunError::Invalid(_)) {
        2
    } else {
        1
    }
}
