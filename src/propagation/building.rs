//! A building's correction per one-third-octave band, given by the user (no defaults
//! are invented): the coupling loss from the ground to the foundation and the
//! amplification of the floors, as a CSV `band_hz,coupling_loss_db,floor_amplification_db`
//! with a row for every band of the prediction.

use std::path::Path;

use crate::assess::bands::Band;

/// The correction of each band, dB (floor amplification less coupling loss), in the
/// order of `bands`. Errors name the file, the line and the value.
pub fn read(path: &Path, key: &str, bands: &[Band]) -> Result<Vec<f64>, String> {
    let name = path.display().to_string();
    let e = |m: String| format!("error: {key} = {name:?}: {m}");
    let text = std::fs::read_to_string(path).map_err(|err| e(format!("cannot read: {err}")))?;
    let mut rows = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let header = ["band_hz", "coupling_loss_db", "floor_amplification_db"];
    match rows.next() {
        Some((_, h)) if h.split(',').map(str::trim).eq(header) => {}
        Some((ln, _)) => {
            return Err(e(format!(
                "line {}: the header must be `{}`",
                ln + 1,
                header.join(",")
            )))
        }
        None => return Err(e("is empty".into())),
    }
    let mut got: Vec<Option<f64>> = vec![None; bands.len()];
    for (ln, l) in rows {
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        if f.len() != 3 {
            return Err(e(format!(
                "line {}: expected 3 columns ({}), found {}",
                ln + 1,
                header.join(","),
                f.len()
            )));
        }
        let mut v = [0.0; 3];
        for c in 0..3 {
            v[c] = f[c]
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    e(format!(
                        "line {}, column {} ({}): {:?} is not a number",
                        ln + 1,
                        c + 1,
                        header[c],
                        f[c]
                    ))
                })?;
        }
        let Some(b) = bands.iter().position(|b| {
            (v[0] / b.nominal_hz() - 1.0).abs() < 0.02 || (v[0] / b.centre.0 - 1.0).abs() < 0.02
        }) else {
            // a band the prediction does not cover: allowed, unused
            continue;
        };
        if got[b].is_some() {
            return Err(e(format!(
                "line {}: band {} Hz is given twice",
                ln + 1,
                bands[b].nominal_hz()
            )));
        }
        got[b] = Some(v[2] - v[1]);
    }
    let missing: Vec<String> = bands
        .iter()
        .zip(&got)
        .filter(|(_, g)| g.is_none())
        .map(|(b, _)| format!("{}", b.nominal_hz()))
        .collect();
    if !missing.is_empty() {
        return Err(e(format!(
            "has no row for the bands {} Hz; it needs one for every band of the ground model ({} to {} Hz)",
            missing.join(", "),
            bands[0].nominal_hz(),
            bands[bands.len() - 1].nominal_hz()
        )));
    }
    Ok(got.into_iter().map(|g| g.unwrap_or(0.0)).collect())
}
