//! Studies: a list of cases (scenarios with overrides) run side by side, each random
//! case over several irregularity seeds, condensed into the paper's Table 5, the
//! vibration-suppression effect against a reference case and the design rule of the
//! paper's conclusion 3. `trackdyn study` is the command; `studies/paper.toml` the
//! paper's study.
//!
//! Layers: `spec` reads the study file, this module plans and runs the jobs (rayon, one
//! scenario run per job, each single-threaded and deterministic, so the numbers do not
//! depend on the number of threads), `table` condenses and formats, `plots` draws from
//! the written files.

pub mod cluster;
pub mod insertion;
pub mod plots;
pub mod table;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use serde::Serialize;

use crate::analysis::AnalysisError;
use crate::output;
use crate::run::{self, RunError};
pub use crate::scenario::study::{CaseSpec, DesignRuleSpec, StudySpec, PAPER};
use crate::scenario::{self, IrregularitySection, Scenario};
pub use table::{CaseStats, DesignRule, Stats, QUANTITIES};

/// Options of one study run.
#[derive(Clone, Debug)]
pub struct Options {
    pub out: PathBuf,
    /// Seeds per random case (None: the study file's `seeds`, default 1).
    pub seeds: Option<usize>,
    /// Worker threads (None: all cores).
    pub jobs: Option<usize>,
    pub resume: bool,
    pub force: bool,
    /// Draw the plots.
    pub plots: bool,
}

#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// Bad study file or options (exit code 2).
    #[error("{0}")]
    Invalid(String),
    /// I/O (exit code 1).
    #[error("{0}")]
    Io(String),
}

/// One scenario run of a study.
#[derive(Clone, Debug)]
pub struct Job {
    pub case: usize,
    /// Index of the seed within the case (0 for a deterministic case).
    pub sample: usize,
    pub seed: Option<u64>,
    pub scenario: Scenario,
    pub base: PathBuf,
    pub dir: PathBuf,
    /// Estimated cost (DOF x steps), to start the longest jobs first.
    pub cost: f64,
}

/// What a job produced.
#[derive(Clone, Debug)]
pub enum Outcome {
    Done {
        maxima: BTreeMap<String, f64>,
        wall_time_s: f64,
        reused: bool,
    },
    Interrupted(String),
    Failed(String),
}

#[derive(Debug, Serialize)]
pub struct RunRecord {
    pub case: String,
    pub seed: Option<u64>,
    pub dir: String,
    pub status: String,
    pub wall_time_s: Option<f64>,
    pub reused: bool,
    pub message: Option<String>,
}

#[derive(Debug)]
pub struct StudyResult {
    pub spec: StudySpec,
    pub cases: Vec<CaseStats>,
    pub design_rule: Option<DesignRule>,
    pub runs: Vec<RunRecord>,
    pub status: String,
    pub wall_time_s: f64,
    pub files: Vec<PathBuf>,
    pub jobs: usize,
    pub seeds: usize,
    /// Insertion loss of every case against the reference (None: no assessment).
    pub insertion_loss: Option<Vec<insertion::CaseLoss>>,
}

/// The scenario of a case with its overrides, and the directory it resolves files in.
pub fn case_scenario(
    study_dir: &Path,
    c: &CaseSpec,
    extra: &[String],
) -> Result<(Scenario, PathBuf), StudyError> {
    let local = study_dir.join(&c.scenario);
    let spec = if local.is_file() {
        local.display().to_string()
    } else {
        c.scenario.clone()
    };
    let mut sets = c.set.clone();
    sets.extend_from_slice(extra);
    scenario::load(Some(&spec), &sets).map_err(|e| {
        // The case named once, then its scenario's diagnostics as they are (an override
        // there is one of the case's `set` entries).
        StudyError::Invalid(format!(
            "error: case {}: its scenario {spec} cannot be read\n{e}",
            c.name
        ))
    })
}

pub fn is_random(sc: &Scenario) -> bool {
    matches!(sc.irregularity, IrregularitySection::Random { .. })
}

fn scenario_seed(sc: &Scenario) -> Option<u64> {
    match &sc.irregularity {
        IrregularitySection::Random { seed, .. } => Some(*seed),
        _ => None,
    }
}

/// Plan the jobs: every case, and every seed of a random case. The first seed of a
/// case keeps the scenario's own outputs (time series, envelopes); further seeds write
/// only their summary. Every scenario is validated before any run starts.
pub fn plan(
    spec: &StudySpec,
    study_dir: &Path,
    seeds: usize,
    out: &Path,
) -> Result<Vec<Job>, StudyError> {
    let mut jobs = Vec::new();
    let mut errors = Vec::new();
    for (ci, c) in spec.cases.iter().enumerate() {
        let (sc0, _) = match case_scenario(study_dir, c, &[]) {
            Ok(x) => x,
            Err(e) => {
                errors.push(e.to_string());
                continue;
            }
        };
        let n = if is_random(&sc0) { seeds } else { 1 };
        let seed0 = scenario_seed(&sc0);
        for k in 0..n {
            let seed = seed0.map(|s| s + k as u64);
            let (mut sc, base) = match case_scenario(study_dir, c, &[]) {
                Ok(x) => x,
                Err(e) => {
                    errors.push(e.to_string());
                    break;
                }
            };
            if let (IrregularitySection::Random { seed: s, .. }, Some(v)) =
                (&mut sc.irregularity, seed)
            {
                *s = v;
            }
            if k > 0 {
                sc.output.timeseries = false;
                sc.output.envelopes = false;
            }
            if let Err(e) = run::check_inputs(&sc, Some(&base)) {
                errors.push(
                    e.to_string()
                        .lines()
                        .map(|l| format!("case {}: {l}", c.name))
                        .collect::<Vec<_>>()
                        .join("\n"),
                );
                break;
            }
            let dir = match seed {
                Some(s) => out.join("runs").join(&c.name).join(format!("seed-{s}")),
                None => out.join("runs").join(&c.name),
            };
            let dof = (sc.track.length_m / sc.track.element_size_m + 1.0) * 6.0;
            let cost = dof * sc.steps() as f64;
            jobs.push(Job {
                case: ci,
                sample: k,
                seed,
                scenario: sc,
                base,
                dir,
                cost,
            });
        }
    }
    if !errors.is_empty() {
        return Err(StudyError::Invalid(errors.join("\n")));
    }
    Ok(jobs)
}

/// A complete earlier result of a job, if its summary says so.
pub(crate) fn reuse(dir: &Path) -> Option<(BTreeMap<String, f64>, f64)> {
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    if v.get("status")?.as_str()? != "complete" {
        return None;
    }
    let m = v.get("maxima")?.as_object()?;
    let maxima = m
        .iter()
        .filter_map(|(k, x)| Some((k.clone(), x.as_f64()?)))
        .collect();
    let wall = v
        .get("solver")
        .and_then(|s| s.get("wall_time_s"))
        .and_then(|x| x.as_f64())
        .unwrap_or(0.0);
    Some((maxima, wall))
}

/// Run one job; `threads` for its time loop.
pub(crate) fn run_job(
    job: &Job,
    resume: bool,
    stop: &AtomicBool,
    threads: run::Threads,
) -> Outcome {
    if resume {
        if let Some((maxima, wall)) = reuse(&job.dir) {
            return Outcome::Done {
                maxima,
                wall_time_s: wall,
                reused: true,
            };
        }
    }
    if stop.load(Ordering::Relaxed) {
        return Outcome::Interrupted("interrupted before it started".into());
    }
    let sc = &job.scenario;
    if let Err(e) = output::prepare_dir(&job.dir, true) {
        return Outcome::Failed(e.to_string());
    }
    if let Err(e) = output::write_status(&job.dir, sc, "incomplete", "running", Some(0.0)) {
        return Outcome::Failed(e.to_string());
    }
    match run::execute_threads(sc, &job.base, stop, &mut |_, _| {}, threads) {
        Ok(r) => {
            if let Err(e) = output::write_results(&job.dir, sc, &r) {
                let _ = output::write_status(&job.dir, sc, "failed", &e.to_string(), None);
                return Outcome::Failed(e.to_string());
            }
            let maxima = match serde_json::to_value(&r.maxima) {
                Ok(serde_json::Value::Object(m)) => m
                    .into_iter()
                    .filter_map(|(k, x)| Some((k, x.as_f64()?)))
                    .collect(),
                _ => BTreeMap::new(),
            };
            Outcome::Done {
                maxima,
                wall_time_s: r.solver.wall_time_s,
                reused: false,
            }
        }
        Err(e) => {
            let msg = e.to_string();
            match &e {
                RunError::Analysis(AnalysisError::Interrupted { time_s, .. }) => {
                    let _ = output::write_status(&job.dir, sc, "incomplete", &msg, Some(*time_s));
                    Outcome::Interrupted(msg)
                }
                _ => {
                    let _ = output::write_status(&job.dir, sc, "failed", &msg, None);
                    Outcome::Failed(msg)
                }
            }
        }
    }
}

/// Read a study: a file, or the name `paper` for the embedded paper study, with the
/// overrides `sets`; its problems point at their values in the file.
pub fn load(spec: Option<&str>, sets: &[String]) -> Result<(StudySpec, PathBuf), StudyError> {
    use crate::scenario::diagnostic::{locate_findings, read_document, render_all};
    let (text, origin, dir) = match spec {
        None | Some("paper") => (PAPER.to_string(), "paper".to_string(), PathBuf::from(".")),
        Some(p) => {
            let path = Path::new(p);
            let text = std::fs::read_to_string(path).map_err(|e| {
                StudyError::Invalid(format!("error: study {p:?}: cannot read: {e}"))
            })?;
            let dir = path.parent().map(|d| d.to_path_buf()).unwrap_or_default();
            (text, p.to_string(), dir)
        }
    };
    let s: StudySpec =
        read_document(&text, &origin, sets).map_err(|d| StudyError::Invalid(render_all(&d)))?;
    let bad = s.validate();
    if !bad.is_empty() {
        return Err(StudyError::Invalid(render_all(&locate_findings(
            &bad, &text, &origin, sets,
        ))));
    }
    Ok((s, dir))
}

/// A study's own problems (`StudySpec::validate`), one a line.
pub(crate) fn check(spec: &StudySpec) -> Result<(), StudyError> {
    let bad = spec.validate();
    if bad.is_empty() {
        Ok(())
    } else {
        Err(StudyError::Invalid(
            bad.iter()
                .map(|f| f.to_string())
                .collect::<Vec<_>>()
                .join("\n"),
        ))
    }
}

/// Run a study. `progress` receives one line per finished job.
pub fn execute(
    spec: StudySpec,
    study_dir: &Path,
    opts: &Options,
    stop: &AtomicBool,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<StudyResult, StudyError> {
    let t0 = Instant::now();
    check(&spec)?;
    let seeds = opts.seeds.unwrap_or(spec.seeds);
    if seeds == 0 || seeds > 1000 {
        return Err(StudyError::Invalid(format!(
            "error: --seeds = {seeds}: must be 1 to 1000"
        )));
    }
    let threads = match opts.jobs {
        Some(j) if j == 0 || j > MAX_JOBS => {
            return Err(StudyError::Invalid(format!(
                "error: --jobs = {j}: must be 1 to {MAX_JOBS}"
            )))
        }
        Some(j) => j,
        None => std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
    };
    progress(&format!("study {}: {} cases", spec.name, spec.cases.len()));
    let study_json = opts.out.join("study.json");
    if study_json.exists() && !opts.force && !opts.resume {
        return Err(StudyError::Invalid(format!(
            "error: {} holds a study already; pass --resume to finish it or --force to run it again",
            opts.out.display()
        )));
    }
    let jobs = plan(&spec, study_dir, seeds, &opts.out)?;
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| StudyError::Io(format!("error: cannot create {}: {e}", opts.out.display())))?;
    write_study_status(&opts.out, &spec, "incomplete", "running")?;
    prepare_receivers(&jobs, progress)?;
    // Longest first, so the pool does not end on one long job.
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by(|&a, &b| jobs[b].cost.total_cmp(&jobs[a].cost).then(a.cmp(&b)));
    // No more threads than runs.
    let (pool, per_job) = job_pool(threads.min(jobs.len().max(1)))?;
    let outcomes = run_jobs(
        &result_names(&spec),
        &jobs,
        &order,
        &pool,
        per_job,
        opts.resume,
        stop,
        progress,
    );
    finish(
        spec, &jobs, outcomes, &opts.out, opts.plots, seeds, threads, t0,
    )
}

/// The tunnels' foundations from the ground model and the receivers' transfer
/// functions of every job, made ready before the jobs run (a study computes each once;
/// the runs then read them from the cache).
pub(crate) fn prepare_receivers(
    jobs: &[Job],
    progress: &(dyn Fn(&str) + Sync),
) -> Result<(), StudyError> {
    use crate::propagation::{foundation, predict, GroundRunError};
    let ground = |e: GroundRunError| match e {
        GroundRunError::Invalid(s) => StudyError::Invalid(s),
        GroundRunError::Io(s) => StudyError::Io(s),
    };
    // the tunnels' foundations from the ground model, each solved once
    let mut fitted = std::collections::BTreeSet::new();
    for j in jobs {
        let mut sc = j.scenario.clone();
        if let Some(f) = foundation::resolve(&mut sc, &j.base, false).map_err(ground)? {
            if fitted.insert(f.cache_file.clone()) {
                progress(&format!(
                    "tunnel foundation from the ground model ({}): {} in {:.1} s",
                    f.ground_config,
                    if f.from_cache {
                        "from the cache"
                    } else {
                        "solved"
                    },
                    f.wall_s
                ));
            }
        }
    }
    let mut done = std::collections::BTreeSet::new();
    for j in jobs {
        let setup =
            predict::setup(&j.scenario, &j.base).map_err(|e| StudyError::Invalid(e.join("\n")))?;
        let Some(g) = setup else { continue };
        let (along, _) =
            predict::window_nodes(&j.scenario).map_err(|e| StudyError::Invalid(e.to_string()))?;
        let key = crate::propagation::transfer::cache_file(
            &g.model,
            &g.distances(&j.scenario, &along),
            &g.cache_dir,
        )
        .0;
        if !done.insert(key) {
            continue;
        }
        let r = predict::ensure(&j.scenario, &g, false).map_err(ground)?;
        progress(&format!(
            "receivers' transfer functions ({}): {} in {:.1} s",
            g.config,
            if r.from_cache {
                "from the cache"
            } else {
                "solved"
            },
            r.wall_s
        ));
    }
    Ok(())
}

/// The most runs a study or a task runs at once (`--jobs`).
pub const MAX_JOBS: usize = 1024;

/// The pool that runs a study's jobs on `threads` cores, and the threads of each job:
/// one job at a time may use a second core for its track solve (the numbers do not
/// depend on it); several at once use one core each.
pub(crate) fn job_pool(threads: usize) -> Result<(rayon::ThreadPool, run::Threads), StudyError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| StudyError::Io(format!("error: thread pool: {e}")))?;
    let per_job = if threads == 1 {
        run::Threads::Auto
    } else {
        run::Threads::One
    };
    Ok((pool, per_job))
}

/// The case names, for the progress lines.
fn result_names(spec: &StudySpec) -> Vec<String> {
    spec.cases.iter().map(|c| c.name.clone()).collect()
}

/// Run the jobs `order` lists on `pool`, each with `per_job` threads; one progress line
/// a finished job. The outcomes in job order.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_jobs(
    names: &[String],
    jobs: &[Job],
    order: &[usize],
    pool: &rayon::ThreadPool,
    per_job: run::Threads,
    resume: bool,
    stop: &AtomicBool,
    progress: &(dyn Fn(&str) + Sync),
) -> Vec<(usize, Outcome)> {
    let done = AtomicUsize::new(0);
    let next = AtomicUsize::new(0);
    let total = order.len();
    // Each thread takes the next job of `order` when it is free, so that the runs start
    // exactly in that order (longest first) and no thread is left with a long run
    // at the end while the others idle.
    let run_one = |i: usize| {
        let j = &jobs[i];
        let o = run_job(j, resume, stop, per_job);
        let k = done.fetch_add(1, Ordering::SeqCst) + 1;
        let name = &names[j.case];
        let seed = j.seed.map(|s| format!(" seed {s}")).unwrap_or_default();
        let line = match &o {
            Outcome::Done {
                wall_time_s,
                reused: false,
                ..
            } => {
                format!("[{k}/{total}] {name}{seed}: {wall_time_s:.1} s")
            }
            Outcome::Done { reused: true, .. } => {
                format!("[{k}/{total}] {name}{seed}: complete earlier, reused")
            }
            Outcome::Interrupted(_) => format!("[{k}/{total}] {name}{seed}: interrupted"),
            Outcome::Failed(m) => format!("[{k}/{total}] {name}{seed}: failed: {m}"),
        };
        progress(&line);
        (i, o)
    };
    let mut outcomes: Vec<(usize, Outcome)> = pool
        .broadcast(|_| {
            let mut mine = Vec::new();
            loop {
                let k = next.fetch_add(1, Ordering::SeqCst);
                if k >= total {
                    break mine;
                }
                mine.push(run_one(order[k]));
            }
        })
        .into_iter()
        .flatten()
        .collect();
    outcomes.sort_by_key(|(i, _)| *i);
    outcomes
}

/// Condense the outcomes of every job of a study into its tables, insertion loss, plots
/// and study.json in `out`: what `trackdyn study` and `trackdyn study collect` write.
#[allow(clippy::too_many_arguments)]
pub(crate) fn finish(
    spec: StudySpec,
    jobs: &[Job],
    outcomes: Vec<(usize, Outcome)>,
    out: &Path,
    plots: bool,
    seeds: usize,
    threads: usize,
    t0: Instant,
) -> Result<StudyResult, StudyError> {
    let mut runs = Vec::new();
    let mut per_case: Vec<Vec<(usize, BTreeMap<String, f64>)>> = vec![Vec::new(); spec.cases.len()];
    let (mut interrupted, mut failed) = (0, 0);
    for (i, o) in &outcomes {
        let j = &jobs[*i];
        let (status, wall, reused, msg) = match o {
            Outcome::Done {
                maxima,
                wall_time_s,
                reused,
            } => {
                per_case[j.case].push((j.sample, maxima.clone()));
                ("complete", Some(*wall_time_s), *reused, None)
            }
            Outcome::Interrupted(m) => {
                interrupted += 1;
                ("incomplete", None, false, Some(m.clone()))
            }
            Outcome::Failed(m) => {
                failed += 1;
                ("failed", None, false, Some(m.clone()))
            }
        };
        runs.push(RunRecord {
            case: spec.cases[j.case].name.clone(),
            seed: j.seed,
            dir: j
                .dir
                .strip_prefix(out)
                .unwrap_or(&j.dir)
                .display()
                .to_string(),
            status: status.into(),
            wall_time_s: wall,
            reused,
            message: msg,
        });
    }
    let status = if interrupted > 0 {
        "incomplete"
    } else if failed > 0 {
        "failed"
    } else {
        "complete"
    };
    let mut result = StudyResult {
        cases: Vec::new(),
        design_rule: None,
        runs,
        status: status.into(),
        wall_time_s: 0.0,
        files: Vec::new(),
        jobs: threads,
        seeds,
        spec,
        insertion_loss: None,
    };
    if status != "complete" {
        result.wall_time_s = t0.elapsed().as_secs_f64();
        let reason = format!("{interrupted} runs interrupted, {failed} failed; `trackdyn study --resume` re-runs only those");
        write_study_json(out, &result, &reason)?;
        return Ok(result);
    }
    // Condense.
    let jobs_by_case: Vec<Vec<&Job>> = (0..result.spec.cases.len())
        .map(|c| jobs.iter().filter(|j| j.case == c).collect())
        .collect();
    result.cases = table::case_stats(&result.spec, &per_case, &jobs_by_case);
    result.design_rule = table::design_rule(&result.spec, &result.cases)?;
    let mut files = Vec::new();
    let io = |e: crate::output::OutputError| StudyError::Io(format!("error: {e}"));
    let csv = table::table5_csv(&result.cases);
    output::write_atomic(out, "table5.csv", csv.as_bytes()).map_err(io)?;
    files.push(out.join("table5.csv"));
    let md = table::table5_markdown(&result);
    output::write_atomic(out, "table5.md", md.as_bytes()).map_err(io)?;
    files.push(out.join("table5.md"));
    result.insertion_loss = insertion::insertion_losses(&result, jobs)?;
    if let Some(l) = &result.insertion_loss {
        output::write_atomic(out, "insertion_loss.csv", insertion::csv(l).as_bytes())
            .map_err(io)?;
        files.push(out.join("insertion_loss.csv"));
        let md = insertion::markdown(&result, l);
        output::write_atomic(out, "insertion_loss.md", md.as_bytes()).map_err(io)?;
        files.push(out.join("insertion_loss.md"));
    }
    if plots {
        files.extend(plots::draw_all(&result, jobs, out)?);
    }
    result.wall_time_s = t0.elapsed().as_secs_f64();
    result.files = files;
    write_study_json(out, &result, "")?;
    result.files.push(out.join("study.json"));
    Ok(result)
}

fn write_study_status(
    out: &Path,
    spec: &StudySpec,
    status: &str,
    reason: &str,
) -> Result<(), StudyError> {
    let v = serde_json::json!({
        "status": status,
        "reason": reason,
        "study": spec,
        "trackdyn_version": env!("CARGO_PKG_VERSION"),
    });
    output::write_atomic(
        out,
        "study.json",
        serde_json::to_string_pretty(&v).expect("json").as_bytes(),
    )
    .map_err(|e| StudyError::Io(format!("error: {e}")))
}

fn write_study_json(out: &Path, r: &StudyResult, reason: &str) -> Result<(), StudyError> {
    let v = serde_json::json!({
        "status": r.status,
        "reason": reason,
        "trackdyn_version": env!("CARGO_PKG_VERSION"),
        "study": r.spec,
        "seeds_per_random_case": r.seeds,
        "threads": r.jobs,
        "wall_time_s": r.wall_time_s,
        "cases": r.cases,
        "design_rule": r.design_rule,
        "insertion_loss": r.insertion_loss.as_ref().map(|l| insertion::single_numbers(l)),
        "runs": r.runs,
    });
    output::write_atomic(
        out,
        "study.json",
        serde_json::to_string_pretty(&v).expect("json").as_bytes(),
    )
    .map_err(|e| StudyError::Io(format!("error: {e}")))
}
