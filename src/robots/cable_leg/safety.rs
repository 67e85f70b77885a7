//! The cable leg's faults and supervisor ([`crate::safety`]): what it has for them (four
//! cables, each on its winch; hip and knee encoders; the two torque meters; the patient's hip
//! and knee), its exercise's range (the path's, θ_d ∈ [0, 2A] per joint), its default limits,
//! and its response: a controlled stop ramps every cable to its pre-tension f_min.
//!
//! Its winches measure each cable's length (a new sensor of the plant: the engine's
//! anchor–cuff distance plus `sensors.cable_length_noise_m`, on its own noise stream); the
//! supervisor compares them with the lengths the encoders predict through the controller's
//! model of the leg ([`CABLE_LENGTH_ERROR_M`]).

use super::config::CableLegFile;
use super::controller::{CableLimits, Command, Sensors, Trajectory};
use super::dynamics::LegModel;
use crate::cosim::noise::{stream, Gaussian};
use crate::cosim::Timing;
use crate::error::Result;
use crate::physics::World;
use crate::safety::{
    Class, Context, Observation, Output, Plan, Plausibility, Profile, Response, Safety,
};
use crate::scenario::Scenario;
use nalgebra::Vector4;

/// The joints' names, as faults and the supervisor name them.
pub const JOINTS: [&str; 2] = ["hip", "knee"];
/// The torque meters' names.
pub const METERS: [&str; 2] = ["hip_torque_meter", "knee_torque_meter"];

/// The plan of the file's `[[fault]]` and `[supervisor]`, if it has either.
pub fn plan(scenario: &Scenario, file: &CableLegFile, path: &Trajectory) -> Result<Option<Plan>> {
    let names: Vec<String> = file.cables.iter().map(|c| c.name.clone()).collect();
    let f_max = file.cables.iter().map(|c| c.f_max_n).fold(0.0, f64::max);
    let range_rad = path
        .amplitude_rad
        .map(|a| [a.min(0.0) * 2.0, a.max(0.0) * 2.0])
        .to_vec();
    let peak_speed = path
        .amplitude_rad
        .iter()
        .map(|a| a.abs() * path.omega_radps)
        .fold(0.0, f64::max);
    let profile = Profile {
        cables: names.clone(),
        actuators: names,
        encoders: JOINTS.map(String::from).to_vec(),
        load_cells: METERS.map(String::from).to_vec(),
        inclinometers: Vec::new(),
        joints: JOINTS.map(String::from).to_vec(),
        states: Vec::new(),
        gait: true,
        range_rad,
        max_speed_radps: (2.0 * peak_speed).max(1.0),
        max_force_n: f_max,
        force_lead_s: 0.0,
        min_force_n: f64::NEG_INFINITY,
        max_torque_nm: 60.0,
        following_rad: 5f64.to_radians(),
        stale_s: 0.05,
        plausibility: Plausibility::OFF,
        response: Response::Brake,
        // cable2 lifts the thigh (the exercise's largest tension).
        preferred: vec![(Class::Cable, 1), (Class::Actuator, 1)],
        cable_length_m: Some(CABLE_LENGTH_ERROR_M),
    };
    Plan::new(scenario, &file.fault, file.supervisor.as_ref(), profile)
}

/// The default cable-length tolerance, m (`supervisor.cable_length_error_m`): the plant's
/// cables do not stretch and the controller's model has the device's geometry, so a healthy
/// run's winch lengths and encoder-predicted lengths agree to their noise; a drift δ of an
/// encoder moves a cable's predicted length by its moment arm times δ.
pub const CABLE_LENGTH_ERROR_M: f64 = 0.003;

/// The percent of the path's cycle at `t_s`.
pub fn gait_percent(path: &Trajectory, t_s: f64) -> f64 {
    let period = 2.0 * std::f64::consts::PI / path.omega_radps;
    100.0 * (t_s / period).fract()
}

/// At a control instant: the faults' triggers (the engine's angles `q`, the path's percent),
/// then the control task's timing with the watchdog.
pub fn control_instant(safety: &mut Safety, path: &Trajectory, t_s: f64, q: [f64; 2]) -> Timing {
    safety.control_instant(&Context {
        t_s,
        gait_percent: Some(gait_percent(path, t_s)),
        state: None,
        angles_rad: &q,
    });
    safety.timing(t_s)
}

/// The sensors as the faults leave them: the encoders' angles and rates, the torque meters.
pub fn sensed(safety: &mut Safety, mut s: Sensors) -> Sensors {
    let t = s.t_s;
    let f = &mut safety.faults;
    for j in 0..2 {
        s.q[j] = f.sensor(Class::Encoder, j, t, s.q[j]);
        s.qd[j] = f.encoder_rate(j, t, s.qd[j]);
    }
    if let Some(m) = s.torque_meter_prev.as_mut() {
        for (j, v) in m.iter_mut().enumerate() {
            *v = f.sensor(Class::LoadCell, j, t, *v);
        }
    }
    s
}

/// The supervisor's checks on what the device knows: the encoders, the path it drives the
/// leg along, the tensions it commands (the cuffs' force), their torques at the joints
/// through its own geometry at the measured angles, the torque meters.
pub fn supervise(
    safety: &mut Safety,
    path: &Trajectory,
    s: &Sensors,
    cmd: &Command,
    geometry: &LegModel,
) {
    let b = geometry.cable_jacobian(&s.q) * Vector4::from(cmd.forces_n);
    let meters = s.torque_meter_prev.unwrap_or([0.0; 2]);
    let n = if s.torque_meter_prev.is_some() { 2 } else { 0 };
    safety.supervise(&Observation {
        t_s: s.t_s,
        angles_rad: &s.q,
        rates_radps: &s.qd,
        encoders_rad: &s.q,
        reference_rad: Some(&path.position(s.t_s)),
        forces_n: &cmd.forces_n,
        torques_nm: &[b.x, b.y],
        others: &meters[..n],
    });
}

/// The winches' cable lengths and the model they are checked against.
#[derive(Clone, Debug)]
struct Winches {
    /// The controller's model estimate of the leg (its geometry predicts the lengths).
    model: LegModel,
    noise: Gaussian,
    noise_m: f64,
    /// The lengths measured at the last control instant, m.
    measured_m: Option<[f64; 4]>,
}

impl LegSafety {
    /// With winches measuring their cables (noise `noise_m`, m, on the seed's own stream)
    /// for the supervisor to check against `model`'s geometry.
    pub fn with_winches(mut self, model: LegModel, seed: u64, noise_m: f64) -> LegSafety {
        self.winches = Some(Winches {
            model,
            noise: Gaussian::new(seed, stream::WINCHES),
            noise_m,
            measured_m: None,
        });
        self
    }

    /// At a control instant: the winches read their cables' lengths in the engine.
    pub fn sense_winches(&mut self, world: &World, cables: [(usize, usize); 4]) {
        if let Some(w) = self.winches.as_mut() {
            let sd = w.noise_m;
            w.measured_m = Some(std::array::from_fn(|i| {
                w.noise.add(length(world, cables[i]).0, sd)
            }));
        }
    }

    /// The supervisor's check of the winches' lengths against those the encoders `q`
    /// predict through the model's geometry (anchor to cuff).
    pub fn check_lengths(&mut self, t_s: f64, q: &[f64; 2]) {
        let Some(w) = self.winches.as_ref() else {
            return;
        };
        let Some(measured) = w.measured_m else {
            return;
        };
        let predicted: [f64; 4] = std::array::from_fn(|i| {
            let a = w.model.attachment(q, i);
            let p = w.model.cables[i].anchor_m;
            (p[0] - a[0]).hypot(p[1] - a[1])
        });
        self.safety.supervise_lengths(t_s, &measured, &predicted);
    }
}

/// A braked winch's cable: its stiffness (3 mm polypropylene over about a metre, with the
/// winch's own compliance), N/m, and damping, N·s/m. The brake slips at the cable's f_max.
pub const BRAKE_STIFFNESS_N_PER_M: f64 = 5000.0;
/// See [`BRAKE_STIFFNESS_N_PER_M`].
pub const BRAKE_DAMPING_NS_PER_M: f64 = 150.0;

/// The cable leg's safety layer: the shared one, and the cable lengths its brakes locked.
#[derive(Clone, Debug)]
pub struct LegSafety {
    /// Faults, supervisor, harm.
    pub safety: Safety,
    /// Each cable's locked length less its tension's stretch at the lock, m.
    locked_m: Option<[f64; 4]>,
    /// The winches' length sensors, if the run has them.
    winches: Option<Winches>,
}

impl LegSafety {
    /// A run's.
    pub fn new(safety: Safety) -> LegSafety {
        LegSafety {
            safety,
            locked_m: None,
            winches: None,
        }
    }
}

/// A cable's length (m) and its rate (m/s) in the engine.
fn length(world: &World, (at, anchor): (usize, usize)) -> (f64, f64) {
    let (a, b) = (world.frame_position(at), world.frame_position(anchor));
    let (va, vb) = (world.frame_velocity(at), world.frame_velocity(anchor));
    let d = [b[0] - a[0], b[1] - a[1]];
    let l = d[0].hypot(d[1]).max(1e-9);
    (l, ((vb[0] - va[0]) * d[0] + (vb[1] - va[1]) * d[1]) / l)
}

/// The tensions the cables carry at `t_s` for the commanded `forces`: the supervisor's
/// response (a controlled stop ramps the command to f_min; safe torque off leaves the winches
/// unpowered, no tension; the brakes lock each winch, its cable then an elastic one of the
/// length it had, up to f_max where the brake slips), then each winch's faults (not a braked
/// one's), then each cable's (snapped, slack, or slipping while the winch takes up the slack:
/// no tension).
pub fn tensions(
    leg: &mut LegSafety,
    world: &World,
    cables: [(usize, usize); 4],
    limits: &[CableLimits; 4],
    forces: [f64; 4],
    t_s: f64,
) -> [f64; 4] {
    let safety = &mut leg.safety;
    let out = safety.output(t_s);
    let braked = matches!(out, Output::Safe(Response::Brake));
    if braked && leg.locked_m.is_none() {
        leg.locked_m = Some(std::array::from_fn(|i| {
            length(world, cables[i]).0 - forces[i] / BRAKE_STIFFNESS_N_PER_M
        }));
    }
    std::array::from_fn(|i| {
        let [lo, hi] = [limits[i].f_min_n, limits[i].f_max_n];
        let f = match (out, leg.locked_m) {
            (Output::Safe(Response::Brake), Some(locked)) => {
                let (l, rate) = length(world, cables[i]);
                let stretch = l - locked[i];
                match stretch > 0.0 {
                    true => (BRAKE_STIFFNESS_N_PER_M * stretch + BRAKE_DAMPING_NS_PER_M * rate)
                        .clamp(0.0, hi),
                    false => 0.0,
                }
            }
            (Output::Safe(Response::TorqueOff), _) => return 0.0,
            (Output::Safe(_), _) => safety.faults.actuator(i, t_s, lo, Some([lo, hi])),
            (Output::Ramp(s), _) => {
                safety
                    .faults
                    .actuator(i, t_s, lo + s * (forces[i] - lo), Some([lo, hi]))
            }
            (Output::Normal, _) => safety.faults.actuator(i, t_s, forces[i], Some([lo, hi])),
        };
        let cable = safety.faults.cable(i, t_s);
        if !cable.taut || safety.faults.cable_slipping(i, t_s) {
            0.0
        } else {
            f
        }
    })
}
