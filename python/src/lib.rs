//! `trackdyn._native`: the Python bindings of the trackdyn library. Every number comes
//! from the same library calls as the command line (`trackdyn run`, `study`,
//! `irregularity`); this crate only converts. The pure-Python package around it
//! (`pysrc/trackdyn/`) adds the tables, pandas and the documentation.
//!
//! While a run or a study computes, the GIL is released and the calling thread only
//! waits, a few hundredths of a second at a time, checking for Ctrl-C: an interrupt
//! stops the computation at its next step and raises `KeyboardInterrupt`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

use numpy::PyArray1;
use pyo3::create_exception;
use pyo3::exceptions::{PyFileExistsError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use trackdyn::commands::irregularity as ic;
use trackdyn::run::{self, RunError, Threads};
use trackdyn::scenario::{self, embedded, Scenario};
use trackdyn::study;

create_exception!(
    _native,
    ScenarioError,
    PyValueError,
    "Invalid input: a scenario, a study or an option. The message is the one-line text \
     the command line prints, with the key."
);
create_exception!(
    _native,
    RunError_,
    PyRuntimeError,
    "A run or a study that failed numerically or on I/O."
);

fn scenario_error(msg: impl Into<String>) -> PyErr {
    ScenarioError::new_err(msg.into())
}

fn run_error(e: &RunError) -> PyErr {
    if e.is_input() {
        scenario_error(one_line(&e.to_string()))
    } else {
        RunError_::new_err(one_line(&e.to_string()))
    }
}

/// A JSON value as the Python value it reads as.
fn json_to_py(py: Python<'_>, v: &serde_json::Value) -> PyResult<Py<PyAny>> {
    use serde_json::Value as J;
    Ok(match v {
        J::Null => py.None(),
        J::Bool(b) => b.into_pyobject(py)?.to_owned().into_any().unbind(),
        J::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any().unbind(),
            (None, Some(u)) => u.into_pyobject(py)?.into_any().unbind(),
            _ => n
                .as_f64()
                .unwrap_or(f64::NAN)
                .into_pyobject(py)?
                .into_any()
                .unbind(),
        },
        J::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        J::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(json_to_py(py, x)?)?;
            }
            l.into_any().unbind()
        }
        J::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

fn to_py<T: serde::Serialize>(py: Python<'_>, v: &T) -> PyResult<Py<PyAny>> {
    let j = serde_json::to_value(v).map_err(|e| RunError_::new_err(e.to_string()))?;
    json_to_py(py, &j)
}

/// A Python value as a TOML literal for an override (`key=value`).
fn toml_literal(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(b) = v.extract::<bool>() {
        return Ok(b.to_string());
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(i.to_string());
    }
    if let Ok(x) = v.extract::<f64>() {
        return Ok(if x.is_nan() {
            "nan".into()
        } else if x.is_infinite() {
            if x > 0.0 {
                "inf".into()
            } else {
                "-inf".into()
            }
        } else {
            format!("{x:?}")
        });
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(toml::Value::String(s).to_string());
    }
    if let Ok(table) = v.cast::<pyo3::types::PyDict>() {
        // an inline table, as `[[ground.receivers]]` entries: {name = "r", across_m = 10.0}
        let mut parts = Vec::new();
        for (k, x) in table.iter() {
            let k: String = k.extract().map_err(|_| {
                scenario_error(format!("{k}: a table's key must be a string"))
            })?;
            parts.push(format!(
                "{} = {}",
                toml::Value::String(k).to_string(),
                toml_literal(&x)?
            ));
        }
        return Ok(format!("{{{}}}", parts.join(", ")));
    }
    if let Ok(items) = v.extract::<Vec<Bound<'_, PyAny>>>() {
        let parts: PyResult<Vec<String>> = items.iter().map(toml_literal).collect();
        return Ok(format!("[{}]", parts?.join(", ")));
    }
    Err(scenario_error(format!(
        "{}: not a value a scenario key takes (a number, a string, a boolean, a table (dict) or a list of them)",
        v.repr()?
    )))
}

/// Run `work` on a thread of its own while this one, without the GIL, waits for it and
/// checks for Ctrl-C every 25 ms; on an interrupt it sets `stop`, waits for the work to
/// notice, and returns the `KeyboardInterrupt`. While waiting, the progress bar (if
/// any) shows the count the work keeps in `done`; it is cleared at the end.
fn compute<T: Send>(
    py: Python<'_>,
    stop: &AtomicBool,
    work: impl FnOnce() -> T + Send,
    bar: Option<indicatif::ProgressBar>,
    done: &AtomicUsize,
) -> PyResult<T> {
    let tick = || {
        if let Some(b) = &bar {
            b.set_position(done.load(Ordering::Relaxed) as u64);
        }
    };
    let r = std::thread::scope(|s| {
        let h = s.spawn(work);
        loop {
            py.detach(|| std::thread::sleep(Duration::from_millis(25)));
            if h.is_finished() {
                break;
            }
            tick();
            if let Err(e) = py.check_signals() {
                stop.store(true, Ordering::SeqCst);
                py.detach(|| {
                    while !h.is_finished() {
                        std::thread::sleep(Duration::from_millis(5));
                    }
                });
                let _ = h.join();
                return Err(e);
            }
        }
        h.join()
            .map_err(|_| RunError_::new_err("the computation panicked"))
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    r
}

fn progress_bar(show: bool, len: u64, message: &str) -> Option<indicatif::ProgressBar> {
    if !(show && std::io::stderr().is_terminal()) {
        return None;
    }
    let b = indicatif::ProgressBar::new(len);
    b.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {percent}% {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    b.set_message(message.to_string());
    Some(b)
}

/// A scenario: a TOML document with the command line's `--set` overrides, read and
/// checked by the same code as `trackdyn run`.
#[pyclass(module = "trackdyn._native")]
#[derive(Clone)]
struct NativeScenario {
    text: String,
    origin: String,
    sets: Vec<String>,
    base: PathBuf,
    sc: Scenario,
}

impl NativeScenario {
    fn read(text: String, origin: String, base: PathBuf, sets: Vec<String>) -> PyResult<Self> {
        let sc =
            scenario::parse(&text, &origin, &sets).map_err(|e| scenario_error(e.one_line()))?;
        Ok(NativeScenario {
            text,
            origin,
            sets,
            base,
            sc,
        })
    }
}

#[pymethods]
impl NativeScenario {
    #[staticmethod]
    fn embedded(name: &str) -> PyResult<Self> {
        let text = embedded::get(name).ok_or_else(|| {
            scenario_error(format!(
                "unknown scenario '{name}': the embedded ones are {}",
                embedded::ALL
                    .iter()
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?;
        Self::read(
            text.to_string(),
            name.to_string(),
            PathBuf::from("."),
            vec![],
        )
    }

    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| scenario_error(format!("cannot read {}: {e}", path.display())))?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::read(text, path.display().to_string(), base, vec![])
    }

    #[staticmethod]
    #[pyo3(signature = (text, name = "<toml>"))]
    fn from_toml(text: String, name: &str) -> PyResult<Self> {
        Self::read(text, name.to_string(), PathBuf::from("."), vec![])
    }

    /// Override one key, as `--set key=value` does; the scenario is checked again.
    fn set(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut sets = self.sets.clone();
        sets.push(format!("{key}={}", toml_literal(value)?));
        *self = Self::read(
            self.text.clone(),
            self.origin.clone(),
            self.base.clone(),
            sets,
        )?;
        Ok(())
    }

    /// An independent copy.
    fn copy(&self) -> Self {
        self.clone()
    }

    /// The whole scenario with every default filled in, as TOML.
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string(&self.sc).map_err(|e| RunError_::new_err(e.to_string()))
    }

    /// The whole scenario with every default filled in, as nested dicts.
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.sc)
    }

    /// Check everything `trackdyn run --check` checks; returns the warnings.
    fn check(&self) -> PyResult<Vec<String>> {
        run::check_inputs(&self.sc, Some(&self.base)).map_err(|e| run_error(&e))
    }

    #[getter]
    fn name(&self) -> String {
        self.sc.name.clone()
    }

    #[getter]
    fn origin(&self) -> String {
        self.origin.clone()
    }

    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.sets.clone()
    }

    #[getter]
    fn steps(&self) -> usize {
        self.sc.steps()
    }
}

/// Positions and values of a profile, as two numpy arrays.
type XZ<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// The results of one run, as `trackdyn run --out` writes them.
#[pyclass(module = "trackdyn._native")]
struct NativeResult {
    sc: Scenario,
    r: run::RunResult,
}

#[pymethods]
impl NativeResult {
    #[getter]
    fn maxima(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.r.maxima)
    }
    #[getter]
    fn static_state(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.r.statics)
    }
    #[getter]
    fn solver(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.r.solver)
    }
    #[getter]
    fn contact_loss(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.r.contact_loss)
    }
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.r.warnings.clone()
    }
    /// The whole summary.json, as a dict.
    fn summary(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        json_to_py(py, &trackdyn::output::summary_json(&self.sc, &self.r))
    }
    /// (column names, values as a flat array) of timeseries.csv, or None.
    fn timeseries<'py>(&self, py: Python<'py>) -> Option<(Vec<String>, Bound<'py, PyArray1<f64>>)> {
        self.r
            .timeseries
            .as_ref()
            .map(|(h, v)| (h.clone(), PyArray1::from_slice(py, v)))
    }
    /// spectra.csv as text, or None (no assessment).
    fn spectra_csv(&self) -> Option<String> {
        self.r
            .assessment
            .as_ref()
            .map(trackdyn::output::spectra_csv)
    }
    /// (column names, values as a flat array) of envelope.csv.
    fn envelope<'py>(&self, py: Python<'py>) -> (Vec<String>, Bound<'py, PyArray1<f64>>) {
        let (h, v) = trackdyn::output::envelope_table(&self.sc, &self.r);
        (h, PyArray1::from_vec(py, v))
    }
    /// (x_m, z_m) of the irregularity profile used, or None for a smooth track.
    fn irregularity<'py>(&self, py: Python<'py>) -> Option<XZ<'py>> {
        self.r.profile.as_ref().map(|(dx, z)| {
            let x: Vec<f64> = (0..z.len()).map(|i| i as f64 * dx).collect();
            (PyArray1::from_vec(py, x), PyArray1::from_slice(py, z))
        })
    }
    /// Write exactly what `trackdyn run --out DIR` writes.
    #[pyo3(signature = (dir, force = false))]
    fn write(&self, dir: PathBuf, force: bool) -> PyResult<Vec<String>> {
        trackdyn::output::prepare_dir(&dir, force).map_err(|e| match e {
            trackdyn::output::OutputError::Exists(_) => {
                PyFileExistsError::new_err(format!("{e} (write(dir, force=True))"))
            }
            e => RunError_::new_err(e.to_string()),
        })?;
        let files = trackdyn::output::write_results(&dir, &self.sc, &self.r)
            .map_err(|e| RunError_::new_err(e.to_string()))?;
        Ok(files.iter().map(|p| p.display().to_string()).collect())
    }
}

fn threads_arg(threads: &Bound<'_, PyAny>) -> PyResult<Threads> {
    if let Ok(s) = threads.extract::<String>() {
        if s == "auto" {
            return Ok(Threads::Auto);
        }
    } else if let Ok(n) = threads.extract::<i64>() {
        match n {
            1 => return Ok(Threads::One),
            2 => return Ok(Threads::Two),
            _ => {}
        }
    }
    Err(scenario_error(format!(
        "threads = {}: must be \"auto\", 1 or 2",
        threads.repr()?
    )))
}

#[pyfunction]
#[pyo3(signature = (scenario, threads, progress))]
fn run_scenario(
    py: Python<'_>,
    scenario: &NativeScenario,
    threads: &Bound<'_, PyAny>,
    progress: bool,
) -> PyResult<NativeResult> {
    let threads = threads_arg(threads)?;
    let (sc, base) = (scenario.sc.clone(), scenario.base.clone());
    // The validation's errors point at their values in the file, as on the command line.
    let src = scenario::Source {
        text: scenario.text.clone(),
        origin: scenario.origin.clone(),
        base: base.clone(),
    };
    let (errors, _) = src.validate(&sc, &scenario.sets);
    if !errors.is_empty() {
        let lines: Vec<String> = errors.iter().map(|d| d.one_line()).collect();
        return Err(scenario_error(lines.join("\n")));
    }
    run::check_inputs(&sc, Some(&base)).map_err(|e| run_error(&e))?;
    let stop = AtomicBool::new(false);
    let at = AtomicUsize::new(0);
    let bar = progress_bar(progress, sc.steps() as u64, &sc.name);
    let r = compute(
        py,
        &stop,
        || {
            run::execute_threads(
                &sc,
                &base,
                &stop,
                &mut |s, _| at.store(s, Ordering::Relaxed),
                threads,
            )
        },
        bar,
        &at,
    );
    let r = r?.map_err(|e| run_error(&e))?;
    Ok(NativeResult { sc, r })
}

/// The scenario's validation, as the command line does it: its errors point at their
/// values in the file; any error raises ScenarioError.
fn validated(scenario: &NativeScenario) -> PyResult<()> {
    let src = scenario::Source {
        text: scenario.text.clone(),
        origin: scenario.origin.clone(),
        base: scenario.base.clone(),
    };
    let (errors, _) = src.validate(&scenario.sc, &scenario.sets);
    if !errors.is_empty() {
        let lines: Vec<String> = errors.iter().map(|d| d.one_line()).collect();
        return Err(scenario_error(lines.join("\n")));
    }
    Ok(())
}

/// The track's receptances, as `trackdyn receptance` computes them: a dict with the
/// frequencies, the load positions, per load and beam the complex receptance (m/N),
/// the hand estimates and the resonances found.
#[pyfunction]
#[pyo3(signature = (scenario, at_m, band_hz, per_decade))]
fn receptance(
    py: Python<'_>,
    scenario: &NativeScenario,
    at_m: Option<f64>,
    band_hz: (f64, f64),
    per_decade: usize,
) -> PyResult<Py<PyAny>> {
    use trackdyn::commands::receptance as rc;
    validated(scenario)?;
    let (lo, hi) = band_hz;
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        return Err(scenario_error(format!(
            "band_hz = ({lo}, {hi}): must be (LOW, HIGH) in Hz with 0 < LOW < HIGH"
        )));
    }
    let opts = rc::Options {
        at_m,
        band_hz,
        per_decade,
        out: PathBuf::new(),
    };
    let sc = scenario.sc.clone();
    let a = py.detach(|| rc::analyse(&sc, &opts)).map_err(|e| match e {
        ic::CommandError::Invalid(m) => scenario_error(one_line(&m)),
        ic::CommandError::Io(m) => RunError_::new_err(m),
    })?;
    let d = PyDict::new(py);
    let f: Vec<f64> = a.frequencies.iter().map(|f| f.0).collect();
    d.set_item("frequency_hz", PyArray1::from_vec(py, f))?;
    for (j, p) in a.receptances.iter().enumerate() {
        let load = PyDict::new(py);
        load.set_item("x_m", p.x_m)?;
        for (b, (name, _)) in trackdyn::analysis::receptance::BEAMS.iter().enumerate() {
            load.set_item(*name, PyArray1::from_slice(py, &p.values[b]))?;
        }
        d.set_item(a.loads[j], load)?;
    }
    d.set_item("estimates", to_py(py, &a.estimates)?)?;
    d.set_item("resonances", to_py(py, &a.resonances)?)?;
    // Both rails (discrete fasteners): the resonances of each and its rail point
    // receptances above the fastener and at mid-span.
    let rails = PyList::empty(py);
    for r in &a.rails {
        let x = to_py(py, r)?;
        let x = x.bind(py).cast::<PyDict>()?;
        x.set_item("fastener", PyArray1::from_slice(py, &r.fastener))?;
        x.set_item("mid_span", PyArray1::from_slice(py, &r.mid_span))?;
        rails.append(x)?;
    }
    d.set_item("rails", rails)?;
    Ok(d.into_any().unbind())
}

/// The tunnel's Winkler foundation from the 3D model, as `trackdyn calibrate-foundation`
/// finds it (the same numbers): the report of calibration.json and the settlement
/// profiles along the track (z from the train's centre, mm), without files.
#[pyfunction]
#[pyo3(signature = (scenario, config_text, config_origin, sets))]
fn calibrate_foundation(
    py: Python<'_>,
    scenario: &NativeScenario,
    config_text: Option<String>,
    config_origin: String,
    sets: Vec<String>,
) -> PyResult<Py<PyAny>> {
    use trackdyn::commands::calibrate as cal;
    use trackdyn::scenario::foundation3d;
    validated(scenario)?;
    let text = config_text.unwrap_or_else(|| foundation3d::TEMPLATE.to_string());
    let file = foundation3d::parse(&text, &config_origin, &sets).map_err(|d| {
        let lines: Vec<String> = d.iter().map(|d| d.one_line()).collect();
        scenario_error(lines.join("\n"))
    })?;
    let sc = scenario.sc.clone();
    let origin = sc.name.clone();
    let a = py
        .detach(|| cal::analyse(&sc, &origin, &file, &config_origin, false))
        .map_err(|e| match e {
            ic::CommandError::Invalid(m) => scenario_error(one_line(&m)),
            ic::CommandError::Io(m) => RunError_::new_err(m),
        })?;
    let d = to_py(py, &a.report)?;
    let (p3, p2) = cal::settlement_profiles(&a);
    let prof = |p: &[(f64, f64)]| -> PyResult<Py<PyAny>> {
        let t = PyDict::new(py);
        let z: Vec<f64> = p.iter().map(|q| q.0).collect();
        let w: Vec<f64> = p.iter().map(|q| q.1).collect();
        t.set_item("z_m", PyArray1::from_vec(py, z))?;
        t.set_item("settlement_mm", PyArray1::from_vec(py, w))?;
        Ok(t.into_any().unbind())
    };
    let out = PyDict::new(py);
    out.set_item("report", d)?;
    out.set_item("profile_3d", prof(&p3)?)?;
    out.set_item("profile_2d", prof(&p2)?)?;
    Ok(out.into_any().unbind())
}

/// A random irregularity sample and its PSD check, as `trackdyn irregularity` draws it.
#[pyfunction]
#[pyo3(signature = (spectra, length_m, dx_m, seed, method, sato_a, taper_m))]
#[allow(clippy::too_many_arguments)]
fn irregularity_sample(
    py: Python<'_>,
    spectra: Vec<String>,
    length_m: f64,
    dx_m: f64,
    seed: u64,
    method: &str,
    sato_a: f64,
    taper_m: f64,
) -> PyResult<Py<PyAny>> {
    let method = match method {
        "series" => trackdyn::irregularity::Method::Series,
        "ifft" => trackdyn::irregularity::Method::Ifft,
        m => {
            return Err(scenario_error(format!(
                "method = {m:?}: must be \"series\" or \"ifft\""
            )))
        }
    };
    let o = ic::Options {
        spectra,
        sato_a,
        length_m,
        dx_m,
        seed,
        method,
        taper_m,
        out: PathBuf::new(),
    };
    let a = ic::analyse(&o).map_err(|e| match e {
        ic::CommandError::Invalid(m) => scenario_error(one_line(&m)),
        ic::CommandError::Io(m) => RunError_::new_err(m),
    })?;
    let d = PyDict::new(py);
    let n = a.sample.z_m.len();
    let x: Vec<f64> = (0..n).map(|i| i as f64 * dx_m).collect();
    d.set_item("x", PyArray1::from_vec(py, x))?;
    d.set_item("z", PyArray1::from_slice(py, &a.sample.z_m))?;
    let parts = PyDict::new(py);
    for (b, p) in a.bands.iter().zip(&a.sample.parts) {
        parts.set_item(&b.label, PyArray1::from_slice(py, p))?;
    }
    d.set_item("parts", parts)?;
    d.set_item("bands", to_py(py, &a.stats)?)?;
    d.set_item("third_octaves", to_py(py, &a.third_octaves)?)?;
    d.set_item("warnings", a.warnings.clone())?;
    Ok(d.into_any().unbind())
}

/// The messages of an error as the command line prints them, one problem a line,
/// without the `error: ` each line starts with there.
fn one_line(m: &str) -> String {
    m.lines()
        .map(|l| l.strip_prefix("error: ").unwrap_or(l))
        .collect::<Vec<_>>()
        .join("\n")
}

/// A study, as `trackdyn study` runs it; returns the study.json document as a dict.
#[pyfunction]
#[pyo3(signature = (study_spec, seeds, jobs, out, plots, resume, force, progress))]
#[allow(clippy::too_many_arguments)]
fn run_study(
    py: Python<'_>,
    study_spec: Option<String>,
    seeds: Option<usize>,
    jobs: Option<usize>,
    out: PathBuf,
    plots: bool,
    resume: bool,
    force: bool,
    progress: bool,
) -> PyResult<Py<PyAny>> {
    let (spec, dir) = study::load(study_spec.as_deref(), &[]).map_err(|e| study_error(&e))?;
    let opts = study::Options {
        out,
        seeds,
        jobs,
        resume,
        force,
        plots,
    };
    let stop = AtomicBool::new(false);
    let done = AtomicUsize::new(0);
    let bar = progress_bar(progress, 0, &spec.name);
    if let Some(b) = &bar {
        b.set_style(
            indicatif::ProgressStyle::with_template("{msg}: {pos} runs done {elapsed}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
    }
    let r = compute(
        py,
        &stop,
        || {
            study::execute(spec, &dir, &opts, &stop, &|_| {
                done.fetch_add(1, Ordering::Relaxed);
            })
        },
        bar,
        &done,
    );
    let r = r?.map_err(|e| study_error(&e))?;
    let v = serde_json::json!({
        "study": r.spec.name,
        "status": r.status,
        "seeds_per_random_case": r.seeds,
        "reference": r.spec.reference,
        "cases": r.cases,
        "design_rule": r.design_rule,
        "insertion_loss": r.insertion_loss,
        "runs": r.runs,
        "wall_time_s": r.wall_time_s,
        "files": r.files,
        "quantities": study::table::QUANTITIES,
        "design_rule_sentence": r.design_rule.as_ref().map(|d| study::table::design_rule_sentence(d, &r.spec.reference)),
    });
    json_to_py(py, &v)
}

/// A fit (`fit`) or a design (`design`), as the command runs it; returns the fit.json or
/// design.json document it wrote as a dict.
#[pyfunction]
#[pyo3(signature = (kind, file, out, jobs, plots, resume, force, progress))]
#[allow(clippy::too_many_arguments)]
fn run_search(
    py: Python<'_>,
    kind: &str,
    file: PathBuf,
    out: PathBuf,
    jobs: Option<usize>,
    plots: bool,
    resume: bool,
    force: bool,
    progress: bool,
) -> PyResult<Py<PyAny>> {
    use trackdyn::fit::{design, load_design, load_fit, search, FitError, Options};
    let err = |e: FitError| match e {
        FitError::Invalid(m) => scenario_error(one_line(&m)),
        e @ FitError::Findings(_) => scenario_error(one_line(&e.to_string())),
        e => RunError_::new_err(one_line(&e.to_string())),
    };
    let stop = AtomicBool::new(false);
    let done = AtomicUsize::new(0);
    let bar = progress_bar(progress, 0, kind);
    if let Some(b) = &bar {
        b.set_style(
            indicatif::ProgressStyle::with_template("{msg}: {pos} evaluations {elapsed}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
    }
    let tick = |_: &str| {
        done.fetch_add(1, Ordering::Relaxed);
    };
    let opts = Options {
        out: out.clone(),
        jobs,
        resume,
        force,
        plots,
    };
    let run = || -> Result<(), FitError> {
        if kind == "fit" {
            let (f, dir, _) = load_fit(&file, &[])?;
            search::execute(f, &dir, &opts, &stop, &tick).map(|_| ())
        } else {
            let (d, dir, _) = load_design(&file, &[])?;
            design::execute(d, &dir, &opts, &stop, &tick).map(|_| ())
        }
    };
    compute(py, &stop, run, bar, &done)?.map_err(err)?;
    let marker = if kind == "fit" {
        "fit.json"
    } else {
        "design.json"
    };
    let path = out.join(marker);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| RunError_::new_err(format!("{}: {e}", path.display())))?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| RunError_::new_err(format!("{}: {e}", path.display())))?;
    json_to_py(py, &v)
}

fn study_error(e: &study::StudyError) -> PyErr {
    match e {
        study::StudyError::Invalid(m) => scenario_error(one_line(m)),
        e => RunError_::new_err(one_line(&e.to_string())),
    }
}

/// The embedded reference scenarios: (name, one-line summary).
#[pyfunction]
fn scenarios() -> Vec<(String, String)> {
    embedded::ALL
        .iter()
        .map(|(n, t)| (n.to_string(), embedded::summary(t)))
        .collect()
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("RunError", py.get_type::<RunError_>())?;
    m.add("DEFAULT_SCENARIO", embedded::DEFAULT)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<NativeScenario>()?;
    m.add_class::<NativeResult>()?;
    m.add_function(wrap_pyfunction!(run_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(irregularity_sample, m)?)?;
    m.add_function(wrap_pyfunction!(receptance, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate_foundation, m)?)?;
    m.add_function(wrap_pyfunction!(run_study, m)?)?;
    m.add_function(wrap_pyfunction!(run_search, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios, m)?)?;
    Ok(())
}
