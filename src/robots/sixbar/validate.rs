//! The six-bar's analytic 1-DOF model (Eqs. 6–8, [`super::model`]) against the engine, in
//! `rehabsim validate`, on the shared machinery's reduced experiments
//! ([`crate::validate::reduced`]: the model's crank coordinate mapped to every joint through the
//! position analysis):
//!
//! - a constant crank torque from rest: every joint of the engine's tree against the model's
//!   crank angle (RK4) mapped through the position analysis, at dt, dt/2, dt/4 for the
//!   convergence order; the energy book K + V − τ(q − q₀) holds constant in both;
//! - the crank-speed controller closed on the engine, its applied torques replayed open loop
//!   into the model: the crank angle against the engine's;
//! - an unpowered swing from rest: the engine's energy drift;
//! - I(q), V′(q) and ½ I′(q) q̇² identified from the engine at sampled crank angles (the
//!   velocity a ± torque impulse gives in a millisecond, and the acceleration at rest and in
//!   motion), against the model's. A constrained tree has no meaningful joint-space mass
//!   matrix to compare: the reduced inertia is what the model claims.
//!
//! On the bilateral trainer the model is both linkages' sum on the one crank ([`Shaft`]) and
//! every joint of both is mapped from the crank coordinate.

use super::config::{ValidateFile, ValidateSection};
use super::controller::{Controller, Sensors};
use super::model::{Shaft, JOINTS};
use super::setup::Setup;
use super::NAME;
use crate::analytic::{AnalyticModel, PrintedEntry};
use crate::cosim::Controller as _;
use crate::error::{Error, Result};
use crate::model::PlanarModel;
use crate::physics::{PhysicsSettings, World};
use crate::scenario::Scenario;
use crate::validate::reduced::FullState;
use crate::validate::{
    compare_reduced, Comparison, Drive, Identification, ReducedExperiment, Report,
};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::TAU;

/// Time between the trajectories' samples, s (200 Hz).
const SAMPLE_PERIOD_S: f64 = 1.0 / 200.0;

/// RK4 steps of the model per physics step: at the scenario's 1 ms, steps of 0.125 ms, where
/// the reference's own error is far below what it measures. The model's energy book then
/// holds to 1.1e-11 J of the motion's 3.7 J, and references at 16 and 32 steps a millisecond
/// (the model at dt/2 and dt/4) agree with it to 4e-11 deg over the 2 s, against the
/// engine's 0.27 deg at dt and 0.05 deg at dt/4: the convergence study measures the engine,
/// not the reference.
pub const RK4_SUBSTEPS: usize = 8;

/// Steps of 0.1 ms an identification lasts: the loop closures' impulses converge over a few
/// steps, not within one (one step with rapier's default 4 iterations gives I 60 % low).
const IDENTIFY_STEPS: u32 = 10;

/// The identification's physics step, s.
const IDENTIFY_DT_S: f64 = 1e-4;

/// The torque of the identification's impulses, N·m (± this).
const IDENTIFY_TORQUE_NM: f64 = 1.0;

/// Solver iterations at which the engine's loop closures have converged within an
/// identification's millisecond (the model's I(q) is then matched to about 2·10⁻⁴).
const CONVERGED_ITERATIONS: usize = 100;

/// The 1-DOF model as the shared machinery's [`AnalyticModel`]: one coordinate, the crank's
/// joint; I(q) q̈ + ½ I′(q) q̇² + V′(q) = τ; NaN where the linkage does not assemble.
pub struct CrankModel<'a> {
    /// What the crank turns (one linkage, or the bilateral trainer's two), whose model it is.
    pub shaft: &'a Shaft,
}

impl CrankModel<'_> {
    fn reduced(&self, q: &[f64]) -> (f64, f64, f64) {
        self.shaft
            .reduced(q[0])
            .unwrap_or((f64::NAN, f64::NAN, f64::NAN))
    }
}

impl AnalyticModel for CrankModel<'_> {
    fn coordinates(&self) -> Vec<String> {
        vec![JOINTS[0].into()]
    }
    fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        DMatrix::from_element(1, 1, self.reduced(q).0)
    }
    fn coriolis(&self, q: &[f64], qd: &[f64]) -> DVector<f64> {
        DVector::from_element(1, 0.5 * self.reduced(q).1 * qd[0] * qd[0])
    }
    fn gravity(&self, q: &[f64]) -> DVector<f64> {
        DVector::from_element(1, self.reduced(q).2)
    }
    fn passive(&self, _q: &[f64], _qd: &[f64]) -> DVector<f64> {
        DVector::zeros(1)
    }
    fn energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        self.shaft
            .energy(q[0], qd[0])
            .map_or(f64::NAN, |(k, p)| k + p)
    }
    /// None: the paper prints none of J, M, P, S with numbers (the misprints are in
    /// [`super::model`]'s docs).
    fn printed(&self) -> Vec<PrintedEntry> {
        vec![]
    }
    /// [`Shaft::acceleration`], one evaluation of I, I′ and V′.
    fn acceleration(&self, q: &[f64], qd: &[f64], tau: &DVector<f64>) -> DVector<f64> {
        let a = self.shaft.acceleration(q[0], qd[0], tau[0]);
        DVector::from_element(1, a.unwrap_or(f64::NAN))
    }
}

/// Every joint's coordinate and rate at crank coordinate q (every linkage's on the crank); an
/// error where a linkage does not assemble (a URDF whose crank does not turn fully, a start
/// where it cannot be).
fn state(setup: &Setup, q: f64, qd: f64) -> Result<(Vec<f64>, Vec<f64>)> {
    let n = setup.model.ndofs();
    let (mut fq, mut fqd) = (vec![0.0; n], vec![0.0; n]);
    let left = setup.left.as_ref().map(|l| &l.linkage);
    for l in std::iter::once(&setup.linkage).chain(left) {
        let (Some(p), Some(v)) = (l.joint_positions(q), l.joint_velocities(q, qd)) else {
            return Err(unassembled(setup, q));
        };
        for (k, &j) in l.index.joints.iter().enumerate() {
            fq[j] = p[k];
            fqd[j] = v[k];
        }
    }
    Ok((fq, fqd))
}

fn unassembled(setup: &Setup, q: f64) -> Error {
    Error::Urdf {
        file: setup.model.source.clone(),
        message: format!(
            "the six-bar does not assemble at crank coordinate {:.1} deg ({:.1} % of the gait cycle): the validation needs a crank that turns fully",
            q.to_degrees(),
            100.0 * q / TAU
        ),
    }
}

/// The validate scenario read and checked, with the run scenario's setup.
fn read(scenario: &Scenario) -> Result<(ValidateFile, Setup)> {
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
    let peak = setup.file.motor.peak_torque_nm;
    for (key, value, range, what) in [
        (
            "validate.constant_torque_nm",
            v.constant_torque_nm,
            -peak..peak,
            "a crank torque within the run's motor.peak_torque_nm (N·m)",
        ),
        (
            "validate.swing_from_gait_pct",
            v.swing_from_gait_pct,
            0.0..100.0,
            "a gait phase (%)",
        ),
        (
            "validate.identification_speed_radps",
            v.identification_speed_radps,
            0.0..50.0,
            "a crank speed (rad/s)",
        ),
        (
            "validate.identification_angles",
            v.identification_angles as f64,
            2.0..1e4,
            "a number of crank angles",
        ),
    ] {
        scenario.check_range(key, value, range, what)?;
    }
    Ok((file, setup))
}

/// The experiment from crank coordinate `q0` at rest.
fn experiment<'a>(
    setup: &'a Setup,
    model: &'a CrankModel<'a>,
    full: FullState<'a>,
    physics: PhysicsSettings,
    duration_s: f64,
    q0: f64,
) -> ReducedExperiment<'a> {
    ReducedExperiment {
        model: &setup.model,
        analytic: model,
        joints: vec![setup.linkage.index.joints[0]],
        full,
        physics,
        q0: vec![q0],
        qd0: vec![0.0],
        duration_s,
        sample_period_s: SAMPLE_PERIOD_S,
        reference_substeps: RK4_SUBSTEPS,
    }
}

/// The first experiment: a constant crank torque from rest, with the convergence study if
/// asked.
fn constant_torque(exp: &ReducedExperiment, v: &ValidateSection) -> Result<Comparison> {
    let tau = v.constant_torque_nm;
    compare_reduced(exp, Drive::Open(&|_| vec![tau]), v.convergence)
}

/// The second: the crank-speed controller of the run scenario closed on the engine, its torques
/// replayed into the model: the crank's largest difference (deg) and its speed at the end
/// (rad/s).
fn closed_loop(setup: &Setup, exp: &ReducedExperiment) -> Result<(f64, f64)> {
    let f = &setup.file;
    let crank = setup.linkage.index.joints[0];
    let dt = exp.physics.dt_s;
    let spc = (f.controller.period_s / dt).round().max(1.0) as u64;
    let mut ctl = Controller::new(
        &f.controller,
        setup.shaft(),
        exp.q0[0],
        0.0,
        f.sensors.speed_filter_s,
    );
    let counts = TAU / f.sensors.encoder_counts_per_turn;
    let peak = f.motor.peak_torque_nm;
    let mut held = 0.0;
    let mut control = |s: u64, q: &[f64], _: &[f64]| {
        if s.is_multiple_of(spc) {
            let sensors = Sensors {
                t_s: s as f64 * dt,
                crank_rad: (q[crank] / counts).round() * counts,
                load_cells_n: [[0.0; 2]; 2],
                true_human_torque_nm: None,
            };
            held = ctl.update(&sensors).torque_nm.clamp(-peak, peak);
        }
        vec![held]
    };
    let c = compare_reduced(exp, Drive::ClosedOnEngine(&mut control), false)?;
    let speed_end = c.physics.qd.last().map_or(f64::NAN, |qd| qd[crank]);
    Ok((c.max_abs_diff[crank], speed_end))
}

/// The third: the unpowered swing: the engine's energy drift (J), its peak kinetic energy (J) and the
/// crank's largest difference from the model (deg).
fn swing(setup: &Setup, shaft: &Shaft, exp: &ReducedExperiment) -> Result<[f64; 3]> {
    let crank = setup.linkage.index.joints[0];
    let c = compare_reduced(exp, Drive::Open(&|_| vec![0.0]), false)?;
    let drift = c.energy_drift.map_or(f64::NAN, |d| d.0.abs());
    let peak_ke = c
        .physics
        .q
        .iter()
        .zip(&c.physics.qd)
        .map(|(q, qd)| shaft.energy(q[crank], qd[crank]).map_or(0.0, |e| e.0))
        .fold(0.0, f64::max);
    Ok([drift, peak_ke, c.max_abs_diff[crank]])
}

/// I(q), V′(q), ½ I′(q) q̇² from the engine at crank angle q (see the module docs): the
/// crank's speed after [`IDENTIFY_STEPS`] from rest under ± [`IDENTIFY_TORQUE_NM`], and from
/// speed q̇ under none.
fn identify(setup: &Setup, settings: &PhysicsSettings, q: f64, speed: f64) -> Result<[f64; 3]> {
    let dt = IDENTIFY_DT_S;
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
    let t = IDENTIFY_TORQUE_NM;
    let (up, down) = (one(0.0, t)?, one(0.0, -t)?);
    let span = dt * IDENTIFY_STEPS as f64;
    let inertia = 2.0 * t * span / (up - down);
    let at_rest = (up + down) / (2.0 * span);
    let gravity = -inertia * at_rest;
    let moving = (one(speed, 0.0)? - speed) / span;
    Ok([inertia, gravity, -inertia * moving - gravity])
}

/// What the identification found over the sampled crank angles.
struct Identified {
    /// Largest |I_engine − I| / I, at the scenario's solver iterations and at
    /// [`CONVERGED_ITERATIONS`].
    inertia: [f64; 2],
    /// Largest |V′ error| and |V′| (N·m).
    gravity: [f64; 2],
    /// Largest |½ I′ q̇² error| and |½ I′ q̇²| (N·m).
    coriolis: [f64; 2],
    /// Each angle's I, engine and model.
    rows: Vec<String>,
}

/// The fourth: the reduced model identified from the engine at `identification_angles` crank
/// angles.
fn identification(
    setup: &Setup,
    shaft: &Shaft,
    v: &ValidateSection,
    settings: &PhysicsSettings,
) -> Result<Identified> {
    let mut out = Identified {
        inertia: [0.0; 2],
        gravity: [0.0; 2],
        coriolis: [0.0; 2],
        rows: vec![],
    };
    let w = v.identification_speed_radps;
    let converged = PhysicsSettings {
        solver_iterations: CONVERGED_ITERATIONS,
        ..*settings
    };
    for k in 0..v.identification_angles {
        let q = TAU * k as f64 / v.identification_angles as f64;
        let [i_e, g_e, c_e] = identify(setup, settings, q, w)?;
        let [i_c, _, _] = identify(setup, &converged, q, w)?;
        let (i_a, di_a, g_a) = shaft.reduced(q).ok_or_else(|| unassembled(setup, q))?;
        let c_a = 0.5 * di_a * w * w;
        out.inertia[0] = out.inertia[0].max(((i_e - i_a) / i_a).abs());
        out.inertia[1] = out.inertia[1].max(((i_c - i_a) / i_a).abs());
        out.gravity = [
            out.gravity[0].max((g_e - g_a).abs()),
            out.gravity[1].max(g_a.abs()),
        ];
        out.coriolis = [
            out.coriolis[0].max((c_e - c_a).abs()),
            out.coriolis[1].max(c_a.abs()),
        ];
        out.rows
            .push(format!("{:.0}°: I {:.5} / {:.5}", q.to_degrees(), i_e, i_a));
    }
    Ok(out)
}

/// The report's notes: the other experiments' figures and the identification's detail.
fn notes(
    setup: &Setup,
    model_book: &[f64],
    closed: (f64, f64),
    swing: [f64; 3],
    id: &Identified,
) -> Vec<(String, String)> {
    let f = crate::metrics::fmt;
    let [drift, peak_ke, crank] = swing;
    vec![
        ("crank under the speed controller, engine vs the model replaying its torques (deg, max over the run)".into(), f(closed.0)),
        ("crank speed at the end of the closed-loop run (rad/s)".into(), f(closed.1)),
        ("unpowered swing from rest: engine energy drift (J) / peak kinetic energy (J) / %".into(), format!("{} / {} / {}", f(drift), f(peak_ke), f(100.0 * drift / peak_ke.max(1e-12)))),
        ("unpowered swing: crank, engine vs model (deg, max)".into(), f(crank)),
        ("reduced inertia I(q) identified from the engine at (engine / model, kg·m²)".into(), id.rows.join(", ")),
        ("M above: I(q) relative; g: V′(q) error / its largest value; Coriolis: ½ I′ q̇² error / its largest value".into(), format!("{} N·m of {}; {} N·m of {}", f(id.gravity[0]), f(id.gravity[1]), f(id.coriolis[0]), f(id.coriolis[1]))),
        (
            format!("I(q) identified with {CONVERGED_ITERATIONS} solver iterations: largest relative error against the model"),
            f(id.inertia[1]),
        ),
        ("model energy book drift K + V − work (J)".into(), f(model_book.iter().fold(0.0f64, |m, e| m.max(e.abs())))),
        ("link masses (kg): crank, coupler, rocker, thigh, shank".into(), setup.linkage.bodies.iter().map(|b| f(b.mass_kg)).collect::<Vec<_>>().join(", ")),
    ]
}

/// The validation (see the module docs).
pub fn run(scenario: &Scenario) -> Result<(Report, PlanarModel)> {
    let (file, setup) = read(scenario)?;
    let v = &file.validate;
    let settings = file.physics.settings();
    let shaft = setup.shaft();
    let model = CrankModel { shaft: &shaft };
    let to_full = |q: &[f64], qd: &[f64]| state(&setup, q[0], qd[0]);
    let duration = scenario.meta.duration_s;
    let exp = |q0: f64| experiment(&setup, &model, &to_full, settings, duration, q0);
    let start = exp(setup.file.initial.crank_rad());
    let torque = constant_torque(&start, v)?;
    let closed = closed_loop(&setup, &start)?;
    let swing = swing(&setup, &shaft, &exp(TAU * v.swing_from_gait_pct / 100.0))?;
    let id = identification(&setup, &shaft, v, &settings)?;
    let notes = notes(&setup, &torque.energy_analytic_j, closed, swing, &id);
    let identification = Identification {
        mass_matrix_max_rel_error: id.inertia[0],
        gravity_max_rel_error: id.gravity[0] / id.gravity[1].max(1e-12),
        coriolis_max_rel_error: id.coriolis[0] / id.coriolis[1].max(1e-12),
        printed: vec![],
    };
    let report = Report::new(
        scenario.meta.name.clone(),
        NAME.into(),
        torque,
        identification,
        notes,
    );
    Ok((report, setup.model.clone()))
}
