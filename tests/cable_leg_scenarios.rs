//! The bundled cable-leg scenarios end to end: the paper's settings keep every cable limit and
//! leave cable 1 slack at f_min as in Figs. 8 and 12; the improved controller meets all three of
//! the paper's steady-state figures in both modes; runs are bit-identical for the same seed; the
//! recording is a valid `.rrd` holding the leg, the cables and every signal.

mod common;

use rehabsim::robots::{simulate, RunOutput};
use rehabsim::scenario::Scenario;

fn run(name: &str, overrides: &[&str], trace: bool) -> RunOutput {
    let path = common::repo(&format!("scenarios/{name}.toml"));
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let scenario = Scenario::load(&path, &overrides).expect("scenario loads");
    simulate(&scenario, trace).expect("runs")
}

fn ss(o: &RunOutput) -> [f64; 3] {
    ["thigh", "knee", "shank_abs"].map(|n| {
        o.metrics
            .get(&format!("ss_max_abs_err_{n}_deg"))
            .expect("metric")
    })
}

#[test]
fn paper_settings_keep_the_cable_limits_and_cable_1_slack() {
    for name in ["cable_leg_passive", "cable_leg_active_assistive"] {
        let o = run(name, &[], false);
        assert_eq!(o.metrics.get("cable_limit_violations"), Some(0.0), "{name}");
        assert_eq!(
            o.metrics.get_named("time_at_f_min_fraction", "cable1"),
            Some(1.0),
            "{name}: cable 1 should never leave f_min"
        );
        assert_eq!(o.metrics.get_named("peak_force_n", "cable1"), Some(0.1));
        // Cable 2 lifts the thigh: it carries the load (Fig. 8a).
        assert!(o.metrics.get_named("peak_force_n", "cable2").unwrap() > 30.0);
        // Tracking is in the paper's range (the figures themselves are in the notes).
        let e = ss(&o);
        assert!(e.iter().all(|x| *x < 2.0), "{name}: {e:?}");
        assert_eq!(o.physics_steps, 20_000);
    }
}

#[test]
fn improved_controller_meets_the_papers_passive_figures() {
    let o = run("cable_leg_passive_improved", &[], false);
    let e = ss(&o);
    assert!(e[0] <= 0.3 && e[1] <= 1.05 && e[2] <= 0.7, "{e:?}");
    assert_eq!(o.metrics.get("cable_limit_violations"), Some(0.0));
    assert_eq!(
        o.metrics.get_named("time_at_f_min_fraction", "cable1"),
        Some(1.0)
    );
}

#[test]
fn improved_controller_meets_the_papers_active_assistive_figures() {
    let o = run("cable_leg_active_assistive_improved", &[], false);
    let e = ss(&o);
    assert!(e[0] <= 0.27 && e[1] <= 0.45 && e[2] <= 0.15, "{e:?}");
    assert_eq!(o.metrics.get("cable_limit_violations"), Some(0.0));
    // The patient does a real share of the work, inside App. B's 20-60 % band of the passive
    // cable torques.
    let share = o.metrics.get("patient_torque_share").unwrap();
    assert!((0.15..0.6).contains(&share), "patient share {share}");
}

#[test]
fn the_torque_estimate_recovers_the_bodys_torques_from_meters_that_read_the_engine() {
    // Eq. (18) from the torque meters of Eq. (17), which read the engine's motion: one control
    // step late, τ̂ is the patient's and the natural resistive torques, to within what the
    // engine's discrete step does differently from the model (about 0.012 N m at the hip),
    // which is small against the patient's torque but not zero: the meters are not the
    // model's algebra.
    let o = run("cable_leg_active_assistive", &[], true);
    for joint in ["hip", "knee"] {
        let est = common::series(&o, &format!("estimate_{joint}_nm"));
        let patient = common::series(&o, &format!("patient_{joint}_nm"));
        let resistive = common::series(&o, &format!("resistive_{joint}_nm"));
        let rms = |v: &mut dyn Iterator<Item = f64>| {
            let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
            (s / n as f64).sqrt()
        };
        let miss = rms(&mut (2..est.len()).map(|k| est[k] - patient[k - 1] - resistive[k - 1]));
        let body = rms(&mut patient.iter().copied());
        assert!(body > 0.3, "{joint}: the patient works ({body} N m RMS)");
        assert!(
            miss < 0.01 * body,
            "{joint}: τ̂ misses the body's torque by {miss} N m RMS"
        );
        assert!(
            miss > 1e-5,
            "{joint}: τ̂ equals the truth exactly ({miss}): an oracle"
        );
    }
    // In passive mode the patient applies nothing, and τ̂ sees only what the engine does beyond
    // the model: small against the cable torques.
    let p = run("cable_leg_passive", &["scenario.duration_s=4"], true);
    let est = common::series(&p, "estimate_hip_nm");
    let cables = common::series(&p, "cables_hip_nm");
    let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert_eq!(peak(common::series(&p, "patient_hip_nm")), 0.0);
    assert!(
        peak(&est[1..]) < 0.01 * peak(cables),
        "{} vs {}",
        peak(est),
        peak(cables)
    );
}

#[test]
fn same_scenario_and_seed_give_bit_identical_results() {
    let set = [
        "scenario.duration_s=3",
        "sensors.angle_noise_rad=0.001",
        "sensors.torque_noise_nm=0.05",
        "controller.model_parameter_error=0.05",
    ];
    // Two simulations, passive references included: nothing kept from the first run is
    // replayed in the second.
    rehabsim::robots::forget_kept();
    let a = run("cable_leg_active_assistive", &set, true);
    rehabsim::robots::forget_kept();
    let b = run("cable_leg_active_assistive", &set, true);
    assert_eq!(a.metrics, b.metrics);
    assert_eq!(a.trace, b.trace);
    // And the seed matters: another seed draws other noise.
    let mut other = set.to_vec();
    other.push("scenario.seed=99");
    let c = run("cable_leg_active_assistive", &other, false);
    assert_ne!(a.metrics, c.metrics);
}

/// A controller that asks for more than the cables' capacity, and a jump beyond Δf_max.
struct Overreaching {
    inner: rehabsim::robots::cable_leg::controller::Controller,
    k: u32,
}

impl rehabsim::cosim::Controller for Overreaching {
    type Sensors = rehabsim::robots::cable_leg::controller::Sensors;
    type Command = rehabsim::robots::cable_leg::controller::Command;
    fn update(&mut self, s: &Self::Sensors) -> Self::Command {
        let mut cmd = self.inner.update(s);
        self.k += 1;
        // Three periods with cable 2 at 150 N (above f_max = 100 N, and a jump of up to 150 N).
        if (50..53).contains(&self.k) {
            cmd.forces_n[1] = 150.0;
        }
        cmd
    }
}

#[test]
fn cable_limit_violations_count_what_the_plant_received() {
    let path = common::repo("scenarios/cable_leg_passive.toml");
    let s = Scenario::load(&path, &["scenario.duration_s=3".into()]).unwrap();
    let setup = rehabsim::robots::cable_leg::Setup::new(&s).unwrap();
    let honest = setup.run_with(setup.controller(), false).unwrap();
    assert_eq!(honest.metrics.get("cable_limit_violations"), Some(0.0));
    let planted = Overreaching {
        inner: setup.controller(),
        k: 0,
    };
    let o = setup.run_with(planted, false).unwrap();
    // The three periods at 150 N, and the period after them, whose drop back is a jump beyond
    // Δf_max: four periods in which the physics received a tension breaking a limit.
    assert_eq!(o.metrics.get("cable_limit_violations"), Some(4.0));
    assert_eq!(o.metrics.get_named("peak_force_n", "cable2"), Some(150.0));
}

#[test]
fn the_recording_holds_the_leg_the_cables_and_every_signal() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("leg.rrd");
    let path = common::repo("scenarios/cable_leg_passive.toml");
    let scenario = Scenario::load(
        &path,
        &[
            "scenario.duration_s=2".into(),
            "metrics.steady_state_from_s=1".into(),
        ],
    )
    .unwrap();
    let timed = rehabsim::cli::run_and_record(&scenario, Some(&rrd), false).unwrap();
    assert!(std::fs::metadata(&rrd).unwrap().len() > 10_000);
    assert!(!dir.path().join("leg.rrd.partial").exists());
    let summary = rehabsim::record::rerun::read_rrd(&rrd).unwrap();
    let samples = timed.output.trace.len() as u64;
    assert_eq!(samples, 200, "one sample per control step");
    // Each plot is one entity whose instances are its series; each track one entity whose
    // instances are its strips or points: (entity, component, instances per sample).
    for (path, component, per_sample) in [
        ("leg/body/segments", "LineStrips2D:strips", 2),
        ("leg/body/joints", "Points2D:positions", 2),
        ("leg/body/cuffs", "Points2D:positions", 4),
        ("leg/cables", "LineStrips2D:strips", 4),
        ("leg/cables", "LineStrips2D:colors", 4),
        ("leg/pull", "LineStrips2D:radii", 4),
        ("plots/angle_deg", "Scalars:scalars", 6),
        ("plots/rate_deg_s", "Scalars:scalars", 6),
        ("plots/error_deg", "Scalars:scalars", 3),
        ("plots/rate_error_deg_s", "Scalars:scalars", 3),
        ("plots/force_n", "Scalars:scalars", 4),
        ("plots/case", "Scalars:scalars", 1),
        ("plots/torque_nm", "Scalars:scalars", 8),
    ] {
        let key = format!("/{path}");
        let rows = summary.entities.get(&key).copied().unwrap_or(0);
        assert!(
            rows > 0,
            "entity {path} missing; have {:?}",
            summary.entities.keys()
        );
        if path.starts_with("plots/") {
            // One row per sample, plus the static style row.
            assert_eq!(rows, samples + 1, "{path}: one row per sample");
        }
        let instances = summary.instances[&key].get(component).copied();
        assert_eq!(
            instances,
            Some(per_sample * samples),
            "{path} {component}: {:?}",
            summary.instances[&key]
        );
    }
    for path in ["leg/anchors", "events"] {
        assert!(summary.entities.contains_key(&format!("/{path}")), "{path}");
    }
    assert!(summary.timelines.contains("sim_time") && summary.timelines.contains("step"));
    assert!(summary.has_blueprint);
}

#[test]
fn csv_has_a_header_and_a_row_per_sample() {
    let o = run(
        "cable_leg_passive",
        &["scenario.duration_s=1", "metrics.steady_state_from_s=0.5"],
        true,
    );
    let csv = rehabsim::record::csv::to_csv(&o.trace);
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&header[..2], &["t_s", "step"]);
    assert!(header.contains(&"thigh_actual_deg") && header.contains(&"cable2_force_n"));
    assert_eq!(lines.count(), 100);
}

#[test]
fn an_empty_trace_is_a_valid_empty_recording() {
    // A run stopped before its first sample still writes a recording that opens.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("empty.rrd");
    rehabsim::record::rerun::write_rrd(&rehabsim::trace::Trace::default(), "test", &path).unwrap();
    let s = rehabsim::record::rerun::read_rrd(&path).unwrap();
    assert!(
        s.entities.keys().all(|k| k.starts_with("/__")),
        "{:?}",
        s.entities
    );
}

#[test]
fn the_robust_scenarios_keep_the_limits_and_the_passive_one_meets_the_papers_figures() {
    // With a 5 % model error, encoder, rate and torque-meter noise and the resistive torques
    // within App. A's 5 %: the passive controller still meets the paper's figures; the
    // active-assistive one does not (the meters' noise and the patient's torque, which changes
    // every period, both reach τ̂): it is held to what the README reports.
    let p = run("cable_leg_passive_improved_robust", &[], false);
    let e = ss(&p);
    assert!(e[0] <= 0.3 && e[1] <= 1.05 && e[2] <= 0.7, "passive {e:?}");
    let a = run("cable_leg_active_assistive_improved_robust", &[], false);
    let e = ss(&a);
    assert!(
        e[0] <= 0.6 && e[1] <= 1.2 && e[2] <= 0.8,
        "active-assistive {e:?}"
    );
    for o in [&p, &a] {
        assert_eq!(o.metrics.get("cable_limit_violations"), Some(0.0));
        assert_eq!(o.metrics.get_text("classification"), Some("stable"));
    }
}

#[test]
fn a_motion_the_cables_cannot_drive_counts_infeasible_control_steps() {
    // The paper's path at 10 s a cycle asks for torques the cables give within Table 3's
    // limits; at 1 s a cycle (100 times the inertial torque) it does not: in many periods no
    // case has positive active forces, each such period is counted, and the kept case's
    // cables are ramped at the Δf_max limit (2 N a period) instead of following the law.
    let paper = run("cable_leg_passive", &[], true);
    assert_eq!(paper.metrics.get("infeasible_control_steps"), Some(0.0));
    let fast = run("cable_leg_passive", &["trajectory.period_s=1"], true);
    let infeasible = fast.metrics.get("infeasible_control_steps").unwrap();
    assert!(
        (100.0..=2000.0).contains(&infeasible),
        "{infeasible} of 2000 control steps"
    );
    assert_eq!(fast.metrics.get("cable_limit_violations"), Some(0.0));
    let at_rate_limit = |o: &RunOutput| {
        let f: Vec<&[f64]> = (1..=4)
            .map(|i| common::series(o, &format!("cable{i}_force_n")))
            .collect();
        (1..f[0].len())
            .filter(|&k| {
                f.iter()
                    .any(|c| ((c[k] - c[k - 1]).abs() - 2.0).abs() < 1e-9)
            })
            .count()
    };
    let (slow_ramps, fast_ramps) = (at_rate_limit(&paper), at_rate_limit(&fast));
    assert!(
        fast_ramps as f64 > 0.5 * infeasible && fast_ramps > 10 * slow_ramps.max(1),
        "periods with a cable ramped at Δf_max: {fast_ramps} (paper's pace {slow_ramps}), {infeasible} infeasible"
    );
    assert!(
        ss(&fast)[0] > 2.0 * ss(&paper)[0],
        "tracking suffers: {:?}",
        ss(&fast)
    );
}

/// The patient's work over one cycle of the path (35) against a resistance `level` N·m,
/// smoothed through zero speed within `smoothing` rad/s, and the joints' viscous damping `c`
/// (the URDF's 0.2 N·m·s/rad), if the leg followed the path exactly: ∫ (R tanh(θ̇/ω_ε) + c θ̇) θ̇
/// dt at each joint.
fn work_on_the_path(level: [f64; 2], smoothing: f64, c: f64) -> f64 {
    let (amp, omega) = (
        [-30f64.to_radians(), 22.5f64.to_radians()],
        std::f64::consts::PI,
    );
    let n = 20_000;
    let dt = 2.0 / n as f64;
    (0..n)
        .map(|k| {
            let t = (k as f64 + 0.5) * dt;
            (0..2)
                .map(|j| {
                    let v = amp[j] * omega * (omega * t).sin();
                    (level[j] * (v / smoothing).tanh() + c * v) * v * dt
                })
                .sum::<f64>()
        })
        .sum()
}

#[test]
fn the_active_resistive_mode_delivers_the_commanded_resistance_and_the_patient_works_against_it() {
    // Section 3's mode 3: the patient drives the leg along the path, the cables resist with
    // 2 N·m at the hip and 1 N·m at the knee (reversing within 30 deg/s of zero speed).
    let o = run("cable_leg_active_resistive", &[], false);
    let m = &o.metrics;
    for j in ["hip", "knee"] {
        let err = m.get_named("resistance_torque_rms_err_pct", j).unwrap();
        assert!(
            err <= 10.0,
            "{j}: delivered resistance {err} % RMS off the commanded"
        );
    }
    assert_eq!(m.get("cable_limit_violations"), Some(0.0));
    // The patient drives the leg along the predesigned path.
    let e = ss(&o);
    assert!(e.iter().all(|x| *x < 1.0), "path achieved: {e:?} deg");
    // Energy: over a cycle the patient's work is what the resistance and the joints' damping
    // take (gravity and the springs give back what they take).
    let work = m.get_named("patient_work_per_cycle_j", "hip").unwrap()
        + m.get_named("patient_work_per_cycle_j", "knee").unwrap();
    let expect = work_on_the_path([2.0, 1.0], 30f64.to_radians(), 0.2);
    assert!(
        (work - expect).abs() < 0.05 * expect,
        "the patient worked {work} J a cycle; the resistance and damping on the path take {expect} J"
    );
    // The cables carry less of the joints' torque than the patient does.
    for j in ["hip", "knee"] {
        assert!(m.get_named("cable_torque_share", j).unwrap() < 0.5, "{j}");
    }
    // Nine whole cycles after the first, one value each for compare's rank-sum.
    assert_eq!(o.per_cycle[0].0, "patient_work_j");
    assert_eq!(o.per_cycle[0].1.len(), 9);
}

#[test]
fn a_resistance_reversing_faster_than_the_cables_rate_limit_allows_is_not_delivered() {
    // Reversing 2 N·m within 5 deg/s of zero speed needs the active thigh cable to drop by
    // ~30 N in about 30 ms; Table 3 lets it change by 2 N a 10 ms period, so the delivered
    // resistance lags the commanded at every reversal, and the metric shows it.
    let o = run(
        "cable_leg_active_resistive",
        &["resistance.smoothing_deg_per_s=5"],
        false,
    );
    let hip = o
        .metrics
        .get_named("resistance_torque_rms_err_pct", "hip")
        .unwrap();
    assert!(hip > 30.0, "delivered within {hip} % at the hip");
    assert!(o.metrics.get("infeasible_control_steps").unwrap() > 50.0);
    assert_eq!(o.metrics.get("cable_limit_violations"), Some(0.0));
}

#[test]
fn a_spastic_knee_resists_the_paper_s_passive_path_and_the_cables_stay_within_their_limits() {
    // Grade 3's catch (about 30 deg of flexion at the path's speed) lies inside the path's
    // 0-45 deg: the knee extensors' reflex fires at every flexion, the controller's torque
    // estimate (18) carries it a period late, and the knee tracks worse, within every limit.
    let healthy = run("cable_leg_passive", &[], false);
    let spastic = run("cable_leg_passive_spastic", &[], false);
    let reflex = spastic
        .metrics
        .get_named("peak_reflex_torque_nm", "knee")
        .unwrap();
    assert!(reflex > 0.3, "peak reflex {reflex} N·m");
    assert_eq!(
        spastic.metrics.get_named("peak_reflex_torque_nm", "hip"),
        Some(0.0)
    );
    assert!(
        ss(&spastic)[1] > ss(&healthy)[1],
        "{:?} {:?}",
        ss(&spastic),
        ss(&healthy)
    );
    assert_eq!(spastic.metrics.get("cable_limit_violations"), Some(0.0));
    // Grade 2 catches beyond 45 deg at this speed: nothing fires, the run is the healthy one.
    let mild = run("cable_leg_passive_spastic", &["patient.knee.mas=2"], false);
    assert_eq!(
        mild.metrics.get_named("peak_reflex_torque_nm", "knee"),
        Some(0.0)
    );
    assert_eq!(ss(&mild), ss(&healthy));
}
