//! A device scenario checked and assembled: the URDF with its hardware, the human arm combined
//! beside it, the controller of the library with its model, the trajectory, the initial state.

mod law;
mod plan;

use crate::analytic::loops::Projection;
use crate::analytic::tree::TreeModel;
use crate::cosim::Schedule;
use crate::error::Result;
use crate::human::anthropometry::Sex;
use crate::human::arm::Arm;
use crate::model::PlanarModel;
use crate::robots::device::config::{DeviceFile, HumanSection};
use crate::robots::device::controller::{DeviceController, Distribution, Law};
use crate::robots::device::hardware::Hardware;
use crate::robots::device::trajectory::Trajectory;
use crate::scenario::Scenario;
use law::{actuated, check_controller, law};
use plan::{check_limits, trajectory};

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
    /// The cables' tension distribution.
    pub distribution: Distribution,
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
        let distribution = check_controller(scenario, c)?;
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
        let law = law(scenario, c, &device, &hardware)?;
        let trajectory = trajectory(scenario, &file.trajectory, &law, &device, &q0)?;
        check_limits(scenario, &trajectory, &law, &device)?;
        check_distribution(scenario, &device, &hardware)?;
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
                distribution,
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
            reference_tension: self
                .hardware
                .cables
                .iter()
                .map(|k| t.distribution.reference(k.f_min, k.f_max))
                .collect(),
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

/// Cables only pull: n joints that only cables drive need at least n + 1 cables.
fn check_distribution(scenario: &Scenario, device: &PlanarModel, hw: &Hardware) -> Result<()> {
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
            "model.urdf",
            format!(
                "the tension distribution needs at least {} cables for the {} joints only cables drive ({}): cables only pull, so n joints need n + 1; {} has {}",
                driven.len() + 1,
                driven.len(),
                names.join(", "),
                device.source,
                hw.cables.len()
            ),
        ));
    }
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
