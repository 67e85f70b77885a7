//! The stretch test's scenario file format.
//!
//! ```toml
//! [subject]                       # whose limb (de Leva's tables, scaled)
//! mass_kg = 75.0
//! height_m = 1.75
//! sex = "male"
//!
//! [limb]
//! joint = "elbow"                 # elbow, shoulder, knee, hip, ankle
//!
//! [rig]
//! posture = "horizontal"          # gravity-eliminated (default) or "vertical"
//!
//! [stretch]                       # Tardieu's V1 (slow), V2, V3 (fast)
//! speeds_deg_per_s = [10.0, 90.0, 180.0]
//!
//! [patient.elbow]                 # the shared patient layer (`human::patient`)
//! passive = true
//! mas = 2
//! ```

use crate::human::patient::config::MuscleGroup;
use crate::human::patient::PatientSection;
use crate::scenario::{Meta, PhysicsSection};
use serde::Deserialize;
use std::collections::BTreeMap;

/// The whole file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StretchTestFile {
    /// `[scenario]`.
    pub scenario: Meta,
    /// `[physics]`.
    #[serde(default)]
    pub physics: PhysicsSection,
    /// `[record]`: the recording's default, sampling and curves, and the PNG.
    #[serde(default)]
    pub record: RecordSection,
    /// `[subject]`.
    #[serde(default)]
    pub subject: SubjectSection,
    /// `[limb]`.
    pub limb: LimbSection,
    /// `[rig]`.
    #[serde(default)]
    pub rig: RigSection,
    /// `[motor]`.
    #[serde(default)]
    pub motor: MotorSection,
    /// `[controller]`.
    #[serde(default)]
    pub controller: ControllerSection,
    /// `[stretch]`: the protocol.
    #[serde(default)]
    pub stretch: StretchSection,
    /// `[sensors]`.
    #[serde(default)]
    pub sensors: SensorSection,
    /// `[measurement]`: how the resistance is read from the motor and the encoder.
    #[serde(default)]
    pub measurement: MeasurementSection,
    /// `[patient]`: the shared patient layer's section.
    #[serde(default)]
    pub patient: PatientSection,
    /// `[metrics]`.
    #[serde(default)]
    pub metrics: MetricsSection,
    /// `[reference]`: published figures, keyed by metric name, printed beside the results.
    #[serde(default)]
    pub reference: BTreeMap<String, f64>,
}

/// `[subject]`: the person whose limb is stretched (the shared section: a 75 kg, 1.75 m man by
/// default).
pub use crate::human::anthropometry::SubjectSection;

/// `[limb]`: which joint the test moves.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimbSection {
    /// `elbow`, `shoulder`, `knee`, `hip` or `ankle`.
    pub joint: String,
    /// The joint beyond it that the splint holds (the elbow for the shoulder, the knee for the
    /// hip), deg of flexion (default 0; ignored for the other joints).
    #[serde(default)]
    pub held_deg: f64,
}

/// How the plane of motion lies.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Posture {
    /// The plane of motion is horizontal (the clinical test's gravity-eliminated posture, the
    /// limb on a support): gravity is normal to the plane and does no work, whatever
    /// `physics.gravity_mps2` says.
    #[default]
    Horizontal,
    /// The plane of motion is vertical: `physics.gravity_mps2` along the URDF's −z, the limb
    /// horizontal at the joint's zero and flexion lifting it.
    Vertical,
}

/// `[rig]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RigSection {
    /// `horizontal` (default) or `vertical`.
    pub posture: Posture,
}

/// `[motor]`: the torque source at the joint.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotorSection {
    /// The most torque it delivers, N·m (default 100): the command is clipped to ± this.
    pub max_torque_nm: f64,
}

impl Default for MotorSection {
    fn default() -> Self {
        Self {
            max_torque_nm: 100.0,
        }
    }
}

/// `[controller]`: a stiff PD on the stretch profile plus the limb's inverse dynamics from the
/// controller's model: τ = Î (θ̈_d + ω² e + 2ζω ė) − ĝ(θ).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerSection {
    /// Control period, s (default 0.001); a whole number of physics steps.
    pub period_s: f64,
    /// The closed loop's natural frequency ω/2π, Hz (default 60: stiff enough that the
    /// end-range tissue slows the slowest pass by under 1 %, as an isokinetic rig must).
    pub bandwidth_hz: f64,
    /// Its damping ratio ζ (default 1).
    pub damping_ratio: f64,
}

impl Default for ControllerSection {
    fn default() -> Self {
        Self {
            period_s: 0.001,
            bandwidth_hz: 60.0,
            damping_ratio: 1.0,
        }
    }
}

/// `[stretch]`: the passes, as Tardieu's protocol: from the stretched group's short end to its
/// long end at each speed, each followed by a rest, a slow return and a rest.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StretchSection {
    /// The passes' speeds, increasing, deg/s (default Tardieu's V1 10, V2 90, V3 180): the
    /// passes are named `v1`, `v2`, … in this order.
    pub speeds_deg_per_s: Vec<f64>,
    /// The returns' speed, deg/s (default 30).
    pub return_speed_deg_per_s: f64,
    /// The rest before each pass and after it, s (default 1).
    pub rest_s: f64,
    /// The raised-cosine speed ramp at each end of a move, s (default 0.05).
    pub ramp_s: f64,
    /// The group stretched (default: the patient's spastic group, else the joint's usual one).
    pub muscles: Option<MuscleGroup>,
    /// Where each pass starts, deg (default: the group's short end of the normal range).
    pub from_deg: Option<f64>,
    /// Where each pass ends, deg (default: the group's long end of the normal range).
    pub to_deg: Option<f64>,
}

impl Default for StretchSection {
    fn default() -> Self {
        Self {
            speeds_deg_per_s: vec![10.0, 90.0, 180.0],
            return_speed_deg_per_s: 30.0,
            rest_s: 1.0,
            ramp_s: 0.05,
            muscles: None,
            from_deg: None,
            to_deg: None,
        }
    }
}

/// `[sensors]`: seeded Gaussian noise (standard deviations), 0 = ideal.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSection {
    /// The joint encoder's noise, rad.
    pub angle_noise_rad: f64,
}

/// `[measurement]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeasurementSection {
    /// The cut-off of the second-order Butterworth low-pass on the encoder's differenced
    /// acceleration, the motor's torque and the angle alike, Hz (default 50).
    pub filter_cutoff_hz: f64,
}

impl Default for MeasurementSection {
    fn default() -> Self {
        Self {
            filter_cutoff_hz: 50.0,
        }
    }
}

/// `[metrics]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsSection {
    /// The catch: where the fastest pass's resistance first exceeds the slowest pass's at the
    /// same angle by this much, N·m (default 1).
    pub catch_threshold_nm: f64,
    /// Start of the window of the `ss_` tracking errors, s (default 0: the whole run).
    pub steady_state_from_s: f64,
}

impl Default for MetricsSection {
    fn default() -> Self {
        Self {
            catch_threshold_nm: 1.0,
            steady_state_from_s: 0.0,
        }
    }
}

/// `[record]`: what the recording samples and where the PNG goes.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecordSection {
    /// Write the `.rrd` by default (default true).
    pub enabled: bool,
    /// The resistance against angle of every pass as a PNG, written when the run writes a
    /// recording; a relative path is taken in the recording's folder (default: none).
    pub png: Option<String>,
    /// The recording's sample period, s (default 0.01); a whole number of control periods.
    pub sample_period_s: f64,
    /// The recording's resistance-against-angle curves are drawn on a grid of this step, deg
    /// (default 2.5).
    pub curve_step_deg: f64,
}

impl Default for RecordSection {
    fn default() -> Self {
        Self {
            enabled: true,
            png: None,
            sample_period_s: 0.01,
            curve_step_deg: 2.5,
        }
    }
}
