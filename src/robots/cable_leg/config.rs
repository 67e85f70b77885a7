//! The cable leg's scenario file format.

use serde::Deserialize;
use std::collections::BTreeMap;

/// A per-joint setting: one number for both joints, or `[hip, knee]`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum PerJoint {
    /// The same for hip and knee.
    Both(f64),
    /// `[hip, knee]`.
    Each([f64; 2]),
}

impl PerJoint {
    /// As `[hip, knee]`.
    pub fn get(&self) -> [f64; 2] {
        match *self {
            PerJoint::Both(x) => [x, x],
            PerJoint::Each(v) => v,
        }
    }
}

crate::scenario_file! {
    /// The whole file.
    pub struct CableLegFile {
        /// `[model]`.
        pub model: ModelSection,
        /// `[controller]`.
        pub controller: ControllerSection,
        /// `[[cables]]`, four of them: two on the thigh, then two on the shank.
        pub cables: Vec<CableSection>,
        /// `[exercise]`: who moves the leg besides the cables (the paper's mode), and how.
        #[serde(default)]
        pub exercise: ExerciseSection,
        /// `[patient]`: the patient layer's impairments (spasticity, weakness, ...), the same
        /// keys for every robot (see [`crate::human::patient`]).
        #[serde(default)]
        pub patient: crate::human::patient::PatientSection,
        /// `[subject]`: the person, for the patient layer's strength surfaces (default 75 kg,
        /// 1.75 m, male; the leg's segments stay Table 1's).
        #[serde(default)]
        pub subject: crate::human::anthropometry::SubjectSection,
        /// `[resistive]`.
        #[serde(default)]
        pub resistive: ResistiveSection,
        /// `[resistance]`: what the robot imposes in the active-resistive mode.
        #[serde(default)]
        pub resistance: Option<ResistanceSection>,
        /// `[trajectory]`.
        pub trajectory: TrajectorySection,
        /// `[initial]`.
        #[serde(default)]
        pub initial: InitialSection,
        /// `[sensors]`.
        #[serde(default)]
        pub sensors: SensorSection,
        /// `[metrics]`.
        #[serde(default)]
        pub metrics: MetricsSection,
        /// `[reference]`: published figures, keyed by metric name, printed beside the results.
        #[serde(default)]
        pub reference: BTreeMap<String, f64>,
    }
}

pub use crate::scenario::ModelSection;

/// How θ̇_d and θ̈_d are formed.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Derivatives {
    /// Eq. (20).
    ForwardDifference,
    /// Exact.
    Analytic,
}

/// `[controller]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// Control period T, s (Table 3: 0.01). Must be a whole number of physics steps.
    pub period_s: f64,
    /// M_d diagonal, N·m·s²/rad.
    pub md: PerJoint,
    /// C_d diagonal, N·m·s/rad.
    pub cd: PerJoint,
    /// K_d diagonal, N·m/rad.
    pub kd: PerJoint,
    /// `forward_difference` (Eq. 20) or `analytic`.
    #[serde(default = "default_derivatives")]
    pub derivatives: Derivatives,
    /// Improvement: evaluate the law at the middle of the hold.
    #[serde(default)]
    pub hold_compensation: bool,
    /// Improvement: extrapolate the delayed torque estimate.
    #[serde(default)]
    pub estimate_extrapolation: bool,
    /// Robustness: time constant of a first-order low-pass on the torque estimate (18), s
    /// (default 0: none). The estimate passes the torque meters' noise straight into the
    /// commanded torques.
    #[serde(default)]
    pub estimate_filter_s: f64,
    /// Relative error of the controller's model of the leg (masses, COMs, inertias, springs,
    /// damping): each parameter of its estimate is the true one scaled by 1 + u·error, u uniform
    /// in [−1, 1] from the scenario seed (default 0). A robustness knob of rehabsim's; the
    /// paper's 5 % tolerance is on the resistive torques (`resistive.estimate_tolerance`).
    #[serde(default)]
    pub model_parameter_error: f64,
}

fn default_derivatives() -> Derivatives {
    Derivatives::ForwardDifference
}

/// `[[cables]]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CableSection {
    /// Name used in plots and metrics.
    pub name: String,
    /// URDF frame of the cuff (on the thigh or the shank).
    pub attachment: String,
    /// URDF frame of the world anchor.
    pub anchor: String,
    /// Pre-tension f_min, N.
    pub f_min_n: f64,
    /// Capacity f_max, N.
    pub f_max_n: f64,
    /// Δf_max per control step, N.
    pub df_max_n: f64,
}

/// Who moves the leg besides the cables.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// The patient applies no torque.
    Passive,
    /// Appendix B: a fraction of the passive run's cable torques.
    ActiveAssistive,
    /// Section 3, mode 3: the patient moves the leg along the path against the resistance the
    /// robot imposes (`[resistance]`).
    ActiveResistive,
}

/// `[exercise]`: the paper's mode and its patient's model (Appendix B's, or the active-resistive
/// driver's).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExerciseSection {
    /// `passive` or `active_assistive`.
    pub mode: Mode,
    /// τ*_min.
    pub fraction_min: f64,
    /// τ*_max.
    pub fraction_max: f64,
    /// τ̇_p max `[hip, knee]`, N·m/s.
    pub rate_max_nm_per_s: [f64; 2],
    /// Active-resistive mode: the stiffness of the patient's own feedback on its error from
    /// the path, `[hip, knee]`, N·m/rad.
    pub kp_nm_per_rad: [f64; 2],
    /// Active-resistive mode: the damping of that feedback, N·m·s/rad.
    pub kd_nms_per_rad: [f64; 2],
    /// Active-resistive mode: how late the patient compensates the torque it feels from the
    /// cables, s (a human's reaction to a felt load, 0.05-0.25 s).
    pub feel_delay_s: f64,
    /// Active-resistive mode: the most torque the patient's muscles give, `[hip, knee]`, N·m.
    pub max_torque_nm: [f64; 2],
}

impl Default for ExerciseSection {
    fn default() -> Self {
        Self {
            mode: Mode::Passive,
            fraction_min: 0.2,
            fraction_max: 0.6,
            rate_max_nm_per_s: [800.0, 500.0],
            kp_nm_per_rad: [300.0, 150.0],
            kd_nms_per_rad: [20.0, 10.0],
            feel_delay_s: 0.1,
            max_torque_nm: [120.0, 80.0],
        }
    }
}

/// What the resistance against the patient's motion depends on.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ResistanceKind {
    /// A set level against the motion: τ = −R tanh(θ̇ / ω_ε) (the constant resistance of
    /// strength training, smoothed through zero speed).
    Level,
    /// A damper: τ = −B θ̇ (the resistance of isokinetic-style training, growing with speed).
    Viscous,
}

/// `[resistance]`: the torque the robot imposes against the patient's motion, joint by joint,
/// allocated to the cables by the paper's switching cases (Eqs. 27-31).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResistanceSection {
    /// `level` or `viscous`.
    pub kind: ResistanceKind,
    /// R of `level`, `[hip, knee]` or one for both, N·m.
    #[serde(default)]
    pub level_nm: Option<PerJoint>,
    /// B of `viscous`, N·m·s/rad.
    #[serde(default)]
    pub damping_nms_per_rad: Option<PerJoint>,
    /// ω_ε of `level`: below this speed the resistance fades through zero, deg/s.
    #[serde(default = "default_smoothing")]
    pub smoothing_deg_per_s: f64,
}

fn default_smoothing() -> f64 {
    30.0
}

/// `[resistive]`: Appendix A's natural resistive torques.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ResistiveSection {
    /// Apply them (default true).
    pub enabled: bool,
    /// Scale of Table A-1's coefficients (default 1).
    pub scale: f64,
    /// App. A: "these torques are estimated with 5 % tolerance of the estimations of (A-1)".
    /// The body's true resistive torques differ from by up to this fraction: each
    /// stiffness and damping coefficient of Table A-1 is scaled by 1 + u·tolerance, u uniform
    /// in [−1, 1] from the scenario seed (default 0; the paper's scenarios: 0.05).
    pub estimate_tolerance: f64,
}

impl Default for ResistiveSection {
    fn default() -> Self {
        Self {
            enabled: true,
            scale: 1.0,
            estimate_tolerance: 0.0,
        }
    }
}

/// `[trajectory]`: θ_d = A (1 − cos(2π t / period)), Eq. (35).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySection {
    /// A for the hip, deg (paper: −30, i.e. −π/6).
    pub hip_amplitude_deg: f64,
    /// A for the knee, deg (paper: 22.5, i.e. π/8).
    pub knee_amplitude_deg: f64,
    /// Period, s (paper: 2, i.e. ω = π).
    pub period_s: f64,
}

/// `[initial]`, Eq. (36): the joints' coordinates by joint name (`hip_deg`, `knee_deg`,
/// `hip_rate_deg_per_s`, `knee_rate_deg_per_s`; see [`crate::cosim::initial`]) and the cables'
/// initial tension.
#[derive(Clone, Debug, Deserialize)]
pub struct InitialSection {
    /// f(0) of every cable, N (default 0.1).
    #[serde(default = "default_cable_force")]
    pub cable_force_n: f64,
    /// Joint coordinates and rates by key.
    #[serde(flatten)]
    pub joints: BTreeMap<String, f64>,
}

fn default_cable_force() -> f64 {
    0.1
}

impl Default for InitialSection {
    fn default() -> Self {
        Self {
            cable_force_n: default_cable_force(),
            joints: BTreeMap::new(),
        }
    }
}

/// `[sensors]`: seeded Gaussian noise (standard deviations), 0 = ideal.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSection {
    /// Joint angle noise, rad.
    pub angle_noise_rad: f64,
    /// Joint rate noise, rad/s.
    pub rate_noise_radps: f64,
    /// Torque meter noise, N·m.
    pub torque_noise_nm: f64,
    /// The winches' cable-length noise, m (read only by the supervisor's cable-length check).
    pub cable_length_noise_m: f64,
}

/// `[metrics]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsSection {
    /// Start of the steady-state window, s (default 2: one full cycle of the path).
    pub steady_state_from_s: f64,
    /// A run whose steady-state error stays above this does not reach its reference, deg
    /// (default 2).
    pub reach_tolerance_deg: f64,
    /// A run whose error changes sign more often than this per period of the path oscillates
    /// by itself (a tracking error of a periodic path crosses zero a few times per period),
    /// (default 8).
    pub oscillation_crossings_per_period: f64,
}

impl Default for MetricsSection {
    fn default() -> Self {
        Self {
            steady_state_from_s: 2.0,
            reach_tolerance_deg: 2.0,
            oscillation_crossings_per_period: 8.0,
        }
    }
}
