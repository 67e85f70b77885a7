//! The safety supervisor: between the controller and the plant, it watches what the device's
//! own sensors say (never the engine's truth) and trips on the first limit broken; the robot's
//! plant then brings the device to its safe state by the configured response.
//!
//! Checks, each named by its scenario key (the message of a trip and of a healthy run that
//! trips names it):
//! - `supervisor.range_deg`: software end stops, an encoder beyond the range by more than
//!   `end_stop_margin_deg`;
//! - `supervisor.max_speed_degps`: a joint's measured rate;
//! - `supervisor.max_force_n`: a load cell's reading (the interaction force), looking
//!   `force_lead_s` ahead along its rise since the last instant (the time the response takes
//!   to hold, so that the force it holds is under the limit, not the force it tripped at);
//! - `supervisor.min_force_n`: a load cell reading under it (a cable gone slack or snapped, or
//!   paid out by its motor: a cable robot keeps its cables in tension);
//! - `supervisor.max_torque_nm`: the commanded actuator torque (or tension) at a joint;
//! - `supervisor.following_error_deg`: an encoder against the reference (what the drive asks
//!   of the joint: a stuck or drifting encoder, a lost actuator, a snapped cable all show here);
//! - `supervisor.stale_s`: a reading unchanged, to the bit, for that long while the reference
//!   moves (a stuck encoder, a dropped-out or saturated load cell);
//! - `supervisor.plausibility_torque_nm` (with `plausibility_accel_degps2` and
//!   `plausibility_periods`): the actuator against its joint's motion (a wiring fault, the
//!   motor turning the wrong way). The joint's acceleration is the measured rate's difference
//!   over the last `plausibility_periods` control periods; it trips when the torque in force
//!   (commanded at the previous instant) is above `plausibility_torque_nm` and the joint
//!   accelerates against it by more than `plausibility_accel_degps2`, at that many instants
//!   in a row. A healthy drive may hold a load while its joint slows (the torque's sign says
//!   nothing of the acceleration's then), so the torque must be larger than what the healthy
//!   exercise holds, and the acceleration beyond the rate's quantisation; the robot's
//!   defaults say how they are chosen. Each actuator is paired with the rate of the same index
//!   (the same joint coordinate); a robot without a default has it off (an infinite torque);
//! - `supervisor.watchdog_periods`: the command held longer than that many control periods;
//! - `supervisor.cable_length_error_m`: a winch's measured cable length against the length the
//!   encoders predict through the device's geometry ([`Supervisor::check_lengths`]; a drifting
//!   encoder the controller makes follow the path shows here).

use super::config::Response;

/// The supervisor's limits, checked (SI units, radians).
#[derive(Clone, Debug, PartialEq)]
pub struct Limits {
    /// It acts on a trip (off: it only reports what it would have caught).
    pub enabled: bool,
    /// Each patient joint's range, rad.
    pub range_rad: Vec<[f64; 2]>,
    /// Software end stops beyond the range, rad.
    pub end_stop_rad: f64,
    /// Joint speed limit, rad/s.
    pub max_speed_radps: f64,
    /// Interaction-force limit, N.
    pub max_force_n: f64,
    /// The force check's look-ahead, s: a reading plus its rise over this long.
    pub force_lead_s: f64,
    /// The least load-cell reading, N (`f64::NEG_INFINITY`: no such check).
    pub min_force_n: f64,
    /// Actuator torque limit at the joints, N·m (or N for a tension).
    pub max_torque_nm: f64,
    /// Following-error limit, rad.
    pub following_rad: f64,
    /// Staleness, s.
    pub stale_s: f64,
    /// The actuator's plausibility against its joint's motion.
    pub plausibility: Plausibility,
    /// Watchdog, control periods.
    pub watchdog_periods: u32,
    /// Time to the safe state, s.
    pub safe_within_s: f64,
    /// The response.
    pub response: Response,
    /// A controlled stop's ramp, s.
    pub ramp_s: f64,
    /// Cable-length tolerance, m (`None`: the winches do not measure their cables).
    pub cable_length_m: Option<f64>,
}

/// The plausibility check's limits (`supervisor.plausibility_*`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plausibility {
    /// The torque in force above which its sign must agree with the joint's acceleration, N·m
    /// (infinite: the check is off).
    pub torque_nm: f64,
    /// The acceleration against the torque beyond which they disagree, rad/s².
    pub accel_radps2: f64,
    /// The window of the acceleration, and the instants in a row they must disagree, control
    /// periods.
    pub periods: u32,
}

impl Plausibility {
    /// The check off (a robot without a default).
    pub const OFF: Plausibility = Plausibility {
        torque_nm: f64::INFINITY,
        accel_radps2: 0.0,
        periods: 1,
    };
}

/// What the supervisor reads at a control instant: the device's measurements and its command.
#[derive(Clone, Copy, Debug)]
pub struct Observation<'a> {
    /// Time, s.
    pub t_s: f64,
    /// The patient joints' angles as the device measures them, rad (the end stops; empty on
    /// a device that cannot see them).
    pub angles_rad: &'a [f64],
    /// The measured rates of the device's joints, rad/s.
    pub rates_radps: &'a [f64],
    /// The device's encoders, rad.
    pub encoders_rad: &'a [f64],
    /// The reference the device drives each encoder to, rad (`None`: no following check).
    pub reference_rad: Option<&'a [f64]>,
    /// The interaction forces the device measures or commands, N.
    pub forces_n: &'a [f64],
    /// The commanded actuator torques (or tensions), N·m or N.
    pub torques_nm: &'a [f64],
    /// The measurements watched for staleness besides the encoders (load cells, torque
    /// meters; not a commanded value, which may rightly stay put).
    pub others: &'a [f64],
}

/// The trip: when, by which check, why.
#[derive(Clone, Debug, PartialEq)]
pub struct Trip {
    /// Time, s.
    pub t_s: f64,
    /// The check's scenario key.
    pub key: &'static str,
    /// What it saw.
    pub why: String,
}

/// What the plant applies at a physics step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Output {
    /// The command as it is.
    Normal,
    /// A controlled stop under way: the command's part above the hold, scaled by this (1 → 0).
    Ramp(f64),
    /// The safe state: the response in force.
    Safe(Response),
}

#[derive(Clone, Debug)]
struct Channel {
    value: f64,
    since_s: f64,
    reference_at_since: Option<f64>,
}

/// What the plausibility check keeps between instants: the measured rates of the window
/// (oldest first), the torques in force, each actuator's instants in a row against.
#[derive(Clone, Debug, Default)]
struct Motion {
    rates: std::collections::VecDeque<(f64, Vec<f64>)>,
    in_force: Vec<f64>,
    against: Vec<u32>,
}

/// The supervisor of one run.
#[derive(Clone, Debug)]
pub struct Supervisor {
    limits: Limits,
    trip: Option<Trip>,
    safe_s: Option<f64>,
    channels: Vec<Channel>,
    motion: Motion,
    held: u32,
    /// The load cells' magnitudes at the last instant, (time, N).
    forces: Option<(f64, Vec<f64>)>,
}

impl Supervisor {
    /// A supervisor with `limits`.
    pub fn new(limits: Limits) -> Supervisor {
        Supervisor {
            limits,
            trip: None,
            safe_s: None,
            channels: Vec::new(),
            motion: Motion::default(),
            held: 0,
            forces: None,
        }
    }

    /// Its limits.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// The trip, once there is one.
    pub fn trip(&self) -> Option<&Trip> {
        self.trip.as_ref()
    }

    /// When the safe state was in force, s.
    pub fn safe_s(&self) -> Option<f64> {
        self.safe_s
    }

    fn trip_on(&mut self, t_s: f64, key: &'static str, why: String) -> Option<&Trip> {
        if self.trip.is_none() {
            self.trip = Some(Trip { t_s, key, why });
            return self.trip.as_ref();
        }
        None
    }

    /// The watchdog at a control instant: `fresh` whether a new command came this period.
    /// Returns the trip when it trips now.
    pub fn watchdog(&mut self, t_s: f64, fresh: bool) -> Option<&Trip> {
        self.held = if fresh { 0 } else { self.held + 1 };
        if self.held > self.limits.watchdog_periods {
            let n = self.held;
            return self.trip_on(
                t_s,
                "supervisor.watchdog_periods",
                format!("the command was held {n} control periods"),
            );
        }
        None
    }

    /// The checks at a control instant. Returns the trip when it trips now.
    pub fn check(&mut self, o: &Observation) -> Option<&Trip> {
        if self.trip.is_some() {
            return None;
        }
        let l = &self.limits;
        let deg = f64::to_degrees;
        for (j, (&q, r)) in o.angles_rad.iter().zip(&l.range_rad).enumerate() {
            if q < r[0] - l.end_stop_rad || q > r[1] + l.end_stop_rad {
                let why = format!(
                    "joint {j} read {:.2} deg, beyond [{:.1}, {:.1}] deg by more than {:.1} deg",
                    deg(q),
                    deg(r[0]),
                    deg(r[1]),
                    deg(l.end_stop_rad)
                );
                return self.trip_on(o.t_s, "supervisor.range_deg", why);
            }
        }
        if let Some(&w) = o.rates_radps.iter().find(|w| w.abs() > l.max_speed_radps) {
            let why = format!(
                "a joint read {:.1} deg/s (limit {:.1})",
                deg(w),
                deg(l.max_speed_radps)
            );
            return self.trip_on(o.t_s, "supervisor.max_speed_degps", why);
        }
        if let Some((f, ahead)) = self.force_ahead(o) {
            let l = &self.limits;
            let why = if ahead > f.abs() {
                format!(
                    "a load cell read {f:.1} N, rising to {ahead:.1} N within {:.0} ms (limit {:.1} N)",
                    l.force_lead_s * 1e3,
                    l.max_force_n
                )
            } else {
                format!("a load cell read {f:.1} N (limit {:.1} N)", l.max_force_n)
            };
            return self.trip_on(o.t_s, "supervisor.max_force_n", why);
        }
        let l = &self.limits;
        if let Some(&f) = o.forces_n.iter().find(|&&f| f < l.min_force_n) {
            let why = format!(
                "a load cell read {f:.1} N (a slack cable: least {:.1} N)",
                l.min_force_n
            );
            return self.trip_on(o.t_s, "supervisor.min_force_n", why);
        }
        if let Some(&u) = o.torques_nm.iter().find(|u| u.abs() > l.max_torque_nm) {
            let why = format!(
                "an actuator was asked {u:.2} (limit {:.2})",
                l.max_torque_nm
            );
            return self.trip_on(o.t_s, "supervisor.max_torque_nm", why);
        }
        if let Some(reference) = o.reference_rad {
            for (j, (&q, &r)) in o.encoders_rad.iter().zip(reference).enumerate() {
                if (q - r).abs() > l.following_rad {
                    let why = format!(
                        "joint {j} is {:.2} deg from its reference (limit {:.2})",
                        deg(q - r),
                        deg(l.following_rad)
                    );
                    return self.trip_on(o.t_s, "supervisor.following_error_deg", why);
                }
            }
        }
        if let Some((j, u, a)) = self.against(o) {
            let p = &self.limits.plausibility;
            let why = format!(
                "actuator {j} pushed {u:.2} while its joint accelerated {:.0} deg/s² the other way over {} periods (limits {:.2}, {:.0} deg/s²)",
                deg(a.abs()),
                p.periods,
                p.torque_nm,
                deg(p.accel_radps2)
            );
            return self.trip_on(o.t_s, "supervisor.plausibility_torque_nm", why);
        }
        self.stale(o)
    }

    /// The first load cell whose reading, looked `force_lead_s` ahead along its rise since the
    /// last instant, passes the limit: (its reading, the force ahead). Keeps the readings.
    fn force_ahead(&mut self, o: &Observation) -> Option<(f64, f64)> {
        let l = &self.limits;
        let last = &self.forces;
        let hit = o.forces_n.iter().enumerate().find_map(|(i, &f)| {
            let rise = match last {
                Some((t, before)) if o.t_s > *t => {
                    before.get(i).map_or(0.0, |b| (f.abs() - b) / (o.t_s - t))
                }
                _ => 0.0,
            };
            let ahead = f.abs() + l.force_lead_s * rise.max(0.0);
            (ahead > l.max_force_n).then_some((f, ahead))
        });
        // The readings kept in place (the check runs every control period).
        let (t, kept) = self.forces.get_or_insert_with(|| (o.t_s, Vec::new()));
        *t = o.t_s;
        kept.clear();
        kept.extend(o.forces_n.iter().map(|f| f.abs()));
        hit
    }

    /// The plausibility check: the actuator (its index), the torque in force and the
    /// acceleration, when one has accelerated its joint the other way at `periods` instants in
    /// a row.
    fn against(&mut self, o: &Observation) -> Option<(usize, f64, f64)> {
        let p = self.limits.plausibility;
        let m = &mut self.motion;
        let n = p.periods.max(1) as usize;
        let mut oldest = match m.rates.len() > n {
            true => m.rates.pop_front().map(|(_, v)| v).unwrap_or_default(),
            false => Vec::new(),
        };
        oldest.clear();
        oldest.extend_from_slice(o.rates_radps);
        m.rates.push_back((o.t_s, oldest));
        let in_force = std::mem::take(&mut m.in_force);
        m.in_force.extend_from_slice(o.torques_nm);
        let (t0, w0) = m.rates.front()?;
        if !p.torque_nm.is_finite() || m.rates.len() <= n || o.t_s <= *t0 {
            return None;
        }
        m.against.resize(in_force.len(), 0);
        let mut hit = None;
        for (j, (&u, (w, w0))) in in_force
            .iter()
            .zip(o.rates_radps.iter().zip(w0))
            .enumerate()
        {
            let a = (w - w0) / (o.t_s - t0);
            let count = &mut m.against[j];
            *count = match u.abs() > p.torque_nm && a * u.signum() < -p.accel_radps2 {
                true => *count + 1,
                false => 0,
            };
            if *count >= p.periods && hit.is_none() {
                hit = Some((j, u, a));
            }
        }
        hit
    }

    /// The cable lengths the winches measured at `t_s` against those the encoders predict
    /// through the device's own geometry, m, cable by cable. Returns the trip when it trips now.
    pub fn check_lengths(
        &mut self,
        t_s: f64,
        measured_m: &[f64],
        predicted_m: &[f64],
    ) -> Option<&Trip> {
        let tolerance = self.limits.cable_length_m?;
        if self.trip.is_some() {
            return None;
        }
        let (i, d) = measured_m
            .iter()
            .zip(predicted_m)
            .map(|(m, p)| m - p)
            .enumerate()
            .find(|(_, d)| d.abs() > tolerance)?;
        let why = format!(
            "cable {} measured {:+.2} mm from the length its encoders predict (limit {:.2} mm)",
            i + 1,
            d * 1e3,
            tolerance * 1e3
        );
        self.trip_on(t_s, "supervisor.cable_length_error_m", why)
    }

    /// A reading unchanged to the bit for `stale_s` while the reference moved by more than
    /// half a degree.
    fn stale(&mut self, o: &Observation) -> Option<&Trip> {
        let moving = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => (a - b).abs() > 0.5f64.to_radians(),
            _ => false,
        };
        let reference = |k: usize| {
            o.reference_rad
                .and_then(|r| r.get(k.min(r.len().saturating_sub(1))).copied())
        };
        let values = o.encoders_rad.iter().chain(o.others).copied();
        let mut hit = None;
        for (k, v) in values.enumerate() {
            let r = reference(k);
            if self.channels.len() <= k {
                self.channels.push(Channel {
                    value: v,
                    since_s: o.t_s,
                    reference_at_since: r,
                });
                continue;
            }
            let c = &mut self.channels[k];
            if c.value.to_bits() != v.to_bits() {
                *c = Channel {
                    value: v,
                    since_s: o.t_s,
                    reference_at_since: r,
                };
            } else if o.t_s - c.since_s >= self.limits.stale_s - 1e-9
                && moving(c.reference_at_since, r)
                && hit.is_none()
            {
                hit = Some((k, o.t_s - c.since_s));
            }
        }
        let (k, dt) = hit?;
        let what = if k < o.encoders_rad.len() {
            "an encoder"
        } else {
            "a load cell or torque meter"
        };
        self.trip_on(
            o.t_s,
            "supervisor.stale_s",
            format!("{what} read the same value for {dt:.3} s while the reference moved"),
        )
    }

    /// What the plant applies at `t_s` (a physics step); notes when the safe state is in
    /// force.
    pub fn output(&mut self, t_s: f64) -> Output {
        let Some(trip) = &self.trip else {
            return Output::Normal;
        };
        if !self.limits.enabled {
            return Output::Normal;
        }
        let since = t_s - trip.t_s;
        let out = match self.limits.response {
            Response::Stop if since < self.limits.ramp_s => {
                Output::Ramp(1.0 - since / self.limits.ramp_s)
            }
            r => Output::Safe(r),
        };
        if matches!(out, Output::Safe(_)) && self.safe_s.is_none() {
            self.safe_s = Some(t_s);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: f64 = 0.002;

    fn limits() -> Limits {
        Limits {
            enabled: true,
            range_rad: Vec::new(),
            end_stop_rad: 0.0,
            max_speed_radps: 100.0,
            max_force_n: 400.0,
            force_lead_s: 0.0,
            min_force_n: f64::NEG_INFINITY,
            max_torque_nm: 120.0,
            following_rad: 1.0,
            stale_s: 1.0,
            plausibility: Plausibility {
                torque_nm: 6.0,
                accel_radps2: 6.0,
                periods: 4,
            },
            watchdog_periods: 1,
            safe_within_s: 0.1,
            response: Response::TorqueOff,
            ramp_s: 0.05,
            cable_length_m: None,
        }
    }

    /// Runs `n` instants of a joint at rate `w(k)` under torque `u(k)`; the first trip's
    /// instant and key.
    fn run(
        limits: Limits,
        n: usize,
        w: impl Fn(usize) -> f64,
        u: impl Fn(usize) -> f64,
    ) -> Option<(usize, &'static str)> {
        let mut s = Supervisor::new(limits);
        for k in 0..n {
            let (rate, torque, q) = ([w(k)], [u(k)], [k as f64 * 0.01]);
            let o = Observation {
                t_s: k as f64 * T,
                angles_rad: &[],
                rates_radps: &rate,
                encoders_rad: &q,
                reference_rad: None,
                forces_n: &[],
                torques_nm: &torque,
                others: &[],
            };
            if let Some(t) = s.check(&o) {
                return Some((k, t.key));
            }
        }
        None
    }

    #[test]
    fn a_joint_accelerating_against_a_large_torque_trips_after_the_window_and_the_periods() {
        // From instant 10 on the joint accelerates at -20 rad/s² while the torque pushes +10.
        let w = |k: usize| 3.0 - 20.0 * T * k.saturating_sub(10) as f64;
        let hit = run(limits(), 40, w, |_| 10.0);
        // The window (4 periods) must hold some of the fall before the acceleration is seen
        // (the rate first drops at instant 11: at 11 its 4-period difference is a quarter of
        // it, 5 rad/s²; at 12 10 rad/s²), then 4 instants in a row.
        assert_eq!(hit, Some((15, "supervisor.plausibility_torque_nm")));
    }

    /// The first instant (of 50) a load cell going at `rate` N/s from `from` N trips the force
    /// check.
    fn force_trip(lead_s: f64, from: f64, rate: f64) -> Option<(usize, f64)> {
        let mut l = limits();
        l.force_lead_s = lead_s;
        cell_trip(l, |k| from + rate * T * k as f64).map(|(k, f, _)| (k, f))
    }

    /// The first instant (of 50) a load cell reading `force(k)` trips `limits`: the instant, the
    /// reading, the check's key.
    fn cell_trip(
        limits: Limits,
        force: impl Fn(usize) -> f64,
    ) -> Option<(usize, f64, &'static str)> {
        let mut s = Supervisor::new(limits);
        (0..50).find_map(|k| {
            let f = [force(k)];
            let o = Observation {
                t_s: k as f64 * T,
                angles_rad: &[],
                rates_radps: &[],
                encoders_rad: &[],
                reference_rad: None,
                forces_n: &f,
                torques_nm: &[],
                others: &[],
            };
            s.check(&o).map(|t| (k, f[0], t.key))
        })
    }

    #[test]
    fn the_force_check_looks_its_lead_ahead_along_a_rise_and_not_along_a_fall() {
        // 2000 N/s from 300 N against 400 N: the bare reading trips at the first instant past
        // 400 N (k = 26: 404 N); 10 ms ahead, when the reading plus 20 N passes it (k = 21: 384 N).
        assert_eq!(force_trip(0.0, 300.0, 2000.0), Some((26, 404.0)));
        let (k, f) = force_trip(0.010, 300.0, 2000.0).unwrap();
        assert_eq!(k, 21);
        assert!(
            (f + 2000.0 * 0.010 - 400.0).abs() <= 2000.0 * T + 1e-9,
            "{f} N"
        );
        // A falling force never looks ahead: from 399 N falling, whatever the lead.
        assert_eq!(force_trip(0.5, 399.0, -2000.0), None);
    }

    #[test]
    fn a_load_cell_under_its_least_tension_trips_the_slack_check_and_without_one_never() {
        let mut l = limits();
        l.min_force_n = 1.0;
        // A cable losing 1000 N/s from 40.5 N (2 N an instant): it trips at the first reading
        // under 1 N (k = 20: 0.5 N; 2.5 N at k = 19).
        let hit = cell_trip(l, |k| (40.5 - 1000.0 * T * k as f64).max(0.0));
        assert_eq!(hit, Some((20, 0.5, "supervisor.min_force_n")));
        // Without a least tension (the cable leg, the six-bar) a zero force is no trip.
        assert_eq!(force_trip(0.0, 0.0, 0.0), None);
    }

    #[test]
    fn a_torque_below_its_limit_or_with_the_motion_or_an_acceleration_within_the_counts_does_not_trip(
    ) {
        let against = |k: usize| 3.0 - 20.0 * T * k as f64;
        assert_eq!(run(limits(), 100, against, |_| 5.9), None);
        assert_eq!(run(limits(), 100, against, |_| -10.0), None);
        // 5 rad/s² against: within the limit.
        assert_eq!(
            run(limits(), 100, |k| 3.0 - 5.0 * T * k as f64, |_| 10.0),
            None
        );
        // Against for three instants at a time, with the motion for one: never four in a row.
        let w = |k: usize| 3.0 - 20.0 * T * k as f64;
        let u = |k: usize| if k.is_multiple_of(4) { -10.0 } else { 10.0 };
        assert_eq!(run(limits(), 100, w, u), None);
        // Off: an infinite torque limit.
        let mut off = limits();
        off.plausibility = Plausibility::OFF;
        assert_eq!(run(off, 100, against, |_| 100.0), None);
    }
}
