//! ROMRES's analytic model in `rehabsim validate`: the limb of Eq. (7) and each pulley with its
//! carriage, driven open loop by the loads a closed-loop run applied, against the physics.
//!
//! Once the cables' tensions are known, Eq. (7) falls apart into five equations (its
//! multipliers λᵢ are minus the tensions, see [`super::geometry`]):
//! - the limb: (I_k + M_k L_CG²) θ̈ + M_k g L_CG cos θ = τ_cables + F_p L, τ_cables the cables'
//!   forces on the splint about the joint (the printed d + e);
//! - each elevator: M_e Ḧᵢ + M_e g = F_drive + the cable's pull on the pulley, upwards;
//! - each pulley: I_p ψ̈ᵢ = τ_motor + the cable's torque about the axle − friction.
//!
//! The replay applies each physics step's recorded loads: the cable forces as forces (on the
//! splint, and on the pulley at the recorded tangent point), the motor torques and drive
//! forces, the dummy's push; the pulleys' friction is the URDF's on both sides (set-valued in
//! the engine, a steep tanh in the model, which differ only where a pulley reverses). The limb near
//! vertical is an inverted pendulum in open loop (errors grow as e^{5.8 t} for the dummy), so a
//! replay lasts seconds, not the exercise. The printed checks cover Eq. (7)'s entries against
//! the engine, and the kinematic Eqs. (17)–(21) and (25)–(26) against the engine's wound cables.

use super::config::ValidateFile;
use super::geometry::WIND;
use super::run::{AppliedLoads, RecordedLoads};
use super::setup::{Parts, Setup};
use crate::analytic::{AnalyticModel, PrintedEntry, Quantity};
use crate::error::Result;
use crate::metrics::{Metrics, ABSENT};
use crate::model::PlanarModel;
use crate::physics::force::ElasticCable;
use crate::physics::World;
use crate::scenario::Scenario;
use crate::validate::{validate, Experiment, Mismatch, Report};
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};

/// The analytic model: five decoupled coordinates in the model's joint order.
struct RomresModel {
    names: Vec<String>,
    /// Per coordinate: its mass or inertia, and its gravity coefficient (the limb's M_k g L_CG
    /// multiplies cos θ, an elevator's M_e g is constant, a pulley's 0).
    inertia: Vec<f64>,
    gravity: Vec<f64>,
    limb: usize,
    /// Friction per coordinate: (Coulomb, smoothing rate, viscous), and the joints' damping.
    friction: Vec<(f64, f64, f64)>,
    damping: Vec<f64>,
}

impl AnalyticModel for RomresModel {
    fn coordinates(&self) -> Vec<String> {
        self.names.clone()
    }
    fn mass_matrix(&self, _q: &[f64]) -> DMatrix<f64> {
        DMatrix::from_diagonal(&DVector::from_vec(self.inertia.clone()))
    }
    fn coriolis(&self, q: &[f64], _qd: &[f64]) -> DVector<f64> {
        DVector::zeros(q.len())
    }
    fn gravity(&self, q: &[f64]) -> DVector<f64> {
        DVector::from_iterator(
            q.len(),
            (0..q.len()).map(|j| {
                if j == self.limb {
                    self.gravity[j] * q[j].cos()
                } else {
                    self.gravity[j]
                }
            }),
        )
    }
    fn passive(&self, _q: &[f64], qd: &[f64]) -> DVector<f64> {
        DVector::from_iterator(
            qd.len(),
            (0..qd.len()).map(|j| {
                let (c, w, b) = self.friction[j];
                c * (qd[j] / w).tanh() + b * qd[j] + self.damping[j] * qd[j]
            }),
        )
    }
    fn energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        (0..q.len())
            .map(|j| {
                let pe = if j == self.limb {
                    self.gravity[j] * q[j].sin()
                } else {
                    self.gravity[j] * q[j]
                };
                0.5 * self.inertia[j] * qd[j] * qd[j] + pe
            })
            .sum()
    }
    fn printed(&self) -> Vec<PrintedEntry> {
        let mut out = Vec::new();
        for j in 0..self.names.len() {
            let (m, g) = (self.inertia[j], self.gravity[j]);
            let name = &self.names[j];
            let (what, grav) = if j == self.limb {
                ("I_k + M_k L_CG^2", Some("M_k g L_CG cos(theta)"))
            } else if g != 0.0 {
                ("M_e", Some("M_e g"))
            } else {
                ("I_p", None)
            };
            out.push(PrintedEntry {
                equation: "(7)".into(),
                entry: format!("{name}: {what}"),
                quantity: Quantity::Mass(j, j),
                value: Box::new(move |_, _| m),
            });
            if let Some(gname) = grav {
                let limb = j == self.limb;
                out.push(PrintedEntry {
                    equation: "(7)".into(),
                    entry: format!("{name}: {gname}"),
                    quantity: Quantity::Gravity(j),
                    value: Box::new(move |q, _| if limb { g * q[j].cos() } else { g }),
                });
            }
        }
        out
    }
}

/// Runs a ROMRES validate scenario: the replayed run closed loop, its loads replayed open loop
/// into the engine and the analytic model, the printed equations checked, the run's energy
/// book noted.
pub fn run(scenario: &Scenario) -> Result<(Report, PlanarModel)> {
    let file: ValidateFile = scenario.parse()?;
    scenario.check_physics(&file.physics)?;
    let v = &file.validate;
    let (run_scenario, setup, end) = replayed(scenario, &file)?;
    let (closed, loads) = setup.record_loads(v.start_s)?;
    let model = setup.model.clone();
    let analytic = analytic_model(&setup);
    let (q0, qd0) = loads.start.clone();
    let replay = Replay::new(&setup, loads);
    let analytic_input = |t: f64, q: &[f64], _qd: &[f64]| replay.analytic_input(t, q);
    let physics_input = |t: f64, w: &mut World| replay.physics_input(t, w);
    let states = identification_states(
        scenario.meta.seed,
        v.identification_states,
        &q0,
        setup.parts.limb,
    );
    let exp = Experiment {
        name: scenario.meta.name.clone(),
        robot: super::config::NAME.into(),
        model: &model,
        analytic: &analytic,
        physics: file.physics.settings(),
        q0,
        qd0,
        duration_s: scenario.meta.duration_s,
        reference_substeps: 10,
        conservative: false,
        analytic_input: &analytic_input,
        physics_input: &physics_input,
        identification_states: states,
    };
    let mut report = validate(&exp, v.convergence)?;
    report.printed.extend(kinematic_checks(&setup)?);
    report
        .notes
        .push(replay_note(&closed.metrics, &run_scenario, v.start_s, end));
    Ok((report, model))
}

/// The run scenario `[validate] replay` names, prepared to run to the replay's end (returned
/// with it, s): its physics step the validate scenario's, the replay within it.
fn replayed(scenario: &Scenario, file: &ValidateFile) -> Result<(Scenario, Setup, f64)> {
    let v = &file.validate;
    let path = scenario.resolve(&v.replay);
    let run_scenario = Scenario::load(&path, &[]).map_err(|e| {
        scenario.error_at(
            "validate.replay",
            format!("validate.replay = \"{}\": {e}", v.replay),
        )
    })?;
    let mut setup = Setup::new(&run_scenario).map_err(|e| {
        scenario.error_at(
            "validate.replay",
            format!(
                "validate.replay = \"{}\": not a ROMRES run scenario: {e}",
                v.replay
            ),
        )
    })?;
    // Eq. (7)'s limb has its centre on its axis under the rig's downward gravity; a written
    // limb turned over (seated) or with a held joint bending it off the axis is not that model.
    let limb = &setup.model.links[setup.model.joints[setup.parts.limb].child];
    if setup.gravity_mps2[1] > 0.0 || limb.com_in_link[1].abs() > 1e-9 {
        return Err(scenario.error_at(
            "validate.replay",
            format!(
                "validate.replay = \"{}\": the analytic model (Eq. 7) has the limb's centre of mass on its axis under downward gravity, and this limb's posture or held joint does not",
                v.replay
            ),
        ));
    }
    if (file.physics.dt_s - setup.schedule.dt_s).abs() > 1e-15 {
        return Err(scenario.error_at(
            "physics.dt_s",
            format!(
                "physics.dt_s = {} must be the replayed run's ({} s): its loads are per physics step",
                file.physics.dt_s, setup.schedule.dt_s
            ),
        ));
    }
    let run_s = run_scenario.meta.duration_s;
    scenario.check_range(
        "validate.start_s",
        v.start_s,
        0.0..run_s,
        "a time in the replayed run (s)",
    )?;
    scenario.check_range(
        "validate.identification_states",
        v.identification_states as f64,
        0.0..1001.0,
        "a number of states (at most 1000)",
    )?;
    let end = v.start_s + scenario.meta.duration_s;
    if end > run_s {
        return Err(scenario.error_at(
            "validate.start_s",
            format!(
                "validate.start_s = {} s plus scenario.duration_s = {} s must lie within the replayed run's {run_s} s",
                v.start_s, scenario.meta.duration_s
            ),
        ));
    }
    // The closed-loop run up to the replay's end.
    setup.schedule.total_steps = (end / setup.schedule.dt_s).round() as u64;
    Ok((run_scenario, setup, end))
}

/// A closed-loop run's loads, replayed step by step.
struct Replay {
    loads: RecordedLoads,
    parts: Parts,
    dt_s: f64,
    ndofs: usize,
    limb_length_m: f64,
    /// Each pulley's link and its joint's planar sign.
    pulley_link: [usize; 2],
    pulley_sign: [f64; 2],
}

impl Replay {
    fn new(setup: &Setup, loads: RecordedLoads) -> Self {
        let p = setup.parts;
        let model = &setup.model;
        Self {
            loads,
            parts: p,
            dt_s: setup.schedule.dt_s,
            ndofs: model.ndofs(),
            limb_length_m: setup.geometry.limb_length_m,
            pulley_link: p.pulley.map(|j| model.joints[j].child),
            pulley_sign: p.pulley.map(|j| planar_sign(model, j)),
        }
    }

    /// The loads of the physics step at `t` (the last one's beyond the log).
    fn at(&self, t: f64) -> AppliedLoads {
        let k = ((t / self.dt_s) + 1e-6).floor() as usize;
        let steps = &self.loads.steps;
        steps
            .get(k.min(steps.len().saturating_sub(1)))
            .copied()
            .unwrap_or_default()
    }

    /// The generalised forces on the analytic model at `t` and `q`.
    fn analytic_input(&self, t: f64, q: &[f64]) -> DVector<f64> {
        let (l, p, limb_len) = (self.at(t), &self.parts, self.limb_length_m);
        let mut tau = DVector::zeros(q.len());
        let th = q[p.limb];
        let s = [limb_len * th.cos(), limb_len * th.sin()];
        for i in 0..2 {
            let f = l.cable_on_splint_n[i];
            tau[p.limb] += s[0] * f[1] - s[1] * f[0];
            // On the pulley: the opposite force at the tangent point.
            let r = l.cable_lever_m[i];
            let torque_ccw = -(r[0] * f[1] - r[1] * f[0]);
            tau[p.pulley[i]] += l.motor_nm[i] + self.pulley_sign[i] * torque_ccw;
            tau[p.elevator[i]] += l.drive_n[i] - f[1];
        }
        tau[p.limb] += l.patient_n * limb_len + l.body_nm;
        tau
    }

    /// The loads on the engine at `t`.
    fn physics_input(&self, t: f64, w: &mut World) {
        let (l, p) = (self.at(t), &self.parts);
        let mut q = vec![0.0; self.ndofs];
        w.joint_positions(&mut q);
        for i in 0..2 {
            let f = l.cable_on_splint_n[i];
            w.apply_force_at_frame(p.splint, f);
            let c = w.frame_position(p.pulley_centre[i]);
            let r = l.cable_lever_m[i];
            w.apply_force_at_point(
                self.pulley_link[i],
                [-f[0], -f[1]],
                [c[0] + r[0], c[1] + r[1]],
            );
            // The pulleys' friction is the URDF's: the engine applies it.
            w.apply_joint_effort(p.pulley[i], l.motor_nm[i]);
            w.apply_joint_effort(p.elevator[i], l.drive_n[i]);
        }
        if l.patient_n != 0.0 {
            let th = q[p.limb];
            w.apply_force_at_frame(p.splint, [-l.patient_n * th.sin(), l.patient_n * th.cos()]);
        }
        if l.body_nm != 0.0 {
            w.apply_joint_effort(p.limb, l.body_nm);
        }
    }
}

/// `n` seeded states at which the engine's matrices are identified: the limb over the range,
/// every rate up to 0.5 in its unit, the rest as at the replay's start `q0`.
fn identification_states(
    seed: u64,
    n: usize,
    q0: &[f64],
    limb: usize,
) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let mut q = q0.to_vec();
            q[limb] = rng.random_range(1.0..2.1);
            let qd: Vec<f64> = (0..q.len()).map(|_| rng.random_range(-0.5..0.5)).collect();
            (q, qd)
        })
        .collect()
}

/// The note on the replayed run: its cables' strain and elastic energy, its energy book.
fn replay_note(m: &Metrics, run: &Scenario, start_s: f64, end_s: f64) -> (String, String) {
    let note = |k: &str| m.get(k).map_or(ABSENT.into(), crate::metrics::fmt);
    (
        format!(
            "the replayed run ({} s of {} from {} s)",
            fmt_s(end_s),
            run.meta.name,
            fmt_s(start_s)
        ),
        format!(
            "max cable strain {} %, cables' peak elastic energy {} J, energy book residual {} J of {} J exchanged ({} %)",
            note("max_cable_strain_pct"),
            note("max_cable_elastic_energy_j"),
            note("energy_book_residual_j"),
            note("energy_exchanged_j"),
            note("energy_book_residual_pct")
        ),
    )
}

fn fmt_s(x: f64) -> String {
    crate::metrics::fmt(x)
}

fn planar_sign(model: &PlanarModel, j: usize) -> f64 {
    match model.joints[j].kind {
        crate::model::JointKind::Revolute { planar_sign } => planar_sign,
        crate::model::JointKind::Prismatic { .. } => 1.0,
    }
}

fn analytic_model(setup: &Setup) -> RomresModel {
    let model = &setup.model;
    let p = setup.parts;
    let g = setup.file.physics.gravity_mps2;
    let n = model.ndofs();
    let mut inertia = vec![0.0; n];
    let mut gravity = vec![0.0; n];
    let mut friction = vec![(0.0, 1.0, 0.0); n];
    let limb = &model.links[model.joints[p.limb].child];
    let c = limb.com_in_link[0];
    inertia[p.limb] = limb.inertia_kgm2 + limb.mass_kg * c * c;
    gravity[p.limb] = limb.mass_kg * g * c;
    for i in 0..2 {
        inertia[p.elevator[i]] = setup.elevator_mass_kg[i];
        gravity[p.elevator[i]] = setup.elevator_mass_kg[i] * g;
        inertia[p.pulley[i]] = model.links[model.joints[p.pulley[i]].child].inertia_kgm2;
    }
    // Coulomb friction, set-valued in the engine, as a tanh over 1 mm/s: exact while the
    // pulleys slide (a replay window must hold no reversal: RK4 would not take the tanh's
    // slope through zero speed); viscous friction is the joints' damping.
    for (j, joint) in model.joints.iter().enumerate() {
        friction[j] = (joint.friction, 1e-3, 0.0);
    }
    RomresModel {
        names: model.joints.iter().map(|j| j.name.clone()).collect(),
        inertia,
        gravity,
        limb: p.limb,
        friction,
        damping: model.joints.iter().map(|j| j.damping).collect(),
    }
}

/// Eqs. (17)–(21), the pulley references with the point-pulley compensation, and Eqs. (25)–(26)
/// as printed and as derived, against the engine's wound cables, at angles over the range.
fn kinematic_checks(setup: &Setup) -> Result<Vec<Mismatch>> {
    let g = setup.geometry;
    let p = setup.parts;
    let (q0, qd0) = setup.initial_state();
    let mut world = World::new(&setup.model, &setup.file.physics.settings())?;
    let ex = &setup.file.exercise;
    let thetas: Vec<f64> = (0..=8)
        .map(|k| {
            (ex.theta_min_deg + (ex.theta_max_deg - ex.theta_min_deg) * k as f64 / 8.0).to_radians()
        })
        .collect();
    let mut comp = [0.0f64; 2];
    let mut references = [0.0f64; 2];
    let mut printed_h = [0.0f64; 2];
    let mut derived_h = [0.0f64; 2];
    for &th in &thetas {
        for i in 0..2 {
            let h = g.perpendicular_height(i, th);
            // The engine's wound cable i at limb angle t and elevator height h: its length and
            // direction.
            let cable_at = |world: &mut World, t: f64, h: f64| -> Result<(f64, [f64; 2])> {
                let mut q = q0.clone();
                q[p.limb] = t;
                q[p.elevator[i]] = h;
                world.set_state(&q, &qd0)?;
                let c = ElasticCable::wound(
                    world,
                    p.pulley_centre[i],
                    p.splint,
                    g.pulley_radius_m[i],
                    1.0,
                    1.0,
                    0.0,
                );
                let s = c.state(world, 0.0);
                Ok((s.length_m, s.direction))
            };
            // (21): the pay-out per metre of lift that keeps the limb still.
            let e = 1e-5;
            let (up, _) = cable_at(&mut world, th, h + e)?;
            let (down, _) = cable_at(&mut world, th, h - e)?;
            let engine = -(up - down) / (2.0 * e) / (WIND[i] * g.pulley_radius_m[i]);
            let model = g.compensation_rate(i, th, h, 1.0);
            comp[i] = comp[i].max((model - engine).abs() / engine.abs().max(1e-9));
            // (17)-(20): a pulley that follows ψ̇_ref = ψ̇_sm + ψ̇_comp while its elevator
            // follows the perpendicular height turns the engine's limb at the state machine's
            // rate W: the engine's cable length rate ℓ_θ θ̇ + ℓ_H Ḣ equals the pay-out
            // −w r ψ̇_ref only at θ̇ = W. (19)'s tension term is zero at the reference tension.
            let w_rate = ex.speed_deg_per_s.to_radians();
            let h_rate = (g.perpendicular_height(i, th + e) - g.perpendicular_height(i, th - e))
                / (2.0 * e)
                * w_rate;
            let psi_ref_rate =
                g.pulley_rate(i, th, h, w_rate) + g.compensation_rate(i, th, h, h_rate);
            let l_h = (up - down) / (2.0 * e);
            let l_theta = (cable_at(&mut world, th + e, h)?.0 - cable_at(&mut world, th - e, h)?.0)
                / (2.0 * e);
            let limb_rate =
                (-WIND[i] * g.pulley_radius_m[i] * psi_ref_rate - l_h * h_rate) / l_theta;
            references[i] = references[i].max((limb_rate - w_rate).abs() / w_rate);
            // (25)-(26): the height at which the engine's cable leaves the splint along the
            // limb's normal, by bisection on its direction.
            let n = [-th.sin(), th.cos()];
            let across = |world: &mut World, h: f64| -> Result<f64> {
                let (_, u) = cable_at(world, th, h)?;
                // Component of the cable along the limb (zero when perpendicular).
                Ok(-(u[0] * n[1] - u[1] * n[0]) * if i == 0 { -1.0 } else { 1.0 })
            };
            let (mut lo, mut hi) = (h - 1.0, h + 1.0);
            let flo = across(&mut world, lo)?;
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                let fm = across(&mut world, mid)?;
                if (fm > 0.0) == (flo > 0.0) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let engine_h = 0.5 * (lo + hi);
            let scale = g.limb_length_m;
            if (th.to_degrees() - 90.0).abs() > 3.0 {
                printed_h[i] = printed_h[i].max((g.printed_height(i, th) - engine_h).abs() / scale);
            }
            derived_h[i] = derived_h[i].max((h - engine_h).abs() / scale);
        }
    }
    let mut out = Vec::new();
    for i in 0..2 {
        out.push(Mismatch {
            equation: format!("({})-({})", 17 + 2 * i, 18 + 2 * i),
            entry: format!(
                "pulley {} following its reference (with (21)), elevator following the perpendicular: the engine's limb rate vs the state machine's W",
                i + 1
            ),
            max_rel_error: references[i],
        });
        out.push(Mismatch {
            equation: "(21)".into(),
            entry: format!(
                "pulley {}: compensation rate per unit lift (point pulleys vs the wound cable)",
                i + 1
            ),
            max_rel_error: comp[i],
        });
        out.push(Mismatch {
            equation: format!("({})", 25 + i),
            entry: format!(
                "H{} as printed, tan(pi - theta), vs the engine's perpendicular (error over L)",
                i + 1
            ),
            max_rel_error: printed_h[i],
        });
        out.push(Mismatch {
            equation: format!("({}) corrected", 25 + i),
            entry: format!(
                "H{} with -cot(theta), point pulleys, vs the engine's wound cable (error over L: about r/L)",
                i + 1
            ),
            max_rel_error: derived_h[i],
        });
    }
    Ok(out)
}
