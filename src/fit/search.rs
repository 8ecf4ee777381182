//! `trackdyn fit`: the search for the parameter values that bring the cases to their
//! targets, the check of the optimum at each case's own time step, and the Jacobian
//! and covariance at the optimum.
//!
//! The parameters are searched in the unit cube of their bounds, each on its scale
//! (u = 0 the lower bound, u = 1 the upper, linear in the value or in its logarithm).
//! Nelder–Mead (argmin) proposes points; a point outside the cube is evaluated at the
//! nearest point inside and its cost raised by (1 + objective) · 10 · distance², so
//! the simplex comes back while a parameter may still sit at its bound. Every distinct
//! point is one evaluation (every case and seed run, see `evaluate`), numbered in the
//! order the search asks for it: the search is deterministic, so a resumed fit asks
//! for the same points in the same order and finds their runs on disk.

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use nalgebra::DMatrix;
use serde::Serialize;

use super::evaluate::{seed_mean, Evaluation, Evaluator, Setting};
use super::objective::{self, Comparison, Target, Uncertainty};
use super::FitError;
use crate::scenario::fit::{is_level, FitSpec, Scale};

pub use super::Options;

/// A fitted parameter: its bounds on its scale.
#[derive(Clone, Debug, Serialize)]
pub struct Parameter {
    pub name: String,
    pub key: String,
    pub min: f64,
    pub max: f64,
    /// Where the search starts: the value at its unit coordinate, exactly as given.
    pub start: f64,
    pub scale: Scale,
}

impl Parameter {
    fn s(&self, v: f64) -> f64 {
        match self.scale {
            Scale::Linear => v,
            Scale::Log => v.ln(),
        }
    }

    /// The length of the range on the search scale.
    pub fn span(&self) -> f64 {
        self.s(self.max) - self.s(self.min)
    }

    /// The value at unit coordinate `u` (clamped into [0, 1]; the bounds and the start
    /// exactly, not through a logarithm and back).
    pub fn value(&self, u: f64) -> f64 {
        if u <= 0.0 {
            return self.min;
        }
        if u >= 1.0 {
            return self.max;
        }
        if u.to_bits() == self.unit(self.start).to_bits() {
            return self.start;
        }
        let s = self.s(self.min) + u * self.span();
        match self.scale {
            Scale::Linear => s,
            Scale::Log => s.exp(),
        }
    }

    /// The unit coordinate of a value.
    pub fn unit(&self, v: f64) -> f64 {
        ((self.s(v) - self.s(self.min)) / self.span()).clamp(0.0, 1.0)
    }
}

/// One comparison of the objective: a target's model value and its measurement.
#[derive(Clone, Debug)]
pub enum Quantity {
    /// A maximum of summary.json, the mean over the seeds.
    Maximum { case: usize, key: String },
    /// A band level at (x, beam), the mean of the dB levels over the seeds.
    Band {
        case: usize,
        x_m: f64,
        beam: &'static str,
        centre_hz: f64,
    },
}

#[derive(Clone, Debug)]
pub struct Row {
    pub quantity: Quantity,
    pub target: Target,
    pub case_name: String,
    pub source: String,
}

/// One evaluation as the search saw it.
#[derive(Clone, Debug, Serialize)]
pub struct Step {
    pub evaluation: String,
    pub values: Vec<f64>,
    pub objective: f64,
    pub best_objective: f64,
    #[serde(skip)]
    pub model: Vec<f64>,
    #[serde(skip)]
    pub residuals: Vec<f64>,
    pub runs_made: usize,
    pub runs_reused: usize,
    pub run_time_s: f64,
}

/// What a fit found.
#[derive(Debug)]
pub struct FitResult {
    pub spec: FitSpec,
    pub parameters: Vec<Parameter>,
    pub rows: Vec<Row>,
    pub history: Vec<Step>,
    /// Index into `history` of the start and of the optimum.
    pub start: usize,
    pub optimum: usize,
    /// The optimum at each case's own time step (None: the search ran at it).
    pub own_step: Option<Step>,
    /// d residual / d (parameter on its scale), one row a target.
    pub jacobian: DMatrix<f64>,
    pub uncertainty: Uncertainty,
    /// Each parameter at a bound: "lower", "upper" or "".
    pub at_bound: Vec<&'static str>,
    /// Each parameter whose standard error on its scale exceeds its whole range: the
    /// targets do not determine it within its bounds.
    pub beyond_bounds: Vec<bool>,
    /// The Jacobian's evaluations.
    pub jacobian_steps: Vec<Step>,
    pub wall_time_s: f64,
    pub stopped_by: String,
    pub files: Vec<PathBuf>,
}

/// Directions whose JᵀJ eigenvalue is below this fraction of the largest are reported
/// as undetermined (their standard error would exceed the best-determined one's by a
/// factor 1000).
pub const UNDETERMINED_RATIO: f64 = 1e-6;

/// The targets of a fit as rows of the objective, the band files read.
pub fn rows(spec: &FitSpec, dir: &Path) -> Result<Vec<Row>, FitError> {
    let case = |n: &str| spec.cases.iter().position(|c| c.name == n).unwrap_or(0);
    let mut out = Vec::new();
    for t in &spec.targets {
        let comparison = if is_level(&t.key) {
            Comparison::Decibels {
                uncertainty_db: t.uncertainty_db.unwrap_or(1.0),
            }
        } else {
            Comparison::LogRatio {
                relative_uncertainty: t.relative_uncertainty.unwrap_or(1.0),
            }
        };
        out.push(Row {
            quantity: Quantity::Maximum {
                case: case(&t.case),
                key: t.key.clone(),
            },
            target: Target {
                name: format!("{} {}", t.case, t.key),
                measured: t.measured,
                comparison,
            },
            case_name: t.case.clone(),
            source: t.source.clone(),
        });
    }
    for (i, b) in spec.band_targets.iter().enumerate() {
        let path = dir.join(&b.file);
        for (centre, level) in read_bands(&path, &format!("band_targets[{i}].file"))? {
            out.push(Row {
                quantity: Quantity::Band {
                    case: case(&b.case),
                    x_m: b.x_m,
                    beam: b.beam.name(),
                    centre_hz: centre,
                },
                target: Target {
                    name: format!("{} {} x={} {centre} Hz", b.case, b.beam.name(), b.x_m),
                    measured: level,
                    comparison: Comparison::Decibels {
                        uncertainty_db: b.uncertainty_db,
                    },
                },
                case_name: b.case.clone(),
                source: b.file.clone(),
            });
        }
    }
    Ok(out)
}

/// A measured band file: `centre_hz,level_db`, a header line, one band a line.
pub fn read_bands(path: &Path, key: &str) -> Result<Vec<(f64, f64)>, FitError> {
    let bad = |m: String| FitError::Invalid(format!("error: {key} = {:?}: {m}", path.display()));
    let mut rd = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_path(path)
        .map_err(|e| bad(format!("cannot read: {e}")))?;
    let headers = rd
        .headers()
        .map_err(|e| bad(format!("cannot read: {e}")))?
        .clone();
    let col = |n: &str| headers.iter().position(|h| h == n);
    let (Some(ci), Some(li)) = (col("centre_hz"), col("level_db")) else {
        return Err(bad(format!(
            "the header is {:?}; it must name the columns centre_hz and level_db",
            headers.iter().collect::<Vec<_>>().join(",")
        )));
    };
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (n, rec) in rd.records().enumerate() {
        let line = n + 2;
        let rec = rec.map_err(|e| bad(format!("line {line}: {e}")))?;
        let num = |i: usize, name: &str| -> Result<f64, FitError> {
            let s = rec.get(i).unwrap_or("");
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(format!("line {line}: {name} = {s:?}: not a finite number")))
        };
        let c = num(ci, "centre_hz")?;
        let l = num(li, "level_db")?;
        if c <= 0.0 {
            return Err(bad(format!(
                "line {line}: centre_hz = {c}: must be positive"
            )));
        }
        if out.iter().any(|(d, _)| (d - c).abs() <= 1e-6 * c) {
            return Err(bad(format!("line {line}: centre_hz = {c}: given twice")));
        }
        out.push((c, l));
    }
    if out.is_empty() {
        return Err(bad("no bands".into()));
    }
    Ok(out)
}

/// The model values of every row from an evaluation.
pub fn model_values(rows: &[Row], e: &Evaluation) -> Result<Vec<f64>, FitError> {
    rows.iter()
        .map(|r| match &r.quantity {
            Quantity::Maximum { case, key } => Ok(seed_mean(e, *case, key)),
            Quantity::Band {
                case,
                x_m,
                beam,
                centre_hz,
            } => {
                let mut sum = 0.0;
                let runs = &e.levels[*case];
                for l in runs {
                    let l = l.as_ref().expect("levels read for a band target");
                    let level = l
                        .bands
                        .iter()
                        .find(|((x, b), _)| {
                            b == beam && x.parse::<f64>().is_ok_and(|x| (x - x_m).abs() < 1e-9)
                        })
                        .and_then(|(_, bands)| {
                            bands
                                .iter()
                                .find(|(c, _)| (c - centre_hz).abs() <= 1e-6 * centre_hz)
                                .map(|(_, lv)| *lv)
                        })
                        .ok_or_else(|| {
                            FitError::Invalid(format!(
                                "error: {}: the runs of case {} have no {beam} level at x = {x_m} m in the band {centre_hz} Hz (an observation point of the case and a nominal band centre within the assessment's range, spectra.csv)",
                                r.source, r.case_name
                            ))
                        })?;
                    sum += level;
                }
                Ok(sum / runs.len() as f64)
            }
        })
        .collect()
}

/// The search's state: every evaluation made, by its point.
struct Search<'a, 'b> {
    evaluator: &'a Evaluator<'b>,
    rows: &'a [Row],
    params: &'a [Parameter],
    time_step_s: Option<f64>,
    budget: usize,
    history: RefCell<Vec<Step>>,
    by_point: RefCell<HashMap<Vec<u64>, usize>>,
    error: RefCell<Option<FitError>>,
    progress: &'a (dyn Fn(&str) + Sync),
}

impl Search<'_, '_> {
    fn values(&self, u: &[f64]) -> Vec<f64> {
        self.params
            .iter()
            .zip(u)
            .map(|(p, &x)| p.value(x))
            .collect()
    }

    /// Evaluate the points not yet evaluated among `points` (unit coordinates), as one
    /// batch; the objective of each.
    fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<f64>, FitError> {
        let mut fresh: Vec<(String, Vec<f64>, Option<f64>)> = Vec::new();
        for u in points {
            let v = self.values(u);
            let key: Vec<u64> = v.iter().map(|x| x.to_bits()).collect();
            let known =
                self.by_point.borrow().contains_key(&key) || fresh.iter().any(|(_, w, _)| *w == v);
            if !known {
                let n = self.history.borrow().len() + fresh.len();
                if n >= self.budget {
                    return Err(FitError::BudgetSpent);
                }
                fresh.push((format!("{:04}", n + 1), v, self.time_step_s));
            }
        }
        if !fresh.is_empty() {
            let evals = self.evaluator.evaluate(&fresh)?;
            for e in evals {
                let mut step = step_of(self.rows, &e)?;
                if !step.objective.is_finite() {
                    // A maximum of zero under a log-ratio: the worst the simplex can see.
                    step.objective = f64::MAX;
                }
                let mut h = self.history.borrow_mut();
                step.best_objective = h
                    .last()
                    .map(|s: &Step| s.best_objective.min(step.objective))
                    .unwrap_or(step.objective);
                (self.progress)(&progress_line(&step, self.budget, self.params));
                self.by_point
                    .borrow_mut()
                    .insert(e.values.iter().map(|x| x.to_bits()).collect(), h.len());
                h.push(step);
            }
        }
        let by = self.by_point.borrow();
        let h = self.history.borrow();
        Ok(points
            .iter()
            .map(|u| {
                let key: Vec<u64> = self.values(u).iter().map(|x| x.to_bits()).collect();
                h[by[&key]].objective
            })
            .collect())
    }
}

fn progress_line(s: &Step, budget: usize, params: &[Parameter]) -> String {
    let values = params
        .iter()
        .zip(&s.values)
        .map(|(p, v)| format!("{}={}", p.name, crate::format::value(*v, 6)))
        .collect::<Vec<_>>()
        .join(", ");
    let runs = if s.runs_made == 0 {
        format!("{} runs reused", s.runs_reused)
    } else {
        format!("{} runs, {:.1} s of time loop", s.runs_made, s.run_time_s)
    };
    format!(
        "[evaluation {}/{budget}] objective {:.6} (best {:.6}): {values} ({runs})",
        s.evaluation, s.objective, s.best_objective
    )
}

/// The search as argmin's cost function.
struct Cost<'s, 'a, 'b>(&'s Search<'a, 'b>);

impl argmin::core::CostFunction for Cost<'_, '_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, u: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        let inside: Vec<f64> = u.iter().map(|x| x.clamp(0.0, 1.0)).collect();
        let d2: f64 = u.iter().zip(&inside).map(|(a, b)| (a - b) * (a - b)).sum();
        match self.0.evaluate(&[inside]) {
            Ok(f) => Ok(f[0] + (1.0 + f[0]) * 10.0 * d2),
            Err(e) => {
                let msg = e.to_string();
                *self.0.error.borrow_mut() = Some(e);
                Err(argmin::core::Error::msg(msg))
            }
        }
    }
}

/// The parameters of a fit file.
pub fn parameters(spec: &FitSpec) -> Vec<Parameter> {
    spec.parameters
        .iter()
        .zip(spec.parameter_names())
        .map(|(p, name)| Parameter {
            name,
            key: p.key.clone(),
            min: p.min,
            max: p.max,
            start: p.start,
            scale: p.scale,
        })
        .collect()
}

/// The settings of a fit's parameters: which cases each applies to.
pub fn settings(spec: &FitSpec) -> Vec<Setting> {
    spec.parameters
        .iter()
        .map(|p| Setting {
            key: p.key.clone(),
            cases: spec
                .cases
                .iter()
                .map(|c| p.cases.is_empty() || p.cases.contains(&c.name))
                .collect(),
        })
        .collect()
}

/// Check a fit before anything runs or is written: the file, the keys in every case,
/// every case's scenario at the start and at each parameter's bounds, the band files.
pub fn check(spec: &FitSpec, dir: &Path, evaluator: &Evaluator) -> Result<Vec<Row>, FitError> {
    super::findings(spec.validate(&super::maxima_keys()))?;
    evaluator.check_keys(&|p| format!("parameters[{p}].key"))?;
    let rows = rows(spec, dir)?;
    let start: Vec<f64> = spec.parameters.iter().map(|p| p.start).collect();
    let scratch = evaluator.dir.join("check");
    let dt = spec.optimiser.time_step_s;
    evaluator
        .plan(&start, dt, &scratch)
        .map_err(|e| refused("the start values (and the optimiser's time step)", e))?;
    for (i, p) in spec.parameters.iter().enumerate() {
        for (name, b) in [("min", p.min), ("max", p.max)] {
            let mut v = start.clone();
            v[i] = b;
            evaluator
                .plan(&v, dt, &scratch)
                .map_err(|e| refused(&format!("parameters[{i}].{name} = {b}"), e))?;
        }
    }
    Ok(rows)
}

/// A case refuses a searched value: say which, then the case's own messages.
pub fn refused(what: &str, e: FitError) -> FitError {
    match e {
        FitError::Invalid(m) => {
            FitError::Invalid(format!("error: {what}: a case's scenario refuses it\n{m}"))
        }
        e => e,
    }
}

/// Run a fit. `progress` receives one line per evaluation.
pub fn execute(
    spec: FitSpec,
    dir: &Path,
    opts: &Options,
    stop: &AtomicBool,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<FitResult, FitError> {
    let t0 = Instant::now();
    super::findings(spec.validate(&super::maxima_keys()))?;
    let params = parameters(&spec);
    let needs_levels: Vec<bool> = spec
        .cases
        .iter()
        .map(|c| spec.band_targets.iter().any(|b| b.case == c.name))
        .collect();
    let evaluator = Evaluator::new(
        spec.cases.clone(),
        dir.to_path_buf(),
        settings(&spec),
        spec.seeds,
        opts.out.join("evaluations"),
        needs_levels,
        opts.jobs,
        stop,
    )?;
    let rows = check(&spec, dir, &evaluator)?;
    prepare(&spec, opts)?;
    write_status(&opts.out, &spec, "incomplete", "running")?;
    let result = search(&spec, &params, &rows, &evaluator, progress).and_then(|r| {
        let mut r = r;
        r.wall_time_s = t0.elapsed().as_secs_f64();
        r.files = super::report::write(&r, &opts.out, dir, opts.plots)?;
        Ok(r)
    });
    if let Err(e) = &result {
        let reason = match e {
            FitError::Interrupted(_) => format!(
                "interrupted; `trackdyn fit ... --out {} --resume` continues without rerunning any complete run",
                opts.out.display()
            ),
            e => e.to_string(),
        };
        let status = if matches!(e, FitError::Interrupted(_)) {
            "incomplete"
        } else {
            "failed"
        };
        let _ = write_status(&opts.out, &spec, status, &reason);
    }
    result
}

/// The output directory: new, or an earlier run of the same fit to resume (`--resume`),
/// or anything to start again in (`--force`).
fn prepare(spec: &FitSpec, opts: &Options) -> Result<(), FitError> {
    let fit_json = opts.out.join("fit.json");
    if fit_json.exists() {
        if opts.force {
            let _ = std::fs::remove_dir_all(opts.out.join("evaluations"));
        } else if opts.resume {
            let text = std::fs::read_to_string(&fit_json).unwrap_or_default();
            let old: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
            if old.get("fit") != Some(&serde_json::to_value(spec).expect("json")) {
                return Err(FitError::Invalid(format!(
                    "error: {} holds a fit of another file (or of this file before a change); pass --force to start again",
                    opts.out.display()
                )));
            }
        } else {
            return Err(FitError::Invalid(format!(
                "error: {} holds a fit already; pass --resume to continue it or --force to start again",
                opts.out.display()
            )));
        }
    }
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| FitError::Io(format!("error: cannot create {}: {e}", opts.out.display())))
}

fn write_status(out: &Path, spec: &FitSpec, status: &str, reason: &str) -> Result<(), FitError> {
    super::write_status(out, "fit.json", "fit", spec, status, reason)
}

/// The residuals and the objective of an evaluation made outside the search.
fn step_of(rows: &[Row], e: &Evaluation) -> Result<Step, FitError> {
    let model = model_values(rows, e)?;
    let residuals: Vec<f64> = rows
        .iter()
        .zip(&model)
        .map(|(r, m)| r.target.residual(*m))
        .collect();
    let obj = objective::objective(&residuals);
    Ok(Step {
        evaluation: e.label.clone(),
        values: e.values.clone(),
        objective: obj,
        best_objective: obj,
        model,
        residuals,
        runs_made: e.runs_made,
        runs_reused: e.runs_reused,
        run_time_s: e.run_time_s,
    })
}

/// Nelder–Mead from the start; every evaluation lands in `s.history`. Why it stopped.
fn nelder_mead(s: &Search, spec: &FitSpec) -> Result<String, FitError> {
    let n = s.params.len();
    let u0: Vec<f64> = spec
        .parameters
        .iter()
        .zip(s.params)
        .map(|(sp, p)| p.unit(sp.start))
        .collect();
    // The initial simplex: the start and a step of a fifth of each range, inwards.
    let mut simplex = vec![u0.clone()];
    for i in 0..n {
        let mut v = u0.clone();
        v[i] = if v[i] + 0.2 <= 1.0 {
            v[i] + 0.2
        } else {
            v[i] - 0.2
        };
        simplex.push(v);
    }
    // Evaluated together, so their runs share the cores; the search then finds them.
    match s.evaluate(&simplex[..simplex.len().min(s.budget)]) {
        Err(FitError::BudgetSpent) => return Ok(super::BUDGET_SPENT.to_string()),
        Err(e) => return Err(e),
        Ok(_) if s.budget <= n => return Ok(super::BUDGET_SPENT.to_string()),
        Ok(_) => {}
    }
    let solver = argmin::solver::neldermead::NelderMead::new(simplex)
        .with_sd_tolerance(spec.optimiser.objective_tolerance)
        .map_err(|e| FitError::Invalid(format!("error: {e}")))?;
    let res = argmin::core::Executor::new(Cost(s), solver)
        .configure(|st| st.max_iters(100 * spec.optimiser.max_evaluations as u64))
        .run();
    match (res, s.error.borrow_mut().take()) {
        (_, Some(FitError::BudgetSpent)) => Ok(super::BUDGET_SPENT.to_string()),
        (_, Some(e)) => Err(e),
        (Err(e), None) => Err(FitError::Failed(format!("error: the search: {e}"))),
        (Ok(r), None) => {
            use argmin::core::{State, TerminationReason, TerminationStatus};
            let iters = r.state().get_iter();
            Ok(match r.state().get_termination_status() {
                TerminationStatus::Terminated(TerminationReason::SolverConverged) => format!(
                    "converged: the objective's spread over the simplex fell below {} after {iters} iterations",
                    spec.optimiser.objective_tolerance
                ),
                st => format!("{st} after {iters} iterations"),
            })
        }
    }
}

/// The Jacobian of the residuals with respect to the parameters on their scale, by
/// central differences in the unit cube (one-sided at a bound), at `best` (its
/// residuals `at_best`); and how many evaluations it took.
fn jacobian(
    spec: &FitSpec,
    params: &[Parameter],
    rows: &[Row],
    evaluator: &Evaluator,
    best: &[f64],
    at_best: &[f64],
) -> Result<(DMatrix<f64>, Vec<Step>), FitError> {
    let n = params.len();
    let h = spec.optimiser.jacobian_step;
    let mut batch = Vec::new();
    let mut ends = Vec::new();
    for i in 0..n {
        let u = params[i].unit(best[i]);
        let (lo, hi) = ((u - h).max(0.0), (u + h).min(1.0));
        let mut points = Vec::new();
        for (side, x) in [("minus", lo), ("plus", hi)] {
            let mut v = best.to_vec();
            v[i] = params[i].value(x);
            if v[i] != best[i] {
                batch.push((
                    format!("jacobian-{}-{side}", i + 1),
                    v,
                    spec.optimiser.time_step_s,
                ));
                points.push(Some(batch.len() - 1));
            } else {
                points.push(None);
            }
        }
        ends.push((points, lo, hi));
    }
    let steps = evaluator
        .evaluate(&batch)?
        .iter()
        .map(|e| step_of(rows, e))
        .collect::<Result<Vec<_>, _>>()?;
    let at = |k: Option<usize>| -> Result<Vec<f64>, FitError> {
        match k {
            None => Ok(at_best.to_vec()),
            Some(k) => Ok(steps[k].residuals.clone()),
        }
    };
    let mut j = DMatrix::zeros(rows.len(), n);
    for (i, (points, lo, hi)) in ends.iter().enumerate() {
        let (rm, rp) = (at(points[0])?, at(points[1])?);
        let ds = (hi - lo) * params[i].span();
        for r in 0..rows.len() {
            j[(r, i)] = if ds > 0.0 { (rp[r] - rm[r]) / ds } else { 0.0 };
        }
    }
    Ok((j, steps))
}

/// The search, the check at the own time step and the Jacobian.
fn search(
    spec: &FitSpec,
    params: &[Parameter],
    rows: &[Row],
    evaluator: &Evaluator,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<FitResult, FitError> {
    let s = Search {
        evaluator,
        rows,
        params,
        time_step_s: spec.optimiser.time_step_s,
        budget: spec.optimiser.max_evaluations,
        history: RefCell::new(Vec::new()),
        by_point: RefCell::new(HashMap::new()),
        error: RefCell::new(None),
        progress,
    };
    let stopped_by = nelder_mead(&s, spec)?;
    let history = s.history.borrow().clone();
    let optimum = (0..history.len())
        .min_by(|&a, &b| {
            history[a]
                .objective
                .total_cmp(&history[b].objective)
                .then(a.cmp(&b))
        })
        .expect("at least one evaluation");
    let best = history[optimum].values.clone();
    // The optimum at each case's own step.
    let own_step = match spec.optimiser.time_step_s {
        None => None,
        Some(_) => {
            let e = evaluator.evaluate(&[("optimum-own-step".into(), best.clone(), None)])?;
            let st = step_of(rows, &e[0])?;
            progress(&format!(
                "[optimum at each case's own time step] objective {:.6} ({} runs)",
                st.objective,
                st.runs_made + st.runs_reused
            ));
            Some(st)
        }
    };
    let (jacobian, jacobian_steps) = jacobian(
        spec,
        params,
        rows,
        evaluator,
        &best,
        &history[optimum].residuals,
    )?;
    progress(&format!(
        "[Jacobian] {} evaluations at the optimum",
        jacobian_steps.len()
    ));
    let uncertainty = objective::gauss_newton(&jacobian, UNDETERMINED_RATIO);
    let at_bound = params
        .iter()
        .zip(&best)
        .map(|(p, v)| {
            let u = p.unit(*v);
            if u <= 1e-3 {
                "lower"
            } else if u >= 1.0 - 1e-3 {
                "upper"
            } else {
                ""
            }
        })
        .collect();
    let beyond_bounds = params
        .iter()
        .enumerate()
        .map(|(i, p)| {
            uncertainty
                .standard_errors
                .as_ref()
                .is_some_and(|se| se[i] > p.span())
        })
        .collect();
    Ok(FitResult {
        beyond_bounds,
        spec: spec.clone(),
        parameters: params.to_vec(),
        rows: rows.to_vec(),
        start: 0,
        optimum,
        own_step,
        jacobian,
        uncertainty,
        at_bound,
        jacobian_steps,
        wall_time_s: 0.0,
        stopped_by,
        files: Vec::new(),
        history,
    })
}
