//! What a fit writes: fit.json, fit.md, history.csv, residuals.csv, the plots, the
//! fitted scenarios and the study file that runs them.

use std::path::{Path, PathBuf};

use super::evaluate::toml_number;
use super::objective::Comparison;
use super::search::{FitResult, Step};
use super::FitError;
use crate::format;
use crate::output;
use crate::plot::{self, Chart, Line};
use crate::scenario::fit::Scale;
use crate::study::{self, CaseSpec};

fn io<E: std::fmt::Display>(e: E) -> FitError {
    FitError::Io(format!("error: {e}"))
}

/// A parameter's standard error on its scale and the ±1 sd interval of its value.
pub fn interval(scale: Scale, value: f64, se: f64) -> (f64, f64) {
    match scale {
        Scale::Linear => (value - se, value + se),
        Scale::Log => (value * (-se).exp(), value * se.exp()),
    }
}

fn uncertainty_text(c: &Comparison) -> String {
    match c {
        Comparison::LogRatio {
            relative_uncertainty,
        } => format!("{} (ln)", format::input(*relative_uncertainty)),
        Comparison::Decibels { uncertainty_db } => format!("{} dB", format::input(*uncertainty_db)),
    }
}

/// What is to be said of a parameter beside its value.
fn flag(r: &FitResult, i: usize) -> String {
    let mut f = Vec::new();
    if !r.at_bound[i].is_empty() {
        f.push(format!("at the {} bound", r.at_bound[i]));
    }
    if r.beyond_bounds[i] {
        f.push("not determined within its bounds (1 sd exceeds the range)".to_string());
    }
    f.join("; ")
}

/// fit.json.
pub fn json(r: &FitResult) -> serde_json::Value {
    let opt = &r.history[r.optimum];
    let start = &r.history[r.start];
    let se = r.uncertainty.standard_errors.as_ref();
    let params: Vec<serde_json::Value> = r
        .parameters
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let v = opt.values[i];
            let s = se.map(|s| s[i]);
            serde_json::json!({
                "name": p.name,
                "key": p.key,
                "scale": p.scale,
                "min": p.min,
                "max": p.max,
                "start": start.values[i],
                "optimum": v,
                "standard_error": s,
                "standard_error_of": match p.scale { Scale::Log => "ln(value)", Scale::Linear => "value" },
                "interval_1sd": s.map(|s| { let (a, b) = interval(p.scale, v, s); [a, b] }),
                "at_bound": if r.at_bound[i].is_empty() { None } else { Some(r.at_bound[i]) },
                "determined_within_bounds": !r.beyond_bounds[i],
            })
        })
        .collect();
    let names: Vec<&str> = r.parameters.iter().map(|p| p.name.as_str()).collect();
    let matrix = |m: &nalgebra::DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..m.nrows())
            .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
            .collect()
    };
    let targets: Vec<serde_json::Value> = r
        .rows
        .iter()
        .enumerate()
        .map(|(k, row)| {
            let at = |s: &Step| serde_json::json!({"model": s.model[k], "residual": s.residuals[k]});
            serde_json::json!({
                "name": row.target.name,
                "case": row.case_name,
                "source": row.source,
                "measured": row.target.measured,
                "comparison": match row.target.comparison {
                    Comparison::LogRatio { relative_uncertainty } => serde_json::json!({"log_ratio": {"relative_uncertainty": relative_uncertainty}}),
                    Comparison::Decibels { uncertainty_db } => serde_json::json!({"decibels": {"uncertainty_db": uncertainty_db}}),
                },
                "start": at(start),
                "optimum": at(opt),
                "optimum_own_step": r.own_step.as_ref().map(at),
            })
        })
        .collect();
    let (made, reused, loop_s) = r
        .history
        .iter()
        .chain(r.own_step.iter())
        .chain(r.jacobian_steps.iter())
        .fold((0, 0, 0.0), |(a, b, c), s| {
            (a + s.runs_made, b + s.runs_reused, c + s.run_time_s)
        });
    serde_json::json!({
        "status": "complete",
        "reason": "",
        "trackdyn_version": env!("CARGO_PKG_VERSION"),
        "fit": r.spec,
        "parameters": params,
        "parameter_names": names,
        "covariance": r.uncertainty.covariance.as_ref().map(matrix),
        "correlations": r.uncertainty.correlations.as_ref().map(matrix),
        "jacobian": matrix(&r.jacobian),
        "condition_ratio": r.uncertainty.condition_ratio,
        "undetermined": r.uncertainty.undetermined.iter().map(|d| {
            names.iter().zip(d).map(|(n, c)| (n.to_string(), serde_json::json!(c))).collect::<serde_json::Map<String, serde_json::Value>>()
        }).collect::<Vec<_>>(),
        "objective": {
            "start": start.objective,
            "optimum": opt.objective,
            "optimum_own_step": r.own_step.as_ref().map(|s| s.objective),
            "optimum_evaluation": opt.evaluation,
        },
        "targets": targets,
        "history": r.history,
        "evaluations": {
            "search": r.history.len(),
            "own_step": r.own_step.as_ref().map_or(0, |_| 1),
            "jacobian": r.jacobian_steps.len(),
            "runs_made": made,
            "runs_reused": reused,
            "time_loop_s": loop_s,
        },
        "stopped_by": r.stopped_by,
        "wall_time_s": r.wall_time_s,
    })
}

/// fit.md: the parameters, the targets before and after, what is undetermined.
pub fn markdown(r: &FitResult) -> String {
    let opt = &r.history[r.optimum];
    let start = &r.history[r.start];
    let se = r.uncertainty.standard_errors.as_ref();
    let mut s = format!("# Fit {}\n\n", r.spec.name);
    if !r.spec.description.is_empty() {
        s += &format!("{}\n\n", r.spec.description);
    }
    s += &format!(
        "{} evaluations of {} case(s) × {} seed(s) ({}); the optimum at evaluation {}; objective {} at the start, {} at the optimum{}.\n\n",
        r.history.len(),
        r.spec.cases.len(),
        r.spec.seeds,
        r.stopped_by,
        opt.evaluation,
        format::result(start.objective),
        format::result(opt.objective),
        r.own_step
            .as_ref()
            .map(|o| format!(", {} at each case's own time step", format::result(o.objective)))
            .unwrap_or_default()
    );
    s += "| parameter | key | scale | bounds | start | optimum | standard error | ±1 sd | flag |\n|---|---|---|---|---|---|---|---|---|\n";
    for (i, p) in r.parameters.iter().enumerate() {
        let v = opt.values[i];
        let (se_text, iv) = match se {
            Some(se) => {
                let (a, b) = interval(p.scale, v, se[i]);
                (
                    match p.scale {
                        Scale::Log => format!("{} (of ln)", format::result(se[i])),
                        Scale::Linear => format::result(se[i]),
                    },
                    format!("{} – {}", format::value(a, 4), format::value(b, 4)),
                )
            }
            None => ("undetermined".into(), "–".into()),
        };
        let flag = flag(r, i);
        s += &format!(
            "| {} | `{}` | {} | {} – {} | {} | **{}** | {se_text} | {iv} | {flag} |\n",
            p.name,
            p.key,
            match p.scale {
                Scale::Log => "log",
                Scale::Linear => "linear",
            },
            format::input_any(p.min),
            format::input_any(p.max),
            format::input_any(start.values[i]),
            format::value(v, 4),
        );
    }
    if let Some(c) = &r.uncertainty.correlations {
        s += "\nCorrelations:\n\n| |";
        for p in &r.parameters {
            s += &format!(" {} |", p.name);
        }
        s += "\n|---|";
        s += &"---|".repeat(r.parameters.len());
        s += "\n";
        for (i, p) in r.parameters.iter().enumerate() {
            s += &format!("| {} |", p.name);
            for j in 0..r.parameters.len() {
                s += &format!(" {:.3} |", c[(i, j)]);
            }
            s += "\n";
        }
    }
    s += &format!(
        "\nSmallest over largest eigenvalue of JᵀJ: {:.3e}.",
        r.uncertainty.condition_ratio
    );
    let loose: Vec<&str> = r
        .parameters
        .iter()
        .zip(&r.beyond_bounds)
        .filter(|(_, b)| **b)
        .map(|(p, _)| p.name.as_str())
        .collect();
    if r.uncertainty.undetermined.is_empty() && loose.is_empty() {
        s += " Every direction of the parameters is determined by the targets.\n";
    } else if r.uncertainty.undetermined.is_empty() {
        s += &format!(
            " JᵀJ is not singular, but the standard error of {} exceeds the whole range of its bounds: **the targets do not determine it within them**.\n",
            loose.join(", ")
        );
    } else {
        s += " **Undetermined by the targets** (directions whose eigenvalue is below 1e-6 of the largest):\n\n";
        for d in &r.uncertainty.undetermined {
            let terms: Vec<String> = r
                .parameters
                .iter()
                .zip(d)
                .filter(|(_, c)| c.abs() > 1e-3)
                .map(|(p, c)| format!("{c:+.3} {}", p.name))
                .collect();
            s += &format!("- {}\n", terms.join(" "));
        }
    }
    s += "\n| target | source | measured | uncertainty | start | residual | optimum | residual |";
    if r.own_step.is_some() {
        s += " own step | residual |";
    }
    s += "\n|---|---|---|---|---|---|---|---|";
    if r.own_step.is_some() {
        s += "---|---|";
    }
    s += "\n";
    for (k, row) in r.rows.iter().enumerate() {
        s += &format!(
            "| {} | {} | {} | {} | {} | {:+.2} | {} | {:+.2} |",
            row.target.name,
            row.source,
            format::result(row.target.measured),
            uncertainty_text(&row.target.comparison),
            format::result(start.model[k]),
            start.residuals[k],
            format::result(opt.model[k]),
            opt.residuals[k],
        );
        if let Some(o) = &r.own_step {
            s += &format!(" {} | {:+.2} |", format::result(o.model[k]), o.residuals[k]);
        }
        s += "\n";
    }
    s += "\nA residual is ln(model / measured) / relative uncertainty, or (model − measured) / uncertainty for a level in dB; the objective is the sum of their squares, on the means over the seeds.\n";
    s
}

fn history_csv(r: &FitResult) -> String {
    let mut s = String::from("evaluation,objective,best_objective");
    for p in &r.parameters {
        s += &format!(",{}", p.name);
    }
    s += ",runs_made,runs_reused,time_loop_s\n";
    for h in &r.history {
        s += &format!("{},{:?},{:?}", h.evaluation, h.objective, h.best_objective);
        for v in &h.values {
            s += &format!(",{v:?}");
        }
        s += &format!(",{},{},{:.3}\n", h.runs_made, h.runs_reused, h.run_time_s);
    }
    s
}

fn residuals_csv(r: &FitResult) -> String {
    let opt = &r.history[r.optimum];
    let start = &r.history[r.start];
    let mut s = String::from(
        "target,measured,start_model,start_residual,optimum_model,optimum_residual,own_step_model,own_step_residual\n",
    );
    for (k, row) in r.rows.iter().enumerate() {
        let own = r
            .own_step
            .as_ref()
            .map(|o| format!("{:?},{:?}", o.model[k], o.residuals[k]))
            .unwrap_or(",".into());
        s += &format!(
            "\"{}\",{:?},{:?},{:?},{:?},{:?},{own}\n",
            row.target.name,
            row.target.measured,
            start.model[k],
            start.residuals[k],
            opt.model[k],
            opt.residuals[k]
        );
    }
    s
}

fn plots(r: &FitResult, out: &Path) -> Result<Vec<PathBuf>, FitError> {
    let mut files = Vec::new();
    let idx = |i: usize| (i + 1) as f64;
    let chart = Chart {
        title: format!("Fit {}: objective", r.spec.name),
        x_label: "evaluation".into(),
        y_label: "objective (sum of squared residuals)".into(),
        y_log: r.history.iter().all(|h| h.objective > 0.0),
        lines: vec![
            Line {
                label: "evaluation".into(),
                points: r
                    .history
                    .iter()
                    .enumerate()
                    .map(|(i, h)| (idx(i), h.objective))
                    .collect(),
                color: 0,
                markers: true,
            },
            Line {
                label: "best so far".into(),
                points: r
                    .history
                    .iter()
                    .enumerate()
                    .map(|(i, h)| (idx(i), h.best_objective))
                    .collect(),
                color: 1,
                markers: false,
            },
        ],
        ..Default::default()
    };
    files.extend(plot::save(&out.join("objective"), &[chart], 900, 450).map_err(io)?);
    let opt = &r.history[r.optimum];
    let start = &r.history[r.start];
    let mut lines = vec![
        Line {
            label: "start".into(),
            points: start
                .residuals
                .iter()
                .enumerate()
                .map(|(i, v)| (idx(i), *v))
                .collect(),
            color: 7,
            markers: true,
        },
        Line {
            label: "optimum".into(),
            points: opt
                .residuals
                .iter()
                .enumerate()
                .map(|(i, v)| (idx(i), *v))
                .collect(),
            color: 0,
            markers: true,
        },
    ];
    if let Some(o) = &r.own_step {
        lines.push(Line {
            label: "optimum, own time step".into(),
            points: o
                .residuals
                .iter()
                .enumerate()
                .map(|(i, v)| (idx(i), *v))
                .collect(),
            color: 1,
            markers: true,
        });
    }
    let chart = Chart {
        title: format!(
            "Fit {}: residuals (targets in the order of residuals.csv)",
            r.spec.name
        ),
        x_label: "target".into(),
        y_label: "weighted residual".into(),
        lines,
        hlines: vec![
            plot::HLine {
                y: 1.0,
                label: "±1 uncertainty".into(),
            },
            plot::HLine {
                y: -1.0,
                label: String::new(),
            },
        ],
        ..Default::default()
    };
    files.extend(plot::save(&out.join("residuals"), &[chart], 900, 450).map_err(io)?);
    let charts: Vec<Chart> = r
        .parameters
        .iter()
        .enumerate()
        .map(|(i, p)| Chart {
            title: format!("{} ({})", p.name, p.key),
            x_label: "evaluation".into(),
            y_label: p.name.clone(),
            y_log: p.scale == Scale::Log,
            lines: vec![Line {
                label: "trial value".into(),
                points: r
                    .history
                    .iter()
                    .enumerate()
                    .map(|(k, h)| (idx(k), h.values[i]))
                    .collect(),
                color: i % 8,
                markers: true,
            }],
            hlines: vec![plot::HLine {
                y: opt.values[i],
                label: "optimum".into(),
            }],
            ..Default::default()
        })
        .collect();
    files.extend(plot::save(&out.join("parameters"), &charts, 900, 300).map_err(io)?);
    Ok(files)
}

/// The fitted scenarios (each case's own time step) and the study file that runs them.
fn fitted(r: &FitResult, out: &Path, case_dir: &Path) -> Result<Vec<PathBuf>, FitError> {
    let opt = &r.history[r.optimum];
    let dir = out.join("scenarios");
    std::fs::create_dir_all(&dir).map_err(io)?;
    let settings = super::search::settings(&r.spec);
    let mut files = Vec::new();
    let mut study_cases = Vec::new();
    for (c, case) in r.spec.cases.iter().enumerate() {
        let mut sets = case.set.clone();
        let mut lines = Vec::new();
        for (p, st) in settings.iter().enumerate() {
            if st.cases[c] {
                let set = format!("{}={}", st.key, toml_number(opt.values[p]));
                lines.push(set.clone());
                sets.push(set);
            }
        }
        let spec = CaseSpec {
            name: case.name.clone(),
            scenario: case.scenario.clone(),
            set: sets,
        };
        let (mut sc, _) = study::case_scenario(case_dir, &spec, &[])
            .map_err(|e| FitError::Invalid(e.to_string()))?;
        sc.name = format!("{}-fitted", case.name);
        let body = toml::to_string(&sc).map_err(io)?;
        let text = format!(
            "# Written by trackdyn fit {}: case {} ({}{}) with the fitted\n# {}\n{body}",
            r.spec.name,
            case.name,
            case.scenario,
            if case.set.is_empty() {
                String::new()
            } else {
                format!(", {}", case.set.join(", "))
            },
            lines.join("\n# ")
        );
        let name = format!("{}.toml", case.name);
        output::write_atomic(&dir, &name, text.as_bytes()).map_err(io)?;
        files.push(dir.join(&name));
        study_cases.push(CaseSpec {
            name: case.name.clone(),
            scenario: format!("scenarios/{name}"),
            set: Vec::new(),
        });
    }
    let st = study::StudySpec {
        name: format!("{}-fitted", r.spec.name),
        description: format!("the cases of fit {} at the fitted values", r.spec.name),
        reference: r.spec.cases[r.spec.cases.len() - 1].name.clone(),
        seeds: r.spec.seeds,
        design_rule: None,
        cases: study_cases,
    };
    let text = format!(
        "# Written by trackdyn fit: `trackdyn study {}` runs the fitted cases.\n{}",
        out.join("fitted-study.toml").display(),
        toml::to_string(&st).map_err(io)?
    );
    output::write_atomic(out, "fitted-study.toml", text.as_bytes()).map_err(io)?;
    files.push(out.join("fitted-study.toml"));
    Ok(files)
}

/// Write every output of a fit into `out`; fit.json last, so that a complete fit.json
/// means complete outputs.
pub fn write(
    r: &FitResult,
    out: &Path,
    case_dir: &Path,
    draw: bool,
) -> Result<Vec<PathBuf>, FitError> {
    let mut files = Vec::new();
    output::write_atomic(out, "fit.md", markdown(r).as_bytes()).map_err(io)?;
    files.push(out.join("fit.md"));
    output::write_atomic(out, "history.csv", history_csv(r).as_bytes()).map_err(io)?;
    files.push(out.join("history.csv"));
    output::write_atomic(out, "residuals.csv", residuals_csv(r).as_bytes()).map_err(io)?;
    files.push(out.join("residuals.csv"));
    files.extend(fitted(r, out, case_dir)?);
    if draw {
        files.extend(plots(r, out)?);
    }
    files.push(out.join("fit.json"));
    let mut v = json(r);
    v["files"] = files
        .iter()
        .map(|f| f.strip_prefix(out).unwrap_or(f).display().to_string())
        .collect();
    output::write_atomic(
        out,
        "fit.json",
        serde_json::to_string_pretty(&v).expect("json").as_bytes(),
    )
    .map_err(io)?;
    Ok(files)
}

/// The fit on a terminal: the parameters and the objective.
pub fn terminal(r: &FitResult) -> String {
    let opt = &r.history[r.optimum];
    let se = r.uncertainty.standard_errors.as_ref();
    let mut s = format!(
        "fit {}: {} evaluations ({}), objective {} -> {}{}\n",
        r.spec.name,
        r.history.len(),
        r.stopped_by,
        format::result(r.history[r.start].objective),
        format::result(opt.objective),
        r.own_step
            .as_ref()
            .map(|o| format!(
                " ({} at each case's own time step)",
                format::result(o.objective)
            ))
            .unwrap_or_default()
    );
    s += &format!(
        "{:<24} {:>14} {:>28}  flag\n",
        "parameter", "optimum", "±1 sd"
    );
    for (i, p) in r.parameters.iter().enumerate() {
        let iv = se
            .map(|se| {
                let (a, b) = interval(p.scale, opt.values[i], se[i]);
                format!("{} - {}", format::value(a, 4), format::value(b, 4))
            })
            .unwrap_or("undetermined".into());
        let flag = flag(r, i);
        s += &format!(
            "{:<24} {:>14} {:>28}  {flag}\n",
            p.name,
            format::value(opt.values[i], 4),
            iv
        );
    }
    if !r.uncertainty.undetermined.is_empty() {
        s += &format!(
            "{} direction(s) of the parameters undetermined by the targets (fit.md)\n",
            r.uncertainty.undetermined.len()
        );
    }
    s
}
