//! `trackdyn irregularity`: draw a random profile from a sum of spectra, write it with
//! its PSD estimate against the target, plot both, and compare the standard deviation of
//! each band with the integral of its spectrum.

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::irregularity::check::{self, BandStat, ThirdOctave};
use crate::irregularity::spectra::{Band, Spectrum};
use crate::irregularity::{generate, Frame, Method, SampleSpec};
use crate::output::write_atomic;
use crate::plot;

#[derive(Clone, Debug)]
pub struct Options {
    /// Items like `german-low`, `sato:0.01-1`, `table=FILE:0.5-50`.
    pub spectra: Vec<String>,
    pub sato_a: f64,
    pub length_m: f64,
    pub dx_m: f64,
    pub seed: u64,
    pub method: Method,
    pub taper_m: f64,
    pub out: PathBuf,
}

#[derive(Debug)]
pub struct Report {
    pub points: usize,
    pub generation_s: f64,
    pub bands: Vec<BandStat>,
    pub third_octaves: Vec<ThirdOctave>,
    pub files: Vec<PathBuf>,
    pub warnings: Vec<String>,
}

#[derive(Debug, thiserror::Error)]
pub enum CommandError {
    /// Bad options: exit code 2.
    #[error("{0}")]
    Invalid(String),
    /// Writing failed: exit code 1.
    #[error("{0}")]
    Io(String),
}

fn invalid(key: &str, value: impl std::fmt::Display, allowed: &str) -> CommandError {
    CommandError::Invalid(format!("error: {key} = {value}: {allowed}"))
}

/// Parse one `--spectrum` item into a band.
pub fn parse_band(item: &str, sato_a: f64) -> Result<Band, CommandError> {
    let (name, range) = match item.rsplit_once(':') {
        Some((n, r)) if r.contains('-') && !n.is_empty() => (n, Some(r)),
        _ => (item, None),
    };
    let (spectrum, lo, hi, label) = if let Some(file) = name.strip_prefix("table=") {
        let s = crate::run::read_spectrum_table(Path::new(file), "--spectrum table")
            .map_err(|e| CommandError::Invalid(e.to_string()))?;
        if range.is_none() {
            return Err(invalid(
                "--spectrum",
                item,
                "a table needs its wavelength band, e.g. table=my.csv:0.5-50",
            ));
        }
        (s, 0.0, 0.0, "table")
    } else {
        match name {
            "german-low" => (Spectrum::german_low(), 1.0, 80.0, "german-low"),
            "german-high" => (Spectrum::german_high(), 1.0, 80.0, "german-high"),
            "sato" => (Spectrum::Sato { a: sato_a }, 0.01, 1.0, "sato"),
            "iso3095" => (Spectrum::iso3095(), 0.01, 1.0, "iso3095"),
            _ => {
                return Err(invalid(
                    "--spectrum",
                    item,
                    "allowed: german-low, german-high, sato, iso3095, table=FILE:MIN-MAX, each optionally with :MIN-MAX wavelengths in m",
                ))
            }
        }
    };
    let (lo, hi) = match range {
        None => (lo, hi),
        Some(r) => {
            let (a, b) = r.split_once('-').unwrap_or((r, ""));
            let pa = a.trim().parse::<f64>();
            let pb = b.trim().parse::<f64>();
            match (pa, pb) {
                (Ok(a), Ok(b)) if a.is_finite() && b.is_finite() && a > 0.0 && b > a => (a, b),
                _ => {
                    return Err(invalid(
                        "--spectrum",
                        item,
                        "the band must be MIN-MAX wavelengths in m with 0 < MIN < MAX, e.g. sato:0.01-1",
                    ))
                }
            }
        }
    };
    Ok(Band {
        spectrum,
        min_wavelength_m: lo,
        max_wavelength_m: hi,
        label: label.into(),
    })
}

pub fn validate(o: &Options, bands: &[Band]) -> Result<Vec<String>, CommandError> {
    let mut errs = Vec::new();
    let mut warns = Vec::new();
    if !(o.length_m.is_finite() && o.length_m > 0.0) {
        errs.push(format!(
            "error: --length = {}: must be a positive length in m",
            o.length_m
        ));
    }
    if !(o.dx_m.is_finite() && o.dx_m > 0.0) {
        errs.push(format!(
            "error: --dx = {}: must be a positive spacing in m",
            o.dx_m
        ));
    }
    if !(o.sato_a.is_finite() && o.sato_a > 0.0) {
        errs.push(format!(
            "error: --sato-a = {}: must be positive (m rad)",
            o.sato_a
        ));
    } else if !(4.15e-8..=5.0e-7).contains(&o.sato_a) {
        warns.push(format!(
            "warning: --sato-a = {}: outside the published range 4.15e-8 to 5.0e-7 m rad",
            o.sato_a
        ));
    }
    if !(o.taper_m.is_finite() && o.taper_m >= 0.0) {
        errs.push(format!(
            "error: --taper = {}: must be a length >= 0 in m",
            o.taper_m
        ));
    }
    if bands.is_empty() {
        errs.push("error: --spectrum = \"\": name at least one spectrum".into());
    }
    if errs.is_empty() {
        let lmin = bands
            .iter()
            .map(|b| b.min_wavelength_m)
            .fold(f64::INFINITY, f64::min);
        let lmax = bands.iter().map(|b| b.max_wavelength_m).fold(0.0, f64::max);
        if o.dx_m > lmin / 8.0 {
            errs.push(format!(
                "error: --dx = {}: must be at most the shortest wavelength / 8 = {} m (8 points a wavelength)",
                o.dx_m,
                lmin / 8.0
            ));
        }
        if o.length_m < lmax {
            warns.push(format!(
                "warning: --length = {}: shorter than the longest wavelength ({lmax} m); that band is poorly sampled",
                o.length_m
            ));
        }
        let pts = o.length_m / o.dx_m;
        if pts > 5.0e7 {
            errs.push(format!(
                "error: --length = {}: {pts:.0} points at --dx = {}; at most 5e7 are allowed",
                o.length_m, o.dx_m
            ));
        }
    }
    if !errs.is_empty() {
        return Err(CommandError::Invalid(errs.join("\n")));
    }
    Ok(warns)
}

/// A sample and its checks, computed but not written: what `execute` writes, and
/// what the Python package hands back.
pub struct Analysis {
    pub bands: Vec<Band>,
    pub warnings: Vec<String>,
    pub sample: crate::irregularity::Sample,
    pub generation_s: f64,
    pub stats: Vec<BandStat>,
    /// Points of a Welch segment.
    pub segment: usize,
    pub psd: check::PsdEstimate,
    pub third_octaves: Vec<ThirdOctave>,
}

/// Parse and check the options, draw the sample, estimate its PSD.
pub fn analyse(o: &Options) -> Result<Analysis, CommandError> {
    let bands: Vec<Band> = o
        .spectra
        .iter()
        .map(|s| parse_band(s.trim(), o.sato_a))
        .collect::<Result<_, _>>()?;
    let warnings = validate(o, &bands)?;
    let spec = SampleSpec {
        length_m: o.length_m,
        dx_m: o.dx_m,
        seed: o.seed,
        method: o.method,
        taper_m: o.taper_m,
        frame: Frame::Model,
    };
    let t0 = Instant::now();
    let sample = generate(&bands, &spec);
    let generation_s = t0.elapsed().as_secs_f64();
    let stats = check::band_stats(&bands, &sample);
    let segment = check::default_segment(sample.z_m.len());
    let psd = check::psd_estimate(&bands, &sample.z_m, o.dx_m, segment);
    let lo = bands
        .iter()
        .map(|b| b.omega_range().0 .0)
        .fold(f64::INFINITY, f64::min);
    let hi = bands
        .iter()
        .map(|b| b.omega_range().1 .0)
        .fold(0.0, f64::max);
    let third_octaves = check::third_octaves(
        &psd,
        crate::units::Wavenumber(lo),
        crate::units::Wavenumber(hi),
        3,
    );
    Ok(Analysis {
        bands,
        warnings,
        sample,
        generation_s,
        stats,
        segment,
        psd,
        third_octaves,
    })
}

pub fn execute(o: &Options) -> Result<Report, CommandError> {
    let Analysis {
        bands,
        warnings,
        sample,
        generation_s,
        stats,
        segment: seg,
        psd,
        third_octaves: thirds,
    } = analyse(o)?;
    std::fs::create_dir_all(&o.out)
        .map_err(|e| CommandError::Io(format!("error: cannot create {}: {e}", o.out.display())))?;
    let io = |e: crate::output::OutputError| CommandError::Io(format!("error: {e}"));
    let mut files = Vec::new();
    // profile.csv is a valid profile file for a scenario ([irregularity] kind = "profile").
    let mut s = String::with_capacity(sample.z_m.len() * 32);
    s.push_str("x_m,z_m\n");
    for (i, z) in sample.z_m.iter().enumerate() {
        s.push_str(&format!("{:.6},{:.9e}\n", i as f64 * o.dx_m, z));
    }
    write_atomic(&o.out, "profile.csv", s.as_bytes()).map_err(io)?;
    files.push(o.out.join("profile.csv"));
    let mut s = String::from("x_m");
    for b in &bands {
        s.push_str(&format!(",{}_m", b.label));
    }
    s.push('\n');
    for i in 0..sample.z_m.len() {
        s.push_str(&format!("{:.6}", i as f64 * o.dx_m));
        for p in &sample.parts {
            s.push_str(&format!(",{:.9e}", p[i]));
        }
        s.push('\n');
    }
    write_atomic(&o.out, "bands.csv", s.as_bytes()).map_err(io)?;
    files.push(o.out.join("bands.csv"));
    let mut s = String::from(
        "wavenumber_rad_per_m,wavelength_m,estimate_m2_per_rad_per_m,target_m2_per_rad_per_m\n",
    );
    for ((w, e), t) in psd
        .wavenumber
        .iter()
        .zip(&psd.estimate)
        .zip(&psd.target)
        .skip(1)
    {
        s.push_str(&format!(
            "{:.9e},{:.9e},{:.6e},{:.6e}\n",
            w.0,
            w.wavelength_m(),
            e,
            t
        ));
    }
    write_atomic(&o.out, "psd.csv", s.as_bytes()).map_err(io)?;
    files.push(o.out.join("psd.csv"));
    let mut s = String::from(
        "centre_rad_per_m,bins,estimate_m2_per_rad_per_m,target_m2_per_rad_per_m,difference_db\n",
    );
    for t in &thirds {
        s.push_str(&format!(
            "{:.6e},{},{:.6e},{:.6e},{:.3}\n",
            t.centre_rad_per_m, t.bins, t.estimate, t.target, t.difference_db
        ));
    }
    write_atomic(&o.out, "third_octaves.csv", s.as_bytes()).map_err(io)?;
    files.push(o.out.join("third_octaves.csv"));
    // Roughness levels in the wavelength bands of EN 15610 and ISO 3095.
    let levels = roughness_levels(&bands, &sample, o.dx_m, seg);
    let mut s = String::from(
        "centre_wavelength_m,sample_level_db_re_1um,target_level_db_re_1um,difference_db\n",
    );
    for l in &levels {
        s.push_str(&format!(
            "{:.6e},{:.3},{:.3},{:.3}\n",
            l.centre_wavelength_m,
            l.sample_db,
            l.target_db,
            l.sample_db - l.target_db
        ));
    }
    write_atomic(&o.out, "roughness_levels.csv", s.as_bytes()).map_err(io)?;
    files.push(o.out.join("roughness_levels.csv"));
    let summary = serde_json::json!({
        "trackdyn_version": env!("CARGO_PKG_VERSION"),
        "seed": o.seed,
        "method": format!("{:?}", o.method).to_lowercase(),
        "length_m": o.length_m,
        "dx_m": o.dx_m,
        "taper_m": o.taper_m,
        "points": sample.z_m.len(),
        "generation_s": generation_s,
        "welch_segment_points": seg,
        "bands": stats,
        "third_octaves": thirds,
        "roughness_levels": levels,
        "warnings": warnings,
    });
    write_atomic(
        &o.out,
        "summary.json",
        serde_json::to_string_pretty(&summary)
            .expect("json")
            .as_bytes(),
    )
    .map_err(io)?;
    files.push(o.out.join("summary.json"));
    // Plots.
    let perr = |e: plot::PlotError| CommandError::Io(format!("error: {e}"));
    let chart = plot::irregularity::psd_chart(&psd, &thirds);
    files.extend(plot::save(&o.out.join("psd"), &[chart], 1000, 600).map_err(perr)?);
    let chart = roughness_chart(&levels);
    files.extend(plot::save(&o.out.join("roughness"), &[chart], 1000, 600).map_err(perr)?);
    let charts = plot::irregularity::profile_charts(&bands, &sample, o.dx_m);
    files.extend(plot::save(&o.out.join("profile"), &charts, 1100, 300).map_err(perr)?);
    Ok(Report {
        points: sample.z_m.len(),
        generation_s,
        bands: stats,
        third_octaves: thirds,
        files,
        warnings,
    })
}

/// A one-third-octave wavelength band's roughness level, of the sample and of its
/// spectra.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RoughnessLevel {
    pub centre_wavelength_m: f64,
    pub sample_db: f64,
    pub target_db: f64,
}

/// The roughness levels (dB re 1 um) of the sample in every one-third-octave wavelength
/// band that lies wholly inside the spectra's wavelengths and holds at least 8 Welch
/// bins, against the spectra's own (each band's PSD integrated over the band).
pub fn roughness_levels(
    bands: &[Band],
    sample: &crate::irregularity::Sample,
    dx_m: f64,
    segment: usize,
) -> Vec<RoughnessLevel> {
    use crate::irregularity::spectra::{roughness_level_db, third_octave_centre_m};
    let lo = bands
        .iter()
        .map(|b| b.min_wavelength_m)
        .fold(f64::INFINITY, f64::min);
    let hi = bands.iter().map(|b| b.max_wavelength_m).fold(0.0, f64::max);
    let bin = 2.0 * std::f64::consts::PI / (segment as f64 * dx_m);
    let mut ks = Vec::new();
    let mut targets = Vec::new();
    for k in (10.0 * lo.log10()).floor() as i32..=(10.0 * hi.log10()).ceil() as i32 {
        let c = third_octave_centre_m(k);
        let (a, b) = (c * 10f64.powf(-0.05), c * 10f64.powf(0.05));
        let width = 2.0 * std::f64::consts::PI * (1.0 / a - 1.0 / b);
        if a < lo * (1.0 - 1e-9) || b > hi * (1.0 + 1e-9) || width < 8.0 * bin {
            continue;
        }
        let msq: f64 = bands
            .iter()
            .map(|band| {
                let clipped = Band {
                    min_wavelength_m: band.min_wavelength_m.max(a),
                    max_wavelength_m: band.max_wavelength_m.min(b),
                    ..band.clone()
                };
                if clipped.max_wavelength_m > clipped.min_wavelength_m {
                    clipped.variance_m2()
                } else {
                    0.0
                }
            })
            .sum();
        ks.push(k);
        targets.push(roughness_level_db(msq));
    }
    let got = check::roughness_band_levels(&sample.z_m, dx_m, &ks, segment);
    ks.iter()
        .zip(got)
        .zip(targets)
        .map(|((&k, s), t)| RoughnessLevel {
            centre_wavelength_m: third_octave_centre_m(k),
            sample_db: s,
            target_db: t,
        })
        .collect()
}

fn roughness_chart(levels: &[RoughnessLevel]) -> plot::Chart {
    plot::Chart {
        title: "roughness in one-third-octave wavelength bands".into(),
        x_label: "wavelength (m)".into(),
        y_label: "roughness level (dB re 1 um)".into(),
        x_log: true,
        lines: vec![
            plot::Line {
                label: "spectra".into(),
                points: levels
                    .iter()
                    .map(|l| (l.centre_wavelength_m, l.target_db))
                    .collect(),
                color: 1,
                markers: true,
            },
            plot::Line {
                label: "sample".into(),
                points: levels
                    .iter()
                    .map(|l| (l.centre_wavelength_m, l.sample_db))
                    .collect(),
                color: 0,
                markers: false,
            },
        ],
        ..Default::default()
    }
}

impl From<crate::propagation::GroundRunError> for CommandError {
    fn from(e: crate::propagation::GroundRunError) -> Self {
        match e {
            crate::propagation::GroundRunError::Invalid(s) => CommandError::Invalid(s),
            crate::propagation::GroundRunError::Io(s) => CommandError::Io(s),
        }
    }
}

// The command line: the options, what the command prints and its exit code.

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum MethodArg {
    /// Trigonometric series: deterministic amplitudes, random phases.
    Series,
    /// Inverse FFT of Gaussian spectral coefficients.
    Ifft,
}

#[derive(clap::Args)]
pub struct IrregularityArgs {
    /// Spectra to sum, each optionally with its wavelength band in m:
    /// german-low, german-high, sato, iso3095 (the EN ISO 3095:2013 rail-roughness limit), table=FILE:MIN-MAX (e.g. german-low:1-80,sato:0.01-1).
    #[arg(long, value_delimiter = ',', default_value = "german-low,sato")]
    pub spectrum: Vec<String>,
    /// Sato roughness constant A, m rad.
    #[arg(long, default_value_t = 3.15e-7)]
    pub sato_a: f64,
    /// Sample length, m.
    #[arg(long, default_value_t = 200.0)]
    pub length: f64,
    /// Sample spacing, m (at most the shortest wavelength / 8).
    #[arg(long, default_value_t = 0.00125)]
    pub dx: f64,
    /// Random seed.
    #[arg(long, default_value_t = 2014)]
    pub seed: u64,
    /// Synthesis method.
    #[arg(long, value_enum, default_value = "series")]
    pub method: MethodArg,
    /// Cosine taper at each end, m.
    #[arg(long, default_value_t = 0.0)]
    pub taper: f64,
    /// Output directory.
    #[arg(long, default_value = "irregularity")]
    pub out: std::path::PathBuf,
    /// Overwrite an existing output directory.
    #[arg(long)]
    pub force: bool,
}

/// `trackdyn irregularity`.
pub fn main(a: IrregularityArgs) -> std::process::ExitCode {
    cmd_irregularity(
        a.spectrum, a.sato_a, a.length, a.dx, a.seed, a.method, a.taper, a.out, a.force,
    )
}

/// `trackdyn irregularity`: a sample, its PSD check and plots.
#[allow(clippy::too_many_arguments)]
fn cmd_irregularity(
    spectrum: Vec<String>,
    sato_a: f64,
    length: f64,
    dx: f64,
    seed: u64,
    method: MethodArg,
    taper: f64,
    out: std::path::PathBuf,
    force: bool,
) -> std::process::ExitCode {
    use super::refuse_existing;
    use crate::commands::irregularity as ic;
    use crate::format;
    if let Err(code) = refuse_existing(&out, "summary.json", force) {
        return code;
    }
    let o = ic::Options {
        spectra: spectrum,
        sato_a,
        length_m: length,
        dx_m: dx,
        seed,
        method: match method {
            MethodArg::Series => crate::irregularity::Method::Series,
            MethodArg::Ifft => crate::irregularity::Method::Ifft,
        },
        taper_m: taper,
        out: out.clone(),
    };
    match ic::execute(&o) {
        Ok(r) => {
            for w in &r.warnings {
                eprintln!("{w}");
            }
            println!(
                "{} points at {} m, generated in {:.3} s (seed {seed})",
                r.points, dx, r.generation_s
            );
            println!(
                "{:<12} {:>18} {:>16} {:>16} {:>8}",
                "band", "wavelengths (m)", "target sd (mm)", "sample sd (mm)", "ratio"
            );
            for b in &r.bands {
                println!(
                    "{:<12} {:>18} {:>16} {:>16} {:>8}",
                    b.label,
                    format!(
                        "{} - {}",
                        format::input(b.min_wavelength_m),
                        format::input(b.max_wavelength_m)
                    ),
                    format::result(b.target_sd_mm),
                    format::result(b.sample_sd_mm),
                    format::result(b.sample_sd_mm / b.target_sd_mm)
                );
            }
            let worst = r
                .third_octaves
                .iter()
                .map(|t| t.difference_db.abs())
                .fold(0.0, f64::max);
            println!(
                "PSD estimate against target: {} third-octave bands, largest difference {} dB",
                r.third_octaves.len(),
                format::result(worst)
            );
            println!("wrote {}", out.display());
            std::process::ExitCode::SUCCESS
        }
        Err(e) => super::command_failure(e),
    }
}
