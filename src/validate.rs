//! `rehabsim validate`: a robot's analytic model against the rigid-body physics, side by side.
//!
//! Robot-generic. A robot supplies an [`AnalyticModel`] (its paper's Lagrangian, derived, plus the
//! paper's printed matrices as [`PrintedEntry`]s), the planar model the physics runs, an initial
//! state and the inputs (generalised forces for the analytic side, loads on the [`World`] for the
//! physics side, both from the same recorded time series). This module then
//! - integrates the analytic model with RK4 at `dt / reference_substeps`,
//! - runs the physics at dt (and at dt/2, dt/4 for the observed convergence order),
//! - compares the trajectories (max and RMS difference per coordinate) and, for a conservative
//!   run, the drift of the total energy,
//! - identifies the engine's mass matrix, gravity and Coriolis forces at sampled states from its
//!   response to unit generalised forces over one tiny step, and checks the derived model and the
//!   paper's printed entries against them.

use crate::error::{Error, Result};
use crate::model::PlanarModel;
use crate::physics::{PhysicsSettings, World};
use crate::trace::{rgb, GeometryKind, Layout, Trace};
use nalgebra::{DMatrix, DVector};
use serde_json::{json, Value};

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

/// The validation's results.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// Scenario name.
    pub scenario: String,
    /// Robot module.
    pub robot: String,
    /// Coordinate names.
    pub coordinates: Vec<String>,
    /// The physics at the base step.
    pub physics: Trajectory,
    /// The RK4 reference.
    pub analytic: Trajectory,
    /// Max |physics − analytic| per coordinate, deg (or m).
    pub max_abs_diff_deg: Vec<f64>,
    /// RMS difference per coordinate, deg.
    pub rms_diff_deg: Vec<f64>,
    /// Total energy along the physics trajectory, J (per sample).
    pub energy_physics_j: Vec<f64>,
    /// Total energy along the analytic trajectory, J (per sample).
    pub energy_analytic_j: Vec<f64>,
    /// Energy drift of the physics over the run (conservative runs), J and % of the initial
    /// energy above the lowest state.
    pub energy_drift: Option<(f64, f64)>,
    /// Max differences at dt, dt/2, dt/4 (deg), and the observed order.
    pub convergence: Option<(Vec<f64>, f64)>,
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
}

/// Printed entries disagreeing with the engine by more than this are reported as mismatches.
pub const PRINTED_TOLERANCE: f64 = 1e-3;

fn to_deg(x: f64) -> f64 {
    x.to_degrees()
}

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

fn max_diff(a: &Trajectory, b: &Trajectory) -> Vec<f64> {
    let n = a.q.first().map(Vec::len).unwrap_or(0);
    (0..n)
        .map(|j| {
            a.q.iter()
                .zip(&b.q)
                .map(|(x, y)| to_deg((x[j] - y[j]).abs()))
                .fold(0.0, f64::max)
        })
        .collect()
}

/// The model with nothing but inertia: no damping, springs or limits (for identification).
fn bare(model: &PlanarModel) -> PlanarModel {
    let mut m = model.clone();
    for j in &mut m.joints {
        j.damping = 0.0;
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
    let n = exp.q0.len();
    let max_abs = max_diff(&physics, &analytic);
    let rms: Vec<f64> = (0..n)
        .map(|j| {
            let s: f64 = physics
                .q
                .iter()
                .zip(&analytic.q)
                .map(|(x, y)| to_deg(x[j] - y[j]).powi(2))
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
    let energy_drift = exp.conservative.then(|| {
        let e = &energy_physics_j;
        let e0 = e[0];
        let worst = e
            .iter()
            .map(|x| x - e0)
            .fold(0.0f64, |m, d| if d.abs() > m.abs() { d } else { m });
        let rest = exp.analytic.energy(&vec![0.0; n], &vec![0.0; n]);
        (worst, 100.0 * worst.abs() / (e0 - rest).abs().max(1e-12))
    });
    // Errors at dt, dt/2 and dt/4 against the same reference.
    let convergence = finer.map(|[half, quarter]| {
        let errs: Vec<f64> = [&physics, &half, &quarter]
            .iter()
            .map(|p| max_diff(p, &analytic).into_iter().fold(0.0, f64::max))
            .collect();
        let order = 0.5 * ((errs[0] / errs[1]).log2() + (errs[1] / errs[2]).log2());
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
        physics,
        analytic,
        max_abs_diff_deg: max_abs,
        rms_diff_deg: rms,
        energy_physics_j,
        energy_analytic_j,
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
    })
}

impl Report {
    /// The printed entries that disagree with the engine.
    pub fn mismatches(&self) -> Vec<&Mismatch> {
        self.printed
            .iter()
            .filter(|m| m.max_rel_error > self.printed_tolerance)
            .collect()
    }

    /// The JSON report.
    pub fn to_json(&self) -> Value {
        let by = |v: &[f64]| -> Value {
            Value::Object(
                self.coordinates
                    .iter()
                    .cloned()
                    .zip(v.iter().map(|x| json!(x)))
                    .collect(),
            )
        };
        json!({
            "scenario": self.scenario,
            "robot": self.robot,
            "metrics": {
                "max_abs_diff_deg": by(&self.max_abs_diff_deg),
                "rms_diff_deg": by(&self.rms_diff_deg),
                "energy_drift_j": self.energy_drift.map(|e| e.0),
                "energy_drift_pct": self.energy_drift.map(|e| e.1),
                "convergence_max_diff_deg": self.convergence.as_ref().map(|c| c.0.clone()),
                "convergence_order": self.convergence.as_ref().map(|c| c.1),
                "mass_matrix_max_rel_error": self.mass_matrix_max_rel_error,
                "gravity_max_rel_error": self.gravity_max_rel_error,
                "coriolis_max_rel_error": self.coriolis_max_rel_error,
                "printed_equation_mismatches": self.mismatches().iter().map(|m| json!({
                    "equation": m.equation, "entry": m.entry, "max_rel_error": m.max_rel_error
                })).collect::<Vec<_>>(),
                "printed_equation_checks": self.printed.iter().map(|m| json!({
                    "equation": m.equation, "entry": m.entry, "max_rel_error": m.max_rel_error
                })).collect::<Vec<_>>(),
            }
        })
    }

    /// The CSV: `t_s`, then `<joint>.physics_deg`, `<joint>.analytic_deg` per coordinate.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("t_s");
        for c in &self.coordinates {
            s.push_str(&format!(",{c}.physics_deg,{c}.analytic_deg"));
        }
        s.push('\n');
        for (i, t) in self.physics.t.iter().enumerate() {
            s.push_str(&format!("{t}"));
            for j in 0..self.coordinates.len() {
                s.push_str(&format!(
                    ",{},{}",
                    to_deg(self.physics.q[i][j]),
                    to_deg(self.analytic.q[i][j])
                ));
            }
            s.push('\n');
        }
        s
    }

    /// The report as text.
    pub fn text(&self) -> String {
        let mut s = format!(
            "validation {} (robot {}): rapier against the analytic model (RK4)\n",
            self.scenario, self.robot
        );
        s.push_str("| coordinate | max |diff| (deg) | RMS diff (deg) |\n|---|---|---|\n");
        for (j, c) in self.coordinates.iter().enumerate() {
            s.push_str(&format!(
                "| {c} | {:.5} | {:.5} |\n",
                self.max_abs_diff_deg[j], self.rms_diff_deg[j]
            ));
        }
        if let Some((j, pct)) = self.energy_drift {
            s.push_str(&format!("energy drift: {j:.3e} J ({pct:.4} %)\n"));
        }
        if let Some((errs, order)) = &self.convergence {
            s.push_str(&format!(
                "convergence: max diff {:.5} / {:.5} / {:.5} deg at dt, dt/2, dt/4: observed order {order:.3}\n",
                errs[0], errs[1], errs[2]
            ));
        }
        s.push_str(&format!(
            "engine vs derived model at sampled states (max relative error): M {:.2e}, g {:.2e}, Coriolis {:.2e}\n",
            self.mass_matrix_max_rel_error, self.gravity_max_rel_error, self.coriolis_max_rel_error
        ));
        s.push_str("printed equations vs engine (max relative error):\n");
        for m in &self.printed {
            let verdict = if m.max_rel_error > self.printed_tolerance {
                "DISAGREES"
            } else {
                "agrees"
            };
            s.push_str(&format!(
                "  Eq. {} {}: {:.3e} {verdict}\n",
                m.equation, m.entry, m.max_rel_error
            ));
        }
        s
    }

    /// A trace overlaying both trajectories, their difference, and both skeletons.
    pub fn trace(&self, model: &PlanarModel) -> Trace {
        let mut t = Trace::default();
        let colors = [
            rgb(31, 119, 180),
            rgb(255, 127, 14),
            rgb(44, 160, 44),
            rgb(214, 39, 40),
        ];
        let light = [
            rgb(120, 170, 220),
            rgb(255, 190, 130),
            rgb(140, 210, 140),
            rgb(240, 130, 130),
        ];
        let mut ids = Vec::new();
        for (j, c) in self.coordinates.iter().enumerate() {
            ids.push((
                t.add_series(
                    "validate/angle_deg",
                    &format!("{c}.physics_deg"),
                    &format!("{c} physics"),
                    colors[j % 4],
                ),
                t.add_series(
                    "validate/angle_deg",
                    &format!("{c}.analytic_deg"),
                    &format!("{c} analytic"),
                    light[j % 4],
                ),
                t.add_series(
                    "validate/diff_deg",
                    &format!("{c}.diff_deg"),
                    c,
                    colors[j % 4],
                ),
            ));
        }
        let energy = (
            t.add_series(
                "validate/energy_j",
                "energy_physics_j",
                "physics",
                colors[0],
            ),
            t.add_series(
                "validate/energy_j",
                "energy_analytic_j",
                "analytic",
                light[1],
            ),
        );
        let links = skeleton_links(model);
        // The root and the corners of the reach, so the 2D view frames the whole motion.
        let reach: f64 = links.iter().map(|(_, _, tip)| tip[0].hypot(tip[1])).sum();
        t.statics.push(crate::trace::StaticPoints {
            path: "validate/body/frame".into(),
            points: vec![
                [0.0, 0.0],
                [-reach, -reach],
                [reach, -reach],
                [-reach, reach],
                [reach, reach],
            ],
            labels: vec![
                model.links[0].name.clone(),
                String::new(),
                String::new(),
                String::new(),
                String::new(),
            ],
            color: rgb(110, 110, 110),
            radius_m: 0.015,
        });
        // One entity per side, one strip per link.
        let strips = GeometryKind::Strip {
            strips: links.len(),
        };
        let k = 2 * links.len();
        let body = (
            t.add_track(
                "validate/body/physics",
                strips,
                k,
                &[rgb(60, 60, 200)],
                &[0.02],
            ),
            t.add_track(
                "validate/body/analytic",
                strips,
                k,
                &[rgb(255, 160, 40)],
                &[0.01],
            ),
        );
        let every = (self.physics.t.len() / 2000).max(1);
        for i in (0..self.physics.t.len()).step_by(every) {
            t.begin_sample(self.physics.t[i], i as i64);
            for (j, id) in ids.iter().enumerate() {
                let (p, a) = (to_deg(self.physics.q[i][j]), to_deg(self.analytic.q[i][j]));
                t.push(id.0, p);
                t.push(id.1, a);
                t.push(id.2, p - a);
            }
            t.push(energy.0, self.energy_physics_j[i]);
            t.push(energy.1, self.energy_analytic_j[i]);
            let pp = model.forward_kinematics(&self.physics.q[i]);
            let pa = model.forward_kinematics(&self.analytic.q[i]);
            for (_, link, tip) in &links {
                t.push_points(
                    body.0,
                    &[pp[*link].translation, pp[*link].transform_point(*tip)],
                );
            }
            for (_, link, tip) in &links {
                t.push_points(
                    body.1,
                    &[pa[*link].translation, pa[*link].transform_point(*tip)],
                );
            }
        }
        t.layout = Some(Layout::Horizontal(
            vec![
                Layout::Spatial2D {
                    name: "Physics (blue) and analytic (orange)".into(),
                    origin: "/validate/body".into(),
                    contents: vec![],
                },
                Layout::Vertical(vec![
                    Layout::TimeSeries {
                        name: "Angles (deg)".into(),
                        origin: "/validate/angle_deg".into(),
                    },
                    Layout::TimeSeries {
                        name: "Physics − analytic (deg)".into(),
                        origin: "/validate/diff_deg".into(),
                    },
                    Layout::TimeSeries {
                        name: "Total energy (J)".into(),
                        origin: "/validate/energy_j".into(),
                    },
                ]),
            ],
            vec![0.35, 0.65],
        ));
        t
    }
}

/// For every moving body, a segment from its link origin to its farthest child joint or frame.
fn skeleton_links(model: &PlanarModel) -> Vec<(String, usize, [f64; 2])> {
    (1..model.links.len())
        .map(|l| {
            let mut tip = [0.0, 0.0];
            let mut best = 0.0;
            let candidates = model
                .joints
                .iter()
                .filter(|j| j.parent == l)
                .map(|j| j.parent_from_joint.translation)
                .chain(
                    model
                        .frames
                        .iter()
                        .filter(|f| f.link == l)
                        .map(|f| f.point_in_link),
                );
            for p in candidates {
                let d = p[0].hypot(p[1]);
                if d > best {
                    best = d;
                    tip = p;
                }
            }
            (model.links[l].name.clone(), l, tip)
        })
        .collect()
}
