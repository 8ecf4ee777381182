//! `trackdyn fit` (scenario keys fitted to measurements) and `trackdyn design` (the
//! value of one key at which a statistic meets a limit): docs/fit.md.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use super::{fail, stop_flag, write_init};

/// The options `fit` and `design` share.
#[derive(clap::Args)]
pub struct SearchArgs {
    /// Runs in parallel, 1 to 1024 (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Continue an interrupted search: its complete runs are read back, not rerun.
    #[arg(long)]
    pub resume: bool,
    /// Override a key of the fit or design file, e.g. --set optimiser.max_evaluations=20
    /// (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Start again over an existing search in the output directory (or overwrite the
    /// --init file).
    #[arg(long)]
    pub force: bool,
    /// Skip the plots.
    #[arg(long)]
    pub no_plots: bool,
}

#[derive(clap::Args)]
pub struct FitArgs {
    /// The fit file (TOML; `--init` writes one with every key described).
    pub fit: Option<PathBuf>,
    /// Write an example fit file, every key described, and stop.
    #[arg(long, value_name = "FILE")]
    pub init: Option<PathBuf>,
    /// Output directory (every evaluation's runs are kept there).
    #[arg(long, default_value = "fit")]
    pub out: PathBuf,
    #[command(flatten)]
    pub search: SearchArgs,
}

#[derive(clap::Args)]
pub struct DesignArgs {
    /// The design file (TOML; `--init` writes one with every key described).
    pub design: Option<PathBuf>,
    /// Write the paper's design question as a design file, every key described, and stop.
    #[arg(long, value_name = "FILE")]
    pub init: Option<PathBuf>,
    /// Output directory (every evaluation's runs are kept there).
    #[arg(long, default_value = "design")]
    pub out: PathBuf,
    #[command(flatten)]
    pub search: SearchArgs,
}

/// `trackdyn fit`.
pub fn fit(a: FitArgs) -> ExitCode {
    cmd_search(
        SearchKind::Fit,
        a.fit.as_deref(),
        a.init.as_deref(),
        a.out,
        a.search,
    )
}

/// `trackdyn design`.
pub fn design(a: DesignArgs) -> ExitCode {
    cmd_search(
        SearchKind::Design,
        a.design.as_deref(),
        a.init.as_deref(),
        a.out,
        a.search,
    )
}

/// The exit code of a fit's or a design's error.
fn fit_failure(
    e: crate::fit::FitError,
    source: Option<&crate::fit::FitSource>,
    out: &Path,
    what: &str,
) -> ExitCode {
    use crate::fit::FitError;
    match e {
        FitError::Invalid(m) => fail(2, &m),
        FitError::Findings(f) => match source {
            Some(s) => fail(2, &s.render(&f)),
            None => fail(2, &FitError::Findings(f).to_string()),
        },
        FitError::Io(m) | FitError::Failed(m) => fail(1, &m),
        // a search ends on its budget; this would be a defect
        e @ FitError::BudgetSpent => fail(1, &e.to_string()),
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
    use crate::fit::{design, load_design, load_fit, report, search, DesignSpec, FitSpec, Options};
    let name = match kind {
        SearchKind::Fit => "fit",
        SearchKind::Design => "design",
    };
    if let Some(path) = init {
        let text = match kind {
            SearchKind::Fit => FitSpec::template(),
            SearchKind::Design => DesignSpec::template(),
        };
        return write_init(path, &text, a.force);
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
    // the file's problems point at their values in it, also when a later check finds them
    let mut source = None;
    let done = match kind {
        SearchKind::Fit => load_fit(file, &a.sets).and_then(|(f, dir, s)| {
            source = Some(s);
            search::execute(f, &dir, &opts, &stop, &progress).map(|r| report::terminal(&r))
        }),
        SearchKind::Design => load_design(file, &a.sets).and_then(|(d, dir, s)| {
            source = Some(s);
            design::execute(d, &dir, &opts, &stop, &progress).map(|r| design::sentence(&r) + "\n")
        }),
    };
    match done {
        Ok(text) => {
            print!("{text}");
            println!("results in {}", out.display());
            ExitCode::SUCCESS
        }
        Err(e) => fit_failure(e, source.as_ref(), &out, name),
    }
}
