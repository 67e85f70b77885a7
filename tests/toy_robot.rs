//! The robot interface holds a robot other than the cable leg: a toy winch, written here
//! entirely through rehabsim's public interface, as a new robot folder would be. A carriage on a
//! vertical prismatic joint carries one end of an elastic cable whose other end is tied to the
//! tip of a pendulum; a controller lifts the carriage along a reference and the cable swings the
//! pendulum up. The test prepares it from a scenario, runs it through the shared loop, records
//! it to an `.rrd` and reads that back, and validates its analytic model (the carriage, the
//! pendulum, and the cable as the potential ½k(d − L)² of the distance between its ends)
//! against the physics, with the carriage's figures in millimetres.

use nalgebra::{DMatrix, DVector};
use rehabsim::analytic::{AnalyticModel, PrintedEntry, Quantity};
use rehabsim::cosim::tracking::{Channel, TrackingErrors};
use rehabsim::cosim::{self, ControlInstant, Controller, Flow, JointState, Plant, Schedule};
use rehabsim::metrics::Metrics;
use rehabsim::model::PlanarModel;
use rehabsim::physics::force::ElasticCable;
use rehabsim::physics::World;
use rehabsim::robots::{Prepared, RunOutput};
use rehabsim::scenario::{Meta, PhysicsSection, Scenario};
use rehabsim::trace::{style, GeometryKind, Layout, Trace, TraceSink};
use rehabsim::validate::{Experiment, Report, Unit};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

const URDF: &str = r#"<?xml version="1.0"?>
<robot name="toy_winch">
  <link name="world"/>
  <joint name="lift" type="prismatic">
    <parent link="world"/><child link="carriage"/>
    <origin xyz="0.5 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.3" upper="0.6" effort="500" velocity="2"/>
  </joint>
  <link name="carriage">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="carriage_hook" type="fixed">
    <parent link="carriage"/><child link="hook"/><origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="hook"/>
  <joint name="pivot" type="continuous">
    <parent link="world"/><child link="arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
  </joint>
  <link name="arm">
    <inertial><origin xyz="0 0 -0.2" rpy="0 0 0"/><mass value="0.8"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial>
  </link>
  <joint name="arm_tip" type="fixed">
    <parent link="arm"/><child link="tip"/><origin xyz="0 0 -0.4" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>"#;

const SCENARIO: &str = r#"
[scenario]
name = "toy_winch"
robot = "toy_winch"
duration_s = 3.0

[physics]
dt_s = 0.0005

[controller]
period_s = 0.002
kp = 4000.0
kd = 150.0
lift_m = 0.25
ramp_s = 1.0

[cable]
stiffness_n_per_m = 4000.0
slack_m = 0.02

[initial]
lift_m = 0.0
pivot_deg = 0.0

[reference]
ss_max_abs_err_lift_mm = 5.0
"#;

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ToyFile {
    scenario: Meta,
    #[serde(default)]
    physics: PhysicsSection,
    controller: ControllerSection,
    cable: CableSection,
    #[serde(default)]
    initial: BTreeMap<String, f64>,
    #[serde(default)]
    reference: BTreeMap<String, f64>,
    #[serde(default)]
    validate: Option<ValidateSection>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ControllerSection {
    period_s: f64,
    kp: f64,
    kd: f64,
    lift_m: f64,
    ramp_s: f64,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CableSection {
    stiffness_n_per_m: f64,
    /// Rest length beyond the initial distance, m.
    slack_m: f64,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ValidateSection {
    pivot_deg: f64,
    lift_m: f64,
}

/// The name scenarios select the toy by.
const NAME: &str = "toy_winch";

/// The toy in the registry, as `ARCHITECTURE.md`'s "Adding a robot" writes a robot's entry.
static ROBOT: rehabsim::robots::Entry = rehabsim::robots::Entry {
    name: NAME,
    prepare: |s| Ok(Box::new(ToySetup::new(s)?)),
    validator: Some(validate_toy),
    forget_kept: || {},
};

/// A toy scenario prepared: the model and the settings.
struct ToySetup {
    file: ToyFile,
    model: PlanarModel,
    schedule: Schedule,
    q0: Vec<f64>,
    qd0: Vec<f64>,
    lift: usize,
    pivot: usize,
    hook: usize,
    tip: usize,
    rest_length_m: f64,
}

impl ToySetup {
    fn new(scenario: &Scenario) -> rehabsim::Result<Self> {
        let file: ToyFile = scenario.parse()?;
        let model = rehabsim::model::urdf::load_str(URDF, "toy_winch.urdf")?;
        let c = &file.controller;
        let schedule =
            Schedule::from_scenario(scenario, &file.physics, c.period_s, "controller.period_s")?;
        let (q0, qd0) =
            cosim::initial::joint_state(&model, &file.initial, scenario, "initial", &[])?;
        let frame = |n: &str| model.frame_index(n).expect("frame");
        let (hook, tip) = (frame("hook"), frame("tip"));
        let mut w = World::new(&model, &file.physics.settings())?;
        w.set_state(&q0, &qd0)?;
        let (a, b) = (w.frame_position(hook), w.frame_position(tip));
        let rest_length_m = (a[0] - b[0]).hypot(a[1] - b[1]) + file.cable.slack_m;
        Ok(Self {
            lift: model.joint_index("lift").expect("lift"),
            pivot: model.joint_index("pivot").expect("pivot"),
            file,
            model,
            schedule,
            q0,
            qd0,
            hook,
            tip,
            rest_length_m,
        })
    }

    fn cable(&self) -> ElasticCable {
        ElasticCable::new(self.hook, self.tip, self.file.cable.stiffness_n_per_m, 0.0)
    }

    /// The carriage's reference: a ramp to `lift_m` over `ramp_s`, then held.
    fn reference(&self, t: f64) -> (f64, f64) {
        let c = &self.file.controller;
        if t < c.ramp_s {
            (c.lift_m * t / c.ramp_s, c.lift_m / c.ramp_s)
        } else {
            (c.lift_m, 0.0)
        }
    }
}

/// What the toy's controller reads.
struct ToySensors {
    t_s: f64,
    lift_m: f64,
    lift_rate_mps: f64,
    reference: (f64, f64),
}

/// The carriage force it commands, N.
struct ToyCommand {
    force_n: f64,
}

/// A PD on the carriage's height, with gravity and cable feed-forward left to the gains.
struct ToyController {
    kp: f64,
    kd: f64,
    weight_n: f64,
}

impl Controller for ToyController {
    type Sensors = ToySensors;
    type Command = ToyCommand;
    fn update(&mut self, s: &ToySensors) -> ToyCommand {
        let _ = s.t_s;
        ToyCommand {
            force_n: self.weight_n
                + self.kp * (s.reference.0 - s.lift_m)
                + self.kd * (s.reference.1 - s.lift_rate_mps),
        }
    }
}

struct ToyPlant<'a> {
    setup: &'a ToySetup,
    cable: ElasticCable,
    tracking: TrackingErrors,
    peak_tension_n: f64,
    peak_angle_rad: f64,
    ids: Option<(rehabsim::trace::SeriesId, [rehabsim::trace::SeriesId; 3])>,
    body: Option<rehabsim::trace::TrackId>,
    tension_n: f64,
}

impl Plant for ToyPlant<'_> {
    type Sensors = ToySensors;
    type Command = ToyCommand;
    fn sense(&mut self, _world: &World, state: &JointState, at: ControlInstant) -> ToySensors {
        ToySensors {
            t_s: at.t_s,
            lift_m: state.q[self.setup.lift],
            lift_rate_mps: state.qd[self.setup.lift],
            reference: self.setup.reference(at.t_s),
        }
    }
    fn commanded(
        &mut self,
        world: &World,
        state: &JointState,
        at: ControlInstant,
        s: &ToySensors,
        cmd: &ToyCommand,
        trace: Option<&mut Trace>,
    ) -> rehabsim::Result<Flow> {
        if let (Some(t), Some((force, plots)), Some(body)) = (trace, self.ids, self.body) {
            t.begin_sample(at.t_s, at.step as i64);
            t.push(force, cmd.force_n);
            t.push(plots[0], 1000.0 * state.q[self.setup.lift]);
            t.push(plots[1], 1000.0 * s.reference.0);
            t.push(plots[2], self.tension_n);
            let pts = [
                world.frame_position(self.setup.hook),
                world.frame_position(self.setup.tip),
                world
                    .link_pose(self.setup.model.joints[self.setup.pivot].child)
                    .translation,
                world.frame_position(self.setup.tip),
            ];
            t.push_points(body, &pts);
        }
        Ok(Flow::Continue)
    }
    fn actuate(&mut self, world: &mut World, _s: &JointState, cmd: &ToyCommand, _k: u64, _t: f64) {
        world.apply_joint_effort(self.setup.lift, cmd.force_n);
        self.tension_n = self.cable.apply(world, self.setup.rest_length_m).tension_n;
        self.peak_tension_n = self.peak_tension_n.max(self.tension_n);
    }
    fn stepped(&mut self, _world: &World, state: &JointState, _step: u64, t_s: f64) {
        let (r, rd) = self.setup.reference(t_s);
        let l = self.setup.lift;
        self.tracking
            .push(t_s, &[r - state.q[l]], &[rd - state.qd[l]]);
        self.peak_angle_rad = self.peak_angle_rad.max(state.q[self.setup.pivot].abs());
    }
}

impl Prepared for ToySetup {
    fn common(&self) -> rehabsim::robots::Common<'_> {
        rehabsim::robots::Common {
            record_by_default: true,
            reference: &self.file.reference,
            fmi: None,
        }
    }
    fn own_metric_names(&self) -> Vec<String> {
        let t = TrackingErrors::new(vec![Channel::length_mm("lift")], 1.5);
        let mut m = Metrics::default();
        t.write(&mut m);
        let mut names: Vec<String> = m.rows().into_iter().map(|(k, _)| k).collect();
        names.extend(["peak_tension_n".into(), "peak_pendulum_angle_deg".into()]);
        names
    }
    fn run(&self, keep: bool, sink: Option<&mut dyn TraceSink>) -> rehabsim::Result<RunOutput> {
        let mut world = World::new(&self.model, &self.file.physics.settings())?;
        world.set_state(&self.q0, &self.qd0)?;
        let keep = keep || sink.is_some();
        let mut trace = Trace::default();
        let ids = keep.then(|| {
            let force = trace.add_plot_series("force_n", "n", "carriage", "force", style::BLUE);
            let lift = trace.add_plot_series("lift_mm", "mm", "lift", "actual", style::BLUE);
            let reference =
                trace.add_plot_series("lift_mm", "mm", "lift", "desired", style::light(0));
            let tension = trace.add_plot_series("tension_n", "n", "cable", "", style::RED);
            (force, [lift, reference, tension])
        });
        let body = keep.then(|| {
            trace.add_track(
                "toy/body",
                GeometryKind::Strip { strips: 2 },
                4,
                &[style::GREY, style::BLUE],
                &[0.01],
            )
        });
        trace.layout = Some(Layout::Horizontal(
            vec![
                Layout::spatial("Winch", "/toy", &[]),
                Layout::Vertical(vec![
                    Layout::time_series("Carriage height (mm)", "/plots/lift_mm"),
                    Layout::time_series("Cable tension (N)", "/plots/tension_n"),
                ]),
            ],
            vec![0.4, 0.6],
        ));
        let mut plant = ToyPlant {
            setup: self,
            cable: self.cable(),
            tracking: TrackingErrors::new(vec![Channel::length_mm("lift")], 1.5),
            peak_tension_n: 0.0,
            peak_angle_rad: 0.0,
            ids,
            body,
            tension_n: 0.0,
        };
        let mut controller = ToyController {
            kp: self.file.controller.kp,
            kd: self.file.controller.kd,
            weight_n: 1.5 * 9.81,
        };
        let out = cosim::run(
            &self.model,
            &mut world,
            &self.schedule,
            &mut plant,
            &mut controller,
            keep.then_some(trace),
            sink,
        )?;
        let mut metrics = Metrics::default();
        plant.tracking.write(&mut metrics);
        metrics.number("peak_tension_n", plant.peak_tension_n);
        metrics.number("peak_pendulum_angle_deg", plant.peak_angle_rad.to_degrees());
        Ok(RunOutput {
            scenario: self.file.scenario.name.clone(),
            robot: NAME.into(),
            sim_time_s: out.sim_time_s,
            physics_steps: world.steps(),
            metrics,
            reference: Prepared::reference(self),
            trace: out.trace,
            incomplete: out.incomplete,
            per_cycle: Vec::new(),
        })
    }
}

/// The toy's analytic model: M = diag(m_c, I + m c²), gravity m_c g and m g c sin θ, and the
/// cable's generalised force −k (d − L)⁺ ∂d/∂q as a passive force.
struct ToyModel {
    setup_rest_m: f64,
    k: f64,
    hook_x: f64,
    hook_z0: f64,
    arm_m: f64,
}

const G: f64 = 9.81;
/// Carriage mass, arm mass, arm COM distance, arm inertia about its COM (as in the URDF).
const M_C: f64 = 1.5;
const M_P: f64 = 0.8;
const C_P: f64 = 0.2;
const I_P: f64 = 0.004;

impl ToyModel {
    /// Distance between the hook and the tip, and its gradient in (z, θ).
    fn distance(&self, q: &[f64]) -> (f64, [f64; 2]) {
        let (z, th) = (q[0], q[1]);
        let (hx, hz) = (self.hook_x, self.hook_z0 + z);
        let (tx, tz) = (self.arm_m * th.sin(), -self.arm_m * th.cos());
        let (dx, dz) = (hx - tx, hz - tz);
        let d = dx.hypot(dz);
        let dd_dz = dz / d;
        let dd_dth = (-dx * self.arm_m * th.cos() - dz * self.arm_m * th.sin()) / d;
        (d, [dd_dz, dd_dth])
    }
}

impl AnalyticModel for ToyModel {
    fn coordinates(&self) -> Vec<String> {
        vec!["lift".into(), "pivot".into()]
    }
    fn mass_matrix(&self, _q: &[f64]) -> DMatrix<f64> {
        DMatrix::from_diagonal(&DVector::from_vec(vec![M_C, I_P + M_P * C_P * C_P]))
    }
    fn coriolis(&self, _q: &[f64], _qd: &[f64]) -> DVector<f64> {
        DVector::zeros(2)
    }
    fn gravity(&self, q: &[f64]) -> DVector<f64> {
        DVector::from_vec(vec![M_C * G, M_P * G * C_P * q[1].sin()])
    }
    fn passive(&self, q: &[f64], _qd: &[f64]) -> DVector<f64> {
        let (d, grad) = self.distance(q);
        let t = (self.k * (d - self.setup_rest_m)).max(0.0);
        DVector::from_vec(vec![t * grad[0], t * grad[1]])
    }
    fn energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        let (d, _) = self.distance(q);
        let x = (d - self.setup_rest_m).max(0.0);
        0.5 * M_C * qd[0] * qd[0] + 0.5 * (I_P + M_P * C_P * C_P) * qd[1] * qd[1] + M_C * G * q[0]
            - M_P * G * C_P * q[1].cos()
            + 0.5 * self.k * x * x
    }
    fn printed(&self) -> Vec<PrintedEntry> {
        vec![PrintedEntry {
            equation: "(toy)".into(),
            entry: "M11".into(),
            quantity: Quantity::Mass(0, 0),
            value: Box::new(|_, _| M_C),
        }]
    }
}

/// The toy's validation: its analytic model against the physics.
fn validate_toy(scenario: &Scenario) -> rehabsim::Result<(Report, PlanarModel)> {
    let setup = ToySetup::new(scenario)?;
    let v = setup
        .file
        .validate
        .clone()
        .ok_or_else(|| scenario.error("a validation needs [validate]"))?;
    let hook0 = setup.model.joints[setup.lift].parent_from_joint.translation;
    let analytic = ToyModel {
        setup_rest_m: setup.rest_length_m,
        k: setup.file.cable.stiffness_n_per_m,
        hook_x: hook0[0],
        hook_z0: hook0[1],
        arm_m: 0.4,
    };
    let cable = setup.cable();
    let rest = setup.rest_length_m;
    let none = |_t: f64, _q: &[f64], _qd: &[f64]| DVector::zeros(2);
    let physics_input = move |_t: f64, w: &mut World| {
        cable.apply(w, rest);
    };
    // No limits in the free swing (the carriage's would stop it).
    let mut model = setup.model.clone();
    for j in &mut model.joints {
        j.limits = None;
    }
    let exp = Experiment {
        name: setup.file.scenario.name.clone(),
        robot: NAME.into(),
        model: &model,
        analytic: &analytic,
        physics: setup.file.physics.settings(),
        q0: vec![v.lift_m, v.pivot_deg.to_radians()],
        qd0: vec![0.0, 0.0],
        duration_s: scenario.meta.duration_s,
        reference_substeps: 10,
        conservative: true,
        analytic_input: &none,
        physics_input: &physics_input,
        identification_states: vec![(vec![0.1, 0.3], vec![0.2, -1.0])],
    };
    let report = rehabsim::validate::validate(&exp, true)?;
    Ok((report, model))
}

fn scenario(text: &str, overrides: &[&str]) -> Scenario {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::from_text(text, "toy_winch.toml", Path::new("."), &o).expect("scenario")
}

#[test]
fn a_toy_robot_runs_records_and_validates_through_the_robot_interface() {
    // Added through the registry, as a program using rehabsim as a library adds its robot:
    // from then on the shared entry points find it by its name, like the built-in robots.
    rehabsim::robots::register(&ROBOT).unwrap();
    assert!(rehabsim::robots::names().contains(&NAME));
    assert!(rehabsim::robots::validatable().contains(&NAME));
    let again = rehabsim::robots::register(&ROBOT).unwrap_err().to_string();
    assert!(again.contains("already registered"), "{again}");
    let s = scenario(SCENARIO, &[]);
    let robot = rehabsim::robots::robot(&s).unwrap();
    let prepared = rehabsim::robots::prepare(&s).unwrap();

    // Runs, and the physics did what the toy is for: the carriage tracks its reference, the
    // cable pulls and the pendulum swings.
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("toy.rrd");
    let timed =
        rehabsim::cli::record_prepared(prepared.as_ref(), &s, Some(&rrd), true, None).unwrap();
    let o = &timed.output;
    assert!(o.incomplete.is_none());
    assert_eq!(o.physics_steps, 6000);
    let err = o.metrics.get("ss_max_abs_err_lift_mm").unwrap();
    assert!(err < 5.0, "carriage error {err} mm");
    assert!(o.metrics.get("peak_tension_n").unwrap() > 1.0);
    assert!(o.metrics.get("peak_pendulum_angle_deg").unwrap() > 5.0);
    // One sample per control step, streamed to the recording and read back.
    assert_eq!(o.trace.len(), 1500);
    let summary = rehabsim::record::rerun::read_rrd(&rrd).unwrap();
    assert_eq!(summary.entities["/plots/lift_mm"], 1501);
    assert!(summary.entities.contains_key("/toy/body") && summary.has_blueprint);

    // A reference naming no metric is refused by the shared check.
    let typo = scenario(SCENARIO, &["reference.ss_max_abs_err_lift=1"]);
    let e = rehabsim::robots::prepare(&typo).err().unwrap().to_string();
    assert!(
        e.contains("reference.ss_max_abs_err_lift") && e.contains("ss_max_abs_err_lift_mm"),
        "{e}"
    );

    // Validates: the analytic model with the cable's potential against the physics with the
    // cable element, the carriage in millimetres.
    let v = scenario(
        SCENARIO,
        &[
            "validate.pivot_deg=30",
            "validate.lift_m=0.1",
            "scenario.duration_s=1",
        ],
    );
    let (report, _) = rehabsim::robots::validate(&v).unwrap();
    assert_eq!(robot.name(), NAME);
    assert_eq!(report.units, [Unit::Mm, Unit::Deg]);
    // The carriage drops 0.3 m onto the slack cable and is caught by it (20 J of motion): the
    // physics parts from the model by a few millimetres at dt = 0.5 ms, and converges to it at
    // first order (measured: 3.6 / 1.8 / 0.9 mm and 0.27 / 0.14 / 0.07 deg).
    let (errs, order) = report.convergence.clone().unwrap();
    assert!((0.8..1.2).contains(&order), "order {order}, {errs:?}");
    assert!(errs[0][2] < 1.5 && errs[1][2] < 0.15, "at dt/4: {errs:?}");
    assert!(
        report.max_abs_diff[0] < 6.0 && report.max_abs_diff[1] < 0.5,
        "{:?}",
        report.max_abs_diff
    );
    assert!(report.mass_matrix_max_rel_error < 1e-6 && report.gravity_max_rel_error < 1e-6);
    let (drift_j, pct) = report.energy_drift.unwrap();
    assert!(
        pct < 1.0,
        "energy drift {drift_j} J, {pct} % of the motion's"
    );
    let json = report.to_json();
    assert!(json["metrics"]["max_abs_diff"]["lift_mm"]
        .as_f64()
        .is_some());
    assert!(report
        .to_csv()
        .starts_with("t_s,lift.physics_mm,lift.analytic_mm,pivot.physics_deg"));
    // The swing is a real one: the cable took it up.
    let lowest = report
        .physics
        .q
        .iter()
        .map(|q| q[0])
        .fold(f64::MAX, f64::min);
    assert!(lowest < -0.1, "the carriage fell to {lowest} m");
    let swing = report
        .physics
        .q
        .iter()
        .map(|q| (q[1] - 30f64.to_radians()).abs());
    assert!(
        swing.fold(0.0, f64::max) > 0.2,
        "the cable moved the pendulum"
    );
}
