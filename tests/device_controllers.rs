//! The device's controller library: the tension distribution over the cable leg's four cables,
//! Emken's assist-as-needed adaptation, and the admittance law.

use nalgebra::DVector;
use proptest::prelude::*;
use rehabsim::cosim::Controller;
use rehabsim::robots::device::controller::{distribute, frame_of, Assist, Law, Sensors, AAN_BINS};
use rehabsim::robots::device::trajectory::Movement;
use rehabsim::robots::device::Setup;
use rehabsim::scenario::Scenario;
use std::path::Path;

fn setup(file: &str, overrides: &[&str]) -> Setup {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Setup::new(&Scenario::load(&path, &o).unwrap()).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    /// Along the path (35)'s range: the tensions stay in Table 3's [0.1, 100] N for any joint
    /// torque, and a torque that tensions in range can give (τ = B f*) is given exactly, from
    /// either reference tension.
    #[test]
    fn the_tension_distribution_keeps_the_bounds_and_reproduces_the_torques(
        hip in -60.0f64..0.0, knee in 0.0f64..45.0,
        f_star in proptest::collection::vec(0.1f64..100.0, 4),
        t_hip in -200.0f64..200.0, t_knee in -200.0f64..200.0,
    ) {
        let s = setup("scenarios/device_cable_leg_passive.toml", &[]);
        let c = s.controller();
        let q = [hip.to_radians(), knee.to_radians()];
        let b = c.moment_arms(&q);
        let (lo, hi) = (vec![0.1; 4], vec![100.0; 4]);
        let given = &b * DVector::from_vec(f_star.clone());
        for reference in [vec![0.1; 4], vec![50.05; 4]] {
            let f = distribute(&b, &given, &lo, &hi, &reference);
            let back = &b * DVector::from_vec(f.clone());
            prop_assert!((back.clone() - &given).amax() < 1e-6, "q = ({hip}, {knee}) deg: B f = {back:?}, tau = {given:?}, f = {f:?}");
            let any = distribute(&b, &DVector::from_vec(vec![t_hip, t_knee]), &lo, &hi, &reference);
            for fi in f.iter().chain(&any) {
                prop_assert!((0.1 - 1e-12..=100.0 + 1e-12).contains(fi), "tension {fi} N");
            }
        }
    }
}

#[test]
fn the_cable_leg_as_a_device_follows_the_path_with_tensions_in_range() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/device_cable_leg_passive.toml");
    let o = rehabsim::robots::simulate(&Scenario::load(&path, &[]).unwrap(), false).unwrap();
    assert!(o.incomplete.is_none());
    let hip = o.metrics.get("ss_max_abs_err_hip_deg").unwrap();
    let knee = o.metrics.get("ss_max_abs_err_knee_deg").unwrap();
    // Joint impedance at the paper's K_d = 25 N m/rad through four tension-only cables.
    // Measured: 1.04 and 0.71 deg (the dedicated switching impedance control: 0.84, 1.21).
    assert!(hip < 1.5 && knee < 1.5, "hip {hip} deg, knee {knee} deg");
    let peak = o.metrics.get("peak_tension_n").unwrap();
    assert!(peak <= 100.0 && peak > 10.0, "peak tension {peak} N");
}

fn movement(index: usize) -> Movement {
    Movement {
        index,
        from: [0.0, 0.0],
        to: if index.is_multiple_of(2) {
            [0.1, 0.0]
        } else {
            [0.0, 0.1]
        },
        moving: true,
        start_s: index as f64,
    }
}

/// Emken et al. (2007): F_{i+1} = f F_i + g e_i per phase bin. A constant error e in the
/// movement's frame gives F_n = g e (1 − fⁿ)/(1 − f); once the error is gone, F decays as fⁿ.
#[test]
fn assist_as_needed_learns_from_the_error_and_forgets() {
    let (f, g) = (0.8, 200.0);
    let mut a = Assist::new(f, g);
    let e_local = [0.004, -0.002]; // along, across, m
    let mut expected = [0.0f64; 2];
    for i in 0..12 {
        let m = movement(i);
        let (t, n) = frame_of(&m);
        let e = [
            e_local[0] * t[0] + e_local[1] * n[0],
            e_local[0] * t[1] + e_local[1] * n[1],
        ];
        let mut out = [0.0; 2];
        for bin in 0..AAN_BINS {
            out = a.update(&m, bin, e);
        }
        // What the bin gives now is what it learnt from the movements before.
        let local = [out[0] * t[0] + out[1] * t[1], out[0] * n[0] + out[1] * n[1]];
        for k in 0..2 {
            assert!(
                (local[k] - expected[k]).abs() < 1e-9,
                "movement {i}: {local:?} vs {expected:?}"
            );
            expected[k] = f * expected[k] + g * e_local[k];
        }
    }
    let limit = g * e_local[0] / (1.0 - f);
    assert!((expected[0] - limit).abs() < 0.1 * limit.abs());
    // Without error, forgetting: each movement keeps f of the force.
    let before = a.feedforward[0];
    for i in 12..15 {
        for bin in 0..AAN_BINS {
            a.update(&movement(i), bin, [0.0, 0.0]);
        }
    }
    a.update(&movement(15), 0, [0.0, 0.0]);
    let after = a.feedforward[0];
    let f3 = f * f * f;
    // The first of these movements still learnt the error of movement 11.
    let learnt = [
        f * before[0] + g * e_local[0],
        f * before[1] + g * e_local[1],
    ];
    for k in 0..2 {
        assert!((after[k] - f3 * learnt[k]).abs() < 1e-9, "{after:?}");
    }
}

/// The admittance law: a steady hand force F on a virtual mass M_a with damping D_a moves the
/// reference at F/D_a once the transient e^{-t D_a/M_a} is gone.
#[test]
fn admittance_moves_the_reference_at_the_force_over_the_damping() {
    let s = setup(
        "scenarios/device_reaching_passive.toml",
        &[
            "controller.kind=\"admittance\"",
            "controller.admittance_mass_kg=2.0",
            "controller.admittance_damping_ns_per_m=40.0",
            "trajectory.kind=\"hold\"",
        ],
    );
    assert!(matches!(
        s.controller.law,
        Law::Task {
            admittance: Some(_),
            ..
        }
    ));
    let mut c = s.controller();
    let n = s.device.ndofs();
    let (fx, fz) = (4.0, -2.0);
    let period = s.file.controller.period_s;
    let mut desired = Vec::new();
    let steps = 1000; // 2 s, 20 time constants
    for k in 0..steps {
        let sensors = Sensors {
            t_s: k as f64 * period,
            q: s.q0[..n].to_vec(),
            qd: vec![0.0; n],
            brace_force_n: Some([fx, fz]),
        };
        desired = c.update(&sensors).desired;
    }
    let start = &s.controller.trajectory.at(0.0).x;
    let t = steps as f64 * period;
    let tau = 2.0 / 40.0;
    // x_o(t) = (F/D)(t − τ(1 − e^{−t/τ})), discretised at the control period.
    for (k, f) in [fx, fz].into_iter().enumerate() {
        let want = f / 40.0 * (t - tau * (1.0 - (-t / tau).exp()));
        let got = desired[k] - start[k];
        assert!(
            (got - want).abs() < 0.01 * want.abs(),
            "axis {k}: {got} m vs {want} m"
        );
    }
}
