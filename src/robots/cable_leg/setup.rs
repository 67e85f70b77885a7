//! A cable-leg scenario loaded and checked: the model (immutable) and the run settings.

use super::config::{CableLegFile, Derivatives, Mode, ResistanceKind};
use super::controller::resistance::ResistanceLaw;
use super::controller::{CableLimits, ControllerSettings, DesiredDerivatives, Trajectory};
use super::dynamics::{paper_to_plane, CableGeometry, LegModel, LegParams, Segment};
use super::resistive::ResistiveParams;
use crate::cosim::noise::stream;
use crate::cosim::{self, tracking, Schedule};
use crate::error::{Error, Result};
use crate::human::patient::{LimbJoint, PatientModel};
use crate::model::{JointKind, PlanarModel};
use crate::scenario::Scenario;
use rand::Rng;

/// One cable: its frames in the model.
#[derive(Clone, Debug)]
pub struct CableRef {
    /// Name from the scenario.
    pub name: String,
    /// Frame index of the cuff.
    pub attachment: usize,
    /// Frame index of the anchor.
    pub anchor: usize,
}

/// A cable-leg scenario, loaded and checked: the model (immutable) and the run settings.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The scenario file as parsed.
    pub file: CableLegFile,
    /// The planar model from the URDF.
    pub model: PlanarModel,
    /// The true analytic model of the leg (from the URDF): the torque meters' inverse
    /// dynamics and the patient's reference use it.
    pub truth: LegModel,
    /// Joint indices of hip and knee in the model.
    pub joint_index: [usize; 2],
    /// Cables in scenario order (two on the thigh, then two on the shank).
    pub cables: Vec<CableRef>,
    /// Limits per cable.
    pub limits: [CableLimits; 4],
    /// Timing of the run.
    pub schedule: Schedule,
    /// Initial joint coordinates and rates (model order).
    pub q0: Vec<f64>,
    /// Initial joint rates.
    pub qd0: Vec<f64>,
    /// The body's natural resistive torques (App. A with the scenario's tolerance), if on.
    pub resistive: Option<ResistiveParams>,
    /// The resistance the robot imposes, in the active-resistive mode.
    pub resistance: Option<ResistanceLaw>,
    /// The patient layer's model of the person's hip and knee (`[patient]`), if it asks for
    /// anything.
    pub patient: Option<PatientModel>,
    /// Frame of the shank's distal end, for drawing, if the URDF has one.
    pub ankle_frame: Option<usize>,
    /// The scenario's faults and supervisor (`[[fault]]`, `[supervisor]`), if it has either.
    pub safety: Option<crate::safety::Plan>,
}

const TOL: f64 = 1e-9;

impl Setup {
    /// Loads the URDF and checks every setting.
    pub fn new(scenario: &Scenario) -> Result<Self> {
        let file: CableLegFile = scenario.parse()?;
        let model = scenario.load_urdf("model.urdf", &file.model.urdf)?;
        let c = &file.controller;
        let schedule =
            Schedule::from_scenario(scenario, &file.physics, c.period_s, "controller.period_s")?;
        check_controller(scenario, &file)?;
        let (hip, knee, thigh, shank) = leg_joints(&model)?;
        let (cables, limits) = cables(scenario, &file, &model, thigh, shank)?;
        let init = &file.initial;
        if let Some((i, l)) = limits
            .iter()
            .enumerate()
            .find(|(_, l)| init.cable_force_n < l.f_min_n || init.cable_force_n > l.f_max_n)
        {
            return Err(scenario.error_at("initial.cable_force_n", format!(
                "initial.cable_force_n = {} N is outside [f_min_n, f_max_n] = [{}, {}] of cable '{}'",
                init.cable_force_n, l.f_min_n, l.f_max_n, file.cables[i].name
            )));
        }
        let (q0, qd0) = cosim::initial::joint_state(
            &model,
            &init.joints,
            scenario,
            "initial",
            &["cable_force_n"],
        )?;
        check_patient(scenario, &file, schedule.dt_s)?;
        let resistance = resistance_law(scenario, &file)?;
        check_body_and_sensors(scenario, &file)?;
        let patient = patient_model(scenario, &file)?;
        tracking::check_window(
            scenario,
            "metrics.steady_state_from_s",
            file.metrics.steady_state_from_s,
            scenario.meta.duration_s,
        )?;
        let frames: Vec<(usize, usize)> = cables.iter().map(|c| (c.attachment, c.anchor)).collect();
        let truth = analytic_model(&model, &frames, file.physics.gravity_mps2)?;
        let ankle_frame = model
            .frame_index("ankle")
            .filter(|&f| model.frames[f].link == shank);
        let r = &file.resistive;
        let resistive = r.enabled.then(|| {
            let mut rng = cosim::noise::rng(file.scenario.seed, stream::BODY);
            let tol = r.estimate_tolerance;
            ResistiveParams::paper()
                .scaled(r.scale)
                .perturbed(|| tol * (2.0 * rng.random::<f64>() - 1.0))
        });
        let safety = super::safety::plan(scenario, &file, &trajectory(&file))?;
        Ok(Self {
            safety,
            file,
            model,
            truth,
            joint_index: [hip, knee],
            cables,
            limits,
            schedule,
            q0,
            qd0,
            resistive,
            resistance,
            patient,
            ankle_frame,
        })
    }

    /// The controller's settings from the scenario.
    pub fn controller_settings(&self) -> ControllerSettings {
        let c = &self.file.controller;
        ControllerSettings {
            period_s: c.period_s,
            md: c.md.get(),
            cd: c.cd.get(),
            kd: c.kd.get(),
            derivatives: match c.derivatives {
                Derivatives::ForwardDifference => DesiredDerivatives::ForwardDifference,
                Derivatives::Analytic => DesiredDerivatives::Analytic,
            },
            hold_compensation: c.hold_compensation,
            estimate_extrapolation: c.estimate_extrapolation,
            estimate_filter_s: c.estimate_filter_s,
            limits: self.limits,
        }
    }

    /// The desired path.
    pub fn trajectory(&self) -> Trajectory {
        trajectory(&self.file)
    }

    /// The controller's model estimate: the truth with the scenario's parameter error.
    pub fn estimate(&self) -> LegModel {
        let err = self.file.controller.model_parameter_error;
        if err == 0.0 {
            return self.truth.clone();
        }
        let mut rng = cosim::noise::rng(self.file.scenario.seed, stream::MODEL_ESTIMATE);
        self.truth
            .perturbed(|| err * (2.0 * rng.random::<f64>() - 1.0))
    }

    /// Initial tension of every cable, N.
    pub fn initial_forces(&self) -> [f64; 4] {
        [self.file.initial.cable_force_n; 4]
    }
}

/// The hip and knee joints and the thigh and shank bodies, checked to be the paper's chain.
fn leg_joints(model: &PlanarModel) -> Result<(usize, usize, usize, usize)> {
    let joint = |name: &str| -> Result<usize> {
        let j = model.joint_index(name).ok_or_else(|| Error::Urdf {
            file: model.source.clone(),
            message: format!("the cable leg needs a joint named '{name}'"),
        })?;
        match model.joints[j].kind {
            JointKind::Revolute { planar_sign } if planar_sign < 0.0 => Ok(j),
            _ => Err(Error::Urdf {
                file: model.source.clone(),
                message: format!(
                    "joint '{name}' must be revolute about +y (axis 0 1 0), the paper's positive θ"
                ),
            }),
        }
    };
    let hip = joint("hip")?;
    let knee = joint("knee")?;
    let thigh = model.joints[hip].child;
    let shank = model.joints[knee].child;
    if model.joints[hip].parent != 0 || model.joints[knee].parent != thigh {
        return Err(Error::Urdf {
            file: model.source.clone(),
            message: "expected the chain world -hip-> thigh -knee-> shank".into(),
        });
    }
    Ok((hip, knee, thigh, shank))
}

/// Impedance gains (per joint, each positive), the estimate's filter and model error.
fn check_controller(scenario: &Scenario, file: &CableLegFile) -> Result<()> {
    let c = &file.controller;
    let (md, cd, kd) = (c.md.get(), c.cd.get(), c.kd.get());
    let gain = "a positive diagonal entry";
    scenario.check_all(
        "controller",
        &[
            ("md", md[0], 1e-9..1e6, gain),
            ("md", md[1], 1e-9..1e6, gain),
            ("cd", cd[0], 1e-9..1e9, gain),
            ("cd", cd[1], 1e-9..1e9, gain),
            ("kd", kd[0], 1e-9..1e12, gain),
            ("kd", kd[1], 1e-9..1e12, gain),
            (
                "estimate_filter_s",
                c.estimate_filter_s,
                0.0..10.0,
                "a time constant (s)",
            ),
            (
                "model_parameter_error",
                c.model_parameter_error,
                0.0..0.5,
                "a fraction",
            ),
        ],
    )
}

/// `[patient]` and the path it follows.
fn check_patient(scenario: &Scenario, file: &CableLegFile, dt_s: f64) -> Result<()> {
    let p = &file.exercise;
    let fraction = "a fraction of the passive torque";
    let rate = "a positive torque rate (N·m/s)";
    let stiffness = "a stiffness (N·m/rad)";
    let damping = "a damping (N·m·s/rad)";
    let torque = "a positive torque (N·m)";
    scenario.check_all(
        "exercise",
        &[
            ("fraction_min", p.fraction_min, 0.0..1.0 + 1e-12, fraction),
            ("fraction_max", p.fraction_max, 0.0..1.0 + 1e-12, fraction),
            ("rate_max_nm_per_s", p.rate_max_nm_per_s[0], 1e-9..1e9, rate),
            ("rate_max_nm_per_s", p.rate_max_nm_per_s[1], 1e-9..1e9, rate),
            ("kp_nm_per_rad", p.kp_nm_per_rad[0], 0.0..1e6, stiffness),
            ("kp_nm_per_rad", p.kp_nm_per_rad[1], 0.0..1e6, stiffness),
            ("kd_nms_per_rad", p.kd_nms_per_rad[0], 0.0..1e5, damping),
            ("kd_nms_per_rad", p.kd_nms_per_rad[1], 0.0..1e5, damping),
            ("feel_delay_s", p.feel_delay_s, 0.0..2.0, "a delay (s)"),
            ("max_torque_nm", p.max_torque_nm[0], 1e-9..1e4, torque),
            ("max_torque_nm", p.max_torque_nm[1], 1e-9..1e4, torque),
        ],
    )?;
    if p.fraction_min > p.fraction_max {
        return Err(scenario.error_at(
            "exercise.fraction_max",
            format!(
                "exercise.fraction_min <= exercise.fraction_max must both lie in [0, 1], got {} and {}",
                p.fraction_min, p.fraction_max
            ),
        ));
    }
    if p.feel_delay_s > 0.0 && p.feel_delay_s < dt_s {
        return Err(scenario.error_at(
            "exercise.feel_delay_s",
            format!(
                "exercise.feel_delay_s = {} s is shorter than one physics step ({dt_s} s): 0 or at least a step",
                p.feel_delay_s
            ),
        ));
    }
    scenario.check_range(
        "trajectory.period_s",
        file.trajectory.period_s,
        1e-3..1e4,
        "a positive period (s)",
    )
}

/// `[resistance]`: present exactly in the active-resistive mode, with the parameter its kind
/// needs, positive.
fn resistance_law(scenario: &Scenario, file: &CableLegFile) -> Result<Option<ResistanceLaw>> {
    let resistive_mode = file.exercise.mode == Mode::ActiveResistive;
    let Some(r) = &file.resistance else {
        if resistive_mode {
            return Err(scenario.error_at(
                "exercise.mode",
                "exercise.mode = \"active_resistive\" needs a [resistance] section (kind = \"level\" with level_nm, or \"viscous\" with damping_nms_per_rad)",
            ));
        }
        return Ok(None);
    };
    if !resistive_mode {
        return Err(scenario.error_at(
            "resistance",
            "[resistance] is the active-resistive mode's: set exercise.mode = \"active_resistive\", or remove it",
        ));
    }
    let (key, value) = match r.kind {
        ResistanceKind::Level => ("level_nm", r.level_nm),
        ResistanceKind::Viscous => ("damping_nms_per_rad", r.damping_nms_per_rad),
    };
    let Some(value) = value else {
        return Err(scenario.error_at(
            "resistance.kind",
            format!("resistance.kind = \"{:?}\" needs resistance.{key}", r.kind).to_lowercase(),
        ));
    };
    let v = value.get();
    let what = match r.kind {
        ResistanceKind::Level => "a positive resistance torque (N·m)",
        ResistanceKind::Viscous => "a positive resistance damping (N·m·s/rad)",
    };
    scenario.check_all(
        "resistance",
        &[
            (key, v[0], 1e-9..1e4, what),
            (key, v[1], 1e-9..1e4, what),
            (
                "smoothing_deg_per_s",
                r.smoothing_deg_per_s,
                1e-3..1e3,
                "a speed (deg/s)",
            ),
        ],
    )?;
    Ok(Some(match r.kind {
        ResistanceKind::Level => ResistanceLaw::Level {
            level_nm: v,
            smoothing_radps: r.smoothing_deg_per_s.to_radians(),
        },
        ResistanceKind::Viscous => ResistanceLaw::Viscous {
            damping_nms_per_rad: v,
        },
    }))
}

/// The anatomical joints of the leg, in the plant's order: the hip (its flexion is −θ₁) and the
/// knee (its flexion is θ₂).
pub const PATIENT_JOINTS: [LimbJoint; 2] = [LimbJoint::Hip, LimbJoint::Knee];

/// `[patient]` on the leg: its subject, and no tissue modelled twice (Appendix A's torques are
/// the leg's passive tissue unless `[resistive] enabled = false`).
fn patient_model(scenario: &Scenario, file: &CableLegFile) -> Result<Option<PatientModel>> {
    file.subject.check(scenario)?;
    let p = &file.patient;
    for (key, joint) in [("hip", &p.hip), ("knee", &p.knee)] {
        if joint.as_ref().is_some_and(|j| j.passive) && file.resistive.enabled {
            return Err(scenario.error_at(
                &format!("patient.{key}.passive"),
                format!(
                    "patient.{key}.passive = true and [resistive] (Appendix A) both model the {key}'s passive tissue: set resistive.enabled = false, or leave the patient's passive moments out"
                ),
            ));
        }
    }
    PatientModel::resolve(
        scenario,
        p,
        "cable leg",
        &PATIENT_JOINTS,
        (&file.subject).into(),
    )
}

/// `[resistive]` (Appendix A) and `[sensors]`.
fn check_body_and_sensors(scenario: &Scenario, file: &CableLegFile) -> Result<()> {
    let r = &file.resistive;
    scenario.check_all(
        "resistive",
        &[
            ("scale", r.scale, 0.0..1e3, "a scale of Table A-1"),
            (
                "estimate_tolerance",
                r.estimate_tolerance,
                0.0..0.5,
                "a fraction",
            ),
        ],
    )?;
    let s = &file.sensors;
    let noise = "a noise level (standard deviation)";
    scenario.check_all(
        "sensors",
        &[
            ("angle_noise_rad", s.angle_noise_rad, 0.0..1.0, noise),
            ("rate_noise_radps", s.rate_noise_radps, 0.0..100.0, noise),
            ("torque_noise_nm", s.torque_noise_nm, 0.0..1e3, noise),
            (
                "cable_length_noise_m",
                s.cable_length_noise_m,
                0.0..0.1,
                noise,
            ),
        ],
    )
}

/// The four `[[cables]]`: frames on the right bodies, limits that make sense.
fn cables(
    scenario: &Scenario,
    file: &CableLegFile,
    model: &PlanarModel,
    thigh: usize,
    shank: usize,
) -> Result<(Vec<CableRef>, [CableLimits; 4])> {
    let bad_at = |key: &str, m: String| scenario.error_at(key, m);
    if file.cables.len() != 4 {
        return Err(bad_at(
            "cables",
            format!(
                "expected 4 [[cables]] (two on the thigh, then two on the shank), got {}",
                file.cables.len()
            ),
        ));
    }
    let mut cables = Vec::new();
    let mut limits = [CableLimits {
        f_min_n: 0.0,
        f_max_n: 0.0,
        df_max_n: 0.0,
    }; 4];
    for (i, cs) in file.cables.iter().enumerate() {
        let key = format!("cables[{i}] ('{}')", cs.name);
        let frame = |what: &str, name: &str| -> Result<usize> {
            model.frame_index(name).ok_or_else(|| {
                bad_at(
                    &format!("cables[{i}].{what}"),
                    format!(
                    "{key}.{what} = \"{name}\" is not a frame (a massless link on a fixed joint) in {}",
                    model.source
                ),
                )
            })
        };
        let attachment = frame("attachment", &cs.attachment)?;
        let anchor = frame("anchor", &cs.anchor)?;
        let want_body = if i < 2 { thigh } else { shank };
        if model.frames[attachment].link != want_body {
            return Err(bad_at(&format!("cables[{i}].attachment"), format!(
                "{key}.attachment = \"{}\" must be on link '{}' (cables 1-2 on the thigh, 3-4 on the shank)",
                cs.attachment, model.links[want_body].name
            )));
        }
        if model.frames[anchor].link != 0 {
            return Err(bad_at(
                &format!("cables[{i}].anchor"),
                format!(
                    "{key}.anchor = \"{}\" must be fixed to the world link '{}'",
                    cs.anchor, model.links[0].name
                ),
            ));
        }
        let (lo, hi, d) = (cs.f_min_n, cs.f_max_n, cs.df_max_n);
        let force = "a tension (N)";
        scenario.check_all(
            &format!("cables[{i}]"),
            &[
                ("f_min_n", lo, 0.0..1e5, force),
                ("f_max_n", hi, 0.0..1e5, force),
                (
                    "df_max_n",
                    d,
                    1e-9..1e5,
                    "a positive change of tension per control step (N)",
                ),
            ],
        )?;
        if lo > hi {
            return Err(bad_at(
                &format!("cables[{i}].f_min_n"),
                format!("{key}: f_min_n = {lo} N is greater than f_max_n = {hi} N"),
            ));
        }
        limits[i] = CableLimits {
            f_min_n: lo,
            f_max_n: hi,
            df_max_n: d,
        };
        cables.push(CableRef {
            name: cs.name.clone(),
            attachment,
            anchor,
        });
    }
    Ok((cables, limits))
}

/// Builds the paper's analytic model from a planar model with joints `hip` and `knee` and the
/// given cables as `(cuff frame, anchor frame)` indices, checking that the model has the paper's
/// shape (see [`super::dynamics`] for the axis mapping). `gravity` in m/s².
pub fn analytic_model(
    model: &PlanarModel,
    cables: &[(usize, usize)],
    gravity: f64,
) -> Result<LegModel> {
    let err = |m: String| Error::Urdf {
        file: model.source.clone(),
        message: m,
    };
    let find = |name: &str| {
        model
            .joint_index(name)
            .ok_or_else(|| err(format!("the cable leg needs a joint named '{name}'")))
    };
    let (hip, knee) = (find("hip")?, find("knee")?);
    // The analytic model's coordinates are (hip, knee) in the model's joint order.
    if model.ndofs() != 2 || hip != 0 || knee != 1 {
        return Err(err(format!(
            "the cable leg has exactly two moving joints, 'hip' then 'knee'; this model has {}: {}",
            model.ndofs(),
            model
                .joints
                .iter()
                .map(|j| j.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let hj = &model.joints[hip];
    let kj = &model.joints[knee];
    let (thigh, shank) = (&model.links[hj.child], &model.links[kj.child]);
    let on_axis = |what: &str, p: [f64; 2]| -> Result<f64> {
        if p[0].abs() > TOL || p[1] > 0.0 {
            return Err(err(format!(
                "{what} must lie on the segment axis, straight below its joint (x = 0, z <= 0), got x = {}, z = {}",
                p[0], p[1]
            )));
        }
        Ok(-p[1])
    };
    if hj.parent_from_joint.angle.abs() > TOL || kj.parent_from_joint.angle.abs() > TOL {
        return Err(err(
            "joints 'hip' and 'knee' must have no rpy rotation".into()
        ));
    }
    let l1 = on_axis("joint 'knee' origin", kj.parent_from_joint.translation)?;
    let c1 = on_axis(
        &format!("link '{}' centre of mass", thigh.name),
        thigh.com_in_link,
    )?;
    let c2 = on_axis(
        &format!("link '{}' centre of mass", shank.name),
        shank.com_in_link,
    )?;
    let spring = |j: &crate::model::Joint| j.spring.map(|s| s.stiffness).unwrap_or(0.0);
    for j in [hj, kj] {
        if j.spring.is_some_and(|s| s.reference.abs() > TOL) {
            return Err(err(format!(
                "joint '{}': the paper's springs rest at 0 (Eq. 4)",
                j.name
            )));
        }
    }
    let params = LegParams {
        mass_kg: [thigh.mass_kg, shank.mass_kg],
        thigh_length_m: l1,
        com_m: [c1, c2],
        inertia_kgm2: [thigh.inertia_kgm2, shank.inertia_kgm2],
        stiffness_nm_per_rad: [spring(hj), spring(kj)],
        damping_nms_per_rad: [hj.damping, kj.damping],
        gravity_mps2: gravity,
    };
    let hip_at = hj.parent_from_joint.translation;
    let geometry = cables
        .iter()
        .map(|&(attachment, anchor)| {
            let a = &model.frames[attachment];
            let [x, z] = a.point_in_link;
            let anchor = model.frames[anchor].point_in_link;
            CableGeometry {
                segment: if a.link == hj.child {
                    Segment::Thigh
                } else {
                    Segment::Shank
                },
                d_m: -z,
                w_m: -x,
                anchor_m: paper_to_plane([anchor[0] - hip_at[0], anchor[1] - hip_at[1]]),
            }
        })
        .collect();
    Ok(LegModel {
        params,
        cables: geometry,
    })
}

/// The desired path (35) of a file.
fn trajectory(file: &CableLegFile) -> Trajectory {
    let t = &file.trajectory;
    Trajectory {
        amplitude_rad: [
            t.hip_amplitude_deg.to_radians(),
            t.knee_amplitude_deg.to_radians(),
        ],
        omega_radps: 2.0 * std::f64::consts::PI / t.period_s,
    }
}
