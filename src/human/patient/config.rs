//! The `[patient]` section: the same keys for every robot.
//!
//! ```toml
//! [patient]
//! reaction_delay_s = 0.15            # the voluntary torque answers this late
//! fatigue = true                     # the voluntary capacity falls with work (3CC)
//! age_group = "18-25"                # of the healthy strength surface: "18-25", "55-65", ">65"
//! side = "right"                     # on a bilateral device: the leg(s) with these impairments
//! participation = { engaged_mean_s = 30.0, disengaged_mean_s = 3.0 }
//!
//! [patient.knee]                     # hip, knee, ankle, elbow, shoulder
//! passive = true                     # the joint's passive moments (Riener & Edrich; upper limb: ours)
//! mas = "2"                          # spasticity: Modified Ashworth 0, 1, 1+, 2, 3, 4
//! spastic_muscles = "extensors"      # the group whose stretch triggers the reflex
//! tardieu_r1_deg = 60.0              # optional: the catch angle at Tardieu's V3 (sets lambda)
//! reflex = { delay_s = 0.03 }        # optional: any of the reflex's parameters, explicitly
//! rigidity = { torque_nm = 1.0, stiffness_nm_per_rad = 1.0, damping_nms_per_rad = 0.05 }
//! strength = 0.4                     # weakness: the share of a healthy joint's torque
//! ```

use serde::Deserialize;

/// `[patient]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PatientSection {
    /// `[patient.hip]`.
    #[serde(default)]
    pub hip: Option<JointSection>,
    /// `[patient.knee]`.
    #[serde(default)]
    pub knee: Option<JointSection>,
    /// `[patient.ankle]`.
    #[serde(default)]
    pub ankle: Option<JointSection>,
    /// `[patient.elbow]`.
    #[serde(default)]
    pub elbow: Option<JointSection>,
    /// `[patient.shoulder]`.
    #[serde(default)]
    pub shoulder: Option<JointSection>,
    /// How late the voluntary torque answers what the person means, s (default 0).
    #[serde(default)]
    pub reaction_delay_s: f64,
    /// Intermittent participation (absent: always engaged).
    #[serde(default)]
    pub participation: Option<ParticipationSection>,
    /// The voluntary capacity falls with the work done and recovers at rest (default false).
    #[serde(default)]
    pub fatigue: bool,
    /// The age group of the healthy strength surface (Anderson et al. 2007): `18-25` (default),
    /// `55-65`, `>65`.
    #[serde(default = "default_age_group")]
    pub age_group: String,
    /// On a device with two legs: which leg these impairments are in (default `both`).
    #[serde(default)]
    pub side: Side,
}

fn default_age_group() -> String {
    "18-25".into()
}

impl Default for PatientSection {
    fn default() -> Self {
        PatientSection {
            hip: None,
            knee: None,
            ankle: None,
            elbow: None,
            shoulder: None,
            reaction_delay_s: 0.0,
            participation: None,
            fatigue: false,
            age_group: default_age_group(),
            side: Side::Both,
        }
    }
}

/// Which leg of a bilateral device a `[patient]` applies to.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// Both legs.
    #[default]
    Both,
    /// The right leg (the other healthy).
    Right,
    /// The left leg.
    Left,
}

/// `[patient.participation]`: engaged and disengaged episodes, each of an exponentially
/// distributed duration (a documented choice of ours: no published model of intermittent
/// participation in robot therapy was found).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ParticipationSection {
    /// Mean length of an engaged episode, s.
    pub engaged_mean_s: f64,
    /// Mean length of a disengaged episode (no voluntary torque), s.
    pub disengaged_mean_s: f64,
}

/// A clinical grade, written as a number or a string (`2`, `"1+"`).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Grade {
    /// `0` … `4`.
    Number(f64),
    /// `"0"`, `"1"`, `"1+"`, `"2"`, `"3"`, `"4"`.
    Text(String),
}

impl std::fmt::Display for Grade {
    /// The grade as the scenario writes it: `5`, `"2+"`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Grade::Number(x) => write!(f, "{x}"),
            Grade::Text(t) => write!(f, "\"{t}\""),
        }
    }
}

impl Grade {
    /// The grade as the table's row name (`0`, `1`, `1+`, …), or `None` off the scale.
    pub fn row(&self) -> Option<String> {
        let text = match self {
            Grade::Number(x) if x.fract() == 0.0 => format!("{x:.0}"),
            Grade::Number(_) => return None,
            Grade::Text(t) => t.trim().to_string(),
        };
        ["0", "1", "1+", "2", "3", "4"]
            .contains(&text.as_str())
            .then_some(text)
    }
}

/// Which muscle group of a joint is spastic.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum MuscleGroup {
    /// The flexors: stretched as the joint extends.
    Flexors,
    /// The extensors: stretched as the joint flexes.
    Extensors,
}

/// `[patient.<joint>]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct JointSection {
    /// Add the joint's passive moments: Riener & Edrich (1999) at the hip, knee and ankle, a
    /// documented choice of ours at the elbow and shoulder (default false: the robot's own
    /// tissue model, if any).
    #[serde(default)]
    pub passive: bool,
    /// Spasticity, as a Modified Ashworth grade (absent: none).
    #[serde(default)]
    pub mas: Option<Grade>,
    /// The spastic group (default: the joint's usual one, see the module docs of
    /// [`super::reflex`]).
    #[serde(default)]
    pub spastic_muscles: Option<MuscleGroup>,
    /// Tardieu's R1: the angle of the catch at the fastest stretch (V3), deg (anatomical, as
    /// the joint's range); sets the reflex's threshold in place of the grade's.
    #[serde(default)]
    pub tardieu_r1_deg: Option<f64>,
    /// The reflex's parameters, each overriding the grade's.
    #[serde(default)]
    pub reflex: Option<ReflexSection>,
    /// Rigidity: a raised, velocity-independent resistance.
    #[serde(default)]
    pub rigidity: Option<RigiditySection>,
    /// Weakness: the joint's voluntary torque capacity as a share of a healthy one's, in (0, 1]
    /// (default 1).
    #[serde(default = "one")]
    pub strength: f64,
    /// Fatigue rate F of the three-compartment model, 1/s (default: the joint's published).
    #[serde(default)]
    pub fatigue_f_per_s: Option<f64>,
    /// Recovery rate R, 1/s (default: the joint's published).
    #[serde(default)]
    pub fatigue_r_per_s: Option<f64>,
}

fn one() -> f64 {
    1.0
}

impl Default for JointSection {
    fn default() -> Self {
        JointSection {
            passive: false,
            mas: None,
            spastic_muscles: None,
            tardieu_r1_deg: None,
            reflex: None,
            rigidity: None,
            strength: 1.0,
            fatigue_f_per_s: None,
            fatigue_r_per_s: None,
        }
    }
}

/// `[patient.<joint>.reflex]`: the stretch reflex's parameters, explicitly.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ReflexSection {
    /// λ, the threshold at rest, as the joint's anatomical angle where the stretch of the spastic
    /// group reaches it, deg.
    #[serde(default)]
    pub threshold_deg: Option<f64>,
    /// μ: how much the threshold falls per unit of stretch rate, s.
    #[serde(default)]
    pub mu_s: Option<f64>,
    /// K₀: the reflex's stiffness at a stretch of 100 deg/s, N·m/rad.
    #[serde(default)]
    pub gain_nm_per_rad: Option<f64>,
    /// The reflex loop's delay, s.
    #[serde(default)]
    pub delay_s: Option<f64>,
    /// The reflex torque's activation time constant, s.
    #[serde(default)]
    pub activation_s: Option<f64>,
    /// Its saturation, N·m.
    #[serde(default)]
    pub max_nm: Option<f64>,
    /// The clasp-knife: the share kept once the stretch passes `release_deg` beyond the catch.
    #[serde(default)]
    pub release_fraction: Option<f64>,
    /// The stretch beyond the catch at which the reflex has released, deg.
    #[serde(default)]
    pub release_deg: Option<f64>,
}

/// `[patient.<joint>.rigidity]`: τ = −T_c tanh(ω/ω_ε) − ΔK(θ − θ₀) − ΔB ω (the elastic part
/// velocity-independent, the constant part nearly so; Endo et al. 2015, Parkinsons Dis
/// 2015:961790; magnitudes are the user's, none were published with the form).
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RigiditySection {
    /// T_c: a constant resistance against the motion, N·m.
    #[serde(default)]
    pub torque_nm: f64,
    /// ΔK: extra stiffness about the angle at the start, N·m/rad.
    #[serde(default)]
    pub stiffness_nm_per_rad: f64,
    /// ΔB: extra damping, N·m·s/rad.
    #[serde(default)]
    pub damping_nms_per_rad: f64,
}
