//! A stretch-test scenario loaded and checked: the subject's limb and its URDF, the patient,
//! the profile and the run's settings.

use super::config::{Posture, StretchTestFile};
use super::controller::{ControllerSettings, LimbModel};
use super::protocol::{ProfileSettings, Protocol};
use crate::cosim::{tracking, Schedule};
use crate::error::Result;
use crate::human::anthropometry::{HEIGHT_RANGE_M, MASS_RANGE_KG};
use crate::human::limb::{Limb, LimbJoint, UrdfNames};
use crate::human::patient::config::MuscleGroup;
use crate::human::patient::{reflex, PatientModel, Subject};
use crate::model::PlanarModel;
use crate::scenario::Scenario;

/// How far the URDF's joint limits lie beyond the normal range, rad (the passes stay inside
/// the range; the limits never act).
pub const LIMIT_MARGIN_RAD: f64 = 0.5;

/// The names of the limb's URDF.
pub const URDF_NAMES: UrdfNames<'static> = UrdfNames {
    robot: "stretch_test_limb",
    base: "rig",
    joint: "joint",
    link: "limb",
    splint: "splint",
};

/// A stretch-test scenario, loaded and checked.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The scenario file as parsed.
    pub file: StretchTestFile,
    /// The joint the test moves.
    pub joint: LimbJoint,
    /// The subject's limb on it.
    pub limb: Limb,
    /// The limb's URDF, as the engine loads it.
    pub urdf: String,
    /// The planar model from it.
    pub model: PlanarModel,
    /// The patient (`None`: a bare limb, nothing resists).
    pub patient: Option<PatientModel>,
    /// The group the passes stretch.
    pub group: MuscleGroup,
    /// The joint's normal range, deg.
    pub range_deg: [f64; 2],
    /// The stretch profile.
    pub protocol: Protocol,
    /// Timing of the run.
    pub schedule: Schedule,
    /// The controller's model of the limb (and the gravity the engine applies).
    pub limb_model: LimbModel,
}

impl Setup {
    /// Builds the limb and checks every setting.
    pub fn new(scenario: &Scenario) -> Result<Self> {
        let file: StretchTestFile = scenario.parse()?;
        let joint = LimbJoint::parse(&file.limb.joint).ok_or_else(|| {
            scenario.error_at(
                "limb.joint",
                format!(
                    "limb.joint = \"{}\": expected one of {}",
                    file.limb.joint,
                    LimbJoint::ALL.map(|j| j.name()).join(", ")
                ),
            )
        })?;
        let (limb, subject) = subject_limb(scenario, &file, joint)?;
        let range_deg = crate::human::rom::normal(joint.name())?.deg;
        let limits = [
            range_deg[0].to_radians() - LIMIT_MARGIN_RAD,
            range_deg[1].to_radians() + LIMIT_MARGIN_RAD,
        ];
        let urdf = limb.urdf(&URDF_NAMES, limb.splint_segment_m, limits, 0.0);
        let model = crate::model::urdf::load_str(&urdf, "stretch_test_limb.urdf")?;
        let patient =
            PatientModel::resolve(scenario, &file.patient, "stretch test", &[joint], subject)?;
        let c = &file.controller;
        let schedule =
            Schedule::from_scenario(scenario, &file.physics, c.period_s, "controller.period_s")?
                .sampled_every(
                    scenario,
                    "record.sample_period_s",
                    file.record.sample_period_s,
                )?;
        check_controller(scenario, &file)?;
        let group = file.stretch.muscles.unwrap_or_else(|| {
            patient
                .as_ref()
                .and_then(|p| p.joints[0].reflex.as_ref())
                .map_or(reflex::default_group(joint), |r| {
                    if r.sigma > 0.0 {
                        MuscleGroup::Extensors
                    } else {
                        MuscleGroup::Flexors
                    }
                })
        });
        let protocol = protocol(scenario, &file, range_deg, group)?;
        check_rest(scenario, &file, &protocol)?;
        let gravity_mps2 = match file.rig.posture {
            Posture::Horizontal => 0.0,
            Posture::Vertical => file.physics.gravity_mps2,
        };
        let limb_model = LimbModel {
            inertia_kgm2: limb.inertia_about_joint_kgm2(),
            mass_kg: limb.mass_kg,
            com_m: limb.com_m,
            gravity_mps2,
        };
        Ok(Self {
            file,
            joint,
            limb,
            urdf,
            model,
            patient,
            group,
            range_deg,
            protocol,
            schedule,
            limb_model,
        })
    }

    /// The controller's settings.
    pub fn controller_settings(&self) -> ControllerSettings {
        let c = &self.file.controller;
        ControllerSettings {
            period_s: c.period_s,
            omega_radps: 2.0 * std::f64::consts::PI * c.bandwidth_hz,
            damping_ratio: c.damping_ratio,
            filter_cutoff_hz: self.file.measurement.filter_cutoff_hz,
        }
    }

    /// The engine's settings: the scenario's physics with the posture's gravity.
    pub fn physics_settings(&self) -> crate::physics::PhysicsSettings {
        let mut s = self.file.physics.settings();
        s.gravity_mps2 = [0.0, -self.limb_model.gravity_mps2];
        s
    }

    /// The stretched group in words (`flexors`).
    pub fn group_name(&self) -> &'static str {
        match self.group {
            MuscleGroup::Flexors => "flexors",
            MuscleGroup::Extensors => "extensors",
        }
    }

    /// The filter's delay: how late the readings are, s.
    pub fn reading_delay_s(&self) -> f64 {
        super::controller::Butterworth::delay_s(self.file.measurement.filter_cutoff_hz)
    }
}

/// The subject checked, and the limb the joint moves.
fn subject_limb(
    scenario: &Scenario,
    file: &StretchTestFile,
    joint: LimbJoint,
) -> Result<(Limb, Subject)> {
    let s = &file.subject;
    scenario.check_all(
        "subject",
        &[
            (
                "mass_kg",
                s.mass_kg,
                MASS_RANGE_KG.0..MASS_RANGE_KG.1 + 1e-9,
                "a body mass within the anthropometric tables' adult range (kg)",
            ),
            (
                "height_m",
                s.height_m,
                HEIGHT_RANGE_M.0..HEIGHT_RANGE_M.1 + 1e-9,
                "a stature within the anthropometric tables' adult range (m)",
            ),
        ],
    )?;
    scenario.check_range(
        "limb.held_deg",
        file.limb.held_deg,
        0.0..150.0,
        "a flexion of the held joint (deg)",
    )?;
    let limb = Limb::of_subject(joint, s.sex, s.mass_kg, s.height_m, file.limb.held_deg)?;
    Ok((
        limb,
        Subject {
            mass_kg: s.mass_kg,
            height_m: s.height_m,
            sex: s.sex,
        },
    ))
}

/// `[controller]`, `[motor]`, `[sensors]`, `[measurement]`, `[metrics]` and `[plot]`.
fn check_controller(scenario: &Scenario, file: &StretchTestFile) -> Result<()> {
    let c = &file.controller;
    // The discrete loop stays well damped while ω T < 0.5.
    let top_hz = 0.5 / (2.0 * std::f64::consts::PI * c.period_s);
    scenario.check_all(
        "controller",
        &[
            (
                "bandwidth_hz",
                c.bandwidth_hz,
                1e-2..top_hz,
                "a natural frequency below 0.5/(2π controller.period_s) (Hz)",
            ),
            (
                "damping_ratio",
                c.damping_ratio,
                0.1..5.0,
                "a damping ratio",
            ),
        ],
    )?;
    scenario.check_range(
        "motor.max_torque_nm",
        file.motor.max_torque_nm,
        1e-3..1e4,
        "a positive torque (N·m)",
    )?;
    scenario.check_range(
        "sensors.angle_noise_rad",
        file.sensors.angle_noise_rad,
        0.0..0.1,
        "a noise level (standard deviation, rad)",
    )?;
    scenario.check_range(
        "measurement.filter_cutoff_hz",
        file.measurement.filter_cutoff_hz,
        0.1..0.45 / c.period_s,
        "a cut-off below the control rate's Nyquist frequency (Hz)",
    )?;
    let m = &file.metrics;
    scenario.check_range(
        "metrics.catch_threshold_nm",
        m.catch_threshold_nm,
        1e-6..1e3,
        "a positive torque (N·m)",
    )?;
    tracking::check_window(
        scenario,
        "metrics.steady_state_from_s",
        m.steady_state_from_s,
        scenario.meta.duration_s,
    )?;
    scenario.check_range(
        "record.curve_step_deg",
        file.record.curve_step_deg,
        0.1..45.0,
        "an angle step (deg)",
    )
}

/// `[stretch]`: the speeds and the range, as the profile.
fn protocol(
    scenario: &Scenario,
    file: &StretchTestFile,
    range_deg: [f64; 2],
    group: MuscleGroup,
) -> Result<Protocol> {
    let s = &file.stretch;
    if s.speeds_deg_per_s.len() < 2 {
        return Err(scenario.error_at(
            "stretch.speeds_deg_per_s",
            format!(
                "stretch.speeds_deg_per_s needs at least two speeds (the slowest and the fastest are compared), got {}",
                s.speeds_deg_per_s.len()
            ),
        ));
    }
    for (i, &v) in s.speeds_deg_per_s.iter().enumerate() {
        scenario.check_range(
            &format!("stretch.speeds_deg_per_s[{i}]"),
            v,
            1e-2..2000.0,
            "a speed (deg/s)",
        )?;
        if i > 0 && v <= s.speeds_deg_per_s[i - 1] {
            return Err(scenario.error_at(
                "stretch.speeds_deg_per_s",
                format!(
                    "stretch.speeds_deg_per_s must increase (V1 slowest, the last fastest), got {:?}",
                    s.speeds_deg_per_s
                ),
            ));
        }
    }
    scenario.check_all(
        "stretch",
        &[
            (
                "return_speed_deg_per_s",
                s.return_speed_deg_per_s,
                1e-2..2000.0,
                "a speed (deg/s)",
            ),
            ("rest_s", s.rest_s, 0.0..600.0, "a duration (s)"),
            ("ramp_s", s.ramp_s, 1e-3..1.0, "a duration (s)"),
        ],
    )?;
    // The group is shortest at the end of the range its joint motion shortens it towards.
    let (short, long) = match group {
        MuscleGroup::Flexors => (range_deg[1], range_deg[0]),
        MuscleGroup::Extensors => (range_deg[0], range_deg[1]),
    };
    let inside = range_deg[0]..range_deg[1] + 1e-9;
    let what = "an angle within the joint's normal range (deg)";
    let from = s.from_deg.unwrap_or(short);
    let to = s.to_deg.unwrap_or(long);
    scenario.check_range("stretch.from_deg", from, inside.clone(), what)?;
    scenario.check_range("stretch.to_deg", to, inside, what)?;
    if (to - from) * (long - short) <= 0.0 {
        return Err(scenario.error_at(
            "stretch.to_deg",
            format!(
                "stretch.from_deg = {from} to stretch.to_deg = {to} must lengthen the {group:?} (from {short} towards {long} deg)"
            )
            .to_lowercase(),
        ));
    }
    let speeds: Vec<f64> = s.speeds_deg_per_s.iter().map(|v| v.to_radians()).collect();
    let fastest = speeds.iter().copied().fold(0.0, f64::max);
    let distance = (to - from).abs().to_radians();
    if fastest.max(s.return_speed_deg_per_s.to_radians()) * s.ramp_s > distance {
        return Err(scenario.error_at(
            "stretch.ramp_s",
            format!(
                "stretch.ramp_s = {} s: the fastest move's two ramps would cover more than the {} deg of the pass",
                s.ramp_s,
                (to - from).abs()
            ),
        ));
    }
    Ok(Protocol::new(&ProfileSettings {
        from_rad: from.to_radians(),
        to_rad: to.to_radians(),
        speeds_radps: &speeds,
        return_radps: s.return_speed_deg_per_s.to_radians(),
        rest_s: s.rest_s,
        ramp_s: s.ramp_s,
    }))
}

/// The run must hold the whole protocol.
fn check_rest(scenario: &Scenario, file: &StretchTestFile, protocol: &Protocol) -> Result<()> {
    let need = protocol.duration_s();
    if file.scenario.duration_s + 1e-9 < need {
        return Err(scenario.error_at(
            "scenario.duration_s",
            format!(
                "scenario.duration_s = {} s is shorter than the stretch protocol ({} s: {} passes, their returns and rests)",
                file.scenario.duration_s,
                crate::metrics::fmt(need),
                protocol.speeds_radps.len()
            ),
        ));
    }
    Ok(())
}
