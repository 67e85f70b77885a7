//! The six-bar's analytic 1-DOF model (Eqs. 6–8, [`super::model`]) against the engine, in
//! `rehabsim validate`:
//!
//! - a constant crank torque from rest: every joint of the engine's tree against the model's
//!   crank angle (RK4) mapped through the position analysis, at dt, dt/2, dt/4 for the
//!   convergence order; the energy book K + V − τ(q − q₀) holds constant in both;
//! - the crank-speed controller closed on the engine, its applied torques replayed open loop
//!   into the model: the crank angle against the engine's;
//! - an unpowered swing from rest: the engine's energy drift;
//! - I(q), V′(q) and ½ I′(q) q̇² identified from the engine at sampled crank angles (the
//!   velocity a ± torque impulse gives in one short step, and the acceleration at rest and
//!   in motion), against the model's. A constrained tree has no meaningful joint-space mass
//!   matrix to compare: the reduced inertia is what the model claims.

use super::controller::{Controller, Sensors};
use super::model::Linkage;
use super::setup::Setup;
use crate::cosim::Controller as _;
use crate::error::Result;
use crate::model::PlanarModel;
use crate::physics::{PhysicsSettings, World};
use crate::scenario::Scenario;
use crate::validate::{Report, Trajectory, Unit, PRINTED_TOLERANCE};
use serde::Deserialize;

crate::scenario_file! {
    /// A six-bar validate scenario.
    pub struct ValidateFile {
        /// `[validate]`.
        pub validate: ValidateSection,
    }
}

/// `[validate]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValidateSection {
    /// The run scenario whose linkage, start and speed controller are validated.
    pub run: String,
    /// The constant crank torque of the first experiment, N·m.
    pub constant_torque_nm: f64,
    /// Where the unpowered swing starts, % of the gait cycle.
    pub swing_from_gait_pct: f64,
    /// Crank angles the reduced inertia is identified at.
    pub identification_angles: usize,
    /// Crank speed of the Coriolis identification, rad/s.
    #[serde(default = "three")]
    pub identification_speed_radps: f64,
    /// Run dt/2 and dt/4 too.
    #[serde(default)]
    pub convergence: bool,
}

fn three() -> f64 {
    3.0
}

/// Samples per second of the trajectories.
const SAMPLE_HZ: f64 = 200.0;

struct Case<'a> {
    setup: &'a Setup,
    settings: PhysicsSettings,
    duration_s: f64,
    q0: f64,
}

fn full(setup: &Setup, q: [f64; 5]) -> Vec<f64> {
    let mut v = vec![0.0; setup.model.ndofs()];
    for (k, &j) in setup.linkage.index.joints.iter().enumerate() {
        v[j] = q[k];
    }
    v
}

/// Every joint's coordinate and rate at crank coordinate q; an error where the linkage does not
/// assemble (a URDF whose crank does not turn fully, a start where it cannot be).
fn state(setup: &Setup, q: f64, qd: f64) -> Result<(Vec<f64>, Vec<f64>)> {
    let l = &setup.linkage;
    match (l.joint_positions(q), l.joint_velocities(q, qd)) {
        (Some(p), Some(v)) => Ok((full(setup, p), full(setup, v))),
        _ => Err(unassembled(setup, q)),
    }
}

fn unassembled(setup: &Setup, q: f64) -> crate::error::Error {
    crate::error::Error::Urdf {
        file: setup.model.source.clone(),
        message: format!(
            "the six-bar does not assemble at crank coordinate {:.1} deg ({:.1} % of the gait cycle): the validation needs a crank that turns fully",
            q.to_degrees(),
            100.0 * q / std::f64::consts::TAU
        ),
    }
}

/// The engine under `torque(step, world)`; samples (t, q, qd) and the energy book.
fn engine(
    c: &Case,
    dt: f64,
    torque: &mut dyn FnMut(u64, &World) -> f64,
) -> Result<(Trajectory, Vec<f64>, Vec<f64>)> {
    let mut w = World::new(
        &c.setup.model,
        &PhysicsSettings {
            dt_s: dt,
            ..c.settings
        },
    )?;
    let (q, qd) = state(c.setup, c.q0, 0.0)?;
    w.set_state(&q, &qd)?;
    let crank = c.setup.linkage.index.joints[0];
    let n = c.setup.model.ndofs();
    let steps = (c.duration_s / dt).round() as u64;
    let every = ((1.0 / SAMPLE_HZ) / dt).round().max(1.0) as u64;
    let (mut out, mut book, mut applied) = (Trajectory::default(), vec![], vec![]);
    let (mut qv, mut qdv) = (vec![0.0; n], vec![0.0; n]);
    let mut work = 0.0;
    let e0 = w.kinetic_energy() + w.gravity_potential_energy();
    let mut push = |w: &World, t: f64, work: f64, out: &mut Trajectory, book: &mut Vec<f64>| {
        w.joint_positions(&mut qv);
        w.joint_velocities(&mut qdv);
        out.t.push(t);
        out.q.push(qv.clone());
        out.qd.push(qdv.clone());
        book.push(w.kinetic_energy() + w.gravity_potential_energy() - work - e0);
    };
    push(&w, 0.0, 0.0, &mut out, &mut book);
    let mut qq = vec![0.0; n];
    for s in 0..steps {
        w.joint_positions(&mut qq);
        let before = qq[crank];
        let tau = torque(s, &w);
        applied.push(tau);
        w.apply_joint_effort(crank, tau);
        w.step();
        w.joint_positions(&mut qq);
        work += tau * (qq[crank] - before);
        if (s + 1) % every == 0 {
            push(&w, (s + 1) as f64 * dt, work, &mut out, &mut book);
        }
    }
    Ok((out, book, applied))
}

/// The model by RK4 under the piecewise-constant torques `tau[k]` over steps of `dt`
/// (`substeps` RK4 steps each), sampled as [`engine`]; and its energy book.
fn model(c: &Case, dt: f64, tau: &dyn Fn(u64) -> f64, substeps: usize) -> (Trajectory, Vec<f64>) {
    let l = &c.setup.linkage;
    let steps = (c.duration_s / dt).round() as u64;
    let every = ((1.0 / SAMPLE_HZ) / dt).round().max(1.0) as u64;
    let (mut x, mut v) = (c.q0, 0.0);
    let e = |x: f64, v: f64| l.energy(x, v).map_or(f64::NAN, |(k, p)| k + p);
    let e0 = e(x, v);
    let mut work = 0.0;
    let (mut out, mut book) = (Trajectory::default(), vec![]);
    let push = |x: f64, v: f64, t: f64, work: f64, out: &mut Trajectory, book: &mut Vec<f64>| {
        out.t.push(t);
        out.q
            .push(full(c.setup, l.joint_positions(x).unwrap_or([f64::NAN; 5])));
        out.qd.push(full(
            c.setup,
            l.joint_velocities(x, v).unwrap_or([f64::NAN; 5]),
        ));
        book.push(e(x, v) - work - e0);
    };
    push(x, v, 0.0, 0.0, &mut out, &mut book);
    let h = dt / substeps as f64;
    for s in 0..steps {
        let t = tau(s);
        let f = |x: f64, v: f64| (v, l.acceleration(x, v, t).unwrap_or(f64::NAN));
        let before = x;
        for _ in 0..substeps {
            let k1 = f(x, v);
            let k2 = f(x + 0.5 * h * k1.0, v + 0.5 * h * k1.1);
            let k3 = f(x + 0.5 * h * k2.0, v + 0.5 * h * k2.1);
            let k4 = f(x + h * k3.0, v + h * k3.1);
            x += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            v += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        }
        work += t * (x - before);
        if (s + 1) % every == 0 {
            push(x, v, (s + 1) as f64 * dt, work, &mut out, &mut book);
        }
    }
    (out, book)
}

/// Max and RMS |a − b| per coordinate, degrees.
fn diff(a: &Trajectory, b: &Trajectory) -> (Vec<f64>, Vec<f64>) {
    let n = a.q.first().map_or(0, Vec::len);
    let (mut max, mut sum) = (vec![0.0f64; n], vec![0.0; n]);
    let m = a.q.len().min(b.q.len());
    for i in 0..m {
        for j in 0..n {
            let d = (a.q[i][j] - b.q[i][j]).to_degrees().abs();
            max[j] = if d.is_nan() { f64::NAN } else { max[j].max(d) };
            sum[j] += d * d;
        }
    }
    (
        max,
        sum.iter().map(|s| (s / m.max(1) as f64).sqrt()).collect(),
    )
}

/// Steps of 0.1 ms an identification lasts: the loop closures' impulses converge over a few
/// steps, not within one (one step with rapier's default 4 iterations gives I 60 % low).
const IDENTIFY_STEPS: u32 = 10;

/// Solver iterations at which the engine's loop closures have converged within an
/// identification's millisecond (the model's I(q) is then matched to about 2·10⁻⁴).
const CONVERGED_ITERATIONS: usize = 100;

/// I(q), V′(q), ½ I′(q) q̇² from the engine at crank angle q (see the module docs): the
/// crank's speed after 1 ms from rest under ±1 N·m, and from speed q̇ under none.
fn identify(setup: &Setup, settings: &PhysicsSettings, q: f64, speed: f64) -> Result<[f64; 3]> {
    let dt = 1e-4;
    let crank = setup.linkage.index.joints[0];
    let n = setup.model.ndofs();
    let one = |qd0: f64, tau: f64| -> Result<f64> {
        let mut w = World::new(
            &setup.model,
            &PhysicsSettings {
                dt_s: dt,
                ..*settings
            },
        )?;
        let (qq, qd) = state(setup, q, qd0)?;
        w.set_state(&qq, &qd)?;
        for _ in 0..IDENTIFY_STEPS {
            w.apply_joint_effort(crank, tau);
            w.step();
        }
        let mut v = vec![0.0; n];
        w.joint_velocities(&mut v);
        Ok(v[crank])
    };
    let t = 1.0;
    let (up, down) = (one(0.0, t)?, one(0.0, -t)?);
    let span = dt * IDENTIFY_STEPS as f64;
    let inertia = 2.0 * t * span / (up - down);
    let at_rest = (up + down) / (2.0 * span);
    let gravity = -inertia * at_rest;
    let moving = (one(speed, 0.0)? - speed) / span;
    Ok([inertia, gravity, -inertia * moving - gravity])
}

/// The validation (see the module docs).
pub fn run(scenario: &Scenario) -> Result<(Report, PlanarModel)> {
    let file: ValidateFile = scenario.parse()?;
    scenario.check_physics(&file.physics)?;
    let v = &file.validate;
    let path = scenario.resolve(&v.run);
    let run_scenario = Scenario::load(&path, &[]).map_err(|e| {
        scenario.error_at("validate.run", format!("validate.run = \"{}\": {e}", v.run))
    })?;
    let setup = Setup::new(&run_scenario).map_err(|e| {
        scenario.error_at(
            "validate.run",
            format!(
                "validate.run = \"{}\": not a six-bar run scenario: {e}",
                v.run
            ),
        )
    })?;
    scenario.check_range(
        "validate.constant_torque_nm",
        v.constant_torque_nm,
        -120.0..120.0,
        "a crank torque within the motor's peak (N·m)",
    )?;
    scenario.check_range(
        "validate.swing_from_gait_pct",
        v.swing_from_gait_pct,
        0.0..100.0,
        "a gait phase (%)",
    )?;
    scenario.check_range(
        "validate.identification_speed_radps",
        v.identification_speed_radps,
        0.0..50.0,
        "a crank speed (rad/s)",
    )?;
    if v.identification_angles < 2 {
        return Err(scenario.error_at(
            "validate.identification_angles",
            "validate.identification_angles must be at least 2",
        ));
    }
    let settings = file.physics.settings();
    let dt = settings.dt_s;
    let tau = v.constant_torque_nm;
    let q_start = std::f64::consts::TAU * setup.file.initial.gait_pct / 100.0;
    let case = Case {
        setup: &setup,
        settings,
        duration_s: scenario.meta.duration_s,
        q0: q_start,
    };
    // 1. Constant torque from rest, and the convergence order.
    let (phys, book_p, _) = engine(&case, dt, &mut |_, _| tau)?;
    let (ana, book_a) = model(&case, dt, &|_| tau, 8);
    let (max_abs_diff, rms_diff) = diff(&phys, &ana);
    let convergence = if v.convergence {
        let mut errs = vec![[0.0; 3]; max_abs_diff.len()];
        for (i, f) in [1.0, 2.0, 4.0].into_iter().enumerate() {
            let (p, _, _) = engine(&case, dt / f, &mut |_, _| tau)?;
            let (a, _) = model(&case, dt / f, &|_| tau, 8);
            for (j, e) in diff(&p, &a).0.into_iter().enumerate() {
                errs[j][i] = e;
            }
        }
        let order = errs
            .iter()
            .filter(|e| e[0] > 1e-9)
            .map(|e| ((e[0] / e[1]).log2() + (e[1] / e[2]).log2()) / 2.0)
            .fold(f64::INFINITY, f64::min);
        Some((errs, order))
    } else {
        None
    };
    let peak_ke = ana.q.iter().zip(&ana.qd).map(|(q, qd)| {
        let c = setup.linkage.index.joints[0];
        setup.linkage.energy(q[c], qd[c]).map_or(0.0, |e| e.0)
    });
    let peak_ke = peak_ke.fold(0.0, f64::max);
    let book_drift = book_p.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    // 2. The speed controller closed on the engine, replayed into the model.
    let cfg = &setup.file.controller;
    let spc = (cfg.period_s / dt).round().max(1.0) as u64;
    let mut ctl = Controller::new(
        cfg,
        setup.linkage.clone(),
        q_start,
        0.0,
        setup.file.sensors.speed_filter_s,
    );
    let crank = setup.linkage.index.joints[0];
    let counts = std::f64::consts::TAU / setup.file.sensors.encoder_counts_per_turn;
    let peak = setup.file.motor.peak_torque_nm;
    let mut held = 0.0;
    let mut qbuf = vec![0.0; setup.model.ndofs()];
    let (closed, _, applied) = engine(&case, dt, &mut |s, w| {
        if s % spc == 0 {
            w.joint_positions(&mut qbuf);
            let sensors = Sensors {
                t_s: s as f64 * dt,
                crank_rad: (qbuf[crank] / counts).round() * counts,
                load_cells_n: [0.0; 2],
                true_human_torque_nm: None,
            };
            held = ctl.update(&sensors).torque_nm.clamp(-peak, peak);
        }
        held
    })?;
    let (replay, _) = model(
        &case,
        dt,
        &|s| applied.get(s as usize).copied().unwrap_or(0.0),
        8,
    );
    let closed_crank = diff(&closed, &replay).0[crank];
    let speed_end = closed.qd.last().map_or(f64::NAN, |qd| qd[crank]);
    // 3. The unpowered swing.
    let swing = Case {
        q0: std::f64::consts::TAU * v.swing_from_gait_pct / 100.0,
        ..case
    };
    let (swing_p, swing_book, _) = engine(&swing, dt, &mut |_, _| 0.0)?;
    let (swing_a, _) = model(&swing, dt, &|_| 0.0, 8);
    let swing_drift = swing_book.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    let swing_ke = swing_p
        .q
        .iter()
        .zip(&swing_p.qd)
        .map(|(q, qd)| {
            setup
                .linkage
                .energy(q[crank], qd[crank])
                .map_or(0.0, |e| e.0)
        })
        .fold(0.0, f64::max);
    let swing_crank = diff(&swing_p, &swing_a).0[crank];
    // 4. The reduced model identified from the engine.
    let (mut ei, mut eg, mut ec, mut ei_converged) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let (mut gscale, mut cscale) = (0.0f64, 0.0f64);
    let mut rows = vec![];
    let w = v.identification_speed_radps;
    for k in 0..v.identification_angles {
        let q = std::f64::consts::TAU * k as f64 / v.identification_angles as f64;
        let [i_e, g_e, c_e] = identify(&setup, &settings, q, w)?;
        let converged = PhysicsSettings {
            solver_iterations: CONVERGED_ITERATIONS,
            ..settings
        };
        let [i_c, _, _] = identify(&setup, &converged, q, w)?;
        let (i_a, di_a, g_a) = setup
            .linkage
            .reduced(q)
            .ok_or_else(|| unassembled(&setup, q))?;
        let c_a = 0.5 * di_a * w * w;
        ei = ei.max(((i_e - i_a) / i_a).abs());
        ei_converged = ei_converged.max(((i_c - i_a) / i_a).abs());
        eg = eg.max((g_e - g_a).abs());
        ec = ec.max((c_e - c_a).abs());
        gscale = gscale.max(g_a.abs());
        cscale = cscale.max(c_a.abs());
        rows.push(format!("{:.0}°: I {:.5} / {:.5}", q.to_degrees(), i_e, i_a));
    }
    let l: &Linkage = &setup.linkage;
    let coordinates: Vec<String> = setup.model.joints.iter().map(|j| j.name.clone()).collect();
    let units = setup
        .model
        .joints
        .iter()
        .map(|j| Unit::of(j.kind))
        .collect();
    let f = crate::metrics::fmt;
    let notes = vec![
        ("crank under the speed controller, engine vs the model replaying its torques (deg, max over the run)".into(), f(closed_crank)),
        ("crank speed at the end of the closed-loop run (rad/s)".into(), f(speed_end)),
        ("unpowered swing from rest: engine energy drift (J) / peak kinetic energy (J) / %".into(), format!("{} / {} / {}", f(swing_drift), f(swing_ke), f(100.0 * swing_drift / swing_ke.max(1e-12)))),
        ("unpowered swing: crank, engine vs model (deg, max)".into(), f(swing_crank)),
        ("reduced inertia I(q) identified from the engine at (engine / model, kg·m²)".into(), rows.join(", ")),
        ("M above: I(q) relative; g: V′(q) error / its largest value; Coriolis: ½ I′ q̇² error / its largest value".into(), format!("{} N·m of {}; {} N·m of {}", f(eg), f(gscale), f(ec), f(cscale))),
        (
            format!("I(q) identified with {CONVERGED_ITERATIONS} solver iterations: largest relative error against the model"),
            f(ei_converged),
        ),
        ("model energy book drift K + V − work (J)".into(), f(book_a.iter().fold(0.0f64, |m, e| m.max(e.abs())))),
        ("link masses (kg): crank, coupler, rocker, thigh, shank".into(), l.bodies.iter().map(|b| f(b.mass_kg)).collect::<Vec<_>>().join(", ")),
    ];
    let report = Report {
        scenario: scenario.meta.name.clone(),
        robot: "sixbar".into(),
        coordinates,
        units,
        physics: phys,
        analytic: ana,
        max_abs_diff,
        rms_diff,
        energy_physics_j: book_p,
        energy_analytic_j: book_a,
        energy_reference_j: peak_ke,
        energy_drift: Some((book_drift, 100.0 * book_drift / peak_ke.max(1e-12))),
        convergence,
        mass_matrix_max_rel_error: ei,
        gravity_max_rel_error: eg / gscale.max(1e-12),
        coriolis_max_rel_error: ec / cscale.max(1e-12),
        printed: vec![],
        printed_tolerance: PRINTED_TOLERANCE,
        notes,
    };
    Ok((report, setup.model.clone()))
}
