//! The six-bar read back from its URDF, and its analytic 1-DOF model (the paper's Eqs. 6–8).
//!
//! One coordinate, the crank's joint coordinate q (0 at heel strike, growing with the gait
//! cycle). Every body's centre-of-mass velocity and angular velocity are q̇ times a
//! kinematic coefficient from the position analysis ([`super::geometry`]), so
//!
//! K = ½ I(q) q̇², I(q) = Σ mᵢ |∂cᵢ/∂q|² + Jᵢ (∂φᵢ/∂q)², V(q) = Σ mᵢ g yᵢ(q),
//!
//! and Lagrange's equation is I(q) q̈ + ½ I′(q) q̇² + V′(q) = τ. I′ comes from the second
//! kinematic coefficients: I′ = 2 Σ mᵢ ∂cᵢ/∂q · ∂²cᵢ/∂q² + Jᵢ ∂φᵢ/∂q ∂²φᵢ/∂q².
//!
//! Against the printed form: Eq. (6) reads d/dt(∂L/∂θ̇) − ∂L/∂θ = T with L = K − P, the same
//! equation. Eq. (4)–(5) write L = (J₀ + ΣJᵢSᵢ² + …) θ̇² + G, i.e. they fold the ½ of the
//! kinetic energy into the J's, and (7) then gives ∂L/∂θ̇ = 2(…) without the θ̇ that must
//! multiply it (a misprint: the momentum is 2(…)θ̇). In (8) the θ̇² bracket is Σ 2JᵢSᵢ dSᵢ/dθ
//! = ½ I′ in our notation only if the J's carry that ½, consistent with (4); and the gravity
//! term is printed "−∂G/∂θ + ∂G/∂θ₁ ∂θ₁/∂θ + …", where G = −P in (4) makes −dG/dθ = +V′ the
//! right sign only if every term carries the minus: the printed signs of the chain-rule terms
//! disagree with the first (a misprint; the total derivative is what the engine agrees with).
//! (2) also gives the crank's rotational term I₉ θ̇₆² (the coupler's angle) where the crank
//! turns at θ̇.

use super::geometry::{Design, Kinematics, Pose, LINKS, P2};
use crate::error::{Error, Result};
use crate::model::PlanarModel;

/// One moving body as the 1-DOF model sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Inertia about the centre of mass (kg·m²).
    pub inertia_kgm2: f64,
    /// Centre of mass in the body's pin frame: origin at its first pin, first axis towards its
    /// second (m).
    pub com_in_pins: P2,
}

/// Where each piece of the six-bar is in a [`PlanarModel`].
#[derive(Debug, Clone, PartialEq)]
pub struct Indices {
    /// Tree joints, as [`LINKS`] (crank, coupler, rocker, thigh = hip, shank = knee).
    pub joints: [usize; 5],
    /// Bodies, as [`LINKS`].
    pub links: [usize; 5],
    /// The loop closures at C and E.
    pub loops: [usize; 2],
    /// The ankle frame.
    pub ankle: usize,
}

/// The six-bar: its design (from the URDF's pins), bodies, and indices in the model.
#[derive(Debug, Clone, PartialEq)]
pub struct Linkage {
    /// Dimensions and assembly.
    pub design: Design,
    /// The moving bodies, as [`LINKS`].
    pub bodies: [Body; 5],
    /// Indices in the model.
    pub index: Indices,
    /// Gravity (m/s², downward positive).
    pub g_mps2: f64,
}

/// The joint names the six-bar's URDF must have, as [`LINKS`].
pub const JOINTS: [&str; 5] = [
    "crank_joint",
    "coupler_joint",
    "rocker_joint",
    "hip_joint",
    "knee_joint",
];

fn angle(v: P2) -> f64 {
    v[1].atan2(v[0])
}
fn sub(a: P2, b: P2) -> P2 {
    [a[0] - b[0], a[1] - b[1]]
}
fn side(p: P2, q: P2, x: P2) -> f64 {
    let (u, v) = (sub(q, p), sub(x, p));
    (u[0] * v[1] - u[1] * v[0]).signum()
}
fn len(v: P2) -> f64 {
    v[0].hypot(v[1])
}
fn to_local(v: P2, phi: f64) -> P2 {
    let (s, c) = phi.sin_cos();
    [c * v[0] + s * v[1], -s * v[0] + c * v[1]]
}

impl Linkage {
    /// Reads the six-bar from a model loaded from its URDF: the joints [`JOINTS`], the links
    /// [`LINKS`], the frames `coupler_C`, `coupler_E`, `rocker_C`, `shank_E`, `ankle` and the
    /// loops `close_C`, `close_E`. The pose at q = 0 is heel strike; the crank's axis sign is
    /// the direction the gait advances.
    pub fn from_model(model: &PlanarModel, g_mps2: f64) -> Result<Linkage> {
        Self::side_of(model, g_mps2, "")
    }

    /// One side of the bilateral trainer's URDF ([`super::urdf::write_bilateral`]), read as
    /// [`Linkage::from_model`] reads the one-leg trainer's, but every name except the crank's
    /// (`crank_joint`, `crank`: the one crank both sides share) carries `suffix` (`_right`,
    /// `_left`): q = 0 is the side's pose at the URDF's zero, and the crank body, with both
    /// arms, is in every side's bodies as it is in the model (the bilateral model counts it
    /// once, [`Shaft`]).
    pub fn side_of(model: &PlanarModel, g_mps2: f64, suffix: &str) -> Result<Linkage> {
        let err = |m: String| Error::Urdf {
            file: model.source.clone(),
            message: m,
        };
        let find = |what: &str, name: &str, i: Option<usize>| {
            i.ok_or_else(|| err(format!("the six-bar needs a {what} named '{name}'")))
        };
        let named = |k: usize, base: &str| match k {
            0 => base.to_string(),
            _ => format!("{base}{suffix}"),
        };
        let mut joints = [0; 5];
        let mut links = [0; 5];
        for k in 0..5 {
            let (joint, link) = (named(k, JOINTS[k]), named(k, LINKS[k]));
            joints[k] = find("joint", &joint, model.joint_index(&joint))?;
            links[k] = find("link", &link, model.link_index(&link))?;
        }
        let frame = |name: &str| {
            let name = format!("{name}{suffix}");
            find("frame", &name, model.frame_index(&name))
        };
        let lp = |name: &str| {
            let name = format!("{name}{suffix}");
            find(
                "loop",
                &name,
                model.loops.iter().position(|l| l.name == name),
            )
        };
        let index = Indices {
            joints,
            links,
            loops: [lp("close_C")?, lp("close_E")?],
            ankle: frame("ankle")?,
        };
        let x = model.forward_kinematics(&vec![0.0; model.ndofs()]);
        let at_frame = |name: &str| -> Result<P2> {
            let f = &model.frames[frame(name)?];
            Ok(x[f.link].transform_point(f.point_in_link))
        };
        let origin = |k: usize| x[links[k]].translation;
        let (a, d, b, g, h) = (origin(0), origin(1), origin(2), origin(3), origin(4));
        let (c, e, k) = (
            at_frame("coupler_C")?,
            at_frame("coupler_E")?,
            at_frame("ankle")?,
        );
        for (name, p) in [("rocker_C", c), ("shank_E", e)] {
            let q = at_frame(name)?;
            if len(sub(p, q)) > 1e-6 {
                return Err(err(format!("frame '{name}{suffix}' is {:.3} mm from its pin at q = 0: the loops must close at heel strike", 1e3 * len(sub(p, q)))));
            }
        }
        if len(g) > 1e-9 {
            return Err(err(format!(
                "hip_joint{suffix} must be at the world origin (the hip G)"
            )));
        }
        let sign = match model.joints[joints[0]].kind {
            crate::model::JointKind::Revolute { planar_sign } => planar_sign,
            _ => return Err(err("crank_joint must be revolute or continuous".into())),
        };
        let phi_dc = angle(sub(c, d));
        let he = sub(e, h);
        let design = Design {
            a,
            b,
            crank_m: len(sub(d, a)),
            coupler_m: len(sub(c, d)),
            rocker_m: len(sub(c, b)),
            e_in_coupler: to_local(sub(e, d), phi_dc),
            thigh_m: len(h),
            shank_he_m: len(he),
            shank_hk_m: len(sub(k, h)),
            ankle_offset_rad: angle(sub(k, h)) - angle(he),
            crank_at_heel_strike_rad: angle(sub(d, a)),
            crank_direction: sign,
            branch_c: side(d, b, c),
            branch_h: side(g, e, h),
        };
        let pose = design
            .pose(design.crank_at_heel_strike_rad)
            .ok_or_else(|| err("the six-bar does not assemble at heel strike".into()))?;
        let pins = pose.link_pins();
        let mut bodies = vec![];
        for kk in 0..5 {
            let l = &model.links[links[kk]];
            let com = x[links[kk]].transform_point(l.com_in_link);
            let phi = angle(sub(pins[kk][1], pins[kk][0]));
            bodies.push(Body {
                mass_kg: l.mass_kg,
                inertia_kgm2: l.inertia_kgm2,
                com_in_pins: to_local(sub(com, pins[kk][0]), phi),
            });
        }
        Ok(Linkage {
            design,
            bodies: bodies.try_into().map_err(|_| {
                Error::Simulation("the six-bar's model needs five moving links".into())
            })?,
            index,
            g_mps2,
        })
    }

    /// The geometric crank angle (of AD from +x) at crank coordinate q.
    pub fn crank_angle(&self, q: f64) -> f64 {
        self.design.crank_at_heel_strike_rad + self.design.crank_direction * q
    }

    /// Kinematics at crank coordinate q, with derivatives taken in q.
    pub fn kinematics(&self, q: f64) -> Option<Kinematics> {
        let mut k = self.design.kinematics(self.crank_angle(q))?;
        let s = self.design.crank_direction;
        for p in [&mut k.dx] {
            for v in [
                &mut p.a, &mut p.b, &mut p.g, &mut p.d, &mut p.c, &mut p.e, &mut p.h, &mut p.k,
            ] {
                *v = [s * v[0], s * v[1]];
            }
        }
        Some(k)
    }

    /// Reduced inertia I(q) (kg·m²), its slope I′(q) and the gravity torque V′(q) (N·m).
    pub fn reduced(&self, q: f64) -> Option<(f64, f64, f64)> {
        let k = self.kinematics(q)?;
        let (px, pd, pdd) = (k.x.link_pins(), k.dx.link_pins(), k.ddx.link_pins());
        let (mut i, mut di, mut dv) = (0.0, 0.0, 0.0);
        for (n, b) in self.bodies.iter().enumerate() {
            let p0 = [px[n][0], pd[n][0], pdd[n][0]];
            let p1 = [px[n][1], pd[n][1], pdd[n][1]];
            let c = super::geometry::on_link(b.com_in_pins, p0, p1);
            let r = sub(p1[0], p0[0]);
            let l2 = r[0] * r[0] + r[1] * r[1];
            let cr = |a: P2, b: P2| a[0] * b[1] - a[1] * b[0];
            let w = cr(r, sub(p1[1], p0[1])) / l2;
            let al = cr(r, sub(p1[2], p0[2])) / l2;
            i += b.mass_kg * (c[1][0].powi(2) + c[1][1].powi(2)) + b.inertia_kgm2 * w * w;
            di += 2.0
                * (b.mass_kg * (c[1][0] * c[2][0] + c[1][1] * c[2][1]) + b.inertia_kgm2 * w * al);
            dv += b.mass_kg * self.g_mps2 * c[1][1];
        }
        Some((i, di, dv))
    }

    /// Crank acceleration (rad/s²) under crank torque `tau` (N·m).
    pub fn acceleration(&self, q: f64, qd: f64, tau: f64) -> Option<f64> {
        let (i, di, dv) = self.reduced(q)?;
        Some((tau - 0.5 * di * qd * qd - dv) / i)
    }

    /// The torque (N·m) that gives crank acceleration `qdd` at (q, q̇): the model's T_rob.
    pub fn torque(&self, q: f64, qd: f64, qdd: f64) -> Option<f64> {
        let (i, di, dv) = self.reduced(q)?;
        Some(i * qdd + 0.5 * di * qd * qd + dv)
    }

    /// Kinetic and potential energy (J) at (q, q̇); potential from the centres of mass at height 0.
    pub fn energy(&self, q: f64, qd: f64) -> Option<(f64, f64)> {
        let (i, _, _) = self.reduced(q)?;
        let k = self.kinematics(q)?;
        let pins = k.x.link_pins();
        let v: f64 = self
            .bodies
            .iter()
            .enumerate()
            .map(|(n, b)| {
                let c = super::geometry::on_link(b.com_in_pins, [pins[n][0]; 3], [pins[n][1]; 3]);
                b.mass_kg * self.g_mps2 * c[0][1]
            })
            .sum();
        Some((0.5 * i * qd * qd, v))
    }

    /// Every tree joint's coordinate at crank coordinate q, in [`JOINTS`]' order: each link's
    /// angle change from heel strike, relative to its parent's (the planar sign of each joint
    /// is +1 but the crank's, which is the gait direction).
    pub fn joint_positions(&self, q: f64) -> Option<[f64; 5]> {
        let p0 = self.design.pose(self.design.crank_at_heel_strike_rad)?;
        let p = self.design.pose(self.crank_angle(q))?;
        let dphi = |pins: &[P2], pins0: &[P2]| {
            let d = angle(sub(pins[1], pins[0])) - angle(sub(pins0[1], pins0[0]));
            (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
        };
        let (l, l0) = (p.link_pins(), p0.link_pins());
        let phi: Vec<f64> = (0..5).map(|k| dphi(&l[k], &l0[k])).collect();
        // The crank's coordinate is q itself (it may exceed a turn); the others are relative
        // angles: coupler to crank, shank to thigh.
        Some([
            q,
            phi[1] - self.design.crank_direction * q,
            phi[2],
            phi[3],
            phi[4] - phi[3],
        ])
    }

    /// Every tree joint's rate at (q, q̇), as [`Linkage::joint_positions`].
    pub fn joint_velocities(&self, q: f64, qd: f64) -> Option<[f64; 5]> {
        let k = self.kinematics(q)?;
        let (x, dx) = (k.x.link_pins(), k.dx.link_pins());
        let w = |n: usize| {
            let r = sub(x[n][1], x[n][0]);
            let dr = sub(dx[n][1], dx[n][0]);
            (r[0] * dr[1] - r[1] * dr[0]) / (r[0] * r[0] + r[1] * r[1])
        };
        let s = self.design.crank_direction;
        Some([
            qd,
            (w(1) - s) * qd,
            w(2) * qd,
            w(3) * qd,
            (w(4) - w(3)) * qd,
        ])
    }

    /// The pose at crank coordinate q.
    pub fn pose(&self, q: f64) -> Option<Pose> {
        self.design.pose(self.crank_angle(q))
    }
}

impl Linkage {
    /// The same linkage without the crank's body (its mass and inertia 0): a side of the
    /// bilateral trainer whose crank the other side's model carries ([`Shaft`]).
    pub fn without_crank(&self) -> Linkage {
        let mut l = self.clone();
        l.bodies[0] = Body {
            mass_kg: 0.0,
            inertia_kgm2: 0.0,
            com_in_pins: [0.0, 0.0],
        };
        l
    }
}

/// What the crank motor turns: the one-leg trainer's linkage, or the bilateral trainer's two
/// on one crank. Its 1-DOF model is their sum in the crank coordinate q,
///
/// I(q) = I_R(q) + I_L(q), V(q) = V_R(q) + V_L(q) (and I′, V′ likewise),
///
/// where the left side, the same design a phase φ behind, is I_L(q) = I_R(q − φ) but for the
/// crank's body: the right side's model carries the crank (both arms and the rotor), the
/// left's none ([`Linkage::without_crank`]). With φ = π (the paper's half a cycle),
/// I(q) = I_R(q) + I_R(q + π) less the crank counted once.
#[derive(Debug, Clone, PartialEq)]
pub struct Shaft {
    /// The linkages on the crank: one, or the right then the left (without the crank).
    pub sides: Vec<Linkage>,
}

impl Shaft {
    /// The one-leg trainer's crank.
    pub fn one(linkage: Linkage) -> Shaft {
        Shaft {
            sides: vec![linkage],
        }
    }

    /// Reduced inertia I(q) (kg·m²), its slope I′(q) and the gravity torque V′(q) (N·m),
    /// summed over the sides.
    pub fn reduced(&self, q: f64) -> Option<(f64, f64, f64)> {
        let mut sum = self.sides.first()?.reduced(q)?;
        for side in &self.sides[1..] {
            let (i, di, dv) = side.reduced(q)?;
            sum = (sum.0 + i, sum.1 + di, sum.2 + dv);
        }
        Some(sum)
    }

    /// Crank acceleration (rad/s²) under crank torque `tau` (N·m).
    pub fn acceleration(&self, q: f64, qd: f64, tau: f64) -> Option<f64> {
        let (i, di, dv) = self.reduced(q)?;
        Some((tau - 0.5 * di * qd * qd - dv) / i)
    }

    /// The torque (N·m) that gives crank acceleration `qdd` at (q, q̇): the model's T_rob
    /// for every side at once.
    pub fn torque(&self, q: f64, qd: f64, qdd: f64) -> Option<f64> {
        let (i, di, dv) = self.reduced(q)?;
        Some(i * qdd + 0.5 * di * qd * qd + dv)
    }

    /// Kinetic and potential energy (J) at (q, q̇), summed over the sides.
    pub fn energy(&self, q: f64, qd: f64) -> Option<(f64, f64)> {
        let mut sum = (0.0, 0.0);
        for side in &self.sides {
            let (k, v) = side.energy(q, qd)?;
            sum = (sum.0 + k, sum.1 + v);
        }
        Some(sum)
    }
}
