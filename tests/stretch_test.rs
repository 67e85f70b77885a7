//! The clinical stretch test (`robots::stretch_test`): the bundled healthy and MAS-2 elbows'
//! figures, the resistance the rig reads against the patient model's closed form at every
//! speed and the catch angle against the closed form's, a bare limb (and one under gravity)
//! reading no resistance, and determinism.

mod common;

use rehabsim::human::patient::reflex::Reflex;
use rehabsim::human::patient::tissue::Tissue;
use rehabsim::robots::stretch_test::metrics::{Pass, Reading};
use rehabsim::robots::stretch_test::Setup;
use rehabsim::scenario::Scenario;

fn setup(name: &str, overrides: &[&str]) -> Setup {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let s = Scenario::load(&common::repo(&format!("scenarios/{name}.toml")), &o).unwrap();
    Setup::new(&s).unwrap()
}

/// A shorter protocol (two passes, quick returns) for the tests that need no clinical figures.
const SHORT: [&str; 5] = [
    "stretch.speeds_deg_per_s=[60.0, 180.0]",
    "stretch.return_speed_deg_per_s=90.0",
    "stretch.rest_s=0.2",
    "scenario.duration_s=8.0",
    "record.sample_period_s=0.005",
];

#[test]
fn a_healthy_elbow_resists_about_as_much_fast_as_slow_and_does_not_catch() {
    let (out, _) = setup("patient_stretch_test_healthy", &[])
        .run_passes()
        .unwrap();
    let m = &out.metrics;
    let rise = m.get("resistance_rise_v3_over_v1").unwrap();
    assert!(rise < 1.2, "rise {rise}");
    assert!(m.is_absent("catch_angle_deg"), "{:?}", m.rows());
    assert!(m.is_absent("model_reflex_onset_v3_s"));
    assert!(out.incomplete.is_none());
}

/// A MAS-2 elbow resists at least three times as much at V3 as at V1 (the grade table's
/// grade 2 is calibrated to this protocol: see its header).
#[test]
fn a_mas_2_elbow_resists_at_least_three_times_as_much_fast_as_slow() {
    let (out, _) = setup("patient_stretch_test", &[]).run_passes().unwrap();
    let rise = out.metrics.get("resistance_rise_v3_over_v1").unwrap();
    assert!(rise >= 3.0, "rise {rise}");
}

/// The patient model's closed form of the resistance of a pass at constant speed `v` at joint
/// angle `q`: the tissue's elastic moment against the stretch, its damping times the speed,
/// and the reflex's first-order ramp since the catch (`None` once the ramp would saturate).
fn closed_form(tissue: &Tissue, reflex: &Reflex, direction: f64, v: f64, q: f64) -> Option<f64> {
    let s = reflex.stretch(q, 0.0).0;
    let ramp = reflex.closed_form_ramp(v, (s - reflex.catch_stretch(v)) / v);
    (ramp < reflex.max_nm).then(|| {
        -direction * tissue.elastic_nm([0.0; 3], q) + tissue.damping_nms_per_rad * v + ramp
    })
}

/// Readings at the cruise speed, `settle_s` from either ramp (the reflex's delayed rate and
/// the filter's memory of the ramps).
fn cruising(setup: &Setup, i: usize, pass: &Pass, settle_s: f64) -> Vec<Reading> {
    let p = &setup.protocol;
    let seg = p.pass(i).unwrap();
    let v = seg.speed_radps;
    let x0 = v * (0.5 * p.ramp_s + settle_s);
    let x1 = (seg.to_rad - seg.from_rad).abs() - v * (0.5 * p.ramp_s + settle_s);
    pass.points
        .iter()
        .copied()
        .filter(|r| {
            let x = p.direction * (r.angle_rad - seg.from_rad);
            x >= x0 && x <= x1
        })
        .collect()
}

#[test]
fn the_resistance_and_the_catch_match_the_patient_models_closed_form() {
    let st = setup("patient_stretch_test", &[]);
    let (out, passes) = st.run_passes().unwrap();
    let joint = &st.patient.as_ref().unwrap().joints[0];
    let (tissue, reflex) = (
        joint.tissue.as_ref().unwrap(),
        joint.reflex.as_ref().unwrap(),
    );
    assert_eq!(reflex.release_fraction, 1.0, "MAS 2 has no clasp-knife");
    let d = st.protocol.direction;
    // The engine holds the body's torques over each step from the step's start: a reading is
    // of the body half a physics step before its angle.
    let half_step = 0.5 * st.schedule.dt_s;
    for (i, pass) in passes.iter().enumerate() {
        // (resistance read, closed form; reflex read, its closed form) at the pass's speed.
        let mut pairs = Vec::new();
        for r in cruising(&st, i, pass, 0.02) {
            let v = pass.speed_radps;
            let q = r.angle_rad - d * v * half_step;
            let Some(want) = closed_form(tissue, reflex, d, v, q) else {
                continue;
            };
            let s = reflex.stretch(q, 0.0).0;
            let ramp = reflex.closed_form_ramp(v, (s - reflex.catch_stretch(v)) / v);
            let tissue_nm = -d * tissue.elastic_nm([0.0; 3], q) + tissue.damping_nms_per_rad * v;
            pairs.push([r.resistance_nm, want, r.resistance_nm - tissue_nm, ramp]);
        }
        let full = pairs.iter().map(|x| x[1].abs()).fold(0.0, f64::max);
        let full_reflex = pairs.iter().map(|x| x[3]).fold(0.0, f64::max);
        // Off by, as a share of the pass's largest (full scale), and of the value itself where
        // it is above a tenth of the largest.
        let off = |k: usize, scale: f64| {
            let fs = pairs
                .iter()
                .map(|x| (x[k] - x[k + 1]).abs() / scale)
                .fold(0.0, f64::max);
            let point = pairs
                .iter()
                .filter(|x| x[k + 1].abs() > 0.1 * scale)
                .map(|x| (x[k] - x[k + 1]).abs() / x[k + 1].abs())
                .fold(0.0, f64::max);
            (fs, point)
        };
        let (fs, point) = off(0, full);
        let (fs_reflex, point_reflex) = off(2, full_reflex);
        eprintln!(
            "{} ({:.0} deg/s, {} readings at speed): resistance within {:.3} % of its largest ({full:.3} N·m) and {:.3} % pointwise; reflex within {:.3} % of its largest ({full_reflex:.3} N·m) and {:.3} % pointwise",
            pass.name,
            pass.speed_radps.to_degrees(),
            pairs.len(),
            100.0 * fs,
            100.0 * point,
            100.0 * fs_reflex,
            100.0 * point_reflex
        );
        assert!(pairs.len() > 100, "{}: {} readings", pass.name, pairs.len());
        assert!(
            fs < 0.01 && point < 0.01,
            "{}: resistance off by {fs}, {point}",
            pass.name
        );
        assert!(
            fs_reflex < 0.01 && point_reflex < 0.01,
            "{}: reflex off by {fs_reflex}, {point_reflex}",
            pass.name
        );
    }
    // The catch: where the V3 closed form's excess over V1's reaches the threshold.
    let (v1, v3) = (passes[0].speed_radps, passes[2].speed_radps);
    let threshold = st.file.metrics.catch_threshold_nm;
    let seg = st.protocol.pass(2).unwrap();
    let excess = |q: f64| -> f64 {
        closed_form(tissue, reflex, d, v3, q).unwrap()
            - closed_form(tissue, reflex, d, v1, q).unwrap()
    };
    let (mut a, mut b) = (seg.from_rad, seg.to_rad);
    assert!(excess(a) < threshold && excess(b) > threshold);
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if excess(m) < threshold {
            a = m;
        } else {
            b = m;
        }
    }
    let want = b.to_degrees();
    let got = out.metrics.get("catch_angle_deg").unwrap();
    eprintln!("catch: measured {got:.3} deg, closed form {want:.3} deg");
    assert!(
        (got - want).abs() < 1.0,
        "catch {got} deg, closed form {want} deg"
    );
}

/// A bare limb (no patient) reads nothing at constant speed, level or under gravity; in the
/// ramps, no more than the engine's substeps make of the inertial torque (see
/// `robots::stretch_test::controller`): Î/8 of the change of acceleration over a step, at
/// most the profile's jerk V π²/(2 T_r²) times the step.
#[test]
fn a_bare_limb_reads_no_resistance_level_or_under_gravity() {
    for posture in ["horizontal", "vertical"] {
        let mut o = SHORT.to_vec();
        let p = format!("rig.posture=\"{posture}\"");
        o.push(&p);
        let mut st = setup("patient_stretch_test", &o);
        st.patient = None;
        let (out, passes) = st.run_passes().unwrap();
        let worst = passes
            .iter()
            .flat_map(|p| p.points.iter().map(|r| r.resistance_nm.abs()))
            .fold(0.0, f64::max);
        let at_speed = passes
            .iter()
            .enumerate()
            .flat_map(|(i, p)| cruising(&st, i, p, 0.1))
            .map(|r| r.resistance_nm.abs())
            .fold(0.0, f64::max);
        let pr = &st.protocol;
        let fastest = pr.speeds_radps.iter().copied().fold(0.0, f64::max);
        let jerk = fastest * std::f64::consts::PI.powi(2) / (2.0 * pr.ramp_s.powi(2));
        let bound = st.limb_model.inertia_kgm2 / 8.0 * jerk * st.schedule.dt_s;
        // The limb's weight times its lever: the motor's torque under gravity reaches it.
        let weight = st.limb.mass_kg * 9.81 * st.limb.com_m[0];
        let motor = out.metrics.get("peak_motor_torque_nm").unwrap();
        eprintln!(
            "{posture}: largest reading {worst:.3e} N·m (bound {bound:.3e}), at speed {at_speed:.2e} N·m; motor peak {motor:.3} N·m"
        );
        assert!(worst < 1.2 * bound, "{posture}: {worst} N·m");
        // At speed: nothing, but that the engine holds gravity's torque over each step from
        // its start, half a step behind the angle the rig compensates it at.
        let held = match posture {
            "vertical" => weight * fastest * 0.5 * st.schedule.dt_s,
            _ => 0.0,
        };
        assert!(
            at_speed < 1e-9 + held,
            "{posture}: {at_speed} N·m at speed (gravity held: {held})"
        );
        if posture == "vertical" {
            assert!(motor > 0.9 * weight, "{motor} against {weight}");
        }
        assert!(out.metrics.is_absent("resistance_rise_v3_over_v1"));
        assert!(out.metrics.is_absent("catch_angle_deg"));
    }
}

#[test]
fn the_same_seed_gives_the_same_csv() {
    let mut o = SHORT.to_vec();
    o.push("sensors.angle_noise_rad=1e-5");
    let csv = |seed: u64| {
        let s = format!("scenario.seed={seed}");
        let mut o = o.clone();
        o.push(&s);
        let out = setup("patient_stretch_test", &o).run(true, None).unwrap();
        rehabsim::record::csv::to_csv(&out.trace)
    };
    let a = csv(3);
    assert!(a.lines().count() > 1000, "{} rows", a.lines().count());
    assert_eq!(a, csv(3));
    assert_ne!(a, csv(4));
}
