//! A subject's limb for a one-joint exercise: the segments the joint moves, held together as
//! one rigid body (the joints beyond it immobilised, as an exercise robot's immobiliser holds
//! them), their mass, centre of mass and inertia from de Leva (1996) scaled to the subject, and
//! the limb as a URDF.
//!
//! # The chains
//! | joint | what it moves | the splint's segment | held |
//! |---|---|---|---|
//! | elbow | forearm and hand (the wrist straight) | forearm and hand | |
//! | shoulder | upper arm, forearm, hand | upper arm | the elbow, at `held_deg` of flexion |
//! | knee | shank and foot | shank | |
//! | hip | thigh, shank, foot | thigh | the knee, at `held_deg` of flexion |
//! | ankle | foot | foot | |
//!
//! # The body frame
//! x along the splint's segment from the joint, y its normal on the side the joint flexes
//! towards: flexion (dorsiflexion at the ankle) turns the body counter-clockwise. Elbow
//! flexion turns the forearm the same way as shoulder flexion turns the arm (both bring the
//! hand forwards); knee flexion turns the shank the other way from hip flexion (it brings the
//! foot backwards).
//!
//! # Lengths
//! The leg's segments through [`anthropometry::segment`] (Winter's fractions of stature); the
//! arm's are de Leva's mean lengths scaled by stature
//! (`assets/arm_segment_lengths_de_leva_1996.csv`), between the endpoints de Leva's mass,
//! centre and radius-of-gyration percentages refer to.
//!
//! # Known simplifications
//! - The foot, moved by the knee or the hip, is lumped at the ankle with its own inertia (its
//!   centre is a few centimetres forward of and below the ankle), as [`super::leg`] lumps it;
//!   for the limb's outline it points forwards from the ankle, square to the shank (the ankle
//!   at neutral), the ankle over its heel.
//! - The foot moved by the ankle turns about a point over the heel on its long axis: de
//!   Leva's foot runs heel to toe tip, and the ankle's centre, some 5 cm forward of the heel
//!   and 7 cm above the sole, is not in the tables. Its centre of mass is then 44 % of the
//!   foot's length from the joint, which overstates its lever by a few centimetres.

use super::anthropometry::{self, Segment, Sex, DE_LEVA, HEIGHT_RANGE_M, MASS_RANGE_KG};
use crate::error::{Error, Result};
use std::f64::consts::FRAC_PI_2;

/// The bundled arm lengths.
pub const ARM_LENGTHS: &str = include_str!("../../assets/arm_segment_lengths_de_leva_1996.csv");
const ARM_LENGTHS_FILE: &str = "assets/arm_segment_lengths_de_leva_1996.csv";

/// The joint an exercise moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LimbJoint {
    /// Elbow flexion–extension.
    Elbow,
    /// Shoulder flexion–extension.
    Shoulder,
    /// Knee flexion–extension.
    Knee,
    /// Hip flexion–extension.
    Hip,
    /// Ankle dorsiflexion–plantarflexion.
    Ankle,
}

impl LimbJoint {
    /// Every joint, in the order the messages list them.
    pub const ALL: [LimbJoint; 5] = [
        LimbJoint::Elbow,
        LimbJoint::Shoulder,
        LimbJoint::Knee,
        LimbJoint::Hip,
        LimbJoint::Ankle,
    ];

    /// The joint's name (`knee`), as scenarios and the range-of-motion table write it.
    pub fn name(self) -> &'static str {
        match self {
            LimbJoint::Elbow => "elbow",
            LimbJoint::Shoulder => "shoulder",
            LimbJoint::Knee => "knee",
            LimbJoint::Hip => "hip",
            LimbJoint::Ankle => "ankle",
        }
    }

    /// The joint called `name`.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|j| j.name() == name)
    }

    /// The segment the splint goes on, in words.
    pub fn splint_segment(self) -> &'static str {
        match self {
            LimbJoint::Elbow => "forearm and hand",
            LimbJoint::Shoulder => "upper arm",
            LimbJoint::Knee => "shank",
            LimbJoint::Hip => "thigh",
            LimbJoint::Ankle => "foot",
        }
    }

    /// The joint beyond it that the immobiliser holds, if any.
    pub fn held_joint(self) -> Option<&'static str> {
        match self {
            LimbJoint::Shoulder => Some("elbow"),
            LimbJoint::Hip => Some("knee"),
            _ => None,
        }
    }

    /// The fixed segment the joint turns on, in words, if it is one segment (the shoulder and
    /// the hip turn on the trunk).
    pub fn proximal_segment(self) -> Option<&'static str> {
        match self {
            LimbJoint::Elbow => Some("upper arm"),
            LimbJoint::Knee => Some("thigh"),
            LimbJoint::Ankle => Some("shank"),
            _ => None,
        }
    }
}

/// One segment of the limb, placed in the body frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    /// de Leva's name (`Forearm`).
    pub name: &'static str,
    /// The segment (its centre of mass along it from its proximal end).
    pub segment: Segment,
    /// Its proximal end in the body frame, m.
    pub start_m: [f64; 2],
    /// Its direction in the body frame, rad.
    pub angle_rad: f64,
}

impl Part {
    /// A point `along_m` along the segment, in the body frame.
    fn at(&self, along_m: f64) -> [f64; 2] {
        let (s, c) = self.angle_rad.sin_cos();
        [self.start_m[0] + along_m * c, self.start_m[1] + along_m * s]
    }
}

/// A subject's limb: what its joint moves, as one rigid body.
#[derive(Clone, Debug, PartialEq)]
pub struct Limb {
    /// The joint.
    pub joint: LimbJoint,
    /// The segments it moves, in the body frame.
    pub parts: Vec<Part>,
    /// The length of the segment the splint goes on, m.
    pub splint_segment_m: f64,
    /// The length of the fixed segment the joint turns on (for a picture), m.
    pub proximal_m: Option<f64>,
    /// The held joint's angle, deg (0 where nothing is held).
    pub held_deg: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass in the body frame, m.
    pub com_m: [f64; 2],
    /// Moment of inertia about the centre of mass, normal to the plane, kg·m².
    pub inertia_kgm2: f64,
}

/// The names the limb's URDF gives its parts.
#[derive(Clone, Copy, Debug)]
pub struct UrdfNames<'a> {
    /// `<robot name>`.
    pub robot: &'a str,
    /// The fixed root link the joint hangs from.
    pub base: &'a str,
    /// The revolute joint.
    pub joint: &'a str,
    /// The moving link.
    pub link: &'a str,
    /// The splint's frame (a massless link on a fixed joint).
    pub splint: &'a str,
}

/// A subject's arm segment: de Leva's mean length scaled by stature, and its row of the mass
/// table.
fn arm_segment(name: &str, sex: Sex, mass_kg: f64, height_m: f64) -> Result<Segment> {
    let tag = match sex {
        Sex::Male => "M",
        Sex::Female => "F",
    };
    let err = |file: &str, m: String| Error::Scenario {
        file: file.into(),
        message: m,
    };
    let row = |text: &str, file: &str, cols: [usize; 3]| -> Result<[f64; 3]> {
        let line = text
            .lines()
            .filter(|l| !l.starts_with('#'))
            .find(|l| {
                let c: Vec<&str> = l.split(',').collect();
                c.first() == Some(&name) && c.contains(&tag)
            })
            .ok_or_else(|| err(file, format!("no row for segment '{name}', sex {tag}")))?;
        let c: Vec<&str> = line.split(',').collect();
        let num = |i: usize| {
            c.get(i)
                .and_then(|x| x.trim().parse::<f64>().ok())
                .ok_or_else(|| err(file, format!("{name}: not a number in column {i}")))
        };
        Ok([num(cols[0])?, num(cols[1])?, num(cols[2])?])
    };
    // segment,sex,length_mm,stature_mm; segment,origin,other,sex,mass_pct,com_pct,rg_sag_pct.
    let [length_mm, stature_mm, _] = row(ARM_LENGTHS, ARM_LENGTHS_FILE, [2, 3, 3])?;
    let [mass_pct, com_pct, rg_pct] =
        row(DE_LEVA, "assets/anthropometry_de_leva_1996.csv", [4, 5, 6])?;
    let length = length_mm / stature_mm * height_m;
    let mass = mass_pct / 100.0 * mass_kg;
    let rg = rg_pct / 100.0 * length;
    Ok(Segment {
        length_m: length,
        mass_kg: mass,
        com_m: com_pct / 100.0 * length,
        inertia_kgm2: mass * rg * rg,
    })
}

/// A part `name` of `segment` from `start_m` in direction `angle_rad`.
fn part(name: &'static str, segment: Segment, start_m: [f64; 2], angle_rad: f64) -> Part {
    Part {
        name,
        segment,
        start_m,
        angle_rad,
    }
}

impl Limb {
    /// The limb that `joint` moves in a subject of `mass_kg` and `height_m`, the held joint
    /// (the elbow for the shoulder, the knee for the hip) at `held_deg` of flexion (ignored
    /// where nothing is held). A mass or stature outside the tables' adult range is an error.
    pub fn of_subject(
        joint: LimbJoint,
        sex: Sex,
        mass_kg: f64,
        height_m: f64,
        held_deg: f64,
    ) -> Result<Limb> {
        let out = |what: &str, v: f64, (lo, hi): (f64, f64)| Error::Scenario {
            file: "subject".into(),
            message: format!(
                "a {what} of {v} is outside the anthropometric tables' adult range [{lo}, {hi}]"
            ),
        };
        if !(MASS_RANGE_KG.0..=MASS_RANGE_KG.1).contains(&mass_kg) {
            return Err(out("body mass (kg)", mass_kg, MASS_RANGE_KG));
        }
        if !(HEIGHT_RANGE_M.0..=HEIGHT_RANGE_M.1).contains(&height_m) {
            return Err(out("stature (m)", height_m, HEIGHT_RANGE_M));
        }
        let keys = ("subject.mass_kg", "subject.height_m");
        let leg = |name| anthropometry::segment(name, sex, mass_kg, height_m, keys);
        let arm = |name| arm_segment(name, sex, mass_kg, height_m);
        let held = if joint.held_joint().is_some() {
            held_deg
        } else {
            0.0
        };
        let bend = held.to_radians();
        let (parts, proximal) = match joint {
            LimbJoint::Elbow => {
                let (f, h) = (arm("Forearm")?, arm("Hand")?);
                let lf = f.length_m;
                let parts = vec![
                    part("Forearm", f, [0.0, 0.0], 0.0),
                    part("Hand", h, [lf, 0.0], 0.0),
                ];
                (parts, Some(arm("UpperArm")?.length_m))
            }
            LimbJoint::Shoulder => {
                let u = arm("UpperArm")?;
                let lu = u.length_m;
                let f = arm("Forearm")?;
                let wrist = [lu + f.length_m * bend.cos(), f.length_m * bend.sin()];
                let parts = vec![
                    part("UpperArm", u, [0.0, 0.0], 0.0),
                    part("Forearm", f, [lu, 0.0], bend),
                    part("Hand", arm("Hand")?, wrist, bend),
                ];
                (parts, None)
            }
            LimbJoint::Knee => {
                let s = leg("Shank")?;
                let ankle = [s.length_m, 0.0];
                let foot = Self::lumped(leg("Foot")?);
                let parts = vec![
                    part("Shank", s, [0.0, 0.0], 0.0),
                    part("Foot", foot, ankle, -FRAC_PI_2),
                ];
                (parts, Some(leg("Thigh")?.length_m))
            }
            LimbJoint::Hip => {
                let t = leg("Thigh")?;
                let knee = [t.length_m, 0.0];
                let s = leg("Shank")?;
                let ankle = [knee[0] + s.length_m * bend.cos(), -s.length_m * bend.sin()];
                let parts = vec![
                    part("Thigh", t, [0.0, 0.0], 0.0),
                    part("Shank", s, knee, -bend),
                    // The shin faces the way the thigh's front does: forwards is
                    // counter-clockwise of the shank here.
                    part("Foot", Self::lumped(leg("Foot")?), ankle, -bend + FRAC_PI_2),
                ];
                (parts, None)
            }
            LimbJoint::Ankle => (
                vec![part("Foot", leg("Foot")?, [0.0, 0.0], 0.0)],
                Some(leg("Shank")?.length_m),
            ),
        };
        Ok(Self::assemble(joint, parts, proximal, held))
    }

    /// A foot lumped at its proximal end (the ankle): its centre there, its own inertia kept
    /// (its length only draws it: the part points forwards, square to the shank; forwards is
    /// the side knee flexion turns the shank away from: clockwise of it where the knee's
    /// flexion turns the body counter-clockwise, counter-clockwise of it where the hip's does).
    fn lumped(foot: Segment) -> Segment {
        Segment { com_m: 0.0, ..foot }
    }

    /// The parts as one body: the total mass, the centre of mass, the inertia about it
    /// (each part's own, moved by the parallel-axis theorem).
    fn assemble(joint: LimbJoint, parts: Vec<Part>, proximal_m: Option<f64>, held: f64) -> Limb {
        let mass: f64 = parts.iter().map(|p| p.segment.mass_kg).sum();
        let centre = |p: &Part| p.at(p.segment.com_m);
        let mut com = [0.0; 2];
        for p in &parts {
            let c = centre(p);
            com[0] += p.segment.mass_kg * c[0] / mass;
            com[1] += p.segment.mass_kg * c[1] / mass;
        }
        let inertia = parts
            .iter()
            .map(|p| {
                let c = centre(p);
                let d2 = (c[0] - com[0]).powi(2) + (c[1] - com[1]).powi(2);
                p.segment.inertia_kgm2 + p.segment.mass_kg * d2
            })
            .sum();
        Limb {
            joint,
            splint_segment_m: match joint {
                LimbJoint::Elbow => parts.iter().map(|p| p.segment.length_m).sum(),
                _ => parts[0].segment.length_m,
            },
            parts,
            proximal_m,
            held_deg: held,
            mass_kg: mass,
            com_m: com,
            inertia_kgm2: inertia,
        }
    }

    /// Moment of inertia about the joint, kg·m².
    pub fn inertia_about_joint_kgm2(&self) -> f64 {
        self.inertia_kgm2 + self.mass_kg * (self.com_m[0].powi(2) + self.com_m[1].powi(2))
    }

    /// The chain's joint centres and its end (the toes, where a foot is), from the joint, in
    /// the body frame: the limb's picture, and how far it reaches.
    pub fn outline(&self) -> Vec<[f64; 2]> {
        let mut points = vec![[0.0, 0.0]];
        for p in &self.parts {
            points.push(p.at(p.segment.length_m));
        }
        points
    }

    /// The limb as a URDF: the fixed root `names.base`, the revolute joint `names.joint` at its
    /// origin turning counter-clockwise in the x–z plane (axis 0 −1 0: flexion positive)
    /// within `limits_rad`, with viscous damping `damping` (N·m·s/rad), the body `names.link`
    /// along +x at zero, and the splint's frame `names.splint` `splint_m` along it.
    pub fn urdf(
        &self,
        names: &UrdfNames,
        splint_m: f64,
        limits_rad: [f64; 2],
        damping: f64,
    ) -> String {
        let [cx, cy] = self.com_m;
        let parts: Vec<String> = self
            .parts
            .iter()
            .map(|p| format!("{} {:.4} kg", p.name, p.segment.mass_kg))
            .collect();
        format!(
            "<?xml version=\"1.0\"?>\n<!-- The {} of a subject (de Leva 1996, Winter 2009): {}; held joint at {} deg. Written by rehabsim (src/human/limb.rs). -->\n<robot name=\"{robot}\">\n  <link name=\"{base}\"/>\n  <joint name=\"{joint}\" type=\"revolute\"><parent link=\"{base}\"/><child link=\"{link}\"/><origin xyz=\"0 0 0\" rpy=\"0 0 0\"/><axis xyz=\"0 -1 0\"/><limit lower=\"{:.12}\" upper=\"{:.12}\" effort=\"500\" velocity=\"10\"/><dynamics damping=\"{damping}\"/></joint>\n  <link name=\"{link}\"><inertial><origin xyz=\"{cx:.9} 0 {cy:.9}\" rpy=\"0 0 0\"/><mass value=\"{:.9}\"/><inertia ixx=\"{i:.9e}\" ixy=\"0\" ixz=\"0\" iyy=\"{i:.9e}\" iyz=\"0\" izz=\"{i:.9e}\"/></inertial></link>\n  <joint name=\"{joint}_{splint}\" type=\"fixed\"><parent link=\"{link}\"/><child link=\"{splint}\"/><origin xyz=\"{splint_m:.9} 0 0\" rpy=\"0 0 0\"/></joint>\n  <link name=\"{splint}\"/>\n</robot>\n",
            self.joint.name(),
            parts.join(", "),
            self.held_deg,
            limits_rad[0],
            limits_rad[1],
            self.mass_kg,
            robot = names.robot,
            base = names.base,
            joint = names.joint,
            link = names.link,
            splint = names.splint,
            i = self.inertia_kgm2,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_elbow_of_a_70_kg_1_75_m_man_is_the_forearm_and_hand_of_de_leva() {
        let l = Limb::of_subject(LimbJoint::Elbow, Sex::Male, 70.0, 1.75, 0.0).unwrap();
        // As urdf/romres_subject.urdf carries them: 1.561 kg, COM 0.18247 m, I 0.021929.
        assert!((l.mass_kg - 0.0223 * 70.0).abs() < 1e-12);
        assert!(
            (l.com_m[0] - 0.18247).abs() < 1e-5 && l.com_m[1] == 0.0,
            "{l:?}"
        );
        assert!(
            (l.inertia_kgm2 - 0.021929).abs() < 1e-6,
            "{}",
            l.inertia_kgm2
        );
        let scale = 1.75 / 1.741;
        assert!((l.splint_segment_m - (0.2689 + 0.0862) * scale).abs() < 1e-12);
    }

    #[test]
    fn the_knee_lumps_the_foot_at_the_ankle_as_the_leg_does() {
        let l = Limb::of_subject(LimbJoint::Knee, Sex::Male, 75.0, 1.75, 0.0).unwrap();
        let leg = super::super::leg::Leg::of_subject(75.0, 1.75, Sex::Male, ("m", "h")).unwrap();
        assert!((l.mass_kg - leg.shank.mass_kg).abs() < 1e-12);
        assert!((l.com_m[0] - leg.shank.com_m).abs() < 1e-12);
        assert!((l.inertia_kgm2 - leg.shank.inertia_kgm2).abs() < 1e-12);
        // The outline: the knee, the ankle, the toes forwards of it.
        let o = l.outline();
        assert_eq!(o.len(), 3);
        assert!((o[1][0] - leg.shank.length_m).abs() < 1e-12 && o[1][1] == 0.0);
        assert!((o[2][0] - leg.shank.length_m).abs() < 1e-12);
        assert!((o[2][1] + 0.152 * 1.75).abs() < 1e-12);
    }

    #[test]
    fn a_held_knee_bends_the_shank_backwards_and_moves_the_centre_off_the_thigh() {
        let straight = Limb::of_subject(LimbJoint::Hip, Sex::Female, 60.0, 1.65, 0.0).unwrap();
        let bent = Limb::of_subject(LimbJoint::Hip, Sex::Female, 60.0, 1.65, 90.0).unwrap();
        assert!((straight.mass_kg - bent.mass_kg).abs() < 1e-12);
        assert!(straight.com_m[1].abs() < 1e-12 && bent.com_m[1] < -0.01);
        assert!(bent.com_m[0] < straight.com_m[0]);
        // The moment about the hip: the same masses, their centres moved by the knee's turn.
        let (shank, foot) = (&bent.parts[1].segment, &bent.parts[2].segment);
        let moment_y = bent.mass_kg * bent.com_m[1];
        let expected = -(shank.mass_kg * shank.com_m + foot.mass_kg * shank.length_m);
        assert!((moment_y - expected).abs() < 1e-9, "{moment_y} {expected}");
        // The knee bent square: the shank points back down the thigh's normal, the toes (the
        // shin's way) along the thigh again.
        let o = bent.outline();
        let (ankle, toe) = (o[2], o[3]);
        assert!(
            toe[0] > ankle[0] && (toe[1] - ankle[1]).abs() < 1e-12,
            "{o:?}"
        );
        // Nothing is held at the knee exercise.
        let knee = Limb::of_subject(LimbJoint::Knee, Sex::Male, 70.0, 1.75, 45.0).unwrap();
        assert_eq!(knee.held_deg, 0.0);
    }

    #[test]
    fn the_urdf_loads_with_the_limbs_mass_centre_and_splint() {
        let l = Limb::of_subject(LimbJoint::Hip, Sex::Male, 70.0, 1.75, 90.0).unwrap();
        let names = UrdfNames {
            robot: "human_limb",
            base: "limb_base",
            joint: "limb",
            link: "limb",
            splint: "splint",
        };
        let m =
            crate::model::urdf::load_str(&l.urdf(&names, 0.3, [0.1, 2.5], 0.005), "limb").unwrap();
        let link = &m.links[m.link_index("limb").unwrap()];
        assert!((link.mass_kg - l.mass_kg).abs() < 1e-9);
        assert!((link.com_in_link[0] - l.com_m[0]).abs() < 1e-9);
        assert!((link.com_in_link[1] - l.com_m[1]).abs() < 1e-9);
        let s = &m.frames[m.frame_index("splint").unwrap()];
        assert_eq!(s.point_in_link, [0.3, 0.0]);
        assert_eq!(m.joints[0].limits, Some([0.1, 2.5]));
    }

    #[test]
    fn a_subject_outside_the_tables_is_an_error() {
        assert!(Limb::of_subject(LimbJoint::Ankle, Sex::Male, 30.0, 1.75, 0.0).is_err());
        assert!(Limb::of_subject(LimbJoint::Elbow, Sex::Female, 60.0, 2.3, 0.0).is_err());
    }
}
