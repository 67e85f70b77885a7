//! What the controlled coordinates follow: minimum-jerk movements (Flash & Hogan 1985:
//! `x(τ) = x₀ + (x₁ − x₀)(10τ³ − 15τ⁴ + 6τ⁵)`, τ = t / T) in joint space through via points
//! or in task space as the centre-out protocol, a raised sine, a ramp, a CSV of time and
//! joint angles, or holding the start.

/// Desired position, velocity and acceleration, one entry per controlled coordinate.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Desired {
    /// Positions, rad or m.
    pub x: Vec<f64>,
    /// Rates.
    pub xd: Vec<f64>,
    /// Accelerations.
    pub xdd: Vec<f64>,
}

/// Which movement of a protocol a time is in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Movement {
    /// Movement index from 0.
    pub index: usize,
    /// Its start and end points (task space), m.
    pub from: [f64; 2],
    /// Its end.
    pub to: [f64; 2],
    /// Whether the time is within the movement (not the hold after it).
    pub moving: bool,
    /// Its start time, s.
    pub start_s: f64,
}

/// A trajectory.
#[derive(Clone, Debug, PartialEq)]
pub enum Trajectory {
    /// Hold the start.
    Hold(Vec<f64>),
    /// Minimum-jerk segments between points, each `move_s` then `hold_s` at rest.
    MinimumJerk {
        /// The points (the first is the start).
        points: Vec<Vec<f64>>,
        /// Movement time, s.
        move_s: f64,
        /// Pause, s.
        hold_s: f64,
    },
    /// `start + amplitude (1 − cos 2πt/T) / 2`.
    Sine {
        /// Start.
        start: Vec<f64>,
        /// Peak offset.
        amplitude: Vec<f64>,
        /// Period, s.
        period_s: f64,
    },
    /// `start + amplitude min(t/T, 1)`.
    Ramp {
        /// Start.
        start: Vec<f64>,
        /// Final offset.
        amplitude: Vec<f64>,
        /// Rise time, s.
        rise_s: f64,
    },
    /// Samples (t, positions), linearly interpolated, held after the last.
    Table {
        /// Times, s, increasing.
        t: Vec<f64>,
        /// Positions per time.
        x: Vec<Vec<f64>>,
    },
}

/// The minimum-jerk profile s(τ) and its first two derivatives in τ.
pub fn minimum_jerk(tau: f64) -> (f64, f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    let (t2, t3) = (t * t, t * t * t);
    (
        10.0 * t3 - 15.0 * t3 * t + 6.0 * t3 * t2,
        30.0 * t2 - 60.0 * t3 + 30.0 * t3 * t,
        60.0 * t - 180.0 * t2 + 120.0 * t3,
    )
}

/// The centre-out protocol's points: from `centre` to each of `targets` targets on a circle of
/// `radius_m` (the first straight ahead, +x, then counter-clockwise) and back.
pub fn centre_out(centre: [f64; 2], targets: usize, radius_m: f64) -> Vec<Vec<f64>> {
    let mut points = vec![centre.to_vec()];
    for k in 0..targets {
        let a = std::f64::consts::TAU * k as f64 / targets as f64;
        points.push(vec![
            centre[0] + radius_m * a.cos(),
            centre[1] + radius_m * a.sin(),
        ]);
        points.push(centre.to_vec());
    }
    points
}

impl Trajectory {
    /// The number of coordinates.
    pub fn dim(&self) -> usize {
        match self {
            Trajectory::Hold(x) => x.len(),
            Trajectory::MinimumJerk { points, .. } => points.first().map_or(0, Vec::len),
            Trajectory::Sine { start, .. } | Trajectory::Ramp { start, .. } => start.len(),
            Trajectory::Table { x, .. } => x.first().map_or(0, Vec::len),
        }
    }

    /// The desired state at time `t_s`.
    pub fn at(&self, t_s: f64) -> Desired {
        let n = self.dim();
        let mut d = Desired {
            x: vec![0.0; n],
            xd: vec![0.0; n],
            xdd: vec![0.0; n],
        };
        match self {
            Trajectory::Hold(x) => d.x.clone_from(x),
            Trajectory::MinimumJerk { points, move_s, .. } => {
                let (seg, tau) = self.segment(t_s);
                let (s, ds, dds) = minimum_jerk(tau);
                let (a, b) = (&points[seg], &points[(seg + 1).min(points.len() - 1)]);
                for i in 0..n {
                    let span = b[i] - a[i];
                    d.x[i] = a[i] + span * s;
                    d.xd[i] = span * ds / move_s;
                    d.xdd[i] = span * dds / (move_s * move_s);
                }
            }
            Trajectory::Sine {
                start,
                amplitude,
                period_s,
            } => {
                let w = std::f64::consts::TAU / period_s;
                for i in 0..n {
                    d.x[i] = start[i] + 0.5 * amplitude[i] * (1.0 - (w * t_s).cos());
                    d.xd[i] = 0.5 * amplitude[i] * w * (w * t_s).sin();
                    d.xdd[i] = 0.5 * amplitude[i] * w * w * (w * t_s).cos();
                }
            }
            Trajectory::Ramp {
                start,
                amplitude,
                rise_s,
            } => {
                let rising = t_s < *rise_s;
                for i in 0..n {
                    d.x[i] = start[i] + amplitude[i] * (t_s / rise_s).min(1.0);
                    d.xd[i] = if rising { amplitude[i] / rise_s } else { 0.0 };
                }
            }
            Trajectory::Table { t, x } => {
                let k = t.partition_point(|&s| s <= t_s);
                if k == 0 || k >= t.len() {
                    d.x.clone_from(&x[k.min(t.len() - 1)]);
                } else {
                    let f = (t_s - t[k - 1]) / (t[k] - t[k - 1]);
                    let h = t[k] - t[k - 1];
                    for (i, (a, b)) in x[k - 1].iter().zip(&x[k]).enumerate() {
                        d.x[i] = a + f * (b - a);
                        d.xd[i] = (b - a) / h;
                    }
                }
            }
        }
        d
    }

    /// The minimum-jerk segment at `t_s` and the normalised time in it (1 while holding; the
    /// last point held after the last segment).
    fn segment(&self, t_s: f64) -> (usize, f64) {
        let Trajectory::MinimumJerk {
            points,
            move_s,
            hold_s,
        } = self
        else {
            return (0, 0.0);
        };
        let cycle = move_s + hold_s;
        let segments = points.len().saturating_sub(1).max(1);
        let k = ((t_s / cycle).floor().max(0.0) as usize).min(segments - 1);
        let tau = ((t_s - k as f64 * cycle) / move_s).clamp(0.0, 1.0);
        (k, tau)
    }

    /// The movement at `t_s` (minimum-jerk trajectories of two coordinates only).
    pub fn movement(&self, t_s: f64) -> Option<Movement> {
        let Trajectory::MinimumJerk {
            points,
            move_s,
            hold_s,
        } = self
        else {
            return None;
        };
        if points.len() < 2 || points[0].len() != 2 {
            return None;
        }
        let cycle = move_s + hold_s;
        let (k, _) = self.segment(t_s);
        let start_s = k as f64 * cycle;
        Some(Movement {
            index: k,
            from: [points[k][0], points[k][1]],
            to: [points[k + 1][0], points[k + 1][1]],
            moving: t_s < start_s + move_s,
            start_s,
        })
    }

    /// A minimum-jerk trajectory's distinct points in a plane (a protocol's centre and targets),
    /// in order of first visit; empty for any other trajectory.
    pub fn waypoints(&self) -> Vec<[f64; 2]> {
        let Trajectory::MinimumJerk { points, .. } = self else {
            return Vec::new();
        };
        let mut out: Vec<[f64; 2]> = Vec::new();
        for p in points.iter().filter(|p| p.len() == 2) {
            let q = [p[0], p[1]];
            if !out.iter().any(|o| (o[0] - q[0]).hypot(o[1] - q[1]) < 1e-9) {
                out.push(q);
            }
        }
        out
    }

    /// Time the whole trajectory takes, s (0 for an endless one).
    pub fn duration_s(&self) -> f64 {
        match self {
            Trajectory::MinimumJerk {
                points,
                move_s,
                hold_s,
            } => points.len().saturating_sub(1) as f64 * (move_s + hold_s),
            Trajectory::Table { t, .. } => t.last().copied().unwrap_or(0.0),
            _ => 0.0,
        }
    }

    /// Every coordinate's least and largest value over `[0, until_s]`, sampled finely.
    pub fn range(&self, until_s: f64) -> Vec<[f64; 2]> {
        let n = self.dim();
        let mut r = vec![[f64::INFINITY, f64::NEG_INFINITY]; n];
        let steps = 2000;
        for k in 0..=steps {
            let d = self.at(until_s * k as f64 / steps as f64);
            for (ri, &x) in r.iter_mut().zip(&d.x) {
                *ri = [ri[0].min(x), ri[1].max(x)];
            }
        }
        r
    }
}
