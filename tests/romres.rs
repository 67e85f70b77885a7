//! ROMRES end to end (issue: the cable-and-elevator robot with its 10-state machine, in
//! physics): each acceptance figure asserted from the bundled scenarios' metrics, which measure
//! what the engine did; the identified geometry against the URDFs and the scenarios; the limb's
//! inertia against the anthropometry asset; the validation against Eq. (7); the Appendix B
//! table; the step test's classification; and property tests of the controller's invariants.

mod common;

use proptest::prelude::*;
use rehabsim::metrics::Metrics;
use rehabsim::robots::romres::controller::machine::{
    Direction, Machine, MachineSettings, Mode, State,
};
use rehabsim::robots::romres::controller::Controller;
use rehabsim::robots::{simulate, RunOutput};
use rehabsim::scenario::Scenario;
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

/// Runs are shared between the tests that read them: each scenario runs once.
fn run(name: &str, overrides: &[&str]) -> &'static RunOutput {
    static RUNS: OnceLock<Mutex<HashMap<String, &'static OnceLock<RunOutput>>>> = OnceLock::new();
    let key = format!("{name} {}", overrides.join(" "));
    let cell: &'static OnceLock<RunOutput> = {
        let mut runs = RUNS.get_or_init(Default::default).lock().unwrap();
        runs.entry(key)
            .or_insert_with(|| Box::leak(Box::new(OnceLock::new())))
    };
    cell.get_or_init(|| {
        let path = common::repo(&format!("scenarios/{name}.toml"));
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let scenario = Scenario::load(&path, &overrides).expect("scenario loads");
        simulate(&scenario, true).expect("runs")
    })
}

fn get(m: &Metrics, key: &str) -> f64 {
    m.get(key).unwrap_or_else(|| panic!("no metric {key}"))
}

/// A metric the run reports with nothing to measure (null in JSON, "–" in tables).
fn assert_absent(m: &Metrics, keys: &[&str]) {
    for key in keys {
        assert!(m.is_absent(key), "{key} should be absent: {:?}", m.0);
    }
}

/// The metrics of the pushes of each kind, and of the spasticity state.
const ASSIST_METRICS: [&str; 3] = [
    "assist_detection_latency_s",
    "undetected_assist_pushes",
    "max_assist_lead_deg",
];
const SPASTICITY_METRICS: [&str; 4] = [
    "spasticity_detection_latency_s",
    "undetected_spasticity_pushes",
    "max_spasticity_reversal_deg",
    "exercise_resumed_after_spasticity",
];

fn transitions(m: &Metrics, from: &str, to: &str) -> f64 {
    m.get_named("state_transitions", &format!("{from}->{to}"))
        .unwrap_or(0.0)
}

#[test]
fn passive_sweeps_the_range_in_whole_cycles_without_a_spurious_assist() {
    let m = &run("romres_passive", &[]).metrics;
    let (lo, hi) = (get(m, "range_min_deg"), get(m, "range_max_deg"));
    // The whole 60-120 deg range, and within 2 deg of it.
    assert!((58.0..=61.0).contains(&lo), "range min {lo}");
    assert!((119.0..=122.0).contains(&hi), "range max {hi}");
    // Two cycles (the calibration's and the exercise's): both ends reached twice.
    assert_eq!(
        transitions(m, "flexion_passive", "extension_passive"),
        2.0,
        "{m:?}"
    );
    assert_eq!(transitions(m, "extension_passive", "flexion_passive"), 2.0);
    // Under load-cell noise (0.25 N per reading) no push is imagined.
    assert_eq!(get(m, "spurious_assist_transitions"), 0.0);
    assert_eq!(
        m.get_named(
            "state_transitions",
            "flexion_passive->flexion_active_assisted"
        ),
        None
    );
    // The elevators keep the cables perpendicular.
    assert!(get(m, "elevator_tracking_rms_mm") <= 5.0, "{m:?}");
    assert!(get(m, "max_cable_angle_to_normal_deg") <= 5.0, "{m:?}");
    assert!(get(m, "force_estimate_rms_err_n") <= 1.0, "{m:?}");
    assert!(get(m, "max_cable_strain_pct") < 1.0, "{m:?}");
    // The elastic cables' energy book closes: what the motors, drives and gravity put in is
    // what the rig holds and friction took, to within 0.1 %.
    assert!(get(m, "energy_book_residual_pct").abs() < 0.1, "{m:?}");
    // The dummy never pushes and the machine never enters a force state: the pushes' and the
    // spasticity's metrics have nothing to measure, and say so rather than 0.
    assert_absent(m, &ASSIST_METRICS);
    assert_absent(m, &SPASTICITY_METRICS);
}

#[test]
fn the_impulsive_reversals_show_in_the_pulley_encoder() {
    // Each impulse period (10 s), pulley 1 turns against the exercise's motion for a fraction
    // of a second: find those episodes in the recorded pulley angle.
    let o = run("romres_passive", &[]);
    let (t, psi) = (&o.trace.time_s, common::series(o, "pulley1_actual_rad"));
    let dt = t[1] - t[0];
    let look_back = (2.0 / dt) as usize;
    let mut short = Vec::new();
    let mut i = look_back;
    while i + 1 < psi.len() {
        let motion = (psi[i] - psi[i - look_back]).signum();
        if (psi[i + 1] - psi[i]) * motion < -1e-4 {
            let mut k = i;
            while k + 1 < psi.len() && (psi[k + 1] - psi[k]) * motion < -1e-5 {
                k += 1;
            }
            let length = t[k] - t[i];
            if length < 0.4 {
                short.push((t[i], length));
            }
            i = k + 1;
        } else {
            i += 1;
        }
    }
    // 33 periods in 330 s; a period that ends at a range limit reverses there instead.
    assert!(short.len() >= 28, "{} reversals: {short:?}", short.len());
    assert!(
        short.iter().all(|&(_, l)| (0.05..0.3).contains(&l)),
        "{short:?}"
    );
    // And the metric counts them from the engine's pulley too.
    assert!(get(&o.metrics, "impulse_reversals") >= 56.0);
}

#[test]
fn each_push_switches_to_active_assisted_within_a_tenth_of_a_second_and_the_limb_runs_ahead() {
    let m = &run("romres_assisted", &[]).metrics;
    assert_eq!(get(m, "undetected_assist_pushes"), 0.0, "{m:?}");
    let latency = get(m, "assist_detection_latency_s");
    assert!(latency > 0.0 && latency <= 0.1, "latency {latency}");
    // Five pushes, five entries, five returns to the passive state (tracking resumes).
    let entries = transitions(m, "flexion_passive", "flexion_active_assisted")
        + transitions(m, "extension_passive", "extension_active_assisted");
    let returns = transitions(m, "flexion_active_assisted", "flexion_passive")
        + transitions(m, "extension_active_assisted", "extension_passive");
    assert_eq!((entries, returns), (5.0, 5.0), "{m:?}");
    assert_eq!(get(m, "spurious_assist_transitions"), 0.0);
    // The low impedance lets the 2.5 N push carry the limb ahead of the passive reference.
    assert!(get(m, "max_assist_lead_deg") > 3.0, "{m:?}");
    assert!(get(m, "force_estimate_rms_err_n") <= 1.0, "{m:?}");
    assert!(get(m, "max_cable_strain_pct") < 1.0, "{m:?}");
    assert!(get(m, "elevator_tracking_rms_mm") <= 5.0, "{m:?}");
    assert!(get(m, "max_cable_angle_to_normal_deg") <= 5.0, "{m:?}");
    // Pushes along the motion only: no spasticity to measure.
    assert_absent(m, &SPASTICITY_METRICS);
}

#[test]
fn each_spastic_event_reverses_the_motion_within_a_tenth_of_a_second_and_the_exercise_resumes() {
    let o = run("romres_spasticity", &[]);
    let m = &o.metrics;
    assert_eq!(get(m, "undetected_spasticity_pushes"), 0.0, "{m:?}");
    let latency = get(m, "spasticity_detection_latency_s");
    assert!(latency > 0.0 && latency <= 0.1, "latency {latency}");
    // The limb goes back against its previous direction, and the exercise picks up again.
    assert!(get(m, "max_spasticity_reversal_deg") > 2.0, "{m:?}");
    assert_eq!(get(m, "exercise_resumed_after_spasticity"), 2.0, "{m:?}");
    assert!(get(m, "max_cable_strain_pct") < 1.0, "{m:?}");
    // Pushes against the motion only: no assist to measure.
    assert_absent(m, &ASSIST_METRICS);
    // No impulse in the spasticity state: the state-number series shows it, and the pulley
    // does not reverse while in it.
    let state = common::series(o, "state_number");
    let psi = common::series(o, "pulley1_actual_rad");
    let mut sign_changes = 0;
    let mut last = 0.0f64;
    for k in 1..state.len() {
        let spastic = matches!(state[k] as u8, 4 | 5 | 9 | 10);
        if !spastic || !matches!(state[k - 1] as u8, 4 | 5 | 9 | 10) {
            last = 0.0;
            continue;
        }
        let d = psi[k] - psi[k - 1];
        if d.abs() > 1e-4 {
            if last != 0.0 && d.signum() != last {
                sign_changes += 1;
            }
            last = d.signum();
        }
    }
    assert!(
        state.iter().any(|s| matches!(*s as u8, 4 | 5 | 9 | 10)),
        "never spastic"
    );
    assert_eq!(
        sign_changes, 0,
        "the pulley reversed within the spasticity state"
    );
}

#[test]
fn a_push_not_signed_by_the_motion_is_judged_by_the_motion_it_meets() {
    // A short exercise at ten times Table B.1's pace (a 16 s calibration), the dummy pushing
    // 25 N towards flexion (no `along_motion`) at 24 s, while the limb extends: against the
    // motion, a spastic push. It is answered as one, the limb reversed until it reaches the
    // range's end, and the exercise resumes from the position limit when the push ends.
    let push = "scripted.push=[{start_s=24.0, duration_s=2.0, force_n=25.0}]";
    let o = run(
        "romres_passive",
        &[
            "exercise.speed_deg_per_s=8",
            "exercise.impulse_speed_deg_per_s=8",
            "controller.calibration_s=16",
            "scenario.duration_s=30",
            push,
        ],
    );
    let m = &o.metrics;
    assert_eq!(get(m, "undetected_spasticity_pushes"), 0.0, "{m:?}");
    assert!(get(m, "spasticity_detection_latency_s") <= 0.1, "{m:?}");
    assert_eq!(
        transitions(m, "extension_spasticity", "extension_spasticity_limit"),
        1.0,
        "{m:?}"
    );
    assert_eq!(get(m, "exercise_resumed_after_spasticity"), 1.0, "{m:?}");
    assert!(get(m, "max_spasticity_reversal_deg") > 10.0, "{m:?}");
    assert_absent(m, &ASSIST_METRICS);
}

#[test]
fn the_disturbance_observer_halves_the_tracking_error_and_lets_a_push_through_friction() {
    // The first 40 s (the calibration and the first sweep up) show it: 0.006 against 0.25 rad.
    let on = &run("romres_passive", &["scenario.duration_s=40"]).metrics;
    let off = &run(
        "romres_passive",
        &[
            "scenario.duration_s=40",
            "controller.disturbance_observer=false",
        ],
    )
    .metrics;
    let (e_on, e_off) = (
        get(on, "pulley1_tracking_rms_rad"),
        get(off, "pulley1_tracking_rms_rad"),
    );
    assert!(e_on <= 0.5 * e_off, "on {e_on}, off {e_off}");
    // Figs. 23-24: without the observer the 2.5 N push does not turn the pulleys past their
    // friction; with it, it does (the run without it ends 11 s after the push, at 175-179 s).
    let on = &run("romres_assisted", &[]).metrics;
    let off = &run(
        "romres_assisted",
        &[
            "scenario.duration_s=190",
            "controller.disturbance_observer=false",
        ],
    )
    .metrics;
    let (lead_on, lead_off) = (
        get(on, "max_assist_lead_deg"),
        get(off, "max_assist_lead_deg"),
    );
    assert!(
        lead_off < 0.5,
        "without the observer the limb led by {lead_off} deg"
    );
    assert!(lead_on > 3.0 && lead_on > 10.0 * lead_off.max(0.01));
}

/// Not an independent check: `identify.rs` fits Z, the elevators' zeros and the pulley radii
/// on Table B.1 itself, and the subject's URDF and scenario carry that fit (see
/// `the_identified_geometry_is_what_the_urdfs_and_scenarios_carry`). What this shows is that
/// the closed-loop run, its elevators and pulleys driven by the controller rather than set
/// from the geometry, lands on the table it was fitted to within the fit's own bounds (H within
/// 20 mm RMS, Ψ within 10 % RMS), and that its motor torques, which nothing was fitted to,
/// have the table's signs and magnitudes.
#[test]
fn the_subject_run_matches_table_b1_its_geometry_was_fitted_on() {
    let m = &run("romres_subject_passive", &[]).metrics;
    assert!(get(m, "table_b1_rows_matched") >= 8.0, "{m:?}");
    let h = get(m, "table_b1_h_rms_mm");
    let psi = get(m, "table_b1_psi_rel_rms");
    assert!(h <= 20.0, "H RMS {h} mm");
    assert!(psi <= 0.10, "psi relative RMS {psi}");
    // The motor torques beside the table's T1 (> 0) and T2 (< 0): the same signs and within
    // a factor of two.
    let t = |n: &str| {
        m.get_named("table_b1_mean_motor_torque_nm", n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    for (run, table) in [("t1_run", "t1_table"), ("t2_run", "t2_table")] {
        let (a, b) = (t(run), t(table));
        assert!(
            a * b > 0.0 && (a / b) < 2.0 && (a / b) > 0.5,
            "{run} {a} vs {b}"
        );
    }
}

#[test]
fn the_identified_geometry_is_what_the_urdfs_and_scenarios_carry() {
    let fit = rehabsim::robots::romres::identify::fit();
    let g = fit.geometry;
    // The fit itself: Table B.1 within the bounds.
    assert!(fit.h_rms_m < 0.020 && fit.psi_rel_rms < 0.10, "{fit:?}");
    for file in ["urdf/romres.urdf", "urdf/romres_subject.urdf"] {
        let robot =
            urdf_rs::read_from_string(&std::fs::read_to_string(common::repo(file)).unwrap())
                .unwrap();
        let joint = |n: &str| robot.joints.iter().find(|j| j.name == n).unwrap();
        let (e1, e2) = (joint("elevator1"), joint("elevator2"));
        // Pulley 2 at Z from the limb joint, pulley 1 X before it; the zeros above the joint.
        assert!((e2.origin.xyz[0] - g.z_m).abs() < 5e-4, "{file}: Z");
        assert!(
            (e1.origin.xyz[0] - (g.z_m - g.pulley_spacing_m)).abs() < 5e-4,
            "{file}: X"
        );
        assert!(
            (e1.origin.xyz[2] - g.zero_above_joint_m[0]).abs() < 5e-4,
            "{file}"
        );
        assert!(
            (e2.origin.xyz[2] - g.zero_above_joint_m[1]).abs() < 5e-4,
            "{file}"
        );
        let splint = joint("limb_splint");
        assert!((splint.origin.xyz[0] - g.limb_length_m).abs() < 1e-9);
    }
    for name in [
        "romres_passive",
        "romres_assisted",
        "romres_spasticity",
        "romres_subject_passive",
        "romres_subject_assisted",
        "romres_subject_spasticity",
        "romres_resisted",
        "romres_knee_passive",
        "romres_knee_assisted",
        "romres_knee_spasticity",
        "romres_knee_resisted",
        "romres_hip_passive",
        "romres_ankle_passive",
    ] {
        let text =
            std::fs::read_to_string(common::repo(&format!("scenarios/{name}.toml"))).unwrap();
        let v: toml::Value = toml::from_str(&text).unwrap();
        let r = v["model"]["pulley_radius_m"].as_array().unwrap();
        for i in 0..2 {
            let r = r[i].as_float().unwrap();
            assert!(
                (r - g.pulley_radius_m[i]).abs() < 1e-5,
                "{name}: r{}",
                i + 1
            );
        }
    }
}

/// de Leva's (1996) male segment row: mass %, COM %, radius of gyration % (sagittal).
fn de_leva(segment: &str) -> (f64, f64, f64) {
    let text =
        std::fs::read_to_string(common::repo("assets/anthropometry_de_leva_1996.csv")).unwrap();
    let row = text
        .lines()
        .find(|l| l.starts_with(&format!("{segment},")) && l.split(',').nth(3) == Some("M"))
        .unwrap();
    let f: Vec<f64> = row.split(',').skip(4).map(|x| x.parse().unwrap()).collect();
    (f[0] / 100.0, f[1] / 100.0, f[2] / 100.0)
}

fn limb_inertial(file: &str) -> (f64, f64, f64) {
    let robot =
        urdf_rs::read_from_string(&std::fs::read_to_string(common::repo(file)).unwrap()).unwrap();
    let limb = robot.links.iter().find(|l| l.name == "limb").unwrap();
    (
        limb.inertial.mass.value,
        limb.inertial.origin.xyz[0],
        limb.inertial.inertia.iyy,
    )
}

#[test]
fn the_limbs_inertia_comes_from_the_anthropometry_asset() {
    // The dummy: a 75 kg man's forearm scaled to L = 0.46 m.
    let (mass, com, rg) = de_leva("Forearm");
    let (m, c, i) = limb_inertial("urdf/romres.urdf");
    assert!((m - mass * 75.0).abs() < 1e-3, "dummy mass {m}");
    assert!((c - com * 0.46).abs() < 1e-4, "dummy COM {c}");
    assert!((i - m * (rg * 0.46).powi(2)).abs() < 1e-5, "dummy I {i}");
    // The subject: forearm and hand of a 70 kg, 1.75 m man, de Leva's mean lengths (268.9 and
    // 86.2 mm at 1.741 m) scaled to his height.
    let (fm, fc, fr) = de_leva("Forearm");
    let (hm, hc, hr) = de_leva("Hand");
    let scale = 1.75 / 1.741;
    let (lf, lh) = (0.2689 * scale, 0.0862 * scale);
    let (m1, m2) = (fm * 70.0, hm * 70.0);
    let (c1, c2) = (fc * lf, lf + hc * lh);
    let mass = m1 + m2;
    let com = (m1 * c1 + m2 * c2) / mass;
    let inertia = m1 * ((fr * lf).powi(2) + (c1 - com).powi(2))
        + m2 * ((hr * lh).powi(2) + (c2 - com).powi(2));
    let (m, c, i) = limb_inertial("urdf/romres_subject.urdf");
    assert!((m - mass).abs() < 1e-3, "subject mass {m} vs {mass}");
    assert!((c - com).abs() < 1e-4, "subject COM {c} vs {com}");
    assert!((i - inertia).abs() < 1e-5, "subject I {i} vs {inertia}");
}

#[test]
fn validation_agrees_with_eq_7_and_checks_the_printed_equations() {
    let path = common::repo("scenarios/validate_romres_passive.toml");
    let scenario = Scenario::load(&path, &[]).unwrap();
    let (report, _) = rehabsim::robots::validate(&scenario).unwrap();
    // Within 0.1 in each coordinate's unit: degrees for the limb and the pulleys, millimetres
    // for the carriages.
    for (k, c) in report.coordinates.iter().enumerate() {
        let d = report.max_abs_diff[k];
        assert!(d <= 0.1, "{c}: {d} {:?}", report.units[k]);
    }
    assert!(report.coordinates.iter().any(|c| c == "limb"));
    assert!(report.coordinates.iter().any(|c| c == "elevator1"));
    let eq = |label: &str| -> Vec<&rehabsim::validate::Mismatch> {
        report
            .printed
            .iter()
            .filter(|m| m.equation == label)
            .collect()
    };
    // Eq. (7)'s entries and the reference equations (17)-(21) agree with the engine; the
    // printed (25)-(26) do not (tan(pi - theta) where -cot(theta) belongs).
    for label in ["(7)", "(17)-(18)", "(19)-(20)", "(21)"] {
        let e = eq(label);
        assert!(!e.is_empty(), "no check of Eq. {label}");
        assert!(
            e.iter()
                .all(|m| m.max_rel_error <= report.printed_tolerance),
            "{label}: {e:?}"
        );
    }
    for label in ["(25)", "(26)"] {
        let e = eq(label);
        assert!(!e.is_empty(), "no check of Eq. {label} as printed");
        assert!(e.iter().all(|m| m.max_rel_error > 1.0), "{label}: {e:?}");
    }
    // The replayed run's cables and energy book, as the note reports them: the cables taut at
    // least at their pre-tension's strain (39.2 N on EA = 10 kN) and below 1 %, holding
    // elastic energy, and the book closing to within 0.1 % of the energy exchanged.
    let (_, note) = report
        .notes
        .iter()
        .find(|(n, _)| n.starts_with("the replayed run"))
        .unwrap_or_else(|| panic!("no note on the replayed run: {:?}", report.notes));
    let after = |phrase: &str| -> f64 {
        note.split(phrase)
            .nth(1)
            .and_then(|rest| rest.split_whitespace().next())
            .and_then(|x| x.parse().ok())
            .unwrap_or_else(|| panic!("no figure after '{phrase}' in {note}"))
    };
    let strain_pct = after("max cable strain ");
    assert!(
        (0.999 * 100.0 * 39.2 / 10_000.0..1.0).contains(&strain_pct),
        "{note}"
    );
    assert!(after("peak elastic energy ") > 0.0, "{note}");
    let (residual, exchanged, pct) = (
        after("energy book residual "),
        after(" J of "),
        after("exchanged ("),
    );
    assert!(exchanged > 0.0 && pct < 0.1, "{note}");
    assert!(
        (pct - 100.0 * residual / exchanged).abs() <= 1e-2 * pct,
        "{note}"
    );
}

#[test]
fn the_appendix_b_table_has_the_papers_columns_and_rows() {
    let path = common::repo("scenarios/romres_passive.toml");
    let scenario = Scenario::load(&path, &[]).unwrap();
    let prepared = rehabsim::robots::prepare(&scenario).unwrap();
    assert!(prepared.has_table());
    let o = run("romres_passive", &[]);
    let table = prepared.table(o).unwrap();
    let mut lines = table.lines();
    let header = lines.next().unwrap();
    for col in [
        "time", "theta", "psi1", "psi2", "t1", "t2", "fp", "faa", "fsa", "h1", "h2",
    ] {
        assert!(
            header.to_lowercase().contains(col),
            "no column {col} in {header}"
        );
    }
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|x| x.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    // Every [metrics] table_period_s (15 s, Table B.1's spacing) over the 330 s run.
    assert!(rows.len() >= 20, "{} rows", rows.len());
    assert!(
        (rows[1][0] - rows[0][0] - 15.0).abs() < 1e-9,
        "{:?}",
        &rows[..2]
    );
    // No field prints as a negative zero: the subject's elevator 2 sits at the bottom of its
    // travel (H2 = 0, a hair below in the engine) for part of the cycle.
    let subject = common::repo("scenarios/romres_subject_passive.toml");
    let prepared_subject =
        rehabsim::robots::prepare(&Scenario::load(&subject, &[]).unwrap()).unwrap();
    let subject_table = prepared_subject
        .table(run("romres_subject_passive", &[]))
        .unwrap();
    assert!(subject_table.contains(",0.0\n"), "H2 never at 0");
    let negative_zero = |f: &str| {
        f.strip_prefix('-')
            .is_some_and(|r| !r.is_empty() && r.chars().all(|c| c == '0' || c == '.'))
    };
    assert!(
        !subject_table
            .lines()
            .flat_map(|l| l.split(','))
            .any(negative_zero),
        "a -0 in the table"
    );
    // The limb angle column stays within the exercise range (2 deg margin).
    assert!(rows.iter().all(|r| r[1] > 58.0 && r[1] < 122.0));
}

/// `[step]` of `romres_step.toml`, and its run's length.
struct StepTest {
    step_rad: f64,
    at_s: f64,
    settle_s: f64,
    tolerance_rad: f64,
    crossings_per_s: f64,
    duration_s: f64,
    max_torque_nm: f64,
}

fn step_test() -> StepTest {
    let text = std::fs::read_to_string(common::repo("scenarios/romres_step.toml")).unwrap();
    let v: toml::Value = toml::from_str(&text).unwrap();
    let f = |section: &str, key: &str| v[section][key].as_float().unwrap();
    StepTest {
        step_rad: f("step", "step_rad"),
        at_s: f("step", "at_s"),
        settle_s: f("step", "settle_s"),
        tolerance_rad: f("step", "reach_tolerance_rad"),
        crossings_per_s: f("step", "oscillation_crossings_per_s"),
        duration_s: f("scenario", "duration_s"),
        max_torque_nm: f("controller", "max_torque_nm"),
    }
}

/// The step test at the gains `k` (N·m/rad) and `d` (N·m·s/rad), its trace sampled at every
/// control step (1 ms).
fn step_run(k: f64, d: f64) -> RunOutput {
    let path = common::repo("scenarios/romres_step.toml");
    let overrides = vec![
        format!("controller.k_high_nm_per_rad={k}"),
        format!("controller.d_high_nms_per_rad={d}"),
        "record.sample_period_s=0.001".to_string(),
    ];
    simulate(&Scenario::load(&path, &overrides).unwrap(), true).unwrap()
}

/// Section 5.1's figures of pulley 1's step response as its recorded angle shows them.
#[derive(Debug)]
struct StepFigures {
    /// The farthest past the target after the step (0: never past it), rad.
    overshoot: f64,
    /// The mean |error| over the last half second, rad.
    final_error: f64,
    /// Sign changes of the error (outside a tenth of the tolerance) after the settling time.
    crossings: f64,
    /// How long that window is, s.
    window_s: f64,
    /// The last half second's path less its net displacement, rad.
    back_and_forth: f64,
    /// The largest change between two samples in the last half second, rad.
    largest_step: f64,
    /// The last sample's |error|, rad, and how many samples the last half second holds.
    last_error: f64,
    last_samples: usize,
}

fn step_figures(o: &RunOutput, st: &StepTest) -> StepFigures {
    let t = &o.trace.time_s;
    let psi = common::series(o, "pulley1_actual_rad");
    let dt = t[1] - t[0];
    // The first sample is the initial state: the target is the step from there.
    let target = psi[0] + st.step_rad;
    let error = |k: usize| psi[k] - target;
    let after = |from: f64| (0..t.len()).filter(move |&k| t[k] >= from);
    let overshoot = after(st.at_s)
        .map(|k| st.step_rad.signum() * error(k))
        .fold(0.0, f64::max);
    let (mut crossings, mut sign, mut n) = (0.0, 0.0, 0);
    for k in after(st.at_s + st.settle_s) {
        n += 1;
        let e = error(k);
        let s = if e.abs() > 0.1 * st.tolerance_rad {
            e.signum()
        } else {
            0.0
        };
        if s != 0.0 {
            if sign != 0.0 && s != sign {
                crossings += 1.0;
            }
            sign = s;
        }
    }
    let last: Vec<usize> = after(st.duration_s - 0.5).collect();
    let final_error = last.iter().map(|&k| error(k).abs()).sum::<f64>() / last.len() as f64;
    let steps: Vec<f64> = last
        .windows(2)
        .map(|w| (psi[w[1]] - psi[w[0]]).abs())
        .collect();
    let net = (psi[last[last.len() - 1]] - psi[last[0]]).abs();
    StepFigures {
        overshoot,
        final_error,
        crossings,
        window_s: n as f64 * dt,
        back_and_forth: (steps.iter().sum::<f64>() - net).max(0.0),
        largest_step: steps.iter().copied().fold(0.0, f64::max),
        last_error: error(last[last.len() - 1]).abs(),
        last_samples: last.len(),
    }
}

/// The step test's classification and its figures against what the trace of pulley 1 shows.
/// The judge watches the engine after every physics step, the trace at every control step
/// before it: the judge sees one state more, the one at the run's end, so its figures may
/// differ from the trace's by what one more sample can add.
#[test]
fn the_step_tests_classification_and_figures_are_what_the_pulleys_trace_shows() {
    let st = step_test();
    // Table II's gains are stable; no spring never reaches the target; a stiff spring over a
    // sampled derivative chatters, and so does a heavy sampled damper; a heavy damper over a
    // soft spring creeps short of the target.
    for (k, d, want) in [
        (0.1101, 4.17e-3, "stable"),
        (0.0, 4.17e-3, "not_reaching"),
        (50.0, 4.17e-3, "oscillating"),
        (0.1, 0.05, "oscillating"),
        (0.005, 0.02, "not_reaching"),
    ] {
        let o = step_run(k, d);
        let m = &o.metrics;
        let class = m.get_text("classification").unwrap();
        assert_eq!(class, want, "K {k}, D {d}: {m:?}");
        let code = get(m, "step_class_code");
        assert_eq!(
            code,
            ["stable", "oscillating", "not_reaching"]
                .iter()
                .position(|c| *c == class)
                .unwrap() as f64
        );
        let tr = step_figures(&o, &st);
        let slack = tr.largest_step;
        let case = format!("K {k}, D {d}: {tr:?} vs {m:?}");
        // The overshoot: the trace's, or one sample more.
        let overshoot = get(m, "step_overshoot_rad");
        assert!(
            overshoot >= tr.overshoot && overshoot <= tr.overshoot + slack,
            "{case}"
        );
        // The mean final error: one more |error| (at most the last traced one and a step
        // more) in the mean moves it by at most its distance from the mean over n + 1.
        let final_error = get(m, "step_final_error_rad");
        let bound = (tr.last_error + slack + tr.final_error) / (tr.last_samples + 1) as f64;
        assert!((final_error - tr.final_error).abs() <= bound, "{case}");
        // The sign changes, to the one the last state may add.
        let crossings = get(m, "step_crossings_per_s") * (tr.window_s + 0.001);
        assert!((crossings - tr.crossings).abs() <= 1.0 + 1e-9, "{case}");
        let back_and_forth = get(m, "step_back_and_forth_rad");
        assert!(
            (back_and_forth - tr.back_and_forth).abs() <= 2.0 * slack + 1e-12,
            "{case}"
        );
        // The verdict follows from the trace's figures.
        let rate = tr.crossings / tr.window_s;
        let oscillates = rate > st.crossings_per_s || tr.back_and_forth > st.tolerance_rad;
        let reaches = tr.final_error <= st.tolerance_rad;
        let from_trace = match (oscillates, reaches) {
            (true, _) => "oscillating",
            (false, false) => "not_reaching",
            (false, true) => "stable",
        };
        assert_eq!(from_trace, class, "{case}");
        // The cables are untied, the machine held, the calibration not over in 3 s: nothing to
        // measure there.
        assert_absent(
            m,
            &[
                "force_estimate_rms_err_n",
                "max_cable_strain_pct",
                "max_cable_elastic_energy_j",
                "impulse_reversals",
                "spurious_assist_transitions",
            ],
        );
        // The peak motor torque is the largest command the trace holds (every control step
        // is sampled), never above the motors' limit, and at it where the pulley chatters.
        for (i, series) in ["motor1_nm", "motor2_nm"].iter().enumerate() {
            let peak = m
                .get_named("peak_motor_torque_nm", &format!("pulley{}", i + 1))
                .unwrap();
            let traced = common::series(&o, series)
                .iter()
                .map(|x| x.abs())
                .fold(0.0, f64::max);
            assert_eq!(peak, traced, "{case}");
            assert!(peak <= st.max_torque_nm, "{case}");
        }
    }
}

#[test]
fn the_peak_motor_torque_is_the_largest_the_engine_received_and_saturates_at_the_motors_limit() {
    let st = step_test();
    let peak_at = |k: f64| {
        let path = common::repo("scenarios/romres_step.toml");
        let overrides = vec![format!("controller.k_high_nm_per_rad={k}")];
        let scenario = Scenario::load(&path, &overrides).unwrap();
        let setup = rehabsim::robots::romres::Setup::new(&scenario).unwrap();
        // Every physics step's loads from the start: the torques the engine was given.
        let (o, loads) = setup.record_loads(0.0).unwrap();
        assert_eq!(loads.steps.len() as u64, o.physics_steps);
        (0..2)
            .map(|i| {
                let given = loads
                    .steps
                    .iter()
                    .map(|l| l.motor_nm[i].abs())
                    .fold(0.0, f64::max);
                let peak = o
                    .metrics
                    .get_named("peak_motor_torque_nm", &format!("pulley{}", i + 1))
                    .unwrap();
                assert_eq!(peak, given, "K {k}, pulley {}", i + 1);
                peak
            })
            .collect::<Vec<f64>>()
    };
    // Table II's gains ask for a fraction of the motors' torque; a stiff spring asks for more
    // than they have (50 N·m/rad × 0.5 rad, times I/M_d), and gets their limit exactly.
    let gentle = peak_at(0.1101);
    assert!(
        gentle[0] > 0.0 && gentle[0] < 0.1 * st.max_torque_nm,
        "{gentle:?}"
    );
    let stiff = peak_at(50.0);
    assert_eq!(stiff[0], st.max_torque_nm, "{stiff:?}");
}

#[test]
fn same_scenario_and_seed_give_bit_identical_runs() {
    let path = common::repo("scenarios/romres_assisted.toml");
    let overrides = vec!["scenario.duration_s=200.0".to_string()];
    let a = simulate(&Scenario::load(&path, &overrides).unwrap(), true).unwrap();
    let b = simulate(&Scenario::load(&path, &overrides).unwrap(), true).unwrap();
    // Bit for bit (the CSV writes each value's shortest exact form; NaN, the force estimate
    // while calibrating, would defeat ==).
    let csv = |o: &RunOutput| rehabsim::record::csv::to_csv(&o.trace);
    assert_eq!(csv(&a), csv(&b));
    assert_eq!(a.trace.events, b.trace.events);
    assert_eq!(a.metrics.rows(), b.metrics.rows());
    // Of the five pushes (175, 200, 225, 262 and 290 s) only the first begins before the
    // shortened run's end: it is answered, and the others, which never happened, count
    // neither as answered nor as missed.
    let m = &a.metrics;
    assert_eq!(
        transitions(m, "flexion_passive", "flexion_active_assisted")
            + transitions(m, "extension_passive", "extension_active_assisted"),
        1.0,
        "{m:?}"
    );
    assert_eq!(get(m, "undetected_assist_pushes"), 0.0, "{m:?}");
    assert!(get(m, "assist_detection_latency_s") <= 0.1, "{m:?}");
}

#[test]
fn metric_names_lists_every_key_a_run_writes() {
    let step = step_run(0.1101, 4.17e-3);
    for (name, o) in [
        ("romres_passive", run("romres_passive", &[])),
        ("romres_assisted", run("romres_assisted", &[])),
        ("romres_spasticity", run("romres_spasticity", &[])),
        ("romres_subject_passive", run("romres_subject_passive", &[])),
        ("romres_step", &step),
    ] {
        let path = common::repo(&format!("scenarios/{name}.toml"));
        let names = rehabsim::robots::prepare(&Scenario::load(&path, &[]).unwrap())
            .unwrap()
            .metric_names();
        for (key, _) in o.metrics.rows() {
            // The transitions are named by the states a run visits.
            if !key.starts_with("state_transitions.") {
                assert!(names.contains(&key), "{name}: {key} not in {names:?}");
            }
        }
    }
}

fn settings() -> MachineSettings {
    MachineSettings {
        theta_min: 60f64.to_radians(),
        theta_max: 120f64.to_radians(),
        f_aa_n: 2.0,
        f_sa_n: -20.0,
        speed_radps: 0.8f64.to_radians(),
        calibration_speed_radps: 0.8f64.to_radians(),
        impulse_period_s: 10.0,
        impulse_duration_s: 0.25,
        impulse_speed_radps: 0.8f64.to_radians(),
        spasticity_speed_radps: 0.8f64.to_radians(),
        assist_speed_radps: 0.8f64.to_radians(),
        resists: false,
        release: 0.5,
        range_tolerance: 2f64.to_radians(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Forces between the thresholds (signed along the motion, as the machine compares them:
    /// F_sa < f < F_aa) never enter a force state, whatever the angles; the
    /// velocity reference never exceeds the fastest the settings allow.
    #[test]
    fn forces_between_the_thresholds_never_enter_a_force_state(
        steps in proptest::collection::vec((50.0f64..130.0, -19.9f64..1.99), 1..400),
    ) {
        let s = settings();
        let mut m = Machine::new(s, 62f64.to_radians());
        let fastest = s.speed_radps.max(s.impulse_speed_radps).max(s.spasticity_speed_radps);
        for (theta_deg, along) in steps {
            let f = m.state().direction.sign() * along;
            let out = m.step(0.05, theta_deg.to_radians(), Some(f));
            prop_assert!(matches!(out.state.mode, Mode::Passive | Mode::PassiveOutside), "{:?}", out.state);
            prop_assert!(out.limb_rate.abs() <= fastest * (1.0 + 1e-12));
        }
    }

    /// Outside the range by more than its tolerance, the machine always drives the limb back
    /// towards the range, whatever the force.
    #[test]
    fn outside_the_range_the_limb_is_always_brought_back(
        theta_deg in prop_oneof![30.0f64..57.9, 122.1f64..150.0],
        f in -40.0f64..40.0,
    ) {
        let mut m = Machine::new(settings(), 90f64.to_radians());
        // Put the machine in a running state first.
        let _ = m.step(0.01, 90f64.to_radians(), Some(0.0));
        let theta = theta_deg.to_radians();
        let mut out = m.step(0.01, theta, Some(f));
        for _ in 0..3 {
            out = m.step(0.01, theta, Some(f));
        }
        let inwards = if theta_deg < 60.0 { 1.0 } else { -1.0 };
        prop_assert!(out.limb_rate * inwards > 0.0, "{:?} at {theta_deg} deg, {f} N", out);
    }

    /// The tension PD's output is the PD of the error, kp e + kd ė, where that lies within
    /// the limit, and the limit with the PD's sign beyond it: for any error and error rate.
    #[test]
    fn the_tension_pd_is_a_pd_saturated_at_its_limit(
        kp in 0.0f64..10.0, kd in 0.0f64..1.0, e in -1e4f64..1e4, de in -1e6f64..1e6,
        limit in 1e-4f64..10.0,
    ) {
        let r = Controller::tension_rate([kp, kd], e, de, limit);
        let pd = kp * e + kd * de;
        if pd.abs() <= limit {
            prop_assert_eq!(r, pd);
        } else {
            prop_assert_eq!(r, limit * pd.signum());
        }
    }
}

#[test]
fn the_machine_states_are_the_papers_ten() {
    let mut names: Vec<u8> = Vec::new();
    for mode in [
        Mode::Passive,
        Mode::PassiveOutside,
        Mode::ActiveAssisted,
        Mode::Spasticity,
        Mode::SpasticityLimit,
    ] {
        for direction in [Direction::Flexion, Direction::Extension] {
            names.push(State { mode, direction }.number());
        }
    }
    names.sort_unstable();
    assert_eq!(names, (1..=10).collect::<Vec<u8>>());
}

#[test]
fn the_bundled_sweep_maps_figure_11() {
    // The whole sweep through the binary: 165 step tests, the map as a PNG, and the three
    // regions in results.csv, Table II's gains among the stable ones.
    let out = tempfile::tempdir().unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_rehabsim"))
        .arg("sweep")
        .arg(common::repo("scenarios/sweep_romres_impedance.toml"))
        .arg("--out")
        .arg(out.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let png = std::fs::read(out.path().join("classification.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let csv = std::fs::read_to_string(out.path().join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (k, d, class) = (
        col("controller.k_high_nm_per_rad"),
        col("controller.d_high_nms_per_rad"),
        col("classification"),
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 165);
    let count = |c: &str| rows.iter().filter(|r| r[class] == c).count();
    let (stable, oscillating, short) =
        (count("stable"), count("oscillating"), count("not_reaching"));
    assert_eq!(stable + oscillating + short, 165);
    assert!(
        stable > 50 && oscillating > 10 && short > 10,
        "{stable} {oscillating} {short}"
    );
    // The stable region's neighbours of Table II's K_high 0.11, D_high 0.0042.
    let at = |kv: f64, dv: f64| {
        rows.iter()
            .find(|r| r[k].parse::<f64>().unwrap() == kv && r[d].parse::<f64>().unwrap() == dv)
            .map(|r| r[class])
            .unwrap()
    };
    assert_eq!(at(0.1, 0.004), "stable");
    assert_eq!(at(0.2, 0.004), "stable");
    assert_eq!(at(0.0, 0.004), "not_reaching");
    assert_eq!(at(50.0, 0.004), "oscillating");
}
