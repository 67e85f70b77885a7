//! The six-bar as the paper's device (issue 21: Section 2.1, Fig. 1a, "a bilateral system for
//! both right and left leg", "actuated by a single motor"): two linkages on one crank, the
//! left leg half a cycle behind the right, both legs of one subject strapped in. Table 1 on the
//! bilateral device with its rank-sum p-values per side, both sides' loop gaps and their phase
//! measured on the engine, Fig. 6's transition, the crank's 1-DOF model as both sides' sum
//! (against the position analysis and against the engine), the crank estimator of both legs'
//! load cells, and the bilateral phase: half a cycle unless the scenario says otherwise.

mod common;

use rehabsim::robots::sixbar::model::Linkage;
use rehabsim::robots::{simulate, RunOutput};
use rehabsim::scenario::Scenario;
use std::f64::consts::{PI, TAU};
use std::sync::OnceLock;

use common::run_bundled as run;

/// The bundled bilateral scenarios, as they are: passive, active, transition.
fn runs() -> &'static [RunOutput; 3] {
    static R: OnceLock<[RunOutput; 3]> = OnceLock::new();
    R.get_or_init(|| {
        [
            run("sixbar_bilateral_passive", &[]),
            run("sixbar_bilateral_active", &[]),
            run("sixbar_bilateral_transition", &[]),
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
fn passive_against_active_on_the_bilateral_device_is_shaped_like_table_1() {
    let [passive, active, _] = runs();
    // Table 1: active / passive 0.67 (T_rob, the one motor's torque for both legs), 0.19
    // (F_sh), 0.33 (F_th); the bounds 0.75, 0.3, 0.5 on each side; p < 0.01 for each,
    // on one peak per gait cycle.
    let mut keys = vec![("peak_abs_t_rob_nm".to_string(), 0.75)];
    for side in ["right", "left"] {
        keys.push((format!("peak_abs_f_sh_{side}_n"), 0.3));
        keys.push((format!("peak_abs_f_th_{side}_n"), 0.5));
    }
    for (key, bound) in &keys {
        let ratio = get(active, key) / get(passive, key);
        assert!(ratio <= *bound, "{key}: active/passive {ratio}");
        let (x, y) = (cycles(passive, key), cycles(active, key));
        assert!(
            x.len() >= 6 && y.len() >= 6,
            "{key}: {} / {}",
            x.len(),
            y.len()
        );
        let (_, p) = rehabsim::stats::rank_sum(x, y).unwrap();
        assert!(p < 0.01, "{key}: p = {p}");
        let peak = x.iter().copied().fold(0.0, f64::max);
        assert!((peak - get(passive, key)).abs() <= 1e-9 * peak, "{key}");
    }
    // The relaxed legs are carried: the braces of both carry them, the motor's load is
    // both legs' (which half a cycle apart balance each other to about half of one leg's).
    for side in ["right", "left"] {
        let key = format!("median_abs_f_sh_{side}_n");
        assert!(get(passive, &key) > 3.0 * get(active, &key), "{key}");
        let leg = format!("human_torque_rms_{side}_nm");
        let both = get(passive, "human_torque_rms_nm");
        assert!(both < 0.75 * get(passive, &leg), "{leg}: both legs {both}");
    }
}

#[test]
fn both_sides_keep_their_loops_closed_half_a_cycle_apart_and_mirror_each_other() {
    for o in runs() {
        for key in ["max_loop_gap_right_mm", "max_loop_gap_left_mm"] {
            let gap = get(o, key);
            assert!(gap > 0.0 && gap <= 0.05, "{}: {key} {gap} mm", o.scenario);
        }
        let worst = get(o, "max_loop_gap_mm");
        assert_eq!(
            worst,
            get(o, "max_loop_gap_right_mm").max(get(o, "max_loop_gap_left_mm"))
        );
        // Half a cycle apart within 1 % of the cycle: the linkages' thighs and the legs' hips,
        // from the engine's bodies.
        for key in ["left_phase_pct", "human_left_phase_pct"] {
            let lag = get(o, key);
            assert!((lag - 50.0).abs() <= 1.0, "{}: {key} {lag}", o.scenario);
        }
        assert!((get(o, "crank_speed_mean_rad_s") - 2.95).abs() < 0.01);
    }
    // The two sides are one design half a cycle apart: in a steady gait what each sees is the
    // other's (the transition switches both legs at one instant, at different phases of
    // theirs, and its peaks differ).
    for o in &runs()[..2] {
        for key in [
            "peak_abs_f_sh",
            "peak_abs_f_th",
            "median_abs_f_sh",
            "thigh_rms_err",
            "human_torque_rms",
        ] {
            let unit = if key.starts_with("thigh") {
                "deg"
            } else if key.starts_with("human") {
                "nm"
            } else {
                "n"
            };
            let (r, l) = (
                get(o, &format!("{key}_right_{unit}")),
                get(o, &format!("{key}_left_{unit}")),
            );
            assert!(
                (r - l).abs() <= 0.05 * r.abs().max(l.abs()),
                "{}: {key} {r} / {l}",
                o.scenario
            );
        }
    }
}

#[test]
fn the_one_motor_follows_both_legs_relaxing_and_walking_again() {
    // Fig. 6 on the bilateral device: both legs walk until 10 s, relax until 20 s, walk again.
    let o = &runs()[2];
    let t_rob = cycles(o, "peak_abs_t_rob_nm");
    // Whole cycle k (from 1, after the skip) starts when the ramped reference has turned the
    // crank k times: t = 0.5 s + 2πk / 2.95.
    let start = |k: usize| 0.5 + TAU * k as f64 / 2.95;
    let spell = |k: usize, from: f64, to: f64| start(k) >= from && start(k + 1) <= to;
    for side in ["right", "left"] {
        let f_sh = cycles(o, &format!("peak_abs_f_sh_{side}_n"));
        let (mut walking, mut relaxed) = (vec![], vec![]);
        for i in 0..f_sh.len() {
            let k = i + 1;
            if spell(k, 0.0, 10.0) || spell(k, 21.0, 30.0) {
                walking.push((f_sh[i], t_rob[i]));
            } else if spell(k, 11.0, 20.0) {
                relaxed.push((f_sh[i], t_rob[i]));
            }
        }
        assert!(
            walking.len() >= 5 && relaxed.len() >= 3,
            "{walking:?} {relaxed:?}"
        );
        for r in &relaxed {
            for w in &walking {
                assert!(
                    r.0 > 3.0 * w.0,
                    "{side}: F_sh relaxed {} walking {}",
                    r.0,
                    w.0
                );
                assert!(r.1 > 1.5 * w.1, "T_rob relaxed {} walking {}", r.1, w.1);
            }
        }
    }
}

/// The bilateral trainer's linkages: the right (with the crank both share) and the left, and
/// the one-leg trainer's, read from the committed URDFs.
fn linkages() -> (Linkage, Linkage, Linkage) {
    let load = |f: &str| rehabsim::model::urdf::load_file(&common::repo(f)).unwrap();
    let (one, two) = (load("urdf/sixbar.urdf"), load("urdf/sixbar_bilateral.urdf"));
    (
        Linkage::side_of(&two, 9.81, "_right").unwrap(),
        Linkage::side_of(&two, 9.81, "_left").unwrap(),
        Linkage::from_model(&one, 9.81).unwrap(),
    )
}

#[test]
fn the_crank_model_is_both_sides_sum_half_a_turn_apart() {
    // I(q) = I_R(q) + I_L(q), the left the one-leg linkage half a turn behind: without their
    // cranks, each side's I, I' and V' are the one-leg trainer's at q and at q - π, and the
    // one crank (both arms and the rotor, its centre of mass on its axis) adds its inertia
    // about A and no gravity torque.
    let (right, left, one) = linkages();
    let shaft = rehabsim::robots::sixbar::model::Shaft {
        sides: vec![right.clone(), left.without_crank()],
    };
    let crank = &right.bodies[0];
    let r = crank.com_in_pins[0].hypot(crank.com_in_pins[1]);
    assert!(
        r < 1e-6,
        "the bilateral crank's centre of mass is {r} m off its axis"
    );
    let crank_about_a = crank.inertia_kgm2 + crank.mass_kg * r * r;
    let bare = one.without_crank();
    for i in 0..36 {
        let q = TAU * i as f64 / 36.0;
        let (i2, di2, dv2) = shaft.reduced(q).unwrap();
        let (a, b) = (bare.reduced(q).unwrap(), bare.reduced(q - PI).unwrap());
        let tol = 1e-6 * (1.0 + i2.abs());
        assert!((i2 - (a.0 + b.0 + crank_about_a)).abs() < tol, "I at {q}");
        assert!((di2 - (a.1 + b.1)).abs() < 1e-5, "I' at {q}");
        assert!(
            (dv2 - (a.2 + b.2)).abs() < 1e-5,
            "V' at {q}: {dv2} {}",
            a.2 + b.2
        );
    }
    // The left linkage at q is the one-leg linkage at q - π: the same pins.
    for q in [0.0, 1.0, 4.0] {
        let (l, o) = (left.pose(q).unwrap(), one.pose(q - PI).unwrap());
        assert!(
            (l.k[0] - o.k[0]).hypot(l.k[1] - o.k[1]) < 1e-6,
            "ankle at {q}"
        );
    }
}

#[test]
fn the_engine_turns_both_linkages_as_the_summed_model_says() {
    // `rehabsim validate` on the bilateral trainer without legs: the summed 1-DOF model
    // against the engine, I(q) identified from it, the speed controller's torques replayed.
    let dir = tempfile::tempdir().unwrap();
    let empty = std::fs::read_to_string(common::repo("scenarios/sixbar_empty.toml"))
        .unwrap()
        .replace(
            "../urdf/sixbar.urdf",
            &common::repo("urdf/sixbar_bilateral.urdf")
                .display()
                .to_string(),
        );
    std::fs::write(
        dir.path().join("empty.toml"),
        format!("{empty}\n[bilateral]\n"),
    )
    .unwrap();
    let validate = std::fs::read_to_string(common::repo("scenarios/validate_sixbar_empty.toml"))
        .unwrap()
        .replace("\"sixbar_empty.toml\"", "\"empty.toml\"")
        .replace("identification_angles = 24", "identification_angles = 8")
        .replace("convergence = true", "convergence = false")
        .replace("duration_s = 2.0", "duration_s = 0.5");
    let path = dir.path().join("validate.toml");
    std::fs::write(&path, validate).unwrap();
    let s = Scenario::load(&path, &[]).unwrap();
    let (report, _) = rehabsim::robots::sixbar::validate::run(&s).unwrap();
    let worst = report.mass_matrix_max_rel_error;
    assert!(
        worst < 0.06,
        "I(q) at the scenario's solver iterations: {worst}"
    );
    let converged = report
        .notes
        .iter()
        .find(|(k, _)| k.contains("solver iterations: largest relative error"))
        .map(|(_, v)| v.parse::<f64>().unwrap())
        .unwrap();
    assert!(converged < 1e-3, "I(q) at 100 iterations: {converged}");
}

#[test]
fn the_crank_estimator_reads_both_legs_load_cells() {
    // One estimate for the one motor, from both legs' load cells: its error in the loop is a
    // share of the human torque at the crank it estimates (committed weights: 0.32 passive,
    // 0.51 active, 0.35 across the transition; walking, both legs carry themselves and what
    // is left at the crank is small, 0.21 N·m RMS).
    for o in runs() {
        let (err, human) = (
            get(o, "estimator_rms_err_nm"),
            get(o, "human_torque_rms_nm"),
        );
        assert!(
            err > 0.0 && err < 0.75 * human,
            "{}: error {err} of {human}",
            o.scenario
        );
    }
    // The one-leg trainer's weights are not the crank's: refused by their inputs.
    let s = Scenario::load(
        &common::repo("scenarios/sixbar_bilateral_active.toml"),
        &["estimator.weights=\"../assets/sixbar_estimator.json\"".to_string()],
    )
    .unwrap();
    let err = rehabsim::robots::sixbar::Setup::new(&s)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("estimator.weights") && err.contains("f_sh_right_n"),
        "{err}"
    );
    // The committed crank weights read back with the bilateral inputs.
    let net = rehabsim::robots::sixbar::estimator::load_with(
        &common::repo("assets/sixbar_bilateral_estimator.json"),
        &rehabsim::robots::sixbar::estimator::BILATERAL_INPUTS,
    )
    .unwrap();
    assert_eq!(net.input_mean.len(), 6);
}

#[test]
fn a_bilateral_phase_other_than_half_a_cycle_runs_only_when_the_scenario_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = dir.path().join("bilateral_30.urdf");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_rehabsim"))
        .args(["synth-sixbar", "--from"])
        .arg(common::repo("urdf/sixbar.urdf"))
        .arg("--bilateral-out")
        .arg(&urdf)
        .args(["--left-phase-pct", "30"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let urdf = format!("model.urdf=\"{}\"", urdf.display());
    let load = |sets: &[&str]| {
        let mut v = vec![urdf.clone(), "scenario.duration_s=6".into()];
        v.extend(sets.iter().map(|s| s.to_string()));
        Scenario::load(&common::repo("scenarios/sixbar_bilateral_active.toml"), &v).unwrap()
    };
    // Unsaid: an error naming the key and the phase to say.
    let err = rehabsim::robots::sixbar::Setup::new(&load(&[]))
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("bilateral.left_phase_pct = 30") && err.contains("half a cycle"),
        "{err}"
    );
    // Said otherwise than the URDF: an error too.
    let err = rehabsim::robots::sixbar::Setup::new(&load(&["bilateral.left_phase_pct=40"]))
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("bilateral.left_phase_pct = 40") && err.contains("30.0000 %"),
        "{err}"
    );
    // Said: it runs, the legs 30 % apart on the engine.
    let s = load(&["bilateral.left_phase_pct=30", "estimator.kind=\"truth\""]);
    let o = simulate(&s, false).unwrap();
    for key in ["left_phase_pct", "human_left_phase_pct"] {
        assert!((get(&o, key) - 30.0).abs() < 1.0, "{key}: {}", get(&o, key));
    }
}

#[test]
fn the_committed_bilateral_urdf_is_what_the_writer_makes_of_the_one_leg_design() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("b.urdf");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_rehabsim"))
        .current_dir(common::repo(""))
        .args([
            "synth-sixbar",
            "--from",
            "urdf/sixbar.urdf",
            "--bilateral-out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read_to_string(out).unwrap(),
        std::fs::read_to_string(common::repo("urdf/sixbar_bilateral.urdf")).unwrap()
    );
}
