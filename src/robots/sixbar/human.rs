//! The human strapped into the six-bar: the subject's leg as a second multibody hanging from
//! the hip at G (its own URDF, written from the subject's anthropometry and combined with the
//! linkage's into one world), a brace on the thigh and one on the shank (bushings between a
//! frame on each human segment and the point of the robot's link that coincides with it at
//! the start), the load cells that read each brace's force across its robot link (F_th, F_sh,
//! Fig. 1b), and the joint torques of the relaxed or walking human.
//!
//! Body-weight support: the leg hangs from a fixed hip; the rest of the body's weight is not
//! on it (the paper's harness).

use super::geometry::{angle_from_vertical, on_link, Kinematics, P2};
use super::model::Linkage;
use super::setup::SixbarFile;
use super::synthesis::Gait;
use crate::error::Result;
use crate::human::anthropometry::Sex;
use crate::human::leg::{Leg, Periodic, Walker};
use crate::human::resistive::ResistiveParams;
use crate::model::{Frame, PlanarModel, Pose2};
use crate::physics::force::{Bushing, BushingState};
use crate::physics::World;
use crate::scenario::Scenario;
use serde::Deserialize;

/// `[subject]`: the person in the robot (its presence straps a leg in).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SubjectSection {
    /// Body mass, kg.
    pub mass_kg: f64,
    /// Stature, m (the linkage's thigh link was made for 1.75 m).
    pub height_m: f64,
    /// `male` or `female` (de Leva's rows).
    pub sex: SexKey,
}

impl Default for SubjectSection {
    fn default() -> Self {
        SubjectSection {
            mass_kg: 75.0,
            height_m: 1.75,
            sex: SexKey::Male,
        }
    }
}

/// The sex of the tables' rows.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SexKey {
    /// Male.
    Male,
    /// Female.
    Female,
}

/// `[human]`: what the subject does.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HumanSection {
    /// Effort, 0 (relaxed: only the natural resistive torques) to 1 (walks, carrying the leg).
    pub effort: f64,
    /// Effort changes in time: `[[t_s, effort], ...]`, each holding from its time on (before
    /// the first, `effort`).
    pub effort_schedule: Vec<[f64; 2]>,
    /// Stiffness of the human's tracking of the normative gait, N·m/rad.
    pub kp_nm_per_rad: f64,
    /// Its damping, N·m·s/rad.
    pub kd_nms_per_rad: f64,
    /// Scale of Appendix A's resistive torques (1: the paper's).
    pub resistive_scale: f64,
    /// The gait the walking human tracks: `normative` (the gait table the linkage was
    /// synthesised to) or `linkage` (the path the linkage actually traces: a subject who has
    /// adapted to the trainer).
    pub reference: Reference,
}

/// What the walking human tracks.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Reference {
    /// The normative gait.
    Normative,
    /// The linkage's own path.
    Linkage,
}

impl Default for HumanSection {
    fn default() -> Self {
        HumanSection {
            effort: 0.0,
            effort_schedule: vec![],
            kp_nm_per_rad: 30.0,
            kd_nms_per_rad: 2.0,
            resistive_scale: 1.0,
            reference: Reference::Normative,
        }
    }
}

impl HumanSection {
    /// The effort at time `t`.
    pub fn effort_at(&self, t: f64) -> f64 {
        self.effort_schedule
            .iter()
            .take_while(|e| e[0] <= t)
            .last()
            .map_or(self.effort, |e| e[1])
    }
}

/// One brace: which robot link and human segment it straps together, and where.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BraceSpec {
    /// The robot's link (the linkage URDF's name).
    pub robot_link: String,
    /// The human segment (`human_thigh` or `human_shank`).
    pub human_link: String,
    /// Along the human segment from its proximal joint, m.
    pub at_m: f64,
}

/// `[braces]`: the straps and their load cells.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BracesSection {
    /// Translational stiffness of each strap (soft tissue and cuff), N/m.
    pub stiffness_n_per_m: f64,
    /// Its damping, N·s/m.
    pub damping_ns_per_m: f64,
    /// The thigh brace (its load cell reads F_th).
    pub thigh: BraceSpec,
    /// The shank brace (F_sh).
    pub shank: BraceSpec,
    /// Load-cell noise, N (standard deviation).
    pub load_cell_noise_n: f64,
}

impl Default for BracesSection {
    fn default() -> Self {
        BracesSection {
            stiffness_n_per_m: 20_000.0,
            damping_ns_per_m: 100.0,
            thigh: BraceSpec {
                robot_link: "thigh".into(),
                human_link: "human_thigh".into(),
                at_m: 0.25,
            },
            shank: BraceSpec {
                robot_link: "shank".into(),
                human_link: "human_shank".into(),
                at_m: 0.2,
            },
            load_cell_noise_n: 0.5,
        }
    }
}

/// A brace resolved in the combined model.
#[derive(Clone, Debug, PartialEq)]
pub struct Brace {
    /// The bushing (a: the human's frame, b: the robot's).
    pub bushing: Bushing,
    /// The robot link it is on, as [`super::geometry::LINKS`] (3 thigh, 4 shank).
    pub robot_link: usize,
    /// The robot point in the link's pin frame (origin at its first pin, x towards the second).
    pub local: P2,
}

/// The human in the six-bar, resolved.
#[derive(Clone, Debug)]
pub struct Human {
    /// The walking human's torques (with the subject's leg, `walker.leg`).
    pub walker: Walker,
    /// What the file says the human does.
    pub section: HumanSection,
    /// The braces (thigh, shank).
    pub braces: [Brace; 2],
    /// Load-cell noise, N.
    pub noise_n: f64,

    /// The human's hip and knee joints in the combined model.
    pub joints: [usize; 2],
    /// The human's thigh and shank links.
    pub links: [usize; 2],
    /// The leg's joint positions and rates at the start, along the links.
    pub initial: ([f64; 2], [f64; 2]),
}

/// The two pins a robot link's local frame is measured from (thigh G→H, shank H→K), with
/// their derivatives.
fn link_ends(k: &Kinematics, link: usize) -> ([P2; 3], [P2; 3]) {
    let (x, d, dd) = (&k.x, &k.dx, &k.ddx);
    if link == 3 {
        ([x.g, d.g, dd.g], [x.h, d.h, dd.h])
    } else {
        ([x.h, d.h, dd.h], [x.k, d.k, dd.k])
    }
}

fn to_local(p: P2, o: P2, x: P2) -> P2 {
    let phi = (x[1] - o[1]).atan2(x[0] - o[0]);
    let (s, c) = phi.sin_cos();
    let v = [p[0] - o[0], p[1] - o[1]];
    [c * v[0] + s * v[1], -s * v[0] + c * v[1]]
}

/// The human's hip and knee flexion (rad) for the linkage at crank coordinate `q`: the leg
/// lies along the thigh and shank links.
pub fn leg_pose(linkage: &Linkage, q: f64) -> Option<[f64; 2]> {
    Some(leg_joints(&linkage.pose(q)?))
}

/// The leg's joint coordinates along the links of `pose`: hip flexion, and the knee as thigh
/// minus shank angle from vertical, not wrapped (a joint coordinate, unlike
/// [`super::geometry::Design::leg_angles`]' knee in (−π, π]).
fn leg_joints(pose: &super::geometry::Pose) -> [f64; 2] {
    let t = angle_from_vertical(pose.g, pose.h);
    [t, t - angle_from_vertical(pose.h, pose.k)]
}

/// The rates of the leg along the links (rad/s) with the crank turning at `w` in the pose
/// `k`: a direction v from vertical turns at (v × v′)/|v|² per radian of crank.
fn leg_rates(k: &Kinematics, w: f64) -> [f64; 2] {
    let turn = |p: P2, q: P2, dp: P2, dq: P2| {
        let (v, dv) = ([q[0] - p[0], q[1] - p[1]], [dq[0] - dp[0], dq[1] - dp[1]]);
        (v[0] * dv[1] - v[1] * dv[0]) / (v[0] * v[0] + v[1] * v[1])
    };
    let thigh = turn(k.x.g, k.x.h, k.dx.g, k.dx.h);
    let shank = turn(k.x.h, k.x.k, k.dx.h, k.dx.k);
    [w * thigh, w * (thigh - shank)]
}

impl Human {
    /// Resolves the human of `file` (its `[subject]`, `[human]`, `[braces]`): writes the
    /// subject's leg URDF with its hip at G, combines it with the linkage's `robot` model, and
    /// adds each brace's robot-side frame where the human's brace frame is with the leg along
    /// the links at the start (`[initial]`). Returns the combined model.
    pub fn resolve(
        scenario: &Scenario,
        robot: &PlanarModel,
        linkage: &Linkage,
        file: &SixbarFile,
        gait: &Gait,
    ) -> Result<(Human, PlanarModel)> {
        let subject = file.subject.clone().unwrap_or_default();
        let section = &file.human.clone().unwrap_or_default();
        let braces = &file.braces.clone().unwrap_or_default();
        let sex = match subject.sex {
            SexKey::Male => Sex::Male,
            SexKey::Female => Sex::Female,
        };
        let leg = Leg::of_subject(
            subject.mass_kg,
            subject.height_m,
            sex,
            ("subject.mass_kg", "subject.height_m"),
        )
        .map_err(|e| {
            let key = if e.to_string().contains("height") {
                "subject.height_m"
            } else {
                "subject.mass_kg"
            };
            let msg = e.to_string();
            let msg = msg.split_once(": ").map_or(msg.as_str(), |(_, m)| m);
            scenario.error_at(key, msg.to_string())
        })?;
        let effort = |key: &str, v: f64| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(scenario.error_at(
                    key,
                    format!("{key} must be an effort between 0 (relaxed) and 1 (carries the leg), got {v}"),
                ))
            }
        };
        effort("human.effort", section.effort)?;
        for (i, e) in section.effort_schedule.iter().enumerate() {
            effort(&format!("human.effort_schedule[{i}] (its effort)"), e[1])?;
            scenario.check_range(
                &format!("human.effort_schedule[{i}] (its time)"),
                e[0],
                0.0..1e6,
                "a time (s)",
            )?;
        }
        scenario.check_range(
            "human.kp_nm_per_rad",
            section.kp_nm_per_rad,
            0.0..1e5,
            "a stiffness (N·m/rad)",
        )?;
        scenario.check_range(
            "human.kd_nms_per_rad",
            section.kd_nms_per_rad,
            0.0..1e4,
            "a damping (N·m·s/rad)",
        )?;
        scenario.check_range(
            "human.resistive_scale",
            section.resistive_scale,
            0.0..1e3,
            "a scale",
        )?;
        scenario.check_range(
            "braces.stiffness_n_per_m",
            braces.stiffness_n_per_m,
            1.0..1e8,
            "a stiffness (N/m)",
        )?;
        scenario.check_range(
            "braces.damping_ns_per_m",
            braces.damping_ns_per_m,
            0.0..1e6,
            "a damping (N·s/m)",
        )?;
        scenario.check_range(
            "braces.load_cell_noise_n",
            braces.load_cell_noise_n,
            0.0..1e4,
            "a noise level (N)",
        )?;
        let specs = [
            ("thigh", &braces.thigh, 3usize),
            ("shank", &braces.shank, 4),
        ];
        let mut at = [0.0; 2];
        for (i, (name, spec, robot_link)) in specs.iter().enumerate() {
            let want = ["human_thigh", "human_shank"][i];
            let link_name = super::geometry::LINKS[*robot_link];
            if spec.robot_link != link_name {
                let known = robot.links.iter().any(|l| l.name == spec.robot_link);
                return Err(scenario.error_at(
                    &format!("braces.{name}.robot_link"),
                    format!(
                        "braces.{name}.robot_link = \"{}\": {}; the {name} brace straps the human {name} to the link \"{link_name}\"",
                        spec.robot_link,
                        if known { format!("a link of {} but not the {name} link", robot.source) } else { format!("no link of that name in {}", robot.source) },
                    ),
                ));
            }
            if spec.human_link != want {
                return Err(scenario.error_at(
                    &format!("braces.{name}.human_link"),
                    format!(
                        "braces.{name}.human_link = \"{}\": no such human segment for this brace; the leg's segments are \"human_thigh\" and \"human_shank\", and the {name} brace goes on \"{want}\"",
                        spec.human_link
                    ),
                ));
            }
            let len = [leg.thigh.length_m, leg.shank.length_m][i];
            scenario.check_range(
                &format!("braces.{name}.at_m"),
                spec.at_m,
                0.01..len,
                &format!("a distance along the {name} from its proximal joint (m, the segment is {len:.3} m)"),
            )?;
            at[i] = spec.at_m;
        }
        // The leg is read off the linkage at every crank angle (its reference, the braces'
        // virtual work): the linkage must turn fully.
        if let Some(i) = (0..360).find(|&i| {
            linkage
                .kinematics(std::f64::consts::TAU * i as f64 / 360.0)
                .is_none()
        }) {
            return Err(scenario.error_at(
                "subject",
                format!(
                    "a leg strapped into {} needs a linkage whose crank turns fully; it does not assemble {i} deg of crank past heel strike",
                    robot.source
                ),
            ));
        }
        let q0 = std::f64::consts::TAU * file.initial.gait_pct / 100.0;
        let (Some(p0), Some(k0), Some(jp)) = (
            linkage.pose(q0),
            linkage.kinematics(q0),
            linkage.joint_positions(q0),
        ) else {
            return Err(scenario.error_at(
                "initial.gait_pct",
                format!(
                    "the linkage does not assemble at initial.gait_pct = {}",
                    file.initial.gait_pct
                ),
            ));
        };
        let human_model =
            crate::model::urdf::load_str(&leg.urdf(p0.g, at), "human leg (from [subject])")?;
        let mut model = PlanarModel::combine(&[robot.clone(), human_model])?;
        let named = |i: Option<usize>| i.expect("the leg's URDF written above names it");
        let joints = [
            named(model.joint_index("human_hip")),
            named(model.joint_index("human_knee")),
        ];
        let links = [
            named(model.link_index("human_thigh")),
            named(model.link_index("human_shank")),
        ];
        // The start, robot and leg along its links: where the human's brace frames are, and
        // where the robot's go.
        let (hq, hqd) = (
            leg_joints(&p0),
            leg_rates(&k0, file.initial.crank_speed_radps),
        );
        let mut q = vec![0.0; model.ndofs()];
        for (kk, &j) in linkage.index.joints.iter().enumerate() {
            q[j] = jp[kk];
        }
        (q[joints[0]], q[joints[1]]) = (hq[0], hq[1]);
        let poses = model.forward_kinematics(&q);
        let mut made = vec![];
        for (name, _, robot_link) in &specs {
            let hf = named(model.frame_index(&format!("human_{name}_brace")));
            let f = &model.frames[hf];
            let p = poses[f.link].transform_point(f.point_in_link);
            let (o, x) = link_ends(&k0, *robot_link);
            let rl = linkage.index.links[*robot_link];
            let pose = poses[rl];
            let point = Pose2::new([0.0, 0.0], -pose.angle)
                .transform_point([p[0] - pose.translation[0], p[1] - pose.translation[1]]);
            model.frames.push(Frame {
                name: format!("{name}_brace"),
                link: rl,
                point_in_link: point,
            });
            made.push((
                hf,
                model.frames.len() - 1,
                *robot_link,
                to_local(p, o[0], x[0]),
            ));
        }
        let reference = match section.reference {
            Reference::Normative => [
                Periodic::fit(&gait.thigh, 12),
                Periodic::fit(&gait.knee, 12),
            ],
            Reference::Linkage => {
                let n = 360;
                // Every sample assembles: the full turn was checked above at these angles.
                let path: Vec<[f64; 2]> = (0..n)
                    .filter_map(|i| leg_pose(linkage, std::f64::consts::TAU * i as f64 / n as f64))
                    .collect();
                let (t, k): (Vec<f64>, Vec<f64>) = path.iter().map(|p| (p[0], p[1])).unzip();
                [Periodic::fit(&t, 24), Periodic::fit(&k, 24)]
            }
        };
        let walker = Walker {
            leg,
            reference,
            kp_nm_per_rad: section.kp_nm_per_rad,
            kd_nms_per_rad: section.kd_nms_per_rad,
            resistive: ResistiveParams::paper().scaled(section.resistive_scale),
            g_mps2: linkage.g_mps2,
        };
        let brace = |(hf, rf, robot_link, local): (usize, usize, usize, P2)| Brace {
            bushing: Bushing {
                a: hf,
                b: rf,
                stiffness_n_per_m: braces.stiffness_n_per_m,
                damping_ns_per_m: braces.damping_ns_per_m,
                torsion_nm_per_rad: 0.0,
                torsion_damping_nms_per_rad: 0.0,
                rest_angle_rad: 0.0,
            },
            robot_link,
            local,
        };
        let human = Human {
            walker,
            section: section.clone(),
            braces: [brace(made[0]), brace(made[1])],
            noise_n: braces.load_cell_noise_n,
            joints,
            links,
            initial: (hq, hqd),
        };
        Ok((human, model))
    }

    /// Applies both braces for this step; their states (thigh, shank).
    pub fn apply_braces(&self, world: &mut World) -> [BushingState; 2] {
        [
            self.braces[0].bushing.apply(world),
            self.braces[1].bushing.apply(world),
        ]
    }

    /// Each brace's force on the human across its robot link (the load cell's axis: the link's
    /// normal, positive pushing the leg forward at heel strike), N; with the crank's
    /// kinematics at the engine's crank angle.
    pub fn load_cell_forces(&self, states: &[BushingState; 2], k: &Kinematics) -> [f64; 2] {
        std::array::from_fn(|i| {
            let (o, x) = link_ends(k, self.braces[i].robot_link);
            let d = [x[0][0] - o[0][0], x[0][1] - o[0][1]];
            let l = d[0].hypot(d[1]);
            let n = [-d[1] / l, d[0] / l];
            let f = states[i].force_on_a_n;
            f[0] * n[0] + f[1] * n[1]
        })
    }

    /// The true human torque at the crank, N·m: the virtual work of the braces' forces on the
    /// robot per radian of crank (the robot points' ∂p/∂θ from the position analysis), with
    /// the sign of Eq. 12's target τ_motor − τ_r (positive: the human loads the motor).
    pub fn torque_at_crank(&self, states: &[BushingState; 2], k: &Kinematics) -> f64 {
        (0..2)
            .map(|i| {
                let b = &self.braces[i];
                let (o, x) = link_ends(k, b.robot_link);
                let dp = on_link(b.local, o, x)[1];
                let f = states[i].force_on_a_n; // on the human; on the robot −f
                f[0] * dp[0] + f[1] * dp[1]
            })
            .sum()
    }
}
