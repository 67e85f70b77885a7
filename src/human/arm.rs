//! A subject's arm as a two-segment planar chain holding a handle: the upper arm, and the
//! forearm with the hand lumped onto it (the wrist straight), each from de Leva (1996) scaled
//! to the subject through [`super::limb`]; the shoulder fixed in the world. Its URDF, and the
//! shoulder and elbow angles that put the hand on a point.
//!
//! Angles: the shoulder's is the upper arm's direction from +x, counter-clockwise (axis
//! `0 −1 0`); the elbow's is the forearm's relative to the upper arm, counter-clockwise.

use super::anthropometry::{Segment, Sex};
use super::limb::{Limb, LimbJoint};
use crate::error::Result;

/// A two-segment arm.
#[derive(Clone, Debug, PartialEq)]
pub struct Arm {
    /// The upper arm (shoulder to elbow).
    pub upper: Segment,
    /// Forearm and hand as one body: `length_m` is the elbow to the grip (the hand's centre
    /// of mass), its centre of mass and inertia the two's.
    pub forearm: Segment,
}

impl Arm {
    /// The arm of a subject of `mass_kg` and `height_m`.
    pub fn of_subject(sex: Sex, mass_kg: f64, height_m: f64) -> Result<Arm> {
        let limb = Limb::of_subject(LimbJoint::Shoulder, sex, mass_kg, height_m, 0.0)?;
        let seg = |n: &str| {
            limb.parts
                .iter()
                .find(|p| p.name == n)
                .map(|p| p.segment.clone())
        };
        let missing = || crate::error::Error::Simulation("the arm's segments are missing".into());
        let (upper, fore, hand) = (
            seg("UpperArm").ok_or_else(missing)?,
            seg("Forearm").ok_or_else(missing)?,
            seg("Hand").ok_or_else(missing)?,
        );
        let grip = fore.length_m + hand.com_m;
        let m = fore.mass_kg + hand.mass_kg;
        let com = (fore.mass_kg * fore.com_m + hand.mass_kg * grip) / m;
        let inertia = fore.inertia_kgm2
            + fore.mass_kg * (fore.com_m - com).powi(2)
            + hand.inertia_kgm2
            + hand.mass_kg * (grip - com).powi(2);
        Ok(Arm {
            upper,
            forearm: Segment {
                length_m: grip,
                mass_kg: m,
                com_m: com,
                inertia_kgm2: inertia,
            },
        })
    }

    /// The shoulder and elbow angles (rad) that put the grip at `hand` with the shoulder at
    /// `shoulder`, the elbow on side `side` (+1 counter-clockwise of the shoulder–hand line);
    /// `None` out of reach.
    pub fn reach(&self, shoulder: [f64; 2], hand: [f64; 2], side: f64) -> Option<[f64; 2]> {
        let (l1, l2) = (self.upper.length_m, self.forearm.length_m);
        let d = [hand[0] - shoulder[0], hand[1] - shoulder[1]];
        let r2 = d[0] * d[0] + d[1] * d[1];
        let c = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if !(-1.0..=1.0).contains(&c) {
            return None;
        }
        let elbow = -side.signum() * c.acos();
        let shoulder_angle = d[1].atan2(d[0]) - (l2 * elbow.sin()).atan2(l1 + l2 * elbow.cos());
        Some([shoulder_angle, elbow])
    }

    /// The arm's URDF: root `names[0]`, joints `<prefix>shoulder` and `<prefix>elbow`
    /// (revolute, axis 0 −1 0, viscous `damping` N·m·s/rad), bodies `<prefix>upper_arm` and
    /// `<prefix>forearm` along +x at zero, the grip frame `<prefix>hand`.
    pub fn urdf(&self, prefix: &str, shoulder: [f64; 2], damping: f64) -> String {
        let body = |name: &str, s: &Segment| {
            format!(
                "  <link name=\"{prefix}{name}\"><inertial><origin xyz=\"{:.9} 0 0\" rpy=\"0 0 0\"/><mass value=\"{:.9}\"/><inertia ixx=\"{i:.9e}\" ixy=\"0\" ixz=\"0\" iyy=\"{i:.9e}\" iyz=\"0\" izz=\"{i:.9e}\"/></inertial></link>\n",
                s.com_m, s.mass_kg, i = s.inertia_kgm2
            )
        };
        let joint = |name: &str, parent: &str, child: &str, at: [f64; 2]| {
            format!(
                "  <joint name=\"{prefix}{name}\" type=\"continuous\"><parent link=\"{parent}\"/><child link=\"{prefix}{child}\"/><origin xyz=\"{:.9} 0 {:.9}\" rpy=\"0 0 0\"/><axis xyz=\"0 -1 0\"/><dynamics damping=\"{damping}\"/></joint>\n",
                at[0], at[1]
            )
        };
        format!(
            "<?xml version=\"1.0\"?>\n<!-- A subject's arm (de Leva 1996), written by rehabsim (src/human/arm.rs). -->\n<robot name=\"{prefix}arm\">\n  <link name=\"{prefix}torso\"/>\n{}{}{}{}  <joint name=\"{prefix}grip\" type=\"fixed\"><parent link=\"{prefix}forearm\"/><child link=\"{prefix}hand\"/><origin xyz=\"{:.9} 0 0\" rpy=\"0 0 0\"/></joint>\n  <link name=\"{prefix}hand\"/>\n</robot>\n",
            joint("shoulder", &format!("{prefix}torso"), "upper_arm", shoulder),
            body("upper_arm", &self.upper),
            joint("elbow", &format!("{prefix}upper_arm"), "forearm", [self.upper.length_m, 0.0]),
            body("forearm", &self.forearm),
            self.forearm.length_m
        )
    }
}
