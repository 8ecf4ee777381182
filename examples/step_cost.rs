//! Instruction-count companion of benches/step.rs: runs 200 back-substitutions, 200
//! right-hand-side products and 200 coupled steps of the reference scenario, for `valgrind --tool=callgrind`
//! (repeatable counts on a noisy machine). See docs/performance.md.
use trackdyn::analysis::{RunConfig, Simulation};

fn main() {
    let (sc, base) = trackdyn::scenario::load(None, &[]).expect("default scenario");
    let prep = trackdyn::run::Prepared::new(&sc, &base).expect("models");
    let model = prep.model(&sc);
    let cfg = RunConfig {
        steps: usize::MAX,
        ..trackdyn::run::Prepared::config(&sc)
    };
    let st = model.static_state(1e-10).expect("static");
    let mut sim = Simulation::new(&model, cfg, &st).expect("sim");
    for _ in 0..200 {
        sim.bench_back_substitution();
    }
    for _ in 0..200 {
        sim.bench_rhs_product();
    }
    let mut it = 0;
    for _ in 0..200 {
        it += sim.step().expect("step");
    }
    println!("dof {} iterations {}", sim.ndof(), it);
}
