//! The safety supervisor's cost (`cargo bench --bench supervisor`): each robot's passive run
//! without `[supervisor]` (`supervisor/<scenario>/without`) and with it at the robot's
//! defaults and no fault (`supervisor/<scenario>/with`: its checks at every control instant,
//! its output asked at every physics step, the harm measured after every step). Both are
//! prepared once, outside the timing (the supervised scenario's healthy pre-run is in its
//! preparation); the target is at most 5 % more time with it.

use criterion::{criterion_group, criterion_main, Criterion};
use rehabsim::scenario::Scenario;
use std::path::PathBuf;

fn scenario(name: &str, overrides: &[&str]) -> Scenario {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/{name}.toml"));
    Scenario::load(&p, &o).expect("scenario")
}

fn supervisor(c: &mut Criterion) {
    let cases = [
        ("cable_leg_passive", "scenario.duration_s=10.0"),
        ("sixbar_passive", "scenario.duration_s=4.0"),
        ("romres_passive", "scenario.duration_s=10.0"),
    ];
    let mut group = c.benchmark_group("supervisor");
    group.sample_size(10);
    for (name, duration) in cases {
        let without = scenario(name, &[duration, "record.enabled=false"]);
        let with = rehabsim::faults::variant(&without, true, None).expect("supervised");
        for (label, s) in [("without", &without), ("with", &with)] {
            let prepared = rehabsim::robots::prepare(s).expect("prepared");
            assert_eq!(prepared.safety().is_some(), label == "with");
            group.bench_function(format!("{name}/{label}"), |b| {
                b.iter(|| prepared.simulate(false).expect("run"))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, supervisor);
criterion_main!(benches);
