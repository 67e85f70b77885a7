//! Faults at run time: when each starts and ends, and what it does to an actuator's output, a
//! cable, a sensor's reading, the control loop or the patient's joint. The robot's plant asks
//! here at each of those places; the controller never sees a fault, only what it does to the
//! sensors.

use super::config::{Class, FaultKind};
use crate::cosim::noise::{stream, Gaussian};

/// When a checked fault starts.
#[derive(Clone, Debug, PartialEq)]
pub enum Onset {
    /// At this time, s.
    At(f64),
    /// At the first control instant after `after_s` at which the machine is in `state`.
    State {
        /// Earliest time, s.
        after_s: f64,
        /// The state's name.
        state: String,
    },
    /// At the first control instant after `after_s` at which the gait cycle passes `percent`.
    Gait {
        /// Earliest time, s.
        after_s: f64,
        /// Percent of the cycle.
        percent: f64,
    },
    /// At the first control instant after `after_s` at which joint `joint`'s measured angle
    /// passes `angle_rad`.
    Angle {
        /// Earliest time, s.
        after_s: f64,
        /// Index among the robot's patient joints.
        joint: usize,
        /// rad.
        angle_rad: f64,
    },
}

/// A checked fault: its kind, target (index among the robot's names of the kind's class),
/// onset, duration and magnitude.
#[derive(Clone, Debug, PartialEq)]
pub struct Fault {
    /// What breaks.
    pub kind: FaultKind,
    /// Index of the target among the robot's names of [`FaultKind::class`].
    pub target: usize,
    /// The target's name.
    pub target_name: String,
    /// When it starts.
    pub onset: Onset,
    /// How long it lasts (`None`: to the end).
    pub duration_s: Option<f64>,
    /// The kind's magnitude, in its unit.
    pub magnitude: f64,
}

/// What the control loop does at an instant.
pub use crate::cosim::Timing;

/// What the robot's trigger conditions are made of at a control instant.
#[derive(Clone, Copy, Debug)]
pub struct Context<'a> {
    /// Time, s.
    pub t_s: f64,
    /// The gait cycle's percent (0–100), when the robot has a cycle.
    pub gait_percent: Option<f64>,
    /// The machine's state, when the robot has one.
    pub state: Option<&'a str>,
    /// The patient joints' measured angles, rad.
    pub angles_rad: &'a [f64],
}

#[derive(Clone, Debug)]
struct Live {
    fault: Fault,
    start_s: Option<f64>,
    latched: Option<f64>,
    started: bool,
    ended: bool,
}

impl Live {
    fn end_s(&self) -> Option<f64> {
        match (self.start_s, self.fault.duration_s) {
            (Some(s), Some(d)) if self.fault.kind.may_end() => Some(s + d),
            _ => None,
        }
    }

    fn active(&self, t_s: f64) -> bool {
        match self.start_s {
            Some(s) => t_s >= s - 1e-12 && self.end_s().is_none_or(|e| t_s < e - 1e-12),
            None => false,
        }
    }
}

/// A run's faults.
#[derive(Clone, Debug)]
pub struct Faults {
    live: Vec<Live>,
    noise: Gaussian,
    previous_gait: Option<f64>,
    previous_angles: Vec<f64>,
    events: Vec<(f64, String)>,
}

impl Faults {
    /// The faults of a run of seed `seed` (a noise burst draws from the fault stream).
    pub fn new(faults: &[Fault], seed: u64) -> Faults {
        let live = faults
            .iter()
            .map(|f| Live {
                start_s: match f.onset {
                    Onset::At(t) => Some(t),
                    _ => None,
                },
                fault: f.clone(),
                latched: None,
                started: false,
                ended: false,
            })
            .collect();
        Faults {
            live,
            noise: Gaussian::new(seed, stream::FAULTS),
            previous_gait: None,
            previous_angles: Vec::new(),
            events: Vec::new(),
        }
    }

    /// At a control instant: starts the triggered faults whose condition holds, and notes the
    /// faults that started or ended since the last instant (for the event log).
    pub fn control_instant(&mut self, ctx: &Context) {
        let t = ctx.t_s;
        for l in &mut self.live {
            if l.start_s.is_none()
                && triggered(
                    &l.fault.onset,
                    ctx,
                    self.previous_gait,
                    &self.previous_angles,
                )
            {
                l.start_s = Some(t);
            }
            if !l.started && l.active(t) {
                l.started = true;
                let start = l.start_s.unwrap_or(t);
                self.events.push((
                    start,
                    format!(
                        "FAULT {} on {} at t = {start:.3} s{}",
                        l.fault.kind.name(),
                        l.fault.target_name,
                        match l.end_s() {
                            Some(e) => format!(" (until {e:.3} s)"),
                            None => String::new(),
                        }
                    ),
                ));
            }
            if l.started && !l.ended && !l.active(t) {
                l.ended = true;
                let end = l.end_s().unwrap_or(t);
                self.events.push((
                    end,
                    format!(
                        "FAULT {} on {} ended at t = {end:.3} s",
                        l.fault.kind.name(),
                        l.fault.target_name
                    ),
                ));
            }
        }
        self.previous_gait = ctx.gait_percent;
        self.previous_angles.clear();
        self.previous_angles.extend_from_slice(ctx.angles_rad);
    }

    /// The start of the first fault that has started, s.
    pub fn first_onset_s(&self) -> Option<f64> {
        self.live.iter().filter_map(|l| l.start_s).reduce(f64::min)
    }

    /// The fault events since the last call, (time, text).
    pub fn take_events(&mut self) -> Vec<(f64, String)> {
        std::mem::take(&mut self.events)
    }

    /// What the control loop does at `t_s`.
    pub fn timing(&self, t_s: f64) -> Timing {
        let mut out = Timing::OnTime;
        for l in self.live.iter().filter(|l| l.active(t_s)) {
            match l.fault.kind {
                FaultKind::ControlMissed => return Timing::Missed,
                FaultKind::ControlLate => out = Timing::Late,
                _ => {}
            }
        }
        out
    }

    /// The output of actuator `index` asked for `u` at `t_s`; `range`: a one-signed
    /// actuator's range (a cable's winch, [f_min, f_max]), `None` for a two-signed one.
    pub fn actuator(&mut self, index: usize, t_s: f64, u: f64, range: Option<[f64; 2]>) -> f64 {
        let mut out = u;
        for l in self.live.iter_mut() {
            if l.fault.kind.class() != Class::Actuator || l.fault.target != index || !l.active(t_s)
            {
                continue;
            }
            let m = l.fault.magnitude;
            out = match l.fault.kind {
                FaultKind::TorqueLoss => out * (1.0 - m),
                FaultKind::Stall => *l.latched.get_or_insert(out),
                FaultKind::LowSaturation => match range {
                    Some([lo, _]) => out.min(lo.max(m)),
                    None => out.clamp(-m, m),
                },
                FaultKind::SignFlip => match range {
                    Some([lo, hi]) => lo + hi - out,
                    None => -out,
                },
                _ => out,
            };
        }
        out
    }

    /// Whether cable `index` carries tension at `t_s` (not snapped, not slack, not slipping),
    /// and the length it has slipped by, m (for a cable whose tension comes from its length).
    pub fn cable(&self, index: usize, t_s: f64) -> CableState {
        let mut s = CableState {
            taut: true,
            slipped_m: 0.0,
        };
        for l in self.live.iter() {
            if l.fault.kind.class() != Class::Cable || l.fault.target != index {
                continue;
            }
            match l.fault.kind {
                FaultKind::CableSnap if l.active(t_s) => s.taut = false,
                FaultKind::CableSlack if l.active(t_s) => s.taut = false,
                FaultKind::CableSlip if l.start_s.is_some_and(|st| t_s >= st - 1e-12) => {
                    s.slipped_m += l.fault.magnitude;
                }
                _ => {}
            }
        }
        s
    }

    /// Whether cable `index` is slipping at `t_s` (a tension source's winch still taking the
    /// slack up).
    pub fn cable_slipping(&self, index: usize, t_s: f64) -> bool {
        self.live.iter().any(|l| {
            l.fault.kind == FaultKind::CableSlip && l.fault.target == index && l.active(t_s)
        })
    }

    /// A sensor's reading `v` at `t_s` as the faults on sensor `index` of `class` leave it.
    pub fn sensor(&mut self, class: Class, index: usize, t_s: f64, v: f64) -> f64 {
        let mut out = v;
        for l in self.live.iter_mut() {
            if l.fault.kind.class() != class || l.fault.target != index || !l.active(t_s) {
                continue;
            }
            let m = l.fault.magnitude;
            let since = t_s - l.start_s.unwrap_or(t_s);
            out = match l.fault.kind {
                FaultKind::EncoderStuck | FaultKind::InclinometerStuck => {
                    *l.latched.get_or_insert(out)
                }
                FaultKind::EncoderDrift => out + m * since,
                FaultKind::CountsLost => out + m,
                FaultKind::LoadCellOffset => out + m,
                FaultKind::LoadCellSaturation => out.clamp(-m, m),
                FaultKind::LoadCellDropout => 0.0,
                FaultKind::LoadCellNoise => self.noise.add(out, m),
                _ => out,
            };
        }
        out
    }

    /// An encoder's rate reading `v` at `t_s` (a stuck encoder's rate is 0, a drifting one's
    /// off by the drift).
    pub fn encoder_rate(&self, index: usize, t_s: f64, v: f64) -> f64 {
        let mut out = v;
        for l in self.live.iter() {
            if l.fault.kind.class() != Class::Encoder || l.fault.target != index || !l.active(t_s) {
                continue;
            }
            out = match l.fault.kind {
                FaultKind::EncoderStuck => 0.0,
                FaultKind::EncoderDrift => out + l.fault.magnitude,
                _ => out,
            };
        }
        out
    }

    /// The torque the patient's joint `index` adds at `t_s` (spasm, jerk), N·m.
    pub fn patient_torque(&self, index: usize, t_s: f64) -> f64 {
        let mut tau = 0.0;
        for l in self.live.iter() {
            if l.fault.kind.class() != Class::Joint || l.fault.target != index || !l.active(t_s) {
                continue;
            }
            let m = l.fault.magnitude;
            tau += match l.fault.kind {
                FaultKind::Spasm => m,
                FaultKind::Jerk => {
                    let (s, d) = (l.start_s.unwrap_or(t_s), l.fault.duration_s.unwrap_or(0.15));
                    m * (std::f64::consts::PI * (t_s - s) / d).sin()
                }
                _ => 0.0,
            };
        }
        tau
    }
}

/// A cable as its faults leave it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CableState {
    /// It can carry tension.
    pub taut: bool,
    /// The length it has slipped by, m (its rest length is that much longer).
    pub slipped_m: f64,
}

fn passes(previous: f64, now: f64, level: f64) -> bool {
    (previous < level && now >= level) || (previous > level && now <= level)
}

fn triggered(
    onset: &Onset,
    ctx: &Context,
    previous_gait: Option<f64>,
    previous_angles: &[f64],
) -> bool {
    match onset {
        Onset::At(_) => false,
        Onset::State { after_s, state } => ctx.t_s >= *after_s && ctx.state == Some(state.as_str()),
        Onset::Gait { after_s, percent } => match (previous_gait, ctx.gait_percent) {
            (Some(p), Some(c)) if ctx.t_s >= *after_s => {
                if c >= p {
                    p < *percent && c >= *percent
                } else {
                    // Wrapped past 100 %.
                    p < *percent || c >= *percent
                }
            }
            _ => false,
        },
        Onset::Angle {
            after_s,
            joint,
            angle_rad,
        } => {
            ctx.t_s >= *after_s
                && match (previous_angles.get(*joint), ctx.angles_rad.get(*joint)) {
                    (Some(&p), Some(&c)) => passes(p, c, *angle_rad),
                    _ => false,
                }
        }
    }
}
