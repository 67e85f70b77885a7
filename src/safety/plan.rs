//! The checks of a scenario's `[[fault]]` and `[supervisor]` against its robot's
//! [`Profile`]: every error names the file and the key.

use super::{
    Class, Fault, FaultKind, FaultSection, Limits, Onset, Plausibility, Profile, Response,
};
use super::{SupervisorSection, TriggerSection};
use crate::error::Result;
use crate::scenario::Scenario;

/// Checks `[[fault]]` number `i` against the robot's profile.
pub fn check_fault(scenario: &Scenario, i: usize, f: &FaultSection, p: &Profile) -> Result<Fault> {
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

/// Checks `[supervisor]` (or its absence: every default, not acting) against the profile.
pub fn check_supervisor(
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
        force_lead_s: None,
        min_force_n: None,
        max_torque_nm: None,
        following_error_deg: None,
        stale_s: None,
        plausibility_torque_nm: None,
        plausibility_accel_degps2: None,
        plausibility_periods: None,
        watchdog_periods: None,
        safe_within_s: None,
        response: None,
        ramp_s: None,
        cable_length_error_m: None,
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
    let lead = s.force_lead_s.unwrap_or(p.force_lead_s);
    scenario.check_range(
        "supervisor.force_lead_s",
        lead,
        0.0..1.0,
        "a look-ahead in seconds",
    )?;
    let least = match s.min_force_n {
        Some(v) => {
            let what = format!(
                "a tension in N under supervisor.max_force_n = {force} (negative: no check)"
            );
            scenario.check_range("supervisor.min_force_n", v, -f64::MAX..force, &what)?;
            // Negative is off, not a negative least reading a slack cable's noise could pass.
            if v < 0.0 {
                f64::NEG_INFINITY
            } else {
                v
            }
        }
        None => p.min_force_n,
    };
    let torque = s.max_torque_nm.unwrap_or(p.max_torque_nm);
    positive("max_torque_nm", torque)?;
    let following = s
        .following_error_deg
        .map(f64::to_radians)
        .unwrap_or(p.following_rad);
    positive("following_error_deg", following)?;
    let stale = s.stale_s.unwrap_or(p.stale_s);
    positive("stale_s", stale)?;
    let plausibility = check_plausibility(scenario, s, p)?;
    let within = s.safe_within_s.unwrap_or(0.1);
    positive("safe_within_s", within)?;
    let ramp = s.ramp_s.unwrap_or(0.05);
    positive("ramp_s", ramp)?;
    let response = s.response.unwrap_or(p.response);
    if response == Response::Stop && ramp > within {
        return Err(scenario.error_at("supervisor.ramp_s", format!("supervisor.ramp_s = {ramp} is longer than supervisor.safe_within_s = {within}: the controlled stop could never reach the safe state in time")));
    }
    let key = "supervisor.cable_length_error_m";
    let cable_length_m = match (s.cable_length_error_m, p.cable_length_m) {
        (Some(_), None) => {
            let why = format!("{key}: the robot's winches do not measure their cables");
            return Err(scenario.error_at(key, why));
        }
        (v, d) => v.or(d),
    };
    if let Some(v) = cable_length_m {
        positive("cable_length_error_m", v)?;
    }
    Ok(Limits {
        enabled: s.enabled,
        range_rad,
        end_stop_rad: end_stop.to_radians(),
        max_speed_radps: speed,
        max_force_n: force,
        force_lead_s: lead,
        min_force_n: least,
        max_torque_nm: torque,
        following_rad: following,
        stale_s: stale,
        plausibility,
        watchdog_periods: s.watchdog_periods.unwrap_or(1),
        safe_within_s: within,
        response,
        ramp_s: ramp,
        cable_length_m,
    })
}

/// The plausibility check's limits: the scenario's keys, else the robot's defaults.
fn check_plausibility(
    scenario: &Scenario,
    s: &SupervisorSection,
    p: &Profile,
) -> Result<Plausibility> {
    let d = p.plausibility;
    if let Some(u) = s.plausibility_torque_nm {
        scenario.check_range(
            "supervisor.plausibility_torque_nm",
            u,
            1e-12..f64::MAX,
            "a positive torque (N·m)",
        )?;
    }
    if let Some(a) = s.plausibility_accel_degps2 {
        scenario.check_range(
            "supervisor.plausibility_accel_degps2",
            a,
            0.0..f64::MAX,
            "a non-negative acceleration (deg/s²)",
        )?;
    }
    let periods = s.plausibility_periods.unwrap_or(d.periods);
    scenario.check_range(
        "supervisor.plausibility_periods",
        f64::from(periods),
        1.0..1e6,
        "a whole number of control periods",
    )?;
    Ok(Plausibility {
        torque_nm: s.plausibility_torque_nm.unwrap_or(d.torque_nm),
        accel_radps2: s
            .plausibility_accel_degps2
            .map_or(d.accel_radps2, f64::to_radians),
        periods,
    })
}
