//! ROMRES's scenario file formats: every section of a run scenario ([`RomresFile`]) and of a
//! validate scenario ([`ValidateFile`]). Only the shapes and their defaults live here; the
//! checks of their values are the setup's.

use crate::scenario::{Meta, PhysicsSection};
use serde::Deserialize;
use std::collections::BTreeMap;

/// The robot's name: what `[scenario] robot` selects it by, and its folder's.
pub const NAME: &str = "romres";

/// The whole file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RomresFile {
    /// `[scenario]`.
    pub scenario: Meta,
    /// `[physics]`.
    #[serde(default)]
    pub physics: PhysicsSection,
    /// `[record]`.
    #[serde(default)]
    pub record: RecordSection,
    /// `[[fault]]`: faults injected into the run (see `crate::safety`).
    #[serde(default)]
    pub fault: Vec<crate::fault_sections::FaultSection>,
    /// `[supervisor]`: the safety supervisor (see `crate::safety`).
    #[serde(default)]
    pub supervisor: Option<crate::fault_sections::SupervisorSection>,
    /// `[model]`: with `[limb]`, its URDF is the rig alone (`urdf/romres_rig.urdf`).
    pub model: ModelSection,
    /// `[limb]`: the subject's limb the splint is on, written into the model from `[subject]`
    /// (absent: the URDF holds the limb).
    #[serde(default)]
    pub limb: Option<LimbSection>,
    /// `[subject]`: whose limb `[limb]` writes.
    #[serde(default)]
    pub subject: Option<SubjectSection>,
    /// `[cables]`.
    pub cables: CableSection,
    /// `[exercise]`.
    pub exercise: ExerciseSection,
    /// `[step]`: a step test of the pulley controller instead of the exercise.
    #[serde(default)]
    pub step: Option<StepSection>,
    /// `[controller]`.
    pub controller: ControllerSection,
    /// `[elevators]`.
    #[serde(default)]
    pub elevators: ElevatorSection,
    /// `[sensors]`.
    #[serde(default)]
    pub sensors: SensorSection,
    /// `[scripted]`: the scripted forces at the splint: the motorised dummy arm's pushes, or a
    /// subject's pushes and drive as a script (the patient layer's `[patient]` is the body that
    /// reacts).
    #[serde(default)]
    pub scripted: ScriptedSection,
    /// `[patient]`: the patient layer's impairments of the limb's joint (spasticity, tissue,
    /// weakness, ...), the same keys for every robot (see [`crate::human::patient`]); only with
    /// `[limb]`, at its joint.
    #[serde(default)]
    pub patient: crate::human::patient::PatientSection,
    /// `[initial]`: `limb_deg`; the elevators and pulleys start where the geometry puts them.
    pub initial: InitialSection,
    /// `[metrics]`.
    #[serde(default)]
    pub metrics: MetricsSection,
    /// `[reference]`: published figures by metric key.
    #[serde(default)]
    pub reference: BTreeMap<String, f64>,
}

/// `[record]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecordSection {
    /// Write the `.rrd` by default (default true).
    pub enabled: bool,
    /// Time between recorded samples, s (default 0.02: the runs last minutes).
    pub sample_period_s: f64,
}

impl Default for RecordSection {
    fn default() -> Self {
        Self {
            enabled: true,
            sample_period_s: 0.02,
        }
    }
}

/// `[model]`: the URDF and the geometry it does not hold.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// URDF, relative to the scenario.
    pub urdf: String,
    /// Effective winding radius of each pulley, m (identified from Table B.1).
    pub pulley_radius_m: [f64; 2],
}

/// `[limb]`: which joint the exercise moves and how the subject lies.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimbSection {
    /// `elbow`, `shoulder`, `knee`, `hip` or `ankle`; the splint goes on the forearm and hand,
    /// the upper arm, the shank, the thigh or the foot.
    pub joint: String,
    /// How the subject lies or sits, which sets gravity against the segment: `supine`
    /// (every joint), `prone` or `seated` (the knee).
    pub posture: String,
    /// The splint (the cables' end) along its segment from the joint, m.
    pub splint_m: f64,
    /// The angle the immobiliser holds the next joint at, deg of flexion: the elbow for the
    /// shoulder, the knee for the hip (default 0: straight); no other joint holds one.
    #[serde(default)]
    pub held_deg: Option<f64>,
}

/// `[subject]`: the person whose limb `[limb]` writes (de Leva's tables, scaled).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubjectSection {
    /// Body mass, kg.
    pub mass_kg: f64,
    /// Stature, m.
    pub height_m: f64,
    /// `male` or `female` (de Leva's rows).
    pub sex: String,
}

/// `[cables]`: elastic, tension-only.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CableSection {
    /// Axial stiffness EA, N (the stiffness is EA / the cable's free length).
    pub axial_stiffness_n: f64,
    /// Axial damping, N·s/m.
    pub damping_ns_per_m: f64,
    /// Tension both cables start with, N.
    pub initial_tension_n: f64,
    /// The cables tied to the splint (default true); false runs the pulleys with no load, as
    /// the step tests of section 5.1 do.
    #[serde(default = "crate::scenario::yes")]
    pub attached: bool,
}

/// `[step]`: section 5.1's test of the pulley impedance controller instead of an exercise: a
/// step of pulley 1's position reference, the pulleys unloaded.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepSection {
    /// The step, rad.
    pub step_rad: f64,
    /// When, s.
    pub at_s: f64,
    /// Within this of the target (rad) the pulley has reached it.
    pub reach_tolerance_rad: f64,
    /// More sign changes of the error than this per second (after the first `settle_s`)
    /// oscillate.
    pub oscillation_crossings_per_s: f64,
    /// Time after the step before the error is judged, s.
    pub settle_s: f64,
}

/// `[exercise]`: what the therapist sets.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExerciseSection {
    /// θ_min, deg.
    pub theta_min_deg: f64,
    /// θ_max, deg.
    pub theta_max_deg: f64,
    /// W, the limb's speed, deg/s.
    pub speed_deg_per_s: f64,
    /// Time between impulsive reversals, s (0: none).
    #[serde(default)]
    pub impulse_period_s: f64,
    /// Length of a reversal, s (default 0.25: "a quarter of a second").
    #[serde(default = "quarter")]
    pub impulse_duration_s: f64,
    /// Speed of a reversal, deg/s (default: W).
    #[serde(default)]
    pub impulse_speed_deg_per_s: Option<f64>,
    /// Speed in the spasticity state, deg/s (default: W).
    #[serde(default)]
    pub spasticity_speed_deg_per_s: Option<f64>,
    /// Speed of the passive exercise while the force calculator calibrates (the first,
    /// relaxed cycle), deg/s (default: W). A spastic limb is relaxed only when moved slowly:
    /// its stretch reflex is velocity dependent, and a reflex in the calibration would enter
    /// the table F_g(θ) as the limb's weight.
    #[serde(default)]
    pub calibration_speed_deg_per_s: Option<f64>,
    /// Speed of the reference in the active state, deg/s (default: W; "the constant velocity
    /// references for each state can be configured by the user", section 4.1).
    #[serde(default)]
    pub assist_speed_deg_per_s: Option<f64>,
    /// What the active state does when the patient pushes along the motion past F_aa:
    /// `assisted` (the paper's active-assisted state, low impedance; the default) or
    /// `resisted` (active-resisted: the resistance below).
    #[serde(default)]
    pub active: Active,
    /// Active-resisted: the spring about the passive reference, at the limb joint, N·m/rad.
    #[serde(default)]
    pub resistance_stiffness_nm_per_rad: Option<f64>,
    /// Active-resisted: the damper about the passive reference, at the limb joint, N·m·s/rad.
    #[serde(default)]
    pub resistance_damping_nms_per_rad: Option<f64>,
}

/// What the active state does.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Active {
    /// Active-assisted: low impedance, the patient leads.
    #[default]
    Assisted,
    /// Active-resisted: the impedance of `[exercise] resistance_*`.
    Resisted,
}

fn quarter() -> f64 {
    0.25
}

/// `[controller]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// Control period, s.
    pub period_s: f64,
    /// F_aa > 0, N.
    pub f_aa_n: f64,
    /// F_sa < 0, N.
    pub f_sa_n: f64,
    /// Release of a force state, as a fraction of its threshold (default 0.5).
    #[serde(default = "half")]
    pub release_fraction: f64,
    /// M_d, kg·m².
    pub md_kgm2: f64,
    /// The pulley inertia of the controller's model, I, kg·m² (Table II: 1.5e-5).
    pub pulley_inertia_kgm2: f64,
    /// K_d,high, N·m/rad.
    pub k_high_nm_per_rad: f64,
    /// D_d,high, N·m·s/rad.
    pub d_high_nms_per_rad: f64,
    /// K_d,low, N·m/rad.
    pub k_low_nm_per_rad: f64,
    /// D_d,low, N·m·s/rad.
    pub d_low_nms_per_rad: f64,
    /// The disturbance observer on (default true).
    #[serde(default = "crate::scenario::yes")]
    pub disturbance_observer: bool,
    /// Its low-pass cut-off, Hz.
    pub observer_cutoff_hz: f64,
    /// Tension reference on load cell 2, N (4000 gf = 39.2 N).
    pub tension_ref_n: f64,
    /// Tension PD: proportional gain, (rad/s)/N.
    pub tension_kp: f64,
    /// Tension PD: derivative gain, (rad/s)/(N/s).
    #[serde(default)]
    pub tension_kd: f64,
    /// Largest motor torque, N·m.
    pub max_torque_nm: f64,
    /// Relaxed calibration of the force calculator, s from the start.
    pub calibration_s: f64,
    /// Lookup-table bin, deg (default 1).
    #[serde(default = "one")]
    pub table_bin_deg: f64,
    /// Low-pass time constant of F_p, s.
    pub force_filter_s: f64,
    /// Low-pass time constant of the load cells in the pulleys' feed-forward, s (default
    /// 0.005).
    #[serde(default = "five_ms")]
    pub load_cell_filter_s: f64,
}

fn five_ms() -> f64 {
    0.005
}

fn half() -> f64 {
    0.5
}
fn one() -> f64 {
    1.0
}

/// `[elevators]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ElevatorSection {
    /// Eq. (24)'s C_p, 1/s.
    pub cp_per_s: f64,
    /// Eq. (24)'s C_d.
    pub cd: f64,
    /// Largest velocity reference, m/s.
    pub rate_max_mps: f64,
    /// Low-pass on the angle their references use, s.
    pub angle_filter_s: f64,
    /// The velocity servo's time constant, s (an ideal drive: small). The mass it carries
    /// (the carriage with its pulley) is the URDF's.
    pub servo_time_constant_s: f64,
}

impl Default for ElevatorSection {
    fn default() -> Self {
        Self {
            cp_per_s: 2.0,
            cd: 0.0,
            rate_max_mps: 0.1,
            angle_filter_s: 0.2,
            servo_time_constant_s: 0.005,
        }
    }
}

/// `[sensors]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSection {
    /// Load-cell noise, N (standard deviation).
    pub load_cell_noise_n: f64,
    /// Angle measurement unit noise, deg.
    pub inclinometer_noise_deg: f64,
    /// Its delay, s.
    pub inclinometer_delay_s: f64,
    /// Pulley encoder counts per turn (20-bit: 1048576).
    pub encoder_counts_per_turn: f64,
    /// Elevator encoder resolution, m.
    pub elevator_resolution_m: f64,
}

impl Default for SensorSection {
    fn default() -> Self {
        Self {
            load_cell_noise_n: 0.0,
            inclinometer_noise_deg: 0.0,
            inclinometer_delay_s: 0.0,
            encoder_counts_per_turn: 1_048_576.0,
            elevator_resolution_m: 1e-5,
        }
    }
}

/// `[scripted]`: the motorised dummy arm's script, or the subject's.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScriptedSection {
    /// Pushes, in time order.
    pub push: Vec<Push>,
    /// A patient who drives the limb along its motion (the active-resisted exercise).
    pub drive: Option<Drive>,
}

/// `[scripted.drive]`: from `start_s` to `end_s` the patient pushes at the splint,
/// perpendicular to the limb, with `force_n` in the direction they feel the limb move: the
/// sign of its rate low-passed over `reaction_s`, kept while that rate is within a dead band
/// of a tenth of the exercise's speed (a scripted force at the splint, not the patient
/// layer's voluntary effort).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Drive {
    /// Start, s.
    pub start_s: f64,
    /// End, s (default: the run's end).
    #[serde(default)]
    pub end_s: Option<f64>,
    /// The push's magnitude at the splint, N.
    pub force_n: f64,
    /// The patient's sense of the limb's motion: the low-pass time constant, s (default 0.2).
    #[serde(default = "fifth")]
    pub reaction_s: f64,
}

fn fifth() -> f64 {
    0.2
}

/// One push of the dummy.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    /// Start, s.
    pub start_s: f64,
    /// Length, s.
    pub duration_s: f64,
    /// Force at the splint, N, perpendicular to the limb: positive towards flexion, or, with
    /// `along_motion`, positive along the limb's motion at the push's start (negative: against
    /// it).
    pub force_n: f64,
    /// Sign the force by the limb's motion at the start (the dummy reads its own encoder).
    #[serde(default)]
    pub along_motion: bool,
    /// The force falls to nothing over this long at the push's end, s (default 0: the dummy's
    /// servo lets go at once; a subject's muscles relax over a few tenths of a second).
    #[serde(default)]
    pub fall_s: f64,
}

/// `[initial]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSection {
    /// θ(0), deg.
    pub limb_deg: f64,
}

/// `[metrics]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsSection {
    /// The applied force below which the dummy counts as applying none, N.
    pub no_force_below_n: f64,
    /// Compare the run with Table B.1 at its angles (the subject's passive exercise).
    pub compare_table_b1: bool,
    /// Rows of `run --table` every this many seconds (Appendix B: 15 s).
    pub table_period_s: f64,
    /// Compare the run with Table B.2 or B.3 at the table's times (`b2`, `b3`: the healthy
    /// subject's assisted and spasticity exercises); `run --table` then writes its rows there.
    pub compare_table: Option<TimedTable>,
}

/// An Appendix B table compared at its own times.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum TimedTable {
    /// Table B.2, the assisted exercise.
    B2,
    /// Table B.3, the spasticity exercise.
    B3,
}

impl Default for MetricsSection {
    fn default() -> Self {
        Self {
            no_force_below_n: 0.1,
            compare_table_b1: false,
            table_period_s: 15.0,
            compare_table: None,
        }
    }
}

crate::scenario_file! {
    /// A validate scenario of ROMRES.
    pub struct ValidateFile {
        /// `[validate]`.
        pub validate: ValidateSection,
    }
}

/// `[validate]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValidateSection {
    /// The ROMRES run scenario whose loads are replayed.
    pub replay: String,
    /// When in that run the replay starts, s (the replay lasts `scenario.duration_s`).
    #[serde(default)]
    pub start_s: f64,
    /// Rerun at dt/2 and dt/4 (default true).
    #[serde(default = "crate::scenario::yes")]
    pub convergence: bool,
    /// States at which the engine's matrices are identified (default 6).
    #[serde(default = "six")]
    pub identification_states: usize,
}

fn six() -> usize {
    6
}
