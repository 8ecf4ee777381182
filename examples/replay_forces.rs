//! Replays the wheel–rail forces of a finished run on the track alone: the track model
//! under the run's wheels as prescribed moving point loads (positions and forces from
//! its timeseries.csv, interpolated linearly between the samples), started from the
//! static state under the first sample's loads, integrated by the same Newmark scheme.
//! Prints the tunnel's one-third-octave band levels at an observation point beside the
//! run's own: they agree when what the tunnel feels is the track's linear response to
//! those moving forces (docs/validation.md, section 5).
//!
//! With LOWPASS_HZ the forces are first low-passed (their spectrum above it set to
//! zero): what the tunnel then still feels above it is the moving loads' doing.
//!
//! cargo run --release --example replay_forces -- SCENARIO RUN_DIR [X_M [LOWPASS_HZ]]

use trackdyn::analysis::moving_load::{static_track, MovingLoadRun};
use trackdyn::track::{TrackModel, TUNNEL};
use trackdyn::units::FrequencyHz;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        eprintln!("usage: replay_forces SCENARIO RUN_DIR [X_M]");
        std::process::exit(2);
    }
    let x_obs: f64 = args
        .get(2)
        .map(|s| s.parse().expect("X_M"))
        .unwrap_or(100.0);
    let (sc, _) = trackdyn::scenario::load(Some(&args[0]), &[]).expect("scenario");
    let path = format!("{}/timeseries.csv", args[1]);
    let mut rd = csv::Reader::from_path(&path).expect("timeseries.csv");
    let head: Vec<String> = rd
        .headers()
        .expect("header")
        .iter()
        .map(String::from)
        .collect();
    let mut rows: Vec<Vec<f64>> = rd
        .records()
        .map(|r| {
            r.expect("row")
                .iter()
                .map(|v| v.parse().expect("number"))
                .collect()
        })
        .collect();
    let col = |n: &str| {
        head.iter()
            .position(|h| h == n)
            .unwrap_or_else(|| panic!("no column {n}"))
    };
    let wheels: Vec<(usize, usize)> = (1..)
        .map_while(|j| {
            let x = head.iter().position(|h| *h == format!("wheel{j}_x_m"))?;
            Some((x, col(&format!("wheel{j}_force_kn"))))
        })
        .collect();
    if let Some(cut) = args.get(3).map(|s| s.parse::<f64>().expect("LOWPASS_HZ")) {
        let fs = 1.0 / (sc.run.time_step_s * sc.output.timeseries_every_steps as f64);
        let n = rows.len();
        let mut planner = realfft::RealFftPlanner::<f64>::new();
        let (fwd, inv) = (planner.plan_fft_forward(n), planner.plan_fft_inverse(n));
        for &(_, fc) in &wheels {
            let mut x: Vec<f64> = rows.iter().map(|r| r[fc]).collect();
            let mut spec = fwd.make_output_vec();
            fwd.process(&mut x, &mut spec).expect("fft");
            for (k, c) in spec.iter_mut().enumerate() {
                if k as f64 * fs / n as f64 > cut {
                    *c = realfft::num_complex::Complex::new(0.0, 0.0);
                }
            }
            inv.process(&mut spec, &mut x).expect("ifft");
            for (r, v) in rows.iter_mut().zip(&x) {
                r[fc] = v / n as f64;
            }
        }
    }
    let track = TrackModel::build(&sc.track_spec()).expect("track");
    let dt = sc.run.time_step_s;
    let every = sc.output.timeseries_every_steps;
    let loads_at = |k: usize, frac: f64| -> Vec<(f64, f64)> {
        let (a, b) = (&rows[k], &rows[(k + 1).min(rows.len() - 1)]);
        wheels
            .iter()
            .map(|&(xc, fc)| {
                (
                    a[xc] + frac * (b[xc] - a[xc]),
                    1e3 * (a[fc] + frac * (b[fc] - a[fc])),
                )
            })
            .collect()
    };
    let first = loads_at(0, 0.0);
    let mut run = MovingLoadRun::new(&track, dt).expect("factor");
    run.u = static_track(&track, &first).expect("static");
    run.set_initial_loads(&first);
    let node = (x_obs / track.h).round() as usize;
    let own = col(&format!("tunnel_acceleration_m_s2@{x_obs}"));
    let (mut replayed, mut original) = (Vec::new(), Vec::new());
    for s in 1..=(rows.len() - 1) * every {
        let k = (s - 1) / every;
        run.step(&loads_at(k, ((s - 1) % every + 1) as f64 / every as f64));
        if s % every == 0 && run.time_s >= sc.evaluation.start_time_s - 1e-12 {
            replayed.push(run.a[track.dof(node, TUNNEL)]);
            original.push(rows[s / every][own]);
        }
    }
    let fs = FrequencyHz(1.0 / (dt * every as f64));
    let set = trackdyn::assess::Settings {
        window_s: 1f64.min(replayed.len() as f64 / fs.0),
        ..Default::default()
    };
    let a = trackdyn::assess::assess(&replayed, fs, &set).expect("levels");
    let b = trackdyn::assess::assess(&original, fs, &set).expect("levels");
    println!("band_hz,replayed_db,run_db");
    for (i, band) in a.bands.iter().enumerate() {
        println!(
            "{},{:.2},{:.2}",
            band.nominal_hz(),
            a.rms_db[i],
            b.rms_db[i]
        );
    }
}
