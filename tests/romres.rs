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
fn the_disturbance_observer_halves_the_tracking_error_and_lets_a_push_through_friction() {
    let on = &run("romres_passive", &[]).metrics;
    let off = &run("romres_passive", &["controller.disturbance_observer=false"]).metrics;
    let (e_on, e_off) = (
        get(on, "pulley1_tracking_rms_rad"),
        get(off, "pulley1_tracking_rms_rad"),
    );
    assert!(e_on <= 0.5 * e_off, "on {e_on}, off {e_off}");
    // Figs. 23-24: without the observer the 2.5 N push does not turn the pulleys past their
    // friction; with it, it does.
    let on = &run("romres_assisted", &[]).metrics;
    let off = &run(
        "romres_assisted",
        &["controller.disturbance_observer=false"],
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

#[test]
fn the_subject_reproduces_table_b1() {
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
        assert!(e.iter().all(|m| m.max_rel_error > 1.0), "{label}: {e:?}");
    }
    // The energy book and the strain are reported.
    assert!(report
        .notes
        .iter()
        .any(|(n, v)| n.contains("strain") || v.contains("strain")));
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

#[test]
fn the_step_test_separates_stable_oscillating_and_not_reaching() {
    let class = |k: f64, d: f64| {
        let k = format!("controller.k_high_nm_per_rad={k}");
        let d = format!("controller.d_high_nms_per_rad={d}");
        let path = common::repo("scenarios/romres_step.toml");
        let scenario = Scenario::load(&path, &[k, d]).unwrap();
        let o = simulate(&scenario, false).unwrap();
        o.metrics.get_text("classification").unwrap().to_string()
    };
    // Table II's gains are stable; no spring never reaches the target; a stiff spring over a
    // sampled derivative chatters; a heavy damper over a soft spring creeps short of it.
    assert_eq!(class(0.1101, 4.17e-3), "stable");
    assert_eq!(class(0.0, 4.17e-3), "not_reaching");
    assert_eq!(class(50.0, 4.17e-3), "oscillating");
    assert_eq!(class(0.1, 0.05), "oscillating");
    assert_eq!(class(0.005, 0.02), "not_reaching");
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
}

fn settings() -> MachineSettings {
    MachineSettings {
        theta_min: 60f64.to_radians(),
        theta_max: 120f64.to_radians(),
        f_aa_n: 2.0,
        f_sa_n: -20.0,
        speed_radps: 0.8f64.to_radians(),
        impulse_period_s: 10.0,
        impulse_duration_s: 0.25,
        impulse_speed_radps: 0.8f64.to_radians(),
        spasticity_speed_radps: 0.8f64.to_radians(),
        release: 0.5,
        range_tolerance: 2f64.to_radians(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Forces between the thresholds (signed along the motion, as the machine compares them:
    /// F_sa < f < F_aa) never enter a force state, whatever the angles; the
    /// velocity reference never exceeds the fastest the settings allow; the machine is always
    /// in one of its ten states.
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
            prop_assert!((1..=10).contains(&out.state.number()));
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

    /// The tension PD's output is saturated at the limit for any error and error rate.
    #[test]
    fn the_tension_pd_never_exceeds_its_saturation(
        kp in 0.0f64..10.0, kd in 0.0f64..1.0, e in -1e4f64..1e4, de in -1e6f64..1e6,
        limit in 1e-4f64..10.0,
    ) {
        let r = Controller::tension_rate([kp, kd], e, de, limit);
        prop_assert!(r.abs() <= limit);
        prop_assert!(r.is_finite());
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
