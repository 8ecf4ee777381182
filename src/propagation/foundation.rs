//! A scenario's tunnel foundation from the 2.5D ground model: `track.foundation.ground_config`
//! names a ground file, whose spring and dashpot fitted to the tunnel's impedance over
//! `impedance.fit_lowest_hz`-`fit_highest_hz` (`propagation::impedance`, the fit of
//! `trackdyn ground impedance`) stand in for `stiffness_n_per_m2` and
//! `damping_n_s_per_m2`, so that the time-domain tunnel sees the soil's radiation
//! damping. The fit is solved once and cached by its inputs beside the receivers'
//! transfer functions (`ground.cache_dir`): a second run, or every case of a study,
//! reads it back.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::cache::{self, cache_dir};
use super::impedance::{fit, fit_frequencies, solve_frequency, Fit};
use super::solve::solve_in_parallel;
use super::GroundRunError;
use crate::scenario::ground::{self as groundfile, GroundFile};
use crate::scenario::{ResolvedFoundation, Scenario};

const KEY: &str = "track.foundation.ground_config";

/// What the scenario's foundation came from, as summary.json reports it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FoundationReport {
    pub ground_config: String,
    pub fit: Fit,
    pub cache_file: String,
    pub from_cache: bool,
    pub wall_s: f64,
}

/// The ground file the scenario names and its path, read and checked (a tunnel, a fit
/// band that holds a frequency); None without the key.
pub fn read(sc: &Scenario, base: &Path) -> Result<Option<(GroundFile, PathBuf)>, String> {
    let Some(config) = &sc.track.foundation.ground_config else {
        return Ok(None);
    };
    let path = base.join(config);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        format!(
            "error: {KEY} = {config:?}: cannot read {}: {e}",
            path.display()
        )
    })?;
    let file = groundfile::parse(&text, &path.display().to_string(), &[]).map_err(|d| {
        format!(
            "error: {KEY} = {config:?}: the ground model's file is not valid:\n{}",
            crate::scenario::diagnostic::render_all(&d)
        )
    })?;
    fit_frequencies(&file, &format!("{KEY} = {config:?}: ")).map_err(|e| e.to_string())?;
    Ok(Some((file, path)))
}

/// The problems of `track.foundation.ground_config`, as `run::check_inputs` reports
/// them.
pub fn check(sc: &Scenario, base: &Path) -> Vec<String> {
    read(sc, base).err().into_iter().collect()
}

#[derive(Serialize)]
struct Key<'a> {
    format: u32,
    trackdyn_version: &'static str,
    impedance_fit: &'a GroundFile,
}

/// The ground file with what the fit does not depend on (the receivers' names and
/// places along the track, the output, the low frequencies and the calibration) set to
/// their defaults, and the cache file and key for it. The receivers' distances across
/// and depths stay, as the source's offset: they set the domain, and so the mesh.
fn cache_file(file: &GroundFile, dir: &Path) -> (PathBuf, String) {
    let mut f = file.clone();
    for r in f.receivers.iter_mut() {
        r.name = String::new();
        r.along_m = 0.0;
    }
    f.output = GroundFile::default().output;
    f.impedance.static_limit_hz = vec![];
    f.impedance.calibration_json = None;
    let key = serde_json::to_string(&Key {
        format: 1,
        trackdyn_version: env!("CARGO_PKG_VERSION"),
        impedance_fit: &f,
    })
    .expect("the key serialises");
    (cache::file(dir, "tunnel-foundation", &key), key)
}

/// The fitted spring and dashpot of a ground file: from the cache in `dir`, or solved
/// at the fit band's frequencies (the rigid ring only) and then cached.
pub fn fitted(
    file: &GroundFile,
    dir: &Path,
    progress: bool,
) -> Result<(Fit, String, bool), GroundRunError> {
    let (path, key) = cache_file(file, dir);
    let name = path.display().to_string();
    if let Some(fit) = cache::read::<Fit>(&path, &key) {
        return Ok((fit, name, true));
    }
    let in_band = fit_frequencies(file, "")?;
    let solved = solve_in_parallel(
        file,
        &in_band,
        progress,
        "tunnel foundation from the ground model",
        |i, budget| solve_frequency(file, in_band[i], false, false, budget),
    )?;
    let fit = cache::write(&path, &key, &fit(file, &solved, &in_band))?;
    Ok((fit, name, false))
}

/// The report of a scenario's resolved foundation; None when it has none.
pub fn report(sc: &Scenario) -> Option<FoundationReport> {
    let r = sc.track.foundation.resolved.as_ref()?;
    Some(serde_json::from_value(r.report.clone()).expect("a report that resolve made"))
}

/// Put the ground model's foundation into the scenario (`track.foundation.resolved`,
/// which `Scenario::track_spec` uses): None when the scenario does not ask for it. A
/// scenario resolved already is left as it is.
pub fn resolve(
    sc: &mut Scenario,
    base: &Path,
    progress: bool,
) -> Result<Option<FoundationReport>, GroundRunError> {
    if sc.track.foundation.resolved.is_some() {
        return Ok(report(sc));
    }
    let t0 = std::time::Instant::now();
    let Some((file, _)) = read(sc, base).map_err(GroundRunError::Invalid)? else {
        return Ok(None);
    };
    let dir = cache_dir(
        sc.ground
            .cache_dir
            .as_ref()
            .map(|d| base.join(d))
            .as_deref(),
    );
    let (fit, cache_file, from_cache) = fitted(&file, &dir, progress)?;
    let report = FoundationReport {
        ground_config: sc
            .track
            .foundation
            .ground_config
            .clone()
            .expect("read found it"),
        fit,
        cache_file,
        from_cache,
        wall_s: t0.elapsed().as_secs_f64(),
    };
    sc.track.foundation.resolved = Some(ResolvedFoundation {
        stiffness_n_per_m2: report.fit.stiffness_n_per_m2,
        damping_n_s_per_m2: report.fit.damping_n_s_per_m2,
        report: serde_json::to_value(&report).expect("the report serialises"),
    });
    Ok(Some(report))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cache tells apart what changes the fit (a receiver farther across widens
    /// the domain; the soil) and not what does not (names, places along, output).
    #[test]
    fn the_cache_key_holds_what_the_fit_depends_on() {
        let dir = Path::new("/nowhere");
        let base = GroundFile::default();
        let key = |f: &GroundFile| cache_file(f, dir).0;
        let mut renamed = base.clone();
        renamed.receivers[0].name = "elsewhere".into();
        renamed.receivers[0].along_m = 12.0;
        renamed.output.max_memory_gib = Some(3.0);
        renamed.impedance.static_limit_hz = vec![0.5];
        assert_eq!(key(&base), key(&renamed));
        let mut farther = base.clone();
        farther.receivers[0].across_m = 80.0;
        assert_ne!(key(&base), key(&farther));
        let mut softer = base.clone();
        softer.soil.halfspace.youngs_modulus_mpa = 30.0;
        assert_ne!(key(&base), key(&softer));
        let mut band = base.clone();
        band.impedance.fit_lowest_hz = 10.0;
        assert_ne!(key(&base), key(&band));
    }
}
