//! `trackdyn study` (several cases and seeds side by side, condensed into Table 5) and
//! its steps on a Slurm cluster, `study plan`, `study task` and `study collect`
//! (docs/cluster.md).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Subcommand;

use super::{env_usize, fail, stop_flag};

#[derive(clap::Args)]
pub struct StudyArgs {
    #[command(subcommand)]
    pub action: Option<StudyCmd>,
    /// Study file (TOML); default: the paper's cases 1-9 (`paper`).
    pub study: Option<String>,
    /// Output directory.
    #[arg(long, default_value = "study")]
    pub out: PathBuf,
    /// Irregularity samples per random case (default: the study file's `seeds`, 1).
    #[arg(long)]
    pub seeds: Option<usize>,
    /// Cases run in parallel, 1 to 1024 (default: all cores; with 1, each run may use two cores as
    /// `run --threads auto` does). Results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Finish an interrupted study: re-run only the runs without a complete result.
    #[arg(long)]
    pub resume: bool,
    /// Run again over an existing study.
    #[arg(long)]
    pub force: bool,
    /// Skip the plots.
    #[arg(long)]
    pub no_plots: bool,
}

/// The steps of a study on a cluster (docs/cluster.md).
#[derive(Subcommand)]
pub enum StudyCmd {
    /// Write a study directory for a Slurm job array: plan.json (every run, its scenario
    /// and seed) and trackdyn-study.sbatch, one array task per K runs.
    Plan(PlanArgs),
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

#[derive(clap::Args)]
pub struct PlanArgs {
    /// Study file (TOML); default: the paper's cases 1-9 (`paper`).
    pub study: Option<String>,
    /// The study directory (on a filesystem every node sees).
    #[arg(long)]
    pub out: PathBuf,
    /// Irregularity samples per random case (default: the study file's `seeds`, 1).
    #[arg(long)]
    pub seeds: Option<usize>,
    /// Runs an array task does, one after the other (or side by side over its cpus).
    #[arg(long, default_value_t = 1)]
    pub per_task: usize,
    /// Cores an array task asks for (`#SBATCH --cpus-per-task`).
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: usize,
    /// At most this many array tasks at once (`--array=0-M%P`).
    #[arg(long)]
    pub throttle: Option<usize>,
    /// The Slurm partition (`#SBATCH --partition`).
    #[arg(long)]
    pub partition: Option<String>,
    /// A task's time limit in minutes, instead of the estimate.
    #[arg(long)]
    pub time_min: Option<u64>,
    /// A task's memory in MB, instead of the estimate.
    #[arg(long)]
    pub mem_mb: Option<u64>,
    /// The trackdyn the tasks start (default: this one). `TRACKDYN` in the job's
    /// environment overrides it.
    #[arg(long)]
    pub binary: Option<PathBuf>,
    /// Submit the array with sbatch once the plan is written.
    #[arg(long)]
    pub submit: bool,
    /// Plan again over an existing study directory.
    #[arg(long)]
    pub force: bool,
}

/// `trackdyn study [plan|task|collect]`.
pub fn main(a: StudyArgs) -> ExitCode {
    match a.action {
        Some(step) => cmd_study_cluster(step),
        None => cmd_study(
            a.study.as_deref(),
            a.out,
            a.seeds,
            a.jobs,
            a.resume,
            a.force,
            !a.no_plots,
        ),
    }
}

fn cmd_study_cluster(a: StudyCmd) -> ExitCode {
    match a {
        StudyCmd::Plan(p) => plan(p),
        StudyCmd::Task { dir, index, jobs } => task(dir, index, jobs),
        StudyCmd::Collect { dir, no_plots } => collect(dir, no_plots),
    }
}

/// A study's error: 2 for invalid input, 1 for reading or writing.
fn study_failure(e: crate::study::StudyError) -> ExitCode {
    use crate::study::StudyError;
    match e {
        StudyError::Invalid(m) => fail(2, &m),
        StudyError::Io(m) => fail(1, &m),
    }
}

/// `trackdyn study plan`: the plan and the batch script written, and submitted if asked.
fn plan(a: PlanArgs) -> ExitCode {
    use crate::study;
    use crate::study::cluster::{self, PlanOptions};
    let failure = study_failure;
    let PlanArgs {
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
    } = a;
    let (spec, dir) = match study::load(study.as_deref(), &[]) {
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

/// `trackdyn study task`: one array task's runs.
fn task(dir: PathBuf, index: Option<usize>, jobs: Option<usize>) -> ExitCode {
    use crate::study::cluster;
    let failure = study_failure;
    let index = match index.map(Ok).unwrap_or_else(|| {
        env_usize("SLURM_ARRAY_TASK_ID")?
            .ok_or_else(|| "error: no --index and no SLURM_ARRAY_TASK_ID: which task?".to_string())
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
    let stop = stop_flag();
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

/// `trackdyn study collect`: Table 5 and the plots once every run is complete, else the
/// missing runs and the line that reruns their tasks.
fn collect(dir: PathBuf, no_plots: bool) -> ExitCode {
    use crate::study;
    use crate::study::cluster::{self, CollectError};
    let failure = study_failure;
    match cluster::collect(&dir, !no_plots) {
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
    use crate::study::{self, StudyError};
    let (spec, dir) = match study::load(study, &[]) {
        Ok(x) => x,
        Err(e) => return fail(2, &e.to_string()),
    };
    let stop = stop_flag();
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
