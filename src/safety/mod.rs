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
//! - [`matrix`]: `rehabsim faults`, every fault kind at several onsets, in parallel.
//!
//! A robot declares what it has in a [`Profile`] (its cables, actuators, sensors and patient
//! joints by name, its exercise's range, its default limits and response); [`Plan::new`]
//! checks the scenario's sections against it (errors name the file and key); a run starts a
//! [`Safety`] from the plan, which the plant asks at its sensors and actuators and feeds with
//! what the engine did (the harm the metrics report). Without `[[fault]]` and `[supervisor]`
//! there is no plan and a run is bit-identical to one without this layer.

pub mod config;
pub mod fault;
pub mod matrix;
pub mod supervisor;

pub use config::{Class, FaultKind, FaultSection, Response, SupervisorSection, TriggerSection};
pub use fault::{CableState, Context, Fault, Faults, Onset};
pub use supervisor::{Limits, Observation, Output, Supervisor, Trip};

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
    /// Default actuator torque limit, N·m (or N).
    pub max_torque_nm: f64,
    /// Default following-error limit, rad.
    pub following_rad: f64,
    /// The device's response.
    pub response: Response,
    /// The target `rehabsim faults` gives a kind of each class (an index among the class's
    /// names; the first where not listed): the cable or motor that carries the exercise.
    pub preferred: Vec<(Class, usize)>,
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
            .map(|(i, f)| check_fault(scenario, i, f, &profile))
            .collect::<Result<Vec<_>>>()?;
        let limits = check_supervisor(scenario, supervisor, &profile)?;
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

fn check_fault(scenario: &Scenario, i: usize, f: &FaultSection, p: &Profile) -> Result<Fault> {
    let key = |k: &str| format!("fault[{i}].{k}");
    let kind = f.kind;
    let class = kind.class();
    let names = p.names(class);
    let (target, target_name) = match (&f.target, class) {
        (_, Class::Timing) => (0, "the control loop".to_string()),
        (Some(t), _) => match names.iter().position(|n| n == t) {
            Some(k) => (k, t.clone()),
            None => {
                let has = match names.is_empty() {
                    true => format!("robot '{}' has no {}", scenario.meta.robot, class.noun()),
                    false => format!("its {}s: {}", class.noun(), names.join(", ")),
                };
                return Err(scenario.error_at(
                    &key("target"),
                    format!(
                        "{} = \"{t}\" names no {} of the robot ({}); {has}",
                        key("target"),
                        class.noun(),
                        kind.name()
                    ),
                ));
            }
        },
        (None, _) => match names.first() {
            Some(n) => (0, n.clone()),
            None => {
                return Err(scenario.error_at(
                    &key("kind"),
                    format!(
                        "{} = \"{}\": robot '{}' has no {} for it to act on",
                        key("kind"),
                        kind.name(),
                        scenario.meta.robot,
                        class.noun()
                    ),
                ))
            }
        },
    };
    let end = scenario.meta.duration_s;
    if !(f.onset_s.is_finite() && f.onset_s >= 0.0 && f.onset_s < end) {
        return Err(scenario.error_at(
            &key("onset_s"),
            format!("{} = {} must be a time within the run, in [0, {end}) s (scenario.duration_s = {end}): an onset at or after the run's end never happens", key("onset_s"), f.onset_s),
        ));
    }
    let duration_s = match f.duration_s.or(kind.default_duration_s()) {
        Some(d) if !(d.is_finite() && d > 0.0) => {
            return Err(scenario.error_at(
                &key("duration_s"),
                format!(
                    "{} must be a positive number of seconds, got {d}",
                    key("duration_s")
                ),
            ));
        }
        Some(_) if kind == FaultKind::CableSnap && f.duration_s.is_some() => {
            return Err(scenario.error_at(&key("duration_s"), format!("{}: a snapped cable does not mend; leave duration_s out (cable_slack lasts a time)", key("duration_s"))));
        }
        d => d,
    };
    let magnitude = f.magnitude.unwrap_or(kind.default_magnitude());
    let range = match kind {
        FaultKind::TorqueLoss => 0.0..1.0 + 1e-12,
        FaultKind::LowSaturation
        | FaultKind::LoadCellSaturation
        | FaultKind::LoadCellNoise
        | FaultKind::CableSlip => 0.0..f64::MAX,
        _ => f64::MIN..f64::MAX,
    };
    scenario.check_range(
        &key("magnitude"),
        magnitude,
        range,
        &format!(
            "the magnitude of {} (its unit: see the fault table)",
            kind.name()
        ),
    )?;
    let onset = match &f.trigger {
        None => Onset::At(f.onset_s),
        Some(t) => check_trigger(scenario, i, t, f.onset_s, p)?,
    };
    Ok(Fault {
        kind,
        target,
        target_name,
        onset,
        duration_s,
        magnitude,
    })
}

fn check_trigger(
    scenario: &Scenario,
    i: usize,
    t: &TriggerSection,
    after_s: f64,
    p: &Profile,
) -> Result<Onset> {
    let key = format!("fault[{i}].trigger");
    let bad = |m: String| scenario.error_at(&key, format!("{key}: {m}"));
    match (&t.state, t.gait_percent, &t.joint, t.angle_deg) {
        (Some(s), None, None, None) => {
            if !p.states.contains(s) {
                return Err(bad(match p.states.is_empty() {
                    true => format!("robot '{}' has no state machine", scenario.meta.robot),
                    false => format!(
                        "state = \"{s}\" is not a state of the machine; its states: {}",
                        p.states.join(", ")
                    ),
                }));
            }
            Ok(Onset::State {
                after_s,
                state: s.clone(),
            })
        }
        (None, Some(g), None, None) => {
            if !p.gait {
                return Err(bad(format!(
                    "robot '{}' has no gait cycle for gait_percent",
                    scenario.meta.robot
                )));
            }
            if !(g.is_finite() && (0.0..100.0).contains(&g)) {
                return Err(bad(format!("gait_percent must be in [0, 100), got {g}")));
            }
            Ok(Onset::Gait {
                after_s,
                percent: g,
            })
        }
        (None, None, Some(j), Some(a)) => match p.joints.iter().position(|n| n == j) {
            Some(joint) if a.is_finite() => Ok(Onset::Angle {
                after_s,
                joint,
                angle_rad: a.to_radians(),
            }),
            Some(_) => Err(bad(format!("angle_deg must be finite, got {a}"))),
            None => Err(bad(format!(
                "joint = \"{j}\" is not a joint of the robot; its joints: {}",
                p.joints.join(", ")
            ))),
        },
        _ => Err(bad(
            "give one of: state = \"...\", gait_percent = P, or joint = \"...\" with angle_deg = A"
                .into(),
        )),
    }
}

fn check_supervisor(
    scenario: &Scenario,
    s: Option<&SupervisorSection>,
    p: &Profile,
) -> Result<Limits> {
    let default = SupervisorSection {
        enabled: false,
        range_deg: Default::default(),
        end_stop_margin_deg: None,
        max_speed_degps: None,
        max_force_n: None,
        max_torque_nm: None,
        following_error_deg: None,
        stale_s: None,
        watchdog_periods: None,
        safe_within_s: None,
        response: None,
        ramp_s: None,
    };
    let s = s.unwrap_or(&default);
    let mut range_rad = p.range_rad.clone();
    for (name, r) in &s.range_deg {
        let key = format!("supervisor.range_deg.{name}");
        let Some(j) = p.joints.iter().position(|n| n == name) else {
            return Err(scenario.error_at(
                "supervisor.range_deg",
                format!(
                    "{key}: '{name}' is not a joint of the robot; its joints: {}",
                    p.joints.join(", ")
                ),
            ));
        };
        if !(r[0].is_finite() && r[1].is_finite() && r[0] < r[1]) {
            return Err(scenario.error_at(
                "supervisor.range_deg",
                format!(
                    "{key} = [{}, {}] must be [low, high] deg with low < high",
                    r[0], r[1]
                ),
            ));
        }
        range_rad[j] = [r[0].to_radians(), r[1].to_radians()];
    }
    let positive = |key: &str, v: f64| {
        scenario.check_range(&format!("supervisor.{key}"), v, 1e-12..f64::MAX, "positive")
    };
    let end_stop = s.end_stop_margin_deg.unwrap_or(2.0);
    scenario.check_range(
        "supervisor.end_stop_margin_deg",
        end_stop,
        0.0..f64::MAX,
        "non-negative, deg",
    )?;
    let speed = s
        .max_speed_degps
        .map(f64::to_radians)
        .unwrap_or(p.max_speed_radps);
    positive("max_speed_degps", speed)?;
    let force = s.max_force_n.unwrap_or(p.max_force_n);
    positive("max_force_n", force)?;
    let torque = s.max_torque_nm.unwrap_or(p.max_torque_nm);
    positive("max_torque_nm", torque)?;
    let following = s
        .following_error_deg
        .map(f64::to_radians)
        .unwrap_or(p.following_rad);
    positive("following_error_deg", following)?;
    let stale = s.stale_s.unwrap_or(0.05);
    positive("stale_s", stale)?;
    let within = s.safe_within_s.unwrap_or(0.1);
    positive("safe_within_s", within)?;
    let ramp = s.ramp_s.unwrap_or(0.05);
    positive("ramp_s", ramp)?;
    let response = s.response.unwrap_or(p.response);
    if response == Response::Stop && ramp > within {
        return Err(scenario.error_at("supervisor.ramp_s", format!("supervisor.ramp_s = {ramp} is longer than supervisor.safe_within_s = {within}: the controlled stop could never reach the safe state in time")));
    }
    Ok(Limits {
        enabled: s.enabled,
        range_rad,
        end_stop_rad: end_stop.to_radians(),
        max_speed_radps: speed,
        max_force_n: force,
        max_torque_nm: torque,
        following_rad: following,
        stale_s: stale,
        watchdog_periods: s.watchdog_periods.unwrap_or(1),
        safe_within_s: within,
        response,
        ramp_s: ramp,
    })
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
        let unharmed = self.excursion_rad <= EXCURSION_LIMIT_RAD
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
fn declared(scenario: &Scenario) -> bool {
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

/// A scenario with `[[fault]]` or `[supervisor]` on a robot without hooks for them is
/// refused; one with an acting supervisor is first run healthy (without its faults, no
/// recording): a supervisor that trips on the healthy run is mis-configured, and the error
/// names the limit it broke and when.
pub fn check_healthy(scenario: &Scenario, prepared: &dyn crate::robots::Prepared) -> Result<()> {
    let Some(plan) = prepared.safety() else {
        if declared(scenario) {
            return Err(scenario.error(format!(
                "robot '{}' has no fault or supervisor hooks: remove [[fault]] and [supervisor]",
                scenario.meta.robot
            )));
        }
        return Ok(());
    };
    if !plan.limits.enabled {
        return Ok(());
    }
    let healthy = without_faults(scenario)?;
    let out = crate::robots::robot(&healthy)?
        .prepare(&healthy)?
        .simulate(false)?;
    healthy_trip(scenario, &out.metrics)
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
