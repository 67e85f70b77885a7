//! The cable leg's costs, from the floor up (`cargo bench --bench cable_leg`):
//! - `analytic_rk4_20s`: the derived Lagrangian integrated by RK4 at 1 ms on the passive run's
//!   recorded cable forces (the floor: no rigid-body engine at all);
//! - `bare_rapier_1000_steps`: rapier alone stepping the leg's world (no controller, no loads);
//! - `cosim_1000_steps`: one second of the passive scenario: physics, sensors, controller,
//!   resistive torques, no recording;
//! - `passive_20s/simulate` and `passive_20s/simulate_and_record_rrd`: the whole 20 s passive
//!   scenario without and with the `.rrd` (the paper reports 0.141 s for its own run);
//! - `active_assistive_20s/simulate`: the active-assistive scenario with its streamed passive
//!   reference.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use rehabsim::robots::cable_leg::{analytic_model, Setup};
use rehabsim::scenario::Scenario;
use std::path::PathBuf;

fn path(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn scenario(name: &str, overrides: &[&str]) -> Scenario {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::load(&path(&format!("scenarios/{name}.toml")), &o).expect("scenario")
}

fn benches(c: &mut Criterion) {
    let s = scenario("cable_leg_passive", &[]);
    let setup = Setup::new(&s).expect("setup");
    let inputs = setup.record_inputs().expect("inputs");
    let frames: Vec<(usize, usize)> = setup
        .cables
        .iter()
        .map(|c| (c.attachment, c.anchor))
        .collect();
    let leg = analytic_model(&setup.model, &frames, 9.81).expect("leg");
    c.bench_function("analytic_rk4_20s", |b| {
        b.iter(|| {
            let mut x = [0.0f64; 4];
            for (k, f) in inputs.forces_n.iter().enumerate() {
                for sub in 0..10 {
                    let t = (k * 10 + sub) as f64 * 1e-3;
                    let rhs = |_t: f64, y: &[f64; 4]| {
                        let q = [y[0], y[1]];
                        let tau = leg.cable_jacobian(&q) * nalgebra::Vector4::from(*f);
                        let a = leg.acceleration(&q, &[y[2], y[3]], &tau);
                        [y[2], y[3], a.x, a.y]
                    };
                    x = rehabsim::analytic::rk4_step(&rhs, t, &x, 1e-3);
                }
            }
            x
        })
    });

    let model = setup.model.clone();
    c.bench_function("bare_rapier_1000_steps", |b| {
        b.iter_batched(
            || rehabsim::physics::World::new(&model, &Default::default()).expect("world"),
            |mut w| {
                for _ in 0..1000 {
                    w.step();
                }
                w
            },
            BatchSize::SmallInput,
        )
    });
    let one_second =
        rehabsim::robots::prepare(&scenario("cable_leg_passive", &["scenario.duration_s=1"]))
            .expect("prepares");
    c.bench_function("cosim_1000_steps", |b| {
        b.iter(|| one_second.simulate(false).expect("runs"))
    });

    let prepared = rehabsim::robots::prepare(&s).expect("prepares");
    let mut group = c.benchmark_group("passive_20s");
    group.sample_size(20);
    group.bench_function("simulate", |b| {
        b.iter(|| prepared.simulate(false).expect("runs"))
    });
    let dir = std::env::temp_dir().join(format!("rehabsim-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let rrd = dir.join("bench.rrd");
    group.bench_function("simulate_and_record_rrd", |b| {
        b.iter(|| rehabsim::cli::run_and_record(&s, Some(&rrd), false).expect("runs"))
    });
    group.finish();
    let active =
        rehabsim::robots::prepare(&scenario("cable_leg_active_assistive", &[])).expect("prepares");
    let mut group = c.benchmark_group("active_assistive_20s");
    group.sample_size(20);
    group.bench_function("simulate", |b| {
        b.iter(|| active.simulate(false).expect("runs"))
    });
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(all, benches);
criterion_main!(all);
