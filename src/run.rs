//! One scenario end to end: validate, build the models, static state, time
//! integration, recorders. The CLI and the tests both go through [`execute`].

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::Serialize;

pub use crate::analysis::Threads;
use crate::analysis::{AnalysisError, CoupledModel, RunConfig, Simulation};
use crate::assess;
use crate::irregularity::wheel_flat::WheelFlat;
use crate::irregularity::{self, Band, Profile, Spectrum};
use crate::record::acceleration::{AccelerationRecorder, QUANTITIES};
use crate::record::defects::{DefectRecorder, DefectWindow};
use crate::record::maxima::{ContactLoss, Envelope};
use crate::record::tunnel_force::TunnelForceRecorder;
use crate::record::{Maxima, MaximaRecorder, TimeseriesRecorder};
use crate::scenario::{
    self, IrregularitySection, SampleFrame, Scenario, Severity, SpectrumSection, SynthesisMethod,
};
use crate::track::{TrackError, TrackModel};
use crate::vehicle::{ten_dof, Consist};

pub const GRAVITY_M_S2: f64 = 9.81;

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Invalid input: exit code 2.
    #[error("{0}")]
    Invalid(String),
    #[error(transparent)]
    Track(#[from] TrackError),
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    #[error("{0}")]
    Io(String),
}

impl RunError {
    pub fn is_input(&self) -> bool {
        matches!(self, RunError::Invalid(_) | RunError::Track(_))
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct StaticSummary {
    pub wheel_load_kn: Vec<f64>,
    pub rail_displacement_mm: Vec<f64>,
    pub iterations: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct SolverSummary {
    pub dof: usize,
    pub steps: usize,
    pub time_step_s: f64,
    pub contact_iterations_mean: f64,
    pub contact_iterations_max: usize,
    pub wall_time_s: f64,
    /// Threads of the time loop: 2 if a second thread did part of any step.
    pub threads: usize,
    /// Fraction of the steps whose split track solve had its bottom part on the second
    /// thread (`--threads auto` chooses it window by window; 1 with `--threads 2`).
    pub two_thread_step_fraction: f64,
    /// Back-substitutions spent on influence columns, per step.
    pub column_solves_per_step: f64,
}

/// The vibration assessment of a run: levels of each beam at each observation point.
#[derive(Clone, Debug)]
pub struct Assessment {
    pub sampling_hz: f64,
    pub window_s: f64,
    /// Length of the assessed record (from evaluation.start_time_s to the end), s.
    pub record_s: f64,
    /// (x, quantity "rail" | "slab" | "tunnel", levels), point by point.
    pub points: Vec<(f64, &'static str, assess::Levels)>,
    pub wall_time_s: f64,
}

pub struct RunResult {
    pub maxima: Maxima,
    pub assessment: Option<Assessment>,
    pub statics: StaticSummary,
    pub solver: SolverSummary,
    pub contact_loss: ContactLoss,
    pub envelope: Envelope,
    pub node_x: Vec<f64>,
    pub timeseries: Option<(Vec<String>, Vec<f64>)>,
    pub profile: Option<(f64, Vec<f64>)>,
    pub contact_filter: Option<ContactFilterSummary>,
    /// The peak force of each defect instance (empty without `[[defects]]`).
    pub defects: Vec<crate::record::defects::DefectPeak>,
    /// The receivers in the ground (`[ground]`), if the scenario has them.
    pub receivers: Option<crate::propagation::predict::ReceiversResult>,
    /// The tunnel's foundation from the ground model (`track.foundation.ground_config`).
    pub foundation: Option<crate::propagation::foundation::FoundationReport>,
    pub warnings: Vec<String>,
}

/// Bands of a random irregularity section.
pub fn bands(spectra: &[SpectrumSection], base: &Path) -> Result<Vec<Band>, RunError> {
    let mut out = Vec::new();
    for (i, s) in spectra.iter().enumerate() {
        let (spectrum, lo, hi, label) = match s {
            SpectrumSection::GermanLow {
                min_wavelength_m,
                max_wavelength_m,
            } => (
                Spectrum::german_low(),
                *min_wavelength_m,
                *max_wavelength_m,
                "german-low",
            ),
            SpectrumSection::GermanHigh {
                min_wavelength_m,
                max_wavelength_m,
            } => (
                Spectrum::german_high(),
                *min_wavelength_m,
                *max_wavelength_m,
                "german-high",
            ),
            SpectrumSection::Sato {
                a,
                min_wavelength_m,
                max_wavelength_m,
            } => (
                Spectrum::Sato { a: *a },
                *min_wavelength_m,
                *max_wavelength_m,
                "sato",
            ),
            SpectrumSection::Table {
                file,
                min_wavelength_m,
                max_wavelength_m,
            } => (
                read_spectrum_table(&base.join(file), &format!("irregularity.spectra[{i}].file"))?,
                *min_wavelength_m,
                *max_wavelength_m,
                "table",
            ),
            SpectrumSection::OctaveTable {
                wavelengths_m,
                levels_db,
                min_wavelength_m,
                max_wavelength_m,
            } => (
                irregularity::spectra::third_octave_levels(wavelengths_m, levels_db).map_err(
                    |e| RunError::Invalid(format!("error: irregularity.spectra[{i}]: {e}")),
                )?,
                *min_wavelength_m,
                *max_wavelength_m,
                "octave-table",
            ),
            SpectrumSection::Iso3095 {
                min_wavelength_m,
                max_wavelength_m,
            } => (
                Spectrum::iso3095(),
                *min_wavelength_m,
                *max_wavelength_m,
                "iso3095",
            ),
        };
        out.push(Band {
            spectrum,
            min_wavelength_m: lo,
            max_wavelength_m: hi,
            label: label.into(),
        });
    }
    Ok(out)
}

/// A spectrum table: CSV with header `wavenumber_rad_per_m,psd_m2_per_rad_per_m` or
/// `wavelength_m,psd_m2_per_rad_per_m`.
pub fn read_spectrum_table(path: &Path, key: &str) -> Result<Spectrum, RunError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        RunError::Invalid(format!(
            "error: {key} = {:?}: cannot read: {e}",
            path.display().to_string()
        ))
    })?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let (_, header) = lines.next().ok_or_else(|| {
        RunError::Invalid(format!(
            "error: {key} = {:?}: empty file",
            path.display().to_string()
        ))
    })?;
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let by_wavelength = match cols.as_slice() {
        ["wavenumber_rad_per_m", "psd_m2_per_rad_per_m"] => false,
        ["wavelength_m", "psd_m2_per_rad_per_m"] => true,
        _ => {
            return Err(RunError::Invalid(format!(
                "error: {key} = {:?}: line 1: header must be `wavenumber_rad_per_m,psd_m2_per_rad_per_m` or `wavelength_m,psd_m2_per_rad_per_m`",
                path.display().to_string()
            )))
        }
    };
    let mut pts = Vec::new();
    for (ln, l) in lines {
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        if f.len() != 2 {
            return Err(RunError::Invalid(format!(
                "error: {key} = {:?}: line {}: expected 2 columns, found {}",
                path.display().to_string(),
                ln + 1,
                f.len()
            )));
        }
        let mut v = [0.0; 2];
        for c in 0..2 {
            v[c] = f[c]
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x > 0.0)
                .ok_or_else(|| {
                    RunError::Invalid(format!(
                        "error: {key} = {:?}: line {}, column {}: {:?} is not a positive number",
                        path.display().to_string(),
                        ln + 1,
                        c + 1,
                        f[c]
                    ))
                })?;
        }
        let o = if by_wavelength {
            2.0 * std::f64::consts::PI / v[0]
        } else {
            v[0]
        };
        pts.push((o, v[1]));
    }
    if pts.len() < 2 {
        return Err(RunError::Invalid(format!(
            "error: {key} = {:?}: needs at least 2 rows",
            path.display().to_string()
        )));
    }
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(Spectrum::Table {
        omega: pts.iter().map(|p| p.0).collect(),
        psd: pts.iter().map(|p| p.1).collect(),
    })
}

/// A profile file: CSV with header x_m,z_m, uniformly spaced x.
pub fn read_profile(path: &Path, key: &str) -> Result<Profile, RunError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| RunError::Invalid(format!("error: {key} = {name:?}: cannot read: {e}")))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    match lines.next() {
        Some((_, h)) if h.split(',').map(str::trim).collect::<Vec<_>>() == ["x_m", "z_m"] => {}
        _ => {
            return Err(RunError::Invalid(format!(
                "error: {key} = {name:?}: line 1: header must be `x_m,z_m`"
            )))
        }
    }
    let mut xs = Vec::new();
    let mut zs = Vec::new();
    for (ln, l) in lines {
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        if f.len() != 2 {
            return Err(RunError::Invalid(format!(
                "error: {key} = {name:?}: line {}: expected 2 columns (x_m,z_m), found {}",
                ln + 1,
                f.len()
            )));
        }
        let mut v = [0.0; 2];
        for c in 0..2 {
            v[c] = f[c]
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    RunError::Invalid(format!(
                        "error: {key} = {name:?}: line {}, column {}: {:?} is not a finite number",
                        ln + 1,
                        c + 1,
                        f[c]
                    ))
                })?;
        }
        xs.push(v[0]);
        zs.push(v[1]);
    }
    if xs.len() < 2 {
        return Err(RunError::Invalid(format!(
            "error: {key} = {name:?}: needs at least 2 rows"
        )));
    }
    let dx = (xs[xs.len() - 1] - xs[0]) / (xs.len() - 1) as f64;
    if dx <= 0.0 {
        return Err(RunError::Invalid(format!(
            "error: {key} = {name:?}: x_m must increase"
        )));
    }
    for i in 1..xs.len() {
        if ((xs[i] - xs[i - 1]) - dx).abs() > 1e-6 * dx.max(1e-3) {
            return Err(RunError::Invalid(format!(
                "error: {key} = {name:?}: line {}: x_m must be uniformly spaced ({dx} m)",
                i + 2
            )));
        }
    }
    Ok(Profile::Sampled {
        x0_m: xs[0],
        dx_m: dx,
        z_m: zs,
    })
}

/// The profile with the scenario's discrete defects added (`[[defects]]`): a sampled
/// profile gets them on its own samples; a smooth or harmonic one becomes samples at
/// 1.25 mm over the track first (8 to the 0.01 m wave, as the random profiles).
pub fn with_defects(sc: &Scenario, p: Profile) -> Profile {
    let defects: Vec<_> = sc.defect_instances().into_iter().map(|(_, d)| d).collect();
    if defects.is_empty() {
        return p;
    }
    let (x0, dx, mut z) = match p {
        Profile::Sampled { x0_m, dx_m, z_m } => (x0_m, dx_m, z_m),
        other => {
            let dx = 0.00125;
            let n = (sc.track.length_m / dx).round() as usize + 1;
            (0.0, dx, (0..n).map(|i| other.eval(i as f64 * dx)).collect())
        }
    };
    irregularity::defects::add_to_samples(&defects, x0, dx, &mut z);
    Profile::Sampled {
        x0_m: x0,
        dx_m: dx,
        z_m: z,
    }
}

/// Resolve the scenario's irregularity into a profile over the track.
pub fn build_profile(sc: &Scenario, base: &Path) -> Result<Profile, RunError> {
    Ok(match &sc.irregularity {
        IrregularitySection::None => Profile::Smooth,
        IrregularitySection::Harmonic {
            amplitude_mm,
            wavelength_m,
        } => Profile::Harmonic {
            amplitude_m: amplitude_mm * 1e-3,
            wavelength_m: *wavelength_m,
            phase_rad: 0.0,
        },
        IrregularitySection::Profile { file } => {
            read_profile(&base.join(file), "irregularity.file")?
        }
        IrregularitySection::Random { .. } => {
            let (_, s) = random_sample(sc, base)?.expect("a random irregularity");
            Profile::Sampled {
                x0_m: 0.0,
                dx_m: s.dx_m,
                z_m: s.z_m,
            }
        }
    })
}

/// The bands and the sample of a scenario's random irregularity over its track (None
/// for any other irregularity): what a run uses, and what the study plots redraw.
pub fn random_sample(
    sc: &Scenario,
    base: &Path,
) -> Result<Option<(Vec<Band>, irregularity::Sample)>, RunError> {
    let IrregularitySection::Random {
        spectra,
        seed,
        method,
        sample_spacing_m,
        taper_m,
        frame,
    } = &sc.irregularity
    else {
        return Ok(None);
    };
    let b = bands(spectra, base)?;
    let spec = irregularity::SampleSpec {
        length_m: sc.track.length_m,
        dx_m: *sample_spacing_m,
        seed: *seed,
        method: match method {
            SynthesisMethod::Series => irregularity::Method::Series,
            SynthesisMethod::Ifft => irregularity::Method::Ifft,
        },
        taper_m: *taper_m,
        frame: match frame {
            SampleFrame::Model => irregularity::Frame::Model,
            SampleFrame::Track => irregularity::Frame::Track,
        },
    };
    let s = irregularity::generate(&b, &spec);
    Ok(Some((b, s)))
}

/// Validate: errors become one `RunError::Invalid` with every line; warnings are returned.
pub fn check(sc: &Scenario) -> Result<Vec<String>, RunError> {
    check_inputs(sc, None)
}

/// Validate the scenario and, with `base`, read the files it names (profile, spectrum
/// tables) the way the run will, so that every problem, in the scenario or in its
/// files, is reported at once and before anything is allocated or written.
pub fn check_inputs(sc: &Scenario, base: Option<&Path>) -> Result<Vec<String>, RunError> {
    let f = scenario::validate(sc);
    let mut errors: Vec<String> = f
        .iter()
        .filter(|x| x.severity == Severity::Error)
        .map(|x| x.to_string())
        .collect();
    if let Some(base) = base {
        match &sc.irregularity {
            IrregularitySection::Profile { file } if !file.is_empty() => {
                if let Err(e) = read_profile(&base.join(file), "irregularity.file") {
                    errors.push(e.to_string());
                }
            }
            IrregularitySection::Random { spectra, .. } => {
                for (i, s) in spectra.iter().enumerate() {
                    if let SpectrumSection::Table { file, .. } = s {
                        let key = format!("irregularity.spectra[{i}].file");
                        if let Err(e) = read_spectrum_table(&base.join(file), &key) {
                            errors.push(e.to_string());
                        }
                    }
                }
            }
            _ => {}
        }
        errors.extend(crate::propagation::predict::check(sc, base));
        errors.extend(crate::propagation::foundation::check(sc, base));
    }
    if !errors.is_empty() {
        return Err(RunError::Invalid(errors.join("\n")));
    }
    Ok(f.iter()
        .filter(|x| x.severity == Severity::Warning)
        .map(|x| x.to_string())
        .collect())
}

pub fn consist(sc: &Scenario) -> Consist {
    Consist {
        vehicle: ten_dof(&sc.vehicle_params(), GRAVITY_M_S2),
        count: sc.consist.vehicles,
        spacing_m: sc.consist.car_length_m,
    }
}

/// The assembled models of a scenario: track, consist and irregularity profile. The
/// coupled model and the run configuration borrow from it ([`Prepared::model`],
/// [`Prepared::config`]); `execute`, the benchmarks and the tests all build through it.
pub struct Prepared {
    pub track: TrackModel,
    pub consist: Consist,
    /// The irregularity the wheels meet: the rail's, through the contact filter if the
    /// scenario has one.
    pub profile: Profile,
    /// The rail's irregularity as the scenario gives it, where the contact filter
    /// changes it (None: `profile` is the rail's). `irregularity.csv` holds the rail's.
    pub rail_profile: Option<Profile>,
    pub contact_filter: Option<ContactFilterSummary>,
    /// The flats on the wheels (`[[defects]]` of kind wheel-flat).
    pub wheel_flats: Vec<WheelFlat>,
}

/// The contact filter of a run (summary.json `contact_filter`).
#[derive(Clone, Debug, Serialize)]
pub struct ContactFilterSummary {
    pub model: crate::scenario::ContactFilterKind,
    pub patch_length_mm: f64,
    /// "hertz" (the Hertz ellipse at the static wheel load) or "given".
    pub patch_length_from: &'static str,
    pub static_wheel_load_kn: f64,
}

/// The contact filter of a scenario, if it has one, and its summary.
pub fn contact_filter(
    sc: &Scenario,
    consist: &Consist,
) -> Option<(
    irregularity::contact_filter::ContactFilter,
    ContactFilterSummary,
)> {
    use crate::scenario::ContactFilterKind;
    use irregularity::contact_filter::ContactFilter;
    let c = &sc.contact;
    if c.filter == ContactFilterKind::None {
        return None;
    }
    let load = crate::analysis::mean_wheel_load(consist);
    let (half, from) = match c.patch_length_mm {
        Some(l) => (0.5e-3 * l, "given"),
        None => (
            crate::contact::contact_patch(
                load,
                c.wheel_radius_m,
                c.wheel_transverse_radius_m,
                c.rail_transverse_radius_m,
            )
            .0,
            "hertz",
        ),
    };
    let f = match c.filter {
        ContactFilterKind::None => return None,
        ContactFilterKind::Averaging => ContactFilter::Averaging {
            half_length_m: half,
        },
        ContactFilterKind::Remington => ContactFilter::Remington {
            half_length_m: half,
        },
    };
    Some((
        f,
        ContactFilterSummary {
            model: c.filter,
            patch_length_mm: 2e3 * half,
            patch_length_from: from,
            static_wheel_load_kn: load / 1e3,
        },
    ))
}

impl Prepared {
    /// Build the models (no validation: call [`check`] first for user input).
    pub fn new(sc: &Scenario, base: &Path) -> Result<Self, RunError> {
        let consist = consist(sc);
        let rail_profile = with_defects(sc, build_profile(sc, base)?);
        let (profile, rail_profile, summary) = match contact_filter(sc, &consist) {
            Some((f, s)) => (f.apply(&rail_profile), Some(rail_profile), Some(s)),
            None => (rail_profile, None, None),
        };
        Ok(Prepared {
            profile,
            rail_profile,
            contact_filter: summary,
            track: TrackModel::build(&sc.track_spec())?,
            consist,
            wheel_flats: sc.wheel_flats().into_iter().map(|(_, f)| f).collect(),
        })
    }

    pub fn model(&self, sc: &Scenario) -> CoupledModel<'_> {
        CoupledModel {
            track: &self.track,
            consist: &self.consist,
            hertz: sc.hertz(),
            profile: &self.profile,
            wheel_flats: &self.wheel_flats,
            speed_m_s: sc.speed_m_s(),
            lead_start_m: sc.run.start_position_m,
        }
    }

    pub fn config(sc: &Scenario) -> RunConfig {
        RunConfig {
            dt: sc.run.time_step_s,
            steps: sc.steps(),
            contact_tolerance: sc.run.contact_tolerance,
            contact_max_iterations: sc.run.contact_max_iterations,
            static_tolerance: sc.run.static_tolerance,
        }
    }
}

/// Run a scenario on one thread. `stop` is polled every step; `progress(step, steps)`
/// is called now and then.
pub fn execute(
    sc: &Scenario,
    base: &Path,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<RunResult, RunError> {
    execute_threads(sc, base, stop, progress, Threads::One)
}

/// `execute` with the time loop's threads chosen by `threads`; the numbers do not
/// depend on them.
pub fn execute_threads(
    sc: &Scenario,
    base: &Path,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(usize, usize),
    threads: Threads,
) -> Result<RunResult, RunError> {
    let mut warnings = check(sc)?;
    warnings.extend(crate::propagation::tunnel::warnings(sc, base));
    let t0 = Instant::now();
    // The tunnel's foundation from the ground model (cached; solved here if not yet).
    let resolved;
    let sc =
        if sc.track.foundation.ground_config.is_some() && sc.track.foundation.resolved.is_none() {
            let mut s = sc.clone();
            crate::propagation::foundation::resolve(&mut s, base, false).map_err(ground_error)?;
            resolved = s;
            &resolved
        } else {
            sc
        };
    let foundation = crate::propagation::foundation::report(sc);
    let prep = Prepared::new(sc, base)?;
    let (track, consist) = (&prep.track, &prep.consist);
    let model = prep.model(sc);
    let cfg = Prepared::config(sc);
    let steps = cfg.steps;
    let st = model.static_state(cfg.static_tolerance)?;
    let mut sim = Simulation::new(&model, cfg, &st)?;
    let mut maxima = MaximaRecorder::new(
        track,
        consist,
        (sc.evaluation.window_start_m, sc.evaluation.window_end_m),
        cfg.dt,
    )
    .with_start_time(sc.evaluation.start_time_s);
    let mut ts = if sc.output.timeseries {
        let mut t = TimeseriesRecorder::new(
            track,
            consist,
            &sc.output.observation_points_m,
            sc.output.timeseries_every_steps,
        );
        // Reserved here, so that the time loop allocates nothing.
        let samples = steps / sc.output.timeseries_every_steps.max(1) + 1;
        t.rows.reserve(t.ncol() * samples);
        Some(t)
    } else {
        None
    };
    let mut acc = (sc.assessment.bands && !sc.output.observation_points_m.is_empty()).then(|| {
        AccelerationRecorder::new(
            track,
            &sc.output.observation_points_m,
            sc.output.timeseries_every_steps,
            sc.evaluation.start_time_s,
            steps,
        )
    });
    let ground = crate::propagation::predict::setup(sc, base)
        .map_err(|e| RunError::Invalid(e.join("\n")))?;
    let mut source = ground.as_ref().map(|g| {
        TunnelForceRecorder::new(
            track,
            (sc.evaluation.window_start_m, sc.evaluation.window_end_m),
            sc.evaluation.start_time_s,
            g.steps_per_sample(cfg.dt),
            cfg.dt,
            steps,
        )
    });
    let windows = defect_windows(sc, consist);
    let mut defects = (!windows.is_empty()).then(|| {
        let wheels = consist.count * consist.vehicle.wheels.len();
        DefectRecorder::new(windows, wheels, sc.speed_m_s() * cfg.dt)
    });
    {
        let mut both = Both {
            m: &mut maxima,
            t: ts.as_mut(),
            a: acc.as_mut(),
            d: defects.as_mut(),
            g: source.as_mut(),
        };
        sim.run_threads(threads, &mut both, stop, &mut |s| progress(s, steps))?;
    }
    maxima.finish_loss();
    // A record of fewer than two samples (a start time at the very end) has no levels.
    let assessment = match &acc {
        Some(rec) if rec.samples() >= 2 => Some(assess_run(sc, rec)?),
        _ => None,
    };
    let receivers = match (ground, source) {
        (Some(g), Some(rec)) => Some(predict_receivers(sc, &g, rec, cfg.dt)?),
        _ => None,
    };
    let wall = t0.elapsed().as_secs_f64();
    let solver = solver_summary(track, consist, &sim, steps, cfg.dt, wall);
    let statics = StaticSummary {
        wheel_load_kn: st.wheel_load_n.iter().map(|p| p / 1e3).collect(),
        rail_displacement_mm: st.rail_displacement_m.iter().map(|w| w * 1e3).collect(),
        iterations: st.iterations,
    };
    let prof = match prep.rail_profile.as_ref().unwrap_or(&prep.profile) {
        Profile::Sampled { dx_m, z_m, x0_m } if *x0_m == 0.0 => Some((*dx_m, z_m.clone())),
        _ => None,
    };
    Ok(RunResult {
        maxima: maxima.maxima(),
        assessment,
        statics,
        solver,
        contact_loss: maxima.loss.clone(),
        envelope: maxima.envelope().clone(),
        node_x: track.node_x.clone(),
        timeseries: ts.map(|t| (t.header.clone(), t.rows)),
        profile: prof,
        contact_filter: prep.contact_filter.clone(),
        defects: defects.map(|d| d.peaks()).unwrap_or_default(),
        receivers,
        foundation,
        warnings,
    })
}

/// The recorders a run attaches, observing every step together.
struct Both<'a, 'b> {
    m: &'a mut MaximaRecorder<'b>,
    t: Option<&'a mut TimeseriesRecorder<'b>>,
    a: Option<&'a mut AccelerationRecorder<'b>>,
    d: Option<&'a mut DefectRecorder>,
    g: Option<&'a mut TunnelForceRecorder<'b>>,
}
impl crate::analysis::Observer for Both<'_, '_> {
    fn observe(&mut self, s: &crate::analysis::StepView<'_>) {
        self.m.observe(s);
        if let Some(t) = self.t.as_mut() {
            t.observe(s);
        }
        if let Some(a) = self.a.as_mut() {
            a.observe(s);
        }
        if let Some(d) = self.d.as_mut() {
            d.observe(s);
        }
        if let Some(g) = self.g.as_mut() {
            g.observe(s);
        }
    }
    fn hand_over_nodes(&mut self, first: usize) -> Option<Box<dyn crate::analysis::NodeObserver>> {
        self.m.hand_over_nodes(first)
    }
    fn take_back_nodes(&mut self, part: Box<dyn crate::analysis::NodeObserver>) {
        self.m.take_back_nodes(part)
    }
}

/// The receivers' prediction from the tunnel's node forces a run recorded.
fn predict_receivers(
    sc: &Scenario,
    g: &crate::propagation::predict::Setup,
    rec: TunnelForceRecorder<'_>,
    dt: f64,
) -> Result<crate::propagation::predict::ReceiversResult, RunError> {
    let every = rec.every();
    let node_along_m = rec.node_along_m();
    let node_length_m = rec.node_length_m();
    let record = crate::propagation::path::SourceRecord {
        sampling_hz: 1.0 / (every as f64 * dt),
        node_along_m,
        node_length_m,
        forces_n: rec.into_forces(),
        averaging_s: if every > 1 { every as f64 * dt } else { 0.0 },
    };
    crate::propagation::predict::predict(sc, g, &record, false).map_err(ground_error)
}

/// What the time loop cost: its size, contact iterations, threads and wall time.
fn solver_summary(
    track: &TrackModel,
    consist: &Consist,
    sim: &Simulation<'_>,
    steps: usize,
    dt: f64,
    wall: f64,
) -> SolverSummary {
    SolverSummary {
        dof: track.ndof() + consist.count * consist.vehicle.ndof(),
        steps,
        time_step_s: dt,
        contact_iterations_mean: sim.iterations_total as f64 / steps.max(1) as f64,
        contact_iterations_max: sim.iterations_max,
        wall_time_s: wall,
        threads: if sim.two_thread_steps > 0 { 2 } else { 1 },
        two_thread_step_fraction: sim.two_thread_steps as f64 / steps.max(1) as f64,
        column_solves_per_step: sim.column_solves as f64 / steps.max(1) as f64,
    }
}

fn ground_error(e: crate::propagation::GroundRunError) -> RunError {
    match e {
        crate::propagation::GroundRunError::Invalid(s) => RunError::Invalid(s),
        crate::propagation::GroundRunError::Io(s) => RunError::Io(s),
    }
}

/// Where each defect's force is recorded: every instance of every rail defect, and
/// every meeting of every wheel flat with the rail inside the evaluation window, from
/// the flat's first edge to its next meeting.
fn defect_windows(sc: &Scenario, consist: &Consist) -> Vec<DefectWindow> {
    let mut out: Vec<DefectWindow> = sc
        .defect_instances()
        .into_iter()
        .map(|(i, d)| {
            DefectWindow::rail(i, sc.defects[i].kind(), d.position_m(), d.half_extent_m())
        })
        .collect();
    let (w0, w1) = (sc.evaluation.window_start_m, sc.evaluation.window_end_m);
    let offsets = consist.wheel_offsets();
    for (i, f) in sc.wheel_flats() {
        let (h, p) = (0.5 * f.length_m, f.period_m());
        // From where the wheel starts, if that is inside the window.
        let start = sc.run.start_position_m + offsets.get(f.wheel).map_or(0.0, |o| o.2);
        for x in f.meetings_m(w0.max(start) + h, w1) {
            out.push(DefectWindow {
                defect: i,
                kind: sc.defects[i].kind(),
                position_m: x,
                from_m: x - h,
                to_m: x - h + p,
                wheel: Some(f.wheel),
            });
        }
    }
    out
}

/// The assessment of the recorded accelerations (validation has checked the bands
/// and the window, so an error here is one validation missed: reported as input).
fn assess_run(sc: &Scenario, rec: &AccelerationRecorder<'_>) -> Result<Assessment, RunError> {
    let t0 = Instant::now();
    let fs = sc.output_sampling_hz();
    let record_s = rec.samples() as f64 / fs;
    let mut settings = sc.assessment_settings(record_s);
    // Validation held the window to the run's duration after the start time; the
    // samples of that time can fall one short of it.
    settings.window_s = settings.window_s.min(record_s);
    let mut points = Vec::new();
    for (p, &x) in sc.output.observation_points_m.iter().enumerate() {
        for (q, (name, _)) in QUANTITIES.iter().enumerate() {
            let series = rec.series(p, q);
            let levels = assess::assess(&series, crate::units::FrequencyHz(fs), &settings)
                .map_err(|e| RunError::Invalid(format!("error: assessment: {e}")))?;
            points.push((x, *name, levels));
        }
    }
    Ok(Assessment {
        sampling_hz: fs,
        window_s: settings.window_s,
        record_s,
        points,
        wall_time_s: t0.elapsed().as_secs_f64(),
    })
}

/// The default reference scenario as a running simulation with no step limit, handed to
/// `f`: the common set-up of the step benchmark and the cost examples. Panics on
/// failure (benchmark use only).
#[doc(hidden)]
pub fn with_reference_simulation<R>(f: impl FnOnce(&mut Simulation<'_>) -> R) -> R {
    with_simulation(&[], f)
}

/// The same with overrides (`key=value`) of the reference scenario, for benchmarks of
/// its variants (for example the Timoshenko rail).
pub fn with_simulation<R>(sets: &[String], f: impl FnOnce(&mut Simulation<'_>) -> R) -> R {
    let (sc, base) = crate::scenario::load(None, sets).expect("default scenario");
    let prep = Prepared::new(&sc, &base).expect("models");
    let model = prep.model(&sc);
    let cfg = RunConfig {
        steps: usize::MAX,
        ..Prepared::config(&sc)
    };
    let st = model.static_state(cfg.static_tolerance).expect("static");
    let mut sim = Simulation::new(&model, cfg, &st).expect("sim");
    f(&mut sim)
}
