//! The human strapped into the six-bar: the subject's leg as a second multibody hanging from
//! the hip at G (its own URDF, written from the subject's anthropometry and combined with the
//! linkage's into one world), a brace on the thigh and one on the shank (bushings between a
//! frame on each human segment and the point of the robot's link that coincides with it at
//! the start), the load cells that read each brace's force across its robot link (F_th, F_sh,
//! Fig. 1b), and the joint torques of the relaxed or walking human.
//!
//! Body-weight support: the leg hangs from a fixed hip; the rest of the body's weight is not
//! on it (the paper's harness). On the bilateral trainer each side has its leg, both hanging
//! from the one fixed hip at G (the pelvis held where the trainer's hip axis is), every name
//! of a leg (its URDF's, its braces' frames) suffixed with its side, and the left leg's gait
//! a phase behind the right's ([`LegSide`]).

use super::config::{
    BraceSpec, BracesSection, HumanSection, InitialSection, Reference, SubjectSection,
};
use super::gait::Gait;
use super::geometry::{angle_from_vertical, on_link, Kinematics, Pose, LINKS, P2};
use super::model::Linkage;
use crate::error::{Error, Result};
use crate::human::anthropometry::{HEIGHT_RANGE_M, MASS_RANGE_KG};
use crate::human::leg::{Leg, Periodic, Walker};
use crate::human::resistive::ResistiveParams;
use crate::model::{Frame, PlanarModel, Pose2};
use crate::physics::force::{Bushing, BushingState};
use crate::physics::World;
use crate::scenario::Scenario;
use std::f64::consts::TAU;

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
    /// How far the leg's gait cycle lags the crank's, a fraction (0 for the one-leg trainer's
    /// leg and the bilateral's right; its gait fraction is crank / 2π − phase).
    pub phase: f64,
    /// The patient layer's model of this leg (`[patient]`), if it is impaired
    /// ([`super::patient`]).
    pub patient: Option<crate::human::patient::PatientModel>,
}

/// Which leg of the trainer a [`Human`] is: the suffix of its names and its gait's lag.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegSide<'a> {
    /// What every name of the leg ends in (`""` on the one-leg trainer, `_right`, `_left`).
    pub suffix: &'a str,
    /// How far its gait cycle lags the crank's, a fraction.
    pub phase: f64,
}

impl LegSide<'static> {
    /// The one-leg trainer's leg.
    pub const ONLY: LegSide<'static> = LegSide {
        suffix: "",
        phase: 0.0,
    };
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
fn leg_joints(pose: &Pose) -> [f64; 2] {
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

/// The sections a strapped-in human is resolved from (a file without `[human]` or
/// `[braces]` gives their defaults).
#[derive(Clone, Copy, Debug)]
pub struct Sections<'a> {
    /// `[subject]`.
    pub subject: &'a SubjectSection,
    /// `[human]`.
    pub human: &'a HumanSection,
    /// `[braces]`.
    pub braces: &'a BracesSection,
    /// `[initial]`: where the linkage, and the leg along it, start.
    pub initial: &'a InitialSection,
    /// Which leg.
    pub side: LegSide<'a>,
}

/// Crank angles, evenly spread over a turn, at which the linkage must assemble for a leg to
/// be strapped in (one a degree), and at which the walker's `linkage` reference samples the
/// path the links trace.
pub const TURN_SAMPLES: usize = 360;

/// Harmonics of the walker's Fourier reference fitted to the normative gait table (100
/// samples a cycle, one a gait percent), as the scenarios were tuned and the estimator
/// trained with.
pub const NORMATIVE_HARMONICS: usize = 12;

/// Harmonics of the walker's Fourier reference fitted to the linkage's own path (sampled
/// [`TURN_SAMPLES`] times a turn), as the scenarios were tuned and the estimator trained with.
pub const LINKAGE_HARMONICS: usize = 24;

/// The robot links the braces strap, as [`LINKS`] (thigh, shank), and the human segments
/// they strap to them.
const BRACED: [(&str, usize, &str); 2] = [("thigh", 3, "human_thigh"), ("shank", 4, "human_shank")];

/// Where the URDF of the subject's leg comes from, in its errors.
const LEG_SOURCE: &str = "human leg (from [subject])";

impl Human {
    /// Resolves the human of `sections`: writes the subject's leg URDF with its hip at G,
    /// combines it with the linkage's `robot` model, and adds each brace's robot-side frame
    /// where the human's brace frame is with the leg along the links at the start. Returns the
    /// combined model.
    pub fn resolve(
        scenario: &Scenario,
        robot: &PlanarModel,
        linkage: &Linkage,
        gait: &Gait,
        sections: Sections<'_>,
    ) -> Result<(Human, PlanarModel)> {
        let Sections {
            human: section,
            braces,
            side,
            ..
        } = sections;
        check(scenario, section, braces)?;
        let leg = leg_of(scenario, sections.subject)?;
        let at = brace_positions(scenario, robot, braces, &leg)?;
        check_full_turn(scenario, robot, linkage)?;
        let start = Start::of(scenario, linkage, sections.initial)?;
        let (mut model, joints, links) = combine(robot, &leg, start.pose.g, at, side.suffix)?;
        let (hq, hqd) = (
            leg_joints(&start.pose),
            leg_rates(&start.kinematics, start.crank_radps),
        );
        let made = brace_frames(&mut model, linkage, &start, (joints, hq), side.suffix)?;
        let walker = Walker {
            reference: walker_reference(section.reference, linkage, gait, side.phase),
            leg,
            kp_nm_per_rad: section.kp_nm_per_rad,
            kd_nms_per_rad: section.kd_nms_per_rad,
            resistive: ResistiveParams::paper().scaled(section.resistive_scale),
            g_mps2: linkage.g_mps2,
        };
        let brace = |(a, b, robot_link, local): (usize, usize, usize, P2)| Brace {
            bushing: Bushing {
                a,
                b,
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
            braces: made.map(brace),
            noise_n: braces.load_cell_noise_n,
            joints,
            links,
            initial: (hq, hqd),
            phase: side.phase,
            patient: None,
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

/// Checks `[human]` and `[braces]`' numbers.
fn check(scenario: &Scenario, section: &HumanSection, braces: &BracesSection) -> Result<()> {
    check_effort(scenario, "human.effort", section.effort)?;
    for (i, e) in section.effort_schedule.iter().enumerate() {
        check_effort(
            scenario,
            &format!("human.effort_schedule[{i}] (its effort)"),
            e[1],
        )?;
        scenario.check_range(
            &format!("human.effort_schedule[{i}] (its time)"),
            e[0],
            0.0..1e6,
            "a time (s)",
        )?;
    }
    for (key, value, range, what) in [
        (
            "human.kp_nm_per_rad",
            section.kp_nm_per_rad,
            0.0..1e5,
            "a stiffness (N·m/rad)",
        ),
        (
            "human.kd_nms_per_rad",
            section.kd_nms_per_rad,
            0.0..1e4,
            "a damping (N·m·s/rad)",
        ),
        (
            "human.resistive_scale",
            section.resistive_scale,
            0.0..1e3,
            "a scale",
        ),
        (
            "braces.stiffness_n_per_m",
            braces.stiffness_n_per_m,
            1.0..1e8,
            "a stiffness (N/m)",
        ),
        (
            "braces.damping_ns_per_m",
            braces.damping_ns_per_m,
            0.0..1e6,
            "a damping (N·s/m)",
        ),
        (
            "braces.load_cell_noise_n",
            braces.load_cell_noise_n,
            0.0..1e4,
            "a noise level (N)",
        ),
    ] {
        scenario.check_range(key, value, range, what)?;
    }
    Ok(())
}

/// An effort lies in the closed [0, 1] (1 included: [`Scenario::check_range`]'s ranges are
/// half-open).
fn check_effort(scenario: &Scenario, key: &str, v: f64) -> Result<()> {
    if (0.0..=1.0).contains(&v) {
        return Ok(());
    }
    Err(scenario.error_at(
        key,
        format!("{key} must be an effort between 0 (relaxed) and 1 (carries the leg), got {v}"),
    ))
}

/// The subject's leg from de Leva's tables; their adult range is closed (both ends included),
/// hence not [`Scenario::check_range`].
fn leg_of(scenario: &Scenario, subject: &SubjectSection) -> Result<Leg> {
    let keys = ("subject.mass_kg", "subject.height_m");
    for (key, v, (lo, hi), unit) in [
        (keys.0, subject.mass_kg, MASS_RANGE_KG, "kg"),
        (keys.1, subject.height_m, HEIGHT_RANGE_M, "m"),
    ] {
        if !(lo..=hi).contains(&v) {
            return Err(scenario.error_at(
                key,
                format!("{key} = {v} {unit} is outside the anthropometric tables' adult range [{lo}, {hi}] {unit}"),
            ));
        }
    }
    Leg::of_subject(subject.mass_kg, subject.height_m, subject.sex, keys)
        .map_err(|e| scenario.error_at("subject", e.to_string()))
}

/// Each brace's distance along its human segment (thigh, shank), m; an error where a brace
/// names another link or segment than its own, or lies off its segment.
fn brace_positions(
    scenario: &Scenario,
    robot: &PlanarModel,
    braces: &BracesSection,
    leg: &Leg,
) -> Result<[f64; 2]> {
    let specs: [&BraceSpec; 2] = [&braces.thigh, &braces.shank];
    let mut at = [0.0; 2];
    for (i, ((name, robot_link, want), spec)) in BRACED.iter().zip(specs).enumerate() {
        let link_name = LINKS[*robot_link];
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
        if spec.human_link != *want {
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
    Ok(at)
}

/// The leg is read off the linkage at every crank angle (its reference, the braces' virtual
/// work): the linkage must turn fully.
fn check_full_turn(scenario: &Scenario, robot: &PlanarModel, linkage: &Linkage) -> Result<()> {
    let unassembled = (0..TURN_SAMPLES).find(|&i| {
        linkage
            .kinematics(TAU * i as f64 / TURN_SAMPLES as f64)
            .is_none()
    });
    match unassembled {
        None => Ok(()),
        Some(i) => Err(scenario.error_at(
            "subject",
            format!(
                "a leg strapped into {} needs a linkage whose crank turns fully; it does not assemble {} deg of crank past heel strike",
                robot.source,
                360.0 * i as f64 / TURN_SAMPLES as f64
            ),
        )),
    }
}

/// The linkage at the start (`[initial]`).
struct Start {
    pose: Pose,
    kinematics: Kinematics,
    /// Every linkage joint's coordinate, as [`super::model::JOINTS`].
    joints: [f64; 5],
    crank_radps: f64,
}

impl Start {
    fn of(scenario: &Scenario, linkage: &Linkage, initial: &InitialSection) -> Result<Start> {
        let q0 = initial.crank_rad();
        let (Some(pose), Some(kinematics), Some(joints)) = (
            linkage.pose(q0),
            linkage.kinematics(q0),
            linkage.joint_positions(q0),
        ) else {
            return Err(scenario.error_at(
                "initial.gait_pct",
                format!(
                    "the linkage does not assemble at initial.gait_pct = {}",
                    initial.gait_pct
                ),
            ));
        };
        Ok(Start {
            pose,
            kinematics,
            joints,
            crank_radps: initial.crank_speed_radps,
        })
    }
}

/// A name the leg's URDF, written here, has.
fn named(what: &str, name: &str, i: Option<usize>) -> Result<usize> {
    i.ok_or_else(|| Error::Urdf {
        file: LEG_SOURCE.into(),
        message: format!("the leg's URDF has no {what} '{name}'"),
    })
}

/// The subject's leg URDF (hip at `hip`, brace frames `at` along the segments, every name
/// ending in `sfx`) combined with the model so far (the linkage's, and the other leg's); the
/// leg's hip and knee joints and its thigh and shank links in it.
fn combine(
    robot: &PlanarModel,
    leg: &Leg,
    hip: P2,
    at: [f64; 2],
    sfx: &str,
) -> Result<(PlanarModel, [usize; 2], [usize; 2])> {
    let source = match sfx {
        "" => LEG_SOURCE.to_string(),
        _ => format!("{LEG_SOURCE}, {}", sfx.trim_start_matches('_')),
    };
    let human_model = crate::model::urdf::load_str(&leg.urdf_suffixed(hip, at, sfx), &source)?;
    let model = PlanarModel::combine(&[robot.clone(), human_model])?;
    let n = |base: &str| format!("{base}{sfx}");
    let (hip, knee, thigh, shank) = (
        n("human_hip"),
        n("human_knee"),
        n("human_thigh"),
        n("human_shank"),
    );
    let joints = [
        named("joint", &hip, model.joint_index(&hip))?,
        named("joint", &knee, model.joint_index(&knee))?,
    ];
    let links = [
        named("link", &thigh, model.link_index(&thigh))?,
        named("link", &shank, model.link_index(&shank))?,
    ];
    Ok((model, joints, links))
}

/// Adds each brace's robot-side frame to `model` where the human's brace frame is with the
/// robot at the start and the leg (its hip and knee joints, at hip and knee flexion) along its
/// links; each brace's human frame, robot frame, robot link (as [`LINKS`]) and robot point in
/// the link's pin frame. Every frame's name ends in `sfx`.
fn brace_frames(
    model: &mut PlanarModel,
    linkage: &Linkage,
    start: &Start,
    (joints, leg): ([usize; 2], [f64; 2]),
    sfx: &str,
) -> Result<[(usize, usize, usize, P2); 2]> {
    let mut q = vec![0.0; model.ndofs()];
    for (k, &j) in linkage.index.joints.iter().enumerate() {
        q[j] = start.joints[k];
    }
    (q[joints[0]], q[joints[1]]) = (leg[0], leg[1]);
    let poses = model.forward_kinematics(&q);
    let mut made = [(0, 0, 0, [0.0; 2]); 2];
    for (slot, (name, robot_link, _)) in made.iter_mut().zip(BRACED) {
        let frame = format!("human_{name}_brace{sfx}");
        let hf = named("frame", &frame, model.frame_index(&frame))?;
        let f = &model.frames[hf];
        let p = poses[f.link].transform_point(f.point_in_link);
        let (o, x) = link_ends(&start.kinematics, robot_link);
        let rl = linkage.index.links[robot_link];
        let pose = poses[rl];
        let point = Pose2::new([0.0, 0.0], -pose.angle)
            .transform_point([p[0] - pose.translation[0], p[1] - pose.translation[1]]);
        model.frames.push(Frame {
            name: format!("{name}_brace{sfx}"),
            link: rl,
            point_in_link: point,
        });
        *slot = (
            hf,
            model.frames.len() - 1,
            robot_link,
            to_local(p, o[0], x[0]),
        );
    }
    Ok(made)
}

/// The walker's reference: the normative gait, or the linkage's own path, in the leg's gait
/// phase (the leg's cycle lags the crank's by `phase`, a fraction).
fn walker_reference(
    reference: Reference,
    linkage: &Linkage,
    gait: &Gait,
    phase: f64,
) -> [Periodic; 2] {
    match reference {
        Reference::Normative => [
            Periodic::fit(&gait.thigh, NORMATIVE_HARMONICS),
            Periodic::fit(&gait.knee, NORMATIVE_HARMONICS),
        ],
        Reference::Linkage => {
            let n = TURN_SAMPLES;
            // Every sample assembles: the full turn was checked at these angles.
            let path: Vec<[f64; 2]> = (0..n)
                .filter_map(|i| leg_pose(linkage, TAU * i as f64 / n as f64 + TAU * phase))
                .collect();
            let (t, k): (Vec<f64>, Vec<f64>) = path.iter().map(|p| (p[0], p[1])).unzip();
            [
                Periodic::fit(&t, LINKAGE_HARMONICS),
                Periodic::fit(&k, LINKAGE_HARMONICS),
            ]
        }
    }
}
