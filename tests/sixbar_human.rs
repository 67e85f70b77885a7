//! The six-bar gait trainer, part 2 (issue: a human leg strapped in, stiffness control, a
//! learned human-torque estimator, the paper's Table 1): passive against active shaped like
//! Table 1 with its rank-sum p-values, the estimator against its ceiling (the controller fed
//! the truth) with bounds that hold over training seeds, the committed weights on runs they
//! never saw, the transition of Fig. 6, the leg's dynamics against the engine, the training's
//! reproducibility, and the stiffness schedule's invariants.

mod common;

use proptest::prelude::*;
use rehabsim::human::anthropometry::Sex;
use rehabsim::human::leg::Leg;
use rehabsim::physics::{PhysicsSettings, World};
use rehabsim::robots::RunOutput;
use rehabsim::scenario::Scenario;
use std::process::Command;
use std::sync::OnceLock;

use common::run_bundled as run;

fn runs() -> &'static [RunOutput; 3] {
    static R: OnceLock<[RunOutput; 3]> = OnceLock::new();
    R.get_or_init(|| {
        [
            run("sixbar_passive", &[]),
            run("sixbar_active", &[]),
            run("sixbar_transition", &[]),
        ]
    })
}

fn get(o: &RunOutput, key: &str) -> f64 {
    o.metrics
        .get(key)
        .unwrap_or_else(|| panic!("{}: no metric {key}", o.scenario))
}

fn cycles<'a>(o: &'a RunOutput, key: &str) -> &'a [f64] {
    &o.per_cycle
        .iter()
        .find(|(k, _)| k == key)
        .unwrap_or_else(|| panic!("{}: no per-cycle {key}", o.scenario))
        .1
}

#[test]
fn passive_against_active_is_shaped_like_table_1() {
    let [passive, active, _] = runs();
    // Table 1: active / passive peaks 21.44/31.96 = 0.67 (T_rob), 0.19 (F_sh), 0.33 (F_th);
    // the bounds 0.75, 0.3, 0.5; p < 0.01 for each, on one peak per gait cycle.
    for (key, bound) in [
        ("peak_abs_t_rob_nm", 0.75),
        ("peak_abs_f_sh_n", 0.3),
        ("peak_abs_f_th_n", 0.5),
    ] {
        let ratio = get(active, key) / get(passive, key);
        assert!(ratio <= bound, "{key}: active/passive {ratio}");
        let (x, y) = (cycles(passive, key), cycles(active, key));
        assert!(
            x.len() >= 6 && y.len() >= 6,
            "{key}: {} / {} cycles",
            x.len(),
            y.len()
        );
        let (_, p) = rehabsim::stats::rank_sum(x, y).unwrap();
        assert!(p < 0.01, "{key}: p = {p}");
        // The per-cycle peaks are the run's peaks.
        let peak = x.iter().copied().fold(0.0, f64::max);
        assert!(
            (peak - get(passive, key)).abs() <= 1e-9 * peak.max(1.0),
            "{key}"
        );
    }
    // The passive leg is carried: the robot works harder and the braces carry the leg.
    assert!(get(passive, "human_torque_rms_nm") > 3.0 * get(active, "human_torque_rms_nm"));
    assert!(get(passive, "median_abs_f_sh_n") > 3.0 * get(active, "median_abs_f_sh_n"));
    assert!(get(passive, "median_abs_f_th_n") > 3.0 * get(active, "median_abs_f_th_n"));
}

#[test]
fn a_walker_who_insists_on_the_normative_gait_fights_the_linkage() {
    // The linkage misses normative gait by up to 5.7 deg; a walking human tracking normative
    // gait instead of the trainer's path loads the braces as much as a relaxed leg does, so
    // Table 1's shape needs a subject who walks with the trainer (the scenarios' default).
    let [passive, ..] = runs();
    let fighting = run("sixbar_active", &["human.reference=\"normative\""]);
    for key in ["peak_abs_f_sh_n", "peak_abs_t_rob_nm"] {
        let ratio = get(&fighting, key) / get(passive, key);
        assert!(ratio > 0.8, "{key}: {ratio}");
    }
}

#[test]
fn every_human_scenario_keeps_its_loops_closed_and_reports_its_braces() {
    for o in runs() {
        let gap = get(o, "max_loop_gap_mm");
        assert!(gap <= 0.05, "{}: gap {gap} mm", o.scenario);
        let stretch = get(o, "max_brace_stretch_mm");
        // Stiff straps: a few millimetres at most, never zero with a leg in them.
        assert!(
            stretch > 0.01 && stretch < 10.0,
            "{}: {stretch}",
            o.scenario
        );
        // The leg goes where the links go (its angles against normative gait are the links').
        for (human, link) in [
            ("human_thigh_rms_err_deg", "thigh_rms_err_deg"),
            ("human_knee_rms_err_deg", "knee_rms_err_deg"),
        ] {
            let (h, l) = (get(o, human), get(o, link));
            assert!(
                (h - l).abs() < 0.5,
                "{}: {human} {h} against {l}",
                o.scenario
            );
        }
        assert!((get(o, "crank_speed_mean_rad_s") - 2.95).abs() < 0.01);
    }
}

/// The learned estimator's error in the loop can be at most this share of the human torque
/// it estimates, as the truth estimator's run (the ceiling) measures it; an estimator that
/// reads nothing scores about 1. The committed weights (training seed 1) give 0.17 passive,
/// 0.23 active and 0.17 across the transition; the same data trained with seeds 2 to 4 up to
/// 0.18, 0.49 and 0.21: the bound holds for the training, not for one seed.
const ERROR_OF_HUMAN_TORQUE: f64 = 0.65;

/// A subject no training run had (82 kg, 1.77 m) can be estimated at most this many times
/// worse than the training subject, in the same scenario with the same weights: seeds 1 to 4
/// give 1.04–1.38 passive and 1.6–1.9 active.
const HELD_OUT_OF_TRAINED: f64 = 2.5;

/// How close the learned estimator's run comes to the ceiling's peaks of torque and brace
/// forces (seeds 1 to 4: within 4.1 %).
const PEAKS_OF_CEILING: f64 = 0.06;

#[test]
fn the_learned_estimator_nearly_reaches_its_ceiling() {
    let learned = runs();
    for (o, name) in learned
        .iter()
        .zip(["sixbar_passive", "sixbar_active", "sixbar_transition"])
    {
        // The same controller fed the true torque: how much human torque there is to estimate,
        // and how the run goes with nothing misestimated.
        let ceiling = run(name, &["estimator.kind=\"truth\""]);
        let err = get(o, "estimator_rms_err_nm");
        let human = get(&ceiling, "human_torque_rms_nm");
        assert!(
            err > 0.0 && err < ERROR_OF_HUMAN_TORQUE * human,
            "{name}: error {err} of {human} N·m"
        );
        for key in ["peak_abs_t_rob_nm", "peak_abs_f_sh_n", "peak_abs_f_th_n"] {
            let (a, b) = (get(o, key), get(&ceiling, key));
            assert!(
                (a - b).abs() < PEAKS_OF_CEILING * b,
                "{name} {key}: learned {a}, truth {b}"
            );
        }
    }
    // A subject no training run had (82 kg, 1.77 m; training: 60-95 kg, 1.72-1.79 m).
    for (name, trained) in [
        ("sixbar_passive", &learned[0]),
        ("sixbar_active", &learned[1]),
    ] {
        let o = run(name, &["subject.mass_kg=82", "subject.height_m=1.77"]);
        let (err, trained) = (
            get(&o, "estimator_rms_err_nm"),
            get(trained, "estimator_rms_err_nm"),
        );
        assert!(
            err < HELD_OUT_OF_TRAINED * trained,
            "{name}: held-out subject's error {err} N·m, the training subject's {trained}"
        );
    }
}

/// The committed estimator's RMS errors on runs it never saw can be at most this times what
/// its training report says of its test set (they are 0.99 and 0.97 of it).
const FRESH_OF_REPORT: f64 = 1.5;

#[test]
fn the_committed_estimator_holds_its_report_on_runs_it_never_saw() {
    // Fresh data: the training file's subjects, efforts and speeds at another seed (2: run
    // seeds 2000 on, none of the training's 1000-1059 nor the held-out subject's), shorter.
    let file = common::repo("scenarios/sixbar_training.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    let t: rehabsim::robots::sixbar::config::TrainingFile = toml::from_str(&text).unwrap();
    let t = rehabsim::robots::sixbar::config::TrainingSection {
        speeds_radps: vec![2.95],
        duration_s: 6.0,
        ..t.training
    };
    let rows = rehabsim::robots::sixbar::training::generate(&file, &t, &t.subjects, 2).unwrap();
    assert_eq!(
        rows.len(),
        4 * 5 * 400,
        "20 runs of 4 s after the skip at 100 Hz"
    );
    let net =
        rehabsim::robots::sixbar::estimator::load(&common::repo("assets/sixbar_estimator.json"))
            .unwrap();
    let rms = |f: &dyn Fn(&rehabsim::robots::sixbar::run::TrainingRow) -> f64| {
        (rows.iter().map(|r| f(r).powi(2)).sum::<f64>() / rows.len() as f64).sqrt()
    };
    let vs_target = rms(&|r| net.predict(&r.inputs) - r.target_nm);
    let vs_truth = rms(&|r| net.predict(&r.inputs) - r.truth_nm);
    let truth = rms(&|r| r.truth_nm);
    // What the training report says of its own test set (the paper: a training MSE of 0.0835).
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(common::repo("assets/sixbar_estimator_training.json")).unwrap(),
    )
    .unwrap();
    let test_mse = report["mse_nm2"]["test"].as_f64().unwrap();
    let test_vs_truth = report["test_rms_err_vs_truth_nm"].as_f64().unwrap();
    assert!(
        vs_target < FRESH_OF_REPORT * test_mse.sqrt(),
        "RMS error on Eq. 12's target {vs_target} N·m; the report's test set {}",
        test_mse.sqrt()
    );
    assert!(
        vs_truth < FRESH_OF_REPORT * test_vs_truth,
        "RMS error against the true torque {vs_truth} N·m; the report's test set {test_vs_truth}"
    );
    // And it reads the human: far better than knowing nothing of the torque.
    assert!(vs_truth < 0.25 * truth, "{vs_truth} of {truth} N·m");
}

#[test]
fn the_robot_gives_way_when_the_human_walks_and_carries_the_leg_when_they_relax() {
    // Fig. 6: active until 10 s, passive until 20 s, active again; a gait cycle is 2.13 s.
    let o = &runs()[2];
    let f_sh = cycles(o, "peak_abs_f_sh_n");
    let t_rob = cycles(o, "peak_abs_t_rob_nm");
    let period = std::f64::consts::TAU / 2.95;
    // Whole cycles counted from the first (skipped): cycle c spans [c, c + 1) periods.
    let within = |c: usize, lo: f64, hi: f64| {
        let (a, b) = ((c + 1) as f64 * period, (c + 2) as f64 * period);
        a >= lo + 2.0 && b <= hi
    };
    let (mut act, mut pas) = (vec![], vec![]);
    for c in 0..f_sh.len() {
        if within(c, 0.0, 10.0) || within(c, 20.0, 30.0) {
            act.push((f_sh[c], t_rob[c]));
        } else if within(c, 10.0, 20.0) {
            pas.push((f_sh[c], t_rob[c]));
        }
    }
    assert!(act.len() >= 4 && pas.len() >= 2, "{act:?} {pas:?}");
    let max = |v: &[(f64, f64)], i: usize| {
        v.iter()
            .map(|x| if i == 0 { x.0 } else { x.1 })
            .fold(0.0, f64::max)
    };
    let min = |v: &[(f64, f64)], i: usize| {
        v.iter()
            .map(|x| if i == 0 { x.0 } else { x.1 })
            .fold(f64::INFINITY, f64::min)
    };
    assert!(min(&pas, 0) > 3.0 * max(&act, 0), "F_sh: {act:?} {pas:?}");
    assert!(min(&pas, 1) > 1.5 * max(&act, 1), "T_rob: {act:?} {pas:?}");
}

#[test]
fn the_leg_follows_its_inverse_dynamics_in_the_engine() {
    // The human leg alone, hanging from its hip, driven by its own inverse dynamics along a
    // swing: the engine must follow the trajectory the torques were computed for.
    let leg = Leg::of_subject(75.0, 1.75, Sex::Male, ("m", "h")).unwrap();
    let model = rehabsim::model::urdf::load_str(&leg.urdf([0.0, 0.0], [0.2, 0.2]), "leg").unwrap();
    let dt = 1e-3;
    let settings = PhysicsSettings {
        dt_s: dt,
        solver_iterations: 8,
        ..PhysicsSettings::default()
    };
    let mut w = World::new(&model, &settings).unwrap();
    let (hip, knee) = (
        model.joint_index("human_hip").unwrap(),
        model.joint_index("human_knee").unwrap(),
    );
    let traj = |t: f64| {
        let s = std::f64::consts::TAU * 0.47;
        (
            [0.3 * (s * t).sin(), 0.5 - 0.5 * (s * t).cos()],
            [0.3 * s * (s * t).cos(), 0.5 * s * (s * t).sin()],
            [-0.3 * s * s * (s * t).sin(), 0.5 * s * s * (s * t).cos()],
        )
    };
    let (q0, qd0, _) = traj(0.0);
    let mut q = vec![0.0; 2];
    let mut qd = vec![0.0; 2];
    (q[hip], q[knee], qd[hip], qd[knee]) = (q0[0], q0[1], qd0[0], qd0[1]);
    w.set_state(&q, &qd).unwrap();
    let mut worst = 0.0f64;
    for step in 0..2000 {
        let t = step as f64 * dt;
        // The torque for the middle of the step.
        let (q, qd, qdd) = traj(t + 0.5 * dt);
        let tau = leg.inverse_dynamics(q, qd, qdd, 9.81);
        w.apply_joint_effort(hip, tau[0]);
        w.apply_joint_effort(knee, tau[1]);
        w.step();
        let mut now = vec![0.0; 2];
        w.joint_positions(&mut now);
        let (want, _, _) = traj(t + dt);
        worst = worst
            .max((now[hip] - want[0]).abs())
            .max((now[knee] - want[1]).abs());
    }
    // Open loop for 2 s (almost a whole stride): within half a degree.
    assert!(worst.to_degrees() < 0.5, "{} deg", worst.to_degrees());
    // Without the torques the leg falls away from the trajectory: the check can fail.
    let mut w = World::new(&model, &settings).unwrap();
    w.set_state(&q, &qd).unwrap();
    for _ in 0..2000 {
        w.step();
    }
    let mut now = vec![0.0; 2];
    w.joint_positions(&mut now);
    let (want, _, _) = traj(2.0);
    assert!(
        (now[hip] - want[0])
            .abs()
            .max((now[knee] - want[1]).abs())
            .to_degrees()
            > 5.0
    );
}

/// `rehabsim train-estimator FILE --out OUT`: its output and standard error.
fn train_estimator(
    file: &std::path::Path,
    out: &std::path::Path,
) -> (std::process::Output, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_rehabsim"))
        .arg("train-estimator")
        .arg(file)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    (o, stderr)
}

fn train(dir: &std::path::Path, seed: u64) -> (String, serde_json::Value) {
    let file = dir.join(format!("training_{seed}.toml"));
    std::fs::write(
        &file,
        format!(
            "[training]\nscenario = \"{}\"\nsubjects = [{{ mass_kg = 75.0, height_m = 1.75 }}]\nheld_out = {{ mass_kg = 80.0, height_m = 1.76 }}\nefforts = [0.0, 1.0]\nspeeds_radps = [2.95]\nduration_s = 4.0\nskip_s = 1.0\nseed = {seed}\nhidden = 32\nlearning_rate = 0.001\nl2 = 0.0001\nbatch_size = 64\nmax_epochs = 6\npatience = 3\n",
            common::repo("scenarios/sixbar_collect.toml").display()
        ),
    )
    .unwrap();
    let out = dir.join(format!("weights_{seed}.json"));
    let (o, stderr) = train_estimator(&file, &out);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.contains("epoch    1: train MSE") && stderr.contains("validation MSE"),
        "{stderr}"
    );
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join(format!("weights_{seed}_training.json"))).unwrap(),
    )
    .unwrap();
    (std::fs::read_to_string(&out).unwrap(), report)
}

#[test]
fn the_same_seed_trains_the_same_weights_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let (a, report) = train(dir.path(), 1);
    std::fs::rename(
        dir.path().join("weights_1.json"),
        dir.path().join("first.json"),
    )
    .unwrap();
    let (b, _) = train(dir.path(), 1);
    assert_eq!(a, b, "same seed, same data, same weights");
    let (c, _) = train(dir.path(), 2);
    assert_ne!(a, c, "another seed, other weights");
    // The report: data size, the 60/20/20 split, epochs, the three MSEs, the normalisation.
    let d = &report["data"];
    let n = d["rows"].as_u64().unwrap();
    assert_eq!(n, 2 * 300, "2 runs of 3 s after the skip at 100 Hz");
    assert_eq!(d["train"].as_u64().unwrap(), n * 6 / 10);
    assert_eq!(d["validation"].as_u64().unwrap(), n * 2 / 10);
    for k in ["train", "validation", "test"] {
        assert!(report["mse_nm2"][k].as_f64().unwrap().is_finite(), "{k}");
    }
    assert!(report["epochs"].as_u64().unwrap() <= 6);
    assert_eq!(
        report["input_normalisation"]["mean"]
            .as_array()
            .unwrap()
            .len(),
        4
    );
    assert!(report["held_out"]["rms_err_vs_truth_nm"]
        .as_f64()
        .unwrap()
        .is_finite());
    // A run reads the weights back bit for bit.
    let net = rehabsim::robots::sixbar::estimator::load(&dir.path().join("first.json")).unwrap();
    let again = serde_json::to_string_pretty(&{
        let mut v = net.to_json(&rehabsim::robots::sixbar::estimator::INPUTS);
        v["training"] = serde_json::from_str::<serde_json::Value>(&a).unwrap()["training"].clone();
        v
    })
    .unwrap();
    assert_eq!(again + "\n", a);
}

fn stiffness_controller() -> rehabsim::robots::sixbar::controller::Controller {
    use rehabsim::robots::sixbar::config::ControllerSection;
    let cfg: ControllerSection = toml::from_str(
        "mode = \"stiffness\"\nperiod_s = 0.002\nkd_nms_per_rad = 20.0\n[stiffness]\nk_max_nm_per_rad = 400.0\nk_min_nm_per_rad = 20.0\ncarry_torque_nm = 1.5\n",
    )
    .unwrap();
    let model = rehabsim::model::urdf::load_file(&common::repo("urdf/sixbar.urdf")).unwrap();
    let linkage = rehabsim::robots::sixbar::model::Linkage::from_model(&model, 9.81).unwrap();
    let shaft = rehabsim::robots::sixbar::model::Shaft::one(linkage);
    rehabsim::robots::sixbar::controller::Controller::new(&cfg, shaft, 0.0, 0.0, 0.005)
        .with_estimator(Some(rehabsim::robots::sixbar::estimator::Estimator::Truth))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Whatever the human torque does, the stiffness stays in [K_min, K_max], the assistance in
    /// [0, 1], and a human who leans harder on the robot never lowers the assistance.
    #[test]
    fn the_stiffness_schedule_stays_in_its_band(
        torques in proptest::collection::vec(-50.0f64..50.0, 1..200),
        crank in proptest::collection::vec(-0.1f64..0.1, 200),
    ) {
        use rehabsim::cosim::Controller as _;
        use rehabsim::robots::sixbar::controller::Sensors;
        let mut c = stiffness_controller();
        let mut harder = stiffness_controller();
        for (i, t) in torques.iter().enumerate() {
            let s = |tau: f64| Sensors {
                t_s: i as f64 * 0.002,
                crank_rad: crank[i] + 2.95 * i as f64 * 0.002,
                load_cells_n: [[0.0; 2]; 2],
                true_human_torque_nm: Some(tau),
            };
            let a = c.update(&s(*t));
            let b = harder.update(&s(2.0 * t));
            let [k, assist] = a.stiffness;
            prop_assert!((20.0..=400.0).contains(&k), "{k}");
            prop_assert!((0.0..=1.0).contains(&assist), "{assist}");
            prop_assert!(b.stiffness[1] >= assist - 1e-12);
            prop_assert!(a.torque_nm.is_finite());
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_run_and_another_seed_other_load_cell_noise() {
    let dir = tempfile::tempdir().unwrap();
    let csv = |name: &str, seed: u64| {
        let o = Command::new(env!("CARGO_BIN_EXE_rehabsim"))
            .current_dir(dir.path())
            .arg("run")
            .arg(common::repo("scenarios/sixbar_transition.toml"))
            .args(["--set", "scenario.duration_s=4", "--set"])
            .arg(format!("scenario.seed={seed}"))
            .args(["--no-rrd", "--csv", name])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read(dir.path().join(name)).unwrap()
    };
    let (a, b, c) = (csv("a.csv", 1), csv("b.csv", 1), csv("c.csv", 2));
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn a_bad_training_file_is_an_error_naming_the_key_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(common::repo("scenarios/sixbar_training.toml"))
        .unwrap()
        .replace(
            "scenario = \"sixbar_collect.toml\"",
            &format!(
                "scenario = \"{}\"",
                common::repo("scenarios/sixbar_collect.toml").display()
            ),
        );
    for (what, text, expect) in [
        (
            "effort",
            good.replace("efforts = [0.0, 0.25", "efforts = [1.5, 0.25"),
            "training.efforts",
        ),
        (
            "held-out",
            good.replace(
                "held_out = { mass_kg = 82.0, height_m = 1.77 }",
                "held_out = { mass_kg = 75.0, height_m = 1.75 }",
            ),
            "training.held_out",
        ),
        (
            "unknown key",
            good.replace("patience =", "patients ="),
            "patients",
        ),
    ] {
        assert_ne!(text, good, "{what}: the edit applies");
        let file = cfg.path().join(format!("{}.toml", what.replace(' ', "_")));
        std::fs::write(&file, &text).unwrap();
        let (o, stderr) = train_estimator(&file, &dir.path().join("w.json"));
        assert!(
            !o.status.success() && stderr.contains(expect),
            "{what}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{what}: {stderr}");
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert!(left.is_empty(), "{what}: {left:?}");
    }
}

#[test]
fn robot_and_leg_swinging_unpowered_keep_their_energy() {
    // The linkage and the strapped-in leg, no motor, no damping anywhere (braces undamped, no
    // resistive torques), let go from rest at 70 % of the cycle: kinetic + gravitational +
    // the braces' elastic energy is conserved, up to the loops' solver and the step (1 ms).
    // It swings (4.65 J of motion at its fastest); at 6 substeps the books balance to 0.010 J
    // (0.2 %; 0.003 J at 20, 0.022 J at 4), at the scenarios' 2 substeps of 10 loop sweeps to
    // 0.023 J (0.5 %): rapier's substeps are first order in dt/N.
    for (physics, bound) in [
        (
            ["physics.solver_iterations=6", "physics.pgs_iterations=1"],
            0.005,
        ),
        (
            ["physics.solver_iterations=2", "physics.pgs_iterations=10"],
            0.0075,
        ),
    ] {
        let (drift, peak_ke) = unpowered_swing(&physics);
        assert!(peak_ke > 0.5, "{physics:?}: {peak_ke} J");
        assert!(
            drift < bound * peak_ke,
            "{physics:?}: drift {drift} J of {peak_ke} J"
        );
    }
}

/// The energy's spread (J) over 1.5 s of the unpowered, undamped swing, and the peak kinetic
/// energy (J), at the `physics` settings.
fn unpowered_swing(physics: &[&str]) -> (f64, f64) {
    let sets: Vec<String> = [
        "controller.mode=\"constant_torque\"",
        "controller.torque_nm=0",
        "braces.damping_ns_per_m=0",
        "human.resistive_scale=0",
        "initial.gait_pct=70",
        "physics.dt_s=0.001",
        "controller.period_s=0.001",
    ]
    .iter()
    .chain(physics)
    .map(|s| s.to_string())
    .collect();
    let sc = Scenario::load(&common::repo("scenarios/sixbar_passive.toml"), &sets).unwrap();
    let setup = rehabsim::robots::sixbar::Setup::new(&sc).unwrap();
    let human = setup.human.as_ref().unwrap();
    let mut w = World::new(&setup.model, &setup.file.physics.settings()).unwrap();
    let (q, qd) = setup.initial_state();
    w.set_state(&q, &qd).unwrap();
    let energy = |w: &World| {
        let braces: f64 = human
            .braces
            .iter()
            .map(|b| b.bushing.energy_j(&b.bushing.state(w)))
            .sum();
        w.kinetic_energy() + w.gravity_potential_energy() + braces
    };
    let e0 = energy(&w);
    let (mut lo, mut hi, mut peak_ke) = (e0, e0, 0.0f64);
    for _ in 0..1500 {
        human.apply_braces(&mut w);
        w.step();
        let e = energy(&w);
        (lo, hi) = (lo.min(e), hi.max(e));
        peak_ke = peak_ke.max(w.kinetic_energy());
    }
    (hi - lo, peak_ke)
}
