//! Instruction-count companion of benches/step.rs: runs 200 back-substitutions and
//! 200 coupled steps of the reference scenario, for `valgrind --tool=callgrind`
//! (repeatable counts on a noisy machine). See docs/performance.md.
use trackdyn::analysis::{CoupledModel, RunConfig, Simulation};

fn main() {
    let (sc, base) = trackdyn::scenario::load(None, &[]).expect("default scenario");
    let profile = trackdyn::run::build_profile(&sc, &base).expect("profile");
    let track = trackdyn::track::TrackModel::build(&sc.track_spec()).expect("track");
    let consist = trackdyn::run::consist(&sc);
    let model = CoupledModel {
        track: &track,
        consist: &consist,
        hertz: sc.hertz(),
        profile: &profile,
        speed_m_s: sc.speed_m_s(),
        lead_start_m: sc.run.start_position_m,
    };
    let cfg = RunConfig {
        dt: sc.run.time_step_s,
        steps: usize::MAX,
        contact_tolerance: sc.run.contact_tolerance,
        contact_max_iterations: 50,
        static_tolerance: 1e-10,
    };
    let st = model.static_state(1e-10).expect("static");
    let mut sim = Simulation::new(&model, cfg, &st).expect("sim");
    for _ in 0..200 {
        sim.bench_back_substitution();
    }
    let mut it = 0;
    for _ in 0..200 {
        it += sim.step().expect("step");
    }
    println!("dof {} iterations {}", sim.ndof(), it);
}
