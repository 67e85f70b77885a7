//! The controller's law from `[controller]`: its keys checked, the actuated coordinates, the
//! joint- or task-space law and its checks against the device.

use crate::analytic::tree::TreeModel;
use crate::error::Result;
use crate::model::PlanarModel;
use crate::robots::device::config::ControllerSection;
use crate::robots::device::controller::{Assist, Distribution, Law};
use crate::robots::device::hardware::Hardware;
use crate::scenario::Scenario;

/// `[controller]`'s numbers checked, and its tension distribution.
pub(super) fn check_controller(scenario: &Scenario, c: &ControllerSection) -> Result<Distribution> {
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
    match c.distribution.as_deref().unwrap_or("minimum_norm") {
        "minimum_norm" => Ok(Distribution::MinimumNorm),
        "closed_form" => Ok(Distribution::ClosedForm),
        d => Err(scenario.error_at(
            "controller.distribution",
            format!(
                "controller.distribution = \"{d}\": expected \"minimum_norm\" (least tensions) or \"closed_form\" (Pott's, mid-range)"
            ),
        )),
    }
}

/// The actuated coordinates: the motors' joints (and, for cables, every joint they move).
pub(super) fn actuated(device: &PlanarModel, hw: &Hardware) -> Vec<usize> {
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

fn joint_names(device: &PlanarModel, v: &[usize]) -> String {
    v.iter()
        .map(|&j| device.joints[j].name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// A task-space law at `[controller] frame`, with an admittance or an assist.
fn task_law(
    scenario: &Scenario,
    c: &ControllerSection,
    device: &PlanarModel,
    actuated: &[usize],
    admittance: Option<(f64, f64, [f64; 2], [f64; 2])>,
    assist: Option<Assist>,
) -> Result<Law> {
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
            format!(
                "a task-space controller moves 2 coordinates (x, z) but the device has {} actuated: {}",
                actuated.len(),
                joint_names(device, actuated)
            ),
        ));
    }
    Ok(Law::Task {
        link: device.frames[f].link,
        point: device.frames[f].point_in_link,
        admittance,
        assist,
    })
}

/// A joint-space law on `[controller] joints` (default: every actuated joint).
fn joint_law(
    scenario: &Scenario,
    c: &ControllerSection,
    device: &PlanarModel,
    actuated: &[usize],
) -> Result<Law> {
    let all: Vec<usize> = (0..device.ndofs()).collect();
    let joints: Vec<usize> = if c.joints.is_empty() {
        actuated.to_vec()
    } else {
        c.joints
            .iter()
            .map(|n| {
                device.joint_index(n).ok_or_else(|| {
                    scenario.error_at(
                        "controller.joints",
                        format!(
                            "controller.joints: '{n}' is not a joint of the device; its joints: {}",
                            joint_names(device, &all)
                        ),
                    )
                })
            })
            .collect::<Result<_>>()?
    };
    if joints.len() > actuated.len() || joints.iter().any(|j| !actuated.contains(j)) {
        return Err(scenario.error_at(
            "controller.joints",
            format!(
                "controller.joints lists {} coordinates ({}) but the device actuates {}: {}",
                joints.len(),
                joint_names(device, &joints),
                actuated.len(),
                joint_names(device, actuated)
            ),
        ));
    }
    Ok(Law::Joint {
        joints,
        inverse_dynamics: c.inverse_dynamics,
    })
}

pub(super) fn law(
    scenario: &Scenario,
    c: &ControllerSection,
    device: &PlanarModel,
    hw: &Hardware,
) -> Result<Law> {
    let actuated = actuated(device, hw);
    match c.kind.as_str() {
        "joint_impedance" => joint_law(scenario, c, device, &actuated),
        "task_impedance" => task_law(scenario, c, device, &actuated, None, None),
        "admittance" => {
            if !hw
                .load_cells
                .iter()
                .any(|l| l.path == crate::robots::device::hardware::LoadPath::Brace)
            {
                return Err(scenario.error_at(
                    "controller.kind",
                    "the admittance controller reads the brace's load cell: add <rehabsim:load_cell name=\"..\" brace=\"human\"/> to the URDF",
                ));
            }
            let a = (c.admittance_mass_kg, c.admittance_damping_ns_per_m, [0.0; 2], [0.0; 2]);
            task_law(scenario, c, device, &actuated, Some(a), None)
        }
        "assist_as_needed" => {
            let a = Assist::new(c.forgetting, c.learning_gain_n_per_m);
            task_law(scenario, c, device, &actuated, None, Some(a))
        }
        other => Err(scenario.error_at(
            "controller.kind",
            format!(
                "controller.kind = \"{other}\": expected joint_impedance, task_impedance, admittance or assist_as_needed"
            ),
        )),
    }
}
