//! A `[limb]` scenario's model: the rig's URDF (`[model] urdf`, the bed and the elevators
//! alone) with the subject's limb written from `[limb]` and `[subject]`
//! ([`crate::human::limb`]), in the posture that sets gravity against the segment; the
//! exercise's range checked against the joint's normal range of motion
//! ([`crate::human::rom`]); the splint on its segment; and the towers placed for the joint
//! ([`super::placement`]).
//!
//! # Postures
//! The rig's plane is vertical and the limb turns in it above the bed, θ from +x (towards
//! pulley 2) counter-clockwise. A posture says which anatomical angle θ is (θ = θ₀ + the
//! joint's flexion, dorsiflexion at the ankle: every posture turns flexion counter-clockwise)
//! and which way gravity pulls in the rig's frame. Seated, the shank hangs below the knee: the
//! rig's frame is then the world turned upside down (its y down), and gravity pulls along +y in
//! it. Appendix A's Fig. A1 ("Types of exercises with ROMRES") is a picture whose caption says
//! no more than that; the text puts the patient on the bed ("the support point, which is the
//! bed", H_bed = 0.68 m). Side-lying (the hip's or the shoulder's abduction in a vertical
//! plane) is not offered: the plates give no abduction range, and abduction from the bed
//! (0–45° at the hip) lies where the cables cannot be kept perpendicular (θ near 0).

use super::placement::{self, Placement};
use crate::error::Result;
use crate::human::anthropometry::{Sex, HEIGHT_RANGE_M, MASS_RANGE_KG};
use crate::human::limb::{Limb, LimbJoint, UrdfNames};
use crate::human::patient::{PatientModel, PatientSection, Subject};
use crate::human::rom;
use crate::model::PlanarModel;
use crate::robots::romres::config::{LimbSection, RomresFile};
use crate::scenario::Scenario;

/// A posture of one joint's exercise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Posture {
    /// The joint.
    pub joint: LimbJoint,
    /// Its name in `[limb] posture`.
    pub name: &'static str,
    /// θ at the joint's neutral (0°), deg: θ = this + flexion.
    pub theta_at_neutral_deg: f64,
    /// Gravity pulls along +y of the rig's frame (the rig seen upside down).
    pub gravity_up: bool,
    /// The fixed segment's direction from the joint in the rig's frame (the trunk's, for the
    /// shoulder and the hip), deg.
    pub proximal_deg: f64,
    /// The side of the joint the body lies on (0: pulley 1's, −x; 1: pulley 2's), and the
    /// height above the joint, in the rig's frame, that it reaches there (m): a cable towards
    /// that side must stay above it (rehabsim's allowance, [`BODY_TOP_M`] for a segment lying
    /// level with the joint).
    pub body: (usize, f64),
    /// What the subject does, and what gravity does to the segment.
    pub description: &'static str,
}

/// How high above the joint's axis a segment lying level with it reaches, m: its half
/// thickness and a margin (rehabsim's allowance; the paper gives no clearances).
pub const BODY_TOP_M: f64 = 0.10;

/// Every posture offered.
pub const POSTURES: [Posture; 7] = [
    Posture {
        joint: LimbJoint::Elbow,
        name: "supine",
        theta_at_neutral_deg: 0.0,
        gravity_up: false,
        proximal_deg: 180.0,
        body: (0, BODY_TOP_M),
        description: "lying on the back, the upper arm on the bed, the forearm raised from it: θ is the elbow's flexion, and gravity pulls the forearm towards the bed, to extension below 90° and to flexion above",
    },
    Posture {
        joint: LimbJoint::Shoulder,
        name: "supine",
        theta_at_neutral_deg: 0.0,
        gravity_up: false,
        proximal_deg: 0.0,
        body: (1, BODY_TOP_M),
        description: "lying on the back, the arm raised from the side: θ is the shoulder's flexion, and gravity pulls the arm back to the bed, to the side below 90° and overhead above",
    },
    Posture {
        joint: LimbJoint::Knee,
        name: "seated",
        theta_at_neutral_deg: 0.0,
        gravity_up: true,
        proximal_deg: 180.0,
        body: (0, BODY_TOP_M),
        description: "sitting on the bed's edge, the thigh on it, the shank hanging: θ is the knee's flexion, and gravity pulls the shank towards hanging straight down (90°) from either side",
    },
    Posture {
        joint: LimbJoint::Knee,
        name: "prone",
        theta_at_neutral_deg: 0.0,
        gravity_up: false,
        proximal_deg: 180.0,
        body: (0, BODY_TOP_M),
        description: "lying face down, the thigh on the bed, the shank raised: θ is the knee's flexion, and gravity pulls the shank to the bed, to extension below 90° and to flexion above",
    },
    Posture {
        joint: LimbJoint::Knee,
        name: "supine",
        theta_at_neutral_deg: 90.0,
        gravity_up: false,
        proximal_deg: 270.0,
        body: (1, -0.43 + BODY_TOP_M),
        description: "lying on the back, the hip held at 90° with the thigh upright: θ is 90° plus the knee's flexion, and gravity pulls the shank from upright (0°) down towards the bed",
    },
    Posture {
        joint: LimbJoint::Hip,
        name: "supine",
        theta_at_neutral_deg: 0.0,
        gravity_up: false,
        proximal_deg: 180.0,
        body: (0, BODY_TOP_M),
        description: "lying on the back, the leg raised from the bed, the knee held: θ is the hip's flexion, and gravity pulls the leg to the bed",
    },
    Posture {
        joint: LimbJoint::Ankle,
        name: "supine",
        theta_at_neutral_deg: 90.0,
        gravity_up: false,
        proximal_deg: 180.0,
        body: (0, BODY_TOP_M),
        description: "lying on the back, the shank on the bed, the foot upright at neutral: θ is 90° plus the ankle's dorsiflexion, and gravity tips the foot away from upright either way",
    },
];

/// A `[limb]` scenario's limb, as set up.
#[derive(Clone, Debug, PartialEq)]
pub struct LimbSetup {
    /// The limb.
    pub limb: Limb,
    /// The posture.
    pub posture: Posture,
    /// Joint to splint, m.
    pub splint_m: f64,
    /// The joint's normal range of motion.
    pub rom: rom::Range,
    /// The towers.
    pub placement: Placement,
}

impl LimbSetup {
    /// Gravity in the rig's frame, m/s² (`g`: its magnitude).
    pub fn gravity_mps2(&self, g: f64) -> [f64; 2] {
        if self.posture.gravity_up {
            [0.0, g]
        } else {
            [0.0, -g]
        }
    }
}

/// The names the written limb's URDF gives its parts: the joint, the link and the frame
/// ROMRES addresses ([`super::Parts::find`]).
const NAMES: UrdfNames = UrdfNames {
    robot: "subject_limb",
    base: "limb_base",
    joint: "limb",
    link: "limb",
    splint: "splint",
};

/// The limb's joint damping, N·m·s/rad: the bundled URDFs' (the human's passive joint
/// properties come with the shared patient layer).
const LIMB_DAMPING: f64 = 0.005;

/// The nearest the splint may be to the joint, m.
const SPLINT_NEAREST_M: f64 = 0.02;

/// `value` (of `key`, in `unit`) within `range`, ends included (`what`: the range in words):
/// a number through [`Scenario::check_range`] first, then the range's ends.
fn within(
    scenario: &Scenario,
    key: &str,
    value: f64,
    (lo, hi): (f64, f64),
    unit: &str,
    what: &str,
) -> Result<()> {
    scenario.check_range(key, value, -1e6..1e6, &format!("a number ({unit})"))?;
    if value >= lo && value <= hi {
        return Ok(());
    }
    Err(scenario.error_at(
        key,
        format!("{key} = {value} {unit} is outside {what}, [{lo}, {hi}] {unit}"),
    ))
}

/// The joint of `[limb]`, with an error naming the key if it is none the configuration knows.
fn joint(scenario: &Scenario, sec: &LimbSection) -> Result<LimbJoint> {
    LimbJoint::parse(&sec.joint).ok_or_else(|| {
        let known: Vec<&str> = LimbJoint::ALL.iter().map(|j| j.name()).collect();
        scenario.error_at(
            "limb.joint",
            format!(
                "limb.joint = \"{}\": a joint the limb configuration does not know; it knows {}",
                sec.joint,
                known.join(", ")
            ),
        )
    })
}

/// The posture of `[limb]` for `joint`.
fn posture(scenario: &Scenario, sec: &LimbSection, joint: LimbJoint) -> Result<Posture> {
    let of_joint: Vec<&Posture> = POSTURES.iter().filter(|p| p.joint == joint).collect();
    of_joint
        .iter()
        .find(|p| p.name == sec.posture)
        .map(|p| **p)
        .ok_or_else(|| {
            let names: Vec<&str> = of_joint.iter().map(|p| p.name).collect();
            let names = match names.split_last() {
                Some((last, rest)) if !rest.is_empty() => {
                    format!("{} or {last}", rest.join(", "))
                }
                _ => names.join(""),
            };
            scenario.error_at(
                "limb.posture",
                format!(
                    "limb.posture = \"{}\" is not a posture of the {} exercise; it is done {}",
                    sec.posture,
                    joint.name(),
                    names
                ),
            )
        })
}

/// The subject's limb, with every number of `[subject]` and `held_deg` checked.
fn subject_limb(
    scenario: &Scenario,
    file: &RomresFile,
    limb: &LimbSection,
    joint: LimbJoint,
) -> Result<Limb> {
    let sec = limb.held_deg;
    let Some(subject) = &file.subject else {
        return Err(scenario.error_at(
            "limb",
            "[limb] writes the limb of a [subject] (mass_kg, height_m, sex), and there is none",
        ));
    };
    let sex = match subject.sex.as_str() {
        "male" => Sex::Male,
        "female" => Sex::Female,
        other => {
            return Err(scenario.error_at(
                "subject.sex",
                format!("subject.sex = \"{other}\": de Leva's rows are \"male\" and \"female\""),
            ))
        }
    };
    for (key, v, range, unit) in [
        ("subject.mass_kg", subject.mass_kg, MASS_RANGE_KG, "kg"),
        ("subject.height_m", subject.height_m, HEIGHT_RANGE_M, "m"),
    ] {
        within(
            scenario,
            key,
            v,
            range,
            unit,
            "the anthropometric tables' adult range",
        )?;
    }
    let held = match (joint.held_joint(), sec) {
        (None, Some(_)) => {
            return Err(scenario.error_at(
                "limb.held_deg",
                format!(
                    "limb.held_deg: the {} exercise holds no joint beyond it (only the shoulder's holds the elbow, and the hip's the knee)",
                    joint.name()
                ),
            ))
        }
        (Some(held), Some(deg)) => {
            let r = rom::normal(held)?;
            let what = format!("the held {held}'s normal flexion ({})", rom::SOURCE);
            within(scenario, "limb.held_deg", deg, (r.deg[0].max(0.0), r.deg[1]), "deg", &what)?;
            deg
        }
        _ => 0.0,
    };
    Limb::of_subject(joint, sex, subject.mass_kg, subject.height_m, held)
}

/// The exercise's range against the joint's normal range: each end, as the anatomical angle
/// the posture makes it, within the range (ends included).
fn check_rom(scenario: &Scenario, file: &RomresFile, p: &Posture, r: &rom::Range) -> Result<()> {
    let ex = &file.exercise;
    for (key, theta) in [
        ("exercise.theta_min_deg", ex.theta_min_deg),
        ("exercise.theta_max_deg", ex.theta_max_deg),
        ("initial.limb_deg", file.initial.limb_deg),
    ] {
        let anatomical = theta - p.theta_at_neutral_deg;
        if !r.contains(anatomical) {
            return Err(scenario.error_at(
                key,
                format!(
                    "{key} = {theta} deg is {} ({} {}: θ = {}), outside the {}'s normal range of motion, {}, as {} carries it",
                    r.describe(anatomical),
                    p.joint.name(),
                    p.name,
                    if p.theta_at_neutral_deg == 0.0 {
                        format!("the {}'s {}", p.joint.name(), r.positive_motion)
                    } else {
                        format!("{}° + the {}'s {}", p.theta_at_neutral_deg, p.joint.name(), r.positive_motion)
                    },
                    p.joint.name(),
                    r.describe_range(),
                    rom::TABLE_FILE
                ),
            ));
        }
    }
    Ok(())
}

/// Resolves `[limb]`: the rig with the subject's limb in the posture, checked, and the limb's
/// set-up; the towers are placed later ([`place`]), once the model's parts are found.
pub fn resolve(
    scenario: &Scenario,
    file: &RomresFile,
    sec: &LimbSection,
) -> Result<(PlanarModel, LimbSetup)> {
    let joint = joint(scenario, sec)?;
    let posture = posture(scenario, sec, joint)?;
    let limb = subject_limb(scenario, file, sec, joint)?;
    let seg = limb.splint_segment_m;
    let segment = joint.splint_segment();
    scenario.check_range(
        "limb.splint_m",
        sec.splint_m,
        SPLINT_NEAREST_M..10.0,
        &format!(
            "a distance along the {segment} from the {} (m)",
            joint.name()
        ),
    )?;
    if sec.splint_m > seg {
        return Err(scenario.error_at(
            "limb.splint_m",
            format!(
                "limb.splint_m = {} m puts the splint beyond the {segment}: this subject's {segment} is {seg:.3} m from the {} (scaled to [subject]'s stature); the splint goes on it, {SPLINT_NEAREST_M} to {seg:.3} m from the joint",
                sec.splint_m,
                joint.name()
            ),
        ));
    }
    let range = rom::normal(joint.name())?;
    for (key, v) in [
        ("exercise.theta_min_deg", file.exercise.theta_min_deg),
        ("exercise.theta_max_deg", file.exercise.theta_max_deg),
    ] {
        scenario.check_range(key, v, 1.0..179.0, "a limb angle from the bed (deg)")?;
    }
    check_rom(scenario, file, &posture, &range)?;
    let rig = scenario.load_urdf("model.urdf", &file.model.urdf)?;
    if rig.joint_index("limb").is_some() {
        return Err(scenario.error_at(
            "model.urdf",
            format!(
                "model.urdf = \"{}\" holds a limb (joint 'limb'); with [limb] it must be the rig alone (urdf/romres_rig.urdf), the limb being written from [limb] and [subject]",
                file.model.urdf
            ),
        ));
    }
    // The joint's end stops: its normal range, where the bed (θ = 0 or 180°) does not stop it
    // first.
    let stop = |deg: f64| {
        (deg + posture.theta_at_neutral_deg)
            .clamp(0.0, 180.0)
            .to_radians()
    };
    let urdf = limb.urdf(
        &NAMES,
        sec.splint_m,
        [stop(range.deg[0]), stop(range.deg[1])],
        LIMB_DAMPING,
    );
    let written =
        crate::model::urdf::load_str(&urdf, "the limb (written from [limb] and [subject])")?;
    let model = PlanarModel::combine(&[rig, written])?;
    let setup = LimbSetup {
        limb,
        posture,
        splint_m: sec.splint_m,
        rom: range,
        placement: Placement {
            pulley_x_m: [0.0; 2],
            zero_above_joint_m: [0.0; 2],
            reach_m: [0.0; 2],
            span_m: [0.0; 2],
        },
    };
    Ok((model, setup))
}

/// Places the towers for the limb over the exercise's range and moves the elevators' origins
/// there (`elevator`: their joints in `model`).
pub fn place(
    scenario: &Scenario,
    file: &RomresFile,
    model: &mut PlanarModel,
    elevator: [usize; 2],
    travel_m: [[f64; 2]; 2],
    setup: &mut LimbSetup,
) -> Result<()> {
    let outline = setup.limb.outline();
    let limb = placement::Limb {
        joint: setup.limb.joint.name(),
        splint_m: setup.splint_m,
        outline: &outline,
        body: setup.posture.body,
    };
    let ex = &file.exercise;
    let p = placement::place(
        scenario,
        &limb,
        [ex.theta_min_deg, ex.theta_max_deg],
        travel_m,
        &file.model.urdf,
    )?;
    for i in 0..2 {
        model.joints[elevator[i]].parent_from_joint.translation =
            [p.pulley_x_m[i], p.zero_above_joint_m[i]];
    }
    setup.placement = p;
    Ok(())
}

/// `[patient]` on the limb's joint: the patient layer's model of `[limb]`'s joint, of its
/// `[subject]` (`None` when the section asks for nothing). A joint section for another joint is
/// an error naming the key; so is a `[patient]` without `[limb]` (a URDF's limb, the dummy arm
/// or the identified subject, is no joint the patient layer knows).
pub fn patient_model(
    scenario: &Scenario,
    file: &RomresFile,
    limb: Option<&LimbSetup>,
) -> Result<Option<PatientModel>> {
    let (Some(l), Some(subject)) = (limb, file.subject.as_ref()) else {
        if file.patient != PatientSection::default() {
            return Err(scenario.error_at(
                "patient",
                "[patient] acts on the joint of [limb] (with its [subject]), and there is no [limb]: the URDF's limb is no joint the patient layer knows",
            ));
        }
        return Ok(None);
    };
    let sex = if subject.sex == "female" {
        Sex::Female
    } else {
        Sex::Male
    };
    let who = Subject {
        mass_kg: subject.mass_kg,
        height_m: subject.height_m,
        sex,
    };
    let robot = format!("ROMRES {} exercise", l.posture.joint.name());
    PatientModel::resolve(scenario, &file.patient, &robot, &[l.posture.joint], who)
}
