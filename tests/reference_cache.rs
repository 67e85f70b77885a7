//! An active-assistive run replays a passive reference this process has already simulated when
//! only `[patient]` differs, and gets exactly what simulating it would give. One test in its own
//! binary: the kept references are process-wide.

mod common;

use rehabsim::robots::cable_leg::references;
use rehabsim::scenario::Scenario;

fn run(sets: &[&str]) -> rehabsim::robots::RunOutput {
    let mut o: Vec<String> = vec![
        "scenario.duration_s=2".into(),
        "metrics.steady_state_from_s=1".into(),
    ];
    o.extend(sets.iter().map(|s| s.to_string()));
    let s = Scenario::load(
        &common::repo("scenarios/cable_leg_active_assistive.toml"),
        &o,
    )
    .expect("scenario");
    rehabsim::robots::simulate(&s, true).expect("runs")
}

fn csv(o: &rehabsim::robots::RunOutput) -> String {
    rehabsim::record::csv::to_csv(&o.trace)
}

#[test]
fn a_patient_variant_replays_the_kept_reference_bit_for_bit() {
    rehabsim::robots::forget_kept();
    assert_eq!(references::kept(), 0);
    let first = run(&[]);
    assert_eq!(references::kept(), 1, "the simulated reference is kept");

    // Another patient: the same passive run, replayed.
    let effort = ["exercise.fraction_min=0.1", "exercise.fraction_max=0.3"];
    let replayed = run(&effort);
    assert_eq!(
        references::kept(),
        1,
        "no second reference for a patient variant"
    );
    rehabsim::robots::forget_kept();
    let simulated = run(&effort);
    assert_eq!(csv(&replayed), csv(&simulated));
    assert_eq!(replayed.metrics.to_json(), simulated.metrics.to_json());
    // The patient did change something.
    assert_ne!(csv(&replayed), csv(&first));

    // A different controller is a different passive run.
    let _ = run(&["controller.kd=40"]);
    assert_eq!(references::kept(), 2);
    for k in 0..references::KEPT + 3 {
        let _ = run(&[&format!("scenario.seed={}", 100 + k)]);
    }
    assert_eq!(references::kept(), references::KEPT, "bounded");
    rehabsim::robots::forget_kept();
}
