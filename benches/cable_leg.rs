//! The paper reports 0.141 s for its 20 s passive run (section 5.2.1). This times rehabsim's
//! 20 s passive scenario, physics at 1 kHz, control at 100 Hz, with and without writing the
//! Rerun recording. Run with `cargo bench --bench cable_leg`.

use criterion::{criterion_group, criterion_main, Criterion};
use rehabsim::scenario::Scenario;
use std::path::PathBuf;

fn scenario() -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/cable_leg_passive.toml");
    Scenario::load(&path, &[]).expect("scenario")
}

fn passive(c: &mut Criterion) {
    let s = scenario();
    let prepared = rehabsim::robots::prepare(&s).expect("prepares");
    let mut group = c.benchmark_group("cable_leg_passive_20s");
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
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, passive);
criterion_main!(benches);
