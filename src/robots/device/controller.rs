//! The device's controller library, chosen in `[controller] kind`. Each sees the
//! [`Sensors`] and its own model of the device (the URDF's generic model
//! [`crate::analytic::tree::TreeModel`] with `model_error` in every mass and inertia, projected
//! onto the actuated joints when the device has loops), never the engine.
//!
//! - `joint_impedance`: `τ = K (q_d − q) + D (q̇_d − q̇) + ĝ(q)` on the controlled joints, with
//!   `M̂ q̈_d + Ĉ` and the URDF's springs and damping added when `inverse_dynamics`.
//! - `task_impedance`: `τ = Jᵀ (K (x_d − x) + D (ẋ_d − ẋ)) + ĝ(q)` at a frame, J the frame's
//!   planar Jacobian in the actuated coordinates (`J G` through the loops).
//! - `admittance`: the measured interaction force `F_h` (a load cell on the brace) drives a
//!   virtual mass–damper `M_a ẍ_o + D_a ẋ_o = F_h` whose displacement `x_o` is added to the
//!   reference of a task impedance.
//! - `assist_as_needed`: Emken et al. (2007)'s error-based adaptation with forgetting,
//!   `F_{i+1} = f F_i + g e_i`, of a feed-forward force over the phase of each movement
//!   (50 phase bins, in the movement's along/across frame so that every centre-out
//!   movement teaches the next), on top of a task impedance.
//!
//! Cables: the joint forces become tensions by a closed-form tension distribution
//! `f = f_r + B⁺ (τ − B f_r)` (B the moment arms; a cable that leaves its range is fixed at its
//! bound and the rest re-solved), which needs at least one cable more than the joints they
//! drive: `closed_form` is Pott's, `f_r` the middle of each cable's range (stiff, high
//! tensions); `minimum_norm` takes `f_r = f_min`, the least-norm excess over the least tensions
//! (low tensions, nearest the dedicated cable leg's).

use super::hardware::Cable;
use super::trajectory::{Movement, Trajectory};
use crate::analytic::loops::Projection;
use crate::analytic::tree::TreeModel;
use crate::analytic::AnalyticModel;
use crate::cosim::Controller;
use nalgebra::{DMatrix, DVector};

/// Phase bins of the assist-as-needed feed-forward.
pub const AAN_BINS: usize = 50;

/// What the controller reads at a control instant.
#[derive(Clone, Debug, Default)]
pub struct Sensors {
    /// Time, s.
    pub t_s: f64,
    /// The device's joint coordinates (encoders quantise theirs), rad or m.
    pub q: Vec<f64>,
    /// Their rates, rad/s or m/s (the engine's: encoders quantise the coordinates only).
    pub qd: Vec<f64>,
    /// The brace load cell: the force the human puts on the held frame, N.
    pub brace_force_n: Option<[f64; 2]>,
}

/// What it decides.
#[derive(Clone, Debug, Default)]
pub struct Command {
    /// Effort per motor (in the hardware's motor order), N·m or N.
    pub motor: Vec<f64>,
    /// Tension per cable, N.
    pub tension: Vec<f64>,
    /// The desired state of the controlled coordinates (for the metrics and the trace).
    pub desired: Vec<f64>,
}

/// The law.
#[derive(Clone, Debug)]
pub enum Law {
    /// Joint impedance on these device joints.
    Joint {
        /// Controlled joints.
        joints: Vec<usize>,
        /// Add M̂ q̈_d + Ĉ.
        inverse_dynamics: bool,
    },
    /// Task impedance at a point.
    Task {
        /// Its body.
        link: usize,
        /// Its point in the body's frame.
        point: [f64; 2],
        /// Admittance: virtual mass (kg) and damping (N·s/m); the offset and its rate.
        admittance: Option<(f64, f64, [f64; 2], [f64; 2])>,
        /// Assist-as-needed: forgetting, gain, the feed-forward (along, across) per bin and
        /// the error sums of the movement under way.
        assist: Option<Assist>,
    },
}

/// Emken's adaptation state.
#[derive(Clone, Debug)]
pub struct Assist {
    /// f.
    pub forgetting: f64,
    /// g, N/m.
    pub gain: f64,
    /// Feed-forward per phase bin (along, across the movement), N.
    pub feedforward: Vec<[f64; 2]>,
    /// Error per bin in the movement under way (sum, count).
    errors: Vec<([f64; 2], usize)>,
    /// The movement under way.
    current: Option<usize>,
}

impl Assist {
    /// No feed-forward yet.
    pub fn new(forgetting: f64, gain: f64) -> Assist {
        Assist {
            forgetting,
            gain,
            feedforward: vec![[0.0; 2]; AAN_BINS],
            errors: vec![([0.0; 2], 0); AAN_BINS],
            current: None,
        }
    }

    /// At movement `m`, phase bin `bin`, position error `e` (world): learns at the start of a
    /// new movement, records the error, and returns the feed-forward force (world), N.
    pub fn update(&mut self, m: &Movement, bin: usize, e: [f64; 2]) -> [f64; 2] {
        if self.current != Some(m.index) {
            if self.current.is_some() {
                for (ff, (sum, n)) in self.feedforward.iter_mut().zip(&self.errors) {
                    let mean = if *n > 0 {
                        [sum[0] / *n as f64, sum[1] / *n as f64]
                    } else {
                        [0.0; 2]
                    };
                    for k in 0..2 {
                        ff[k] = self.forgetting * ff[k] + self.gain * mean[k];
                    }
                }
            }
            self.errors = vec![([0.0; 2], 0); AAN_BINS];
            self.current = Some(m.index);
        }
        let (t, n) = frame_of(m);
        let local = [e[0] * t[0] + e[1] * t[1], e[0] * n[0] + e[1] * n[1]];
        let slot = &mut self.errors[bin];
        slot.0[0] += local[0];
        slot.0[1] += local[1];
        slot.1 += 1;
        let ff = self.feedforward[bin];
        [ff[0] * t[0] + ff[1] * n[0], ff[0] * t[1] + ff[1] * n[1]]
    }
}

/// A movement's along (unit, start to end) and across (its left normal) directions.
pub fn frame_of(m: &Movement) -> ([f64; 2], [f64; 2]) {
    let d = [m.to[0] - m.from[0], m.to[1] - m.from[1]];
    let l = d[0].hypot(d[1]).max(1e-12);
    let t = [d[0] / l, d[1] / l];
    (t, [-t[1], t[0]])
}

/// The device's controller.
pub struct DeviceController {
    /// The law.
    pub law: Law,
    /// The controller's model of the device's tree.
    pub model: TreeModel,
    /// Its projection onto the actuated joints, for a device with loops.
    pub projection: Option<Projection>,
    /// Every motor's joint (device index).
    pub motors: Vec<usize>,
    /// The cables.
    pub cables: Vec<Cable>,
    /// The cables' frames: (anchor body, point, attachment body, point).
    pub cable_points: Vec<(usize, [f64; 2], usize, [f64; 2])>,
    /// The trajectory of the controlled coordinates.
    pub trajectory: Trajectory,
    /// K, D.
    pub gains: (f64, f64),
    /// Add ĝ.
    pub gravity_compensation: bool,
    /// The control period, s.
    pub period_s: f64,
    /// The cables' reference tensions `f_r` of the distribution, N.
    pub reference_tension: Vec<f64>,
}

/// How joint forces become cable tensions (`[controller] distribution`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Distribution {
    /// `f_r` at the middle of each cable's range (Pott's closed form).
    ClosedForm,
    /// `f_r = f_min`.
    MinimumNorm,
}

impl Distribution {
    /// The reference tension of a cable with range `[lo, hi]`, N.
    pub fn reference(self, lo: f64, hi: f64) -> f64 {
        match self {
            Distribution::ClosedForm => 0.5 * (lo + hi),
            Distribution::MinimumNorm => lo,
        }
    }
}

impl DeviceController {
    /// Generalised forces on every device joint that realise `tau_actuated` on the actuated
    /// (or, without loops, every) joints, and the gravity compensation to add to them.
    fn gravity(&self, q: &[f64]) -> DVector<f64> {
        if !self.gravity_compensation {
            return DVector::zeros(self.out_dim());
        }
        match &self.projection {
            Some(p) => p.gravity(&self.independent(q)),
            None => self.model.gravity(q),
        }
    }

    fn out_dim(&self) -> usize {
        match &self.projection {
            Some(p) => p.independent().len(),
            None => self.model.ndofs(),
        }
    }

    fn independent(&self, q: &[f64]) -> Vec<f64> {
        self.projection
            .as_ref()
            .map(|p| p.independent().iter().map(|&i| q[i]).collect())
            .unwrap_or_else(|| q.to_vec())
    }

    /// The joint law: forces on the out coordinates.
    fn joint_law(&self, s: &Sensors, joints: &[usize], inverse_dynamics: bool) -> DVector<f64> {
        let d = self.trajectory.at(s.t_s);
        let (k, c) = self.gains;
        let mut tau = self.gravity(&s.q);
        let out: Vec<usize> = match &self.projection {
            Some(p) => p.independent().to_vec(),
            None => (0..self.model.ndofs()).collect(),
        };
        let mut qdd = vec![0.0; out.len()];
        for (i, &j) in joints.iter().enumerate() {
            let Some(r) = out.iter().position(|&o| o == j) else {
                continue;
            };
            tau[r] += k * (d.x[i] - s.q[j]) + c * (d.xd[i] - s.qd[j]);
            qdd[r] = d.xdd[i];
        }
        if inverse_dynamics {
            let u: Vec<f64> = out.iter().map(|&j| s.q[j]).collect();
            let ud: Vec<f64> = out.iter().map(|&j| s.qd[j]).collect();
            let (m, v, passive) = match &self.projection {
                Some(p) => {
                    let r = p.reduced(&u, &ud);
                    (r.mass, r.velocity, r.passive)
                }
                None => (
                    self.model.crba(&u),
                    self.model.coriolis(&u, &ud),
                    self.model.passive(&u, &ud),
                ),
            };
            tau += m * DVector::from_column_slice(&qdd) + v + passive;
        }
        tau
    }

    /// The point's position, velocity and Jacobian in the out coordinates.
    fn task_state(
        &self,
        s: &Sensors,
        link: usize,
        point: [f64; 2],
    ) -> ([f64; 2], [f64; 2], DMatrix<f64>) {
        let x = self.model.point(&s.q, link, point);
        let jt = self.model.point_jacobian(&s.q, link, point);
        let v = &jt * DVector::from_column_slice(&s.qd);
        let j = match &self.projection {
            Some(p) => match p.velocity_map(&s.q) {
                Ok(g) => &jt * g,
                Err(_) => DMatrix::zeros(2, p.independent().len()),
            },
            None => jt,
        };
        (x, [v[0], v[1]], j)
    }

    fn task_law(&mut self, s: &Sensors) -> (DVector<f64>, Vec<f64>) {
        let Law::Task { link, point, .. } = self.law else {
            return (DVector::zeros(self.out_dim()), Vec::new());
        };
        let d = self.trajectory.at(s.t_s);
        let (x, v, j) = self.task_state(s, link, point);
        let (k, c) = self.gains;
        let period = self.period_s;
        let mut xd = [d.x[0], d.x[1]];
        let mut vd = [d.xd[0], d.xd[1]];
        let movement = self.trajectory.movement(s.t_s);
        let mut extra = [0.0; 2];
        if let Law::Task {
            admittance, assist, ..
        } = &mut self.law
        {
            if let (Some((m, b, off, rate)), Some(fh)) = (admittance.as_mut(), s.brace_force_n) {
                for a in 0..2 {
                    let acc = (fh[a] - *b * rate[a]) / *m;
                    rate[a] += acc * period;
                    off[a] += rate[a] * period;
                    xd[a] += off[a];
                    vd[a] += rate[a];
                }
            }
            if let (Some(aan), Some(mv)) = (assist.as_mut(), movement) {
                let phase = if mv.moving {
                    let move_s = match &self.trajectory {
                        Trajectory::MinimumJerk { move_s, .. } => *move_s,
                        _ => 1.0,
                    };
                    ((s.t_s - mv.start_s) / move_s).clamp(0.0, 0.999)
                } else {
                    0.999
                };
                let bin = (phase * AAN_BINS as f64) as usize;
                extra = aan.update(&mv, bin, [xd[0] - x[0], xd[1] - x[1]]);
            }
        }
        let f = DVector::from_vec(vec![
            k * (xd[0] - x[0]) + c * (vd[0] - v[0]) + extra[0],
            k * (xd[1] - x[1]) + c * (vd[1] - v[1]) + extra[1],
        ]);
        (j.transpose() * f + self.gravity(&s.q), xd.to_vec())
    }

    /// The cables' moment arms B (n × m) at q: a tension pulls each end towards the other.
    pub fn moment_arms(&self, q: &[f64]) -> DMatrix<f64> {
        let n = self.model.ndofs();
        let mut b = DMatrix::zeros(n, self.cable_points.len());
        for (i, &(la, pa, lb, pb)) in self.cable_points.iter().enumerate() {
            let (a, t) = (self.model.point(q, la, pa), self.model.point(q, lb, pb));
            let d = [a[0] - t[0], a[1] - t[1]];
            let l = d[0].hypot(d[1]).max(1e-12);
            let u = DVector::from_vec(vec![d[0] / l, d[1] / l]);
            let col = self.model.point_jacobian(q, lb, pb).transpose() * &u
                - self.model.point_jacobian(q, la, pa).transpose() * &u;
            b.set_column(i, &col);
        }
        b
    }
}

/// The closed-form tension distribution with bounds: `f = f_r + B⁺ (τ − B f_r)` over the free
/// cables (`f_r` the reference tensions), a cable outside `[lo, hi]` fixed at its bound (the
/// worst first) and the rest solved again. Where that misses `τ` although tensions in range
/// can give it (fixing a cable early can be wrong), every assignment of the cables to
/// {lower bound, upper bound, free} is tried and the one nearest `f_r` that gives `τ` kept
/// (3^m solves, for up to 8 cables). So `B f = τ` wherever the bounds allow; the bounds hold
/// always.
pub fn distribute(
    b: &DMatrix<f64>,
    tau: &DVector<f64>,
    lo: &[f64],
    hi: &[f64],
    reference: &[f64],
) -> Vec<f64> {
    let first = greedy(b, tau, lo, hi, reference);
    let tol = 1e-9 * (1.0 + tau.amax());
    let misses = |f: &[f64]| (b * DVector::from_column_slice(f) - tau).amax() > tol;
    let m = b.ncols();
    if !misses(&first) || m > 8 {
        return first;
    }
    let mut best: Option<(f64, Vec<f64>)> = None;
    for code in 0..3usize.pow(m as u32) {
        let mut fixed = vec![None; m];
        let mut c = code;
        for (i, slot) in fixed.iter_mut().enumerate() {
            *slot = match c % 3 {
                0 => None,
                1 => Some(lo[i]),
                _ => Some(hi[i]),
            };
            c /= 3;
        }
        let f = solve_free(b, tau, &fixed, reference);
        let inside = f
            .iter()
            .enumerate()
            .all(|(i, &x)| x >= lo[i] - 1e-12 && x <= hi[i] + 1e-12);
        if !inside || misses(&f) {
            continue;
        }
        let d: f64 = f.iter().zip(reference).map(|(x, r)| (x - r).powi(2)).sum();
        if best.as_ref().is_none_or(|(bd, _)| d < *bd) {
            best = Some((d, f));
        }
    }
    best.map_or(first, |(_, f)| {
        f.iter()
            .enumerate()
            .map(|(i, x)| x.clamp(lo[i], hi[i]))
            .collect()
    })
}

/// `f_r + B⁺ (τ − B f_r)` over the cables not `fixed`, the fixed ones at their values.
fn solve_free(
    b: &DMatrix<f64>,
    tau: &DVector<f64>,
    fixed: &[Option<f64>],
    reference: &[f64],
) -> Vec<f64> {
    let m = b.ncols();
    let free: Vec<usize> = (0..m).filter(|&i| fixed[i].is_none()).collect();
    let mut rhs = tau.clone();
    for (i, f) in fixed.iter().enumerate() {
        if let Some(f) = f {
            rhs -= b.column(i) * *f;
        }
    }
    let mut f: Vec<f64> = (0..m).map(|i| fixed[i].unwrap_or(reference[i])).collect();
    if free.is_empty() {
        return f;
    }
    let bf = DMatrix::from_fn(b.nrows(), free.len(), |r, c| b[(r, free[c])]);
    let fm = DVector::from_iterator(free.len(), free.iter().map(|&i| f[i]));
    let pinv = bf
        .clone()
        .pseudo_inverse(1e-12)
        .unwrap_or_else(|_| DMatrix::zeros(free.len(), b.nrows()));
    let sol = &fm + pinv * (rhs - &bf * &fm);
    for (k, &i) in free.iter().enumerate() {
        f[i] = sol[k];
    }
    f
}

/// The closed form with the worst cable out of range fixed at its bound, until none is.
fn greedy(
    b: &DMatrix<f64>,
    tau: &DVector<f64>,
    lo: &[f64],
    hi: &[f64],
    reference: &[f64],
) -> Vec<f64> {
    let m = b.ncols();
    let mut fixed: Vec<Option<f64>> = vec![None; m];
    loop {
        let f = solve_free(b, tau, &fixed, reference);
        let mut worst: Option<(usize, f64, f64)> = None;
        for i in (0..m).filter(|&i| fixed[i].is_none()) {
            let over = (lo[i] - f[i]).max(f[i] - hi[i]);
            if over > 1e-12 && worst.is_none_or(|w| over > w.2) {
                worst = Some((i, f[i].clamp(lo[i], hi[i]), over));
            }
        }
        match worst {
            Some((i, bound, _)) => fixed[i] = Some(bound),
            None => return f,
        }
    }
}

impl Controller for DeviceController {
    type Sensors = Sensors;
    type Command = Command;
    fn update(&mut self, s: &Sensors) -> Command {
        let (tau, desired) = match &self.law {
            Law::Joint {
                joints,
                inverse_dynamics,
            } => {
                let d = self.trajectory.at(s.t_s);
                (self.joint_law(s, &joints.clone(), *inverse_dynamics), d.x)
            }
            Law::Task { .. } => self.task_law(s),
        };
        let out: Vec<usize> = match &self.projection {
            Some(p) => p.independent().to_vec(),
            None => (0..self.model.ndofs()).collect(),
        };
        let motor = self
            .motors
            .iter()
            .map(|j| out.iter().position(|o| o == j).map_or(0.0, |r| tau[r]))
            .collect();
        let tension = if self.cables.is_empty() {
            Vec::new()
        } else {
            let b = self.moment_arms(&s.q);
            // The motors take their joints' share; the cables the rest.
            let mut rest = tau.clone();
            for j in &self.motors {
                if let Some(r) = out.iter().position(|o| o == j) {
                    rest[r] = 0.0;
                }
            }
            let lo: Vec<f64> = self.cables.iter().map(|c| c.f_min).collect();
            let hi: Vec<f64> = self.cables.iter().map(|c| c.f_max).collect();
            distribute(&b, &rest, &lo, &hi, &self.reference_tension)
        };
        Command {
            motor,
            tension,
            desired,
        }
    }
}
