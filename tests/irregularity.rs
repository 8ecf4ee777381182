//! The random irregularity generator against its spectra (issue 3).
//!
//! Tolerances: the variance over a band is held to 3 % of the integral of its PSD,
//! averaged over 400 seeds. A single sample's variance scatters (measured: 13 % for the
//! Sato band in 20 m, whose power sits in its few longest components; similar for the
//! German band in 2 km), so the mean of 400 seeds scatters by about 0.7 %: 3 % is a
//! 4-sigma test that a wrong amplitude scaling (a factor 2 in power is 100 %) or a
//! grid bias (11 % before the bin integral, see `bin_power`) cannot pass. The PSD is
//! held to +-1.5 dB in each third-octave band with at least 4 Welch bins, each averaged
//! over about 24 half-overlapping Hann segments: the band means scatter by < 10 %
//! (0.4 dB).

use trackdyn::irregularity::check::{psd_estimate, std_dev, third_octaves};
use trackdyn::irregularity::spectra::{Band, Spectrum};
use trackdyn::irregularity::{generate, Method, SampleSpec};
use trackdyn::units::Wavenumber;

fn german(lo: f64, hi: f64) -> Band {
    Band {
        spectrum: Spectrum::german_low(),
        min_wavelength_m: lo,
        max_wavelength_m: hi,
        label: "german-low".into(),
    }
}
fn sato(lo: f64, hi: f64) -> Band {
    Band {
        spectrum: Spectrum::Sato { a: 3.15e-7 },
        min_wavelength_m: lo,
        max_wavelength_m: hi,
        label: "sato".into(),
    }
}
fn spec(length_m: f64, dx_m: f64, seed: u64, method: Method) -> SampleSpec {
    SampleSpec {
        length_m,
        dx_m,
        seed,
        method,
        taper_m: 0.0,
    }
}

fn mean_variance(band: &Band, length_m: f64, dx_m: f64, method: Method, seeds: u64) -> f64 {
    let mut s = 0.0;
    for seed in 0..seeds {
        let z = generate(
            std::slice::from_ref(band),
            &spec(length_m, dx_m, seed, method),
        )
        .z_m;
        s += std_dev(&z).powi(2);
    }
    s / seeds as f64
}

#[test]
fn variance_equals_psd_integral_for_both_methods() {
    let cases = [
        (german(1.0, 80.0), 2000.0, 0.125),
        (sato(0.01, 1.0), 20.0, 0.00125),
    ];
    for (band, len, dx) in &cases {
        let target = band.variance_m2();
        for m in [Method::Series, Method::Ifft] {
            let v = mean_variance(band, *len, *dx, m, 400);
            let err = v / target - 1.0;
            eprintln!(
                "{} {m:?}: mean variance over 400 seeds {:+.2} % off the integral",
                band.label,
                100.0 * err
            );
            assert!(
                err.abs() < 0.03,
                "{} {m:?}: mean variance {v:.4e} against integral {target:.4e} ({:+.2} %)",
                band.label,
                100.0 * err
            );
        }
    }
}

fn check_third_octaves(band: &Band, len: f64, dx: f64, method: Method, seed: u64) -> usize {
    let z = generate(std::slice::from_ref(band), &spec(len, dx, seed, method)).z_m;
    let p = psd_estimate(std::slice::from_ref(band), &z, dx, 16384);
    let (lo, hi) = band.omega_range();
    let t = third_octaves(&p, lo, hi, 4);
    for b in &t {
        assert!(
            b.difference_db.abs() <= 1.5,
            "{} {method:?}: third octave at {:.3} rad/m: {:+.2} dB ({} bins)",
            band.label,
            b.centre_rad_per_m,
            b.difference_db,
            b.bins
        );
    }
    let worst = t.iter().map(|b| b.difference_db.abs()).fold(0.0, f64::max);
    eprintln!(
        "{} {method:?}: {} third-octave bands, largest difference {worst:.2} dB",
        band.label,
        t.len()
    );
    t.len()
}

#[test]
fn welch_psd_within_1_5_db_in_every_third_octave() {
    for m in [Method::Series, Method::Ifft] {
        // German 1-80 m: 20 km at 0.1 m, 16384-point segments (dOmega = 0.0038 rad/m).
        let n = check_third_octaves(&german(1.0, 80.0), 20_000.0, 0.1, m, 7);
        assert!(n >= 15, "only {n} German bands tested");
        // Sato 0.01-1 m: 200 m at 1 mm.
        let n = check_third_octaves(&sato(0.01, 1.0), 200.0, 0.001, m, 7);
        assert!(n >= 18, "only {n} Sato bands tested");
    }
}

#[test]
fn the_two_methods_agree_statistically() {
    // Same band, 8 seeds each: third-octave means of the PSD within 1 dB of each other,
    // and the ordinates' kurtosis near the Gaussian 3 for both (the series with many
    // random-phase components is Gaussian by the central limit theorem).
    let band = sato(0.01, 1.0);
    let (len, dx) = (100.0, 0.001);
    let mut acc: Vec<Vec<f64>> = vec![Vec::new(), Vec::new()];
    for (k, m) in [Method::Series, Method::Ifft].into_iter().enumerate() {
        let mut kurt = 0.0;
        for seed in 100..108 {
            let z = generate(std::slice::from_ref(&band), &spec(len, dx, seed, m)).z_m;
            let p = psd_estimate(std::slice::from_ref(&band), &z, dx, 8192);
            let (lo, hi) = band.omega_range();
            let t = third_octaves(&p, lo, hi, 4);
            if acc[k].is_empty() {
                acc[k] = vec![0.0; t.len()];
            }
            for (a, b) in acc[k].iter_mut().zip(&t) {
                *a += b.estimate / 8.0;
            }
            let s2 = std_dev(&z).powi(2);
            let m4 = z.iter().map(|v| v.powi(4)).sum::<f64>() / z.len() as f64;
            kurt += m4 / (s2 * s2) / 8.0;
        }
        assert!((kurt - 3.0).abs() < 0.15, "{m:?}: kurtosis {kurt}");
    }
    assert_eq!(acc[0].len(), acc[1].len());
    assert!(acc[0].len() >= 15);
    for (a, b) in acc[0].iter().zip(&acc[1]) {
        let d = 10.0 * (a / b).log10();
        assert!(d.abs() < 1.0, "series against ifft: {d:+.2} dB");
    }
}

#[test]
fn a_seed_gives_the_same_profile_and_another_seed_another() {
    let bands = [german(1.0, 80.0), sato(0.01, 1.0)];
    let a = generate(&bands, &spec(50.0, 0.00125, 2014, Method::Series));
    let b = generate(&bands, &spec(50.0, 0.00125, 2014, Method::Series));
    assert_eq!(a.z_m, b.z_m, "same seed must give bit-identical profiles");
    let c = generate(&bands, &spec(50.0, 0.00125, 2015, Method::Series));
    assert_ne!(a.z_m[100], c.z_m[100]);
    // The band parts sum to the profile.
    for i in (0..a.z_m.len()).step_by(997) {
        let s: f64 = a.parts.iter().map(|p| p[i]).sum();
        assert!((s - a.z_m[i]).abs() < 1e-15);
    }
}

/// Snapshot of the first values of the default scenario's sample (seed 2014): the
/// generator (ChaCha8, the draw order, the FFT length rule, realfft) must not change
/// silently between versions or machines. Update only for an intended change of the
/// generator, and say so in the changelog: every published run's sample changes with it.
#[test]
fn snapshot_of_the_first_values() {
    let bands = [german(1.0, 80.0), sato(0.01, 1.0)];
    let expected_series: [f64; 4] = SNAP_SERIES;
    let expected_ifft: [f64; 4] = SNAP_IFFT;
    for (m, exp) in [
        (Method::Series, expected_series),
        (Method::Ifft, expected_ifft),
    ] {
        let s = generate(&bands, &spec(200.0, 0.00125, 2014, m));
        let got = [s.z_m[0], s.z_m[1], s.z_m[1000], s.z_m[100_000]];
        for (g, e) in got.iter().zip(&exp) {
            assert!(
                (g - e).abs() <= 1e-12 * e.abs().max(1e-6),
                "{m:?}: {got:?} against the snapshot {exp:?}"
            );
        }
    }
}
const SNAP_SERIES: [f64; 4] = [
    -0.0027204818973817725,
    -0.0027220892524495457,
    -0.0014054750978292655,
    0.0004248813403178998,
];
const SNAP_IFFT: [f64; 4] = [
    0.0009787114754162278,
    0.0009786849866121195,
    0.00048116047031763055,
    0.0022692903062435355,
];

#[test]
fn table_spectrum_reproduces_the_formula() {
    // A table of the German spectrum, 400 points log-spaced over 0.05..10 rad/m, gives
    // the same sample as the formula with the same seed, to the log-log interpolation
    // error (< 0.1 % of the PSD, so < 0.05 % of the amplitudes).
    let g = Spectrum::german_low();
    let (a, b) = (0.05f64.ln(), 10f64.ln());
    let omega: Vec<f64> = (0..400)
        .map(|i| (a + (b - a) * i as f64 / 399.0).exp())
        .collect();
    let psd: Vec<f64> = omega.iter().map(|&o| g.psd(Wavenumber(o))).collect();
    let dir = std::env::temp_dir().join(format!("trackdyn-table-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("german.csv");
    let mut s = String::from("wavenumber_rad_per_m,psd_m2_per_rad_per_m\n");
    for (o, p) in omega.iter().zip(&psd) {
        s.push_str(&format!("{o:.12e},{p:.12e}\n"));
    }
    std::fs::write(&path, s).unwrap();
    let table = trackdyn::run::read_spectrum_table(&path, "t").unwrap();
    let tb = Band {
        spectrum: table,
        ..german(1.0, 80.0)
    };
    let sp = spec(500.0, 0.05, 11, Method::Ifft);
    let z1 = generate(&[german(1.0, 80.0)], &sp).z_m;
    let z2 = generate(&[tb], &sp).z_m;
    let rms = std_dev(&z1);
    let diff = std_dev(&z1.iter().zip(&z2).map(|(a, b)| a - b).collect::<Vec<_>>());
    assert!(
        diff < 1e-3 * rms,
        "table against formula: rms difference {diff:.3e} of {rms:.3e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
