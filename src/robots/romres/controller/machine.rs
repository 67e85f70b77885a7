//! The rule-based state machine of section 2.3 and Fig. 5: five states for each direction of
//! the exercise, ten in all, numbered as the paper numbers them (1–5 flexion, 6–10 extension).
//!
//! It reads the limb angle (the angle measurement unit) and the patient's force F_p from the
//! limb force calculator, signed along the flexion direction (θ increasing), and decides the
//! limb's velocity reference and the impedance of the pulleys. With d = ±1 the direction:
//! - **passive, assist enabled** (1, 6): the reference moves the limb at d·W with high
//!   impedance, reversing for `impulse_duration_s` every `impulse_period_s` (the impulsive
//!   motion). At the end of the range (θ ≥ θ_max in flexion, θ ≤ θ_min in extension) the
//!   exercise turns round; d·F_p > F_aa switches to active-assisted, d·F_p < F_sa to
//!   spasticity; out of the range by more than the tolerance, to assist-disabled.
//! - **passive, assist disabled** (2, 7): outside the range: bring the limb back at W with high
//!   impedance, no impulses, no force states; inside the range again, back to (1, 6).
//! - **active-assisted** (3, 8): low impedance, the reference still moving at d·W (or the
//!   state's own speed, `assist_speed_radps`); the patient leads. The push ending (d·F_p below
//!   `release`·F_aa) returns to (1, 6); the end of the range turns the exercise round. In an
//!   active-resisted exercise (`resists`), the same state holds the resistance's impedance
//!   instead, and is called active-resisted.
//! - **spasticity** (4, 9): the velocity reference reversed (−d·W_sp), no impulses, high
//!   impedance, as long as the force stays spastic (d·F_p below `release`·F_sa); then the
//!   exercise resumes in d. Reaching the range's end while reversed: (5, 10).
//! - **spasticity position limit** (5, 10): the limb is held at the range's end, as assist-
//!   disabled would bring it back; the force ending resumes the exercise (1, 6).
//!
//! The paper gives no release rules: the hysteresis (`release`, 0.5 by default) is rehabsim's,
//! so that load-cell noise around a threshold does not toggle a state every sample.

/// The direction of the exercise.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Direction {
    /// θ increasing (pulling).
    Flexion,
    /// θ decreasing (pushing).
    Extension,
}

impl Direction {
    /// +1 for flexion, −1 for extension.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Flexion => 1.0,
            Direction::Extension => -1.0,
        }
    }

    /// The other direction.
    pub fn reversed(self) -> Self {
        match self {
            Direction::Flexion => Direction::Extension,
            Direction::Extension => Direction::Flexion,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Direction::Flexion => "flexion",
            Direction::Extension => "extension",
        }
    }
}

/// What the pulleys do in a state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Mode {
    /// Passive exercise, assist enabled (1, 6).
    Passive,
    /// Passive exercise, assist disabled: outside the range (2, 7).
    PassiveOutside,
    /// Active-assisted exercise (3, 8).
    ActiveAssisted,
    /// Active-resisted exercise (3, 8 of an exercise whose active state resists).
    ActiveResisted,
    /// Spasticity (4, 9).
    Spasticity,
    /// Spasticity position limit (5, 10).
    SpasticityLimit,
}

impl Mode {
    const ALL: [Mode; 5] = [
        Mode::Passive,
        Mode::PassiveOutside,
        Mode::ActiveAssisted,
        Mode::Spasticity,
        Mode::SpasticityLimit,
    ];

    /// The patient's active state, assisted or resisted.
    pub fn is_active(self) -> bool {
        matches!(self, Mode::ActiveAssisted | Mode::ActiveResisted)
    }

    fn name(self) -> &'static str {
        match self {
            Mode::Passive => "passive",
            Mode::PassiveOutside => "passive_outside",
            Mode::ActiveAssisted => "active_assisted",
            Mode::ActiveResisted => "active_resisted",
            Mode::Spasticity => "spasticity",
            Mode::SpasticityLimit => "spasticity_limit",
        }
    }
}

/// One of the ten states.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct State {
    /// What the pulleys do.
    pub mode: Mode,
    /// The exercise's direction.
    pub direction: Direction,
}

impl State {
    /// The paper's number, 1–10.
    pub fn number(&self) -> u8 {
        // The resisted exercise's active state is the assisted one's, numbered alike.
        let mode = match self.mode {
            Mode::ActiveResisted => Mode::ActiveAssisted,
            m => m,
        };
        let m = Mode::ALL.iter().position(|&m| m == mode).unwrap_or(0) as u8 + 1;
        match self.direction {
            Direction::Flexion => m,
            Direction::Extension => m + 5,
        }
    }

    /// A name for keys and logs, e.g. `flexion_active_assisted`.
    pub fn name(&self) -> String {
        format!("{}_{}", self.direction.name(), self.mode.name())
    }
}

/// The pulleys' impedance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Impedance {
    /// K_d,high and D_d,high: track the reference.
    High,
    /// K_d,low and D_d,low: yield to the patient.
    Low,
    /// The active-resisted exercise's spring and damper.
    Resisted,
}

/// The machine's settings (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MachineSettings {
    /// θ_min, rad.
    pub theta_min: f64,
    /// θ_max, rad.
    pub theta_max: f64,
    /// F_aa > 0, N.
    pub f_aa_n: f64,
    /// F_sa < 0, N.
    pub f_sa_n: f64,
    /// W, the exercise's limb speed, rad/s.
    pub speed_radps: f64,
    /// The passive states' limb speed while the force calculator calibrates (no force yet),
    /// rad/s (rehabsim's: a spastic limb is relaxed only when moved slowly).
    pub calibration_speed_radps: f64,
    /// Time between impulsive reversals, s (0: none).
    pub impulse_period_s: f64,
    /// Length of one reversal, s.
    pub impulse_duration_s: f64,
    /// Limb speed of a reversal, rad/s.
    pub impulse_speed_radps: f64,
    /// Limb speed in the spasticity state, rad/s.
    pub spasticity_speed_radps: f64,
    /// Limb speed of the reference in the active state, rad/s.
    pub assist_speed_radps: f64,
    /// The active state resists the patient (active-resisted) instead of assisting.
    pub resists: bool,
    /// A state entered on a force leaves when the force falls below this fraction of its
    /// threshold.
    pub release: f64,
    /// How far outside the range the limb may go before assist-disabled takes over, rad.
    pub range_tolerance: f64,
}

/// What the machine decided at a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output {
    /// The state now.
    pub state: State,
    /// The limb's velocity reference, rad/s.
    pub limb_rate: f64,
    /// The pulleys' impedance.
    pub impedance: Impedance,
    /// Whether an impulsive reversal is under way.
    pub impulse: bool,
    /// The transition taken at this step, if any.
    pub transition: Option<(State, State)>,
}

impl Output {
    /// Whether the pulley references keep their place through this step's transition: the
    /// active-resisted state turning at the range's end, whose spring holds the patient's lead
    /// (every other transition restarts them from where the pulleys are).
    pub fn keeps_reference(&self) -> bool {
        matches!(self.transition, Some((from, to)) if from.mode == Mode::ActiveResisted
            && to.mode == Mode::ActiveResisted)
    }
}

/// The machine.
#[derive(Clone, Debug)]
pub struct Machine {
    settings: MachineSettings,
    state: State,
    passive_clock_s: f64,
}

impl Machine {
    /// A machine starting at limb angle `theta`: in the passive state moving into the range, or
    /// assist-disabled when outside it.
    pub fn new(settings: MachineSettings, theta: f64) -> Self {
        let mid = 0.5 * (settings.theta_min + settings.theta_max);
        let direction = if theta < mid {
            Direction::Flexion
        } else {
            Direction::Extension
        };
        let inside = theta >= settings.theta_min && theta <= settings.theta_max;
        let mode = if inside {
            Mode::Passive
        } else {
            Mode::PassiveOutside
        };
        Self {
            settings,
            state: State { mode, direction },
            passive_clock_s: 0.0,
        }
    }

    /// The state now.
    pub fn state(&self) -> State {
        self.state
    }

    /// Whether θ is past the range's end in direction `d`.
    fn at_end(&self, theta: f64, d: Direction) -> bool {
        match d {
            Direction::Flexion => theta >= self.settings.theta_max,
            Direction::Extension => theta <= self.settings.theta_min,
        }
    }

    fn outside(&self, theta: f64) -> bool {
        let s = &self.settings;
        theta < s.theta_min - s.range_tolerance || theta > s.theta_max + s.range_tolerance
    }

    /// The direction that leads back into the range from θ.
    fn inwards(&self, theta: f64) -> Direction {
        if theta < self.settings.theta_min {
            Direction::Flexion
        } else {
            Direction::Extension
        }
    }

    /// One step of `dt_s` at limb angle `theta` with the patient's force `force_n` (`None`
    /// while the force calculator is calibrating: no force states then).
    pub fn step(&mut self, dt_s: f64, theta: f64, force_n: Option<f64>) -> Output {
        let s = self.settings;
        let before = self.state;
        let d = before.direction;
        let f = force_n.map(|f| d.sign() * f);
        let assist = f.is_some_and(|f| f > s.f_aa_n);
        let spastic = f.is_some_and(|f| f < s.f_sa_n);
        let state = |mode, direction| State { mode, direction };
        let next = match before.mode {
            Mode::Passive => {
                if self.outside(theta) {
                    state(Mode::PassiveOutside, self.inwards(theta))
                } else if self.at_end(theta, d) {
                    state(Mode::Passive, d.reversed())
                } else if assist && s.resists {
                    state(Mode::ActiveResisted, d)
                } else if assist {
                    state(Mode::ActiveAssisted, d)
                } else if spastic {
                    state(Mode::Spasticity, d)
                } else {
                    before
                }
            }
            Mode::PassiveOutside => {
                if theta >= s.theta_min && theta <= s.theta_max {
                    state(Mode::Passive, d)
                } else {
                    state(Mode::PassiveOutside, self.inwards(theta))
                }
            }
            Mode::ActiveAssisted => {
                if self.outside(theta) {
                    state(Mode::PassiveOutside, self.inwards(theta))
                } else if self.at_end(theta, d) {
                    state(Mode::Passive, d.reversed())
                } else if f.is_none_or(|f| f < s.release * s.f_aa_n) {
                    state(Mode::Passive, d)
                } else {
                    before
                }
            }
            Mode::ActiveResisted => {
                // The resistance holds through the turn, and while the patient works either way.
                let working = force_n.is_some_and(|f| f.abs() >= s.release * s.f_aa_n);
                if self.outside(theta) {
                    state(Mode::PassiveOutside, self.inwards(theta))
                } else if self.at_end(theta, d) {
                    state(Mode::ActiveResisted, d.reversed())
                } else if !working {
                    state(Mode::Passive, d)
                } else {
                    before
                }
            }
            Mode::Spasticity => {
                let still = f.is_some_and(|f| f < s.release * s.f_sa_n);
                if !still {
                    state(Mode::Passive, d)
                } else if self.at_end(theta, d.reversed()) {
                    state(Mode::SpasticityLimit, d)
                } else {
                    before
                }
            }
            Mode::SpasticityLimit => {
                let still = f.is_some_and(|f| f < s.release * s.f_sa_n);
                if !still {
                    state(Mode::Passive, d)
                } else {
                    before
                }
            }
        };
        if next.mode != Mode::Passive || next != before {
            self.passive_clock_s = 0.0;
        } else {
            self.passive_clock_s += dt_s;
        }
        self.state = next;
        let sign = next.direction.sign();
        let impulse = next.mode == Mode::Passive
            && s.impulse_period_s > 0.0
            && self.passive_clock_s % s.impulse_period_s
                >= s.impulse_period_s - s.impulse_duration_s;
        let limb_rate = match next.mode {
            Mode::Passive if impulse => -sign * s.impulse_speed_radps,
            Mode::Passive | Mode::PassiveOutside if force_n.is_none() => {
                sign * s.calibration_speed_radps
            }
            Mode::Passive | Mode::PassiveOutside => sign * s.speed_radps,
            Mode::ActiveAssisted | Mode::ActiveResisted => sign * s.assist_speed_radps,
            Mode::Spasticity => -sign * s.spasticity_speed_radps,
            Mode::SpasticityLimit => 0.0,
        };
        Output {
            state: next,
            limb_rate,
            impedance: match next.mode {
                Mode::ActiveAssisted => Impedance::Low,
                Mode::ActiveResisted => Impedance::Resisted,
                _ => Impedance::High,
            },
            impulse,
            transition: (next != before).then_some((before, next)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEG: f64 = std::f64::consts::PI / 180.0;

    fn settings() -> MachineSettings {
        MachineSettings {
            theta_min: 60.0 * DEG,
            theta_max: 120.0 * DEG,
            f_aa_n: 2.0,
            f_sa_n: -20.0,
            speed_radps: 0.8 * DEG,
            calibration_speed_radps: 0.8 * DEG,
            impulse_period_s: 10.0,
            impulse_duration_s: 0.25,
            impulse_speed_radps: 0.8 * DEG,
            spasticity_speed_radps: 0.8 * DEG,
            assist_speed_radps: 0.8 * DEG,
            resists: false,
            release: 0.5,
            range_tolerance: 2.0 * DEG,
        }
    }

    fn at(mode: Mode, direction: Direction) -> State {
        State { mode, direction }
    }

    /// A machine put into `state` (through the transitions that lead there).
    fn machine_in(state: State) -> Machine {
        let mut m = Machine::new(settings(), 90.0 * DEG);
        m.state = state;
        m
    }

    use Direction::{Extension as E, Flexion as F};
    use Mode::*;

    #[test]
    fn states_are_numbered_as_the_paper_numbers_them() {
        assert_eq!(at(Passive, F).number(), 1);
        assert_eq!(at(SpasticityLimit, F).number(), 5);
        assert_eq!(at(Passive, E).number(), 6);
        assert_eq!(at(ActiveAssisted, E).number(), 8);
        assert_eq!(at(SpasticityLimit, E).number(), 10);
        assert_eq!(at(ActiveAssisted, F).name(), "flexion_active_assisted");
    }

    #[test]
    fn every_transition_of_the_passive_states() {
        // (from, θ deg, F_p N or None, expected)
        let cases = [
            (at(Passive, F), 90.0, Some(0.0), at(Passive, F)),
            (at(Passive, F), 90.0, None, at(Passive, F)),
            (at(Passive, F), 120.0, Some(0.0), at(Passive, E)),
            (at(Passive, E), 60.0, Some(0.0), at(Passive, F)),
            (at(Passive, F), 90.0, Some(2.5), at(ActiveAssisted, F)),
            (at(Passive, E), 90.0, Some(-2.5), at(ActiveAssisted, E)),
            // A push against the motion is not an assist.
            (at(Passive, E), 90.0, Some(2.5), at(Passive, E)),
            (at(Passive, F), 90.0, Some(-21.0), at(Spasticity, F)),
            (at(Passive, E), 90.0, Some(21.0), at(Spasticity, E)),
            // While calibrating, no force state.
            (at(Passive, F), 90.0, None, at(Passive, F)),
            (at(Passive, F), 123.0, Some(0.0), at(PassiveOutside, E)),
            (at(Passive, E), 57.0, Some(0.0), at(PassiveOutside, F)),
            (
                at(PassiveOutside, E),
                121.0,
                Some(5.0),
                at(PassiveOutside, E),
            ),
            (at(PassiveOutside, E), 119.0, Some(0.0), at(Passive, E)),
            (at(PassiveOutside, F), 61.0, Some(0.0), at(Passive, F)),
        ];
        for (from, deg, f, want) in cases {
            let mut m = machine_in(from);
            let out = m.step(0.001, deg * DEG, f);
            assert_eq!(out.state, want, "{from:?} at {deg} deg with {f:?}");
            assert_eq!(out.transition.is_some(), from != want);
        }
    }

    #[test]
    fn every_transition_of_the_force_states() {
        let cases = [
            (
                at(ActiveAssisted, F),
                90.0,
                Some(2.5),
                at(ActiveAssisted, F),
            ),
            // Within the hysteresis the state holds; below it, it releases.
            (
                at(ActiveAssisted, F),
                90.0,
                Some(1.5),
                at(ActiveAssisted, F),
            ),
            (at(ActiveAssisted, F), 90.0, Some(0.5), at(Passive, F)),
            (at(ActiveAssisted, F), 120.0, Some(3.0), at(Passive, E)),
            (at(ActiveAssisted, E), 60.0, Some(-3.0), at(Passive, F)),
            (
                at(ActiveAssisted, F),
                123.0,
                Some(3.0),
                at(PassiveOutside, E),
            ),
            (at(Spasticity, F), 90.0, Some(-15.0), at(Spasticity, F)),
            (at(Spasticity, F), 90.0, Some(-5.0), at(Passive, F)),
            (at(Spasticity, F), 60.0, Some(-25.0), at(SpasticityLimit, F)),
            (at(Spasticity, E), 120.0, Some(25.0), at(SpasticityLimit, E)),
            (
                at(SpasticityLimit, F),
                59.0,
                Some(-25.0),
                at(SpasticityLimit, F),
            ),
            (at(SpasticityLimit, F), 60.0, Some(-2.0), at(Passive, F)),
            (at(SpasticityLimit, E), 120.0, Some(1.0), at(Passive, E)),
        ];
        for (from, deg, f, want) in cases {
            let mut m = machine_in(from);
            let out = m.step(0.001, deg * DEG, f);
            assert_eq!(out.state, want, "{from:?} at {deg} deg with {f:?}");
        }
    }

    #[test]
    fn velocity_references_and_impedance_follow_the_state() {
        let s = settings();
        let w = s.speed_radps;
        for (state, rate, imp) in [
            (at(Passive, F), w, Impedance::High),
            (at(Passive, E), -w, Impedance::High),
            (at(ActiveAssisted, F), w, Impedance::Low),
            (
                at(Spasticity, F),
                -s.spasticity_speed_radps,
                Impedance::High,
            ),
            (at(Spasticity, E), s.spasticity_speed_radps, Impedance::High),
            (at(SpasticityLimit, E), 0.0, Impedance::High),
        ] {
            let f = match state.mode {
                ActiveAssisted => Some(3.0 * state.direction.sign()),
                Spasticity | SpasticityLimit => Some(-25.0 * state.direction.sign()),
                _ => Some(0.0),
            };
            let out = machine_in(state).step(0.001, 90.0 * DEG, f);
            assert_eq!(out.state, state);
            assert_eq!((out.limb_rate, out.impedance), (rate, imp), "{state:?}");
        }
    }

    #[test]
    fn the_passive_state_reverses_for_a_quarter_second_every_period_and_spasticity_never_does() {
        let mut m = machine_in(at(Passive, F));
        let dt = 0.001;
        let mut reversed = 0;
        for _ in 0..30_000 {
            let out = m.step(dt, 90.0 * DEG, Some(0.0));
            reversed += usize::from(out.limb_rate < 0.0);
        }
        // Three periods of 10 s, each with 0.25 s reversed.
        assert!((740..=760).contains(&reversed), "{reversed} ms reversed");
        let mut s = machine_in(at(Spasticity, F));
        for _ in 0..30_000 {
            let out = s.step(dt, 90.0 * DEG, Some(-25.0));
            assert!(!out.impulse && out.limb_rate < 0.0);
        }
    }
}
