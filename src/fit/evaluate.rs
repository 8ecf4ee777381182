//! Evaluations: every case and seed run at one set of parameter values, kept on disk.
//!
//! An evaluation is a study of the fit's cases with the parameter values as overrides
//! (`key=value`, the value written so that it reads back to the same bits), planned and
//! run by the study's own machinery into `evaluations/<label>/runs/<case>/seed-<s>`.
//! Each run writes its summary atomically; an evaluation's values are read back from
//! those files, whether the runs were made now or found complete, so a resumed search
//! sees bit for bit the numbers an uninterrupted one saw. `evaluation.json` beside the
//! runs records the values; a directory that holds another evaluation is refused.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use crate::output;
use crate::run;
use crate::scenario::diagnostic::{nearest, value_at};
use crate::scenario::validate::V;
use crate::study::{self, insertion::RunLevels, CaseSpec, Job, Outcome, StudySpec};

use super::FitError;

/// Where a parameter's value goes: a dotted key, in some of the cases.
#[derive(Clone, Debug)]
pub struct Setting {
    pub key: String,
    /// Whether it applies to each case.
    pub cases: Vec<bool>,
}

/// What one evaluation produced.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// Its directory under `evaluations/`.
    pub label: String,
    pub values: Vec<f64>,
    pub time_step_s: Option<f64>,
    /// Per case, per seed: the maxima of summary.json.
    pub maxima: Vec<Vec<BTreeMap<String, f64>>>,
    /// Per case, per seed: the band levels (None: the case needs none).
    pub levels: Vec<Vec<Option<RunLevels>>>,
    /// The runs' time loops, s (their `solver.wall_time_s`).
    pub run_time_s: f64,
    /// Runs made now, and runs found complete on disk.
    pub runs_made: usize,
    pub runs_reused: usize,
}

/// Runs evaluations of a set of cases.
pub struct Evaluator<'a> {
    pub cases: Vec<CaseSpec>,
    pub case_dir: PathBuf,
    pub settings: Vec<Setting>,
    pub seeds: usize,
    /// `evaluations/` of the output directory.
    pub dir: PathBuf,
    /// Which cases need their band levels read.
    pub needs_levels: Vec<bool>,
    pool: rayon::ThreadPool,
    per_job: run::Threads,
    stop: &'a AtomicBool,
}

/// `value` as a TOML number that reads back to the same bits.
pub fn toml_number(value: f64) -> String {
    // `{:?}` is the shortest representation that round-trips; TOML reads it (3.15e-7,
    // 35000.0).
    format!("{value:?}")
}

impl<'a> Evaluator<'a> {
    /// `jobs` runs side by side (None: all cores).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        cases: Vec<CaseSpec>,
        case_dir: PathBuf,
        settings: Vec<Setting>,
        seeds: usize,
        dir: PathBuf,
        needs_levels: Vec<bool>,
        jobs: Option<usize>,
        stop: &'a AtomicBool,
    ) -> Result<Self, FitError> {
        let threads = match jobs {
            Some(j) if j == 0 || j > study::MAX_JOBS => {
                return Err(FitError::Invalid(format!(
                    "error: --jobs = {j}: must be 1 to {}",
                    study::MAX_JOBS
                )))
            }
            Some(j) => j,
            None => std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1),
        };
        let (pool, per_job) = study::job_pool(threads).map_err(|e| FitError::Io(e.to_string()))?;
        Ok(Evaluator {
            cases,
            case_dir,
            settings,
            seeds,
            dir,
            needs_levels,
            pool,
            per_job,
            stop,
        })
    }

    /// The overrides of each case at `values` (and time step).
    pub fn sets(&self, values: &[f64], time_step_s: Option<f64>) -> Vec<Vec<String>> {
        (0..self.cases.len())
            .map(|c| {
                let mut s = self.cases[c].set.clone();
                for (p, st) in self.settings.iter().enumerate() {
                    if st.cases[c] {
                        s.push(format!("{}={}", st.key, toml_number(values[p])));
                    }
                }
                if let Some(dt) = time_step_s {
                    s.push(format!("run.time_step_s={}", toml_number(dt)));
                }
                s
            })
            .collect()
    }

    /// The jobs of one evaluation in `dir` (every scenario checked).
    pub fn plan(
        &self,
        values: &[f64],
        time_step_s: Option<f64>,
        dir: &Path,
    ) -> Result<Vec<Job>, FitError> {
        let sets = self.sets(values, time_step_s);
        let spec = StudySpec {
            name: "evaluation".into(),
            description: String::new(),
            reference: self.cases[0].name.clone(),
            seeds: self.seeds,
            design_rule: None,
            cases: self
                .cases
                .iter()
                .zip(sets)
                .map(|(c, mut set)| {
                    // Only the summaries are read back; no run needs its time series.
                    set.push("output.timeseries=false".into());
                    set.push("output.envelopes=false".into());
                    CaseSpec {
                        name: c.name.clone(),
                        scenario: c.scenario.clone(),
                        set,
                    }
                })
                .collect(),
        };
        study::plan(&spec, &self.case_dir, self.seeds, dir)
            .map_err(|e| FitError::Invalid(e.to_string()))
    }

    /// Check that every setting is a real-valued key of every case it applies to,
    /// reading each case's scenario as it is given.
    pub fn check_keys(&self, what: &dyn Fn(usize) -> String) -> Result<(), FitError> {
        let mut v = V { out: Vec::new() };
        for (c, case) in self.cases.iter().enumerate() {
            let (sc, _) = study::case_scenario(&self.case_dir, case, &[])
                .map_err(|e| FitError::Invalid(e.to_string()))?;
            let doc = serde_json::to_value(&sc).unwrap_or_default();
            for (p, st) in self.settings.iter().enumerate() {
                if !st.cases[c] {
                    continue;
                }
                let key = what(p);
                let value = format!("{:?}", st.key);
                match value_at(&doc, &st.key) {
                    Some(serde_json::Value::Number(n)) if n.is_f64() => {}
                    Some(serde_json::Value::Number(n)) => v.err(&key, value, format!(
                        "{} is a whole number ({n}) in case {}; only real-valued keys can be searched",
                        st.key, case.name
                    )),
                    Some(x) => v.err(&key, value, format!(
                        "not a number in case {} (it is {}); only real-valued keys can be searched",
                        case.name, kind_of(x)
                    )),
                    None => {
                        let real = real_keys(&doc);
                        let hint = nearest(&st.key, &real.iter().map(|s| s.as_str()).collect::<Vec<_>>())
                            .map(|n| format!("; did you mean `{n}`?"))
                            .unwrap_or_default();
                        v.err(&key, value, format!(
                            "no such key in case {} (scenario {}); keys are dotted, with indices into arrays of tables: `irregularity.spectra[1].a`, `track.mat.zones[0].stiffness_n_per_mm3`{hint}",
                            case.name, case.scenario
                        ))
                    }
                }
            }
        }
        super::findings(v.out)
    }

    /// Run the evaluations `batch` (label, values, time step) together: their runs share
    /// the cores, longest first.
    pub fn evaluate(
        &self,
        batch: &[(String, Vec<f64>, Option<f64>)],
    ) -> Result<Vec<Evaluation>, FitError> {
        let mut jobs: Vec<Job> = Vec::new();
        let mut owner: Vec<usize> = Vec::new();
        for (b, (label, values, dt)) in batch.iter().enumerate() {
            let dir = self.dir.join(label);
            self.claim(&dir, values, *dt)?;
            let js = self.plan(values, *dt, &dir)?;
            owner.extend(std::iter::repeat_n(b, js.len()));
            jobs.extend(js);
        }
        let mut order: Vec<usize> = (0..jobs.len()).collect();
        order.sort_by(|&a, &b| jobs[b].cost.total_cmp(&jobs[a].cost).then(a.cmp(&b)));
        let names: Vec<String> = self.cases.iter().map(|c| c.name.clone()).collect();
        let outcomes = study::run_jobs(
            &names,
            &jobs,
            &order,
            &self.pool,
            self.per_job,
            true,
            self.stop,
            &|_| {},
        );
        self.read_back(batch, &jobs, &owner, &outcomes)
    }

    /// The evaluations of a batch from its runs' outcomes and, for their numbers, the
    /// files the runs wrote.
    fn read_back(
        &self,
        batch: &[(String, Vec<f64>, Option<f64>)],
        jobs: &[Job],
        owner: &[usize],
        outcomes: &[(usize, Outcome)],
    ) -> Result<Vec<Evaluation>, FitError> {
        let names: Vec<&str> = self.cases.iter().map(|c| c.name.as_str()).collect();
        let mut out: Vec<Evaluation> = batch
            .iter()
            .map(|(label, values, dt)| Evaluation {
                label: label.clone(),
                values: values.clone(),
                time_step_s: *dt,
                maxima: vec![Vec::new(); self.cases.len()],
                levels: vec![Vec::new(); self.cases.len()],
                run_time_s: 0.0,
                runs_made: 0,
                runs_reused: 0,
            })
            .collect();
        for (i, o) in outcomes {
            let j = &jobs[*i];
            let e = &mut out[owner[*i]];
            match o {
                Outcome::Done { reused, .. } => {
                    if *reused {
                        e.runs_reused += 1;
                    } else {
                        e.runs_made += 1;
                    }
                }
                Outcome::Interrupted(_) => {
                    return Err(FitError::Interrupted(format!(
                        "interrupted in evaluation {}",
                        e.label
                    )))
                }
                Outcome::Failed(m) => {
                    return Err(FitError::Failed(format!(
                        "error: evaluation {} (values {}): case {} seed {}: {m}",
                        e.label,
                        e.values
                            .iter()
                            .map(|v| toml_number(*v))
                            .collect::<Vec<_>>()
                            .join(", "),
                        names[j.case],
                        j.seed.map(|s| s.to_string()).unwrap_or("-".into())
                    )))
                }
            }
            // Always the numbers on disk, for runs made now and runs reused alike.
            let (maxima, wall) = study::reuse(&j.dir).ok_or_else(|| {
                FitError::Io(format!(
                    "error: {}: no complete summary.json after its run",
                    j.dir.display()
                ))
            })?;
            e.run_time_s += wall;
            // Jobs come in case order, seeds in order within a case.
            e.maxima[j.case].push(maxima);
            let levels = if self.needs_levels[j.case] {
                let l =
                    study::insertion::read_run(&j.dir).map_err(|e| FitError::Io(e.to_string()))?;
                if l.is_none() {
                    return Err(FitError::Invalid(format!(
                        "error: case {}: a band target needs the band assessment, and its runs made none (set assessment.bands = true)",
                        names[j.case]
                    )));
                }
                l
            } else {
                None
            };
            e.levels[j.case].push(levels);
        }
        Ok(out)
    }

    /// Make `dir` the evaluation of `values`: write evaluation.json there, or find it
    /// there with the same values; another evaluation's directory is an error.
    fn claim(&self, dir: &Path, values: &[f64], dt: Option<f64>) -> Result<(), FitError> {
        let record = serde_json::json!({
            "values": values,
            "time_step_s": dt,
            "sets": self
                .cases
                .iter()
                .zip(self.sets(values, dt))
                .map(|(c, s)| (c.name.clone(), s))
                .collect::<BTreeMap<_, _>>(),
        });
        let path = dir.join("evaluation.json");
        if let Ok(text) = std::fs::read_to_string(&path) {
            let old: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
            if old == record {
                return Ok(());
            }
            return Err(FitError::Invalid(format!(
                "error: {} holds another evaluation than this fit asks for (was the file changed?); pass --force to start again",
                dir.display()
            )));
        }
        std::fs::create_dir_all(dir)
            .map_err(|e| FitError::Io(format!("error: cannot create {}: {e}", dir.display())))?;
        output::write_atomic(
            dir,
            "evaluation.json",
            serde_json::to_string_pretty(&record)
                .expect("json")
                .as_bytes(),
        )
        .map_err(|e| FitError::Io(format!("error: {e}")))
    }
}

fn kind_of(v: &serde_json::Value) -> &'static str {
    match v {
        serde_json::Value::Null => "empty",
        serde_json::Value::Bool(_) => "true or false",
        serde_json::Value::String(_) => "a string",
        serde_json::Value::Array(_) => "an array",
        serde_json::Value::Object(_) => "a table",
        serde_json::Value::Number(_) => "a number",
    }
}

/// The mean over the seeds of one maximum of one case.
pub fn seed_mean(e: &Evaluation, case: usize, key: &str) -> f64 {
    let v: Vec<f64> = e.maxima[case]
        .iter()
        .map(|m| m.get(key).copied().unwrap_or(f64::NAN))
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// The real-valued keys of a scenario document, dotted with indices into arrays
/// (`track.mat.zones[0].stiffness_n_per_mm3`): what a parameter may name.
fn real_keys(doc: &serde_json::Value) -> Vec<String> {
    fn walk(v: &serde_json::Value, at: &str, out: &mut Vec<String>) {
        match v {
            serde_json::Value::Object(m) => {
                for (k, x) in m {
                    let key = if at.is_empty() {
                        k.clone()
                    } else {
                        format!("{at}.{k}")
                    };
                    walk(x, &key, out);
                }
            }
            serde_json::Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    walk(x, &format!("{at}[{i}]"), out);
                }
            }
            serde_json::Value::Number(n) if n.is_f64() => out.push(at.to_string()),
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(doc, "", &mut out);
    out
}
