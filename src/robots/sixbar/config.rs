//! Every section of the six-bar's files, as they are read (`serde`, unknown keys refused):
//! the run scenario ([`SixbarFile`]: the shared `[scenario]`, `[physics]`, `[record]`, then
//! `[model]`, `[motor]`, `[controller]` with `[controller.stiffness]`, `[sensors]`,
//! `[initial]`, `[metrics]`, `[subject]`, `[human]`, `[braces]`, `[patient]`, `[estimator]`,
//! `[bilateral]`, `[reference]`), the validation scenario ([`ValidateFile`]) and the estimator's training
//! file ([`TrainingFile`]).
//!
//! Nothing here is checked: the setup checks the run scenario (`setup.rs`), the validation its
//! own (`validate.rs`), the training its file (`training.rs`). This module depends on no other
//! of the six-bar's, so that every other may read it.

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
        pub subject: Option<SubjectSection>,
        /// `[human]`: what the subject does (needs `[subject]`).
        #[serde(default)]
        pub human: Option<HumanSection>,
        /// `[braces]`: the straps and load cells (needs `[subject]`).
        #[serde(default)]
        pub braces: Option<BracesSection>,
        /// `[patient]`: the shared patient layer's impairments of the leg(s) strapped in
        /// (hip and knee; the keys every robot reads, [`crate::human::patient`]; needs
        /// `[subject]`).
        #[serde(default)]
        pub patient: crate::human::patient::PatientSection,
        /// `[estimator]`: the human-torque estimator the stiffness controller uses.
        #[serde(default)]
        pub estimator: Option<EstimatorSection>,
        /// `[bilateral]`: the paper's bilateral trainer, two linkages on one crank (its
        /// presence needs a bilateral URDF; absent: the one-leg trainer).
        #[serde(default)]
        pub bilateral: Option<BilateralSection>,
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
    /// `speed`, `constant_torque` or `stiffness`.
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

/// `controller.speed_radps` when the file does not say: the scenarios' 2.95 rad/s.
fn default_speed() -> f64 {
    2.95
}
/// `controller.ramp_s` when the file does not say, s.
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

impl InitialSection {
    /// The crank's joint coordinate at the start, rad (`gait_pct` of a turn).
    pub fn crank_rad(&self) -> f64 {
        std::f64::consts::TAU * self.gait_pct / 100.0
    }
}

/// `[metrics]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsSection {
    /// Gait cycles (crank turns) left out at the start before the steady-state figures.
    pub skip_cycles: f64,
    /// Time between recorded samples (and the estimator's training rows), s: a whole number
    /// of control periods.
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

/// `[subject]`: the person in the robot (its presence straps a leg in; the shared section).
pub use crate::human::anthropometry::SubjectSection;

/// `[human]`: what the subject does.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HumanSection {
    /// Effort, 0 (relaxed: only the natural resistive torques) to 1 (walks, carrying the leg).
    pub effort: f64,
    /// Effort changes in time: `[[t_s, effort], ...]`, each holding from its time on (before
    /// the first, `effort`).
    pub effort_schedule: Vec<[f64; 2]>,
    /// Stiffness of the human's tracking of the normative gait, N·m/rad.
    pub kp_nm_per_rad: f64,
    /// Its damping, N·m·s/rad.
    pub kd_nms_per_rad: f64,
    /// Scale of Appendix A's resistive torques (1: the paper's).
    pub resistive_scale: f64,
    /// The gait the walking human tracks: `normative` (the gait table the linkage was
    /// synthesised to) or `linkage` (the path the linkage actually traces: a subject who has
    /// adapted to the trainer).
    pub reference: Reference,
}

/// What the walking human tracks.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Reference {
    /// The normative gait.
    Normative,
    /// The linkage's own path.
    Linkage,
}

impl Default for HumanSection {
    fn default() -> Self {
        HumanSection {
            effort: 0.0,
            effort_schedule: vec![],
            kp_nm_per_rad: 30.0,
            kd_nms_per_rad: 2.0,
            resistive_scale: 1.0,
            reference: Reference::Normative,
        }
    }
}

impl HumanSection {
    /// The effort at time `t`.
    pub fn effort_at(&self, t: f64) -> f64 {
        self.effort_schedule
            .iter()
            .take_while(|e| e[0] <= t)
            .last()
            .map_or(self.effort, |e| e[1])
    }
}

/// One brace: which robot link and human segment it straps together, and where.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BraceSpec {
    /// The robot's link (the linkage URDF's name).
    pub robot_link: String,
    /// The human segment (`human_thigh` or `human_shank`).
    pub human_link: String,
    /// Along the human segment from its proximal joint, m.
    pub at_m: f64,
}

/// `[braces]`: the straps and their load cells.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BracesSection {
    /// Translational stiffness of each strap (soft tissue and cuff), N/m.
    pub stiffness_n_per_m: f64,
    /// Its damping, N·s/m.
    pub damping_ns_per_m: f64,
    /// The thigh brace (its load cell reads F_th).
    pub thigh: BraceSpec,
    /// The shank brace (F_sh).
    pub shank: BraceSpec,
    /// Load-cell noise, N (standard deviation).
    pub load_cell_noise_n: f64,
}

impl Default for BracesSection {
    fn default() -> Self {
        BracesSection {
            stiffness_n_per_m: 20_000.0,
            damping_ns_per_m: 100.0,
            thigh: BraceSpec {
                robot_link: "thigh".into(),
                human_link: "human_thigh".into(),
                at_m: 0.25,
            },
            shank: BraceSpec {
                robot_link: "shank".into(),
                human_link: "human_shank".into(),
                at_m: 0.2,
            },
            load_cell_noise_n: 0.5,
        }
    }
}

/// Which human-torque estimator.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// The learned network in `weights`.
    Learned,
    /// The true human torque (the simulation knows it): the ceiling.
    Truth,
    /// On the bilateral trainer: the one-leg network in `weights` run on each side's load
    /// cells at that side's gait phase, the two estimates summed (one estimator per side, as
    /// against `learned`'s one for the crank).
    LearnedPerSide,
}

/// `[estimator]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimatorSection {
    /// `learned`, `learned_per_side` (bilateral) or `truth`.
    pub kind: Kind,
    /// The weights file of `learned` (and `learned_per_side`), relative to the scenario (as
    /// `train-estimator` writes); when the file does not say, the committed estimator of the
    /// trainer, from a scenario in `scenarios/` ([`DEFAULT_WEIGHTS`], or
    /// [`DEFAULT_BILATERAL_WEIGHTS`] for a `learned` estimator on the bilateral trainer).
    #[serde(default)]
    pub weights: Option<String>,
}

/// `estimator.weights` when the file does not say, on the one-leg trainer (and for
/// `learned_per_side`, which runs its network on each side): the committed estimator.
pub const DEFAULT_WEIGHTS: &str = "../assets/sixbar_estimator.json";

/// `estimator.weights` when the file does not say, for a `learned` estimator on the bilateral
/// trainer: the committed crank estimator of both sides' load cells.
pub const DEFAULT_BILATERAL_WEIGHTS: &str = "../assets/sixbar_bilateral_estimator.json";

/// `[bilateral]`: the paper's bilateral trainer (Section 2.1, Fig. 1a: "a bilateral system
/// for both right and left leg", "actuated by a single motor"): the model's URDF holds two
/// copies of the linkage on one crank (`synth-sixbar --bilateral-out`), the right side at
/// heel strike at the URDF's zero and the left a fraction of the gait cycle behind it, which
/// the setup reads from the URDF; with a `[subject]`, one leg strapped into each side.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BilateralSection {
    /// How far the left leg's gait cycle lags the right's, % of the cycle. The paper's
    /// trainer walks its legs half a cycle apart (50); a URDF whose cranks are any other
    /// fraction apart needs this key to say so (and to agree with it). Absent: 50.
    #[serde(default)]
    pub left_phase_pct: Option<f64>,
}

crate::scenario_file! {
    /// A six-bar validate scenario.
    pub struct ValidateFile {
        /// `[validate]`.
        pub validate: ValidateSection,
    }
}

/// `[validate]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValidateSection {
    /// The run scenario whose linkage, start and speed controller are validated.
    pub run: String,
    /// The constant crank torque of the first experiment, N·m.
    pub constant_torque_nm: f64,
    /// Where the unpowered swing starts, % of the gait cycle.
    pub swing_from_gait_pct: f64,
    /// Crank angles the reduced inertia is identified at.
    pub identification_angles: usize,
    /// Crank speed of the Coriolis identification, rad/s.
    #[serde(default = "default_identification_speed")]
    pub identification_speed_radps: f64,
    /// Run dt/2 and dt/4 too.
    #[serde(default)]
    pub convergence: bool,
}

/// `validate.identification_speed_radps` when the file does not say: about the scenarios'
/// crank speed, rad/s.
fn default_identification_speed() -> f64 {
    3.0
}

/// The estimator's training file (`scenarios/sixbar_training.toml`).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingFile {
    /// `[training]`.
    pub training: TrainingSection,
}

/// A subject of the training grid.
#[derive(Clone, Copy, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Subject {
    /// kg.
    pub mass_kg: f64,
    /// m.
    pub height_m: f64,
}

/// `[training]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingSection {
    /// The data-collection scenario, relative to this file.
    pub scenario: String,
    /// Subjects.
    pub subjects: Vec<Subject>,
    /// The held-out subject (evaluated only).
    pub held_out: Subject,
    /// Efforts, each in [0, 1].
    pub efforts: Vec<f64>,
    /// Crank speeds, rad/s.
    pub speeds_radps: Vec<f64>,
    /// Simulated time per run, s.
    pub duration_s: f64,
    /// Left out at the start of each run, s.
    pub skip_s: f64,
    /// Seed of the noise, the shuffle, the initial weights and the batches.
    pub seed: u64,
    /// Hidden units.
    pub hidden: usize,
    /// Adam's step size.
    pub learning_rate: f64,
    /// L2 coefficient on the weights.
    pub l2: f64,
    /// Rows per mini-batch.
    pub batch_size: usize,
    /// Most epochs.
    pub max_epochs: usize,
    /// Epochs without a better validation loss before stopping.
    pub patience: usize,
}
