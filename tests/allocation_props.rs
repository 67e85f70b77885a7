//! Property tests of the cable-force allocation (section 4, Eqs. 27-31): whatever the leg's pose,
//! the requested torques and the previous tensions, every tension stays within [f_min, f_max]
//! and within Δf_max of the previous one, exactly one cable per segment is active (the others at
//! f_min), and when nothing clamps, the chosen case reproduces the requested torques.

mod common;

use nalgebra::{Vector2, Vector4};
use proptest::prelude::*;
use rehabsim::model::urdf::load_str;
use rehabsim::robots::cable_leg::analytic_model;
use rehabsim::robots::cable_leg::controller::{
    active_forces, allocate, Allocation, CableLimits, Case,
};
use rehabsim::robots::cable_leg::dynamics::LegModel;
use std::sync::OnceLock;

fn leg() -> &'static LegModel {
    static LEG: OnceLock<LegModel> = OnceLock::new();
    LEG.get_or_init(|| {
        let model = load_str(&common::leg_urdf(), "cable_leg.urdf").unwrap();
        let frames: Vec<(usize, usize)> = (1..=4)
            .map(|i| {
                (
                    model.frame_index(&format!("cuff_{i}")).unwrap(),
                    model.frame_index(&format!("anchor_{i}")).unwrap(),
                )
            })
            .collect();
        analytic_model(&model, &frames, 9.81).unwrap()
    })
}

const LIMITS: [CableLimits; 4] = [CableLimits {
    f_min_n: 0.1,
    f_max_n: 100.0,
    df_max_n: 2.0,
}; 4];

/// A previous state the controller can be in: a case, its active cables anywhere in range, the
/// others at f_min.
fn previous() -> impl Strategy<Value = (Option<Case>, [f64; 4])> {
    (
        prop::option::of(0usize..4),
        prop::array::uniform4(0.1f64..100.0),
    )
        .prop_map(|(c, f)| match c {
            None => (None, [0.1; 4]),
            Some(i) => {
                let case = Case::ALL[i];
                let mut f = f;
                for (j, x) in f.iter_mut().enumerate() {
                    if !case.is_active(j) {
                        *x = 0.1;
                    }
                }
                (Some(case), f)
            }
        })
}

/// A situation: a pose, the requested torques, and the previous case and tensions.
type Situation = ([f64; 2], [f64; 2], Option<Case>, [f64; 4]);

fn situation() -> impl Strategy<Value = Situation> {
    (
        -1.4f64..0.3,
        0.0f64..2.0,
        prop::array::uniform2(-150.0f64..150.0),
        previous(),
    )
        .prop_map(|(hip, knee, requested, (case, prev))| ([hip, knee], requested, case, prev))
}

/// Moment arms at the situation's pose and the allocation there.
fn allocate_in(s: &Situation) -> (nalgebra::Matrix2x4<f64>, Allocation) {
    let (q, requested, prev_case, prev) = s;
    let b = leg().cable_jacobian(q);
    let a = allocate(&Vector2::from(*requested), &b, prev, *prev_case, &LIMITS);
    (b, a)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn tensions_respect_every_limit_and_one_cable_per_segment_is_active(s in situation()) {
        let (_, a) = allocate_in(&s);
        let prev = s.3;
        for (i, &f) in a.forces_n.iter().enumerate() {
            prop_assert!((0.1..=100.0).contains(&f), "cable {i}: {f}");
            prop_assert!((f - prev[i]).abs() <= 2.0 + 1e-9, "cable {i}: {} -> {f}", prev[i]);
            if !a.case.is_active(i) {
                prop_assert_eq!(f, 0.1);
            }
        }
        prop_assert!(a.case.thigh < 2 && (2..4).contains(&a.case.shank));
    }

    #[test]
    fn the_previous_case_is_kept_when_it_is_acceptable(s in situation()) {
        let (b, a) = allocate_in(&s);
        if let Some(p) = s.2 {
            if let Some([x, y]) = active_forces(p, &Vector2::from(s.1), &b, &LIMITS) {
                if x > 0.0 && y > 0.0 {
                    prop_assert_eq!(a.case, p);
                }
            }
        }
    }
}

/// A situation whose request the previous case can meet within one rate step: a pose, a case
/// with its active tensions, and the torques those tensions moved by up to ±2 N make.
fn reachable() -> impl Strategy<Value = Situation> {
    (
        -1.4f64..0.3,
        0.0f64..2.0,
        0usize..4,
        prop::array::uniform2(2.1f64..97.9),
        prop::array::uniform2(-1.99f64..1.99),
    )
        .prop_map(|(hip, knee, c, active, step)| {
            let case = Case::ALL[c];
            let mut prev = [0.1; 4];
            prev[case.thigh] = active[0];
            prev[case.shank] = active[1];
            let mut next = prev;
            next[case.thigh] += step[0];
            next[case.shank] += step[1];
            let q = [hip, knee];
            let requested = leg().cable_jacobian(&q) * Vector4::from(next);
            (q, [requested.x, requested.y], Some(case), prev)
        })
}

/// When the chosen case's forces need no clamping, the cables produce exactly the requested
/// torques. The assertion only applies to such cases, so the test counts how many of the
/// generated situations reached it and fails if too few did. (Of the broad situations of the
/// other properties none does: a request at random is almost never within one rate step of
/// the previous tensions; hence the reachable ones here.)
#[test]
fn an_unclamped_allocation_reproduces_the_requested_torques() {
    use proptest::test_runner::{Config, TestCaseError, TestRunner};
    let cases = 2000;
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    });
    let reached = std::cell::Cell::new(0u32);
    let result = runner.run(&reachable(), |s| {
        let (b, a) = allocate_in(&s);
        let (requested, prev) = (Vector2::from(s.1), s.3);
        let active = [a.case.thigh, a.case.shank];
        let unclamped = active
            .iter()
            .zip(a.unclamped_n)
            .all(|(&i, f)| (0.1..=100.0).contains(&f) && (f - prev[i]).abs() <= 2.0);
        if a.acceptable && unclamped {
            reached.set(reached.get() + 1);
            let produced = b * Vector4::from(a.forces_n);
            if (produced - requested).norm() >= 1e-8 {
                return Err(TestCaseError::fail(format!(
                    "requested {requested:?}, produced {produced:?}"
                )));
            }
        }
        Ok(())
    });
    assert!(result.is_ok(), "{result:?}");
    // Every reachable situation reaches it: its case is acceptable, so it is kept.
    assert!(
        reached.get() == cases,
        "only {} of {cases} situations reached the assertion",
        reached.get()
    );
}

#[test]
fn each_case_drives_the_leg_the_way_its_cables_pull() {
    // Hanging leg: cable 2 (front of thigh, anchor up-front) flexes the hip (theta_1 < 0),
    // cable 1 (behind) extends it; cable 3 (behind shank) flexes the knee (theta_2 > 0).
    let b = leg().cable_jacobian(&[0.0, 0.0]);
    assert!(b[(0, 1)] < 0.0 && b[(0, 0)] > 0.0, "{b}");
    assert!(b[(1, 2)] > 0.0 && b[(1, 3)] < 0.0, "{b}");
    assert_eq!(
        (b[(1, 0)], b[(1, 1)]),
        (0.0, 0.0),
        "thigh cables cannot move the knee"
    );
}

#[test]
fn a_reachable_request_is_met_exactly_by_the_case_that_can_pull_it() {
    // Torques made by cables 2 and 3 (case 3) within one rate step of pre-tension: the
    // allocation must find case 3 and those very tensions.
    let q = [-0.5, 0.5];
    let b = leg().cable_jacobian(&q);
    let f = [0.1, 1.5, 1.2, 0.1];
    let requested = b * Vector4::from(f);
    let a = allocate(&requested, &b, &[0.1; 4], None, &LIMITS);
    assert_eq!(a.case.number(), 3);
    assert!(a.acceptable);
    for (got, want) in a.forces_n.iter().zip(f) {
        assert!((got - want).abs() < 1e-9, "{:?}", a.forces_n);
    }
}

#[test]
fn a_singular_cable_case_is_skipped_never_a_nan() {
    // Cable 1 through the hip: no moment arm, so cases 1 and 2 cannot be solved.
    let mut b = leg().cable_jacobian(&[0.0, 0.3]);
    b[(0, 0)] = 0.0;
    let a = allocate(&Vector2::new(-5.0, 1.0), &b, &[0.1; 4], None, &LIMITS);
    assert_eq!(a.singular_cases, 2);
    assert!(a.forces_n.iter().all(|f| f.is_finite()));
    assert_eq!(a.case.thigh, 1);
}
