//! `rehabsim validate`: a robot's analytic model against the rigid-body physics, side by side.
//!
//! Robot-generic. A robot supplies an [`AnalyticModel`] (its paper's Lagrangian, derived, plus the
//! paper's printed matrices as [`PrintedEntry`]s), the planar model the physics runs, an initial
//! state and the inputs (generalised forces for the analytic side, loads on the [`World`] for the
//! physics side, both from the same recorded time series). This module then
//! - integrates the analytic model with RK4 at `dt / reference_substeps`,
//! - runs the physics at dt (and at dt/2, dt/4 for the observed convergence order),
//! - compares the trajectories (max and RMS difference per coordinate, in degrees for a
//!   revolute and millimetres for a prismatic coordinate) and, for a conservative run, the
//!   drift of the total energy, relative to the peak kinetic energy of the motion (the energy
//!   the run exchanges, whatever the zero of the potential),
//! - identifies the engine's mass matrix, gravity and Coriolis forces at sampled states from its
//!   response to unit generalised forces over one tiny step, and checks the derived model and the
//!   paper's printed entries against them.

mod report;

use crate::error::{Error, Result};
use crate::model::{JointKind, PlanarModel};
use crate::physics::{PhysicsSettings, World};
use nalgebra::{DMatrix, DVector};

pub use crate::analytic::{AnalyticModel, InputFn, PrintedEntry, Quantity, StateFn};

/// A validation experiment, as a robot module sets it up.
pub struct Experiment<'a> {
    /// Scenario name.
    pub name: String,
    /// Robot module.
    pub robot: String,
    /// The planar model the physics runs (already stripped of what the experiment turns off).
    pub model: &'a PlanarModel,
    /// The analytic model.
    pub analytic: &'a dyn AnalyticModel,
    /// Physics settings at the base step.
    pub physics: PhysicsSettings,
    /// Initial coordinates and rates (model convention).
    pub q0: Vec<f64>,
    /// Initial rates.
    pub qd0: Vec<f64>,
    /// Duration, s.
    pub duration_s: f64,
    /// RK4 substeps per base physics step.
    pub reference_substeps: usize,
    /// Whether the run is conservative (report energy drift).
    pub conservative: bool,
    /// Generalised inputs of the analytic model at (t, q, q̇).
    pub analytic_input: InputFn<'a>,
    /// Applies the inputs at time t to the physics world for one step (shared by the physics
    /// runs of the convergence study, which go on two threads).
    pub physics_input: &'a (dyn Fn(f64, &mut World) + Sync),
    /// States at which to identify the engine's matrices.
    pub identification_states: Vec<(Vec<f64>, Vec<f64>)>,
}

/// What one physics run of an experiment needs, shareable between threads.
struct PhysicsCase<'a> {
    model: &'a PlanarModel,
    physics: PhysicsSettings,
    q0: &'a [f64],
    qd0: &'a [f64],
    duration_s: f64,
    input: &'a (dyn Fn(f64, &mut World) + Sync),
}

/// Trajectories sampled at the base physics step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Coordinates per sample.
    pub q: Vec<Vec<f64>>,
    /// Rates per sample.
    pub qd: Vec<Vec<f64>>,
}

/// A mismatch between a printed entry and the engine.
#[derive(Clone, Debug, PartialEq)]
pub struct Mismatch {
    /// Equation label.
    pub equation: String,
    /// Entry label.
    pub entry: String,
    /// Largest relative error over the sampled states.
    pub max_rel_error: f64,
}

/// The unit a coordinate is reported in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    /// A revolute coordinate, in degrees.
    Deg,
    /// A prismatic coordinate, in millimetres.
    Mm,
}

impl Unit {
    /// The unit of joint `kind`'s coordinate.
    pub fn of(kind: JointKind) -> Unit {
        match kind {
            JointKind::Revolute { .. } => Unit::Deg,
            JointKind::Prismatic { .. } => Unit::Mm,
        }
    }

    /// SI (rad or m) to this unit.
    pub fn from_si(self, x: f64) -> f64 {
        match self {
            Unit::Deg => x.to_degrees(),
            Unit::Mm => 1000.0 * x,
        }
    }

    /// Its symbol, as in the CSV columns and JSON keys (`deg`, `mm`).
    pub fn symbol(self) -> &'static str {
        match self {
            Unit::Deg => "deg",
            Unit::Mm => "mm",
        }
    }
}

/// The validation's results.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// Scenario name.
    pub scenario: String,
    /// Robot module.
    pub robot: String,
    /// Coordinate names.
    pub coordinates: Vec<String>,
    /// The unit each coordinate's figures are in.
    pub units: Vec<Unit>,
    /// The physics at the base step.
    pub physics: Trajectory,
    /// The RK4 reference.
    pub analytic: Trajectory,
    /// Max |physics − analytic| per coordinate, in its unit.
    pub max_abs_diff: Vec<f64>,
    /// RMS difference per coordinate, in its unit.
    pub rms_diff: Vec<f64>,
    /// Total energy along the physics trajectory, J (per sample).
    pub energy_physics_j: Vec<f64>,
    /// Total energy along the analytic trajectory, J (per sample).
    pub energy_analytic_j: Vec<f64>,
    /// The energy drift's reference: the peak kinetic energy along the analytic trajectory, J.
    pub energy_reference_j: f64,
    /// Energy drift of the physics over the run (conservative runs): the largest departure
    /// from the initial energy, J, and as a % of [`Report::energy_reference_j`].
    pub energy_drift: Option<(f64, f64)>,
    /// Max difference per coordinate (in its unit) at dt, dt/2, dt/4, and the observed order
    /// (the lowest of the coordinates').
    pub convergence: Option<(Vec<[f64; 3]>, f64)>,
    /// Largest relative error of the derived mass matrix against the engine's.
    pub mass_matrix_max_rel_error: f64,
    /// Largest relative error of the derived gravity against the engine's.
    pub gravity_max_rel_error: f64,
    /// Largest relative error of the derived Coriolis forces against the engine's.
    pub coriolis_max_rel_error: f64,
    /// Each printed entry's largest relative error against the engine.
    pub printed: Vec<Mismatch>,
    /// Relative error above which a printed entry counts as disagreeing.
    pub printed_tolerance: f64,
    /// Further figures a robot reports with its validation (name, value with its unit).
    pub notes: Vec<(String, String)>,
}

/// Printed entries disagreeing with the engine by more than this are reported as mismatches.
pub const PRINTED_TOLERANCE: f64 = 1e-3;

/// Runs the physics at step `dt`, sampling at multiples of `sample_dt`.
fn run_physics(exp: &PhysicsCase, dt: f64, sample_dt: f64) -> Result<Trajectory> {
    let settings = PhysicsSettings {
        dt_s: dt,
        ..exp.physics
    };
    let mut world = World::new(exp.model, &settings)?;
    world.set_state(exp.q0, exp.qd0)?;
    let n = exp.q0.len();
    let steps = (exp.duration_s / dt).round() as u64;
    let every = (sample_dt / dt).round() as u64;
    let mut out = Trajectory::default();
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    let mut push = |w: &World, t: f64, out: &mut Trajectory| {
        w.joint_positions(&mut q);
        w.joint_velocities(&mut qd);
        out.t.push(t);
        out.q.push(q.clone());
        out.qd.push(qd.clone());
    };
    push(&world, 0.0, &mut out);
    for s in 0..steps {
        (exp.input)(s as f64 * dt, &mut world);
        world.step();
        if (s + 1) % every == 0 {
            push(&world, (s + 1) as f64 * dt, &mut out);
        }
    }
    if out.q.iter().flatten().any(|x| !x.is_finite()) {
        return Err(Error::Simulation("the physics run diverged".into()));
    }
    Ok(out)
}

/// RK4 of the analytic model, `substeps` per `sample_dt`.
fn run_analytic(exp: &Experiment, sample_dt: f64, substeps: usize) -> Trajectory {
    let n = exp.q0.len();
    let h = sample_dt / substeps as f64;
    let f = |t: f64, x: &[f64]| -> Vec<f64> {
        let (q, qd) = x.split_at(n);
        // Inputs are held over each base step, as the physics holds them.
        let t_hold = (t / sample_dt + 1e-9).floor() * sample_dt;
        let tau = (exp.analytic_input)(t_hold, q, qd);
        let a = exp.analytic.acceleration(q, qd, &tau);
        qd.iter().copied().chain(a.iter().copied()).collect()
    };
    let mut x: Vec<f64> = exp.q0.iter().chain(exp.qd0.iter()).copied().collect();
    let steps = (exp.duration_s / sample_dt).round() as usize;
    let mut out = Trajectory::default();
    out.t.push(0.0);
    out.q.push(x[..n].to_vec());
    out.qd.push(x[n..].to_vec());
    for s in 0..steps {
        for k in 0..substeps {
            let t = s as f64 * sample_dt + k as f64 * h;
            x = crate::analytic::rk4_step(&f, t, &x, h);
        }
        out.t.push((s + 1) as f64 * sample_dt);
        out.q.push(x[..n].to_vec());
        out.qd.push(x[n..].to_vec());
    }
    out
}

/// Max |a − b| per coordinate, each in its unit.
fn max_diff(a: &Trajectory, b: &Trajectory, units: &[Unit]) -> Vec<f64> {
    units
        .iter()
        .enumerate()
        .map(|(j, u)| {
            a.q.iter()
                .zip(&b.q)
                .map(|(x, y)| u.from_si((x[j] - y[j]).abs()))
                .fold(0.0, f64::max)
        })
        .collect()
}

/// The unit of each of the analytic model's coordinates: its joint's in the model (by name,
/// else by position).
fn units(exp: &Experiment) -> Vec<Unit> {
    exp.analytic
        .coordinates()
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let joint = exp
                .model
                .joint_index(c)
                .or((i < exp.model.joints.len()).then_some(i));
            joint
                .map(|j| Unit::of(exp.model.joints[j].kind))
                .unwrap_or(Unit::Deg)
        })
        .collect()
}

/// The model with nothing but inertia: no damping, friction, springs or limits (for
/// identification).
fn bare(model: &PlanarModel) -> PlanarModel {
    let mut m = model.clone();
    for j in &mut m.joints {
        j.damping = 0.0;
        j.friction = 0.0;
        j.spring = None;
        j.limits = None;
    }
    m
}

/// One step of `IDENT_DT` from (q, q̇) with efforts `tau`; returns the rate change per second.
fn response(
    model: &PlanarModel,
    gravity: [f64; 2],
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<DVector<f64>> {
    const IDENT_DT: f64 = 1e-7;
    let settings = PhysicsSettings {
        dt_s: IDENT_DT,
        solver_iterations: 4,
        gravity_mps2: gravity,
    };
    let mut w = World::new(model, &settings)?;
    w.set_state(q, qd)?;
    for (j, t) in tau.iter().enumerate() {
        if *t != 0.0 {
            w.apply_joint_effort(j, *t);
        }
    }
    w.step();
    let mut v = vec![0.0; q.len()];
    w.joint_velocities(&mut v);
    Ok(DVector::from_iterator(
        q.len(),
        v.iter().zip(qd).map(|(a, b)| (a - b) / IDENT_DT),
    ))
}

/// The engine's mass matrix at q, from its accelerations under unit generalised forces.
pub fn identify_mass_matrix(model: &PlanarModel, q: &[f64]) -> Result<DMatrix<f64>> {
    let m = bare(model);
    let n = q.len();
    let zero = vec![0.0; n];
    let mut inv = DMatrix::zeros(n, n);
    for j in 0..n {
        let mut tau = vec![0.0; n];
        tau[j] = 1.0;
        let a = response(&m, [0.0, 0.0], q, &zero, &tau)?;
        inv.set_column(j, &a);
    }
    inv.try_inverse()
        .ok_or_else(|| Error::Simulation("identified inverse mass matrix is singular".into()))
}

/// The engine's gravity forces at q: g = −M q̈ at rest with no input.
pub fn identify_gravity(
    model: &PlanarModel,
    gravity: [f64; 2],
    q: &[f64],
    m: &DMatrix<f64>,
) -> Result<DVector<f64>> {
    let zero = vec![0.0; q.len()];
    Ok(-(m * response(&bare(model), gravity, q, &zero, &zero)?))
}

/// The engine's Coriolis forces at (q, q̇) without gravity: c = −M q̈.
pub fn identify_coriolis(
    model: &PlanarModel,
    q: &[f64],
    qd: &[f64],
    m: &DMatrix<f64>,
) -> Result<DVector<f64>> {
    let zero = vec![0.0; q.len()];
    Ok(-(m * response(&bare(model), [0.0, 0.0], q, qd, &zero)?))
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(1e-12)
}

/// Runs the whole validation.
pub fn validate(exp: &Experiment, convergence: bool) -> Result<Report> {
    let dt = exp.physics.dt_s;
    let case = PhysicsCase {
        model: exp.model,
        physics: exp.physics,
        q0: &exp.q0,
        qd0: &exp.qd0,
        duration_s: exp.duration_s,
        input: exp.physics_input,
    };
    // With the convergence study, the finest physics run (dt/4, half of all the steps) goes on
    // a second core while the base run, the analytic reference and the dt/2 run go here.
    let (physics, analytic, finer) = std::thread::scope(|scope| -> Result<_> {
        let quarter = convergence.then(|| scope.spawn(|| run_physics(&case, dt * 0.25, dt)));
        let physics = run_physics(&case, dt, dt)?;
        let analytic = run_analytic(exp, dt, exp.reference_substeps.max(1));
        let finer = match quarter {
            Some(quarter) => {
                let half = run_physics(&case, dt * 0.5, dt)?;
                let quarter = quarter.join().map_err(|_| {
                    Error::Simulation(
                        "the dt/4 physics run of the convergence study panicked".into(),
                    )
                })??;
                Some([half, quarter])
            }
            None => None,
        };
        Ok((physics, analytic, finer))
    })?;
    let units = units(exp);
    let max_abs = max_diff(&physics, &analytic, &units);
    let rms: Vec<f64> = units
        .iter()
        .enumerate()
        .map(|(j, u)| {
            let s: f64 = physics
                .q
                .iter()
                .zip(&analytic.q)
                .map(|(x, y)| u.from_si(x[j] - y[j]).powi(2))
                .sum();
            (s / physics.q.len().max(1) as f64).sqrt()
        })
        .collect();
    let energy = |tr: &Trajectory| -> Vec<f64> {
        tr.q.iter()
            .zip(&tr.qd)
            .map(|(q, qd)| exp.analytic.energy(q, qd))
            .collect()
    };
    let (energy_physics_j, energy_analytic_j) = (energy(&physics), energy(&analytic));
    // The energy the motion exchanges: its peak kinetic energy (½ q̇ᵀ M q̇).
    let energy_reference_j = analytic
        .q
        .iter()
        .zip(&analytic.qd)
        .map(|(q, qd)| {
            let v = DVector::from_column_slice(qd);
            0.5 * v.dot(&(exp.analytic.mass_matrix(q) * &v))
        })
        .fold(0.0, f64::max);
    let energy_drift = exp.conservative.then(|| {
        let e = &energy_physics_j;
        let e0 = e[0];
        let worst = e
            .iter()
            .map(|x| x - e0)
            .fold(0.0f64, |m, d| if d.abs() > m.abs() { d } else { m });
        (worst, 100.0 * worst.abs() / energy_reference_j.max(1e-12))
    });
    // Errors at dt, dt/2 and dt/4 against the same reference, per coordinate.
    let convergence = finer.map(|[half, quarter]| {
        let per = [&physics, &half, &quarter].map(|p| max_diff(p, &analytic, &units));
        let errs: Vec<[f64; 3]> = (0..units.len())
            .map(|j| [per[0][j], per[1][j], per[2][j]])
            .collect();
        let order = errs
            .iter()
            .map(|e| 0.5 * ((e[0] / e[1]).log2() + (e[1] / e[2]).log2()))
            .fold(f64::INFINITY, f64::min);
        (errs, order)
    });

    // Identification at sampled states.
    let printed = exp.analytic.printed();
    let mut printed_err = vec![0.0f64; printed.len()];
    let (mut m_err, mut g_err, mut c_err) = (0.0f64, 0.0f64, 0.0f64);
    for (q, qd) in &exp.identification_states {
        let m_engine = identify_mass_matrix(exp.model, q)?;
        let g_engine = identify_gravity(exp.model, exp.physics.gravity_mps2, q, &m_engine)?;
        let c_engine = identify_coriolis(exp.model, q, qd, &m_engine)?;
        let m_model = exp.analytic.mass_matrix(q);
        let m_scale = m_engine.amax();
        let g_scale = g_engine.amax();
        let c_scale = c_engine.amax();
        m_err = m_err.max((&m_model - &m_engine).amax() / m_scale.max(1e-12));
        g_err = g_err.max((exp.analytic.gravity(q) - &g_engine).amax() / g_scale.max(1e-12));
        c_err = c_err.max((exp.analytic.coriolis(q, qd) - &c_engine).amax() / c_scale.max(1e-12));
        for (k, p) in printed.iter().enumerate() {
            let v = (p.value)(q, qd);
            let e = match p.quantity {
                Quantity::Mass(i, j) => rel(
                    v,
                    m_engine[(i, j)],
                    m_engine[(i, j)].abs().max(1e-3 * m_scale),
                ),
                Quantity::Gravity(i) => rel(v, g_engine[i], g_engine[i].abs().max(1e-3 * g_scale)),
                Quantity::Coriolis(i) => rel(v, c_engine[i], c_engine[i].abs().max(1e-3 * c_scale)),
            };
            printed_err[k] = printed_err[k].max(e);
        }
    }
    Ok(Report {
        scenario: exp.name.clone(),
        robot: exp.robot.clone(),
        coordinates: exp.analytic.coordinates(),
        units,
        physics,
        analytic,
        max_abs_diff: max_abs,
        rms_diff: rms,
        energy_physics_j,
        energy_analytic_j,
        energy_reference_j,
        energy_drift,
        convergence,
        mass_matrix_max_rel_error: m_err,
        gravity_max_rel_error: g_err,
        coriolis_max_rel_error: c_err,
        printed: printed
            .iter()
            .zip(printed_err)
            .map(|(p, e)| Mismatch {
                equation: p.equation.clone(),
                entry: p.entry.clone(),
                max_rel_error: e,
            })
            .collect(),
        printed_tolerance: PRINTED_TOLERANCE,
        notes: Vec::new(),
    })
}
