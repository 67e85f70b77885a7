//! Faults and the safety supervisor, shared by every robot through the one robot interface.
//!
//! - [`config`]: the scenario's `[[fault]]` list and its `[supervisor]` (spliced into every
//!   robot's file by [`crate::scenario_file`]).
//! - [`fault`]: faults at run time. They act in the plant and the sensors (an actuator's
//!   output, a cable's tension, a sensor's reading, the control loop's timing, the patient's
//!   joint), never in the controller's knowledge: the controller sees only what a fault does
//!   to its sensors.
//! - [`supervisor`]: the supervisor between controller and plant: it reads the device's own
//!   sensors and command, trips on the first limit broken, and tells the plant what to apply
//!   (a controlled stop, safe torque off, the brakes).
//! - [`plan`]: the checks of the sections against the robot's [`Profile`].
//!
//! `rehabsim faults` ([`crate::faults`]) runs every fault kind at several onsets.
//!
//! A robot declares what it has in a [`Profile`] (its cables, actuators, sensors and patient
//! joints by name, its exercise's range, its default limits and response); [`Plan::new`]
//! checks the scenario's sections against it (errors name the file and key); a run starts a
//! [`Safety`] from the plan, which the plant asks at its sensors and actuators and feeds with
//! what the engine did (the harm the metrics report). Without `[[fault]]` and `[supervisor]`
//! there is no plan and a run is bit-identical to one without this layer.

pub mod config;
pub mod fault;
pub mod plan;
pub mod supervisor;

pub use config::{Class, FaultKind, FaultSection, Response, SupervisorSection, TriggerSection};
pub use fault::{CableState, Context, Fault, Faults, Onset};
pub use supervisor::{Limits, Observation, Output, Plausibility, Supervisor, Trip};

use crate::error::Result;
use crate::metrics::Metrics;
use crate::scenario::Scenario;

/// What a robot has for faults to act on and for its supervisor to watch, and its defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    /// Cables, by name.
    pub cables: Vec<String>,
    /// Actuators (motors, winches), by name.
    pub actuators: Vec<String>,
    /// Encoders.
    pub encoders: Vec<String>,
    /// Load cells and torque meters.
    pub load_cells: Vec<String>,
    /// Inclinometers.
    pub inclinometers: Vec<String>,
    /// The patient's joints the robot moves.
    pub joints: Vec<String>,
    /// The states of the robot's machine (for a trigger), if it has one.
    pub states: Vec<String>,
    /// Whether the robot has a gait cycle (for a `gait_percent` trigger).
    pub gait: bool,
    /// The exercise's declared range of each joint, rad.
    pub range_rad: Vec<[f64; 2]>,
    /// Default joint speed limit, rad/s.
    pub max_speed_radps: f64,
    /// Default interaction-force limit, N.
    pub max_force_n: f64,
    /// Default look-ahead of the force check, s (0: the reading alone).
    pub force_lead_s: f64,
    /// Default least load-cell reading, N (`f64::NEG_INFINITY`: no such check).
    pub min_force_n: f64,
    /// Default actuator torque limit, N·m (or N).
    pub max_torque_nm: f64,
    /// Default following-error limit, rad.
    pub following_rad: f64,
    /// Default staleness, s (a reading unchanged that long while the reference moves).
    pub stale_s: f64,
    /// Default plausibility of the actuators against their joints' motion
    /// ([`Plausibility::OFF`]: none).
    pub plausibility: Plausibility,
    /// The device's response.
    pub response: Response,
    /// The target `rehabsim faults` gives a kind of each class (an index among the class's
    /// names; the first where not listed): the cable or motor that carries the exercise.
    pub preferred: Vec<(Class, usize)>,
    /// Default cable-length tolerance, m, of a robot whose winches measure their cables
    /// (`None`: they do not, and `supervisor.cable_length_error_m` is an error).
    pub cable_length_m: Option<f64>,
}

impl Profile {
    /// The robot's names of a class.
    pub fn names(&self, class: Class) -> &[String] {
        match class {
            Class::Cable => &self.cables,
            Class::Actuator => &self.actuators,
            Class::Encoder => &self.encoders,
            Class::LoadCell => &self.load_cells,
            Class::Inclinometer => &self.inclinometers,
            Class::Timing => &[],
            Class::Joint => &self.joints,
        }
    }

    /// The name `rehabsim faults` targets with a kind of `class` (`None`: the control loop).
    pub fn matrix_target(&self, class: Class) -> Option<&str> {
        let i = self
            .preferred
            .iter()
            .find(|(c, _)| *c == class)
            .map_or(0, |p| p.1);
        self.names(class).get(i).map(String::as_str)
    }

    /// Whether the robot has something a fault of `kind` can act on.
    pub fn supports(&self, kind: FaultKind) -> bool {
        kind.class() == Class::Timing || !self.names(kind.class()).is_empty()
    }
}

/// The default staleness of an encoder of `count_rad` per count, read every `period_s` on a
/// joint whose reference moves at `speed_radps`, s: two control periods, or the time the
/// reference takes over two counts where that is longer (a coarse encoder on a slow joint).
///
/// A joint following its reference at that speed changes its reading once every
/// `count_rad / speed_radps`; a reading unchanged over two instants in a row, while that is
/// much shorter than a period, is stale (the check also asks that the reference moved by
/// half a degree since the reading last changed, which a joint following within a count
/// cannot leave unchanged: the ramp from rest does not trip it).
pub fn encoder_stale_s(period_s: f64, count_rad: f64, speed_radps: f64) -> f64 {
    let count_s = match speed_radps.abs() > 0.0 {
        true => count_rad / speed_radps.abs(),
        false => 0.0,
    };
    (2.0 * period_s).max(2.0 * count_s)
}

/// The smallest acceleration an encoder of `count_rad` per count, read every `period_s`,
/// shows over `periods` control periods, rad/s²: two counts of its rate's difference
/// (a rate from one period's difference is good to a count per period).
pub fn encoder_accel_radps2(period_s: f64, count_rad: f64, periods: u32) -> f64 {
    2.0 * count_rad / (f64::from(periods.max(1)) * period_s * period_s)
}

/// A scenario's faults and supervisor, checked against its robot's [`Profile`].
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The faults.
    pub faults: Vec<Fault>,
    /// The supervisor's limits (also the harm the metrics measure against, when it is off).
    pub limits: Limits,
    /// The robot's profile.
    pub profile: Profile,
}

/// The metric keys a run with a plan adds.
pub const METRICS: [&str; 9] = [
    "safety.fault_onset_s",
    "safety.detected_s",
    "safety.detected_by",
    "safety.safe_state_s",
    "safety.excursion_deg",
    "safety.peak_interaction_force_n",
    "safety.peak_joint_torque_nm",
    "safety.safe_within_limit",
    "safety.ended_safe",
];

/// The limb may leave its range by this much in a safe run, rad (5 deg).
pub const EXCURSION_LIMIT_RAD: f64 = 0.087_266_462_599_716_48;

/// The excursion a safe run may reach, rad: [`EXCURSION_LIMIT_RAD`] and 0.01 deg, what the
/// engine's joint limit gives (the cable leg's knee on its hyperextension stop, 5 deg beyond).
const EXCURSION_TOLERANCE_RAD: f64 = EXCURSION_LIMIT_RAD + 0.01 * std::f64::consts::PI / 180.0;

impl Plan {
    /// The plan of `scenario`'s `faults` and `supervisor` for a robot of `profile`; `None`
    /// when the scenario has neither. `period_s`: the control period.
    pub fn new(
        scenario: &Scenario,
        faults: &[FaultSection],
        supervisor: Option<&SupervisorSection>,
        profile: Profile,
    ) -> Result<Option<Plan>> {
        if faults.is_empty() && supervisor.is_none() {
            return Ok(None);
        }
        let checked = faults
            .iter()
            .enumerate()
            .map(|(i, f)| plan::check_fault(scenario, i, f, &profile))
            .collect::<Result<Vec<_>>>()?;
        let limits = plan::check_supervisor(scenario, supervisor, &profile)?;
        Ok(Some(Plan {
            faults: checked,
            limits,
            profile,
        }))
    }

    /// A run's safety layer (seeded from the scenario's seed).
    pub fn start(&self, seed: u64) -> Safety {
        Safety {
            faults: Faults::new(&self.faults, seed),
            supervisor: Supervisor::new(self.limits.clone()),
            excursion_rad: 0.0,
            peak_force_n: 0.0,
            peak_torque_nm: 0.0,
            events: Vec::new(),
        }
    }
}

/// A run's faults, supervisor and the harm the engine's motion did, measured.
#[derive(Clone, Debug)]
pub struct Safety {
    /// The faults.
    pub faults: Faults,
    /// The supervisor.
    pub supervisor: Supervisor,
    excursion_rad: f64,
    peak_force_n: f64,
    peak_torque_nm: f64,
    events: Vec<(f64, String)>,
}

impl Safety {
    /// At a control instant, before the sensors are read: the faults' triggers and events.
    pub fn control_instant(&mut self, ctx: &Context) {
        self.faults.control_instant(ctx);
        let e = self.faults.take_events();
        self.events.extend(e);
    }

    /// The control loop's timing at `t_s`, with the watchdog: `Missed` and `Late` hold the
    /// command.
    pub fn timing(&mut self, t_s: f64) -> crate::cosim::Timing {
        let timing = self.faults.timing(t_s);
        let fresh = timing == crate::cosim::Timing::OnTime;
        let enabled = self.supervisor.limits().enabled;
        if let Some(trip) = self.supervisor.watchdog(t_s, fresh) {
            let text = trip_text(trip, enabled);
            self.events.push((t_s, text));
        }
        timing
    }

    /// The supervisor's checks at a control instant.
    pub fn supervise(&mut self, o: &Observation) {
        let enabled = self.supervisor.limits().enabled;
        if let Some(trip) = self.supervisor.check(o) {
            let text = trip_text(trip, enabled);
            self.events.push((o.t_s, text));
        }
    }

    /// The supervisor's cable-length check at a control instant ([`Supervisor::check_lengths`]).
    pub fn supervise_lengths(&mut self, t_s: f64, measured_m: &[f64], predicted_m: &[f64]) {
        let enabled = self.supervisor.limits().enabled;
        if let Some(trip) = self.supervisor.check_lengths(t_s, measured_m, predicted_m) {
            let text = trip_text(trip, enabled);
            self.events.push((t_s, text));
        }
    }

    /// What the plant applies at a physics step (the supervisor's response).
    pub fn output(&mut self, t_s: f64) -> Output {
        let before = self.supervisor.safe_s();
        let out = self.supervisor.output(t_s);
        if let (None, Some(s)) = (before, self.supervisor.safe_s()) {
            self.events.push((
                s,
                format!(
                    "SAFE STATE ({}) at t = {s:.3} s",
                    self.supervisor.limits().response.name()
                ),
            ));
        }
        out
    }

    /// After a physics step: the engine's joint angles (rad), the interaction forces the
    /// patient felt (N) and the actuators' torques at the joints (N·m), for the harm metrics.
    pub fn measure(&mut self, angles_rad: &[f64], forces_n: &[f64], torques_nm: &[f64]) {
        for (q, r) in angles_rad.iter().zip(&self.supervisor.limits().range_rad) {
            let beyond = (r[0] - q).max(q - r[1]).max(0.0);
            self.excursion_rad = self.excursion_rad.max(beyond);
        }
        for f in forces_n {
            self.peak_force_n = self.peak_force_n.max(f.abs());
        }
        for u in torques_nm {
            self.peak_torque_nm = self.peak_torque_nm.max(u.abs());
        }
    }

    /// The events since the last call, (time, text), for the trace's event log.
    pub fn take_events(&mut self) -> Vec<(f64, String)> {
        std::mem::take(&mut self.events)
    }

    /// The safety metrics ([`METRICS`]).
    pub fn finish(&self, m: &mut Metrics) {
        let l = self.supervisor.limits();
        let trip = self.supervisor.trip();
        m.maybe("safety.fault_onset_s", self.faults.first_onset_s());
        m.maybe("safety.detected_s", trip.map(|t| t.t_s));
        match trip {
            Some(t) => m.text("safety.detected_by", t.key),
            None => m.absent("safety.detected_by"),
        }
        m.maybe("safety.safe_state_s", self.supervisor.safe_s());
        m.number("safety.excursion_deg", self.excursion_rad.to_degrees());
        m.number("safety.peak_interaction_force_n", self.peak_force_n);
        m.number("safety.peak_joint_torque_nm", self.peak_torque_nm);
        let in_time = match (l.enabled, trip, self.supervisor.safe_s()) {
            (false, _, _) | (true, None, _) => true,
            (true, Some(t), Some(s)) => s - t.t_s <= l.safe_within_s + 1e-9,
            (true, Some(_), None) => false,
        };
        m.number("safety.safe_within_limit", f64::from(u8::from(in_time)));
        let unharmed = self.excursion_rad <= EXCURSION_TOLERANCE_RAD
            && self.peak_force_n <= l.max_force_n
            && in_time;
        m.number("safety.ended_safe", f64::from(u8::from(unharmed)));
    }
}

fn trip_text(trip: &Trip, enabled: bool) -> String {
    let acts = if enabled {
        ""
    } else {
        " (supervisor off: no action)"
    };
    format!(
        "SUPERVISOR tripped at t = {:.3} s by {}: {}{acts}",
        trip.t_s, trip.key, trip.why
    )
}

/// The metrics of a run with `plan` the robot adds after its own; `None`: none.
pub fn metric_names(plan: Option<&Plan>) -> Vec<String> {
    match plan {
        Some(_) => METRICS.iter().map(|s| s.to_string()).collect(),
        None => Vec::new(),
    }
}

/// Whether a scenario's text has `[[fault]]` or `[supervisor]`.
pub fn declared(scenario: &Scenario) -> bool {
    toml::from_str::<toml::Table>(&scenario.text)
        .map(|t| t.contains_key("fault") || t.contains_key("supervisor"))
        .unwrap_or(false)
}

/// The scenario without its `[[fault]]` list (the healthy run of a faulted one).
pub fn without_faults(scenario: &Scenario) -> Result<Scenario> {
    let mut table: toml::Table =
        toml::from_str(&scenario.text).map_err(|e| scenario.error(e.to_string()))?;
    table.remove("fault");
    let text = toml::to_string(&table).map_err(|e| scenario.error(e.to_string()))?;
    let mut s = Scenario::from_text(&text, &scenario.source, &scenario.dir, &[])?;
    s.overridden = true;
    Ok(s)
}

/// The error of a healthy run whose supervisor tripped (its metrics), if it did.
pub fn healthy_trip(scenario: &Scenario, metrics: &Metrics) -> Result<()> {
    match (metrics.get_text("safety.detected_by"), metrics.get("safety.detected_s")) {
        (Some(key), Some(t)) => Err(scenario.error_at(
            key,
            format!("{key}: the healthy run (without [[fault]]) already breaks this limit at t = {t:.3} s; a supervisor must pass the healthy exercise (widen it, or leave it to the robot's default)"),
        )),
        _ => Ok(()),
    }
}
