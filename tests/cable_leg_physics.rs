//! The leg on rapier against the laws it must obey: the URDF's inertia lands in the engine
//! exactly, the cable geometry is the paper's Table 2, a free swing follows an RK4 integration
//! of the Lagrangian derived from the energies (3)–(4), energy is conserved without damping, and
//! joint limits hold.

mod common;

use rehabsim::analytic::rk4_step;
use rehabsim::model::urdf::load_str;
use rehabsim::physics::{PhysicsSettings, World};
use rehabsim::robots::cable_leg::analytic_model;
use rehabsim::robots::cable_leg::dynamics::{LegModel, Segment};

fn leg(urdf: &str) -> (rehabsim::model::PlanarModel, LegModel) {
    let model = load_str(urdf, "cable_leg.urdf").expect("loads");
    let frames: Vec<(usize, usize)> = (1..=4)
        .map(|i| {
            (
                model.frame_index(&format!("cuff_{i}")).unwrap(),
                model.frame_index(&format!("anchor_{i}")).unwrap(),
            )
        })
        .collect();
    let leg = analytic_model(&model, &frames, 9.81).expect("paper-shaped leg");
    (model, leg)
}

#[test]
fn table1_masses_com_and_inertia_reach_the_rapier_bodies() {
    let (model, _) = leg(&common::leg_urdf());
    let world = World::new(&model, &PhysicsSettings::default()).unwrap();
    let thigh = model.link_index("thigh").unwrap();
    let shank = model.link_index("shank").unwrap();
    // Table 1: m, c (COM below the proximal joint), I = m R^2.
    for (link, m, c, r) in [(thigh, 6.8, 0.189, 0.132), (shank, 3.6, 0.21, 0.121)] {
        let (mass, com, inertia) = world.body_mass_properties(link);
        assert!((mass - m).abs() < 1e-12, "mass {mass} vs {m}");
        assert!(
            com[0].abs() < 1e-12 && (com[1] + c).abs() < 1e-12,
            "com {com:?}"
        );
        assert!((inertia - m * r * r).abs() < 1e-12, "inertia {inertia}");
    }
    // Damping is the URDF's C = 0.2, not rapier's default 0.1.
    for j in 0..2 {
        assert!((world.joint_damping(j) - 0.2).abs() < 1e-15);
    }
    let zero = load_str(&common::leg_urdf_with_damping(0.0), "x").unwrap();
    let world = World::new(&zero, &PhysicsSettings::default()).unwrap();
    assert_eq!(world.joint_damping(0), 0.0);
}

#[test]
fn cable_geometry_is_table_2() {
    let (_, leg) = leg(&common::leg_urdf());
    // (segment, d, w, Px, Py) from Table 2.
    let table2 = [
        (Segment::Thigh, 0.157, 0.0472, 0.1, 2.0),
        (Segment::Thigh, 0.314, -0.0472, -1.0, -2.0),
        (Segment::Shank, 0.155, 0.0466, 0.4, 2.0),
        (Segment::Shank, 0.31, -0.0466, 1.0, -2.0),
    ];
    for (c, (seg, d, w, px, py)) in leg.cables.iter().zip(table2) {
        assert_eq!(c.segment, seg);
        assert!(
            (c.d_m - d).abs() < 1e-12 && (c.w_m - w).abs() < 1e-12,
            "{c:?}"
        );
        assert!((c.anchor_m[0] - px).abs() < 1e-12 && (c.anchor_m[1] - py).abs() < 1e-12);
    }
    // Table 1 through the same path.
    let p = leg.params;
    assert_eq!(p.thigh_length_m, 0.472);
    assert_eq!(p.com_m, [0.189, 0.21]);
    assert_eq!(p.stiffness_nm_per_rad, [1.0, 1.0]);
    assert_eq!(p.damping_nms_per_rad, [0.2, 0.2]);
}

#[test]
fn cuffs_move_with_the_leg_as_the_paper_kinematics_say() {
    // The engine's frame positions equal the paper's (1)-(2)-style cuff positions, mapped onto
    // URDF axes, at an arbitrary pose: this pins down the axis mapping and the sign of theta.
    let (model, leg) = leg(&common::leg_urdf());
    let mut world = World::new(&model, &PhysicsSettings::default()).unwrap();
    let q = [-0.7, 0.9];
    world.set_state(&q, &[0.0, 0.0]).unwrap();
    for i in 0..4 {
        let f = model.frame_index(&format!("cuff_{i}", i = i + 1)).unwrap();
        let engine = world.frame_position(f);
        let paper = rehabsim::robots::cable_leg::dynamics::paper_to_plane(leg.attachment(&q, i));
        assert!(
            (engine[0] - paper[0]).abs() < 1e-12 && (engine[1] - paper[1]).abs() < 1e-12,
            "cuff {i}: engine {engine:?} paper {paper:?}"
        );
    }
    // theta_1 < 0 lifts the thigh forwards (+x in URDF), as in Fig. 4 (flexion).
    let knee = world
        .link_pose(model.link_index("shank").unwrap())
        .translation;
    assert!(knee[0] > 0.0 && knee[1] < 0.0, "knee at {knee:?}");
}

/// Free swing from (30 deg, 20 deg), springs, dampers and limits off: rapier at 1 ms against
/// RK4 at 0.1 ms. (rapier is first order: 0.031 / 0.054 deg here, half that at 0.5 ms.)
#[test]
fn free_swing_matches_rk4_of_the_lagrangian_within_0_06_deg() {
    let (model, leg) = leg(&common::leg_urdf_gravity_only());
    let mut world = World::new(&model, &PhysicsSettings::default()).unwrap();
    let q0 = [30f64.to_radians(), 20f64.to_radians()];
    world.set_state(&q0, &[0.0, 0.0]).unwrap();
    let f = |_t: f64, x: &[f64]| {
        let a = leg.acceleration(&[x[0], x[1]], &[x[2], x[3]], &nalgebra::Vector2::zeros());
        vec![x[2], x[3], a.x, a.y]
    };
    let mut x = vec![q0[0], q0[1], 0.0, 0.0];
    let e0 = leg.energy(&q0, &[0.0, 0.0]);
    let (mut max_err, mut max_drift) = ([0.0f64; 2], 0.0f64);
    let (mut q, mut qd) = ([0.0; 2], [0.0; 2]);
    for step in 0..5000 {
        for sub in 0..10 {
            x = rk4_step(&f, step as f64 * 1e-3 + sub as f64 * 1e-4, &x, 1e-4);
        }
        world.step();
        world.joint_positions(&mut q);
        world.joint_velocities(&mut qd);
        for j in 0..2 {
            max_err[j] = max_err[j].max((q[j] - x[j]).to_degrees().abs());
        }
        max_drift = max_drift.max((leg.energy(&[x[0], x[1]], &[x[2], x[3]]) - e0).abs());
    }
    // The reference itself conserves energy (so it is a valid reference).
    assert!(max_drift < 1e-8, "RK4 energy drift {max_drift} J");
    // The swing is large enough to mean something.
    assert!(x[0].abs() > 0.1 || x[2].abs() > 0.1);
    assert!(
        max_err[0] <= 0.06 && max_err[1] <= 0.06,
        "max error {max_err:?} deg"
    );
}

#[test]
fn rapier_energy_drift_without_damping_is_small() {
    let (model, leg) = leg(&common::leg_urdf_free());
    let mut world = World::new(&model, &PhysicsSettings::default()).unwrap();
    let q0 = [30f64.to_radians(), 20f64.to_radians()];
    world.set_state(&q0, &[0.0, 0.0]).unwrap();
    let e0 = leg.energy(&q0, &[0.0, 0.0]);
    let scale = leg.energy(&[0.0, 0.0], &[0.0, 0.0]) - e0; // depth of the swing, J
    let (mut q, mut qd) = ([0.0; 2], [0.0; 2]);
    let mut worst = 0.0f64;
    for _ in 0..5000 {
        world.step();
        world.joint_positions(&mut q);
        world.joint_velocities(&mut qd);
        worst = worst.max((leg.energy(&q, &qd) - e0).abs());
    }
    assert!(
        worst < 0.01 * scale.abs(),
        "energy drift {worst} J of {scale} J"
    );
}

#[test]
fn damping_removes_energy_at_the_rate_c_theta_dot_squared() {
    // With damping C on both joints, dE/dt = -C (θ̇₁² + θ̇₂²): the energy lost up to each
    // instant equals the dissipation integrated along the engine's motion.
    let (model, leg) =
        leg(&common::leg_urdf_free()
            .replace("<dynamics damping=\"0\"", "<dynamics damping=\"0.2\""));
    let mut world = World::new(&model, &PhysicsSettings::default()).unwrap();
    let q0 = [30f64.to_radians(), 20f64.to_radians()];
    world.set_state(&q0, &[0.0, 0.0]).unwrap();
    let (mut q, mut qd) = ([0.0; 2], [0.0; 2]);
    let e0 = leg.energy(&q0, &[0.0, 0.0]);
    let (mut dissipated, mut worst) = (0.0f64, 0.0f64);
    for _ in 0..3000 {
        world.step();
        world.joint_positions(&mut q);
        world.joint_velocities(&mut qd);
        dissipated += 0.2 * (qd[0] * qd[0] + qd[1] * qd[1]) * world.dt_s();
        let lost = e0 - leg.energy(&q, &qd);
        worst = worst.max((lost - dissipated).abs());
    }
    assert!(dissipated > 0.3, "damping took only {dissipated} J");
    assert!(
        worst < 0.02 * dissipated,
        "energy lost and C θ̇² integrated part by {worst} J of {dissipated} J"
    );
}

#[test]
fn the_knee_limit_holds() {
    // Push the knee towards hyper-extension with 20 N m; Table A-2's limit is -5 deg.
    let (model, _) = leg(&common::leg_urdf());
    let mut world = World::new(&model, &PhysicsSettings::default()).unwrap();
    let knee = model.joint_index("knee").unwrap();
    let mut q = [0.0; 2];
    let mut lowest = 0.0f64;
    for _ in 0..2000 {
        world.apply_joint_effort(knee, -20.0);
        world.step();
        world.joint_positions(&mut q);
        lowest = lowest.min(q[knee]);
    }
    assert!(
        lowest < -4.0f64.to_radians(),
        "the push should reach the limit: {lowest}"
    );
    assert!(
        lowest > -5.5f64.to_radians(),
        "knee went to {} deg",
        lowest.to_degrees()
    );
}

#[test]
fn a_limit_switched_off_far_from_its_bound_still_stops_a_fast_joint() {
    // The world switches a limit row on only near its bound (World::gate_limits). Thrown from
    // 60 deg of flexion at Table A-2's hip extension limit (+20 deg) by 150 N m, the hip
    // arrives at several rad/s and must still stop there.
    let (model, _) = leg(&common::leg_urdf());
    let mut world = World::new(&model, &PhysicsSettings::default()).unwrap();
    let hip = model.joint_index("hip").unwrap();
    world
        .set_state(&[-60f64.to_radians(), 0.0], &[0.0, 0.0])
        .unwrap();
    let (mut q, mut qd) = ([0.0; 2], [0.0; 2]);
    let (mut highest, mut fastest) = (f64::MIN, 0.0f64);
    for _ in 0..1000 {
        world.apply_joint_effort(hip, 150.0);
        world.step();
        world.joint_positions(&mut q);
        world.joint_velocities(&mut qd);
        highest = highest.max(q[hip]);
        fastest = fastest.max(qd[hip]);
    }
    assert!(fastest > 3.0, "the hip should arrive fast: {fastest} rad/s");
    assert!(
        highest < 21f64.to_radians() && highest > 19f64.to_radians(),
        "hip went to {} deg",
        highest.to_degrees()
    );
}

#[test]
fn a_joint_effort_is_a_generalised_force() {
    // A hip torque tau on the hanging leg gives theta_1'' = tau / M11(0) at rest.
    let (model, leg) = leg(&common::leg_urdf_free());
    let mut world = World::new(&model, &PhysicsSettings::default()).unwrap();
    let hip = model.joint_index("hip").unwrap();
    world.apply_joint_effort(hip, 2.0);
    world.step();
    let mut qd = [0.0; 2];
    world.joint_velocities(&mut qd);
    let expect = leg.acceleration(&[0.0, 0.0], &[0.0, 0.0], &nalgebra::Vector2::new(2.0, 0.0));
    let acc = qd[0] / world.dt_s();
    assert!(
        (acc - expect.x).abs() < 0.01 * expect.x.abs(),
        "{acc} vs {}",
        expect.x
    );
}

/// The springs: the hanging leg's small oscillations have the frequencies of the linearised
/// Lagrangian, sqrt(eig(M(0)^-1 (K + dg/dtheta(0)))), here with gravity off so that only the
/// springs restore.
#[test]
fn small_oscillations_on_the_springs_have_the_linearised_frequencies() {
    let (model, leg) = leg(&common::leg_urdf_free());
    let settings = PhysicsSettings {
        gravity_mps2: [0.0, 0.0],
        dt_s: 2.5e-4,
        ..Default::default()
    };
    let mut world = World::new(&model, &settings).unwrap();
    // Excite the slow mode only: its eigenvector, small amplitude.
    let m = leg.mass_matrix(&[0.0, 0.0]);
    let k = nalgebra::Matrix2::new(1.0, 0.0, 0.0, 1.0);
    let a = m.try_inverse().unwrap() * k;
    let eig = a.eigenvalues().expect("real eigenvalues");
    let slow = eig.x.min(eig.y);
    let v = (a - nalgebra::Matrix2::identity() * eig.x.max(eig.y))
        .column(0)
        .into_owned();
    let v = v / v.norm() * 0.01;
    world.set_state(&[v.x, v.y], &[0.0, 0.0]).unwrap();
    // Period from successive upward zero crossings of the hip angle.
    let (mut q, mut last, mut crossings) = ([0.0; 2], v.x, Vec::new());
    for step in 0..200_000 {
        world.step();
        world.joint_positions(&mut q);
        if last < 0.0 && q[0] >= 0.0 {
            crossings.push(step as f64 * settings.dt_s);
        }
        last = q[0];
    }
    assert!(crossings.len() >= 3, "{crossings:?}");
    let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let expect = 2.0 * std::f64::consts::PI / slow.sqrt();
    assert!(
        (period - expect).abs() < 0.01 * expect,
        "period {period} s vs {expect} s"
    );
}

#[test]
fn a_cables_generalised_force_in_the_engine_is_the_papers_b_f() {
    // The engine's virtual work of each cable's pull on its cuff (and its anchor, which does
    // not move) at arbitrary poses equals the column of the cable Jacobian B (13)-(14) times
    // its tension (Q = B f with the sign the derivation gives), and a tension applied through
    // the engine moves the leg as Q predicts over one step.
    let (model, leg) = leg(&common::leg_urdf_free());
    let mut world = World::new(&model, &PhysicsSettings::default()).unwrap();
    let frames: Vec<(usize, usize)> = (1..=4)
        .map(|i| {
            (
                model.frame_index(&format!("cuff_{i}")).unwrap(),
                model.frame_index(&format!("anchor_{i}")).unwrap(),
            )
        })
        .collect();
    for q in [[-0.7, 0.9], [0.1, 0.2], [-1.2, 1.6], [0.0, 0.0]] {
        world.set_state(&q, &[0.0, 0.0]).unwrap();
        let b = leg.cable_jacobian(&q);
        for (i, &(cuff, anchor)) in frames.iter().enumerate() {
            let mut got = [0.0; 2];
            world.add_cable_generalized_force(cuff, anchor, 10.0, &mut got);
            for j in 0..2 {
                let expect = 10.0 * b[(j, i)];
                assert!(
                    (got[j] - expect).abs() < 1e-9,
                    "q {q:?}, cable {}, joint {j}: engine {} against B f {expect}",
                    i + 1,
                    got[j]
                );
            }
        }
    }
    // Through the engine: gravity off, the leg at rest, cable 2 pulling 20 N for one step.
    let free = World::new(
        &model,
        &PhysicsSettings {
            gravity_mps2: [0.0, 0.0],
            ..Default::default()
        },
    );
    let mut w = free.unwrap();
    let q = [-0.4, 0.5];
    w.set_state(&q, &[0.0, 0.0]).unwrap();
    let mut tau = [0.0; 2];
    w.add_cable_generalized_force(frames[1].0, frames[1].1, 20.0, &mut tau);
    w.apply_cable_tension(frames[1].0, frames[1].1, 20.0);
    w.step();
    let mut qd = [0.0; 2];
    w.joint_velocities(&mut qd);
    let mut weightless = leg.clone();
    weightless.params.gravity_mps2 = 0.0;
    let want = weightless.acceleration(&q, &[0.0, 0.0], &nalgebra::Vector2::new(tau[0], tau[1]));
    for j in 0..2 {
        let acc = qd[j] / w.dt_s();
        let want = want[j];
        assert!(
            (acc - want).abs() < 0.01 * want.abs().max(1.0),
            "joint {j}: engine {acc} rad/s², Q predicts {want}"
        );
    }
}
