//! The six-bar's scenario file, checked, with the model and the linkage it describes.

use super::model::Linkage;
use super::synthesis::Gait;
use crate::cosim::Schedule;
use crate::error::Result;
use crate::model::PlanarModel;
use crate::scenario::Scenario;
use serde::Deserialize;
use std::collections::BTreeMap;

crate::scenario_file! {
    /// A six-bar run scenario.
    pub struct SixbarFile {
        /// `[model]`.
        pub model: ModelSection,
        /// `[motor]`.
        #[serde(default)]
        pub motor: MotorSection,
        /// `[controller]`.
        pub controller: ControllerSection,
        /// `[sensors]`.
        #[serde(default)]
        pub sensors: SensorSection,
        /// `[initial]`.
        #[serde(default)]
        pub initial: InitialSection,
        /// `[metrics]`.
        #[serde(default)]
        pub metrics: MetricsSection,
        /// `[subject]`: a person strapped in (absent: the linkage alone).
        #[serde(default)]
        pub subject: Option<super::human::SubjectSection>,
        /// `[human]`: what the subject does (needs `[subject]`).
        #[serde(default)]
        pub human: Option<super::human::HumanSection>,
        /// `[braces]`: the straps and load cells (needs `[subject]`).
        #[serde(default)]
        pub braces: Option<super::human::BracesSection>,
        /// `[estimator]`: the human-torque estimator the stiffness controller uses.
        #[serde(default)]
        pub estimator: Option<super::estimator::EstimatorSection>,
        /// `[reference]`: published figures by metric key.
        #[serde(default)]
        pub reference: BTreeMap<String, f64>,
    }
}

pub use crate::scenario::ModelSection;

/// `[motor]`: the crank motor at A, a torque source.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotorSection {
    /// Saturation, N·m (the paper's peak, 120).
    pub peak_torque_nm: f64,
}

impl Default for MotorSection {
    fn default() -> Self {
        MotorSection {
            peak_torque_nm: 120.0,
        }
    }
}

/// How the crank is driven.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// The crank-speed controller: the model's torque for the constant-speed reference plus a
    /// PD on the crank's error from it.
    Speed,
    /// A constant torque (`torque_nm`), open loop.
    ConstantTorque,
    /// Stiffness control (section 2.4, Fig. 3): T_rob for the reference, plus the estimated
    /// human torque fed forward, plus a stiffness (and damping) on the crank's error from the
    /// constant-speed reference whose assistance follows how much the human leans on the
    /// robot (see [`StiffnessSection`]).
    Stiffness,
}

/// `[controller.stiffness]`: the stiffness schedule of `mode = "stiffness"`.
///
/// The estimator's output τ̂_h is Eq. 12's target, τ_motor − τ_r: the torque the motor spends
/// on the human. A relaxed leg must be carried, so |τ̂_h| is large; a walking human carries
/// their own leg and |τ̂_h| falls towards 0. The assistance a = clamp(⟨|τ̂_h|⟩ / carry, 0, 1),
/// ⟨·⟩ a first-order average over about a gait cycle, sets the stiffness
/// K = K_min + (K_max − K_min)·a: the robot gives way as the human's own effort rises and holds
/// the leg on its path when the human is passive.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StiffnessSection {
    /// Stiffness with the human passive (a = 1), N·m/rad.
    pub k_max_nm_per_rad: f64,
    /// Stiffness with the human carrying the leg (a = 0), N·m/rad.
    pub k_min_nm_per_rad: f64,
    /// ⟨|τ̂_h|⟩ at which the assistance is full, N·m.
    pub carry_torque_nm: f64,
    /// Time constant of ⟨|τ̂_h|⟩, s.
    pub average_s: f64,
    /// Time constant of the low-pass on τ̂_h before it is fed forward, s.
    pub human_filter_s: f64,
    /// Feed τ̂_h forward (Fig. 3 adds it to T_rob).
    pub human_feedforward: bool,
}

impl Default for StiffnessSection {
    fn default() -> Self {
        StiffnessSection {
            k_max_nm_per_rad: 400.0,
            k_min_nm_per_rad: 20.0,
            carry_torque_nm: 1.5,
            average_s: 1.0,
            human_filter_s: 0.02,
            human_feedforward: true,
        }
    }
}

/// `[controller]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// `speed` or `constant_torque`.
    pub mode: Mode,
    /// Control period, s (a whole number of physics steps).
    pub period_s: f64,
    /// Crank speed once ramped up, rad/s (the paper: about 3, a stride of 0.47 Hz).
    #[serde(default = "default_speed")]
    pub speed_radps: f64,
    /// Time the reference takes to reach its speed from rest, s.
    #[serde(default = "default_ramp")]
    pub ramp_s: f64,
    /// Stiffness on the crank's position error, N·m/rad.
    #[serde(default)]
    pub kp_nm_per_rad: f64,
    /// Damping on its speed error, N·m·s/rad.
    #[serde(default)]
    pub kd_nms_per_rad: f64,
    /// Add the 1-DOF model's torque for the reference (T_rob) to the PD.
    #[serde(default = "crate::scenario::yes")]
    pub feedforward: bool,
    /// The torque of `constant_torque`, N·m.
    #[serde(default)]
    pub torque_nm: f64,
    /// The stiffness schedule of `stiffness`.
    #[serde(default)]
    pub stiffness: StiffnessSection,
}

fn default_speed() -> f64 {
    2.95
}
fn default_ramp() -> f64 {
    1.0
}

/// `[sensors]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSection {
    /// The crank encoder's counts per turn.
    pub encoder_counts_per_turn: f64,
    /// Time constant of the crank speed's filter (the encoder differenced), s.
    pub speed_filter_s: f64,
}

impl Default for SensorSection {
    fn default() -> Self {
        SensorSection {
            encoder_counts_per_turn: 131_072.0,
            speed_filter_s: 0.005,
        }
    }
}

/// `[initial]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialSection {
    /// Where in the gait cycle the linkage starts, % (0: heel strike); the pose comes from
    /// the position analysis.
    pub gait_pct: f64,
    /// The crank's initial speed, rad/s.
    pub crank_speed_radps: f64,
}

impl Default for InitialSection {
    fn default() -> Self {
        InitialSection {
            gait_pct: 0.0,
            crank_speed_radps: 0.0,
        }
    }
}

/// `[metrics]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsSection {
    /// Gait cycles (crank turns) left out at the start before the steady-state figures.
    pub skip_cycles: f64,
    /// Time between recorded samples, s.
    pub sample_period_s: f64,
}

impl Default for MetricsSection {
    fn default() -> Self {
        MetricsSection {
            skip_cycles: 1.0,
            sample_period_s: 0.01,
        }
    }
}

/// A checked six-bar scenario.
pub struct Setup {
    /// The file.
    pub file: SixbarFile,
    /// The planar model (the URDF's tree and loops).
    pub model: PlanarModel,
    /// The linkage read from it: the truth's geometry and masses (the controller's estimate
    /// is its own copy of the same, as a nominal model).
    pub linkage: Linkage,
    /// Timing.
    pub schedule: Schedule,
    /// The normative gait the link angles are judged against.
    pub gait: Gait,
    /// The human strapped in, if there is one.
    pub human: Option<super::human::Human>,
    /// The human-torque estimator, if the controller uses one.
    pub estimator: Option<super::estimator::Estimator>,
    /// Every joint's start, positions and rates.
    initial: (Vec<f64>, Vec<f64>),
}

/// The largest loop gap the initial pose may leave (m).
pub const ASSEMBLY_TOLERANCE_M: f64 = 1e-6;

impl Setup {
    /// Reads and checks a scenario.
    pub fn new(scenario: &Scenario) -> Result<Setup> {
        let file: SixbarFile = scenario.parse()?;
        let mut model = scenario.load_urdf("model.urdf", &file.model.urdf)?;
        let linkage = Linkage::from_model(&model, file.physics.gravity_mps2).map_err(|e| {
            scenario.error_at(
                "model.urdf",
                format!("model.urdf = \"{}\": {e}", file.model.urdf),
            )
        })?;
        let c = &file.controller;
        let schedule =
            Schedule::from_scenario(scenario, &file.physics, c.period_s, "controller.period_s")?;
        scenario.check_range(
            "motor.peak_torque_nm",
            file.motor.peak_torque_nm,
            1e-6..1e4,
            "a positive torque (N·m)",
        )?;
        scenario.check_range(
            "controller.speed_radps",
            c.speed_radps,
            0.0..50.0,
            "a crank speed (rad/s)",
        )?;
        scenario.check_range("controller.ramp_s", c.ramp_s, 0.0..1e3, "a duration (s)")?;
        scenario.check_range(
            "controller.kp_nm_per_rad",
            c.kp_nm_per_rad,
            0.0..1e6,
            "a stiffness (N·m/rad)",
        )?;
        scenario.check_range(
            "controller.kd_nms_per_rad",
            c.kd_nms_per_rad,
            0.0..1e5,
            "a damping (N·m·s/rad)",
        )?;
        scenario.check_range(
            "controller.torque_nm",
            c.torque_nm,
            -1e4..1e4,
            "a torque (N·m)",
        )?;
        if c.mode == Mode::Speed
            && c.kp_nm_per_rad == 0.0
            && c.kd_nms_per_rad == 0.0
            && !c.feedforward
        {
            return Err(scenario.error_at(
                "controller.kp_nm_per_rad",
                "controller.mode = \"speed\" needs kp_nm_per_rad, kd_nms_per_rad or feedforward: nothing drives the crank",
            ));
        }
        let s = &file.sensors;
        scenario.check_range(
            "sensors.encoder_counts_per_turn",
            s.encoder_counts_per_turn,
            4.0..1e9,
            "counts per turn",
        )?;
        scenario.check_range(
            "sensors.speed_filter_s",
            s.speed_filter_s,
            0.0..10.0,
            "a time constant (s)",
        )?;
        scenario.check_range(
            "initial.gait_pct",
            file.initial.gait_pct,
            0.0..100.0,
            "a gait phase (%)",
        )?;
        scenario.check_range(
            "initial.crank_speed_radps",
            file.initial.crank_speed_radps,
            -50.0..50.0,
            "a crank speed (rad/s)",
        )?;
        scenario.check_range(
            "metrics.skip_cycles",
            file.metrics.skip_cycles,
            0.0..1e3,
            "a number of gait cycles",
        )?;
        scenario.check_range(
            "metrics.sample_period_s",
            file.metrics.sample_period_s,
            1e-4..10.0,
            "a sample period (s)",
        )?;
        let q0 = std::f64::consts::TAU * file.initial.gait_pct / 100.0;
        let q = linkage.joint_positions(q0).ok_or_else(|| {
            scenario.error_at(
                "initial.gait_pct",
                format!(
                    "the linkage does not assemble at initial.gait_pct = {}",
                    file.initial.gait_pct
                ),
            )
        })?;
        let mut full = vec![0.0; model.ndofs()];
        for (k, &j) in linkage.index.joints.iter().enumerate() {
            full[j] = q[k];
        }
        model
            .check_loops(
                &full,
                ASSEMBLY_TOLERANCE_M,
                &format!("initial.gait_pct = {}", file.initial.gait_pct),
            )
            .map_err(|e| {
                scenario.error_at(
                    "model.urdf",
                    format!("model.urdf = \"{}\": {e}", file.model.urdf),
                )
            })?;
        let gait = Gait::normative();
        let human = match (&file.subject, &file.human, &file.braces) {
            (Some(_), _, _) => {
                let (human, combined) =
                    super::human::Human::resolve(scenario, &model, &linkage, &file, &gait)?;
                model = combined;
                Some(human)
            }
            (None, Some(_), _) | (None, _, Some(_)) => {
                let key = if file.human.is_some() {
                    "human"
                } else {
                    "braces"
                };
                return Err(scenario.error_at(
                    key,
                    format!("[{key}] needs a [subject] to strap in (mass_kg, height_m)"),
                ));
            }
            (None, None, None) => None,
        };
        let estimator =
            super::estimator::Estimator::from_scenario(scenario, &file, human.is_some())?;
        let initial = initial(
            &model,
            &linkage,
            human.as_ref(),
            q0,
            file.initial.crank_speed_radps,
        )
        .ok_or_else(|| {
            scenario.error_at(
                "initial.gait_pct",
                format!(
                    "the linkage's rates are not defined at initial.gait_pct = {}",
                    file.initial.gait_pct
                ),
            )
        })?;
        Ok(Setup {
            file,
            model,
            linkage,
            schedule,
            gait,
            human,
            estimator,
            initial,
        })
    }

    /// The initial joint state from the position analysis (every joint, the model's order).
    pub fn initial_state(&self) -> (Vec<f64>, Vec<f64>) {
        self.initial.clone()
    }
}

/// Every joint's start (the model's order): the linkage's from the position analysis at
/// crank coordinate `q0` turning at `w0`, the strapped-in leg's along its links.
fn initial(
    model: &PlanarModel,
    linkage: &Linkage,
    human: Option<&super::human::Human>,
    q0: f64,
    w0: f64,
) -> Option<(Vec<f64>, Vec<f64>)> {
    let (q, qd) = (
        linkage.joint_positions(q0)?,
        linkage.joint_velocities(q0, w0)?,
    );
    let (mut fq, mut fqd) = (vec![0.0; model.ndofs()], vec![0.0; model.ndofs()]);
    for (k, &j) in linkage.index.joints.iter().enumerate() {
        fq[j] = q[k];
        fqd[j] = qd[k];
    }
    if let Some(h) = human {
        let (hq, hqd) = h.initial;
        for i in 0..2 {
            fq[h.joints[i]] = hq[i];
            fqd[h.joints[i]] = hqd[i];
        }
    }
    Some((fq, fqd))
}
