//! ROMRES's faults and supervisor ([`crate::safety`]): two cables, two pulley motors and two
//! elevator drives (actuators 0–1 and 2–3), the pulley and elevator encoders (0–1 and 2–3),
//! the two load cells, the angle measurement unit (the inclinometer) and the limb joint; the
//! machine's states for a trigger; the exercise's range [θ_min, θ_max]. The response the
//! device has is its brakes: each pulley held where it was (the drive's position loop at ten
//! times the high impedance's stiffness, within the motor's torque) and each elevator halted;
//! a controlled stop ramps the motors' command into that hold. The supervisor sees what the
//! device measures: the inclinometer (the end stops), the pulley encoders (their rate, their
//! following of the pulley references), the load cells (the cables' pull at the splint, the
//! interaction force) and the commanded torques.
//!
//! A cable the brakes hold while its load cell reads it slack (snapped, slack, paid out)
//! holds nothing, and the other cable's pre-tension, locked in by its brake, would pull the
//! limb that nothing else holds: the other pulley's hold point then pays that cable's
//! measured stretch out, once (its load cell's reading, at most the pre-tension, over the
//! cable's stiffness EA/ℓ, the model's ℓ at the inclinometer's angle), leaving the limb to
//! gravity and to whichever cable takes it up. A load cell that drops out over a taut cable
//! moves no brake of its own cable; it eases the other by at most its pre-tension's stretch,
//! and the taut one still holds.

use super::config::RomresFile;
use super::controller::machine::{Direction, Mode, State};
use super::controller::{Command, Sensors};
use super::geometry::{Geometry, WIND};
use crate::cosim::Timing;
use crate::error::Result;
use crate::physics::World;
use crate::safety::{
    Class, Context, Observation, Output, Plan, Plausibility, Profile, Response, Safety,
};
use crate::scenario::Scenario;
use crate::trace::Trace;

/// The machine's states, by name (for a `state` trigger).
fn states() -> Vec<String> {
    let modes = [
        Mode::Passive,
        Mode::PassiveOutside,
        Mode::ActiveAssisted,
        Mode::ActiveResisted,
        Mode::Spasticity,
        Mode::SpasticityLimit,
    ];
    [Direction::Flexion, Direction::Extension]
        .iter()
        .flat_map(|&direction| modes.map(|mode| State { mode, direction }.name()))
        .collect()
}

/// The plan of the file's `[[fault]]` and `[supervisor]`, if it has either.
pub fn plan(scenario: &Scenario, file: &RomresFile) -> Result<Option<Plan>> {
    let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let e = &file.exercise;
    let fastest = e
        .impulse_speed_deg_per_s
        .unwrap_or(0.0)
        .max(e.speed_deg_per_s)
        .to_radians();
    let profile = Profile {
        cables: names(&["cable1", "cable2"]),
        actuators: names(&["pulley1_motor", "pulley2_motor", "elevator1", "elevator2"]),
        encoders: names(&["pulley1", "pulley2", "elevator1", "elevator2"]),
        load_cells: names(&["load_cell1", "load_cell2"]),
        inclinometers: names(&["inclinometer"]),
        joints: names(&["limb"]),
        states: states(),
        gait: false,
        range_rad: vec![[e.theta_min_deg.to_radians(), e.theta_max_deg.to_radians()]],
        // The pulley encoders' rate: the limb's fastest pace through the lever L/r (about 45),
        // with room for the reversals' transients; at least 2 rad/s.
        max_speed_radps: (200.0 * fastest).max(2.0),
        max_force_n: 150.0,
        // A stuck pulley encoder winds its cable up at about 2 N/ms; the brakes hold the
        // pulley within a few ms of the trip, so the force is looked 5 ms ahead (tripping at
        // about 135 N) and the tension they hold stays under 150 N.
        force_lead_s: 0.005,
        // The cables keep their pre-tension (39.2 N) through every exercise: the healthy
        // runs' load cells read 2.3 N at the least (the reflex spasticity's stretch); under
        // 1 N a cable has gone slack or snapped, or its motor pays it out (a stuck pulley
        // encoder in extension). Off with the cables detached.
        min_force_n: if file.cables.attached && file.cables.initial_tension_n > 0.0 {
            1.0
        } else {
            f64::NEG_INFINITY
        },
        max_torque_nm: file.controller.max_torque_nm * 1.01,
        following_rad: 30f64.to_radians(),
        // The pulleys stick in their Coulomb friction at the start and through a reversal
        // (0.25 s), their encoders unchanged while the reference moves: 0.1 s trips the
        // healthy passive run at 9.86 s, 0.3 s passes it.
        stale_s: 0.5,
        plausibility: Plausibility::OFF,
        response: Response::Brake,
        // Pulley 1's motor and cable 1 lift the limb in flexion.
        preferred: Vec::new(),
        cable_length_m: None,
    };
    Plan::new(scenario, &file.fault, file.supervisor.as_ref(), profile)
}

/// The pulley brake's stiffness as a multiple of the high impedance's, and its damping as a
/// multiple of the high impedance's damping (ratio about 1.3 on the pulley's inertia; stable at
/// the 1 ms step: √(K/I)·dt ≈ 0.33).
const BRAKE_STIFFNESS_FACTOR: f64 = 10.0;
const BRAKE_DAMPING_FACTOR: f64 = 2.0;

/// How fast a brake's hold point pays a cable's stretch out, rad/s of pulley (the 39.2 N
/// pre-tension's stretch at 100 deg: about 0.35 rad of pulley 1 in 12 ms, 0.72 rad of pulley
/// 2 in 24 ms): a step in the hold point would throw an unloaded pulley past the engine's
/// speed bound.
const EASE_RATE_RADPS: f64 = 30.0;

/// What the supervisor's ease knows of the cables: the file's.
#[derive(Clone, Copy, Debug)]
pub struct CableModel {
    /// The controller's model of the rig.
    pub geometry: Geometry,
    /// The cables' axial stiffness EA, N.
    pub ea_n: f64,
    /// The pre-tension the cables start with, N.
    pub pretension_n: f64,
}

/// ROMRES's safety layer: the shared one, the pulley encoders' last reading, the machine's
/// last state, and where the brakes locked the pulleys.
#[derive(Clone, Debug)]
pub struct RomresSafety {
    /// Faults, supervisor, harm.
    pub safety: Safety,
    last: Option<(f64, [f64; 2])>,
    /// The machine's last state, and its name (for the triggers; formatted when it changes).
    state: (State, String),
    locked_rad: Option<[f64; 2]>,
    /// The hold points once a slack cable's partner has its stretch paid out, which the
    /// brakes' hold points move to at [`EASE_RATE_RADPS`].
    eased: Option<[f64; 2]>,
    /// What the ease knows of the cables.
    cables: CableModel,
    dt_s: f64,
}

impl RomresSafety {
    /// A run's; `cables`: the rig's model; `dt_s`: the physics step.
    pub fn new(safety: Safety, cables: CableModel, dt_s: f64) -> RomresSafety {
        RomresSafety {
            safety,
            last: None,
            state: {
                let start = State {
                    mode: Mode::Passive,
                    direction: Direction::Flexion,
                };
                (start, start.name())
            },
            locked_rad: None,
            eased: None,
            cables,
            dt_s,
        }
    }

    /// While the brakes hold and one load cell reads its cable slack and the other its cable
    /// carrying: the carrying cable's stretch paid out, once (the module's note).
    fn ease(&mut self, s: &Sensors) {
        let (Some(&lock), None) = (self.locked_rad.as_ref(), self.eased) else {
            return;
        };
        let least = self.safety.supervisor.limits().min_force_n;
        let c = &self.cables;
        let g = &c.geometry;
        for (slack, other) in [(0, 1), (1, 0)] {
            // At most the pre-tension: what the brake locked in, not a faulty cell's reading.
            let f = s.load_cell_n[other].min(c.pretension_n);
            if s.load_cell_n[slack] < least && f >= least {
                let l = g.cable_length(other, s.inclinometer_rad, s.elevator_m[other]);
                // ℓᵢ = Cᵢ − wᵢ rᵢ ψᵢ: the pulley turns −wᵢ Δℓ / rᵢ for a cable Δℓ longer.
                let mut target = lock;
                target[other] -= WIND[other] * (f * l / c.ea_n) / g.pulley_radius_m[other];
                self.eased = Some(target);
                return;
            }
        }
    }

    /// At a control instant: the triggers (the machine's last state, the limb's angle), the
    /// timing and the watchdog.
    pub fn control_instant(&mut self, t_s: f64, limb_rad: f64) -> Timing {
        self.safety.control_instant(&Context {
            t_s,
            gait_percent: None,
            state: Some(&self.state.1),
            angles_rad: &[limb_rad],
        });
        self.safety.timing(t_s)
    }

    /// The sensors as the faults leave them.
    pub fn sensed(&mut self, mut s: Sensors) -> Sensors {
        let (t, f) = (s.t_s, &mut self.safety.faults);
        for i in 0..2 {
            s.pulley_rad[i] = f.sensor(Class::Encoder, i, t, s.pulley_rad[i]);
            s.elevator_m[i] = f.sensor(Class::Encoder, 2 + i, t, s.elevator_m[i]);
            s.load_cell_n[i] = f.sensor(Class::LoadCell, i, t, s.load_cell_n[i]);
        }
        s.inclinometer_rad = f.sensor(Class::Inclinometer, 0, t, s.inclinometer_rad);
        s
    }

    /// The supervisor's checks on the device's measurements and command; its events (and the
    /// faults') go into `trace`'s log when there is one.
    pub fn supervise(&mut self, s: &Sensors, cmd: &Command, trace: Option<&mut Trace>) {
        if cmd.state != self.state.0 {
            self.state = (cmd.state, cmd.state.name());
        }
        let rates = match self.last {
            Some((t, q)) if s.t_s > t => [0, 1].map(|i| (s.pulley_rad[i] - q[i]) / (s.t_s - t)),
            _ => [0.0; 2],
        };
        self.last = Some((s.t_s, s.pulley_rad));
        let others = [s.load_cell_n[0], s.load_cell_n[1], s.inclinometer_rad];
        self.safety.supervise(&Observation {
            t_s: s.t_s,
            angles_rad: &[s.inclinometer_rad],
            rates_radps: &rates,
            encoders_rad: &s.pulley_rad,
            reference_rad: Some(&cmd.pulley_ref_rad),
            forces_n: &s.load_cell_n,
            torques_nm: &cmd.pulley_torque_nm,
            others: &others,
        });
        self.ease(s);
        if let Some(t) = trace {
            for (te, text) in self.safety.take_events() {
                t.event(te, (te / self.dt_s).round() as i64, text);
            }
        }
    }

    /// The pulley motors' torques and the elevators' rates at `t_s` for the commanded ones:
    /// the supervisor's response (the brakes hold each pulley where it was, or where the
    /// ease has moved its hold point, and halt the
    /// elevators; a controlled stop ramps into that hold; safe torque off: no torque, the
    /// elevators halted), then the motors' and drives' faults (not a brake's).
    /// `psi`, `psi_rate`: the pulleys' angles and rates in the engine; `gains`: the high
    /// impedance's stiffness and damping; `peak`: the motors' torque limit.
    pub fn drives(
        &mut self,
        asked: ([f64; 2], [f64; 2]),
        (psi, psi_rate): ([f64; 2], [f64; 2]),
        (gains, peak): ([f64; 2], f64),
        t_s: f64,
    ) -> ([f64; 2], [f64; 2]) {
        let out = self.safety.output(t_s);
        if !matches!(out, Output::Normal) && self.locked_rad.is_none() {
            self.locked_rad = Some(psi);
        }
        if let (Some(lock), Some(target)) = (self.locked_rad.as_mut(), self.eased) {
            let step = EASE_RATE_RADPS * self.dt_s;
            for i in 0..2 {
                lock[i] += (target[i] - lock[i]).clamp(-step, step);
            }
        }
        let lock = self.locked_rad.unwrap_or(psi);
        let brake = |i: usize| {
            let (k, d) = (
                BRAKE_STIFFNESS_FACTOR * gains[0],
                BRAKE_DAMPING_FACTOR * gains[1],
            );
            (k * (lock[i] - psi[i]) - d * psi_rate[i]).clamp(-peak, peak)
        };
        let f = &mut self.safety.faults;
        let mut motor = [0.0; 2];
        let mut rate = [0.0; 2];
        for i in 0..2 {
            (motor[i], rate[i]) = match out {
                Output::Normal => (
                    f.actuator(i, t_s, asked.0[i], None),
                    f.actuator(2 + i, t_s, asked.1[i], None),
                ),
                Output::Ramp(s) => (
                    f.actuator(i, t_s, s * asked.0[i], None) + (1.0 - s) * brake(i),
                    s * f.actuator(2 + i, t_s, asked.1[i], None),
                ),
                Output::Safe(Response::TorqueOff) => (0.0, 0.0),
                Output::Safe(_) => (brake(i), 0.0),
            };
        }
        (motor, rate)
    }

    /// Cable `i`'s free length at `t_s` for the pulley's `rest` (a slip lengthens it), or
    /// `None` when it carries no tension (snapped, slack).
    pub fn cable_rest(&self, i: usize, t_s: f64, rest: f64) -> Option<f64> {
        let c = self.safety.faults.cable(i, t_s);
        c.taut.then_some(rest + c.slipped_m)
    }

    /// After the drives: the patient's spasm or jerk at the limb joint, and the harm measured
    /// (the limb's angle in the engine, the cables' tensions on the splint, the motors' torques).
    pub fn after_actuate(
        &mut self,
        world: &mut World,
        limb: usize,
        theta: f64,
        tensions: [f64; 2],
        motor: [f64; 2],
        t_s: f64,
    ) {
        world.apply_joint_effort(limb, self.safety.faults.patient_torque(0, t_s));
        self.safety.measure(&[theta], &tensions, &motor);
    }
}
