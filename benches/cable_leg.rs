//! What a run costs, from the floor up (`cargo bench --bench cable_leg`). For the cable leg:
//! - `analytic_rk4_20s`: the derived Lagrangian integrated by RK4 at 1 ms on the passive run's
//!   recorded cable forces (the floor: no rigid-body engine at all);
//! - `bare_rapier_1000_steps`: rapier alone stepping the leg's world (no controller, no loads);
//! - `cosim_1000_steps`: one second of the passive scenario: physics, sensors, controller,
//!   resistive torques, no recording;
//! - `cosim_active_assistive_1000_steps`: the same with the patient model of Appendix B, its
//!   passive reference simulated on a second thread.
//!
//! For every bundled scenario (every file in `scenarios/` but the `sweep_` ones), whatever its
//! robot:
//! - `<scenario>/simulate` and `<scenario>/simulate_and_record_rrd`: the whole run without and
//!   with its `.rrd` (for the passive cable leg the paper reports 0.141 s for its own run); an
//!   active-assistive run includes its passive reference, streamed from a second thread;
//! - `validate/<scenario>` for the `validate_` ones: the validation as `rehabsim validate` runs
//!   it, its convergence study (physics at dt, dt/2 and dt/4) included.
//!
//! And `sweep_<n>_runs/jobs_1` and `jobs_2`: the runs of the bundled gains sweep on one thread and
//! on two.
//!
//! And the patient model's share of a run's time (`patient_model/<scenario>/with_patient` and
//! `without_patient`): each `patient_stretch_test*` scenario run as bundled and with its
//! `[patient]` taken away (the same limb, motor and protocol, nothing resisting), and, printed
//! first, the least of 15 interleaved runs of the two and of the patient model alone stepped
//! through the run's steps, and the share that takes of the run with it.
//!
//! And `physics_step/<scenario>`: one physics step of the cable leg's passive run and of the
//! six-bar with a leg, in time per step (criterion's figure is for 1000 steps of the running
//! scenario's world, with its loads as the run left them); `benches/step_instructions.sh` gives
//! the same step in instructions, which do not move with the machine's load.
//!
//! And `cable_leg_as_device/dedicated` and `/device`: the paper's passive 20 s run by the
//! dedicated cable leg (`scenarios/cable_leg_passive.toml`) and by the same leg written as a
//! device (`scenarios/device_cable_leg_passive.toml`: generic model, joint impedance, tension
//! distribution), side by side, no recording (the device's target: within 15 %).
//!
//! `benches/scenarios.sh` adds what a user sees from the command line: each bundled scenario's
//! process wall time, real-time factor, `.rrd` size and peak memory.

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

/// The bundled scenario files (not the sweep files, nor the files without a `[scenario]`, such
/// as the six-bar's training grid) whose names pass `keep`, sorted by name.
fn bundled(keep: impl Fn(&str) -> bool) -> Vec<(String, Scenario)> {
    let mut names: Vec<String> = std::fs::read_dir(path("scenarios"))
        .expect("scenarios folder")
        .filter_map(|e| {
            let p = e.ok()?.path();
            let stem = p.file_stem()?.to_str()?.to_string();
            let text = std::fs::read_to_string(&p).ok()?;
            let run = text
                .lines()
                .any(|l| l.trim_start().starts_with("[scenario]"));
            (p.extension()? == "toml" && !stem.starts_with("sweep_") && run).then_some(stem)
        })
        .filter(|n| keep(n))
        .collect();
    names.sort();
    names
        .into_iter()
        .map(|n| {
            let s = scenario(&n, &[]);
            (n, s)
        })
        .collect()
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
            let mut x = vec![0.0f64; 4];
            for (k, f) in inputs.forces_n.iter().enumerate() {
                for sub in 0..10 {
                    let t = (k * 10 + sub) as f64 * 1e-3;
                    let rhs = |_t: f64, y: &[f64]| {
                        let q = [y[0], y[1]];
                        let tau = leg.cable_jacobian(&q) * nalgebra::Vector4::from(*f);
                        let a = leg.acceleration(&q, &[y[2], y[3]], &tau);
                        vec![y[2], y[3], a.x, a.y]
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
    let one_second = rehabsim::robots::prepare(&scenario(
        "cable_leg_passive",
        &["scenario.duration_s=1", "metrics.steady_state_from_s=0.5"],
    ))
    .expect("prepares");
    c.bench_function("cosim_1000_steps", |b| {
        b.iter(|| one_second.simulate(false).expect("runs"))
    });
    let one_second_active = rehabsim::robots::prepare(&scenario(
        "cable_leg_active_assistive",
        &["scenario.duration_s=1", "metrics.steady_state_from_s=0.5"],
    ))
    .expect("prepares");
    c.bench_function("cosim_active_assistive_1000_steps", |b| {
        b.iter(|| {
            rehabsim::robots::forget_kept();
            one_second_active.simulate(false).expect("runs")
        })
    });

    // Every bundled scenario, without and with its `.rrd`; the validations as `validate` runs
    // them (the convergence study included).
    let dir = std::env::temp_dir().join(format!("rehabsim-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let rrd = dir.join("bench.rrd");
    for (name, s) in bundled(|n| !n.starts_with("validate_")) {
        let prepared = rehabsim::robots::prepare(&s).expect("prepares");
        let mut group = c.benchmark_group(name);
        // ROMRES's whole exercises are 330 s simulated (about 2 s each): fewer samples.
        group.sample_size(if s.meta.duration_s > 60.0 { 10 } else { 20 });
        // Each iteration as in a fresh process: nothing kept from the previous one (an
        // active-assistive run would otherwise replay its passive reference).
        group.bench_function("simulate", |b| {
            b.iter(|| {
                rehabsim::robots::forget_kept();
                prepared.simulate(false).expect("runs")
            })
        });
        group.bench_function("simulate_and_record_rrd", |b| {
            b.iter(|| {
                rehabsim::robots::forget_kept();
                rehabsim::cli::run_and_record(&s, Some(&rrd), false).expect("runs")
            })
        });
        group.finish();
    }
    let mut group = c.benchmark_group("validate");
    group.sample_size(10);
    for (name, s) in bundled(|n| n.starts_with("validate_")) {
        group.bench_function(name, |b| {
            b.iter(|| rehabsim::robots::validate(&s).expect("validates"))
        });
    }
    group.finish();
    // A bundled sweep's runs on one thread and on two (the PNGs and tables after them are not
    // part of this figure).
    let (file, grids, _) =
        rehabsim::study::read_sweep_file(&path("scenarios/sweep_cable_leg_gains.toml"))
            .expect("sweep file")
            .expect("a sweep file");
    let grid = rehabsim::study::sweep_grid(&grids).expect("grid");
    let variants = rehabsim::study::sweep_variants(&file, &grid).expect("variants");
    let mut group = c.benchmark_group(format!("sweep_{}_runs", variants.len()));
    group.sample_size(10);
    for jobs in [1, 2] {
        group.bench_function(format!("jobs_{jobs}"), |b| {
            b.iter(|| rehabsim::study::run_all(&variants, false, jobs, &|| {}))
        });
    }
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

/// The patient model's share of a stretch test's run: the same run with and without its
/// `[patient]` (the prepared setup's patient taken away), in interleaved pairs so that the
/// slow spells of a shared machine fall on both alike; the least of each.
fn patient_model(c: &mut Criterion) {
    use rehabsim::robots::stretch_test::Setup as StretchSetup;
    for (name, s) in bundled(|n| n.starts_with("patient_stretch_test")) {
        let with = StretchSetup::new(&s).expect("setup");
        let mut without = with.clone();
        without.patient = None;
        let time = |setup: &StretchSetup| {
            let t = std::time::Instant::now();
            setup.run(false, None).expect("runs");
            t.elapsed().as_secs_f64()
        };
        // The model alone, stepped through the run's steps on the profile's angles.
        let alone = || {
            let model = with.patient.as_ref().expect("a [patient]");
            let (p, dt) = (&with.protocol, with.schedule.dt_s);
            let t = std::time::Instant::now();
            let mut state = model.start(1, &[p.desired(0.0).0], dt);
            for k in 0..with.schedule.total_steps {
                let (q, v, _) = p.desired(k as f64 * dt);
                let input = rehabsim::human::patient::JointInput {
                    angle_rad: q,
                    rate_radps: v,
                    voluntary_nm: 0.0,
                };
                model.step(&mut state, k as f64 * dt, dt, &[input]);
            }
            std::hint::black_box(&state.out);
            t.elapsed().as_secs_f64()
        };
        let (mut least_with, mut least_without, mut least_alone) =
            (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        for _ in 0..15 {
            least_with = least_with.min(time(&with));
            least_without = least_without.min(time(&without));
            least_alone = least_alone.min(alone());
        }
        eprintln!(
            "{name}: least of 15 interleaved runs, {:.1} ms with its [patient], {:.1} ms without ({:+.1} %); the patient model alone through the run's {} steps {:.2} ms, {:.1} % of the run with it",
            1e3 * least_with,
            1e3 * least_without,
            100.0 * (least_with / least_without - 1.0),
            with.schedule.total_steps,
            1e3 * least_alone,
            100.0 * least_alone / least_with
        );
        let mut group = c.benchmark_group(format!("patient_model/{name}"));
        group.sample_size(20);
        group.bench_function("with_patient", |b| {
            b.iter(|| with.run(false, None).expect("runs"))
        });
        group.bench_function("without_patient", |b| {
            b.iter(|| without.run(false, None).expect("runs"))
        });
        group.finish();
    }
}

/// A run's physics step with everything the run does around it (sensors, controller, loads,
/// no recording): 1000 steps of the cable leg's passive run (1 s) and of the six-bar with a
/// leg (2 s at 2 ms); criterion's throughput line is physics steps per second.
fn physics_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("physics_step");
    group.throughput(criterion::Throughput::Elements(1000));
    for (name, overrides) in [
        (
            "cable_leg_passive",
            ["scenario.duration_s=1", "metrics.steady_state_from_s=0.5"],
        ),
        (
            "sixbar_passive",
            ["scenario.duration_s=2", "metrics.skip_cycles=0"],
        ),
    ] {
        let prepared = rehabsim::robots::prepare(&scenario(name, &overrides)).expect("prepares");
        group.bench_function(format!("{name}_1000_steps"), |b| {
            b.iter(|| {
                rehabsim::robots::forget_kept();
                prepared.simulate(false).expect("runs")
            })
        });
    }
    group.finish();
}

/// The cable leg's passive 20 s run by the dedicated robot and by the same leg as a device.
fn device_vs_dedicated(c: &mut Criterion) {
    let mut group = c.benchmark_group("cable_leg_as_device");
    for (name, file) in [
        ("dedicated", "scenarios/cable_leg_passive.toml"),
        ("device", "scenarios/device_cable_leg_passive.toml"),
    ] {
        let s = Scenario::load(&path(file), &[]).expect("bundled scenario");
        let prepared = rehabsim::robots::prepare(&s).expect("prepared");
        group.bench_function(name, |b| {
            b.iter(|| prepared.simulate(false).expect("run"));
        });
    }
    group.finish();
}

criterion_group!(
    all,
    physics_step,
    benches,
    patient_model,
    device_vs_dedicated
);
criterion_main!(all);
