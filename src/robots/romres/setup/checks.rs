//! The checks of a ROMRES run scenario's values, a function per section: every number
//! through [`Scenario::check_range`] (the key, what it must be with its unit, its range, the
//! value), then what relates keys to each other or to the model.

use super::Parts;
use crate::cosim::Schedule;
use crate::error::{Error, Result};
use crate::model::PlanarModel;
use crate::robots::romres::config::{
    Active, CableSection, ControllerSection, ElevatorSection, ExerciseSection, InitialSection,
    MetricsSection, ScriptedSection, SensorSection, StepSection,
};
use crate::robots::romres::geometry::Geometry;
use crate::robots::romres::metrics::FINAL_WINDOW_S;
use crate::scenario::Scenario;
use std::ops::Range;

/// A limb angle, deg: between the bed on either side.
const LIMB_ANGLE_DEG: Range<f64> = 1.0..179.0;
/// The fastest limb speed an exercise may ask for, deg/s.
const MAX_LIMB_SPEED_DEG_PER_S: f64 = 90.0;

/// One numeric key of a section: its name, its value, its range, and what it must be (with
/// its unit) for the error.
type Check<'a> = (&'a str, f64, Range<f64>, &'a str);

/// Checks every key of `[section]` in `checks` with [`Scenario::check_range`].
pub(super) fn check_all(scenario: &Scenario, section: &str, checks: &[Check]) -> Result<()> {
    for (key, value, range, what) in checks {
        scenario.check_range(&format!("{section}.{key}"), *value, range.clone(), what)?;
    }
    Ok(())
}

/// `[exercise]`: the range (within the limb joint's limits), the speeds, the reversals.
pub(super) fn check_exercise(
    scenario: &Scenario,
    ex: &ExerciseSection,
    model: &PlanarModel,
    parts: &Parts,
) -> Result<()> {
    let angle = "a limb angle from the bed (deg)";
    check_all(
        scenario,
        "exercise",
        &[
            ("theta_min_deg", ex.theta_min_deg, LIMB_ANGLE_DEG, angle),
            ("theta_max_deg", ex.theta_max_deg, LIMB_ANGLE_DEG, angle),
        ],
    )?;
    if ex.theta_min_deg >= ex.theta_max_deg {
        return Err(scenario.error_at(
            "exercise.theta_min_deg",
            format!(
                "exercise.theta_min_deg = {} must be below exercise.theta_max_deg = {}",
                ex.theta_min_deg, ex.theta_max_deg
            ),
        ));
    }
    let (lo, hi) = (ex.theta_min_deg.to_radians(), ex.theta_max_deg.to_radians());
    if let Some([a, b]) = model.joints[parts.limb].limits {
        if lo < a || hi > b {
            return Err(scenario.error_at(
                "exercise.theta_min_deg",
                format!(
                    "the range [{}, {}] deg leaves joint 'limb''s limits [{:.1}, {:.1}] deg of {}",
                    ex.theta_min_deg,
                    ex.theta_max_deg,
                    a.to_degrees(),
                    b.to_degrees(),
                    model.source
                ),
            ));
        }
    }
    let (speed, max) = ("a limb speed (deg/s)", MAX_LIMB_SPEED_DEG_PER_S);
    let period = ex.impulse_period_s;
    let reversal = if period > 0.0 {
        "a reversal's length (s), shorter than exercise.impulse_period_s"
    } else {
        "a reversal's length (s)"
    };
    let longest = if period > 0.0 { period } else { 1e4 };
    check_all(
        scenario,
        "exercise",
        &[
            ("speed_deg_per_s", ex.speed_deg_per_s, 1e-3..max, speed),
            (
                "impulse_period_s",
                period,
                0.0..1e4,
                "a time between reversals (s, 0: none)",
            ),
            (
                "impulse_duration_s",
                ex.impulse_duration_s,
                0.0..longest,
                reversal,
            ),
        ],
    )?;
    for (key, value) in [
        ("impulse_speed_deg_per_s", ex.impulse_speed_deg_per_s),
        ("spasticity_speed_deg_per_s", ex.spasticity_speed_deg_per_s),
    ] {
        if let Some(v) = value {
            check_all(scenario, "exercise", &[(key, v, 0.0..max, speed)])?;
        }
    }
    for (key, value) in [
        ("assist_speed_deg_per_s", ex.assist_speed_deg_per_s),
        (
            "calibration_speed_deg_per_s",
            ex.calibration_speed_deg_per_s,
        ),
    ] {
        if let Some(v) = value {
            check_all(scenario, "exercise", &[(key, v, 1e-3..max, speed)])?;
        }
    }
    check_resistance(scenario, ex)
}

/// `[exercise]`'s resistance: an active-resisted exercise needs a positive spring (and a
/// damper, which may be 0); an active-assisted one has none.
fn check_resistance(scenario: &Scenario, ex: &ExerciseSection) -> Result<()> {
    let keys = [
        (
            "resistance_stiffness_nm_per_rad",
            ex.resistance_stiffness_nm_per_rad,
        ),
        (
            "resistance_damping_nms_per_rad",
            ex.resistance_damping_nms_per_rad,
        ),
    ];
    if ex.active == Active::Assisted {
        if let Some((key, _)) = keys.iter().find(|(_, v)| v.is_some()) {
            return Err(scenario.error_at(
                &format!("exercise.{key}"),
                format!("exercise.{key} is the active-resisted exercise's: set exercise.active = \"resisted\", or leave it out"),
            ));
        }
        return Ok(());
    }
    let what = [
        "the active-resisted state's spring about the passive reference at the limb joint, a positive stiffness (N·m/rad)",
        "its damper at the limb joint, a damping (N·m·s/rad)",
    ];
    let ranges = [1e-6..1e5, 0.0..1e4];
    for (k, (key, value)) in keys.iter().enumerate() {
        let Some(v) = value else {
            return Err(scenario.error_at(
                "exercise.active",
                format!(
                    "exercise.active = \"resisted\" needs exercise.{key}: {}",
                    what[k]
                ),
            ));
        };
        check_all(
            scenario,
            "exercise",
            &[(key, *v, ranges[k].clone(), what[k])],
        )?;
    }
    Ok(())
}

/// Each elevator must be able to make its cable perpendicular somewhere in the range.
pub(super) fn check_reach(
    scenario: &Scenario,
    ex: &ExerciseSection,
    model: &PlanarModel,
    geometry: &Geometry,
    travel: &[[f64; 2]; 2],
) -> Result<()> {
    let (lo, hi) = (ex.theta_min_deg.to_radians(), ex.theta_max_deg.to_radians());
    for i in 0..2 {
        let [a, b] = travel[i];
        let reachable = (0..=100).any(|k| {
            let th = lo + (hi - lo) * k as f64 / 100.0;
            let h = geometry.perpendicular_height(i, th);
            h >= a && h <= b
        });
        if !reachable {
            let (at_lo, at_hi) = (
                geometry.perpendicular_height(i, lo),
                geometry.perpendicular_height(i, hi),
            );
            let (h_lo, h_hi) = (at_hi.min(at_lo), at_hi.max(at_lo));
            return Err(Error::Scenario {
                file: scenario.source.clone(),
                message: format!(
                    "elevator {} (joint 'elevator{}' of {}, travel [{a}, {b}] m) cannot make cable {} perpendicular anywhere in exercise.theta_min_deg..theta_max_deg = {}..{} deg: that needs heights {h_lo:.3}..{h_hi:.3} m",
                    i + 1, i + 1, model.source, i + 1, ex.theta_min_deg, ex.theta_max_deg
                ),
            });
        }
    }
    Ok(())
}

/// `[controller]`: the thresholds, the impedances, the observer, the tension PD, the motors,
/// the force calculator (whose relaxed calibration must sweep the range both ways).
pub(super) fn check_controller(
    scenario: &Scenario,
    c: &ControllerSection,
    ex: &ExerciseSection,
) -> Result<()> {
    // The control period is also the schedule's: a whole number of physics steps.
    let nyquist_hz = 0.5 / c.period_s;
    let (stiffness, damping) = ("a stiffness (N·m/rad)", "a damping (N·m·s/rad)");
    let (filter, tension) = ("a time constant (s)", "a cable tension (N)");
    check_all(
        scenario,
        "controller",
        &[
            ("period_s", c.period_s, 1e-5..1.0, "a control period (s)"),
            (
                "f_aa_n",
                c.f_aa_n,
                0.01..1e3,
                "the assist threshold F_aa, a positive force along the motion (N)",
            ),
            (
                "f_sa_n",
                c.f_sa_n,
                -1e3..-0.01,
                "the spasticity threshold F_sa, a negative force against the motion (N)",
            ),
            (
                "release_fraction",
                c.release_fraction,
                0.0..1.0,
                "a fraction of the threshold",
            ),
            (
                "md_kgm2",
                c.md_kgm2,
                1e-9..1.0,
                "a desired inertia M_d (kg·m²)",
            ),
            (
                "pulley_inertia_kgm2",
                c.pulley_inertia_kgm2,
                1e-9..1.0,
                "an inertia (kg·m²)",
            ),
            (
                "k_high_nm_per_rad",
                c.k_high_nm_per_rad,
                0.0..1e4,
                stiffness,
            ),
            (
                "d_high_nms_per_rad",
                c.d_high_nms_per_rad,
                0.0..1e3,
                damping,
            ),
            ("k_low_nm_per_rad", c.k_low_nm_per_rad, 0.0..1e4, stiffness),
            ("d_low_nms_per_rad", c.d_low_nms_per_rad, 0.0..1e3, damping),
            (
                "observer_cutoff_hz",
                c.observer_cutoff_hz,
                0.01..nyquist_hz,
                "a cut-off frequency below half the control rate (Hz)",
            ),
            ("tension_ref_n", c.tension_ref_n, 0.0..1e3, tension),
            ("tension_kp", c.tension_kp, 0.0..100.0, "a gain ((rad/s)/N)"),
            (
                "tension_kd",
                c.tension_kd,
                0.0..100.0,
                "a gain ((rad/s)/(N/s))",
            ),
            (
                "max_torque_nm",
                c.max_torque_nm,
                1e-3..100.0,
                "a motor torque (N·m)",
            ),
            (
                "calibration_s",
                c.calibration_s,
                0.0..1e5,
                "a time from the start (s)",
            ),
            (
                "table_bin_deg",
                c.table_bin_deg,
                0.01..10.0,
                "a bin of limb angle (deg)",
            ),
            ("force_filter_s", c.force_filter_s, 0.0..10.0, filter),
            (
                "load_cell_filter_s",
                c.load_cell_filter_s,
                0.0..10.0,
                filter,
            ),
        ],
    )?;
    let (lo, hi) = (ex.theta_min_deg.to_radians(), ex.theta_max_deg.to_radians());
    let w = ex.calibration_speed_deg_per_s.unwrap_or(ex.speed_deg_per_s);
    let sweep_s = 2.0 * (hi - lo) / w.to_radians();
    if c.calibration_s < sweep_s {
        return Err(scenario.error_at(
            "controller.calibration_s",
            format!(
                "controller.calibration_s = {} s is shorter than one cycle of the range: {}..{} deg both ways at {} deg/s takes {:.1} s, and the lookup table F_g(theta) needs all of it",
                c.calibration_s, ex.theta_min_deg, ex.theta_max_deg, w, sweep_s
            ),
        ));
    }
    Ok(())
}

/// `[elevators]`: the PD of Eq. (24), the rate limit, the angle filter, the servo.
pub(super) fn check_elevators(
    scenario: &Scenario,
    el: &ElevatorSection,
    schedule: &Schedule,
) -> Result<()> {
    let servo = "a time constant no shorter than physics.dt_s (s)";
    check_all(
        scenario,
        "elevators",
        &[
            ("cp_per_s", el.cp_per_s, 0.01..1e3, "a gain C_p (1/s)"),
            ("cd", el.cd, 0.0..100.0, "a gain C_d (dimensionless)"),
            (
                "rate_max_mps",
                el.rate_max_mps,
                1e-3..10.0,
                "a carriage speed (m/s)",
            ),
            (
                "angle_filter_s",
                el.angle_filter_s,
                0.0..10.0,
                "a time constant (s)",
            ),
            (
                "servo_time_constant_s",
                el.servo_time_constant_s,
                schedule.dt_s..1.0,
                servo,
            ),
        ],
    )
}

/// `[cables]`: EA, damping, the start's tension.
pub(super) fn check_cables(scenario: &Scenario, cab: &CableSection) -> Result<()> {
    check_all(
        scenario,
        "cables",
        &[
            (
                "axial_stiffness_n",
                cab.axial_stiffness_n,
                1.0..1e9,
                "an axial stiffness EA (N)",
            ),
            (
                "damping_ns_per_m",
                cab.damping_ns_per_m,
                0.0..1e5,
                "an axial damping (N·s/m)",
            ),
            (
                "initial_tension_n",
                cab.initial_tension_n,
                0.1..1e3,
                "a cable tension (N)",
            ),
        ],
    )
}

/// `[sensors]`: noise, delay and resolution.
pub(super) fn check_sensors(scenario: &Scenario, sn: &SensorSection) -> Result<()> {
    let resolution = "an encoder resolution (counts per turn)";
    check_all(
        scenario,
        "sensors",
        &[
            (
                "load_cell_noise_n",
                sn.load_cell_noise_n,
                0.0..100.0,
                "a noise level (N)",
            ),
            (
                "inclinometer_noise_deg",
                sn.inclinometer_noise_deg,
                0.0..10.0,
                "a noise level (deg)",
            ),
            (
                "inclinometer_delay_s",
                sn.inclinometer_delay_s,
                0.0..1.0,
                "a delay (s)",
            ),
            (
                "encoder_counts_per_turn",
                sn.encoder_counts_per_turn,
                1.0..1e9,
                resolution,
            ),
            (
                "elevator_resolution_m",
                sn.elevator_resolution_m,
                1e-9..0.01,
                "a resolution (m)",
            ),
        ],
    )
}

/// `[initial]`: the limb's start, within its joint's limits.
pub(super) fn check_initial(
    scenario: &Scenario,
    initial: &InitialSection,
    model: &PlanarModel,
    parts: &Parts,
) -> Result<()> {
    let angle = "a limb angle from the bed (deg)";
    check_all(
        scenario,
        "initial",
        &[("limb_deg", initial.limb_deg, LIMB_ANGLE_DEG, angle)],
    )?;
    let theta0 = initial.limb_deg.to_radians();
    if let Some([a, b]) = model.joints[parts.limb].limits {
        if theta0 < a || theta0 > b {
            return Err(scenario.error_at(
                "initial.limb_deg",
                format!(
                    "initial.limb_deg = {} is outside joint 'limb''s limits [{:.1}, {:.1}] deg of {}",
                    initial.limb_deg,
                    a.to_degrees(),
                    b.to_degrees(),
                    model.source
                ),
            ));
        }
    }
    Ok(())
}

/// `[scripted]`: each push's start, length and force; the driving patient's.
pub(super) fn check_scripted(scenario: &Scenario, scripted: &ScriptedSection) -> Result<()> {
    if let Some(d) = &scripted.drive {
        let end = d.end_s.unwrap_or(1e6);
        check_all(
            scenario,
            "scripted.drive",
            &[
                ("start_s", d.start_s, 0.0..1e6, "a start time (s)"),
                (
                    "end_s",
                    end,
                    d.start_s + 1e-3..1e6 + 1.0,
                    "an end time after scripted.drive.start_s (s)",
                ),
                (
                    "force_n",
                    d.force_n,
                    1e-3..1e3,
                    "a push's magnitude at the splint, positive (N)",
                ),
                ("reaction_s", d.reaction_s, 0.0..10.0, "a time constant (s)"),
            ],
        )?;
    }
    for (k, p) in scripted.push.iter().enumerate() {
        check_all(
            scenario,
            &format!("scripted.push[{k}]"),
            &[
                ("start_s", p.start_s, 0.0..1e6, "a start time (s)"),
                ("duration_s", p.duration_s, 1e-3..1e4, "a push's length (s)"),
                ("force_n", p.force_n, -1e3..1e3, "a force at the splint (N)"),
                (
                    "fall_s",
                    p.fall_s,
                    0.0..p.duration_s + 1e-9,
                    "a time the force falls over, within the push (s)",
                ),
            ],
        )?;
    }
    Ok(())
}

/// `[metrics]`: the dummy's no-force level, the table's period.
pub(super) fn check_metrics(scenario: &Scenario, m: &MetricsSection) -> Result<()> {
    check_all(
        scenario,
        "metrics",
        &[
            (
                "no_force_below_n",
                m.no_force_below_n,
                0.0..100.0,
                "a force (N)",
            ),
            (
                "table_period_s",
                m.table_period_s,
                1e-3..1e5,
                "a time between table rows (s)",
            ),
        ],
    )
}

/// `[step]`: a non-zero step, judged over a window that the run covers.
pub(super) fn check_step(scenario: &Scenario, st: &StepSection) -> Result<()> {
    let duration = scenario.meta.duration_s;
    let crossings = "a rate of sign changes (1/s)";
    check_all(
        scenario,
        "step",
        &[
            (
                "step_rad",
                st.step_rad,
                -10.0..10.0,
                "a step of pulley 1's reference (rad)",
            ),
            ("at_s", st.at_s, 0.0..duration, "a time within the run (s)"),
            (
                "reach_tolerance_rad",
                st.reach_tolerance_rad,
                1e-6..10.0,
                "a tolerance (rad)",
            ),
            (
                "oscillation_crossings_per_s",
                st.oscillation_crossings_per_s,
                1e-3..1e4,
                crossings,
            ),
            (
                "settle_s",
                st.settle_s,
                0.0..duration,
                "a time after the step (s)",
            ),
        ],
    )?;
    if st.step_rad == 0.0 {
        return Err(scenario.error_at(
            "step.step_rad",
            "step.step_rad must be a non-zero angle (rad), got 0",
        ));
    }
    if st.at_s + st.settle_s + FINAL_WINDOW_S > duration {
        return Err(scenario.error_at(
            "step.at_s",
            format!(
                "step.at_s + step.settle_s = {} s must leave the last {FINAL_WINDOW_S} s of the run ({duration} s) to judge the response",
                st.at_s + st.settle_s
            ),
        ));
    }
    Ok(())
}

/// `[model] pulley_radius_m`: two winding radii.
pub(super) fn check_radii(scenario: &Scenario, radius: &[f64; 2]) -> Result<()> {
    for (i, &r) in radius.iter().enumerate() {
        scenario.check_range(
            "model.pulley_radius_m",
            r,
            1e-3..0.1,
            &format!("pulley {}'s effective winding radius (m)", i + 1),
        )?;
    }
    Ok(())
}
