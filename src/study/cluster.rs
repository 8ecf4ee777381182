//! A study spread over a scheduler's job array: a study directory that holds the plan
//! of every run (`plan.json`), a batch script, and the runs' results as `trackdyn study`
//! writes them; `task` runs one task's share of the runs, `collect` condenses them.
//!
//! The directory is the only thing the three steps share, so any scheduler (or a shell
//! loop) can drive `trackdyn study task DIR --index I`. docs/cluster.md describes the
//! formats.
//!
//! ```text
//! DIR/plan.json                 every run: case, seed, scenario (TOML, defaults filled
//!                               in), its directory, cost; the tasks' runs; resources
//! DIR/trackdyn-study.sbatch     the Slurm job array, one task per `per_task` runs
//! DIR/slurm/task-<job>_<i>.out  stdout and stderr of each task (Slurm writes them)
//! DIR/runs/<case>/seed-<s>/     one run's results; summary.json last, "complete" only
//!                               when every file of the run is written
//! DIR/table5.csv, study.json…   written by `collect`
//! ```

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::{
    finish, job_pool, plan, reuse, run_jobs, Job, Outcome, StudyError, StudyResult, StudySpec,
};
use crate::output;
use crate::scenario;

/// The plan's file name in the study directory.
pub const PLAN_FILE: &str = "plan.json";
/// The batch script's file name in the study directory.
pub const SCRIPT_FILE: &str = "trackdyn-study.sbatch";
/// What `plan.json`'s `format` says; a task refuses any other.
pub const PLAN_FORMAT: &str = "trackdyn-study-plan/1";

/// Seconds a DOF-step of the time loop, as measured on the project's machine for the
/// paper's runs (6 to 7 ns: docs/performance.md), times a margin of 3 for a slower or
/// shared cluster core.
const TIME_S_PER_DOF_STEP: f64 = 3.0 * 7e-9;
/// Seconds a run costs besides its time loop (reading, static state, assessment, files)
/// with the same margin, and a task's start.
const TIME_S_PER_RUN: f64 = 30.0;
const TIME_S_PER_TASK: f64 = 120.0;
/// Resident memory of a run: about 20 MB and 4 KB a DOF (51 MB for the 7 696 DOF of
/// paper-case3, 90 MB for the 17 296 of paper-case8), doubled; at least 256 MB.
fn memory_mb(dof: usize) -> u64 {
    let est = 20.0 + 4.0e-3 * dof as f64;
    let mb = (2.0 * est).max(256.0);
    (mb / 64.0).ceil() as u64 * 64
}

/// One run of the plan.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PlannedRun {
    pub index: usize,
    pub case: String,
    pub case_index: usize,
    /// Index of the seed within the case (0 for a deterministic case).
    pub sample: usize,
    pub seed: Option<u64>,
    /// The run's directory, relative to the study directory.
    pub dir: String,
    /// Where the files the scenario names resolve (absolute).
    pub base: String,
    pub dof: usize,
    pub steps: usize,
    /// The run's share of the task's time limit.
    pub estimated_time_s: f64,
    /// The scenario, every default filled in, as `trackdyn run` reads it.
    pub scenario: String,
}

/// What each array task asks of the scheduler.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Resources {
    pub cpus_per_task: usize,
    /// The longest task's estimate, with its margin.
    pub time_limit_s: u64,
    pub memory_mb: u64,
    /// At most this many tasks at once (`--array=0-M%P`); None: no limit.
    pub throttle: Option<usize>,
    pub partition: Option<String>,
}

/// `plan.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Manifest {
    pub format: String,
    pub trackdyn_version: String,
    pub study: StudySpec,
    pub seeds: usize,
    pub per_task: usize,
    pub runs: Vec<PlannedRun>,
    /// The runs of each task, by index.
    pub tasks: Vec<Vec<usize>>,
    pub resources: Resources,
    /// The binary the batch script starts.
    pub binary: String,
}

/// Options of `trackdyn study plan`.
#[derive(Clone, Debug)]
pub struct PlanOptions {
    pub out: PathBuf,
    pub seeds: Option<usize>,
    pub per_task: usize,
    pub cpus_per_task: usize,
    pub throttle: Option<usize>,
    pub partition: Option<String>,
    /// Overrides of the estimated time limit and memory.
    pub time_limit_s: Option<u64>,
    pub memory_mb: Option<u64>,
    pub binary: PathBuf,
    pub force: bool,
}

fn io(what: &Path, e: impl std::fmt::Display) -> StudyError {
    StudyError::Io(format!("error: {}: {e}", what.display()))
}

fn absolute(p: &Path) -> Result<PathBuf, StudyError> {
    std::path::absolute(p).map_err(|e| io(p, e))
}

/// `H:MM:SS`, as sbatch's `--time` takes it.
pub fn slurm_time(s: u64) -> String {
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

/// The plan of `spec`'s runs as `trackdyn study` would run them, in tasks of
/// `per_task` runs (longest first, so that the tasks are alike).
pub fn make_plan(
    spec: &StudySpec,
    study_dir: &Path,
    opts: &PlanOptions,
) -> Result<Manifest, StudyError> {
    super::check(spec)?;
    let seeds = opts.seeds.unwrap_or(spec.seeds);
    if seeds == 0 || seeds > 1000 {
        return Err(StudyError::Invalid(format!(
            "error: --seeds = {seeds}: must be 1 to 1000"
        )));
    }
    if opts.per_task == 0 {
        return Err(StudyError::Invalid(
            "error: --per-task = 0: must be at least 1".into(),
        ));
    }
    if opts.cpus_per_task == 0 {
        return Err(StudyError::Invalid(
            "error: --cpus-per-task = 0: must be at least 1".into(),
        ));
    }
    if opts.throttle == Some(0) {
        return Err(StudyError::Invalid(
            "error: --throttle = 0: must be at least 1".into(),
        ));
    }
    let out = absolute(&opts.out)?;
    let jobs = plan(spec, study_dir, seeds, &out)?;
    let mut runs = Vec::with_capacity(jobs.len());
    for (index, j) in jobs.iter().enumerate() {
        let text = toml::to_string(&j.scenario)
            .map_err(|e| StudyError::Io(format!("error: run {index}: scenario: {e}")))?;
        // The task reads the scenario back from this text: it must be the same one.
        let back = scenario::parse(&text, "plan", &[])
            .map_err(|e| StudyError::Io(format!("error: run {index}: scenario: {e}")))?;
        if toml::to_string(&back).ok().as_deref() != Some(text.as_str()) {
            return Err(StudyError::Io(format!(
                "error: run {index}: the scenario does not read back as written"
            )));
        }
        let dof = ((j.scenario.track.length_m / j.scenario.track.element_size_m).round() as usize
            + 1)
            * crate::track::DOF_PER_NODE;
        let steps = j.scenario.steps();
        let rel = j.dir.strip_prefix(&out).unwrap_or(&j.dir);
        runs.push(PlannedRun {
            index,
            case: spec.cases[j.case].name.clone(),
            case_index: j.case,
            sample: j.sample,
            seed: j.seed,
            dir: rel.display().to_string(),
            base: absolute(&j.base)?.display().to_string(),
            dof,
            steps,
            estimated_time_s: TIME_S_PER_RUN + TIME_S_PER_DOF_STEP * dof as f64 * steps as f64,
            scenario: text,
        });
    }
    // Longest first, dealt out in turn: task t gets runs t, t + T, t + 2T… of that
    // order, so the tasks' times differ by at most a run.
    let mut order: Vec<usize> = (0..runs.len()).collect();
    order.sort_by(|&a, &b| {
        runs[b]
            .estimated_time_s
            .total_cmp(&runs[a].estimated_time_s)
            .then(a.cmp(&b))
    });
    let n_tasks = runs.len().div_ceil(opts.per_task);
    let mut tasks = vec![Vec::new(); n_tasks];
    for (k, &i) in order.iter().enumerate() {
        tasks[k % n_tasks].push(i);
    }
    for t in &mut tasks {
        t.sort_unstable();
    }
    // A task runs its runs over its cpus, one core each.
    let task_time = |t: &[usize]| {
        let sum: f64 = t.iter().map(|&i| runs[i].estimated_time_s).sum();
        let longest = t
            .iter()
            .map(|&i| runs[i].estimated_time_s)
            .fold(0.0, f64::max);
        TIME_S_PER_TASK + (sum / opts.cpus_per_task as f64).max(longest)
    };
    let est_time = tasks.iter().map(|t| task_time(t)).fold(0.0, f64::max);
    let est_mem = runs.iter().map(|r| memory_mb(r.dof)).max().unwrap_or(256)
        * opts.cpus_per_task.min(opts.per_task) as u64;
    Ok(Manifest {
        format: PLAN_FORMAT.into(),
        trackdyn_version: env!("CARGO_PKG_VERSION").into(),
        study: spec.clone(),
        seeds,
        per_task: opts.per_task,
        runs,
        tasks,
        resources: Resources {
            cpus_per_task: opts.cpus_per_task,
            time_limit_s: opts
                .time_limit_s
                .unwrap_or_else(|| (est_time / 60.0).ceil() as u64 * 60),
            memory_mb: opts.memory_mb.unwrap_or(est_mem),
            throttle: opts.throttle,
            partition: opts.partition.clone(),
        },
        binary: opts.binary.display().to_string(),
    })
}

/// Shell-quote `s` for a bash script.
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// The Slurm batch script of a plan in study directory `dir` (absolute).
pub fn sbatch_script(m: &Manifest, dir: &Path) -> String {
    let r = &m.resources;
    let last = m.tasks.len().saturating_sub(1);
    let throttle = r.throttle.map(|p| format!("%{p}")).unwrap_or_default();
    let d = dir.display().to_string();
    let mut s = String::new();
    s.push_str("#!/bin/bash\n");
    s.push_str(&format!(
        "# trackdyn study {:?}: {} runs in {} tasks of up to {} (trackdyn {}).\n",
        m.study.name,
        m.runs.len(),
        m.tasks.len(),
        m.per_task,
        m.trackdyn_version
    ));
    s.push_str(
        "# Submit: sbatch THIS_FILE. Afterwards: trackdyn study collect on the directory.\n",
    );
    s.push_str("# Time and memory are estimates from the runs' DOF and steps (docs/cluster.md).\n");
    s.push_str(&format!(
        "#SBATCH --job-name={}\n",
        format!("trackdyn-{}", m.study.name).replace(char::is_whitespace, "_")
    ));
    s.push_str(&format!("#SBATCH --array=0-{last}{throttle}\n"));
    s.push_str("#SBATCH --ntasks=1\n");
    s.push_str(&format!("#SBATCH --cpus-per-task={}\n", r.cpus_per_task));
    s.push_str(&format!("#SBATCH --time={}\n", slurm_time(r.time_limit_s)));
    s.push_str(&format!("#SBATCH --mem={}M\n", r.memory_mb));
    if let Some(p) = &r.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    s.push_str(&format!("#SBATCH --output={d}/slurm/task-%A_%a.out\n"));
    s.push_str(&format!("#SBATCH --error={d}/slurm/task-%A_%a.err\n"));
    s.push_str("set -euo pipefail\n");
    s.push_str(
        "# TRACKDYN in the environment overrides the binary (a `module load`ed one, say).\n",
    );
    s.push_str(&format!(
        "exec \"${{TRACKDYN:-{}}}\" study task {} --index \"$SLURM_ARRAY_TASK_ID\"\n",
        m.binary.replace('"', "\\\""),
        quote(&d)
    ));
    s
}

/// What `plan` wrote.
#[derive(Debug)]
pub struct Planned {
    pub manifest: Manifest,
    pub dir: PathBuf,
    pub script: PathBuf,
}

/// Write the plan of a study into `opts.out`: the batch script, the slurm/ directory
/// for the tasks' logs, and plan.json last. Refuses a directory that holds a plan or
/// a study unless `force`.
pub fn write_plan(
    spec: &StudySpec,
    study_dir: &Path,
    opts: &PlanOptions,
) -> Result<Planned, StudyError> {
    let m = make_plan(spec, study_dir, opts)?;
    let dir = absolute(&opts.out)?;
    for f in [PLAN_FILE, "study.json"] {
        if dir.join(f).exists() && !opts.force {
            return Err(StudyError::Invalid(format!(
                "error: {} holds a study already ({f}); pass --force to plan it again",
                dir.display()
            )));
        }
    }
    std::fs::create_dir_all(dir.join("slurm")).map_err(|e| io(&dir, e))?;
    let _ = std::fs::remove_file(dir.join("study.json"));
    let script = sbatch_script(&m, &dir);
    let e = |e: output::OutputError| StudyError::Io(format!("error: {e}"));
    output::write_atomic(&dir, SCRIPT_FILE, script.as_bytes()).map_err(e)?;
    let js = serde_json::to_string_pretty(&m).expect("json");
    output::write_atomic(&dir, PLAN_FILE, js.as_bytes()).map_err(e)?;
    Ok(Planned {
        manifest: m,
        script: dir.join(SCRIPT_FILE),
        dir,
    })
}

/// Submit the batch script with `sbatch --parsable` (only the tasks `array`, if given);
/// the job id. `sbatch` absent or failing is an error that says so.
pub fn submit(script: &Path, array: Option<&str>) -> Result<String, StudyError> {
    let sbatch = std::env::var_os("SBATCH").unwrap_or_else(|| "sbatch".into());
    let mut cmd = std::process::Command::new(&sbatch);
    cmd.arg("--parsable");
    if let Some(a) = array {
        cmd.arg(format!("--array={a}"));
    }
    cmd.arg(script);
    let o = cmd.output().map_err(|e| {
        StudyError::Io(format!(
            "error: cannot start {}: {e}; is Slurm installed and on PATH?",
            sbatch.to_string_lossy()
        ))
    })?;
    if !o.status.success() {
        return Err(StudyError::Io(format!(
            "error: sbatch {} failed ({}): {}",
            script.display(),
            o.status,
            String::from_utf8_lossy(&o.stderr).trim()
        )));
    }
    let out = String::from_utf8_lossy(&o.stdout);
    let id = out.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(StudyError::Io(format!(
            "error: sbatch {} printed no job id: {:?}",
            script.display(),
            out.trim()
        )));
    }
    Ok(id)
}

/// Read a study directory's plan.
pub fn read_plan(dir: &Path) -> Result<Manifest, StudyError> {
    let p = dir.join(PLAN_FILE);
    let text = std::fs::read_to_string(&p).map_err(|e| {
        StudyError::Invalid(format!(
            "error: {}: cannot read: {e}; `trackdyn study plan --out {}` writes it",
            p.display(),
            dir.display()
        ))
    })?;
    let m: Manifest = serde_json::from_str(&text)
        .map_err(|e| StudyError::Invalid(format!("error: {}: {e}", p.display())))?;
    if m.format != PLAN_FORMAT {
        return Err(StudyError::Invalid(format!(
            "error: {}: format = {:?}: this trackdyn reads {PLAN_FORMAT:?}",
            p.display(),
            m.format
        )));
    }
    Ok(m)
}

/// The jobs of a plan, their scenarios read back, their directories in `dir`.
fn jobs_of(m: &Manifest, dir: &Path) -> Result<Vec<Job>, StudyError> {
    m.runs
        .iter()
        .map(|r| {
            let origin = format!(
                "{} run {} ({} seed {:?})",
                PLAN_FILE, r.index, r.case, r.seed
            );
            let sc = scenario::parse(&r.scenario, &origin, &[])
                .map_err(|e| StudyError::Invalid(format!("error: {e}")))?;
            Ok(Job {
                case: r.case_index,
                sample: r.sample,
                seed: r.seed,
                scenario: sc,
                base: PathBuf::from(&r.base),
                dir: dir.join(&r.dir),
                cost: r.dof as f64 * r.steps as f64,
            })
        })
        .collect()
}

/// What a task did.
#[derive(Debug)]
pub struct TaskResult {
    pub index: usize,
    pub runs: usize,
    pub done: usize,
    pub reused: usize,
    pub failed: Vec<String>,
    pub interrupted: usize,
}

/// Run task `index` of the plan in `dir`: its runs not already complete, over
/// `threads` cores (one a run; a lone run may use two).
pub fn task(
    dir: &Path,
    index: usize,
    threads: usize,
    stop: &AtomicBool,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<TaskResult, StudyError> {
    let m = read_plan(dir)?;
    let Some(mine) = m.tasks.get(index) else {
        return Err(StudyError::Invalid(format!(
            "error: --index = {index}: the plan has tasks 0 to {}",
            m.tasks.len().saturating_sub(1)
        )));
    };
    if threads > super::MAX_JOBS {
        return Err(StudyError::Invalid(format!(
            "error: --jobs = {threads}: must be 1 to {}",
            super::MAX_JOBS
        )));
    }
    let jobs = jobs_of(&m, dir)?;
    let threads = threads.max(1).min(mine.len().max(1));
    let (pool, per_job) = job_pool(threads)?;
    let mut order = mine.clone();
    order.sort_by(|&a, &b| jobs[b].cost.total_cmp(&jobs[a].cost).then(a.cmp(&b)));
    let names: Vec<String> = m.study.cases.iter().map(|c| c.name.clone()).collect();
    let outcomes = run_jobs(&names, &jobs, &order, &pool, per_job, true, stop, progress);
    let mut r = TaskResult {
        index,
        runs: mine.len(),
        done: 0,
        reused: 0,
        failed: Vec::new(),
        interrupted: 0,
    };
    for (i, o) in outcomes {
        match o {
            Outcome::Done { reused: true, .. } => r.reused += 1,
            Outcome::Done { .. } => r.done += 1,
            Outcome::Interrupted(_) => r.interrupted += 1,
            Outcome::Failed(msg) => r
                .failed
                .push(format!("{} ({}): {msg}", m.runs[i].case, m.runs[i].dir)),
        }
    }
    Ok(r)
}

/// A run of the plan without a complete result.
#[derive(Debug, Clone)]
pub struct Missing {
    pub run: usize,
    pub task: usize,
    pub case: String,
    pub dir: String,
    /// What its summary.json says ("incomplete", "failed"), or "not started".
    pub status: String,
}

/// Why `collect` could not condense.
#[derive(Debug)]
pub enum CollectError {
    Study(StudyError),
    /// Runs without a complete result, and the sbatch line that reruns their tasks.
    Missing {
        missing: Vec<Missing>,
        rerun: String,
    },
}

impl From<StudyError> for CollectError {
    fn from(e: StudyError) -> Self {
        CollectError::Study(e)
    }
}

/// `1,3,5-8`: a list of task indices as sbatch's `--array` takes it.
pub fn array_list(tasks: &[usize]) -> String {
    let mut t = tasks.to_vec();
    t.sort_unstable();
    t.dedup();
    let mut parts = Vec::new();
    let mut k = 0;
    while k < t.len() {
        let mut e = k;
        while e + 1 < t.len() && t[e + 1] == t[e] + 1 {
            e += 1;
        }
        parts.push(if e == k {
            t[k].to_string()
        } else {
            format!("{}-{}", t[k], t[e])
        });
        k = e + 1;
    }
    parts.join(",")
}

fn status_of(dir: &Path) -> String {
    let Ok(text) = std::fs::read_to_string(dir.join("summary.json")) else {
        return "no summary.json (not run, or lost)".into();
    };
    serde_json::from_str::<serde_json::Value>(&text)
        .ok()
        .and_then(|v| v.get("status")?.as_str().map(String::from))
        .unwrap_or_else(|| "unreadable summary.json".into())
}

/// Check that every run of the plan in `dir` is complete, then write what `trackdyn
/// study` writes for the same study: table5.csv/md, the insertion loss, the plots and
/// study.json.
pub fn collect(dir: &Path, plots: bool) -> Result<StudyResult, CollectError> {
    let t0 = Instant::now();
    let dir = absolute(dir)?;
    let m = read_plan(&dir)?;
    let jobs = jobs_of(&m, &dir)?;
    let task_of: Vec<usize> = {
        let mut v = vec![0; m.runs.len()];
        for (t, runs) in m.tasks.iter().enumerate() {
            for &i in runs {
                v[i] = t;
            }
        }
        v
    };
    let mut outcomes = Vec::with_capacity(jobs.len());
    let mut missing = Vec::new();
    for (i, j) in jobs.iter().enumerate() {
        match reuse(&j.dir) {
            Some((maxima, wall)) => outcomes.push((
                i,
                Outcome::Done {
                    maxima,
                    wall_time_s: wall,
                    reused: false,
                },
            )),
            None => missing.push(Missing {
                run: i,
                task: task_of[i],
                case: m.runs[i].case.clone(),
                dir: m.runs[i].dir.clone(),
                status: status_of(&j.dir),
            }),
        }
    }
    if !missing.is_empty() {
        let tasks: Vec<usize> = missing.iter().map(|x| x.task).collect();
        let throttle = m
            .resources
            .throttle
            .map(|p| format!("%{p}"))
            .unwrap_or_default();
        let rerun = format!(
            "sbatch --array={}{throttle} {}",
            array_list(&tasks),
            dir.join(SCRIPT_FILE).display()
        );
        return Err(CollectError::Missing { missing, rerun });
    }
    let threads = m.resources.cpus_per_task;
    Ok(finish(
        m.study, &jobs, outcomes, &dir, plots, m.seeds, threads, t0,
    )?)
}

/// Whether `sbatch` (or `$SBATCH`) can be started; an error naming it if not.
pub fn sbatch_available() -> Result<(), StudyError> {
    let sbatch = std::env::var_os("SBATCH").unwrap_or_else(|| "sbatch".into());
    std::process::Command::new(&sbatch)
        .arg("--version")
        .output()
        .map_err(|e| {
            StudyError::Io(format!(
                "error: cannot start {}: {e}; is Slurm installed and on PATH? (nothing was written)",
                sbatch.to_string_lossy()
            ))
        })
        .and_then(|o| {
            if o.status.success() {
                Ok(())
            } else {
                Err(StudyError::Io(format!(
                    "error: {} --version failed ({}); nothing was written",
                    sbatch.to_string_lossy(),
                    o.status
                )))
            }
        })
}

/// Remove what `write_plan` wrote in `dir` (after a failed submission), so that no
/// plan remains that looks submitted.
pub fn remove_plan(dir: &Path) {
    let _ = std::fs::remove_file(dir.join(PLAN_FILE));
    let _ = std::fs::remove_file(dir.join(SCRIPT_FILE));
    let _ = std::fs::remove_dir(dir.join("slurm"));
    let _ = std::fs::remove_dir(dir);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_lists_join_runs_of_tasks() {
        assert_eq!(array_list(&[5, 0, 1, 2, 7, 8, 5]), "0-2,5,7-8");
        assert_eq!(array_list(&[3]), "3");
        assert_eq!(slurm_time(3 * 3600 + 5 * 60 + 7), "3:05:07");
        assert_eq!(memory_mb(7_696), 256);
        assert_eq!(memory_mb(100_000), 896);
    }
}
