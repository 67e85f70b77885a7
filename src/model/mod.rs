//! The planar model: what a URDF file describes, projected onto the sagittal plane, immutable.
//!
//! This is rehabsim's `mjModel`. It holds bodies, joints and named frames; it never changes
//! during a run. The run's state lives in [`crate::physics::World`].
//!
//! # Plane and sign conventions
//! URDF's x (forward) and z (up) become the plane's x and y. A point `(x, y, z)` in a URDF frame
//! becomes `[x, z]`. Planar angles are counter-clockwise when the plane is drawn with x to the
//! right and z up, i.e. a rotation about URDF's **−y**. A revolute joint's coordinate is reported
//! as URDF defines it: a right-handed rotation about the joint's declared axis, so a joint with
//! axis `0 1 0` turns clockwise in the plane (its planar sign is −1) and one with `0 -1 0`
//! counter-clockwise. A prismatic joint's coordinate is the displacement along its axis.

pub mod urdf;

/// A rigid transform of the plane: `[x, y]` translation then a counter-clockwise rotation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose2 {
    /// Translation, m.
    pub translation: [f64; 2],
    /// Rotation, rad, counter-clockwise.
    pub angle: f64,
}

impl Pose2 {
    /// The identity transform.
    pub const IDENTITY: Pose2 = Pose2 {
        translation: [0.0, 0.0],
        angle: 0.0,
    };

    /// A transform from a translation (m) and an angle (rad).
    pub fn new(translation: [f64; 2], angle: f64) -> Self {
        Self { translation, angle }
    }

    /// Rotates a vector by this pose's angle.
    pub fn rotate(&self, v: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.angle.sin_cos();
        [c * v[0] - s * v[1], s * v[0] + c * v[1]]
    }

    /// Maps a point given in the child frame into the parent frame.
    pub fn transform_point(&self, p: [f64; 2]) -> [f64; 2] {
        let r = self.rotate(p);
        [r[0] + self.translation[0], r[1] + self.translation[1]]
    }

    /// `self * rhs`: first `rhs`, then `self` (`a_from_c = a_from_b * b_from_c`).
    pub fn compose(&self, rhs: &Pose2) -> Pose2 {
        Pose2 {
            translation: self.transform_point(rhs.translation),
            angle: self.angle + rhs.angle,
        }
    }
}

/// A body of the model: a URDF link that has mass, or the fixed root.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    /// The URDF link name.
    pub name: String,
    /// Mass, kg (0 for the fixed root).
    pub mass_kg: f64,
    /// Centre of mass in the link frame, m.
    pub com_in_link: [f64; 2],
    /// Moment of inertia about the centre of mass, normal to the plane (URDF `iyy`), kg·m².
    pub inertia_kgm2: f64,
    /// The joint whose child this link is (`None` for the root).
    pub parent_joint: Option<usize>,
}

/// What a moving joint allows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointKind {
    /// Rotation about the plane normal. `planar_sign` is +1 when the URDF axis is `0 -1 0`
    /// (counter-clockwise in the plane) and −1 when it is `0 1 0`.
    Revolute {
        /// Planar angle = `planar_sign` × joint coordinate.
        planar_sign: f64,
    },
    /// Translation along an in-plane axis (unit vector in the joint frame).
    Prismatic {
        /// Unit axis in the joint frame.
        axis: [f64; 2],
    },
}

/// A passive spring on a joint coordinate: effort = −stiffness · (q − reference).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointSpring {
    /// N·m/rad for a revolute joint, N/m for a prismatic one.
    pub stiffness: f64,
    /// Rest coordinate, rad or m.
    pub reference: f64,
}

/// A moving joint between two bodies.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// The URDF joint name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Index of the parent body in [`PlanarModel::links`].
    pub parent: usize,
    /// Index of the child body.
    pub child: usize,
    /// The joint frame (= child link frame at q = 0) in the parent link frame.
    pub parent_from_joint: Pose2,
    /// Viscous damping (URDF `<dynamics damping>`), N·m·s/rad or N·s/m. 0 when absent.
    pub damping: f64,
    /// Coulomb friction (URDF `<dynamics friction>`): the largest torque (N·m) or force (N) it
    /// resists with, holding the joint below it. 0 when absent.
    pub friction: f64,
    /// Coordinate limits `[lower, upper]` in rad or m, when the URDF gives them.
    pub limits: Option<[f64; 2]>,
    /// The passive spring (rehabsim extension `<rehabsim:spring>`), if any.
    pub spring: Option<JointSpring>,
}

/// A named point fixed to a body: a massless URDF link on a fixed joint, folded into its body.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// The URDF link name of the frame.
    pub name: String,
    /// Index of the body it is fixed to.
    pub link: usize,
    /// Its origin in that body's link frame, m.
    pub point_in_link: [f64; 2],
}

/// A joint that closes a kinematic loop (the URDF extension `<rehabsim:loop>`): a revolute pin
/// holding two points, each fixed to its body, together. URDF describes a tree; the tree's
/// joints are the multibody's, and each loop joint is a constraint of the engine on top of it.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopJoint {
    /// Its name (unique among joints and loops).
    pub name: String,
    /// The first body.
    pub link_a: usize,
    /// The pin on it, in its link frame, m.
    pub point_a: [f64; 2],
    /// The second body.
    pub link_b: usize,
    /// The pin on it, in its link frame, m.
    pub point_b: [f64; 2],
}

/// A planar multibody model, built from URDF. Immutable once loaded.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanarModel {
    /// The URDF robot name (names joined by `+` for a combined model).
    pub name: String,
    /// Where it was loaded from (for error messages; sources joined by ` + ` when combined).
    pub source: String,
    /// Bodies; index 0 is the fixed root ("world"). A model combined from several URDFs (see
    /// [`PlanarModel::combine`]) has one fixed root per URDF (`parent_joint` is `None`).
    pub links: Vec<Link>,
    /// Moving joints, ordered so that a joint's parent body comes before its child.
    pub joints: Vec<Joint>,
    /// Named frames (cuffs, anchors, any massless link on a fixed joint).
    pub frames: Vec<Frame>,
    /// Joints that close kinematic loops (none in a tree).
    pub loops: Vec<LoopJoint>,
}

impl PlanarModel {
    /// Index of the body called `name`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Index of the joint called `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Index of the frame called `name`. A body's own link frame is also a frame (its origin).
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// Several models in one world, each tree its own multibody: links, joints and frames are
    /// concatenated in the order given (the first model's indices are unchanged, the others'
    /// offset), each model's root stays a fixed root of its own at the world origin. Names
    /// must be unique across the models, so that every link, joint and frame is addressable
    /// by name.
    pub fn combine(models: &[PlanarModel]) -> crate::Result<PlanarModel> {
        let mut out = PlanarModel {
            name: models
                .iter()
                .map(|m| m.name.as_str())
                .collect::<Vec<_>>()
                .join("+"),
            source: models
                .iter()
                .map(|m| m.source.as_str())
                .collect::<Vec<_>>()
                .join(" + "),
            links: Vec::new(),
            joints: Vec::new(),
            frames: Vec::new(),
            loops: Vec::new(),
        };
        let mut owner: std::collections::HashMap<String, &str> = Default::default();
        for m in models {
            let names = m
                .links
                .iter()
                .map(|l| ("link", &l.name))
                .chain(m.joints.iter().map(|j| ("joint", &j.name)))
                .chain(m.frames.iter().map(|f| ("frame", &f.name)));
            for (kind, name) in names {
                if let Some(first) = owner.insert(format!("{kind} {name}"), &m.source) {
                    return Err(crate::Error::Urdf {
                        file: m.source.clone(),
                        message: format!(
                            "{kind} '{name}' is also in {first}: names must be unique across the models of one world"
                        ),
                    });
                }
            }
            let (l0, j0) = (out.links.len(), out.joints.len());
            out.links.extend(m.links.iter().map(|l| Link {
                parent_joint: l.parent_joint.map(|j| j + j0),
                ..l.clone()
            }));
            out.joints.extend(m.joints.iter().map(|j| Joint {
                parent: j.parent + l0,
                child: j.child + l0,
                ..j.clone()
            }));
            out.frames.extend(m.frames.iter().map(|f| Frame {
                link: f.link + l0,
                ..f.clone()
            }));
            out.loops.extend(m.loops.iter().map(|c| LoopJoint {
                link_a: c.link_a + l0,
                link_b: c.link_b + l0,
                ..c.clone()
            }));
        }
        Ok(out)
    }

    /// The fixed roots (one per combined model).
    pub fn roots(&self) -> Vec<usize> {
        (0..self.links.len())
            .filter(|&i| self.links[i].parent_joint.is_none())
            .collect()
    }

    /// How far apart each loop joint's two pins are at joint coordinates `q`, m (0 where the
    /// loop is closed).
    pub fn loop_gaps(&self, q: &[f64]) -> Vec<f64> {
        let poses = self.forward_kinematics(q);
        self.loops
            .iter()
            .map(|c| {
                let a = poses[c.link_a].transform_point(c.point_a);
                let b = poses[c.link_b].transform_point(c.point_b);
                (a[0] - b[0]).hypot(a[1] - b[1])
            })
            .collect()
    }

    /// An error naming the loop, the model's file and the gap when a loop does not close
    /// within `tolerance_m` at `q` (`at` says which pose, for the message).
    pub fn check_loops(&self, q: &[f64], tolerance_m: f64, at: &str) -> crate::Result<()> {
        for (c, gap) in self.loops.iter().zip(self.loop_gaps(q)) {
            if gap.is_nan() || gap > tolerance_m {
                return Err(crate::Error::Urdf {
                    file: self.source.clone(),
                    message: format!(
                        "loop '{}' ({} to {}) does not close at {at}: its pins are {:.3} mm apart (tolerance {:.3} mm); the tree's joint coordinates must assemble the loop",
                        c.name,
                        self.links[c.link_a].name,
                        self.links[c.link_b].name,
                        1000.0 * gap,
                        1000.0 * tolerance_m
                    ),
                });
            }
        }
        Ok(())
    }

    /// Number of generalised coordinates (one per moving joint).
    pub fn ndofs(&self) -> usize {
        self.joints.len()
    }

    /// Pose of every body's link frame in the world for joint coordinates `q` (one per joint).
    pub fn forward_kinematics(&self, q: &[f64]) -> Vec<Pose2> {
        let mut poses = vec![Pose2::IDENTITY; self.links.len()];
        for (j, joint) in self.joints.iter().enumerate() {
            let motion = match joint.kind {
                JointKind::Revolute { planar_sign } => Pose2::new([0.0, 0.0], planar_sign * q[j]),
                JointKind::Prismatic { axis } => Pose2::new([axis[0] * q[j], axis[1] * q[j]], 0.0),
            };
            poses[joint.child] = poses[joint.parent]
                .compose(&joint.parent_from_joint)
                .compose(&motion);
        }
        poses
    }
}
