//! The six-bar gait trainer, part 1 (issue: a Stephenson III linkage synthesised to normative
//! gait, closed in the physics, driven by its crank): the committed design's figures and
//! constraints, the position analysis closing both loops, the synthesis' reproducibility and
//! its report, the empty robot's metrics measured on the engine (the motor's torque against
//! the model's, no steady state without a whole turn), the 1-DOF model against the engine, the
//! effort sweep's grid, and bad input.

mod common;

use rehabsim::model::urdf::load_file;
use rehabsim::robots::sixbar::gait::Gait;
use rehabsim::robots::sixbar::model::Linkage;
use rehabsim::robots::sixbar::synthesis::{evaluate, synthesise, Constraints, Effort};
use rehabsim::robots::{simulate, validate};
use rehabsim::scenario::Scenario;
use std::f64::consts::TAU;
use std::process::Command;

fn committed() -> Linkage {
    let model = load_file(&common::repo("urdf/sixbar.urdf")).expect("the committed URDF loads");
    Linkage::from_model(&model, 9.81).expect("it is a six-bar")
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[test]
fn the_position_analysis_closes_both_loops_over_the_whole_cycle() {
    let l = committed();
    let d = &l.design;
    let mut worst = 0.0f64;
    for i in 0..3600 {
        let p = l
            .pose(TAU * i as f64 / 3600.0)
            .expect("assembles over the whole turn");
        // Loop A-D-C-B and loop G-H-E(-D-C): every link keeps its length.
        for (a, b, len) in [
            (p.a, p.d, d.crank_m),
            (p.d, p.c, d.coupler_m),
            (p.b, p.c, d.rocker_m),
            (p.g, p.h, d.thigh_m),
            (p.h, p.e, d.shank_he_m),
            (p.h, p.k, d.shank_hk_m),
            (p.d, p.e, d.e_in_coupler[0].hypot(d.e_in_coupler[1])),
        ] {
            worst = worst.max((dist(a, b) - len).abs());
        }
    }
    assert!(worst < 1e-9, "largest length error {worst} m");
}

#[test]
fn the_committed_design_meets_its_constraints_and_targets() {
    let l = committed();
    let c = Constraints::default();
    let e = evaluate(&l.design, &Gait::normative().unwrap(), &c);
    assert!(e.feasible, "{e:?}");
    assert_eq!(e.unassembled, 0);
    assert!(e.transmission_violation_deg <= 0.0, "{e:?}");
    for (lo, hi) in [e.transmission_c_deg, e.transmission_h_deg] {
        assert!(lo >= 30.0 - 1e-9 && hi <= 150.0 + 1e-9, "{e:?}");
    }
    assert!(l.design.a[0].hypot(l.design.a[1]) <= 0.25 + 1e-9);
    // The default subject's (1.75 m) thigh and shank, Winter's 0.245 H and 0.246 H.
    assert!(
        (l.design.thigh_m - 0.245 * 1.75).abs() <= 5e-4 + 1e-9,
        "{}",
        l.design.thigh_m
    );
    assert!((l.design.shank_hk_m - 0.246 * 1.75).abs() < 1e-9);
    assert!(
        e.thigh_rms_err_deg <= 3.5 && e.knee_rms_err_deg <= 4.0,
        "{e:?}"
    );
    assert!(
        e.thigh_max_err_deg <= 7.0 && e.knee_max_err_deg <= 7.0,
        "{e:?}"
    );
}

#[test]
fn the_same_seed_gives_the_same_design_and_another_seed_another() {
    let (g, c) = (Gait::normative().unwrap(), Constraints::default());
    let effort = |seed| Effort {
        seed,
        restarts: 1,
        generations: 40,
    };
    let quiet = |_: &str| {};
    let a = synthesise(&g, &c, &effort(5), &quiet).unwrap();
    let b = synthesise(&g, &c, &effort(5), &quiet).unwrap();
    let other = synthesise(&g, &c, &effort(6), &quiet).unwrap();
    for i in 0..8 {
        assert_eq!(a.cases[i].design, b.cases[i].design, "case {i}");
    }
    assert_eq!(a.winner, b.winner);
    assert_ne!(a.cases[0].design, other.cases[0].design);
}

// The committed URDF and synthesis report are what `synth-sixbar` writes from its default seed
// (about 100 s on two cores): `.ci/regenerate` checks them byte for byte, with the estimator's
// full training.

fn empty() -> &'static rehabsim::robots::RunOutput {
    static RUN: std::sync::OnceLock<rehabsim::robots::RunOutput> = std::sync::OnceLock::new();
    RUN.get_or_init(|| {
        let s = Scenario::load(&common::repo("scenarios/sixbar_empty.toml"), &[]).unwrap();
        simulate(&s, false).unwrap()
    })
}

fn get(key: &str) -> f64 {
    empty()
        .metrics
        .get(key)
        .unwrap_or_else(|| panic!("no metric {key}"))
}

#[test]
fn the_empty_robot_turns_at_constant_speed_with_its_loops_closed() {
    assert!(empty().incomplete.is_none());
    assert!(
        get("cycles_evaluated") >= 3.0,
        "{}",
        get("cycles_evaluated")
    );
    assert!(get("max_loop_gap_mm") <= 0.05, "{}", get("max_loop_gap_mm"));
    assert!(
        (get("crank_speed_mean_rad_s") - 2.95).abs() < 0.01,
        "{}",
        get("crank_speed_mean_rad_s")
    );
    assert!(
        get("crank_speed_ripple_pct") < 1.0,
        "{}",
        get("crank_speed_ripple_pct")
    );
}

#[test]
fn the_motor_supplies_what_the_linkage_needs_at_constant_speed() {
    // At constant speed the 1-DOF model's torque is ½ I′(q) q̇² + V′(q) (no I q̈): the
    // linkage's gravity and the inertia its changing lever arms ask for.
    let l = committed();
    let w = get("crank_speed_mean_rad_s");
    let model_peak = (0..3600)
        .map(|i| l.torque(TAU * i as f64 / 3600.0, w, 0.0).unwrap().abs())
        .fold(0.0, f64::max);
    let per_cycle = |k: &str| &empty().per_cycle.iter().find(|(n, _)| n == k).unwrap().1;
    let (applied, feedforward) = (
        per_cycle("peak_abs_t_rob_nm"),
        per_cycle("peak_abs_t_model_nm"),
    );
    assert_eq!(applied.len() as f64, get("cycles_evaluated"));
    for (a, f) in applied.iter().zip(feedforward) {
        // The controller's feed-forward is that torque, turn after turn (from the encoder and
        // its filtered speed)...
        assert!(
            (f - model_peak).abs() < 0.005 * model_peak,
            "feed-forward peak {f} N·m, model {model_peak}"
        );
        // ...and the engine's crank takes from the motor what the engine's linkage needs:
        // the model's, to the few per cent its V′ and ½ I′ q̇² differ from the engine's at
        // rapier's 4 solver iterations (3.2 % and 3.7 %, validate_sixbar_empty); the PD
        // supplies the rest.
        assert!(
            (a - model_peak).abs() < 0.05 * model_peak,
            "motor's peak {a} N·m, model {model_peak}"
        );
    }
    assert_eq!(
        get("peak_abs_t_rob_nm"),
        applied.iter().copied().fold(0.0, f64::max)
    );
    // Far from the motor's 120 N·m: the speed controller never saturates it, ramp included.
    assert!(get("peak_abs_motor_torque_nm") < 0.1 * 120.0);
}

#[test]
fn the_engines_links_follow_normative_gait_as_the_synthesis_said() {
    // Measured on the engine's bodies: the synthesis' figures plus what the loops give way.
    let e = evaluate(
        &committed().design,
        &Gait::normative().unwrap(),
        &Constraints::default(),
    );
    for (key, target, synth) in [
        ("thigh_rms_err_deg", 3.5, e.thigh_rms_err_deg),
        ("knee_rms_err_deg", 4.0, e.knee_rms_err_deg),
        ("thigh_max_err_deg", 7.0, e.thigh_max_err_deg),
        ("knee_max_err_deg", 7.0, e.knee_max_err_deg),
    ] {
        let v = get(key);
        assert!(v <= target, "{key} {v} > {target}");
        assert!(
            (v - synth).abs() < 0.1,
            "{key}: engine {v} vs synthesis {synth}"
        );
    }
    assert!(
        get("min_transmission_angle_deg") >= 29.9,
        "{}",
        get("min_transmission_angle_deg")
    );
    assert!(
        get("max_transmission_angle_deg") <= 150.1,
        "{}",
        get("max_transmission_angle_deg")
    );
}

#[test]
fn the_one_dof_model_agrees_with_the_engine() {
    let s = Scenario::load(&common::repo("scenarios/validate_sixbar_empty.toml"), &[]).unwrap();
    let (r, _) = validate(&s).unwrap();
    let crank = r
        .coordinates
        .iter()
        .position(|c| c == "crank_joint")
        .unwrap();
    assert!(
        r.max_abs_diff[crank] < 0.5,
        "constant torque: crank {} deg",
        r.max_abs_diff[crank]
    );
    let (errs, order) = r.convergence.clone().expect("convergence run");
    assert!(
        errs[crank][2] < errs[crank][1] && errs[crank][1] < errs[crank][0],
        "{errs:?}"
    );
    assert!(order > 0.8, "order {order}");
    let note = |prefix: &str| {
        r.notes
            .iter()
            .find(|(k, _)| k.starts_with(prefix))
            .map(|(_, v)| v.clone())
            .unwrap_or_else(|| panic!("no note {prefix}"))
    };
    let closed: f64 = note("crank under the speed controller").parse().unwrap();
    assert!(closed < 0.5, "speed controller replay: {closed} deg");
    let swing: Vec<f64> = note("unpowered swing from rest")
        .split(" / ")
        .map(|x| x.parse().unwrap())
        .collect();
    assert!(
        swing[2] < 1.0,
        "unpowered swing drifts {} % of its peak kinetic energy",
        swing[2]
    );
    assert!(
        r.mass_matrix_max_rel_error < 0.15,
        "I(q) {}",
        r.mass_matrix_max_rel_error
    );
}

#[test]
fn a_run_without_a_whole_turn_after_the_skip_has_no_steady_state_figures() {
    // 1.5 s: the crank ramps up and turns less than twice; the first turn is skipped and the
    // second is not over, so there is nothing to take a steady state of (absent, not 0 or NaN),
    // while what the whole run measures is there.
    let s = Scenario::load(
        &common::repo("scenarios/sixbar_empty.toml"),
        &["scenario.duration_s=1.5".to_string()],
    )
    .unwrap();
    let o = simulate(&s, false).unwrap();
    let m = &o.metrics;
    assert_eq!(m.get("cycles_evaluated"), Some(0.0));
    for key in [
        "crank_speed_mean_rad_s",
        "crank_speed_ripple_pct",
        "peak_abs_t_rob_nm",
        "thigh_rms_err_deg",
        "knee_max_err_deg",
    ] {
        assert!(m.is_absent(key), "{key}: {:?}", m.get(key));
        assert!(m.to_json()[key].is_null(), "{key}");
    }
    assert!(m.get("max_loop_gap_mm").unwrap() > 0.0);
    assert!(m.get("peak_abs_motor_torque_nm").unwrap() > 0.0);
    assert!(o.per_cycle.iter().all(|(_, v)| v.is_empty()));
    // Every key is reported, measured or not.
    let names = rehabsim::robots::sixbar::metrics::metric_names(false, false);
    assert_eq!(
        m.0.iter().map(|(k, _)| k.clone()).collect::<Vec<_>>(),
        names
    );
}

#[test]
fn a_sample_period_that_is_not_a_whole_number_of_control_periods_is_an_error() {
    let s = Scenario::load(
        &common::repo("scenarios/sixbar_empty.toml"),
        &["metrics.sample_period_s=0.003".to_string()],
    )
    .unwrap();
    let err = rehabsim::robots::sixbar::Setup::new(&s)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("sixbar_empty.toml")
            && err.contains("metrics.sample_period_s = 0.003")
            && err.contains("whole multiple of the control period"),
        "{err}"
    );
}

fn synth(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rehabsim"))
        .arg("synth-sixbar")
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn an_impossible_synthesis_or_a_gait_without_its_columns_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.urdf");
    let o = synth(&["--out", out.to_str().unwrap(), "--max-crank-pivot-m", "0"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("--max-crank-pivot-m") && !err.contains("panicked"),
        "{err}"
    );
    let o = synth(&[
        "--out",
        out.to_str().unwrap(),
        "--transmission-deg",
        "100,150",
    ]);
    assert!(
        !o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--transmission-deg")
    );
    let gait = dir.path().join("gait.csv");
    std::fs::write(&gait, "gait_pct,hip_flex_mean_deg\n0,1\n").unwrap();
    let o = synth(&[
        "--out",
        out.to_str().unwrap(),
        "--gait",
        gait.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("gait.csv") && err.contains("thigh_global_est_deg"),
        "{err}"
    );
    assert!(!out.exists(), "no URDF left behind");
}

#[test]
fn synth_sixbar_writes_the_urdf_its_report_describes() {
    // The cheapest search that still finds a feasible design (1 start a case, 10
    // generations: a fraction of a second); the report must describe the URDF written.
    let dir = tempfile::tempdir().unwrap();
    let (urdf, report) = (dir.path().join("s.urdf"), dir.path().join("s.json"));
    let o = synth(&[
        "--out",
        urdf.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
        "--seed",
        "3",
        "--restarts",
        "1",
        "--generations",
        "10",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(r["seed"], 3);
    assert_eq!(
        r["effort"],
        serde_json::json!({ "seed": 3, "restarts": 1, "generations": 10 })
    );
    let names: Vec<&str> = r["search_space"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["parameter"].as_str().unwrap())
        .collect();
    assert_eq!(names, rehabsim::robots::sixbar::synthesis::PARAMETERS);
    // Eight cases; the winner is the cheapest, and the table on standard output marks it.
    let cases = r["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 8);
    let cheapest = cases
        .iter()
        .min_by(|a, b| {
            a["cost"]
                .as_f64()
                .unwrap()
                .total_cmp(&b["cost"].as_f64().unwrap())
        })
        .unwrap();
    assert_eq!(r["design"], cheapest["design"]);
    let winner = r["winner"].as_str().unwrap();
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(
        table.contains(&format!("| {winner} (winner) | yes |")),
        "{table}"
    );
    // The URDF written is the report's design, and evaluates to the report's figures.
    let l = Linkage::from_model(&load_file(&urdf).unwrap(), 9.81).unwrap();
    let d = &r["design"];
    for (key, v) in [
        ("crank_m", l.design.crank_m),
        ("coupler_m", l.design.coupler_m),
        ("rocker_m", l.design.rocker_m),
        ("thigh_m", l.design.thigh_m),
        ("shank_hk_m", l.design.shank_hk_m),
    ] {
        let want = d[key].as_f64().unwrap();
        assert!((v - want).abs() < 1e-6, "{key}: URDF {v}, report {want}");
    }
    let e = evaluate(
        &l.design,
        &Gait::normative().unwrap(),
        &Constraints::default(),
    );
    assert!(e.feasible);
    let ev = &r["evaluation"];
    for (key, v) in [
        ("thigh_rms_err_deg", e.thigh_rms_err_deg),
        ("knee_rms_err_deg", e.knee_rms_err_deg),
        ("thigh_max_err_deg", e.thigh_max_err_deg),
        ("knee_max_err_deg", e.knee_max_err_deg),
    ] {
        let want = ev[key].as_f64().unwrap();
        assert!((v - want).abs() < 1e-3, "{key}: URDF {v}, report {want}");
        // The margins are the targets less the figures.
        let margin = r["margins"][key].as_f64().unwrap();
        let target = rehabsim::robots::sixbar::synthesis::TARGETS_DEG[[
            "thigh_rms_err_deg",
            "knee_rms_err_deg",
            "thigh_max_err_deg",
            "knee_max_err_deg",
        ]
        .iter()
        .position(|k| *k == key)
        .unwrap()];
        assert!((margin - (target - want)).abs() < 1e-9, "{key}");
    }
}

#[test]
fn the_bundled_effort_sweep_parses_and_its_grid_expands_into_six_bar_runs() {
    let path = common::repo("scenarios/sweep_sixbar_effort.toml");
    let (scenario, grids, metric) = rehabsim::study::read_sweep_file(&path)
        .unwrap()
        .expect("a [sweep] file");
    assert_eq!(scenario, common::repo("scenarios/sixbar_active.toml"));
    let grid = rehabsim::study::sweep_grid(&grids).unwrap();
    let efforts: Vec<&str> = grid
        .iter()
        .map(|sets| {
            assert_eq!(sets.len(), 1);
            assert_eq!(sets[0].0, "human.effort");
            sets[0].1.as_str()
        })
        .collect();
    assert_eq!(efforts.len(), 6, "{efforts:?}");
    // Every variant is a six-bar run that checks, with the effort it names, and reports the
    // metric the sweep maps.
    let metric = metric.expect("the sweep names its metric");
    for v in rehabsim::study::sweep_variants(&scenario, &grid).unwrap() {
        let robot = rehabsim::robots::robot(&v.scenario).unwrap();
        assert_eq!(robot.name(), rehabsim::robots::sixbar::NAME);
        let prepared = robot.prepare(&v.scenario).unwrap();
        assert!(prepared.metric_names().contains(&metric), "{metric}");
        let setup = rehabsim::robots::sixbar::Setup::new(&v.scenario).unwrap();
        let effort: f64 = v.overrides[0].1.parse().unwrap();
        assert_eq!(
            setup.file.human.as_ref().unwrap().effort,
            effort,
            "{}",
            v.name
        );
    }
}

#[test]
fn compare_tests_per_cycle_peaks_with_a_rank_sum() {
    use rehabsim::study;
    let files = [common::repo("scenarios/sixbar_empty.toml")];
    let sets = [
        "controller.speed_radps=2.5".to_string(),
        "controller.speed_radps=3.5".to_string(),
    ];
    let v = study::compare_variants(&files, &sets).unwrap();
    let r = study::run_all(&v, false, 2, &|| {});
    let tests = rehabsim::stats::rank_sums(&r);
    let names: Vec<&str> = tests.iter().map(|t| t.quantity.as_str()).collect();
    assert_eq!(names, ["peak_abs_t_rob_nm", "peak_abs_t_model_nm"]);
    for t in &tests {
        // Whole cycles after the first over 10 s: 2 at 2.5 rad/s, 4 at 3.5 rad/s.
        assert_eq!(t.n, (2, 4), "{t:?}");
        // The slower crank needs more torque in every cycle (the model's ½I′q̇² is smaller,
        // the motor's PD has less to correct): every one of its two cycles ranks above all
        // four of the faster run's, so U is its largest, 2 × 4, and the exact two-sided p is
        // the two most extreme of C(6, 2) = 15 orderings.
        assert_eq!(t.u, 8.0, "{t:?}");
        assert!((t.p - 2.0 / 15.0).abs() < 1e-12, "{t:?}");
    }
    let table = rehabsim::stats::rank_sum_table(&tests);
    assert!(
        table.contains("one value per whole gait cycle") && table.contains("| peak_abs_t_rob_nm |"),
        "{table}"
    );
}

/// The six-bar's modules (its folder's files and folders but `mod.rs`) and, for each, the
/// others it names as `super::x` or `crate::robots::sixbar::x` anywhere in its text.
fn module_imports() -> std::collections::BTreeMap<String, std::collections::BTreeSet<String>> {
    let dir = common::repo("src/robots/sixbar");
    let mut texts = std::collections::BTreeMap::new();
    for e in std::fs::read_dir(&dir).unwrap().flatten() {
        let (path, name) = (e.path(), e.file_name().to_string_lossy().to_string());
        let module = name.trim_end_matches(".rs").to_string();
        if module == "mod" {
            continue;
        }
        let mut text = String::new();
        let mut stack = vec![path];
        while let Some(p) = stack.pop() {
            if p.is_dir() {
                stack.extend(std::fs::read_dir(&p).unwrap().flatten().map(|e| e.path()));
            } else if p.extension().is_some_and(|x| x == "rs") {
                text += &std::fs::read_to_string(&p).unwrap();
            }
        }
        texts.insert(module, text);
    }
    let names: Vec<String> = texts.keys().cloned().collect();
    texts
        .iter()
        .map(|(m, text)| {
            let mut to = std::collections::BTreeSet::new();
            for prefix in ["super::", "crate::robots::sixbar::"] {
                for (i, _) in text.match_indices(prefix) {
                    let rest = &text[i + prefix.len()..];
                    let end = rest
                        .find(|c: char| !(c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_'))
                        .unwrap_or(rest.len());
                    let x = &rest[..end];
                    if x != m && names.iter().any(|n| n == x) {
                        to.insert(x.to_string());
                    }
                }
            }
            (m.clone(), to)
        })
        .collect()
}

#[test]
fn the_six_bar_modules_import_one_another_without_a_cycle() {
    let imports = module_imports();
    assert!(
        imports.len() >= 15 && imports["config"].is_empty(),
        "{imports:?}"
    );
    // Depth-first: a module met again while still on the path closes a cycle.
    fn visit(
        m: &str,
        imports: &std::collections::BTreeMap<String, std::collections::BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut std::collections::BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = path.iter().position(|p| p == m) {
            return Some([&path[i..], &[m.to_string()]].concat());
        }
        if !done.insert(m.to_string()) {
            return None;
        }
        path.push(m.to_string());
        for x in &imports[m] {
            if let Some(cycle) = visit(x, imports, path, done) {
                return Some(cycle);
            }
        }
        path.pop();
        None
    }
    let mut done = std::collections::BTreeSet::new();
    for m in imports.keys() {
        let cycle = visit(m, &imports, &mut vec![], &mut done);
        assert!(
            cycle.is_none(),
            "imports in a circle: {}",
            cycle.unwrap().join(" -> ")
        );
    }
}
