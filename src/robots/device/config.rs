//! The device's scenario file: every section, as written. The device itself (its bodies,
//! joints, loops, actuators and sensors) is its URDF ([`super::hardware`] reads the
//! `rehabsim:` elements); the scenario chooses the controller, the trajectory, the human and
//! what a run measures.

use crate::scenario::ModelSection;
use serde::Deserialize;
use std::collections::BTreeMap;

crate::scenario_file! {
    /// A device scenario.
    pub struct DeviceFile {
        /// `[model]`: the device's URDF.
        pub model: ModelSection,
        /// `[controller]`.
        pub controller: ControllerSection,
        /// `[trajectory]`.
        pub trajectory: TrajectorySection,
        /// `[human]`: a subject's arm holding a frame of the device (none: the device alone).
        #[serde(default)]
        pub human: Option<HumanSection>,
        /// `[initial]`: joint coordinates, `<joint>_deg` or `<joint>_m` (a closed linkage's
        /// independent joints; the others follow from its position analysis).
        #[serde(default)]
        pub initial: BTreeMap<String, f64>,
        /// `[metrics]`.
        #[serde(default)]
        pub metrics: MetricsSection,
        /// `[validate]`: what `rehabsim validate` swings.
        #[serde(default)]
        pub validate: Option<ValidateSection>,
        /// `[reference]`: published figures by metric key.
        #[serde(default)]
        pub reference: BTreeMap<String, f64>,
    }
}

fn one() -> f64 {
    1.0
}

/// `[controller]`: a controller of the library and its gains.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// `joint_impedance`, `task_impedance`, `admittance` or `assist_as_needed`.
    pub kind: String,
    /// Control period, s (a whole number of physics steps).
    pub period_s: f64,
    /// Joint space: the controlled joints (default: every motor's joint, in the URDF's order).
    #[serde(default)]
    pub joints: Vec<String>,
    /// Task space: the frame whose position is controlled.
    #[serde(default)]
    pub frame: Option<String>,
    /// Stiffness: N·m/rad (or N/m) per joint, or N/m in task space (both axes).
    pub stiffness: f64,
    /// Damping: N·m·s/rad (or N·s/m) per joint, or N·s/m in task space.
    pub damping: f64,
    /// Add the controller model's gravity forces (default true).
    #[serde(default = "crate::scenario::yes")]
    pub gravity_compensation: bool,
    /// Add the model's M q̈_d + C (joint space only; default false).
    #[serde(default)]
    pub inverse_dynamics: bool,
    /// Relative error of the controller's model in every mass and inertia (default 0).
    #[serde(default)]
    pub model_error: f64,
    /// Admittance: virtual mass, kg.
    #[serde(default = "one")]
    pub admittance_mass_kg: f64,
    /// Admittance: virtual damping, N·s/m.
    #[serde(default)]
    pub admittance_damping_ns_per_m: f64,
    /// Assist-as-needed (Emken et al. 2007): forgetting factor f per movement, 0..1.
    #[serde(default)]
    pub forgetting: f64,
    /// Assist-as-needed: learning gain g, N per m of error, per movement.
    #[serde(default)]
    pub learning_gain_n_per_m: f64,
    /// Cables: how the joint forces become tensions: `minimum_norm` (default: the least-norm
    /// excess over each cable's f_min) or `closed_form` (Pott's, about the middle of the range).
    #[serde(default)]
    pub distribution: Option<String>,
}

/// `[trajectory]`: what the controlled coordinates follow.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySection {
    /// `centre_out` (task space), `minimum_jerk` (joint space, through `points_deg`), `sine`,
    /// `ramp`, `csv`, or `hold`.
    pub kind: String,
    /// `centre_out`: number of targets on the circle (default 8).
    #[serde(default)]
    pub targets: Option<usize>,
    /// `centre_out`: radius of the circle of targets, m.
    #[serde(default)]
    pub radius_m: Option<f64>,
    /// `centre_out` and `minimum_jerk`: duration of each movement, s.
    #[serde(default)]
    pub move_s: Option<f64>,
    /// `centre_out` and `minimum_jerk`: pause after each movement, s.
    #[serde(default)]
    pub hold_s: Option<f64>,
    /// `minimum_jerk`: joint-space via points, deg (one list per point, a value per
    /// controlled joint; the first point is the start).
    #[serde(default)]
    pub points_deg: Vec<Vec<f64>>,
    /// `sine` / `ramp`: amplitude (`sine`) or final offset (`ramp`) per controlled joint, deg.
    #[serde(default)]
    pub amplitude_deg: Vec<f64>,
    /// `sine`: period, s; `ramp`: rise time, s.
    #[serde(default)]
    pub period_s: Option<f64>,
    /// `csv`: a file (relative to the scenario) with a `t_s` column and a `<joint>_deg` column
    /// per controlled joint, linearly interpolated.
    #[serde(default)]
    pub file: Option<String>,
}

/// `[human]`: a subject's two-segment arm (de Leva 1996, scaled), its shoulder fixed, its hand
/// strapped to a frame of the device by a brace (a bushing).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HumanSection {
    /// `male` or `female` (de Leva's rows).
    #[serde(default)]
    pub sex: Option<String>,
    /// Body mass, kg.
    pub mass_kg: f64,
    /// Stature, m.
    pub height_m: f64,
    /// Shoulder's position in the world, `[x, z]`, m.
    pub shoulder_m: [f64; 2],
    /// The device frame the hand holds.
    pub holds: String,
    /// Which way the elbow points: `+1` counter-clockwise of the shoulder–hand line, `−1`
    /// clockwise (default −1).
    #[serde(default)]
    pub elbow_side: Option<f64>,
    /// Brace stiffness, N/m.
    pub brace_stiffness_n_per_m: f64,
    /// Brace damping, N·s/m.
    pub brace_damping_ns_per_m: f64,
    /// Viscous damping at the shoulder and elbow, N·m·s/rad (passive tissue, default 0.5).
    #[serde(default)]
    pub joint_damping_nms_per_rad: Option<f64>,
}

/// `[metrics]`.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MetricsSection {
    /// Tracking errors count from this time, s (default 0).
    #[serde(default)]
    pub steady_state_from_s: f64,
    /// A movement has started and ended where the speed crosses this fraction of its peak
    /// (default 0.05).
    #[serde(default)]
    pub speed_threshold: Option<f64>,
}

/// `[validate]`: a free swing of the device's generic model against the physics.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ValidateSection {
    /// Initial coordinates of the independent joints, `<joint>_deg` / `<joint>_m`.
    pub initial: BTreeMap<String, f64>,
    /// Keep the URDF's springs, damping and limits (default false: a conservative swing).
    #[serde(default)]
    pub passive: bool,
    /// RK4 substeps per physics step (default 10).
    #[serde(default)]
    pub reference_substeps: Option<usize>,
    /// How long the swing lasts, s (default: `[scenario] duration_s`). A free closed linkage
    /// that reaches a singular pose leaves the projected model's domain there.
    #[serde(default)]
    pub duration_s: Option<f64>,
}
