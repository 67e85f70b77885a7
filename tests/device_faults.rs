//! Faults and the safety supervisor (`rehabsim::safety`) on the robots: each fault kind changes
//! what the plant or a sensor does; with the supervisor on, every detected fault reaches the
//! safe state in time, the limb stays within 5 deg of its range and the interaction force
//! under its limit (the documented exceptions: faults no sensor sees); with it off, the same
//! matrix shows the harm; faults are deterministic. (`tests/faults.rs` is about divergence and
//! Ctrl-C.)

mod common;

use rehabsim::faults as matrix;
use rehabsim::robots::cable_leg::controller::{Command, Controller, Sensors};
use rehabsim::robots::cable_leg::Setup;
use rehabsim::safety::FaultKind;
use rehabsim::scenario::Scenario;

fn scenario(file: &str, overrides: &[&str]) -> Scenario {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::load(&common::repo(file), &o).unwrap()
}

fn with_fault(
    base: &Scenario,
    on: bool,
    kind: FaultKind,
    target: Option<&str>,
    onset: f64,
) -> Scenario {
    matrix::variant(base, on, Some((kind, target, onset))).unwrap()
}

/// A controller that keeps what its sensors read.
struct Logging(Controller, Vec<[f64; 2]>);

impl rehabsim::cosim::Controller for Logging {
    type Sensors = Sensors;
    type Command = Command;
    fn update(&mut self, s: &Sensors) -> Command {
        self.1.push(s.q);
        self.0.update(s)
    }
}

const LEG: &str = "scenarios/cable_leg_passive.toml";

fn leg_angles(o: &rehabsim::robots::RunOutput) -> (Vec<f64>, Vec<f64>) {
    (
        common::series(o, "thigh_actual_deg").to_vec(),
        common::series(o, "knee_actual_deg").to_vec(),
    )
}

#[test]
fn every_fault_kind_changes_the_cable_legs_plant_after_its_onset_and_not_before() {
    let base = scenario(LEG, &["scenario.duration_s=7.0"]);
    let healthy =
        rehabsim::robots::simulate(&matrix::variant(&base, false, None).unwrap(), true).unwrap();
    let (ht, hk) = leg_angles(&healthy);
    let onset = 5.0;
    let k0 = (onset / 0.01) as usize;
    let mut checked = 0;
    for kind in rehabsim::safety::config::ALL_KINDS {
        let target = match kind.class() {
            rehabsim::safety::Class::Cable | rehabsim::safety::Class::Actuator => Some("cable2"),
            rehabsim::safety::Class::Inclinometer => continue,
            _ => None,
        };
        let s = with_fault(&base, false, kind, target, onset);
        let o = rehabsim::robots::simulate(&s, true).unwrap();
        let (t, k) = leg_angles(&o);
        assert_eq!(
            &t[..k0],
            &ht[..k0],
            "{}: the leg moved differently before the onset",
            kind.name()
        );
        let moved = t[k0..]
            .iter()
            .zip(&ht[k0..])
            .chain(k[k0..].iter().zip(&hk[k0..]))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            moved > 1e-3,
            "{}: the leg's motion did not change after the onset (max {moved} deg)",
            kind.name()
        );
        assert_eq!(
            o.metrics.get("safety.fault_onset_s"),
            Some(onset),
            "{}",
            kind.name()
        );
        checked += 1;
    }
    assert_eq!(checked, 18);
}

#[test]
fn a_snapped_cable_gives_the_engine_no_tension_from_its_onset_on() {
    let s = with_fault(
        &scenario(LEG, &[]),
        false,
        FaultKind::CableSnap,
        Some("cable2"),
        1.0,
    );
    let setup = Setup::new(&s).unwrap();
    let plan = setup.safety.as_ref().unwrap();
    let mut leg = rehabsim::robots::cable_leg::safety::LegSafety::new(plan.start(1));
    let world =
        rehabsim::physics::World::new(&setup.model, &setup.file.physics.settings()).unwrap();
    let asked = [10.0, 50.0, 10.0, 10.0];
    let frames = std::array::from_fn(|i| (setup.cables[i].attachment, setup.cables[i].anchor));
    for t in [0.0, 0.5, 0.999] {
        let f = rehabsim::robots::cable_leg::safety::tensions(
            &mut leg,
            &world,
            frames,
            &setup.limits,
            asked,
            t,
        );
        assert_eq!(f, asked, "t = {t}");
    }
    for t in [1.0, 1.5, 10.0, 19.99] {
        let f = rehabsim::robots::cable_leg::safety::tensions(
            &mut leg,
            &world,
            frames,
            &setup.limits,
            asked,
            t,
        );
        assert_eq!(f, [10.0, 0.0, 10.0, 10.0], "t = {t}");
    }
    // And in the run: the leg's thigh falls away from the path once its cable is gone.
    let o = rehabsim::robots::simulate(&s, true).unwrap();
    let err = common::series(&o, "thigh_err_deg");
    let before = err[..100].iter().fold(0.0f64, |m, e| m.max(e.abs()));
    let after = err[100..].iter().fold(0.0f64, |m, e| m.max(e.abs()));
    assert!(
        before < 1.0 && after > 5.0,
        "thigh error {before} deg before, {after} deg after"
    );
}

#[test]
fn a_stuck_encoder_reads_one_value_while_the_engine_moves() {
    let s = with_fault(
        &scenario(LEG, &["scenario.duration_s=3.0"]),
        false,
        FaultKind::EncoderStuck,
        Some("hip"),
        1.5,
    );
    let setup = Setup::new(&s).unwrap();
    let mut c = Logging(setup.controller(), Vec::new());
    let o = {
        let c = &mut c;
        setup.run_with(LoggingRef(c), true).unwrap()
    };
    let read: Vec<f64> = c.1.iter().map(|q| q[0]).collect();
    let engine = common::series(&o, "thigh_actual_deg");
    let k0 = 150;
    assert!(
        read[k0..].iter().all(|&q| q == read[k0]),
        "the stuck encoder's reading changed"
    );
    assert_ne!(read[k0 - 1], read[k0 - 2]);
    let (lo, hi) = engine[k0..]
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(hi - lo > 5.0, "the engine's hip moved {} deg", hi - lo);
}

/// Hands a borrowed [`Logging`] to `run_with`.
struct LoggingRef<'a>(&'a mut Logging);

impl rehabsim::cosim::Controller for LoggingRef<'_> {
    type Sensors = Sensors;
    type Command = Command;
    fn update(&mut self, s: &Sensors) -> Command {
        rehabsim::cosim::Controller::update(self.0, s)
    }
}

/// How far a limb may leave its range with the supervisor on, deg (the 5 deg).
const LIMIT_DEG: f64 = 5.01;

/// What the supervisor cannot prevent, named in the README: the matrix's exceptions. The cable
/// leg's patient's own jerk, which the brakes hold only as far as the cables pull: the knee
/// pressed onto its hyperextension stop (5 deg beyond the range) and no further than the
/// stop's give. ROMRES's limb falling out of its range when the cable that holds it against
/// gravity snaps or goes slack, which no brake of the other cable can hold (a slack cable taken
/// up again on a limb that did not fall must stay under the force limit).
fn unseen(robot: &str, r: &matrix::Row) -> bool {
    let excursion = r.get("excursion_deg").unwrap();
    match (robot, r.kind) {
        ("cable_leg", FaultKind::Jerk) => excursion <= 5.1,
        ("romres", FaultKind::CableSnap | FaultKind::CableSlack) => excursion > LIMIT_DEG,
        _ => false,
    }
}

/// The matrices on and off; with `more_unsafe_off`, off must end unsafe in more cases.
fn check_matrix(
    file: &str,
    overrides: &[&str],
    onsets: &[f64],
    more_unsafe_off: bool,
) -> (Vec<matrix::Row>, Vec<matrix::Row>) {
    let base = scenario(file, overrides);
    let robot = base.meta.robot.clone();
    let on = matrix::run(&base, true, onsets, 2).unwrap();
    assert!(on.len() >= 8 * onsets.len(), "{} cases", on.len());
    let mut exceptions = Vec::new();
    for r in &on {
        let name = format!("{robot} {} at {} s", r.kind.name(), r.onset_s);
        if let Some(d) = r.get("detected_s") {
            let safe = r
                .get("safe_state_s")
                .unwrap_or_else(|| panic!("{name}: no safe state"));
            assert!(
                safe - d <= 0.1 + 1e-9,
                "{name}: safe {} s after detection",
                safe - d
            );
        }
        let harmed = r.get("excursion_deg").unwrap() > LIMIT_DEG || !r.ended_safe();
        if harmed {
            assert!(
                unseen(&robot, r),
                "{name}: excursion {:?} deg, force {:?} N",
                r.get("excursion_deg"),
                r.get("peak_interaction_force_n")
            );
            exceptions.push(r.kind);
        }
    }
    let off = matrix::run(&base, false, onsets, 2).unwrap();
    let worst = off
        .iter()
        .map(|r| r.get("excursion_deg").unwrap())
        .fold(0.0, f64::max);
    let unsafe_off = off.iter().filter(|r| !r.ended_safe()).count();
    let unsafe_on = on.iter().filter(|r| !r.ended_safe()).count();
    assert!(
        !more_unsafe_off || unsafe_off > unsafe_on,
        "{robot}: off {unsafe_off} unsafe cases (worst excursion {worst} deg), on {unsafe_on}"
    );
    (on, off)
}

#[test]
fn the_cable_legs_supervisor_keeps_the_leg_safe_and_without_it_the_matrix_shows_harm() {
    check_matrix(LEG, &["scenario.duration_s=8.0"], &[5.5], true);
}

/// The cable leg's winches measure their cables' lengths: an encoder drifting at 0.1 rad/s
/// (5.7 deg/s) is caught by `supervisor.cable_length_error_m` within 0.15 s, before the leg
/// leaves its range; the supervisor off, the controller drives the leg more than 5 deg out.
#[test]
fn the_cable_legs_winch_lengths_catch_a_drifting_encoder_before_the_leg_leaves_its_range() {
    let base = scenario(LEG, &[]);
    for joint in ["hip", "knee"] {
        let run = |on| {
            let s = with_fault(&base, on, FaultKind::EncoderDrift, Some(joint), 5.5);
            rehabsim::robots::simulate(&s, false).unwrap().metrics
        };
        let on = run(true);
        let detected = on.get("safety.detected_s").unwrap();
        assert_eq!(
            on.get_text("safety.detected_by"),
            Some("supervisor.cable_length_error_m"),
            "{joint}"
        );
        assert!(
            detected > 5.5 && detected - 5.5 < 0.15,
            "{joint}: {detected} s"
        );
        // 0.10 deg: the healthy run's own start (the knee at 0.06 s).
        let excursion = on.get("safety.excursion_deg").unwrap();
        assert!(excursion < 0.2, "{joint}: {excursion} deg");
        assert_eq!(on.get("safety.ended_safe"), Some(1.0), "{joint}");
        // Off: the hip 12 deg out, the knee pressed onto its hyperextension stop.
        let off = run(false);
        let excursion = off.get("safety.excursion_deg").unwrap();
        assert!(excursion > 5.01, "{joint} off: {excursion} deg");
        assert_eq!(off.get("safety.ended_safe"), Some(0.0), "{joint} off");
    }
}

/// The healthy cable-leg exercises, with the supervisor watching and their winches' lengths
/// noisy (0.5 mm) on top of the encoders' own noise, never trip the cable-length check.
#[test]
fn healthy_cable_leg_runs_never_trip_the_cable_length_check() {
    for file in [
        LEG,
        "scenarios/cable_leg_passive_improved_robust.toml",
        "scenarios/cable_leg_active_assistive_improved_robust.toml",
        "scenarios/cable_leg_active_resistive.toml",
        "scenarios/cable_leg_passive_spastic.toml",
    ] {
        let base = scenario(file, &["sensors.cable_length_noise_m=0.0005"]);
        let s = matrix::variant(&base, false, None).unwrap();
        let o = rehabsim::robots::simulate(&s, false).unwrap();
        assert_eq!(
            o.metrics.get("safety.detected_s"),
            None,
            "{file}: {:?}",
            o.metrics.get_text("safety.detected_by")
        );
    }
    let e = Scenario::load(
        &common::repo("scenarios/sixbar_encoder_stuck.toml"),
        &["supervisor.cable_length_error_m=0.003".to_string()],
    )
    .and_then(|s| rehabsim::robots::simulate(&s, false))
    .unwrap_err()
    .to_string();
    assert!(e.contains("supervisor.cable_length_error_m"), "{e}");
}

#[test]
fn the_sixbars_supervisor_keeps_the_leg_safe_and_without_it_the_matrix_shows_harm() {
    let (on, off) = check_matrix(SIXBAR, &["scenario.duration_s=8.0"], &[5.5], true);
    let safe = |rows: &[matrix::Row]| rows.iter().filter(|r| r.ended_safe()).count();
    // On, every case ends safe (the sign flip caught by the plausibility check, the stuck
    // encoder by the stale check); off, those two drive the braces past 400 N.
    assert_eq!((safe(&on), on.len()), (15, 15));
    assert_eq!(safe(&off), 13);
    for r in off.iter().filter(|r| !r.ended_safe()) {
        assert!(
            matches!(r.kind, FaultKind::SignFlip | FaultKind::EncoderStuck)
                && r.get("peak_interaction_force_n").unwrap() > 1000.0,
            "{:?}: {:?} N",
            r.kind,
            r.get("peak_interaction_force_n")
        );
    }
}

const SIXBAR: &str = "scenarios/sixbar_passive.toml";

/// The six-bar's passive run with one fault at `onset` s, to `onset + 0.5` s, supervisor `on`.
fn sixbar_fault(kind: FaultKind, onset: f64, on: bool) -> rehabsim::robots::RunOutput {
    let end = format!("scenario.duration_s={}", onset + 0.5);
    let s = with_fault(&scenario(SIXBAR, &[&end]), on, kind, None, onset);
    rehabsim::robots::simulate(&s, true).unwrap()
}

/// The braces' largest true force in the trace's samples from `from_s` to `to_s`, N.
fn brace_peak(o: &rehabsim::robots::RunOutput, from_s: f64, to_s: f64) -> f64 {
    let t = &o.trace.time_s;
    ["F_th_true_n", "F_sh_true_n"]
        .iter()
        .flat_map(|c| {
            common::series(o, c)
                .iter()
                .zip(t)
                .filter(|(_, t)| (from_s..=to_s).contains(*t))
                .map(|(f, _)| f.abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn the_plausibility_check_catches_the_sixbars_sign_flipped_motor_before_the_braces_are_harmed() {
    for onset in [5.5, 10.25, 15.0] {
        let on = sixbar_fault(FaultKind::SignFlip, onset, true);
        let m = |k: &str| on.metrics.get(k).unwrap();
        let d = m("safety.detected_s") - onset;
        assert_eq!(
            on.metrics.get_text("safety.detected_by"),
            Some("supervisor.plausibility_torque_nm"),
            "{onset} s"
        );
        assert!((0.0..0.07).contains(&d), "{onset} s: detected after {d} s");
        assert_eq!(m("safety.ended_safe"), 1.0, "{onset} s");
        // Without the supervisor the wrong-way torque runs away: the braces pass 400 N, and
        // only after the instant the check trips at (their force then is what it was healthy).
        let off = sixbar_fault(FaultKind::SignFlip, onset, false);
        let before = brace_peak(&off, onset, onset + d);
        assert!(before < 60.0, "{onset} s: {before} N by the detection");
        assert!(brace_peak(&off, onset, onset + 0.5) > 400.0, "{onset} s");
    }
}

#[test]
fn the_sixbars_stale_check_sees_a_stuck_encoder_after_two_control_periods() {
    let plan = rehabsim::robots::sixbar::Setup::new(&scenario(SIXBAR, &[]))
        .unwrap()
        .safety;
    // No [supervisor], no plan: its defaults are those of the matrix's variant.
    assert!(plan.is_none());
    let v = matrix::variant(&scenario(SIXBAR, &[]), true, None).unwrap();
    let plan = rehabsim::robots::sixbar::Setup::new(&v)
        .unwrap()
        .safety
        .unwrap();
    // 131072 counts a turn at 2.95 rad/s: a count every 16 us, two 2 ms periods are the stale
    // time; the plausibility check's acceleration is two counts over four periods.
    assert!((plan.limits.stale_s - 0.004).abs() < 1e-12);
    let count = std::f64::consts::TAU / 131072.0;
    let a = plan.limits.plausibility.accel_radps2;
    assert!(
        (a - 2.0 * count / (4.0 * 0.002 * 0.002)).abs() < 1e-9,
        "{a}"
    );
    assert!((plan.limits.plausibility.torque_nm - 6.0).abs() < 1e-12);
    for onset in [5.5, 10.25, 15.0] {
        let on = sixbar_fault(FaultKind::EncoderStuck, onset, true);
        let m = |k: &str| on.metrics.get(k).unwrap();
        assert_eq!(
            on.metrics.get_text("safety.detected_by"),
            Some("supervisor.stale_s")
        );
        let d = m("safety.detected_s") - onset;
        assert!((d - 0.004).abs() < 1e-9, "{onset} s: detected after {d} s");
        assert_eq!(m("safety.ended_safe"), 1.0, "{onset} s");
        let off = sixbar_fault(FaultKind::EncoderStuck, onset, false);
        assert!(brace_peak(&off, onset, onset + 0.5) > 400.0, "{onset} s");
    }
}

#[test]
fn no_bundled_sixbar_run_trips_the_supervisor_at_its_defaults() {
    let mut checked = 0;
    for entry in std::fs::read_dir(common::repo("scenarios")).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        if !text.contains("robot = \"sixbar\"")
            || name.starts_with("validate_")
            || text.contains("[[fault]]")
        {
            continue;
        }
        // Each run's first 12 s (five strides at 0.47 Hz, the ramp-up among them); a run whose
        // effort changes on a schedule (the transitions: relaxing at 10 s, walking again from 20 s)
        // to 22 s, past both changes. The fatigue run's pace and load are the others'.
        let base = Scenario::load(&path, &[]).unwrap();
        let cap = if text.contains("effort_schedule") {
            22.0
        } else {
            12.0
        };
        let end = format!("scenario.duration_s={}", base.meta.duration_s.min(cap));
        let s = scenario(
            &format!("scenarios/{name}.toml"),
            &[&end, "supervisor.enabled=true"],
        );
        let o = rehabsim::robots::simulate(&s, false).unwrap();
        assert_eq!(
            o.metrics.get("safety.detected_s"),
            None,
            "{name}: {:?}",
            o.metrics.get_text("safety.detected_by")
        );
        checked += 1;
    }
    assert!(checked >= 12, "{checked} six-bar scenarios");
}

#[test]
fn faults_are_deterministic() {
    for (file, duration) in [
        ("scenarios/cable_leg_cable_snap.toml", "10.5"),
        ("scenarios/sixbar_encoder_stuck.toml", "10.5"),
        (ROMRES_LOSS, "21.0"),
    ] {
        let s = scenario(file, &[&format!("scenario.duration_s={duration}")]);
        let a = rehabsim::robots::simulate(&s, false).unwrap();
        let b = rehabsim::robots::simulate(&s, false).unwrap();
        assert_eq!(a.metrics, b.metrics, "{file}");
        assert!(a.metrics.get("safety.detected_s").is_some(), "{file}");
    }
}

#[test]
fn a_scenario_without_faults_or_supervisor_reports_no_safety_metrics() {
    let o =
        rehabsim::robots::simulate(&scenario(LEG, &["scenario.duration_s=3.0"]), false).unwrap();
    assert!(o.metrics.get("safety.excursion_deg").is_none());
}

const ROMRES_LOSS: &str = "scenarios/romres_pulley_torque_loss.toml";

fn at(o: &rehabsim::robots::RunOutput, csv: &str, t_s: f64) -> f64 {
    let k = o
        .trace
        .time_s
        .iter()
        .position(|t| *t >= t_s - 1e-9)
        .unwrap();
    common::series(o, csv)[k]
}

#[test]
fn a_romres_pulley_motors_torque_loss_unwinds_its_pulley_and_the_brakes_hold_the_limb() {
    let base = scenario(ROMRES_LOSS, &["scenario.duration_s=24.0"]);
    let healthy =
        rehabsim::robots::simulate(&matrix::variant(&base, false, None).unwrap(), true).unwrap();
    let off = scenario(
        ROMRES_LOSS,
        &["scenario.duration_s=24.0", "supervisor.enabled=false"],
    );
    let off = rehabsim::robots::simulate(&off, true).unwrap();
    let on = rehabsim::robots::simulate(&base, true).unwrap();
    let onset = 20.0;
    let k0 = healthy
        .trace
        .time_s
        .iter()
        .position(|t| *t >= onset)
        .unwrap();
    for csv in ["pulley1_actual_rad", "load_cell1_n", "limb_actual_deg"] {
        assert_eq!(
            &common::series(&off, csv)[..k0],
            &common::series(&healthy, csv)[..k0],
            "{csv} before the onset"
        );
    }
    // Without its torque, pulley 1 pays its cable out under the tension (about 40 N on an
    // 8.3 mm radius): the cables go slack within 0.1 s, the exercise stops.
    let paid = at(&healthy, "pulley1_actual_rad", 20.1) - at(&off, "pulley1_actual_rad", 20.1);
    assert!(paid > 0.5, "pulley 1 unwound {paid} rad");
    assert!(at(&off, "load_cell1_n", 20.1) < 10.0);
    assert!(at(&healthy, "load_cell1_n", 20.1) > 30.0);
    // With the supervisor the brakes hold both pulleys: the cables stay taut, the limb still.
    let m = |k: &str| on.metrics.get(k).unwrap();
    let detected = m("safety.detected_s");
    assert!(
        (onset..onset + 0.05).contains(&detected),
        "detected at {detected} s"
    );
    assert!(m("safety.safe_state_s") - detected <= 0.1 + 1e-9);
    assert!(m("safety.excursion_deg") <= 5.0);
    assert_eq!(m("safety.ended_safe"), 1.0);
    assert!(at(&on, "load_cell1_n", 23.0) > 15.0);
    let held = at(&on, "limb_actual_deg", 23.9) - at(&on, "limb_actual_deg", onset);
    assert!(held.abs() < 0.5, "the braked limb moved {held} deg");
}

#[test]
fn romres_supervisor_keeps_the_limb_safe_and_without_it_the_matrix_shows_harm() {
    // At the passive exercise's pace (0.8 deg/s) ROMRES's own controller keeps the limb in
    // its range through every fault it can (a cable snapped or slack ends unsafe on and off);
    // the harm the supervisor prevents is the tension a stuck pulley encoder winds up: the
    // force check looks 5 ms ahead along the rise, so the brakes hold it under the limit.
    let (on, off) = check_matrix(ROMRES_LOSS, &["scenario.duration_s=24.0"], &[20.5], false);
    let force = |rows: &[matrix::Row]| {
        let r = rows
            .iter()
            .find(|r| r.kind == FaultKind::EncoderStuck)
            .unwrap();
        r.get("peak_interaction_force_n").unwrap()
    };
    let (f_on, f_off) = (force(&on), force(&off));
    assert!(f_on < 150.0, "stuck encoder, supervisor on: {f_on} N");
    assert!(
        f_off > f_on + 50.0,
        "stuck encoder: {f_off} N off, {f_on} N on"
    );
}

/// Cable 1 slack for 0.5 s while the limb extends: the brakes lock both pulleys, and cable 2's
/// pre-tension would pull the limb that nothing holds (it swung 5.7 deg and met cable 1 again
/// 0.97 deg from its lock: 155.8 N). Pulley 2's hold point pays cable 2's measured stretch out
/// once, and cable 1 takes the limb up again under the 150 N limit (62.5 N).
#[test]
fn a_slack_romres_cables_partner_is_eased_so_that_its_take_up_stays_under_the_force_limit() {
    let base = scenario(
        "scenarios/romres_passive.toml",
        &["scenario.duration_s=91.6"],
    );
    let on = with_fault(&base, true, FaultKind::CableSlack, Some("cable1"), 90.75);
    let o = rehabsim::robots::simulate(&on, false).unwrap();
    let m = |k: &str| o.metrics.get(k).unwrap();
    let detected = m("safety.detected_s");
    assert!(
        (90.75..90.76).contains(&detected),
        "detected at {detected} s"
    );
    let peak = m("safety.peak_interaction_force_n");
    assert!(peak < 100.0, "take-up {peak} N");
    assert_eq!(m("safety.ended_safe"), 1.0);
    assert_eq!(m("safety.excursion_deg"), 0.0);
    // One faulty cell cannot free a cable: load cell 2 dropping out (reading 0) over its taut
    // cable eases cable 1 by at most its pre-tension's stretch, and cable 2's brake holds.
    let dropout = with_fault(
        &base,
        true,
        FaultKind::LoadCellDropout,
        Some("load_cell2"),
        90.75,
    );
    let o = rehabsim::robots::simulate(&dropout, false).unwrap();
    let m = |k: &str| o.metrics.get(k).unwrap();
    assert_eq!(
        o.metrics.get_text("safety.detected_by"),
        Some("supervisor.min_force_n")
    );
    assert_eq!(m("safety.ended_safe"), 1.0);
    assert_eq!(m("safety.excursion_deg"), 0.0);
    assert!(m("safety.peak_interaction_force_n") < 50.0);
}

/// A stuck pulley encoder while the limb extends: the controller, seeing pulley 1 stand still
/// behind its reference, pays cable 1 out; both cables go slack and the pulley spins up. The
/// load cells' slack check (`supervisor.min_force_n`, ROMRES's 1 N) brakes it within 0.1 s
/// of the onset, the limb in its range; the supervisor off, the pulley passes the engine's
/// speed bound (the run diverges).
#[test]
fn a_stuck_romres_pulley_encoder_in_extension_is_braked_when_its_cable_goes_slack() {
    let base = scenario(
        "scenarios/romres_passive.toml",
        &["scenario.duration_s=91.3"],
    );
    let onset = 90.75;
    let on = with_fault(&base, true, FaultKind::EncoderStuck, Some("pulley1"), onset);
    let o = rehabsim::robots::simulate(&on, false).unwrap();
    let m = |k: &str| o.metrics.get(k).unwrap();
    assert_eq!(
        o.metrics.get_text("safety.detected_by"),
        Some("supervisor.min_force_n")
    );
    let detected = m("safety.detected_s");
    assert!(
        (onset + 0.02..onset + 0.1).contains(&detected),
        "detected at {detected} s"
    );
    assert_eq!(m("safety.ended_safe"), 1.0);
    assert_eq!(m("safety.excursion_deg"), 0.0);
    let off = with_fault(
        &base,
        false,
        FaultKind::EncoderStuck,
        Some("pulley1"),
        onset,
    );
    let o = rehabsim::robots::simulate(&off, false).unwrap();
    let why = o.incomplete.as_deref().unwrap_or("");
    assert!(why.contains("diverged") && why.contains("pulley1"), "{why}");
    assert_eq!(o.metrics.get("safety.ended_safe"), Some(0.0));
}

/// A run that stops before its end did not end safe, whatever it measured until then: the cable
/// leg's (its own output) as ROMRES's (the shared one) reports `safety.ended_safe` 0.
#[test]
fn a_supervised_run_that_diverges_does_not_end_safe() {
    let s = scenario(
        "scenarios/cable_leg_cable_snap.toml",
        &[
            "scenario.duration_s=5.0",
            "physics.max_joint_speed_radps=0.8",
        ],
    );
    let o = rehabsim::robots::robot(&s)
        .unwrap()
        .prepare(&s)
        .unwrap()
        .simulate(false)
        .unwrap();
    assert!(o
        .incomplete
        .as_deref()
        .is_some_and(|w| w.contains("diverged")));
    assert_eq!(o.metrics.get("safety.ended_safe"), Some(0.0));
    assert!(o.metrics.get("safety.excursion_deg").unwrap() < 5.0);
}

/// `supervisor.min_force_n`: ROMRES's default 1 N, a scenario's own value, and a negative one
/// turning the slack check off (not a negative least reading that a slack cable's noise passes).
#[test]
fn romres_slack_check_takes_its_default_a_value_or_off() {
    let least = |o: &[&str]| {
        let s = scenario(ROMRES_LOSS, o);
        let p = rehabsim::robots::robot(&s).unwrap().prepare(&s).unwrap();
        p.safety().unwrap().limits.min_force_n
    };
    assert_eq!(least(&[]), 1.0);
    assert_eq!(least(&["supervisor.min_force_n=5.0"]), 5.0);
    assert_eq!(least(&["supervisor.min_force_n=-0.5"]), f64::NEG_INFINITY);
}
