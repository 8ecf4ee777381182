//! Quick timing companion of benches/step.rs for a noisy machine: the minimum over 40
//! batches of 100 calls each of one back-substitution, one right-hand-side product and
//! one coupled step (the minimum filters out the interference of other jobs).
//! `cargo run --release --example step_time`. See docs/performance.md.
use std::time::Instant;

fn min_time(mut f: impl FnMut()) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..10 {
        let t = Instant::now();
        for _ in 0..100 {
            f();
        }
        best = best.min(t.elapsed().as_secs_f64() / 100.0);
    }
    best
}

fn main() {
    trackdyn::run::with_reference_simulation(|sim| {
        // The node-by-node and the row-by-row sweeps, interleaved batch by batch.
        let (mut bp, mut br) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..20 {
            bp = bp.min(min_time(|| sim.bench_back_substitution()));
            br = br.min(min_time(|| sim.bench_back_substitution_rowwise()));
        }
        println!(
            "back-substitution: node by node {:.1} us, row by row {:.1} us",
            bp * 1e6,
            br * 1e6
        );
        let bs = bp;
        let (mut ff, mut fs) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..20 {
            ff = ff.min(min_time(|| sim.bench_rhs_solve(true)));
            fs = fs.min(min_time(|| sim.bench_rhs_solve(false)));
        }
        println!(
            "right-hand side and solve: fused {:.1} us, one after the other {:.1} us",
            ff * 1e6,
            fs * 1e6
        );
        let rhs = min_time(|| sim.bench_rhs_product());
        let step = min_time(|| {
            sim.step().expect("step");
        });
        let t = Instant::now();
        let extra = 20000;
        for _ in 0..extra {
            sim.step().expect("step");
        }
        let long = t.elapsed().as_secs_f64() / extra as f64;
        println!("{} steps in a row: {:.1} us a step", extra, long * 1e6);
        println!(
        "back-substitution {:.1} us, rhs {:.1} us, step {:.1} us, step / back-substitution {:.2}",
        bs * 1e6,
        rhs * 1e6,
        step * 1e6,
        step / bs
    );
        // The split solve (analysis::split), on this thread and then with the bottom part
        // on a second one: the same numbers either way.
        sim.enable_split();
        let split1 = min_time(|| {
            sim.step().expect("step");
        });
        let split2 = sim.with_helper(|sim, ex| {
            min_time(|| {
                sim.step_with(ex).expect("step");
            })
        });
        println!(
            "split step: one thread {:.1} us, two threads {:.1} us",
            split1 * 1e6,
            split2 * 1e6
        );
        // One thread: the split solve's two parts swept one after the other, and side
        // by side in one AVX register (band::Dual), alone and within a step.
        let (mut q1, mut q2, mut s1, mut s2) =
            (f64::INFINITY, f64::INFINITY, f64::INFINITY, f64::INFINITY);
        let (mut h1, mut h2) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..10 {
            h1 = h1.min(min_time(|| sim.bench_split_rhs(false)));
            h2 = h2.min(min_time(|| sim.bench_split_rhs(true)));
            q1 = q1.min(min_time(|| sim.bench_split_back_substitution(false)));
            q2 = q2.min(min_time(|| sim.bench_split_back_substitution(true)));
            sim.set_paired_sweeps(false);
            s1 = s1.min(min_time(|| {
                sim.step().expect("step");
            }));
            sim.set_paired_sweeps(true);
            s2 = s2.min(min_time(|| {
                sim.step().expect("step");
            }));
        }
        println!(
            "one thread, split parts one after the other / side by side: right-hand side {:.1} / {:.1} us, back-substitution {:.1} / {:.1} us, step {:.1} / {:.1} us (step / plain back-substitution {:.2} / {:.2})",
            h1 * 1e6,
            h2 * 1e6,
            q1 * 1e6,
            q2 * 1e6,
            s1 * 1e6,
            s2 * 1e6,
            s1 / bs,
            s2 / bs
        );
        let long2 = sim.with_helper(|sim, ex| {
            let t = Instant::now();
            for _ in 0..extra {
                sim.step_with(ex).expect("step");
            }
            t.elapsed().as_secs_f64() / extra as f64
        });
        println!(
            "{} steps in a row on two threads: {:.1} us a step",
            extra,
            long2 * 1e6
        );
    });
}
