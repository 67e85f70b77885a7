//! Patients who react: one layer of joint-level models, the same for every robot.
//!
//! A robot's own model of what the person does (the cable leg's Appendix-B patient or its
//! active-resistive driver, the six-bar's walker, ROMRES's subject) asks for a voluntary torque
//! at each joint; this layer adds what the person's body does whether they mean it or not, and
//! limits what they can mean:
//! - passive tissue with end-range stiffening ([`tissue`]: Riener & Edrich 1999 for the leg);
//! - spasticity, a velocity-dependent stretch reflex with its delay, catch and clasp-knife
//!   release, from a clinical grade ([`reflex`]);
//! - rigidity, a raised velocity-independent resistance (Endo et al. 2015's form);
//! - weakness, the voluntary torque limited to a share of a healthy torque–angle–velocity
//!   surface ([`strength`]: Anderson et al. 2007 for the leg);
//! - voluntary effort that answers late (a reaction delay) and not always (intermittent
//!   participation: engaged and disengaged episodes of exponential length, a choice of ours);
//! - fatigue, the voluntary capacity falling with work and recovering at rest ([`fatigue`]: Xia
//!   & Frey Law 2008).
//!
//! The scenario's `[patient]` section ([`config`]) has the same keys for every robot; a robot
//! names the joints it moves ([`PatientModel::resolve`]), and a joint it does not have is an
//! error naming the key. The model is immutable ([`PatientModel`]); what a run changes is a
//! [`PatientState`]. Angles are anatomical, rad: flexion (at the ankle dorsiflexion) positive;
//! torques are N·m, positive flexing.

pub mod config;
pub mod fatigue;
pub mod reflex;
mod resolve;
pub mod strength;
pub mod tissue;

pub use config::PatientSection;

use crate::cosim::noise::{self, Delay};
use crate::error::Result;
use crate::human::anthropometry::Sex;
use crate::scenario::Scenario;
use config::{JointSection, Side};
use fatigue::{Fatigue, Pool};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use reflex::{Reflex, ReflexState};
use strength::Strength;
use tissue::Tissue;

/// The joints the patient layer knows: those a one-joint exercise moves.
pub use crate::human::limb::LimbJoint;

/// A lower-limb joint's slot in Riener & Edrich's posture (hip, knee, ankle).
fn posture_slot(j: LimbJoint) -> Option<usize> {
    match j {
        LimbJoint::Hip => Some(0),
        LimbJoint::Knee => Some(1),
        LimbJoint::Ankle => Some(2),
        _ => None,
    }
}

/// The subject whose joints these are (for the strength surfaces).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Subject {
    /// Body mass, kg.
    pub mass_kg: f64,
    /// Stature, m.
    pub height_m: f64,
    /// Sex.
    pub sex: Sex,
}

impl From<&crate::human::anthropometry::SubjectSection> for Subject {
    fn from(s: &crate::human::anthropometry::SubjectSection) -> Subject {
        Subject {
            mass_kg: s.mass_kg,
            height_m: s.height_m,
            sex: s.sex,
        }
    }
}

/// The first time a stream of the patient layer's own draws is seeded at (intermittent
/// participation); robots keep [`noise::stream::PATIENT`] for their own patient models.
pub const PARTICIPATION_STREAM: u64 = 5;

/// The time the voluntary torque takes to fade or return when participation changes, s.
pub const PARTICIPATION_RAMP_S: f64 = 0.1;

/// Rigidity's speed below which its constant part fades through zero, rad/s.
pub const RIGIDITY_SMOOTHING_RADPS: f64 = 0.05;

/// One joint's model.
#[derive(Clone, Debug, PartialEq)]
pub struct JointModel {
    /// Which joint.
    pub joint: LimbJoint,
    /// Its passive tissue, if the patient layer models it.
    pub tissue: Option<Tissue>,
    /// Its spastic group's reflex, if spastic.
    pub reflex: Option<Reflex>,
    /// Rigidity: T_c (N·m), ΔK (N·m/rad), ΔB (N·m·s/rad).
    pub rigidity: Option<[f64; 3]>,
    /// Its healthy capacity.
    pub healthy: Strength,
    /// Weakness: the share of the healthy capacity, (0, 1].
    pub strength: f64,
    /// Fatigue's rates, when fatigue is on.
    pub fatigue: Option<Fatigue>,
}

/// The patient (the model: what the scenario describes).
#[derive(Clone, Debug, PartialEq)]
pub struct PatientModel {
    /// The joints in the robot's order.
    pub joints: Vec<JointModel>,
    /// The voluntary torque's reaction delay, s.
    pub reaction_delay_s: f64,
    /// Engaged and disengaged mean durations, s.
    pub participation: Option<[f64; 2]>,
    /// Which leg of a bilateral device.
    pub side: Side,
}

/// What the robot tells the layer about one joint at a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointInput {
    /// Anatomical angle, rad.
    pub angle_rad: f64,
    /// Its rate, rad/s.
    pub rate_radps: f64,
    /// The voluntary torque the person's own model asks for now, N·m.
    pub voluntary_nm: f64,
}

/// What the layer gives one joint at a step, N·m (positive flexes).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointTorques {
    /// Passive tissue.
    pub passive_nm: f64,
    /// The stretch reflex.
    pub reflex_nm: f64,
    /// Rigidity.
    pub rigidity_nm: f64,
    /// The voluntary torque as delivered (late, gated, limited by weakness and fatigue).
    pub voluntary_nm: f64,
    /// The capacity in the direction asked, N·m.
    pub capacity_nm: f64,
    /// The fatigue model's residual capacity RC (1 without fatigue).
    pub residual_capacity: f64,
    /// Whether the reflex's drive is on.
    pub reflex_active: bool,
}

impl JointTorques {
    /// Everything the body gives the joint.
    pub fn total_nm(&self) -> f64 {
        self.passive_nm + self.reflex_nm + self.rigidity_nm + self.voluntary_nm
    }
}

/// A run's state of the patient.
#[derive(Clone, Debug)]
pub struct PatientState {
    reflex: Vec<Option<ReflexState>>,
    pool: Vec<Pool>,
    voluntary: Vec<Delay<f64>>,
    rigidity_rest: Vec<f64>,
    rng: ChaCha8Rng,
    engaged: bool,
    next_switch_s: f64,
    gate: f64,
    /// The torques of the last step, per joint.
    pub out: Vec<JointTorques>,
}

impl PatientState {
    /// The first time any joint's reflex drive turned on, s.
    pub fn reflex_onset_s(&self) -> Option<f64> {
        self.reflex
            .iter()
            .flatten()
            .filter_map(|r| r.first_onset_s)
            .reduce(f64::min)
    }

    /// Whether the person is engaged now (always, without intermittent participation).
    pub fn engaged(&self) -> bool {
        self.engaged
    }
}

/// The joint's section of `[patient]`.
fn section_of(p: &PatientSection, j: LimbJoint) -> Option<&JointSection> {
    match j {
        LimbJoint::Hip => p.hip.as_ref(),
        LimbJoint::Knee => p.knee.as_ref(),
        LimbJoint::Ankle => p.ankle.as_ref(),
        LimbJoint::Elbow => p.elbow.as_ref(),
        LimbJoint::Shoulder => p.shoulder.as_ref(),
    }
}

impl PatientModel {
    /// The patient of `section` for a robot whose human joints are `joints` (its order), of
    /// `subject`; `None` when the section asks for nothing. `robot` names the robot in errors;
    /// a joint section for a joint the robot does not have is an error naming the key.
    pub fn resolve(
        scenario: &Scenario,
        section: &PatientSection,
        robot: &str,
        joints: &[LimbJoint],
        subject: Subject,
    ) -> Result<Option<PatientModel>> {
        let names: Vec<&str> = joints.iter().map(|j| j.name()).collect();
        for j in LimbJoint::ALL {
            if section_of(section, j).is_some() && !joints.contains(&j) {
                return Err(scenario.error_at(
                    &format!("patient.{}", j.name()),
                    format!(
                        "patient.{}: the {robot} moves no {} (its joints: {})",
                        j.name(),
                        j.name(),
                        names.join(", ")
                    ),
                ));
            }
        }
        scenario.check_all(
            "patient",
            &[(
                "reaction_delay_s",
                section.reaction_delay_s,
                0.0..2.0,
                "a delay (s)",
            )],
        )?;
        if !["18-25", "55-65", ">65"].contains(&section.age_group.as_str()) {
            return Err(scenario.error_at(
                "patient.age_group",
                format!(
                    "patient.age_group = \"{}\": expected \"18-25\", \"55-65\" or \">65\" (the groups of Anderson et al. 2007)",
                    section.age_group
                ),
            ));
        }
        let participation = match &section.participation {
            Some(p) => {
                scenario.check_all(
                    "patient.participation",
                    &[
                        (
                            "engaged_mean_s",
                            p.engaged_mean_s,
                            1e-2..1e5,
                            "a duration (s)",
                        ),
                        (
                            "disengaged_mean_s",
                            p.disengaged_mean_s,
                            1e-2..1e5,
                            "a duration (s)",
                        ),
                    ],
                )?;
                Some([p.engaged_mean_s, p.disengaged_mean_s])
            }
            None => None,
        };
        let mut models = Vec::new();
        for &j in joints {
            let js = section_of(section, j).cloned().unwrap_or_default();
            models.push(resolve::joint_model(scenario, section, j, &js, subject)?);
        }
        let nothing = models.iter().all(|m| {
            m.tissue.is_none()
                && m.reflex.is_none()
                && m.rigidity.is_none()
                && m.strength == 1.0
                && m.fatigue.is_none()
        }) && section.reaction_delay_s == 0.0
            && participation.is_none();
        if nothing {
            return Ok(None);
        }
        Ok(Some(PatientModel {
            joints: models,
            reaction_delay_s: section.reaction_delay_s,
            participation,
            side: section.side,
        }))
    }

    /// A state at rest at the joints' `angles` (rad), for steps of `dt_s`, its own draws on
    /// `seed`'s participation stream.
    pub fn start(&self, seed: u64, angles: &[f64], dt_s: f64) -> PatientState {
        let delay = (self.reaction_delay_s / dt_s).round() as usize;
        let mut rng = noise::rng(seed, PARTICIPATION_STREAM);
        let next_switch_s = match self.participation {
            Some([on, _]) => exponential(&mut rng, on),
            None => f64::INFINITY,
        };
        PatientState {
            reflex: self
                .joints
                .iter()
                .zip(angles)
                .map(|(m, &a)| m.reflex.as_ref().map(|r| r.start(a, dt_s)))
                .collect(),
            pool: vec![Pool::default(); self.joints.len()],
            voluntary: self.joints.iter().map(|_| Delay::new(delay)).collect(),
            rigidity_rest: angles.to_vec(),
            rng,
            engaged: true,
            next_switch_s,
            gate: 1.0,
            out: vec![JointTorques::default(); self.joints.len()],
        }
    }

    /// One step of `dt_s` at time `t_s`: the torques of every joint into `state.out`, from
    /// the joints' angles, rates and the voluntary torques asked (`inputs`, the robot's order).
    pub fn step(&self, state: &mut PatientState, t_s: f64, dt_s: f64, inputs: &[JointInput]) {
        self.participate(state, t_s, dt_s);
        let mut posture = [0.0; 3];
        for (m, i) in self.joints.iter().zip(inputs) {
            if let Some(k) = posture_slot(m.joint) {
                posture[k] = i.angle_rad;
            }
        }
        for (k, (m, input)) in self.joints.iter().zip(inputs).enumerate() {
            let (angle, rate) = (input.angle_rad, input.rate_radps);
            let mut out = JointTorques {
                residual_capacity: 1.0,
                ..JointTorques::default()
            };
            if let Some(t) = &m.tissue {
                out.passive_nm = t.moment_nm(posture, angle, rate);
            }
            if let (Some(r), Some(rs)) = (&m.reflex, state.reflex[k].as_mut()) {
                out.reflex_nm = r.step(rs, t_s, dt_s, angle, rate);
                out.reflex_active = rs.active;
            }
            if let Some([tc, dk, db]) = m.rigidity {
                out.rigidity_nm = -tc * (rate / RIGIDITY_SMOOTHING_RADPS).tanh()
                    - dk * (angle - state.rigidity_rest[k])
                    - db * rate;
            }
            // The voluntary torque: asked, then late, then gated, then limited.
            let asked = state.voluntary[k].push(input.voluntary_nm) * state.gate;
            let healthy = m.healthy.capacity_nm(asked, angle, rate);
            if let Some(f) = &m.fatigue {
                let tl = if healthy > 0.0 {
                    asked.abs() / (m.strength * healthy)
                } else {
                    0.0
                };
                f.step(&mut state.pool[k], tl, dt_s);
                out.residual_capacity = state.pool[k].capacity();
            }
            out.capacity_nm = m.strength * healthy * out.residual_capacity;
            out.voluntary_nm = asked.clamp(-out.capacity_nm, out.capacity_nm);
            state.out[k] = out;
        }
    }

    /// Intermittent participation: switch episodes when their time comes, and ramp the gate.
    fn participate(&self, state: &mut PatientState, t_s: f64, dt_s: f64) {
        if let Some([on, off]) = self.participation {
            while t_s >= state.next_switch_s {
                state.engaged = !state.engaged;
                let mean = if state.engaged { on } else { off };
                state.next_switch_s += exponential(&mut state.rng, mean);
            }
            let target = if state.engaged { 1.0 } else { 0.0 };
            let step = dt_s / PARTICIPATION_RAMP_S;
            state.gate += (target - state.gate).clamp(-step, step);
        }
    }
}

/// An exponentially distributed duration of mean `mean_s`.
fn exponential(rng: &mut ChaCha8Rng, mean_s: f64) -> f64 {
    let u: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    -mean_s * u.ln()
}

/// Tardieu's V3, "as fast as possible", in rehabsim's stretch test: 180 deg/s.
pub const STRETCH_TEST_V3_RADPS: f64 = std::f64::consts::PI;

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[derive(serde::Deserialize)]
    #[allow(dead_code)]
    struct File {
        scenario: crate::scenario::Meta,
        #[serde(default)]
        patient: PatientSection,
    }

    fn resolve(text: &str, joints: &[LimbJoint]) -> Result<Option<PatientModel>> {
        let full = format!("[scenario]\nname = \"t\"\nrobot = \"none\"\nduration_s = 1.0\n{text}");
        let s = Scenario::from_text(&full, "t.toml", Path::new("."), &[])?;
        let f: File = s.parse()?;
        let subject = Subject {
            mass_kg: 75.0,
            height_m: 1.75,
            sex: Sex::Male,
        };
        PatientModel::resolve(&s, &f.patient, "test rig", joints, subject)
    }

    #[test]
    fn a_section_asking_nothing_is_no_patient_and_a_missing_joint_is_an_error() {
        assert_eq!(resolve("", &[LimbJoint::Knee]).unwrap(), None);
        let e = resolve(
            "[patient.ankle]\nmas = 2",
            &[LimbJoint::Hip, LimbJoint::Knee],
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("t.toml") && e.contains("patient.ankle") && e.contains("hip, knee"),
            "{e}"
        );
        for (text, key) in [
            ("[patient.knee]\nmas = 5", "patient.knee.mas"),
            ("[patient.knee]\nmas = \"2+\"", "patient.knee.mas"),
            ("[patient.knee]\nstrength = 0.0", "patient.knee.strength"),
            ("[patient.knee]\nstrength = 1.5", "patient.knee.strength"),
            (
                "[patient.knee]\nmas = 2\nreflex = { delay_s = 0.0 }",
                "patient.knee.reflex.delay_s",
            ),
            (
                "[patient]\nreaction_delay_s = -0.1",
                "patient.reaction_delay_s",
            ),
        ] {
            let e = resolve(text, &[LimbJoint::Knee]).unwrap_err().to_string();
            assert!(e.contains(key) && e.contains("t.toml"), "{text}: {e}");
        }
        // A grade off the scale is quoted as written.
        for (text, written) in [
            ("[patient.knee]\nmas = 5", "mas = 5:"),
            ("[patient.knee]\nmas = \"2+\"", "mas = \"2+\":"),
        ] {
            let e = resolve(text, &[LimbJoint::Knee]).unwrap_err().to_string();
            assert!(e.contains(written), "{text}: {e}");
        }
    }

    #[test]
    fn weakness_and_fatigue_limit_the_voluntary_torque_and_participation_is_seeded() {
        let m = resolve(
            "[patient]\nfatigue = true\n[patient.knee]\nstrength = 0.3",
            &[LimbJoint::Knee],
        )
        .unwrap()
        .unwrap();
        let dt = 1e-3;
        let mut st = m.start(1, &[0.5], dt);
        let input = [JointInput {
            angle_rad: 0.5,
            rate_radps: 0.0,
            voluntary_nm: -500.0,
        }];
        m.step(&mut st, 0.0, dt, &input);
        let healthy = m.joints[0].healthy.capacity_nm(-1.0, 0.5, 0.0);
        let first = st.out[0];
        assert!((first.voluntary_nm + 0.3 * healthy * first.residual_capacity).abs() < 1e-9);
        // Holding the most it can, the knee tires: its capacity falls.
        for k in 1..30_000 {
            m.step(&mut st, k as f64 * dt, dt, &input);
        }
        assert!(st.out[0].residual_capacity < 0.9, "{:?}", st.out[0]);
        assert!(st.out[0].voluntary_nm > first.voluntary_nm);
        // Intermittent participation: the same seed, the same episodes.
        let p = resolve(
            "[patient]\nparticipation = { engaged_mean_s = 2.0, disengaged_mean_s = 0.5 }",
            &[LimbJoint::Elbow],
        )
        .unwrap()
        .unwrap();
        let episodes = |seed: u64| {
            let mut s = p.start(seed, &[1.0], dt);
            (0..20_000)
                .map(|k| {
                    p.step(
                        &mut s,
                        k as f64 * dt,
                        dt,
                        &[JointInput {
                            angle_rad: 1.0,
                            rate_radps: 0.0,
                            voluntary_nm: 5.0,
                        }],
                    );
                    s.engaged()
                })
                .collect::<Vec<_>>()
        };
        let a = episodes(3);
        assert_eq!(a, episodes(3));
        assert_ne!(a, episodes(4));
        let off = a.iter().filter(|e| !**e).count() as f64 / a.len() as f64;
        assert!(off > 0.02 && off < 0.6, "disengaged {off} of the time");
    }
}
