//! The stretch profile: rests, passes and returns, each move a constant speed between
//! raised-cosine ramps.
//!
//! A move of distance D at speed V with ramps of T_r takes D/V + T_r: over a ramp the speed
//! is V (1 − cos(π τ/T_r))/2 (the acceleration continuous, V π/(2T_r) at most), so each ramp
//! covers V T_r/2 and the cruise, at V exactly, the rest. The protocol starts at the short end
//! and, for each speed in turn: rests, stretches to the long end, rests, returns at the return
//! speed; then rests once more.

use std::f64::consts::PI;

/// What the joint does over a segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Held still.
    Rest,
    /// Pass `i`: from the short end to the long end at speed `i`.
    Stretch(usize),
    /// The return after pass `i`.
    Return(usize),
}

/// One segment of the profile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// What it is.
    pub phase: Phase,
    /// Its start, s.
    pub start_s: f64,
    /// Its length, s.
    pub duration_s: f64,
    /// The angle at its start, rad.
    pub from_rad: f64,
    /// The angle at its end, rad.
    pub to_rad: f64,
    /// The cruise speed, rad/s (0 at rest).
    pub speed_radps: f64,
}

impl Segment {
    /// Its end, s.
    pub fn end_s(&self) -> f64 {
        self.start_s + self.duration_s
    }
}

/// The whole profile.
#[derive(Clone, Debug, PartialEq)]
pub struct Protocol {
    /// The segments, in time order, back to back.
    pub segments: Vec<Segment>,
    /// The ramps' length, s.
    pub ramp_s: f64,
    /// +1 when a pass raises the joint angle, −1 when it lowers it.
    pub direction: f64,
    /// The passes' speeds, rad/s.
    pub speeds_radps: Vec<f64>,
}

/// The settings a profile is made of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfileSettings<'a> {
    /// The short end, rad.
    pub from_rad: f64,
    /// The long end, rad.
    pub to_rad: f64,
    /// The passes' speeds, rad/s.
    pub speeds_radps: &'a [f64],
    /// The returns' speed, rad/s.
    pub return_radps: f64,
    /// Each rest, s.
    pub rest_s: f64,
    /// Each ramp, s.
    pub ramp_s: f64,
}

impl Protocol {
    /// The profile of `s`.
    pub fn new(s: &ProfileSettings) -> Protocol {
        let distance = (s.to_rad - s.from_rad).abs();
        let mut segments = Vec::new();
        let mut t = 0.0;
        let mut push = |phase, from_rad, to_rad, speed_radps: f64| {
            let duration_s = if speed_radps > 0.0 {
                distance / speed_radps + s.ramp_s
            } else {
                s.rest_s
            };
            segments.push(Segment {
                phase,
                start_s: t,
                duration_s,
                from_rad,
                to_rad,
                speed_radps,
            });
            t += duration_s;
        };
        for (i, &v) in s.speeds_radps.iter().enumerate() {
            push(Phase::Rest, s.from_rad, s.from_rad, 0.0);
            push(Phase::Stretch(i), s.from_rad, s.to_rad, v);
            push(Phase::Rest, s.to_rad, s.to_rad, 0.0);
            push(Phase::Return(i), s.to_rad, s.from_rad, s.return_radps);
        }
        push(Phase::Rest, s.from_rad, s.from_rad, 0.0);
        Protocol {
            segments,
            ramp_s: s.ramp_s,
            direction: if s.to_rad >= s.from_rad { 1.0 } else { -1.0 },
            speeds_radps: s.speeds_radps.to_vec(),
        }
    }

    /// The pass names: `v1`, `v2`, … in the order of the speeds.
    pub fn names(&self) -> Vec<String> {
        (1..=self.speeds_radps.len())
            .map(|i| format!("v{i}"))
            .collect()
    }

    /// The whole profile's length, s.
    pub fn duration_s(&self) -> f64 {
        self.segments.last().map_or(0.0, Segment::end_s)
    }

    /// The segment of pass `i`.
    pub fn pass(&self, i: usize) -> Option<&Segment> {
        self.segments.iter().find(|s| s.phase == Phase::Stretch(i))
    }

    /// The segment under way at `t_s` (the last one after the end).
    pub fn segment_at(&self, t_s: f64) -> Option<&Segment> {
        self.segments
            .iter()
            .find(|s| t_s < s.end_s())
            .or(self.segments.last())
    }

    /// The pass under way at `t_s`, if any.
    pub fn pass_at(&self, t_s: f64) -> Option<usize> {
        match self.segment_at(t_s)?.phase {
            Phase::Stretch(i) if t_s >= 0.0 => Some(i),
            _ => None,
        }
    }

    /// The time span of pass `i` at its cruise speed, s.
    pub fn cruise(&self, i: usize) -> Option<(f64, f64)> {
        let p = self.pass(i)?;
        Some((p.start_s + self.ramp_s, p.end_s() - self.ramp_s))
    }

    /// The desired angle, rate and acceleration at `t_s` (rad, rad/s, rad/s²).
    pub fn desired(&self, t_s: f64) -> (f64, f64, f64) {
        let Some(s) = self.segment_at(t_s) else {
            return (0.0, 0.0, 0.0);
        };
        if s.speed_radps == 0.0 {
            return (s.from_rad, 0.0, 0.0);
        }
        let sign = if s.to_rad >= s.from_rad { 1.0 } else { -1.0 };
        let tau = (t_s - s.start_s).clamp(0.0, s.duration_s);
        let (x, v, a) = travel(
            tau,
            s.duration_s,
            s.speed_radps,
            self.ramp_s,
            (s.to_rad - s.from_rad).abs(),
        );
        (s.from_rad + sign * x, sign * v, sign * a)
    }
}

/// Distance, speed and acceleration `tau` into a move of `duration` at cruise speed `speed`
/// with ramps of `ramp` over `distance`.
fn travel(tau: f64, duration: f64, speed: f64, ramp: f64, distance: f64) -> (f64, f64, f64) {
    let up = |t: f64| {
        let w = PI * t / ramp;
        (
            0.5 * speed * (t - ramp / PI * w.sin()),
            0.5 * speed * (1.0 - w.cos()),
            0.5 * speed * PI / ramp * w.sin(),
        )
    };
    if tau < ramp {
        up(tau)
    } else if tau <= duration - ramp {
        (0.5 * speed * ramp + speed * (tau - ramp), speed, 0.0)
    } else {
        let (x, v, a) = up(duration - tau);
        (distance - x, v, -a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pass_reaches_its_end_at_rest_and_cruises_at_its_speed() {
        let speeds = [0.2, 3.0];
        let p = Protocol::new(&ProfileSettings {
            from_rad: 2.5,
            to_rad: 0.0,
            speeds_radps: &speeds,
            return_radps: 0.5,
            rest_s: 0.5,
            ramp_s: 0.05,
        });
        assert_eq!(p.direction, -1.0);
        assert_eq!(p.names(), vec!["v1", "v2"]);
        let pass = *p.pass(1).unwrap();
        assert!((pass.duration_s - (2.5 / 3.0 + 0.05)).abs() < 1e-12);
        let (x, v, a) = p.desired(pass.end_s() - 1e-12);
        assert!(
            x.abs() < 1e-9 && v.abs() < 1e-9 && a.abs() < 1e-6,
            "{x} {v} {a}"
        );
        let (c0, c1) = p.cruise(1).unwrap();
        for t in [c0, 0.5 * (c0 + c1), c1] {
            let (_, v, a) = p.desired(t);
            assert!((v + 3.0).abs() < 1e-9 && a.abs() < 1e-9, "{t}: {v} {a}");
        }
        // The angle is continuous between segments and the speed integrates to it.
        let (mut prev, dt) = (p.desired(0.0).0, 1e-5);
        let mut t = 0.0;
        while t < p.duration_s() {
            let (x, v, _) = p.desired(t + dt);
            assert!((x - prev - v * dt).abs() < 5e-5, "{t}");
            prev = x;
            t += dt;
        }
        assert_eq!(p.pass_at(pass.start_s + 0.1), Some(1));
        assert_eq!(p.pass_at(pass.end_s() + 0.1), None);
    }
}
