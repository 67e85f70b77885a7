//! The scenario sections of faults and the supervisor: `[[fault]]` and `[supervisor]`, the same
//! keys for every robot (spliced into every scenario file by [`crate::scenario_file`]; read by
//! [`crate::safety`], which re-exports them as `safety::config`). A leaf: it depends on serde
//! only, so that `scenario` can name it without reaching the safety layer.

use serde::Deserialize;
use std::collections::BTreeMap;

/// What breaks. The unit of `magnitude` is the kind's (SI, radians), listed beside each.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// A cable snaps: no tension from the onset on, for good (no magnitude, no duration).
    CableSnap,
    /// A cable slips on its drum: its length jumps by `magnitude` m (default 0.01); a tension
    /// source loses its tension until the winch has taken the slack up (`duration_s`).
    CableSlip,
    /// A cable goes slack for `duration_s`: no tension.
    CableSlack,
    /// An actuator delivers a fraction of its command: loses `magnitude` of it (default 1).
    TorqueLoss,
    /// An actuator stalls: its output stays what it was at the onset.
    Stall,
    /// An actuator saturates at a lower limit: |output| ≤ `magnitude` (its unit, N·m or N).
    LowSaturation,
    /// A wiring fault: the actuator's output has the wrong sign (a tension source: mirrored in
    /// its range, f_min + f_max − f).
    SignFlip,
    /// An encoder sticks: it reads the value it had at the onset.
    EncoderStuck,
    /// An encoder drifts at `magnitude` rad/s (default 0.1).
    EncoderDrift,
    /// An encoder loses counts at the onset: its reading is off by `magnitude` rad for good
    /// (default 0.1).
    CountsLost,
    /// A load cell (or torque meter) reads `magnitude` more (N or N·m, default 20).
    LoadCellOffset,
    /// A load cell saturates at ±`magnitude` (default 5).
    LoadCellSaturation,
    /// A load cell drops out: it reads 0.
    LoadCellDropout,
    /// A burst of noise on a load cell: Gaussian, standard deviation `magnitude` (default 50),
    /// from the seed's fault stream.
    LoadCellNoise,
    /// An inclinometer sticks at its onset value.
    InclinometerStuck,
    /// The control task misses its periods for `duration_s`: no new command, the last held.
    ControlMissed,
    /// The control task runs late for `duration_s`: each command acts a period after it was
    /// computed.
    ControlLate,
    /// A spasm: the patient's joint `target` pushes with `magnitude` N·m (default 20, in the
    /// joint's coordinate) for `duration_s` (default 0.5).
    Spasm,
    /// A voluntary jerk against the robot: a half-sine pulse of `magnitude` N·m (default 30)
    /// over `duration_s` (default 0.15).
    Jerk,
}

/// Every kind, in the matrix's order.
pub const ALL_KINDS: [FaultKind; 19] = [
    FaultKind::CableSnap,
    FaultKind::CableSlip,
    FaultKind::CableSlack,
    FaultKind::TorqueLoss,
    FaultKind::Stall,
    FaultKind::LowSaturation,
    FaultKind::SignFlip,
    FaultKind::EncoderStuck,
    FaultKind::EncoderDrift,
    FaultKind::CountsLost,
    FaultKind::LoadCellOffset,
    FaultKind::LoadCellSaturation,
    FaultKind::LoadCellDropout,
    FaultKind::LoadCellNoise,
    FaultKind::InclinometerStuck,
    FaultKind::ControlMissed,
    FaultKind::ControlLate,
    FaultKind::Spasm,
    FaultKind::Jerk,
];

/// What a fault's target is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Class {
    /// A cable, by the robot's cable names.
    Cable,
    /// An actuator (motor, winch), by the robot's actuator names.
    Actuator,
    /// An encoder.
    Encoder,
    /// A load cell or torque meter.
    LoadCell,
    /// An inclinometer.
    Inclinometer,
    /// The control loop (no target).
    Timing,
    /// A joint of the patient's.
    Joint,
}

impl Class {
    /// What the robot's names of this class are called in messages.
    pub fn noun(self) -> &'static str {
        match self {
            Class::Cable => "cable",
            Class::Actuator => "actuator",
            Class::Encoder => "encoder",
            Class::LoadCell => "load cell",
            Class::Inclinometer => "inclinometer",
            Class::Timing => "control loop",
            Class::Joint => "patient joint",
        }
    }
}

impl FaultKind {
    /// The kind as written in a scenario.
    pub fn name(self) -> &'static str {
        match self {
            FaultKind::CableSnap => "cable_snap",
            FaultKind::CableSlip => "cable_slip",
            FaultKind::CableSlack => "cable_slack",
            FaultKind::TorqueLoss => "torque_loss",
            FaultKind::Stall => "stall",
            FaultKind::LowSaturation => "low_saturation",
            FaultKind::SignFlip => "sign_flip",
            FaultKind::EncoderStuck => "encoder_stuck",
            FaultKind::EncoderDrift => "encoder_drift",
            FaultKind::CountsLost => "counts_lost",
            FaultKind::LoadCellOffset => "load_cell_offset",
            FaultKind::LoadCellSaturation => "load_cell_saturation",
            FaultKind::LoadCellDropout => "load_cell_dropout",
            FaultKind::LoadCellNoise => "load_cell_noise",
            FaultKind::InclinometerStuck => "inclinometer_stuck",
            FaultKind::ControlMissed => "control_missed",
            FaultKind::ControlLate => "control_late",
            FaultKind::Spasm => "spasm",
            FaultKind::Jerk => "jerk",
        }
    }

    /// What it targets.
    pub fn class(self) -> Class {
        use FaultKind::*;
        match self {
            CableSnap | CableSlip | CableSlack => Class::Cable,
            TorqueLoss | Stall | LowSaturation | SignFlip => Class::Actuator,
            EncoderStuck | EncoderDrift | CountsLost => Class::Encoder,
            LoadCellOffset | LoadCellSaturation | LoadCellDropout | LoadCellNoise => {
                Class::LoadCell
            }
            InclinometerStuck => Class::Inclinometer,
            ControlMissed | ControlLate => Class::Timing,
            Spasm | Jerk => Class::Joint,
        }
    }

    /// The magnitude without a `magnitude` key (0 where the kind has none).
    pub fn default_magnitude(self) -> f64 {
        use FaultKind::*;
        match self {
            CableSlip => 0.01,
            TorqueLoss => 1.0,
            LowSaturation => 0.5,
            EncoderDrift | CountsLost => 0.1,
            LoadCellOffset => 20.0,
            LoadCellSaturation => 5.0,
            LoadCellNoise => 50.0,
            Spasm => 20.0,
            Jerk => 30.0,
            _ => 0.0,
        }
    }

    /// The duration without a `duration_s` key (`None`: to the end of the run).
    pub fn default_duration_s(self) -> Option<f64> {
        use FaultKind::*;
        match self {
            CableSlip => Some(0.2),
            CableSlack => Some(0.5),
            ControlMissed => Some(0.05),
            ControlLate => Some(0.5),
            LoadCellNoise => Some(0.3),
            Spasm => Some(0.5),
            Jerk => Some(0.15),
            _ => None,
        }
    }

    /// Whether a kind can end (a snapped cable never mends).
    pub fn may_end(self) -> bool {
        self != FaultKind::CableSnap
    }
}

/// `[[fault]]`: one fault, its target, when it starts and how long it lasts.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FaultSection {
    /// What breaks ([`FaultKind`]).
    pub kind: FaultKind,
    /// Which cable, actuator, sensor or joint, by the robot's name (default: the robot's first
    /// of the kind's class; none for the control loop).
    #[serde(default)]
    pub target: Option<String>,
    /// The onset, s; with a trigger, the earliest time the trigger is looked for (default 0).
    #[serde(default)]
    pub onset_s: f64,
    /// A condition that starts the fault at the first control instant it holds after `onset_s`.
    #[serde(default)]
    pub trigger: Option<TriggerSection>,
    /// How long it lasts, s (default: the kind's, or to the end of the run).
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// How strong, in the kind's unit (see [`FaultKind`]).
    #[serde(default)]
    pub magnitude: Option<f64>,
}

/// A fault's trigger: one of a state of the robot's machine, a gait percent, a joint angle.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TriggerSection {
    /// A state of the robot's state machine (ROMRES), by its name as the recording writes it.
    #[serde(default)]
    pub state: Option<String>,
    /// A percent of the gait cycle (0–100): the first instant the cycle's percent passes it.
    #[serde(default)]
    pub gait_percent: Option<f64>,
    /// A joint (by the robot's patient-joint names) ...
    #[serde(default)]
    pub joint: Option<String>,
    /// ... whose measured angle passes this, deg, in either direction.
    #[serde(default)]
    pub angle_deg: Option<f64>,
}

/// How the device reaches its safe state once the supervisor trips.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Response {
    /// A controlled stop (IEC 60204-1 category 1): the held command ramps to the device's hold
    /// (tensions to f_min, torques to 0) over `ramp_s`, then power is removed.
    Stop,
    /// Safe torque off (category 0): power removed at once (the six-bar's e-stop).
    TorqueOff,
    /// Power removed and the brakes closed (ROMRES's pulleys and elevators, the six-bar's
    /// crank).
    Brake,
}

impl Response {
    /// As written in a scenario.
    pub fn name(self) -> &'static str {
        match self {
            Response::Stop => "stop",
            Response::TorqueOff => "torque_off",
            Response::Brake => "brake",
        }
    }
}

/// `[supervisor]`: the safety supervisor between controller and plant. Every limit defaults
/// to the robot's (see its README section); the range is the exercise's own.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SupervisorSection {
    /// Whether it acts (default true); off, it still measures the run against its limits.
    #[serde(default = "enabled")]
    pub enabled: bool,
    /// The range of each joint, deg, by the robot's patient-joint names (default: the
    /// exercise's declared range).
    #[serde(default)]
    pub range_deg: BTreeMap<String, [f64; 2]>,
    /// Software end stops: it trips when an encoder reads this far beyond the range, deg
    /// (default 2).
    #[serde(default)]
    pub end_stop_margin_deg: Option<f64>,
    /// Speed limit of every joint, deg/s (default the robot's).
    #[serde(default)]
    pub max_speed_degps: Option<f64>,
    /// Interaction-force limit (cuffs, braces, splint), N (default the robot's).
    #[serde(default)]
    pub max_force_n: Option<f64>,
    /// The force check's look-ahead: a load cell trips when its reading plus its rise over
    /// this long (the reading's rate since the last control instant, when rising) passes
    /// `max_force_n`, s (default the robot's: ROMRES's 5 ms, the time its brakes take to hold a
    /// pulley winding up a cable; 0, the reading alone, on the cable leg and the six-bar).
    #[serde(default)]
    pub force_lead_s: Option<f64>,
    /// The least tension a load cell may read, N: under it a cable has gone slack or snapped,
    /// or its motor is paying it out (default the robot's: ROMRES's 1 N, its cables carrying
    /// their pre-tension through every exercise; none on the cable leg and the six-bar, whose
    /// interaction forces rightly pass zero; a negative value turns it off).
    #[serde(default)]
    pub min_force_n: Option<f64>,
    /// Actuator torque (or tension) limit at the joints, N·m (default the robot's).
    #[serde(default)]
    pub max_torque_nm: Option<f64>,
    /// Following error: it trips when an encoder is this far from the reference, deg (default
    /// the robot's).
    #[serde(default)]
    pub following_error_deg: Option<f64>,
    /// A reading unchanged this long while the reference moves is stale, s (default the
    /// robot's: the six-bar's two control periods, from its encoder's resolution and the
    /// reference speed; the cable leg's 0.05; ROMRES's 0.5).
    #[serde(default)]
    pub stale_s: Option<f64>,
    /// The actuator's plausibility against its joint's motion: the torque in force above
    /// which the joint must not accelerate against it, N·m (default the robot's: the
    /// six-bar's 5 % of its motor's peak; none on the cable leg and ROMRES, where a value
    /// turns the check on).
    #[serde(default)]
    pub plausibility_torque_nm: Option<f64>,
    /// The acceleration against that torque (the measured rate's difference over the window)
    /// beyond which the two disagree, deg/s² (default the robot's: the six-bar's two encoder
    /// counts of its rate over the window; 0 elsewhere).
    #[serde(default)]
    pub plausibility_accel_degps2: Option<f64>,
    /// The window of that acceleration, and the instants in a row they must disagree for the
    /// check to trip, control periods (default the robot's: the six-bar's 4; 1 elsewhere).
    #[serde(default)]
    pub plausibility_periods: Option<u32>,
    /// The watchdog: a command held longer than this many periods trips it (default 1).
    #[serde(default)]
    pub watchdog_periods: Option<u32>,
    /// The time a detected fault has to reach the safe state, s (default 0.1).
    #[serde(default)]
    pub safe_within_s: Option<f64>,
    /// The response (default the device's).
    #[serde(default)]
    pub response: Option<Response>,
    /// A controlled stop's ramp, s (default 0.05).
    #[serde(default)]
    pub ramp_s: Option<f64>,
    /// Cable lengths: it trips when a winch's measured cable length and the length the
    /// encoders predict through the device's geometry differ by more than this, m (default
    /// the robot's; only a robot whose winches measure their cables: the cable leg, 0.003).
    #[serde(default)]
    pub cable_length_error_m: Option<f64>,
}

fn enabled() -> bool {
    true
}
