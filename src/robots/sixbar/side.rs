//! One linkage of the six-bar on the crank and the leg strapped into it, as the plant sees
//! them: where its pins are in the model, the braces and load cells read from the engine, the
//! leg's joint torques applied to it, and what the recording shows of the leg.

use super::geometry::{Design, Pose};
use super::human::Human;
use super::metrics::Instant;
use super::model::Linkage;
use super::patient::Body;
use super::recording::HumanSample;
use super::setup::Setup;
use crate::cosim::noise::Gaussian;
use crate::cosim::JointState;
use crate::error::{Error, Result};
use crate::linkage::transmission_angle;
use crate::model::PlanarModel;
use crate::physics::force::BushingState;
use crate::physics::World;
use std::f64::consts::TAU;

/// Where the pins are in the model: link origins (A, B, G, D, H) and frames (C, E, K).
pub(super) struct PinFrames {
    pub(super) links: [usize; 5],
    pub(super) frames: [usize; 3],
}

impl PinFrames {
    /// The pins of `linkage` in `model`, its frames' names ending in `suffix`.
    pub(super) fn new(model: &PlanarModel, linkage: &Linkage, suffix: &str) -> Result<PinFrames> {
        let f = |n: &str| {
            let n = format!("{n}{suffix}");
            model.frame_index(&n).ok_or_else(|| Error::Urdf {
                file: model.source.clone(),
                message: format!("the six-bar needs a frame named '{n}'"),
            })
        };
        let l = linkage.index.links;
        Ok(PinFrames {
            links: [l[0], l[2], l[3], l[1], l[4]],
            frames: [f("coupler_C")?, f("coupler_E")?, f("ankle")?],
        })
    }

    pub(super) fn read(&self, w: &World) -> Pose {
        let o = self.links.map(|i| w.link_pose(i).translation);
        let p = self.frames.map(|i| w.frame_position(i));
        Pose {
            a: o[0],
            b: o[1],
            g: o[2],
            d: o[3],
            c: p[0],
            e: p[1],
            h: o[4],
            k: p[2],
        }
    }
}

/// A strapped-in leg's share of the plant: the braces' last states, the load cells.
pub(super) struct HumanPlant<'a> {
    pub(super) human: &'a Human,
    pub(super) braces: [BushingState; 2],
    /// Load cells as read (F_th, F_sh), N.
    pub(super) cells: [f64; 2],
    /// True forces across the links, N.
    pub(super) forces: [f64; 2],
    pub(super) truth_nm: f64,
    /// The leg's hip and knee flexion, rad.
    pub(super) leg: [f64; 2],
    /// The patient layer in the leg (`[patient]`), if it is impaired.
    pub(super) body: Option<Body<'a>>,
}

/// One linkage on the crank and the leg strapped into it.
pub(super) struct SidePlant<'a> {
    pub(super) linkage: &'a Linkage,
    /// How far the side's gait cycle lags the crank's, a fraction.
    pub(super) phase: f64,
    pub(super) pins: PinFrames,
    pub(super) gaps: [f64; 2],
    pub(super) human: Option<HumanPlant<'a>>,
}

/// What the engine shows of a side at a control instant, measured on its bodies.
pub(super) struct Measured {
    pub(super) pins: Pose,
    /// The thigh and knee link angles, rad.
    pub(super) leg_angles: (f64, f64),
    /// Normative thigh and knee at the side's gait phase, rad.
    pub(super) normative: (f64, f64),
    /// Transmission angles at C and H, rad.
    pub(super) transmission: [f64; 2],
}

impl SidePlant<'_> {
    /// The side's gait fraction at crank coordinate `crank` (not wrapped).
    pub(super) fn fraction(&self, crank: f64) -> f64 {
        crank / TAU - self.phase
    }

    pub(super) fn measure(&self, setup: &Setup, world: &World, crank: f64) -> Measured {
        let pins = self.pins.read(world);
        Measured {
            leg_angles: Design::leg_angles(&pins),
            normative: setup.gait.at(self.fraction(crank)),
            transmission: [
                transmission_angle(pins.d, pins.c, pins.b),
                transmission_angle(pins.g, pins.h, pins.e),
            ],
            pins,
        }
    }

    /// The side's figures at an instant: the crank's, with its own link and leg errors.
    pub(super) fn figures(&self, mut k: Instant, m: &Measured) -> Instant {
        let (thigh, knee) = m.leg_angles;
        let (t_ref, k_ref) = m.normative;
        k.link_err_rad = [thigh - t_ref, knee - k_ref];
        if let Some(h) = &self.human {
            k.brace_n = h.forces;
            k.human_err_rad = [h.leg[0] - t_ref, h.leg[1] - k_ref];
        }
        k
    }

    /// Reads the braces on the engine and the load cells (their noise from `noise`).
    pub(super) fn sense(
        &mut self,
        world: &World,
        state: &JointState,
        q: f64,
        noise: &mut Gaussian,
    ) {
        let Some(h) = &mut self.human else {
            return;
        };
        h.braces = h.human.braces.each_ref().map(|b| b.bushing.state(world));
        // The setup checked that the linkage assembles over the turn; were the engine's
        // crank ever where it does not, the last directions would stand.
        if let Some(k) = self.linkage.kinematics(q) {
            h.forces = h.human.load_cell_forces(&h.braces, &k);
            h.truth_nm = h.human.torque_at_crank(&h.braces, &k);
        }
        let sd = h.human.noise_n;
        h.cells = h.forces.map(|f| noise.add(f, sd));
        h.leg = h.human.joints.map(|j| state.q[j]);
    }

    /// The leg's joint torques and its braces, for this physics step.
    pub(super) fn actuate(
        &mut self,
        world: &mut World,
        state: &JointState,
        crank: usize,
        t_s: f64,
    ) {
        let fraction = self.fraction(state.q[crank]).rem_euclid(1.0);
        let Some(h) = &mut self.human else {
            return;
        };
        let human = h.human;
        let (q, qd) = (
            human.joints.map(|j| state.q[j]),
            human.joints.map(|j| state.qd[j]),
        );
        let mut tau = human.walker.torques(
            q,
            qd,
            fraction,
            state.qd[crank] / TAU,
            human.section.effort_at(t_s),
        );
        if let Some(body) = &mut h.body {
            tau = body.torques(&human.walker, t_s, (q, qd), tau);
        }
        for (j, t) in human.joints.iter().zip(tau) {
            world.apply_joint_effort(*j, t);
        }
        human.apply_braces(world);
    }

    /// What the recording shows of the leg.
    pub(super) fn human_sample(&self, world: &World, t_s: f64) -> Option<HumanSample> {
        self.human.as_ref().map(|h| HumanSample {
            hip: world.link_pose(h.human.links[0]).translation,
            knee: world.link_pose(h.human.links[1]).translation,
            ankle_m: h.human.walker.leg.shank.length_m,
            shank_angle: world.link_pose(h.human.links[1]).angle,
            leg: h.leg,
            cells: h.cells,
            forces: h.forces,
            truth_nm: h.truth_nm,
            effort: h.human.section.effort_at(t_s),
            capacity: h.body.as_ref().map(|b| b.capacity()),
            braces: h.braces.map(|b| b.points),
        })
    }
}
