//! `trackdyn design`: the value of one scenario key at which a statistic over seeds of
//! one maximum meets a limit.
//!
//! The key is searched on its scale (its logarithm for `log`). Both bounds are
//! evaluated first: the limit must be met at one and failed at the other, or the
//! question has no answer within them (the error names the bound that already meets or
//! fails it). Brent's method (argmin's BrentRoot) then narrows the bracket on
//! statistic − limit, every value run on the same seeds (common random numbers, so the
//! statistic is a smooth function of the key); a final bisection makes the bracket no
//! wider than the tolerance. The answer is the end of the final bracket that meets the
//! limit: the value one tolerance beyond it, on the other end's side, does not.

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::Serialize;

use super::evaluate::{toml_number, Evaluation, Evaluator, Setting};
use super::FitError;
use crate::format;
use crate::output;
use crate::plot::{self, Chart, HLine, Line};
use crate::scenario::fit::{DesignSpec, LimitKind, Scale, Statistic};
use crate::study::CaseSpec;

pub use super::Options;

/// One evaluated value of the key.
#[derive(Clone, Debug, Serialize)]
pub struct Point {
    pub evaluation: String,
    pub value: f64,
    /// The quantity of every seed.
    pub seeds: Vec<f64>,
    pub statistic: f64,
    pub meets: bool,
}

#[derive(Debug)]
pub struct DesignResult {
    pub spec: DesignSpec,
    /// The end of the final bracket that meets the limit.
    pub value: f64,
    /// The other end, which fails it.
    pub failing_value: f64,
    /// The bracket's width on the key's scale (relative for log).
    pub bracket_width: f64,
    /// Every evaluation, in the order made.
    pub points: Vec<Point>,
    /// More than one change between meeting and failing along the key.
    pub not_monotone: bool,
    pub wall_time_s: f64,
    pub files: Vec<PathBuf>,
}

/// The statistic over the seeds.
pub fn statistic(s: Statistic, k: f64, v: &[f64]) -> f64 {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    match s {
        Statistic::Mean => mean,
        Statistic::Max => v.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        Statistic::MeanPlusKSd => {
            let sd = if v.len() > 1 {
                (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
            } else {
                0.0
            };
            mean + k * sd
        }
    }
}

fn statistic_name(spec: &DesignSpec) -> String {
    match spec.statistic {
        Statistic::Mean => "mean".into(),
        Statistic::Max => "max".into(),
        Statistic::MeanPlusKSd => format!("mean + {} sd", format::input(spec.k)),
    }
}

struct Key<'a> {
    spec: &'a DesignSpec,
}

impl Key<'_> {
    fn s(&self, v: f64) -> f64 {
        match self.spec.scale {
            Scale::Linear => v,
            Scale::Log => v.ln(),
        }
    }

    /// The value at scale coordinate `s`, the bounds exactly.
    fn value(&self, s: f64) -> f64 {
        if s <= self.s(self.spec.min) {
            return self.spec.min;
        }
        if s >= self.s(self.spec.max) {
            return self.spec.max;
        }
        match self.spec.scale {
            Scale::Linear => s,
            Scale::Log => s.exp(),
        }
    }

    /// The tolerance on the scale.
    fn tol(&self) -> f64 {
        match self.spec.scale {
            Scale::Linear => self.spec.tolerance,
            Scale::Log => self.spec.tolerance.ln_1p(),
        }
    }
}

struct Search<'a, 'b> {
    spec: &'a DesignSpec,
    evaluator: &'a Evaluator<'b>,
    points: RefCell<Vec<Point>>,
    error: RefCell<Option<FitError>>,
    progress: &'a (dyn Fn(&str) + Sync),
}

impl Search<'_, '_> {
    fn point(&self, e: &Evaluation) -> Point {
        let seeds: Vec<f64> = e.maxima[0]
            .iter()
            .map(|m| m.get(&self.spec.quantity).copied().unwrap_or(f64::NAN))
            .collect();
        let st = statistic(self.spec.statistic, self.spec.k, &seeds);
        let meets = match self.spec.limit_kind {
            LimitKind::AtMost => st <= self.spec.limit,
            LimitKind::AtLeast => st >= self.spec.limit,
        };
        Point {
            evaluation: e.label.clone(),
            value: e.values[0],
            seeds,
            statistic: st,
            meets,
        }
    }

    /// Evaluate the values not yet evaluated, as one batch.
    fn evaluate(&self, values: &[f64]) -> Result<Vec<Point>, FitError> {
        let mut fresh = Vec::new();
        for &v in values {
            let known = self
                .points
                .borrow()
                .iter()
                .any(|p| p.value.to_bits() == v.to_bits())
                || fresh
                    .iter()
                    .any(|(_, w, _): &(String, Vec<f64>, _)| w[0].to_bits() == v.to_bits());
            if !known {
                let n = self.points.borrow().len() + fresh.len();
                if n >= self.spec.max_evaluations {
                    return Err(FitError::BudgetSpent);
                }
                fresh.push((format!("{:04}", n + 1), vec![v], self.spec.time_step_s));
            }
        }
        for e in self.evaluator.evaluate(&fresh)? {
            let p = self.point(&e);
            (self.progress)(&format!(
                "[evaluation {}] {} = {}: {} {} = {} ({})",
                p.evaluation,
                self.spec.key,
                format::value(p.value, 6),
                statistic_name(self.spec),
                self.spec.quantity,
                format::result(p.statistic),
                if p.meets {
                    "meets the limit"
                } else {
                    "fails the limit"
                }
            ));
            self.points.borrow_mut().push(p);
        }
        let pts = self.points.borrow();
        Ok(values
            .iter()
            .map(|v| {
                pts.iter()
                    .find(|p| p.value.to_bits() == v.to_bits())
                    .cloned()
                    .expect("evaluated")
            })
            .collect())
    }
}

struct Root<'s, 'a, 'b>(&'s Search<'a, 'b>, Key<'a>);

impl argmin::core::CostFunction for Root<'_, '_, '_> {
    type Param = f64;
    type Output = f64;

    fn cost(&self, s: &f64) -> Result<f64, argmin::core::Error> {
        match self.0.evaluate(&[self.1.value(*s)]) {
            Ok(p) => Ok(p[0].statistic - self.0.spec.limit),
            Err(e) => {
                let m = e.to_string();
                *self.0.error.borrow_mut() = Some(e);
                Err(argmin::core::Error::msg(m))
            }
        }
    }
}

/// The design's single case and its evaluator.
fn evaluator<'a>(
    spec: &DesignSpec,
    dir: &Path,
    opts: &Options,
    stop: &'a AtomicBool,
) -> Result<Evaluator<'a>, FitError> {
    let ev = Evaluator::new(
        vec![CaseSpec {
            name: "design".into(),
            scenario: spec.scenario.clone(),
            set: spec.set.clone(),
        }],
        dir.to_path_buf(),
        vec![Setting {
            key: spec.key.clone(),
            cases: vec![true],
        }],
        spec.seeds,
        opts.out.join("evaluations"),
        vec![false],
        opts.jobs,
        stop,
    )?;
    ev.check_keys(&|_| "key".into())?;
    for (name, v) in [("min", spec.min), ("max", spec.max)] {
        ev.plan(&[v], spec.time_step_s, &ev.dir.join("check"))
            .map_err(|e| super::search::refused(&format!("{name} = {v}"), e))?;
    }
    Ok(ev)
}

/// Answer a design question.
pub fn execute(
    spec: DesignSpec,
    dir: &Path,
    opts: &Options,
    stop: &AtomicBool,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<DesignResult, FitError> {
    let t0 = Instant::now();
    super::findings(spec.validate(&super::maxima_keys()))?;
    let ev = evaluator(&spec, dir, opts, stop)?;
    let marker = opts.out.join("design.json");
    let existed = opts.out.exists();
    if marker.exists() && !opts.resume && !opts.force {
        return Err(FitError::Invalid(format!(
            "error: {} holds a design already; pass --resume to continue it or --force to start again",
            opts.out.display()
        )));
    }
    if marker.exists() && opts.force {
        let _ = std::fs::remove_dir_all(opts.out.join("evaluations"));
    }
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| FitError::Io(format!("error: cannot create {}: {e}", opts.out.display())))?;
    write_status(&opts.out, &spec, "incomplete", "running")?;
    let s = Search {
        spec: &spec,
        evaluator: &ev,
        points: RefCell::new(Vec::new()),
        error: RefCell::new(None),
        progress,
    };
    let r = solve(&s, &spec).and_then(|mut r| {
        r.wall_time_s = t0.elapsed().as_secs_f64();
        r.files = write(&r, &opts.out, opts.plots)?;
        Ok(r)
    });
    match &r {
        // No answer within the bounds is a question put wrongly: nothing stays written.
        Err(FitError::Invalid(_)) if !existed => {
            let _ = std::fs::remove_dir_all(&opts.out);
        }
        Err(e) => {
            let status = if matches!(e, FitError::Interrupted(_)) {
                "incomplete"
            } else {
                "failed"
            };
            let _ = write_status(&opts.out, &spec, status, &e.to_string());
        }
        Ok(_) => {}
    }
    r
}

fn solve(s: &Search, spec: &DesignSpec) -> Result<DesignResult, FitError> {
    let key = Key { spec };
    let ends = s.evaluate(&[spec.min, spec.max])?;
    if ends[0].meets == ends[1].meets {
        let word = if ends[0].meets { "meets" } else { "fails" };
        return Err(FitError::Invalid(format!(
            "error: key = {:?}: the {} {} {} the limit {} at both bounds: {} at min = {} and {} at max = {}; no value between them changes it (widen the bounds or check the limit)",
            spec.key,
            statistic_name(spec),
            spec.quantity,
            word,
            format::input(spec.limit),
            format::result(ends[0].statistic),
            format::input(spec.min),
            format::result(ends[1].statistic),
            format::input(spec.max),
        )));
    }
    let tol = key.tol();
    let solver = argmin::solver::brent::BrentRoot::new(key.s(spec.min), key.s(spec.max), tol / 2.0);
    let res = argmin::core::Executor::new(Root(s, Key { spec }), solver)
        .configure(|st| st.max_iters(spec.max_evaluations as u64))
        .run();
    match (res, s.error.borrow_mut().take()) {
        (_, Some(FitError::BudgetSpent)) => {}
        (_, Some(e)) => return Err(e),
        (Err(e), None) => return Err(FitError::Failed(format!("error: Brent's method: {e}"))),
        (Ok(_), None) => {}
    }
    // The final bracket from the evaluations, bisected down to the tolerance.
    loop {
        let (lo, hi, changes) = bracket(&s.points.borrow(), &key);
        if key.s(hi.value) - key.s(lo.value) <= tol * (1.0 + 1e-9) {
            let width = match spec.scale {
                Scale::Linear => hi.value - lo.value,
                Scale::Log => hi.value / lo.value - 1.0,
            };
            let (m, f) = if lo.meets { (lo, hi) } else { (hi, lo) };
            return Ok(DesignResult {
                spec: spec.clone(),
                value: m.value,
                failing_value: f.value,
                bracket_width: width,
                points: s.points.borrow().clone(),
                not_monotone: changes > 1,
                wall_time_s: 0.0,
                files: Vec::new(),
            });
        }
        if s.points.borrow().len() >= spec.max_evaluations {
            return Err(FitError::Failed(format!(
                "error: max_evaluations = {}: spent before the bracket [{}, {}] narrowed to the tolerance {}",
                spec.max_evaluations,
                format::input(lo.value),
                format::input(hi.value),
                format::input(spec.tolerance)
            )));
        }
        let mid = key.value(0.5 * (key.s(lo.value) + key.s(hi.value)));
        s.evaluate(&[mid])?;
    }
}

/// The narrowest pair of neighbouring evaluated values between which the limit changes
/// from met to failed, and how many such changes there are along the key.
fn bracket(points: &[Point], key: &Key) -> (Point, Point, usize) {
    let mut p: Vec<Point> = points.to_vec();
    p.sort_by(|a, b| a.value.total_cmp(&b.value));
    let mut best: Option<(Point, Point)> = None;
    let mut changes = 0;
    for w in p.windows(2) {
        if w[0].meets != w[1].meets {
            changes += 1;
            let width = key.s(w[1].value) - key.s(w[0].value);
            if best
                .as_ref()
                .is_none_or(|(a, b)| width < key.s(b.value) - key.s(a.value))
            {
                best = Some((w[0].clone(), w[1].clone()));
            }
        }
    }
    let (a, b) = best.expect("the bounds bracket the limit");
    (a, b, changes)
}

fn write_status(out: &Path, spec: &DesignSpec, status: &str, reason: &str) -> Result<(), FitError> {
    super::write_status(out, "design.json", "design", spec, status, reason)
}

/// The answer in one sentence.
pub fn sentence(r: &DesignResult) -> String {
    let sp = &r.spec;
    let at = |v: f64| {
        r.points
            .iter()
            .find(|p| p.value.to_bits() == v.to_bits())
            .map_or(f64::NAN, |p| p.statistic)
    };
    format!(
        "{} = {}: the {} {} is {} ({} the limit {}); at {} one tolerance on, it is {} ({} evaluations)",
        sp.key,
        format::result(r.value),
        statistic_name(sp),
        sp.quantity,
        format::significant(at(r.value), 5),
        match sp.limit_kind {
            LimitKind::AtMost => "at most",
            LimitKind::AtLeast => "at least",
        },
        format::input(sp.limit),
        format::result(r.failing_value),
        format::significant(at(r.failing_value), 5),
        r.points.len()
    )
}

fn write(r: &DesignResult, out: &Path, draw: bool) -> Result<Vec<PathBuf>, FitError> {
    let io = |e: String| FitError::Io(format!("error: {e}"));
    let mut pts = r.points.clone();
    pts.sort_by(|a, b| a.value.total_cmp(&b.value));
    let mut csv = format!("value,{},meets", r.spec.quantity);
    let seeds = pts.first().map_or(0, |p| p.seeds.len());
    for k in 0..seeds {
        csv += &format!(",seed_{k}");
    }
    csv += "\n";
    for p in &pts {
        csv += &format!("{},{:?},{}", toml_number(p.value), p.statistic, p.meets);
        for v in &p.seeds {
            csv += &format!(",{v:?}");
        }
        csv += "\n";
    }
    let mut files = Vec::new();
    output::write_atomic(out, "design.csv", csv.as_bytes()).map_err(|e| io(e.to_string()))?;
    files.push(out.join("design.csv"));
    let mut md = format!(
        "# Design {}\n\n{}\n\n**{}**.\n\n| {} | {} {} | meets the limit | seeds |\n|---|---|---|---|\n",
        r.spec.name,
        r.spec.description,
        sentence(r),
        r.spec.key,
        statistic_name(&r.spec),
        r.spec.quantity
    );
    for p in &pts {
        md += &format!(
            "| {} | {} | {} | {} |\n",
            format::value(p.value, 6),
            format::significant(p.statistic, 5),
            if p.meets { "yes" } else { "no" },
            p.seeds
                .iter()
                .map(|v| format::result(*v))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if r.not_monotone {
        md += "\nThe statistic meets and fails the limit more than once along the key: the answer is the narrowest bracket's, and another may exist.\n";
    }
    output::write_atomic(out, "design.md", md.as_bytes()).map_err(|e| io(e.to_string()))?;
    files.push(out.join("design.md"));
    if draw {
        let log = r.spec.scale == Scale::Log;
        let ys: Vec<f64> = pts.iter().map(|p| p.statistic).collect();
        let (ymin, ymax) = ys.iter().fold((r.spec.limit, r.spec.limit), |(a, b), y| {
            (a.min(*y), b.max(*y))
        });
        let chart = Chart {
            title: format!(
                "Design {}: {} {}",
                r.spec.name,
                statistic_name(&r.spec),
                r.spec.quantity
            ),
            x_label: r.spec.key.clone(),
            y_label: r.spec.quantity.clone(),
            x_log: log,
            lines: vec![
                Line {
                    label: format!("{} over {} seeds", statistic_name(&r.spec), r.spec.seeds),
                    points: pts.iter().map(|p| (p.value, p.statistic)).collect(),
                    color: 0,
                    markers: true,
                },
                Line {
                    label: "between the evaluations".into(),
                    points: pts.iter().map(|p| (p.value, p.statistic)).collect(),
                    color: 0,
                    markers: false,
                },
                Line {
                    label: format!("design value {}", format::result(r.value)),
                    points: vec![(r.value, ymin), (r.value, ymax)],
                    color: 2,
                    markers: false,
                },
            ],
            hlines: vec![HLine {
                y: r.spec.limit,
                label: format!("limit {}", format::input(r.spec.limit)),
            }],
            ..Default::default()
        };
        files.extend(
            plot::save(&out.join("design"), &[chart], 900, 500).map_err(|e| io(e.to_string()))?,
        );
    }
    files.push(out.join("design.json"));
    let v = serde_json::json!({
        "status": "complete",
        "reason": "",
        "trackdyn_version": env!("CARGO_PKG_VERSION"),
        "design": r.spec,
        "value": r.value,
        "failing_value": r.failing_value,
        "bracket_width": r.bracket_width,
        "not_monotone": r.not_monotone,
        "sentence": sentence(r),
        "points": r.points,
        "evaluations": r.points.len(),
        "wall_time_s": r.wall_time_s,
        "files": files.iter().map(|f| f.strip_prefix(out).unwrap_or(f).display().to_string()).collect::<Vec<_>>(),
    });
    output::write_atomic(
        out,
        "design.json",
        serde_json::to_string_pretty(&v).expect("json").as_bytes(),
    )
    .map_err(|e| io(e.to_string()))?;
    Ok(files)
}
