//! A device scenario checked and assembled: the URDF with its hardware, the human arm combined
//! beside it, the controller of the library with its model, the trajectory, the initial state.

use super::config::{ControllerSection, DeviceFile, HumanSection, TrajectorySection};
use super::controller::{Assist, DeviceController, Law};
use super::hardware::Hardware;
use super::trajectory::{centre_out, Trajectory};
use crate::analytic::loops::Projection;
use crate::analytic::tree::TreeModel;
use crate::cosim::Schedule;
use crate::error::Result;
use crate::human::anthropometry::Sex;
use crate::human::arm::Arm;
use crate::model::{JointKind, PlanarModel};
use crate::scenario::Scenario;

/// The human beside the device.
#[derive(Clone, Debug)]
pub struct Human {
    /// The arm.
    pub arm: Arm,
    /// The device frame held and the hand frame (combined model's indices).
    pub brace: (usize, usize),
    /// Brace stiffness, N/m, and damping, N·s/m.
    pub brace_gains: (f64, f64),
    /// The shoulder joint (combined index); the elbow is the next.
    pub shoulder_joint: usize,
}

/// A prepared device scenario.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The file.
    pub file: DeviceFile,
    /// The scenario.
    pub scenario: Scenario,
    /// The device's own model (the URDF, rotor inertias folded in).
    pub device: PlanarModel,
    /// What the engine runs: the device, and the human arm when there is one.
    pub model: PlanarModel,
    /// Actuators and sensors.
    pub hardware: Hardware,
    /// The human.
    pub human: Option<Human>,
    /// The schedule.
    pub schedule: Schedule,
    /// Initial coordinates and rates (combined model).
    pub q0: Vec<f64>,
    /// Initial rates.
    pub qd0: Vec<f64>,
    /// The controller's template (cloned per run).
    pub controller: DeviceControllerTemplate,
}

/// What a run's controller is made from.
#[derive(Clone, Debug)]
pub struct DeviceControllerTemplate {
    /// The law.
    pub law: Law,
    /// Its model.
    pub model: TreeModel,
    /// Its projection.
    pub projection: Option<Projection>,
    /// The trajectory.
    pub trajectory: Trajectory,
}

fn sex(scenario: &Scenario, h: &HumanSection) -> Result<Sex> {
    match h.sex.as_deref().unwrap_or("male") {
        "male" => Ok(Sex::Male),
        "female" => Ok(Sex::Female),
        other => Err(scenario.error_at(
            "human.sex",
            format!("human.sex = \"{other}\": expected \"male\" or \"female\""),
        )),
    }
}

impl Setup {
    /// Loads and checks a device scenario.
    pub fn new(scenario: &Scenario) -> Result<Setup> {
        let file: DeviceFile = scenario.parse()?;
        let c = &file.controller;
        let schedule =
            Schedule::from_scenario(scenario, &file.physics, c.period_s, "controller.period_s")?;
        let (device, hardware) = load_device(scenario, &file.model.urdf)?;
        check_controller(scenario, c)?;
        let g = [0.0, -file.physics.gravity_mps2];
        let independent: Vec<usize> = hardware.motors.iter().map(|m| m.joint).collect();
        let (mut q0, mut qd0) =
            crate::cosim::initial::joint_state(&device, &file.initial, scenario, "initial", &[])?;
        let projection = if device.loops.is_empty() {
            None
        } else {
            if !hardware.cables.is_empty() {
                return Err(scenario.error_at(
                    "model.urdf",
                    "a device with loops is driven by its motors: cables on a closed linkage are not supported",
                ));
            }
            let tree = TreeModel::new(&device, g).with_mass_error(c.model_error);
            let p = Projection::new(tree, independent.clone(), q0.clone())?;
            let truth =
                Projection::new(TreeModel::new(&device, g), independent.clone(), q0.clone())?;
            let u: Vec<f64> = independent.iter().map(|&i| q0[i]).collect();
            let ud: Vec<f64> = independent.iter().map(|&i| qd0[i]).collect();
            (q0, qd0) = truth.full_state(&u, &ud)?;
            device.check_loops(&q0, 1e-6, "the initial pose")?;
            Some(p)
        };
        let model_est = TreeModel::new(&device, g).with_mass_error(c.model_error);
        let law = law(scenario, c, &device, &hardware, projection.is_some())?;
        let trajectory = trajectory(scenario, &file.trajectory, &law, &device, &q0)?;
        check_limits(scenario, &trajectory, &law, &device)?;
        check_distribution(scenario, &device, &hardware, &model_est, &q0)?;
        let (model, human) = match &file.human {
            Some(h) => with_human(scenario, h, &device, &q0)?,
            None => (device.clone(), None),
        };
        if let Some(h) = &human {
            let joints = [h.shoulder_joint, h.shoulder_joint + 1];
            let shoulder = file
                .human
                .as_ref()
                .map(|s| s.shoulder_m)
                .unwrap_or_default();
            let held = model.frames[h.brace.0].clone();
            let hand_at = TreeModel::new(&device, g).point(&q0, held.link, held.point_in_link);
            let side = file
                .human
                .as_ref()
                .and_then(|s| s.elbow_side)
                .unwrap_or(-1.0);
            let angles = h.arm.reach(shoulder, hand_at, side).ok_or_else(|| {
                scenario.error_at("human.shoulder_m", "the hand cannot reach the held frame from the shoulder: move the shoulder closer")
            })?;
            q0.extend_from_slice(&angles);
            qd0.extend_from_slice(&[0.0, 0.0]);
            debug_assert_eq!(joints[1] + 1, q0.len());
        }
        Ok(Setup {
            controller: DeviceControllerTemplate {
                law,
                model: model_est,
                projection,
                trajectory,
            },
            file,
            scenario: scenario.clone(),
            device,
            model,
            hardware,
            human,
            schedule,
            q0,
            qd0,
        })
    }

    /// A fresh controller for a run.
    pub fn controller(&self) -> DeviceController {
        let t = &self.controller;
        let c = &self.file.controller;
        DeviceController {
            law: t.law.clone(),
            model: t.model.clone(),
            projection: t.projection.clone(),
            motors: self.hardware.motors.iter().map(|m| m.joint).collect(),
            cables: self.hardware.cables.clone(),
            cable_points: self
                .hardware
                .cables
                .iter()
                .map(|k| {
                    let (a, b) = (
                        &self.device.frames[k.anchor],
                        &self.device.frames[k.attachment],
                    );
                    (a.link, a.point_in_link, b.link, b.point_in_link)
                })
                .collect(),
            trajectory: t.trajectory.clone(),
            gains: (c.stiffness, c.damping),
            gravity_compensation: c.gravity_compensation,
            period_s: c.period_s,
        }
    }
}

/// The device's URDF and hardware, the motors' rotor inertias folded into their bodies.
fn load_device(scenario: &Scenario, urdf: &str) -> Result<(PlanarModel, Hardware)> {
    let mut device = scenario.load_urdf("model.urdf", urdf)?;
    let path = scenario.resolve(urdf);
    let text = std::fs::read_to_string(&path).map_err(|source| crate::Error::Read {
        path: path.clone(),
        source,
    })?;
    let hardware = Hardware::read(&text, &path.display().to_string(), &device)?;
    for m in &hardware.motors {
        let child = device.joints[m.joint].child;
        device.links[child].inertia_kgm2 += m.rotor_inertia;
    }
    Ok((device, hardware))
}

fn check_controller(scenario: &Scenario, c: &ControllerSection) -> Result<()> {
    scenario.check_all(
        "controller",
        &[
            (
                "stiffness",
                c.stiffness,
                0.0..f64::INFINITY,
                "a stiffness >= 0",
            ),
            ("damping", c.damping, 0.0..f64::INFINITY, "a damping >= 0"),
            (
                "model_error",
                c.model_error,
                -0.9..10.0,
                "a relative error in (-0.9, 10)",
            ),
            (
                "admittance_mass_kg",
                c.admittance_mass_kg,
                1e-6..f64::INFINITY,
                "a mass > 0, kg",
            ),
            (
                "admittance_damping_ns_per_m",
                c.admittance_damping_ns_per_m,
                0.0..f64::INFINITY,
                "a damping >= 0, N s/m",
            ),
            (
                "forgetting",
                c.forgetting,
                0.0..1.0 + 1e-12,
                "a forgetting factor in [0, 1]",
            ),
            (
                "learning_gain_n_per_m",
                c.learning_gain_n_per_m,
                0.0..f64::INFINITY,
                "a gain >= 0, N/m",
            ),
        ],
    )?;
    if let Some(d) = &c.distribution {
        if d != "minimum_norm" {
            return Err(scenario.error_at(
                "controller.distribution",
                format!("controller.distribution = \"{d}\": expected \"minimum_norm\" (Pott's closed form)"),
            ));
        }
    }
    Ok(())
}

/// The actuated coordinates: the motors' joints (and, for cables, every joint they move).
fn actuated(device: &PlanarModel, hw: &Hardware) -> Vec<usize> {
    let mut a: Vec<usize> = hw.motors.iter().map(|m| m.joint).collect();
    let tree = TreeModel::new(device, [0.0, 0.0]);
    for c in &hw.cables {
        for f in [c.anchor, c.attachment] {
            for j in 0..device.ndofs() {
                if tree.supports(j, device.frames[f].link) && !a.contains(&j) {
                    a.push(j);
                }
            }
        }
    }
    a.sort_unstable();
    a
}

fn law(
    scenario: &Scenario,
    c: &ControllerSection,
    device: &PlanarModel,
    hw: &Hardware,
    loops: bool,
) -> Result<Law> {
    let actuated = actuated(device, hw);
    let names = |v: &[usize]| {
        v.iter()
            .map(|&j| device.joints[j].name.clone())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let task = |admittance, assist| -> Result<Law> {
        let frame = c.frame.as_deref().ok_or_else(|| {
            scenario.error_at(
                "controller.kind",
                format!(
                    "controller.kind = \"{}\" needs controller.frame, the frame it moves",
                    c.kind
                ),
            )
        })?;
        let f = device.frame_index(frame).ok_or_else(|| {
            scenario.error_at(
                "controller.frame",
                format!("controller.frame = \"{frame}\" is not a frame of the device"),
            )
        })?;
        if actuated.len() < 2 {
            return Err(scenario.error_at(
                "controller.kind",
                format!("a task-space controller moves 2 coordinates (x, z) but the device has {} actuated: {}", actuated.len(), names(&actuated)),
            ));
        }
        Ok(Law::Task {
            link: device.frames[f].link,
            point: device.frames[f].point_in_link,
            admittance,
            assist,
        })
    };
    match c.kind.as_str() {
        "joint_impedance" => {
            let joints: Vec<usize> = if c.joints.is_empty() {
                actuated.clone()
            } else {
                c.joints.iter().map(|n| {
                    device.joint_index(n).ok_or_else(|| scenario.error_at("controller.joints", format!("controller.joints: '{n}' is not a joint of the device; its joints: {}", names(&(0..device.ndofs()).collect::<Vec<_>>()))))
                }).collect::<Result<_>>()?
            };
            if joints.len() > actuated.len() || joints.iter().any(|j| !actuated.contains(j)) {
                return Err(scenario.error_at(
                    "controller.joints",
                    format!("controller.joints lists {} coordinates ({}) but the device actuates {}: {}", joints.len(), names(&joints), actuated.len(), names(&actuated)),
                ));
            }
            Ok(Law::Joint { joints, inverse_dynamics: c.inverse_dynamics })
        }
        "task_impedance" => task(None, None),
        "admittance" => {
            if !hw.load_cells.iter().any(|l| l.path == super::hardware::LoadPath::Brace) {
                return Err(scenario.error_at("controller.kind", "the admittance controller reads the brace's load cell: add <rehabsim:load_cell name=\"..\" brace=\"human\"/> to the URDF"));
            }
            task(Some((c.admittance_mass_kg, c.admittance_damping_ns_per_m, [0.0; 2], [0.0; 2])), None)
        }
        "assist_as_needed" => task(None, Some(Assist::new(c.forgetting, c.learning_gain_n_per_m))),
        other => Err(scenario.error_at(
            "controller.kind",
            format!("controller.kind = \"{other}\": expected joint_impedance, task_impedance, admittance or assist_as_needed{}", if loops { "" } else { "" }),
        )),
    }
}

fn need<T: Copy>(scenario: &Scenario, v: Option<T>, key: &str, kind: &str) -> Result<T> {
    v.ok_or_else(|| {
        scenario.error_at(
            &format!("trajectory.{key}"),
            format!("trajectory.kind = \"{kind}\" needs trajectory.{key}"),
        )
    })
}

fn trajectory(
    scenario: &Scenario,
    t: &TrajectorySection,
    law: &Law,
    device: &PlanarModel,
    q0: &[f64],
) -> Result<Trajectory> {
    let start: Vec<f64> = match law {
        Law::Joint { joints, .. } => joints.iter().map(|&j| q0[j]).collect(),
        Law::Task { link, point, .. } => TreeModel::new(device, [0.0, 0.0])
            .point(q0, *link, *point)
            .to_vec(),
    };
    let n = start.len();
    let per_joint = |v: &[f64], key: &str| -> Result<Vec<f64>> {
        if v.len() != n {
            return Err(scenario.error_at(
                &format!("trajectory.{key}"),
                format!(
                    "trajectory.{key} has {} values; the controller moves {n} coordinates",
                    v.len()
                ),
            ));
        }
        Ok(v.iter().map(|d| d.to_radians()).collect())
    };
    let task = matches!(law, Law::Task { .. });
    let joint_only = |kind: &str| -> Result<()> {
        if task {
            return Err(scenario.error_at("trajectory.kind", format!("trajectory.kind = \"{kind}\" is a joint-space trajectory; the task-space controller follows \"centre_out\" or \"hold\"")));
        }
        Ok(())
    };
    let move_hold = |kind: &str| -> Result<(f64, f64)> {
        let m = need(scenario, t.move_s, "move_s", kind)?;
        let h = t.hold_s.unwrap_or(0.0);
        scenario.check_range("trajectory.move_s", m, 1e-3..1e4, "a movement time > 0, s")?;
        scenario.check_range("trajectory.hold_s", h, 0.0..1e4, "a pause >= 0, s")?;
        Ok((m, h))
    };
    Ok(match t.kind.as_str() {
        "hold" => Trajectory::Hold(start),
        "centre_out" => {
            if !task {
                return Err(scenario.error_at("trajectory.kind", "trajectory.kind = \"centre_out\" is a task-space protocol: use a task_impedance, admittance or assist_as_needed controller"));
            }
            let (move_s, hold_s) = move_hold("centre_out")?;
            let radius = need(scenario, t.radius_m, "radius_m", "centre_out")?;
            scenario.check_range("trajectory.radius_m", radius, 1e-4..2.0, "a radius > 0, m")?;
            let targets = t.targets.unwrap_or(8);
            scenario.check_range("trajectory.targets", targets as f64, 1.0..361.0, "a number of targets >= 1")?;
            Trajectory::MinimumJerk { points: centre_out([start[0], start[1]], targets, radius), move_s, hold_s }
        }
        "minimum_jerk" => {
            joint_only("minimum_jerk")?;
            let (move_s, hold_s) = move_hold("minimum_jerk")?;
            let mut points = vec![start];
            for p in &t.points_deg {
                points.push(per_joint(p, "points_deg")?);
            }
            Trajectory::MinimumJerk { points, move_s, hold_s }
        }
        "sine" | "ramp" => {
            joint_only(&t.kind)?;
            let amplitude = per_joint(&t.amplitude_deg, "amplitude_deg")?;
            let period_s = need(scenario, t.period_s, "period_s", &t.kind)?;
            scenario.check_range("trajectory.period_s", period_s, 1e-3..1e6, "a time > 0, s")?;
            if t.kind == "sine" {
                Trajectory::Sine { start, amplitude, period_s }
            } else {
                Trajectory::Ramp { start, amplitude, rise_s: period_s }
            }
        }
        "csv" => {
            joint_only("csv")?;
            let Law::Joint { joints, .. } = law else { return Err(scenario.error("csv needs joints")) };
            let names: Vec<String> = joints.iter().map(|&j| device.joints[j].name.clone()).collect();
            table(scenario, t.file.as_deref(), &names)?
        }
        other => return Err(scenario.error_at("trajectory.kind", format!("trajectory.kind = \"{other}\": expected centre_out, minimum_jerk, sine, ramp, csv or hold"))),
    })
}

/// A CSV trajectory: `t_s` and `<joint>_deg` columns.
fn table(scenario: &Scenario, file: Option<&str>, joints: &[String]) -> Result<Trajectory> {
    let file = file.ok_or_else(|| {
        scenario.error_at(
            "trajectory.file",
            "trajectory.kind = \"csv\" needs trajectory.file",
        )
    })?;
    let path = scenario.resolve(file);
    let text = std::fs::read_to_string(&path).map_err(|source| crate::Error::Read {
        path: path.clone(),
        source,
    })?;
    let bad = |m: String| scenario.error_at("trajectory.file", format!("{}: {m}", path.display()));
    let mut lines = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::trim)
        .collect();
    let col = |n: &str| {
        header
            .iter()
            .position(|h| *h == n)
            .ok_or_else(|| bad(format!("no column '{n}'")))
    };
    let tc = col("t_s")?;
    let cols: Vec<usize> = joints
        .iter()
        .map(|j| col(&format!("{j}_deg")))
        .collect::<Result<_>>()?;
    let (mut t, mut x) = (Vec::new(), Vec::new());
    for (i, l) in lines.enumerate() {
        let v: Vec<f64> = l
            .split(',')
            .map(|s| s.trim().parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| bad(format!("row {}: not a number", i + 2)))?;
        let get = |c: usize| {
            v.get(c)
                .copied()
                .ok_or_else(|| bad(format!("row {}: too few columns", i + 2)))
        };
        let ti = get(tc)?;
        if t.last().is_some_and(|&p| ti <= p) {
            return Err(bad(format!("row {}: t_s must increase", i + 2)));
        }
        t.push(ti);
        x.push(
            cols.iter()
                .map(|&c| get(c).map(f64::to_radians))
                .collect::<Result<Vec<_>>>()?,
        );
    }
    if t.is_empty() {
        return Err(bad("no rows".into()));
    }
    Ok(Trajectory::Table { t, x })
}

/// A joint-space trajectory must stay within the joints' limits.
fn check_limits(
    scenario: &Scenario,
    t: &Trajectory,
    law: &Law,
    device: &PlanarModel,
) -> Result<()> {
    let Law::Joint { joints, .. } = law else {
        return Ok(());
    };
    let until = if t.duration_s() > 0.0 {
        t.duration_s()
    } else {
        scenario.meta.duration_s
    };
    for (i, r) in t.range(until).iter().enumerate() {
        let j = &device.joints[joints[i]];
        if let Some([lo, hi]) = j.limits {
            if r[0] < lo - 1e-9 || r[1] > hi + 1e-9 {
                let f = |x: f64| match j.kind {
                    JointKind::Revolute { .. } => format!("{:.2} deg", x.to_degrees()),
                    JointKind::Prismatic { .. } => format!("{:.4} m", x),
                };
                return Err(scenario.error_at("trajectory.kind", format!(
                    "the trajectory takes joint '{}' over [{}, {}], outside its URDF limits [{}, {}]",
                    j.name, f(r[0]), f(r[1]), f(lo), f(hi)
                )));
            }
        }
    }
    Ok(())
}

/// Cables only pull: n joints that only cables drive need at least n + 1 cables, whose moment
/// arms span them.
fn check_distribution(
    scenario: &Scenario,
    device: &PlanarModel,
    hw: &Hardware,
    model: &TreeModel,
    q0: &[f64],
) -> Result<()> {
    if hw.cables.is_empty() {
        return Ok(());
    }
    let motors: Vec<usize> = hw.motors.iter().map(|m| m.joint).collect();
    let driven: Vec<usize> = actuated(device, hw)
        .into_iter()
        .filter(|j| !motors.contains(j))
        .collect();
    if hw.cables.len() < driven.len() + 1 {
        let names: Vec<&str> = driven
            .iter()
            .map(|&j| device.joints[j].name.as_str())
            .collect();
        return Err(scenario.error_at(
            "controller.distribution",
            format!(
                "the tension distribution needs at least {} cables for the {} joints only cables drive ({}): cables only pull, so n joints need n + 1; the URDF has {}",
                driven.len() + 1, driven.len(), names.join(", "), hw.cables.len()
            ),
        ));
    }
    let _ = (model, q0);
    Ok(())
}

/// The device and the human's arm in one world, the brace between the held frame and the hand.
fn with_human(
    scenario: &Scenario,
    h: &HumanSection,
    device: &PlanarModel,
    _q0: &[f64],
) -> Result<(PlanarModel, Option<Human>)> {
    scenario.check_all(
        "human",
        &[
            (
                "brace_stiffness_n_per_m",
                h.brace_stiffness_n_per_m,
                1.0..1e7,
                "a stiffness > 0, N/m",
            ),
            (
                "brace_damping_ns_per_m",
                h.brace_damping_ns_per_m,
                0.0..1e5,
                "a damping >= 0, N s/m",
            ),
        ],
    )?;
    let arm = Arm::of_subject(sex(scenario, h)?, h.mass_kg, h.height_m)
        .map_err(|e| scenario.error_at("human.mass_kg", e.to_string()))?;
    let damping = h.joint_damping_nms_per_rad.unwrap_or(0.5);
    let text = arm.urdf("human_", h.shoulder_m, damping);
    let human_model = crate::model::urdf::load_str(&text, "human arm (src/human/arm.rs)")?;
    let model = PlanarModel::combine(&[device.clone(), human_model])?;
    let held = model.frame_index(&h.holds).ok_or_else(|| {
        scenario.error_at(
            "human.holds",
            format!("human.holds = \"{}\" is not a frame of the device", h.holds),
        )
    })?;
    let hand = model
        .frame_index("human_hand")
        .ok_or_else(|| scenario.error("the arm has no hand frame"))?;
    let shoulder_joint = model
        .joint_index("human_shoulder")
        .ok_or_else(|| scenario.error("the arm has no shoulder"))?;
    Ok((
        model,
        Some(Human {
            arm,
            brace: (held, hand),
            brace_gains: (h.brace_stiffness_n_per_m, h.brace_damping_ns_per_m),
            shoulder_joint,
        }),
    ))
}
