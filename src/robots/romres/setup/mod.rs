//! A ROMRES scenario loaded and checked: the model from the URDF, the geometry it implies, the
//! settings of the plant and of the controller.
//!
//! [`Setup::new`] reads as the list of what it builds: the schedule, the model's joints and
//! frames ([`Parts::find`]), the elevators' travel, the geometry, the checks of each section
//! (`checks`: every number through [`Scenario::check_range`], so that every error reads
//! alike: the key, what it must be with its unit, the range, the value), the controller's
//! settings, and the assembly.

mod checks;
pub mod limb;
pub mod placement;

use super::config::{Active, ModelSection, RomresFile};
use super::controller::machine::MachineSettings;
use super::controller::ControllerSettings;
use super::geometry::Geometry;
use super::identify;
use crate::cosim::Schedule;
use crate::error::{Error, Result};
use crate::model::{JointKind, PlanarModel};
use crate::scenario::Scenario;
use checks::{
    check_cables, check_controller, check_elevators, check_exercise, check_initial, check_metrics,
    check_reach, check_scripted, check_sensors, check_step,
};

/// How far outside the exercise's range the limb may go before the state machine's
/// assist-disabled state brings it back, deg.
pub const RANGE_TOLERANCE_DEG: f64 = 2.0;

/// Indices of what the plant and the recorder address in the model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parts {
    /// The limb joint.
    pub limb: usize,
    /// The elevator joints.
    pub elevator: [usize; 2],
    /// The pulley joints.
    pub pulley: [usize; 2],
    /// The splint frame.
    pub splint: usize,
    /// The pulley centre frames.
    pub pulley_centre: [usize; 2],
}

/// A prepared ROMRES scenario.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The file as parsed.
    pub file: RomresFile,
    /// The model.
    pub model: PlanarModel,
    /// What the plant addresses.
    pub parts: Parts,
    /// The geometry the URDF and `[model]` describe.
    pub geometry: Geometry,
    /// Timing, with a trace sample every `[record] sample_period_s`.
    pub schedule: Schedule,
    /// Mass each elevator drive carries (carriage and pulley), kg.
    pub elevator_mass_kg: [f64; 2],
    /// The elevators' travel from the URDF's limits, m.
    pub travel_m: [[f64; 2]; 2],
    /// The pulley angle offsets of Table B.1's convention (see [`identify::Fit`]), rad.
    pub psi_offset_rad: [f64; 2],
    /// The controller's settings.
    pub controller: ControllerSettings,
    /// `[limb]`'s limb, posture and towers (absent: the URDF holds the limb).
    pub limb: Option<limb::LimbSetup>,
    /// Gravity in the rig's frame, m/s²: down, or up where the posture turns the rig over.
    pub gravity_mps2: [f64; 2],
    /// The patient layer's model of `[limb]`'s joint (`[patient]`), if it asks for anything.
    pub patient: Option<crate::human::patient::PatientModel>,
    /// The scenario's faults and supervisor (`[[fault]]`, `[supervisor]`), if it has either.
    pub safety: Option<crate::safety::Plan>,
}

impl Setup {
    /// Loads and checks a ROMRES scenario.
    pub fn new(scenario: &Scenario) -> Result<Self> {
        let file: RomresFile = scenario.parse()?;
        let (mut model, mut limb) = match &file.limb {
            Some(sec) => {
                let (model, limb) = limb::resolve(scenario, &file, sec)?;
                (model, Some(limb))
            }
            None if file.subject.is_some() => {
                return Err(scenario.error_at(
                    "subject",
                    "[subject] is whose limb [limb] writes, and there is no [limb]",
                ))
            }
            None => (scenario.load_urdf("model.urdf", &file.model.urdf)?, None),
        };
        let schedule = Schedule::from_scenario(
            scenario,
            &file.physics,
            file.controller.period_s,
            "controller.period_s",
        )?
        .sampled_every(
            scenario,
            "record.sample_period_s",
            file.record.sample_period_s,
        )?;
        let parts = Parts::find(&model)?;
        let travel_m = travel(&model, &parts)?;
        if let Some(l) = limb.as_mut() {
            limb::place(scenario, &file, &mut model, parts.elevator, travel_m, l)?;
        }
        let geometry = geometry(scenario, &file.model, &model, &parts)?;
        check_exercise(scenario, &file.exercise, &model, &parts)?;
        check_reach(scenario, &file.exercise, &model, &geometry, &travel_m)?;
        check_controller(scenario, &file.controller, &file.exercise)?;
        check_elevators(scenario, &file.elevators, &schedule)?;
        check_cables(scenario, &file.cables)?;
        check_sensors(scenario, &file.sensors)?;
        check_initial(scenario, &file.initial, &model, &parts)?;
        check_scripted(scenario, &file.scripted)?;
        check_metrics(scenario, &file.metrics)?;
        if let Some(step) = &file.step {
            check_step(scenario, step)?;
        }
        let patient = limb::patient_model(scenario, &file, limb.as_ref())?;
        let controller = controller_settings(&file, geometry, travel_m);
        let g = file.physics.gravity_mps2;
        let safety = super::safety::plan(scenario, &file)?;
        Ok(Self {
            safety,
            gravity_mps2: limb.as_ref().map_or([0.0, -g], |l| l.gravity_mps2(g)),
            limb,
            patient,
            elevator_mass_kg: elevator_masses(&model, &parts),
            psi_offset_rad: identify::fit().psi_offset_rad,
            schedule,
            parts,
            travel_m,
            geometry,
            controller,
            model,
            file,
        })
    }

    /// The initial joint state: the limb at `[initial] limb_deg`, each elevator at the height
    /// that makes its cable perpendicular (within its travel), each pulley at Table B.1's angle
    /// for that geometry.
    pub fn initial_state(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.model.ndofs();
        let mut q = vec![0.0; n];
        let theta = self.file.initial.limb_deg.to_radians();
        let p = &self.parts;
        q[p.limb] = theta;
        for i in 0..2 {
            let [lo, hi] = self.travel_m[i];
            let h = self.geometry.perpendicular_height(i, theta).clamp(lo, hi);
            q[p.elevator[i]] = h;
            let l = self.geometry.cable_length(i, theta, h);
            let r = self.geometry.pulley_radius_m[i];
            q[p.pulley[i]] = if i == 0 {
                self.psi_offset_rad[0] - l / r
            } else {
                l / r - self.psi_offset_rad[1]
            };
        }
        (q, vec![0.0; n])
    }
}

/// An error about the URDF.
fn urdf_error(model: &PlanarModel, message: String) -> Error {
    Error::Urdf {
        file: model.source.clone(),
        message,
    }
}

/// What a joint must be for ROMRES.
fn joint(model: &PlanarModel, name: &str, want: &str) -> Result<usize> {
    let j = model.joint_index(name).ok_or_else(|| {
        urdf_error(
            model,
            format!("ROMRES needs a joint named '{name}' ({want})"),
        )
    })?;
    let ok = match (want, model.joints[j].kind) {
        ("revolute, axis 0 -1 0", JointKind::Revolute { planar_sign }) => planar_sign > 0.0,
        ("revolute, axis 0 1 0", JointKind::Revolute { planar_sign }) => planar_sign < 0.0,
        ("prismatic, axis 0 0 1", JointKind::Prismatic { axis }) => {
            axis[0].abs() < 1e-9 && (axis[1] - 1.0).abs() < 1e-9
        }
        _ => false,
    };
    if !ok {
        return Err(urdf_error(model, format!("joint '{name}' must be {want}")));
    }
    Ok(j)
}

/// A frame (a massless link on a fixed joint) ROMRES needs.
fn frame(model: &PlanarModel, name: &str) -> Result<usize> {
    model.frame_index(name).ok_or_else(|| {
        urdf_error(
            model,
            format!("ROMRES needs a frame (a massless link on a fixed joint) named '{name}'"),
        )
    })
}

impl Parts {
    /// The model's joints and frames, and how they hang together: the limb and both elevators
    /// on a fixed root (the bed; a written limb hangs from a root of its own at the origin),
    /// the limb's joint at the origin, each pulley on its elevator's carriage with its centre
    /// frame on it, the splint along the limb's x axis.
    pub fn find(model: &PlanarModel) -> Result<Self> {
        let limb = joint(model, "limb", "revolute, axis 0 -1 0")?;
        let elevator = [
            joint(model, "elevator1", "prismatic, axis 0 0 1")?,
            joint(model, "elevator2", "prismatic, axis 0 0 1")?,
        ];
        // ψ₁ turns clockwise, winding cable 1 in; ψ₂ counter-clockwise, paying cable 2 out
        // (both cables leave their pulleys counter-clockwise): both grow as the limb flexes,
        // as in Table B.1.
        let pulley = [
            joint(model, "pulley1", "revolute, axis 0 1 0")?,
            joint(model, "pulley2", "revolute, axis 0 -1 0")?,
        ];
        let splint = frame(model, "splint")?;
        let pulley_centre = [
            frame(model, "pulley1_centre")?,
            frame(model, "pulley2_centre")?,
        ];
        let bad = |m: &str| Err(urdf_error(model, m.to_string()));
        let on_root = |j: usize| model.links[model.joints[j].parent].parent_joint.is_none();
        if !on_root(limb) || elevator.iter().any(|&e| !on_root(e)) {
            return bad("the limb and both elevators must hang from the root link (the bed)");
        }
        for i in 0..2 {
            if model.joints[pulley[i]].parent != model.joints[elevator[i]].child {
                return bad(&format!(
                    "joint 'pulley{}' must sit on the carriage of 'elevator{}'",
                    i + 1,
                    i + 1
                ));
            }
            if model.frames[pulley_centre[i]].link != model.joints[pulley[i]].child {
                return bad(&format!(
                    "frame 'pulley{}_centre' must be on the pulley",
                    i + 1
                ));
            }
        }
        let s = model.frames[splint].point_in_link;
        if model.frames[splint].link != model.joints[limb].child || s[1].abs() > 1e-9 || s[0] <= 0.0
        {
            return bad("frame 'splint' must be on the limb, along its x axis (xyz = \"L 0 0\")");
        }
        if model.joints[limb].parent_from_joint.translation != [0.0, 0.0] {
            return bad("joint 'limb' must be at the origin");
        }
        Ok(Self {
            limb,
            elevator,
            pulley,
            splint,
            pulley_centre,
        })
    }
}

/// Each elevator's travel, from its joint's `<limit>`, m.
fn travel(model: &PlanarModel, parts: &Parts) -> Result<[[f64; 2]; 2]> {
    let mut travel = [[0.0; 2]; 2];
    for i in 0..2 {
        travel[i] = model.joints[parts.elevator[i]].limits.ok_or_else(|| {
            urdf_error(
                model,
                format!(
                    "joint 'elevator{}' needs a <limit>: the elevator's travel",
                    i + 1
                ),
            )
        })?;
    }
    Ok(travel)
}

/// The mass each elevator drive carries: its carriage and its pulley, kg.
fn elevator_masses(model: &PlanarModel, parts: &Parts) -> [f64; 2] {
    std::array::from_fn(|i| {
        model.links[model.joints[parts.elevator[i]].child].mass_kg
            + model.links[model.joints[parts.pulley[i]].child].mass_kg
    })
}

/// The geometry: L from the splint, X and Z from the elevators' origins, each elevator's zero
/// from its origin's height, the winding radii from `[model]`.
fn geometry(
    scenario: &Scenario,
    section: &ModelSection,
    model: &PlanarModel,
    parts: &Parts,
) -> Result<Geometry> {
    let radius = section.pulley_radius_m;
    checks::check_radii(scenario, &radius)?;
    let origin = |j: usize| model.joints[j].parent_from_joint.translation;
    let (o1, o2) = (origin(parts.elevator[0]), origin(parts.elevator[1]));
    Ok(Geometry {
        limb_length_m: model.frames[parts.splint].point_in_link[0],
        pulley_spacing_m: o2[0] - o1[0],
        z_m: o2[0],
        zero_above_joint_m: [o1[1], o2[1]],
        pulley_radius_m: radius,
    })
}

/// The state machine's settings and the controller's, in SI units.
fn controller_settings(
    file: &RomresFile,
    geometry: Geometry,
    travel_m: [[f64; 2]; 2],
) -> ControllerSettings {
    let (ex, c, el) = (&file.exercise, &file.controller, &file.elevators);
    let speed = |v: Option<f64>| v.unwrap_or(ex.speed_deg_per_s).to_radians();
    let machine = MachineSettings {
        theta_min: ex.theta_min_deg.to_radians(),
        theta_max: ex.theta_max_deg.to_radians(),
        f_aa_n: c.f_aa_n,
        f_sa_n: c.f_sa_n,
        speed_radps: ex.speed_deg_per_s.to_radians(),
        calibration_speed_radps: speed(ex.calibration_speed_deg_per_s),
        impulse_period_s: ex.impulse_period_s,
        impulse_duration_s: ex.impulse_duration_s,
        impulse_speed_radps: speed(ex.impulse_speed_deg_per_s),
        spasticity_speed_radps: speed(ex.spasticity_speed_deg_per_s),
        assist_speed_radps: speed(ex.assist_speed_deg_per_s),
        resists: ex.active == Active::Resisted,
        release: c.release_fraction,
        range_tolerance: RANGE_TOLERANCE_DEG.to_radians(),
    };
    // The resistance at the limb joint, and at the pulleys: K_d = K_θ r̄²/L² (see the
    // controller's module docs).
    let joint = [
        ex.resistance_stiffness_nm_per_rad.unwrap_or(0.0),
        ex.resistance_damping_nms_per_rad.unwrap_or(0.0),
    ];
    let l = geometry.limb_length_m;
    let to_pulley = geometry.pulley_radius_m[0] * geometry.pulley_radius_m[1] / (l * l);
    ControllerSettings {
        period_s: c.period_s,
        resisted: joint.map(|x| x * to_pulley),
        resistance_joint: joint,
        geometry,
        machine,
        md: c.md_kgm2,
        inertia_kgm2: c.pulley_inertia_kgm2,
        high: [c.k_high_nm_per_rad, c.d_high_nms_per_rad],
        low: [c.k_low_nm_per_rad, c.d_low_nms_per_rad],
        observer: c.disturbance_observer,
        observer_cutoff_hz: c.observer_cutoff_hz,
        tension_ref_n: c.tension_ref_n,
        tension_pd: [c.tension_kp, c.tension_kd],
        elevator_pd: [el.cp_per_s, el.cd],
        travel_m,
        elevator_rate_max_mps: el.rate_max_mps,
        elevator_angle_filter_s: el.angle_filter_s,
        max_torque_nm: c.max_torque_nm,
        calibration_until_s: c.calibration_s,
        table_bin_rad: c.table_bin_deg.to_radians(),
        force_filter_s: c.force_filter_s,
        load_cell_filter_s: c.load_cell_filter_s,
        step: file.step.as_ref().map(|st| [st.step_rad, st.at_s]),
    }
}
