//! The six-bar's faults and supervisor ([`crate::safety`]): one crank motor, the crank
//! encoder, the braces' load cells (thigh and shank of each leg), the strapped-in person's hip
//! and knee; the exercise's range is the normative gait's (its thigh and knee over the
//! stride) widened by 5°, since the linkage's path departs from it by a few degrees; the
//! response is the e-stop, which cuts the motor's power. The supervisor sees the crank
//! encoder (its rate is the encoder's difference over a period), the crank's reference, the
//! load cells and the commanded torque; the device does not measure the person's joints, so
//! there is no end stop of theirs (the linkage is its own).
//!
//! Its defaults come from the encoder and the exercise: a reading is stale after two control
//! periods ([`crate::safety::encoder_stale_s`]: at 131072 counts a turn and 2.95 rad/s a
//! count passes every 16 µs, 123 of them in a 2 ms period); the motor is implausible when it
//! pushes more than 5 % of its peak (6 N·m of 120: the healthy bundled exercises hold up to
//! 7.4 N·m, but never that while the crank accelerates against it) and the crank accelerates
//! the other way by more than two encoder counts of its rate over four periods
//! ([`crate::safety::encoder_accel_radps2`]: 6.0 rad/s²), four instants in a row.

use super::config::SixbarFile;
use super::controller::{Command, Sensors};
use super::gait::Gait;
use crate::cosim::{JointState, Timing};
use crate::error::Result;
use crate::physics::World;
use crate::safety::{
    Class, Context, Observation, Output, Plan, Plausibility, Profile, Response, Safety,
};
use crate::scenario::Scenario;
use crate::trace::Trace;

/// The load cells' names, in the sensors' order.
pub const LOAD_CELLS: [&str; 4] = [
    "thigh_cell",
    "shank_cell",
    "left_thigh_cell",
    "left_shank_cell",
];

/// The plausibility check's window and instants in a row, control periods.
const PLAUSIBLE_PERIODS: u32 = 4;

/// The plan of the file's `[[fault]]` and `[supervisor]`, if it has either.
pub fn plan(
    scenario: &Scenario,
    file: &SixbarFile,
    gait: &Gait,
    human: bool,
    legs: usize,
) -> Result<Option<Plan>> {
    let span = |v: &[f64]| {
        let margin = 5f64.to_radians();
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        [lo - margin, hi + margin]
    };
    let cells = match human {
        true => LOAD_CELLS[..2 * legs]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        false => Vec::new(),
    };
    let peak = file.motor.peak_torque_nm;
    let (period, count) = (
        file.controller.period_s,
        std::f64::consts::TAU / file.sensors.encoder_counts_per_turn,
    );
    let profile = Profile {
        cables: Vec::new(),
        actuators: vec!["crank_motor".into()],
        encoders: vec!["crank".into()],
        load_cells: cells,
        inclinometers: Vec::new(),
        joints: match human {
            true => vec!["hip".into(), "knee".into()],
            false => Vec::new(),
        },
        states: Vec::new(),
        gait: true,
        range_rad: vec![span(&gait.thigh), span(&gait.knee)],
        max_speed_radps: 3.0 * file.controller.speed_radps.abs().max(0.5),
        max_force_n: 400.0,
        force_lead_s: 0.0,
        min_force_n: f64::NEG_INFINITY,
        max_torque_nm: peak * 1.01,
        following_rad: 10f64.to_radians(),
        stale_s: crate::safety::encoder_stale_s(period, count, file.controller.speed_radps),
        plausibility: Plausibility {
            torque_nm: 0.05 * peak,
            accel_radps2: crate::safety::encoder_accel_radps2(period, count, PLAUSIBLE_PERIODS),
            periods: PLAUSIBLE_PERIODS,
        },
        response: Response::TorqueOff,
        preferred: Vec::new(),
        cable_length_m: None,
    };
    Plan::new(scenario, &file.fault, file.supervisor.as_ref(), profile)
}

/// The six-bar's safety layer: the shared one and the crank encoder's last reading.
#[derive(Clone, Debug)]
pub struct CrankSafety {
    /// Faults, supervisor, harm.
    pub safety: Safety,
    last: Option<(f64, f64)>,
    dt_s: f64,
    /// The load cells the device has (none on the empty trainer).
    cells: usize,
}

impl CrankSafety {
    /// A run's.
    pub fn new(safety: Safety, setup: &super::Setup) -> CrankSafety {
        CrankSafety {
            safety,
            last: None,
            dt_s: setup.schedule.dt_s,
            cells: setup
                .safety
                .as_ref()
                .map_or(0, |p| p.profile.load_cells.len()),
        }
    }

    /// At a control instant: the triggers (the crank's gait percent, the person's joints),
    /// the timing and the watchdog.
    /// `fraction`: of the stride; `joints`: the person's hip and knee.
    pub fn control_instant(
        &mut self,
        t_s: f64,
        fraction: f64,
        joints: Option<[usize; 2]>,
        state: &JointState,
    ) -> Timing {
        let (gait_percent, leg) = (100.0 * fraction, leg_rad(joints, state));
        let leg = &leg[..];
        self.safety.control_instant(&Context {
            t_s,
            gait_percent: Some(gait_percent),
            state: None,
            angles_rad: leg,
        });
        self.safety.timing(t_s)
    }

    /// The sensors as the faults leave them.
    pub fn sensed(&mut self, mut s: Sensors) -> Sensors {
        let (t, f) = (s.t_s, &mut self.safety.faults);
        s.crank_rad = f.sensor(Class::Encoder, 0, t, s.crank_rad);
        for (leg, cells) in s.load_cells_n.iter_mut().enumerate() {
            for (k, v) in cells.iter_mut().enumerate() {
                *v = f.sensor(Class::LoadCell, 2 * leg + k, t, *v);
            }
        }
        s
    }

    /// The supervisor's checks: the crank encoder against its reference, its rate, the load
    /// cells (those the device has), the commanded torque.
    /// Its events (and the faults') go into `trace`'s log when there is one.
    pub fn supervise(&mut self, s: &Sensors, cmd: &Command, trace: Option<&mut Trace>) {
        let rate = match self.last {
            Some((t, q)) if s.t_s > t => (s.crank_rad - q) / (s.t_s - t),
            _ => 0.0,
        };
        self.last = Some((s.t_s, s.crank_rad));
        let cells: Vec<f64> = s
            .load_cells_n
            .iter()
            .flatten()
            .take(self.cells)
            .copied()
            .collect();
        self.safety.supervise(&Observation {
            t_s: s.t_s,
            angles_rad: &[],
            rates_radps: &[rate],
            encoders_rad: &[s.crank_rad],
            reference_rad: Some(&[cmd.reference[0]]),
            forces_n: &cells,
            torques_nm: &[cmd.torque_nm],
            others: &cells,
        });
        if let Some(t) = trace {
            for (te, text) in self.safety.take_events() {
                t.event(te, (te / self.dt_s).round() as i64, text);
            }
        }
    }

    /// The crank torque at `t_s` for the held `asked` (N·m, within the motor's peak): the
    /// supervisor's response (the e-stop: none; a brake: a stiff viscous one up to the peak;
    /// a controlled stop: ramped to none), then the motor's faults.
    pub fn torque(&mut self, asked: f64, speed_radps: f64, peak: f64, t_s: f64) -> f64 {
        match self.safety.output(t_s) {
            Output::Normal => self.safety.faults.actuator(0, t_s, asked, None),
            Output::Ramp(s) => self.safety.faults.actuator(0, t_s, s * asked, None),
            Output::Safe(Response::Brake) => (-200.0 * speed_radps).clamp(-peak, peak),
            Output::Safe(_) => 0.0,
        }
    }
}

/// The person's hip and knee (the right leg's) from the engine, rad; none without a person.
pub fn leg_rad(joints: Option<[usize; 2]>, state: &JointState) -> Vec<f64> {
    joints.map_or(Vec::new(), |j| j.map(|j| state.q[j]).to_vec())
}

impl CrankSafety {
    /// After the crank's torque: the patient's spasm or jerk at the person's `joints`, and the
    /// harm measured (the person's joints, the braces' `forces`, the crank `torque`).
    pub fn after_actuate(
        &mut self,
        world: &mut World,
        state: &JointState,
        joints: Option<[usize; 2]>,
        forces: &[f64],
        torque: f64,
        t_s: f64,
    ) {
        if let Some(js) = joints {
            for (k, j) in js.iter().enumerate() {
                world.apply_joint_effort(*j, self.safety.faults.patient_torque(k, t_s));
            }
        }
        self.safety
            .measure(&leg_rad(joints, state), forces, &[torque]);
    }
}
