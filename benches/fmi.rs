//! What the FMU's `doStep` costs over the built-in run for the same work (`cargo bench --bench
//! fmi`): the passive cable leg's 20 s (2000 control periods of 10 physics steps)
//! - `built_in`: `Prepared::simulate`, as `rehabsim run --no-rrd` runs it;
//! - `fmu_inside`: the same run in an FMU instance with its controller inside, one `doStep` per
//!   control period (the worst case: every period a round trip to the worker thread);
//! - `fmu_external`: the paper's controller in the host, fed the FMU's outputs and sending its
//!   cable tensions as the inputs, one `doStep` per control period.
//!
//! Each FMU iteration instantiates, initialises (the worker starts and reaches t = 0), steps to
//! 20 s and terminates; the instance's preparation (the scenario loaded and checked) is outside
//! the timing, as the built-in run's is.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use rehabsim::cosim::Controller as _;
use rehabsim::fmi::export::{contents, Request};
use rehabsim::fmi::instance::Instance;
use rehabsim::fmi::{Causality, Mode};
use rehabsim::robots::cable_leg::controller::Sensors;
use rehabsim::robots::cable_leg::Setup;
use rehabsim::scenario::Scenario;
use std::path::{Path, PathBuf};

fn scenario_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/cable_leg_passive.toml")
}

/// The FMU's files unpacked into a temporary folder, and its GUID.
fn unpacked(mode: Mode) -> (tempfile::TempDir, String) {
    let req = Request {
        scenario: scenario_path(),
        overrides: Vec::new(),
        out: PathBuf::from("unused.fmu"),
        mode,
        library: Some(scenario_path()),
    };
    let (_, files) = contents(&req).expect("fmu contents");
    let dir = tempfile::tempdir().expect("tempdir");
    for (name, bytes) in &files {
        let p = dir.path().join(name);
        std::fs::create_dir_all(p.parent().expect("parent")).expect("mkdir");
        std::fs::write(p, bytes).expect("write");
    }
    let md = std::fs::read_to_string(dir.path().join("modelDescription.xml")).expect("md");
    let guid = md.split("guid=\"").nth(1).and_then(|s| s.split('"').next());
    (dir, guid.expect("guid").to_string())
}

fn start(dir: &Path, guid: &str) -> Instance {
    let mut i = Instance::new(&dir.join("resources"), guid).expect("instance");
    i.setup_experiment(0.0, Some(20.0)).expect("setup");
    i.enter_initialization().expect("enter");
    i
}

fn bench(c: &mut Criterion) {
    let scenario = Scenario::load(&scenario_path(), &[]).expect("scenario");
    let setup = Setup::new(&scenario).expect("setup");
    let prepared = rehabsim::robots::prepare(&scenario).expect("prepared");
    let mut g = c.benchmark_group("fmi/cable_leg_passive_20s");
    g.sample_size(10);
    g.bench_function("built_in", |b| {
        b.iter(|| prepared.simulate(false).expect("run"))
    });
    let (inside, guid_inside) = unpacked(Mode::Inside);
    g.bench_function("fmu_inside", |b| {
        b.iter_batched(
            || start(inside.path(), &guid_inside),
            |mut i| {
                i.exit_initialization().expect("exit");
                let h = i.layout().period_s;
                for k in 0..2000 {
                    i.do_step(k as f64 * h, h).expect("step");
                }
                i.terminate().expect("terminate");
            },
            BatchSize::PerIteration,
        )
    });
    let (external, guid_external) = unpacked(Mode::External);
    g.bench_function("fmu_external", |b| {
        b.iter_batched(
            || (start(external.path(), &guid_external), setup.controller()),
            |(mut i, mut ctrl)| {
                i.exit_initialization().expect("exit");
                let h = i.layout().period_s;
                let outputs: Vec<u32> = i
                    .layout()
                    .refs(Causality::Output)
                    .iter()
                    .map(|&r| r as u32)
                    .collect();
                let mut y = vec![0.0; outputs.len()];
                for k in 0..2000 {
                    i.get_real(&outputs, &mut y).expect("get");
                    let s = Sensors {
                        t_s: k as f64 * h,
                        q: [y[0], y[1]],
                        qd: [y[2], y[3]],
                        torque_meter_prev: (y[6] > 0.5).then_some([y[4], y[5]]),
                    };
                    let f = ctrl.update(&s).forces_n;
                    i.set_real(&[0, 1, 2, 3], &f).expect("set");
                    i.do_step(k as f64 * h, h).expect("step");
                }
                i.terminate().expect("terminate");
            },
            BatchSize::PerIteration,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
