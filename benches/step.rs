//! Cost of one coupled time step against one back-substitution of the factored
//! effective matrix, on the default reference scenario (paper case 3), measured in the
//! same benchmark. Run: `cargo bench --bench step`.

use criterion::{criterion_group, criterion_main, Criterion};

fn bench(c: &mut Criterion) {
    trackdyn::run::with_reference_simulation(|sim| {
        eprintln!(
            "DOF {}, half-bandwidth {}",
            sim.ndof(),
            sim.half_bandwidth()
        );
        let mut g = c.benchmark_group("paper-case3");
        g.bench_function("back_substitution", |b| {
            b.iter(|| sim.bench_back_substitution())
        });
        g.bench_function("rhs_product_m_c", |b| b.iter(|| sim.bench_rhs_product()));
        // The right-hand side and the solve in one call, through the staged solve that
        // the step uses (`BandCholesky::streamed`).
        g.bench_function("rhs_and_solve_fused", |b| {
            b.iter(|| sim.bench_rhs_solve(true))
        });
        // The split factor's back-substitution on one thread: its two parts one after
        // the other, and side by side in one AVX register (band::Dual; the same as in
        // turn where the machine has no AVX).
        g.bench_function("split_back_substitution_parts_in_turn", |b| {
            b.iter(|| sim.bench_split_back_substitution(false))
        });
        g.bench_function("split_back_substitution_side_by_side", |b| {
            b.iter(|| sim.bench_split_back_substitution(true))
        });
        // Steps advance the train (about 50 m in a benchmark's 30 000 steps), so each
        // coupled benchmark starts from a fresh simulation, with the train in the same
        // place. One thread, both parts side by side (the default).
        g.bench_function("coupled_step", |b| b.iter(|| sim.step().expect("step")));
        g.finish();
    });
    trackdyn::run::with_reference_simulation(|sim| {
        let mut g = c.benchmark_group("paper-case3");
        sim.set_paired_sweeps(false);
        g.bench_function("coupled_step_parts_in_turn", |b| {
            b.iter(|| sim.step().expect("step"))
        });
        g.finish();
    });
    trackdyn::run::with_reference_simulation(|sim| {
        let mut g = c.benchmark_group("paper-case3");
        // The same step with the split solve's bottom part on a second thread, one
        // helper for the whole benchmark (criterion calls the routine once a sample).
        sim.with_helper(|sim, ex| {
            g.bench_function("coupled_step_two_threads", |b| {
                b.iter(|| sim.step_with(ex).expect("step"))
            });
        });
        g.finish();
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
