//! ROMRES against the shared patient layer (issue 22): a spastic elbow and a spastic knee, whose
//! stretch reflexes the passive exercise provokes, with no scripted force. Asserted from the
//! runs' metrics, which measure what the engine did: the machine detects each reflex from its
//! load cells within 0.1 s of the reflex's force reaching the threshold F_sa, the reflex rises
//! from its onset as the model's closed-form ramp says, the cables stay taut and within their
//! strain and the motors' hold, the reversals are no sharper than the exercise's own turns, the
//! exercise resumes and covers its range, and the same seed gives the same run.

mod common;

use rehabsim::metrics::Metrics;
use rehabsim::robots::romres::Setup;
use rehabsim::robots::{prepare, simulate, RunOutput};
use rehabsim::scenario::Scenario;

fn scenario(name: &str) -> Scenario {
    let path = common::repo(&format!("scenarios/{name}.toml"));
    Scenario::load(&path, &[]).expect("scenario loads")
}

fn run(name: &str) -> RunOutput {
    let s = scenario(name);
    let out = simulate(&s, false).expect("runs");
    assert!(out.incomplete.is_none(), "{name}: {:?}", out.incomplete);
    let names = prepare(&s).expect("prepares").metric_names();
    for (key, _) in out.metrics.rows() {
        let base = key.split('.').next().unwrap_or("");
        assert!(
            base == "state_transitions" || names.contains(&key),
            "{name}: {key} not in {names:?}"
        );
    }
    out
}

fn get(m: &Metrics, key: &str) -> f64 {
    m.get(key)
        .unwrap_or_else(|| panic!("no metric {key}: {:?}", m.0))
}

/// The time the reflex takes from its onset to a torque of `torque_nm` on a stretch at the
/// exercise's speed, by the model's closed form (bisection on the monotone ramp).
fn ramp_time(setup: &Setup, torque_nm: f64) -> f64 {
    let reflex = setup.patient.as_ref().expect("a patient").joints[0]
        .reflex
        .clone()
        .expect("a reflex");
    let v = setup.file.exercise.speed_deg_per_s.to_radians();
    let (mut lo, mut hi) = (0.0, 10.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if reflex.closed_form_ramp(v, mid) < torque_nm {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// Every acceptance figure of one spastic exercise; `ramp_tolerance` bounds the measured rise
/// against the closed form's at the exercise's full speed (the reflex slows the limb it resists:
/// the rise can only be slower).
fn assert_spastic_exercise(name: &str, ramp_tolerance: f64) {
    let out = run(name);
    let m = &out.metrics;
    let s = scenario(name);
    let setup = Setup::new(&s).expect("sets up");
    let c = &setup.file.controller;
    // Detected, each time within 0.1 s of the reflex's force passing F_sa.
    let reversals = get(m, "spasticity_reversals");
    assert!(reversals >= 4.0, "{name}: {reversals} reversals");
    let lag = get(m, "detection_after_threshold_s");
    assert!(
        lag > 0.0 && lag <= 0.1,
        "{name}: detected {lag} s after the threshold"
    );
    // From the model's onset: the ramp's time to |F_sa| at the splint, then the detector's lag.
    let onset = get(m, "reflex_onset_s");
    assert!(onset >= c.calibration_s, "{name}: onset {onset}");
    let latency = get(m, "detection_latency_s");
    let rise = latency - lag;
    let closed = ramp_time(&setup, -c.f_sa_n * setup.geometry.limb_length_m);
    assert!(
        rise >= 0.97 * closed && rise <= closed * (1.0 + ramp_tolerance),
        "{name}: the reflex reached F_sa {rise} s after its onset, the closed form {closed} s"
    );
    // The exercise resumed every time and still covered its range.
    assert_eq!(
        get(m, "exercise_resumed_after_spasticity"),
        reversals,
        "{name}"
    );
    let ex = &setup.file.exercise;
    assert!(
        (get(m, "range_min_deg") - ex.theta_min_deg).abs() <= 2.0,
        "{name}"
    );
    assert!(
        (get(m, "range_max_deg") - ex.theta_max_deg).abs() <= 2.0,
        "{name}"
    );
    // The cables' limits, on the engine's tensions: taut, under 1 % strain, and no more than
    // the motors can hold (the largest torque over the winding radius).
    assert!(get(m, "min_cable_tension_n") > 0.0, "{name}: slack");
    assert!(get(m, "max_cable_strain_pct") < 1.0, "{name}");
    let r_max = setup.geometry.pulley_radius_m[0].max(setup.geometry.pulley_radius_m[1]);
    let hold = c.max_torque_nm / r_max;
    let most = get(m, "max_cable_tension_n");
    assert!(most < hold, "{name}: {most} N, the motors hold {hold} N");
    // Without an impulse: the tensions change no faster through a reversal than through the
    // exercise's own turns, by a factor of 2.
    let at_reversal = get(m, "max_tension_rate_at_reversal_n_per_s");
    let at_turn = get(m, "max_tension_rate_at_turn_n_per_s");
    assert!(
        at_reversal <= 2.0 * at_turn,
        "{name}: {at_reversal} N/s at the reversals, {at_turn} N/s at the turns"
    );
    // The patient pushed the splint past the threshold.
    assert!(get(m, "peak_interaction_force_n") > -c.f_sa_n, "{name}");
}

#[test]
fn romres_detects_the_spastic_elbows_reflex_reverses_and_resumes() {
    assert_spastic_exercise("romres_spasticity_reflex", 0.1);
}

#[test]
fn romres_detects_the_spastic_knees_reflex_reverses_and_resumes() {
    assert_spastic_exercise("romres_knee_spasticity_reflex", 0.3);
}

#[test]
fn the_same_seed_gives_the_same_spastic_run() {
    let a = run("romres_spasticity_reflex").metrics;
    let b = run("romres_spasticity_reflex").metrics;
    assert_eq!(format!("{:?}", a.0), format!("{:?}", b.0));
}

#[test]
fn without_its_reflex_the_elbow_is_never_reversed() {
    let path = common::repo("scenarios/romres_spasticity_reflex.toml");
    let off = ["patient.elbow.reflex={gain_nm_per_rad=0.0}".to_string()];
    let s = Scenario::load(&path, &off).expect("loads");
    let out = simulate(&s, false).expect("runs");
    let m = &out.metrics;
    assert_eq!(get(m, "peak_reflex_torque_nm"), 0.0);
    assert_eq!(get(m, "spasticity_reversals"), 0.0, "{:?}", m.0);
}
