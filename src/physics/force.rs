//! Force elements between two bodies: cables and bushings, each applying its force at both ends
//! (action and reaction). Like joint efforts they act for one step; a robot's plant re-applies
//! them every physics step from the current state.
//!
//! - A **tension cable** ([`World::apply_cable_tension`]) pulls with a tension that does not
//!   depend on its length: a servo-controlled cable (the cable leg's).
//! - An [`ElasticCable`] is a tension-only spring-damper along the line between its ends, with a
//!   rest length that the robot sets every step (the cable paid out by a winch): slack (no force)
//!   while the distance is shorter than the rest length. Its `from` end may be wound on a pulley
//!   ([`PulleyEnd`]): the cable then leaves the pulley at the tangent point, its force acts
//!   there (a force on the axle and a torque tension × radius on the pulley), and the length
//!   that the rest length is compared with includes the change of the wrapped arc.
//! - A [`Bushing`] is a spring-damper between two frames (a brace strap between a human segment
//!   and a robot link): a force proportional to their separation and relative velocity, and an
//!   optional torsional part on the two bodies' relative rotation.
//!
//! Lengths, stretches and directions are evaluated at the ends' positions a fraction of a step
//! ahead ([`World::force_lookahead_s`]), so that the force rapier holds over its substeps does
//! the work of the potential it comes from; rates at the current velocities.
//!
//! # Limitations
//! - A pulley end measures the tangent point's angle from its direction when the element was
//!   made, wrapped to (−π, π]: the cable's direction must turn by less than half a turn over a run
//!   (the pulley itself may turn any number of times: that enters through the rest length).

use super::World;

/// The `from` end of an [`ElasticCable`] wound on a pulley.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PulleyEnd {
    /// Pulley radius, m.
    pub radius_m: f64,
    /// +1 when the cable, followed from where it is fixed on the rim towards its free end, runs
    /// counter-clockwise around the pulley; −1 clockwise. A pulley turning in this direction
    /// pays the cable out.
    pub direction: f64,
    /// Direction of the tangent point (from the pulley centre, world frame, rad) when the element
    /// was made: the zero of the wrapped-arc term.
    pub reference_angle_rad: f64,
}

/// A tension-only elastic cable between frame `from` and frame `to`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElasticCable {
    /// Frame at the first end (the pulley's centre for a wound end).
    pub from: usize,
    /// Frame at the second end.
    pub to: usize,
    /// Axial stiffness (EA / length), N/m.
    pub stiffness_n_per_m: f64,
    /// Axial damping, N·s/m (acts only while the cable is taut).
    pub damping_ns_per_m: f64,
    /// The `from` end wound on a pulley, if it is.
    pub pulley: Option<PulleyEnd>,
}

/// What an elastic cable is doing at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CableState {
    /// The straight span between its ends (from the tangent point for a wound end), m.
    pub span_m: f64,
    /// The length compared with the rest length: the span, plus the change of the wrapped arc
    /// for a wound end, m.
    pub length_m: f64,
    /// The rest (paid-out) length it was given, m.
    pub rest_length_m: f64,
    /// Rate of stretch: the ends' material velocities along the cable, m/s.
    pub rate_mps: f64,
    /// Tension, N (0 when slack).
    pub tension_n: f64,
    /// Unit vector from the `from` end to the `to` end.
    pub direction: [f64; 2],
    /// Where the cable leaves the `from` end (the tangent point on a pulley), m.
    pub from_point: [f64; 2],
    /// The `to` end, m.
    pub to_point: [f64; 2],
}

impl CableState {
    /// Stretch beyond the rest length, m (negative when slack).
    pub fn stretch_m(&self) -> f64 {
        self.length_m - self.rest_length_m
    }

    /// Strain, stretch over rest length (0 when slack).
    pub fn strain(&self) -> f64 {
        (self.stretch_m() / self.rest_length_m.max(1e-12)).max(0.0)
    }
}

fn wrap_pi(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    a - t * ((a + std::f64::consts::PI) / t).floor()
}

impl ElasticCable {
    /// A point-to-point elastic cable.
    pub fn new(from: usize, to: usize, stiffness_n_per_m: f64, damping_ns_per_m: f64) -> Self {
        Self {
            from,
            to,
            stiffness_n_per_m,
            damping_ns_per_m,
            pulley: None,
        }
    }

    /// An elastic cable wound on a pulley of `radius_m` centred on frame `from` (a frame of the
    /// pulley's own body), running around it in `direction` (±1, see [`PulleyEnd`]), in the
    /// world's current pose.
    pub fn wound(
        world: &World,
        from: usize,
        to: usize,
        radius_m: f64,
        direction: f64,
        stiffness_n_per_m: f64,
        damping_ns_per_m: f64,
    ) -> Self {
        let mut cable = Self::new(from, to, stiffness_n_per_m, damping_ns_per_m);
        let c = world.frame_position(from);
        let p = world.frame_position(to);
        let angle = tangent_angle(c, p, radius_m, direction.signum());
        cable.pulley = Some(PulleyEnd {
            radius_m,
            direction: direction.signum(),
            reference_angle_rad: angle,
        });
        cable
    }

    /// The cable's state now in `world` with rest length `rest_length_m` (what a load cell on
    /// it reads; its energy), without applying it.
    pub fn state(&self, world: &World, rest_length_m: f64) -> CableState {
        self.state_at(world, rest_length_m, false)
    }

    fn state_at(&self, world: &World, rest_length_m: f64, ahead: bool) -> CableState {
        let (p, c) = if ahead {
            (
                world.frame_position_ahead(self.to),
                world.frame_position_ahead(self.from),
            )
        } else {
            (
                world.frame_position(self.to),
                world.frame_position(self.from),
            )
        };
        let (t, length) = match self.pulley {
            None => {
                let span = (p[0] - c[0]).hypot(p[1] - c[1]);
                (c, span)
            }
            Some(end) => {
                let r = end.radius_m;
                let phi = tangent_angle(c, p, r, end.direction);
                let t = [c[0] + r * phi.cos(), c[1] + r * phi.sin()];
                let span = (p[0] - t[0]).hypot(p[1] - t[1]);
                // More arc wrapped (the tangent point further along `direction`) leaves less
                // cable for the span.
                let arc = end.direction * r * wrap_pi(phi - end.reference_angle_rad);
                (t, span + arc)
            }
        };
        let span = (p[0] - t[0]).hypot(p[1] - t[1]);
        let u = if span > 0.0 {
            [(p[0] - t[0]) / span, (p[1] - t[1]) / span]
        } else {
            [0.0, 0.0]
        };
        // The material point of the `from` body at the tangent point (see the module docs).
        let vt = world.velocity_at_point(world.frame_link(self.from), t);
        let vp = world.frame_velocity(self.to);
        let rate = (vp[0] - vt[0]) * u[0] + (vp[1] - vt[1]) * u[1];
        let stretch = length - rest_length_m;
        let tension = if stretch > 0.0 {
            (self.stiffness_n_per_m * stretch + self.damping_ns_per_m * rate).max(0.0)
        } else {
            0.0
        };
        CableState {
            span_m: span,
            length_m: length,
            rest_length_m,
            rate_mps: rate,
            tension_n: tension,
            direction: u,
            from_point: t,
            to_point: p,
        }
    }

    /// Applies the cable's tension for this step (on the `from` body at its leaving point,
    /// towards `to`; on the `to` body at its end, towards `from`), evaluated a fraction of the
    /// step ahead (see the module docs), and returns that state.
    pub fn apply(&self, world: &mut World, rest_length_m: f64) -> CableState {
        let s = self.state_at(world, rest_length_m, true);
        if s.tension_n > 0.0 {
            let f = [s.tension_n * s.direction[0], s.tension_n * s.direction[1]];
            world.apply_force_at_point(world.frame_link(self.from), f, s.from_point);
            world.apply_force_at_point(world.frame_link(self.to), [-f[0], -f[1]], s.to_point);
        }
        s
    }

    /// Elastic energy stored at `state`, J (½ k stretch² while taut).
    pub fn energy_j(&self, state: &CableState) -> f64 {
        let x = state.stretch_m().max(0.0);
        0.5 * self.stiffness_n_per_m * x * x
    }
}

/// Angle (from the centre `c`) of the point where a cable running around a pulley of radius `r`
/// in `direction` leaves it towards `p`.
fn tangent_angle(c: [f64; 2], p: [f64; 2], r: f64, direction: f64) -> f64 {
    let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
    let d = dx.hypot(dy);
    let beta = dy.atan2(dx);
    let half = (r / d.max(r)).clamp(-1.0, 1.0).acos();
    beta - direction * half
}

/// A spring-damper between frame `a` and frame `b` (a brace strap).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bushing {
    /// Frame on the first body.
    pub a: usize,
    /// Frame on the second body.
    pub b: usize,
    /// Translational stiffness, N/m.
    pub stiffness_n_per_m: f64,
    /// Translational damping, N·s/m.
    pub damping_ns_per_m: f64,
    /// Torsional stiffness on the bodies' relative rotation from their pose when the bushing
    /// was made, N·m/rad (0 for a pin-like strap).
    pub torsion_nm_per_rad: f64,
    /// Torsional damping, N·m·s/rad.
    pub torsion_damping_nms_per_rad: f64,
    /// Relative rotation (body b − body a) at rest, rad.
    pub rest_angle_rad: f64,
}

/// What a bushing is doing at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BushingState {
    /// Separation of `a` from `b` (p_a − p_b), m.
    pub stretch_m: [f64; 2],
    /// Force on `a`'s body, N (on `b`'s: its opposite).
    pub force_on_a_n: [f64; 2],
    /// Relative rotation beyond the rest angle, rad.
    pub twist_rad: f64,
    /// Torque on `a`'s body, N·m (on `b`'s: its opposite).
    pub torque_on_a_nm: f64,
    /// Where the force acts on `a` and on `b`, m.
    pub points: [[f64; 2]; 2],
}

impl BushingState {
    /// Length of the separation, m.
    pub fn stretch_length_m(&self) -> f64 {
        self.stretch_m[0].hypot(self.stretch_m[1])
    }
}

impl Bushing {
    /// A translational bushing between frames `a` and `b` resting at the world's current pose
    /// (its torsional part off; set `torsion_*` to add one).
    pub fn new(world: &World, a: usize, b: usize, stiffness: f64, damping: f64) -> Self {
        let rest =
            world.link_pose(world.frame_link(b)).angle - world.link_pose(world.frame_link(a)).angle;
        Self {
            a,
            b,
            stiffness_n_per_m: stiffness,
            damping_ns_per_m: damping,
            torsion_nm_per_rad: 0.0,
            torsion_damping_nms_per_rad: 0.0,
            rest_angle_rad: rest,
        }
    }

    /// The bushing's state now in `world` (what a load cell on it reads; its energy), without
    /// applying it.
    pub fn state(&self, world: &World) -> BushingState {
        self.state_at(world, false)
    }

    fn state_at(&self, world: &World, ahead: bool) -> BushingState {
        let (pa, pb) = if ahead {
            (
                world.frame_position_ahead(self.a),
                world.frame_position_ahead(self.b),
            )
        } else {
            (world.frame_position(self.a), world.frame_position(self.b))
        };
        let (va, vb) = (world.frame_velocity(self.a), world.frame_velocity(self.b));
        let d = [pa[0] - pb[0], pa[1] - pb[1]];
        let dv = [va[0] - vb[0], va[1] - vb[1]];
        let f = [
            -self.stiffness_n_per_m * d[0] - self.damping_ns_per_m * dv[0],
            -self.stiffness_n_per_m * d[1] - self.damping_ns_per_m * dv[1],
        ];
        let (la, lb) = (world.frame_link(self.a), world.frame_link(self.b));
        let (twist, torque) =
            if self.torsion_nm_per_rad > 0.0 || self.torsion_damping_nms_per_rad > 0.0 {
                let rel = world.link_pose(lb).angle - world.link_pose(la).angle;
                let twist = wrap_pi(rel - self.rest_angle_rad);
                let rate = world.link_angular_velocity(lb) - world.link_angular_velocity(la);
                // On a: turns it towards b's rotation.
                (
                    twist,
                    self.torsion_nm_per_rad * twist + self.torsion_damping_nms_per_rad * rate,
                )
            } else {
                (0.0, 0.0)
            };
        BushingState {
            stretch_m: d,
            force_on_a_n: f,
            twist_rad: twist,
            torque_on_a_nm: torque,
            points: [pa, pb],
        }
    }

    /// Applies the bushing for this step, evaluated a fraction of the step ahead (see the
    /// module docs), and returns that state.
    pub fn apply(&self, world: &mut World) -> BushingState {
        let s = self.state_at(world, true);
        let (la, lb) = (world.frame_link(self.a), world.frame_link(self.b));
        let f = s.force_on_a_n;
        world.apply_force_at_point(la, f, s.points[0]);
        world.apply_force_at_point(lb, [-f[0], -f[1]], s.points[1]);
        if s.torque_on_a_nm != 0.0 {
            world.apply_torque(la, s.torque_on_a_nm);
            world.apply_torque(lb, -s.torque_on_a_nm);
        }
        s
    }

    /// Elastic energy stored at `state`, J.
    pub fn energy_j(&self, state: &BushingState) -> f64 {
        let x2 = state.stretch_m[0].powi(2) + state.stretch_m[1].powi(2);
        0.5 * self.stiffness_n_per_m * x2 + 0.5 * self.torsion_nm_per_rad * state.twist_rad.powi(2)
    }
}
