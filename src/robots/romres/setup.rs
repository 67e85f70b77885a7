//! A ROMRES scenario loaded and checked: the model from the URDF, the geometry it implies, the
//! settings of the plant and of the controller.

use super::config::RomresFile;
use super::controller::machine::MachineSettings;
use super::controller::ControllerSettings;
use super::geometry::Geometry;
use super::identify;
use crate::cosim::Schedule;
use crate::error::{Error, Result};
use crate::model::{JointKind, PlanarModel};
use crate::scenario::Scenario;

/// Indices of what the plant and the recorder address in the model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parts {
    /// The limb joint.
    pub limb: usize,
    /// The elevator joints.
    pub elevator: [usize; 2],
    /// The pulley joints.
    pub pulley: [usize; 2],
    /// The splint frame.
    pub splint: usize,
    /// The pulley centre frames.
    pub pulley_centre: [usize; 2],
}

/// A prepared ROMRES scenario.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The file as parsed.
    pub file: RomresFile,
    /// The model.
    pub model: PlanarModel,
    /// What the plant addresses.
    pub parts: Parts,
    /// The geometry the URDF and `[model]` describe.
    pub geometry: Geometry,
    /// Timing.
    pub schedule: Schedule,
    /// Control steps per recorded sample.
    pub control_steps_per_sample: u64,
    /// Mass each elevator drive carries (carriage and pulley), kg.
    pub elevator_mass_kg: [f64; 2],
    /// The elevators' travel from the URDF's limits, m.
    pub travel_m: [[f64; 2]; 2],
    /// The pulley angle offsets of Table B.1's convention (see [`identify::Fit`]), rad.
    pub psi_offset_rad: [f64; 2],
    /// The controller's settings.
    pub controller: ControllerSettings,
}

/// What a joint must be for ROMRES.
fn joint(model: &PlanarModel, name: &str, want: &str) -> Result<usize> {
    let err = |m: String| Error::Urdf {
        file: model.source.clone(),
        message: m,
    };
    let j = model
        .joint_index(name)
        .ok_or_else(|| err(format!("ROMRES needs a joint named '{name}' ({want})")))?;
    let ok = match (want, model.joints[j].kind) {
        ("revolute, axis 0 -1 0", JointKind::Revolute { planar_sign }) => planar_sign > 0.0,
        ("revolute, axis 0 1 0", JointKind::Revolute { planar_sign }) => planar_sign < 0.0,
        ("prismatic, axis 0 0 1", JointKind::Prismatic { axis }) => {
            axis[0].abs() < 1e-9 && (axis[1] - 1.0).abs() < 1e-9
        }
        _ => false,
    };
    if !ok {
        return Err(err(format!("joint '{name}' must be {want}")));
    }
    Ok(j)
}

impl Setup {
    /// Loads and checks a ROMRES scenario.
    pub fn new(scenario: &Scenario) -> Result<Self> {
        let file: RomresFile = scenario.parse()?;
        let bad = |key: &str, m: String| scenario.error_at(key, m);
        let model = scenario.load_urdf("model.urdf", &file.model.urdf)?;
        let c = &file.controller;
        let schedule =
            Schedule::from_scenario(scenario, &file.physics, c.period_s, "controller.period_s")?;
        // The model's shape.
        let limb = joint(&model, "limb", "revolute, axis 0 -1 0")?;
        let elevator = [
            joint(&model, "elevator1", "prismatic, axis 0 0 1")?,
            joint(&model, "elevator2", "prismatic, axis 0 0 1")?,
        ];
        // ψ₁ turns clockwise, winding cable 1 in; ψ₂ counter-clockwise, paying cable 2 out
        // (both cables leave their pulleys counter-clockwise): both grow as the limb flexes,
        // as in Table B.1.
        let pulley = [
            joint(&model, "pulley1", "revolute, axis 0 1 0")?,
            joint(&model, "pulley2", "revolute, axis 0 -1 0")?,
        ];
        let frame = |name: &str| -> Result<usize> {
            model.frame_index(name).ok_or_else(|| Error::Urdf {
                file: model.source.clone(),
                message: format!(
                    "ROMRES needs a frame (a massless link on a fixed joint) named '{name}'"
                ),
            })
        };
        let splint = frame("splint")?;
        let pulley_centre = [frame("pulley1_centre")?, frame("pulley2_centre")?];
        let urdf_err = |m: String| Error::Urdf {
            file: model.source.clone(),
            message: m,
        };
        if model.joints[limb].parent != 0 || elevator.iter().any(|&e| model.joints[e].parent != 0) {
            return Err(urdf_err(
                "the limb and both elevators must hang from the root link (the bed)".into(),
            ));
        }
        for i in 0..2 {
            if model.joints[pulley[i]].parent != model.joints[elevator[i]].child {
                return Err(urdf_err(format!(
                    "joint 'pulley{}' must sit on the carriage of 'elevator{}'",
                    i + 1,
                    i + 1
                )));
            }
            if model.frames[pulley_centre[i]].link != model.joints[pulley[i]].child {
                return Err(urdf_err(format!(
                    "frame 'pulley{}_centre' must be on the pulley",
                    i + 1
                )));
            }
        }
        let s = model.frames[splint].point_in_link;
        if model.frames[splint].link != model.joints[limb].child || s[1].abs() > 1e-9 || s[0] <= 0.0
        {
            return Err(urdf_err(
                "frame 'splint' must be on the limb, along its x axis (xyz = \"L 0 0\")".into(),
            ));
        }
        let origin = |j: usize| model.joints[j].parent_from_joint.translation;
        let (o1, o2) = (origin(elevator[0]), origin(elevator[1]));
        if origin(limb) != [0.0, 0.0] {
            return Err(urdf_err("joint 'limb' must be at the origin".into()));
        }
        let radius = file.model.pulley_radius_m;
        if radius
            .iter()
            .any(|r| !r.is_finite() || *r <= 0.0 || *r > 0.1)
        {
            return Err(bad(
                "model.pulley_radius_m",
                format!("model.pulley_radius_m must be two radii in (0, 0.1] m, got {radius:?}"),
            ));
        }
        let geometry = Geometry {
            limb_length_m: s[0],
            pulley_spacing_m: o2[0] - o1[0],
            z_m: o2[0],
            zero_above_joint_m: [o1[1], o2[1]],
            pulley_radius_m: radius,
        };
        let mut travel = [[0.0; 2]; 2];
        for i in 0..2 {
            travel[i] = model.joints[elevator[i]].limits.ok_or_else(|| {
                urdf_err(format!(
                    "joint 'elevator{}' needs a <limit>: the elevator's travel",
                    i + 1
                ))
            })?;
        }
        let mass = |i: usize| {
            model.links[model.joints[elevator[i]].child].mass_kg
                + model.links[model.joints[pulley[i]].child].mass_kg
        };
        // The exercise.
        let ex = &file.exercise;
        let (lo, hi) = (ex.theta_min_deg.to_radians(), ex.theta_max_deg.to_radians());
        if !(lo.is_finite() && hi.is_finite()) || lo >= hi {
            return Err(bad(
                "exercise.theta_min_deg",
                format!(
                    "exercise.theta_min_deg = {} must be below exercise.theta_max_deg = {}",
                    ex.theta_min_deg, ex.theta_max_deg
                ),
            ));
        }
        if let Some([a, b]) = model.joints[limb].limits {
            if lo < a || hi > b {
                return Err(bad(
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
        let w = ex.speed_deg_per_s.to_radians();
        scenario.check_range(
            "exercise.speed_deg_per_s",
            ex.speed_deg_per_s,
            1e-3..90.0,
            "a speed",
        )?;
        // Each elevator must be able to make its cable perpendicular somewhere in the range.
        for i in 0..2 {
            let [a, b] = travel[i];
            let reachable = (0..=100).any(|k| {
                let th = lo + (hi - lo) * k as f64 / 100.0;
                let h = geometry.perpendicular_height(i, th);
                h >= a && h <= b
            });
            if !reachable {
                let (h_lo, h_hi) = (
                    geometry
                        .perpendicular_height(i, hi)
                        .min(geometry.perpendicular_height(i, lo)),
                    geometry
                        .perpendicular_height(i, hi)
                        .max(geometry.perpendicular_height(i, lo)),
                );
                return Err(Error::Scenario {
                    file: scenario.source.clone(),
                    message: format!(
                        "elevator {} (joint 'elevator{}' of {}, travel [{a}, {b}] m) cannot make cable {} perpendicular anywhere in exercise.theta_min_deg..theta_max_deg = {}..{} deg: that needs heights {h_lo:.3}..{h_hi:.3} m",
                        i + 1, i + 1, model.source, i + 1, ex.theta_min_deg, ex.theta_max_deg
                    ),
                });
            }
        }
        if !(c.f_aa_n.is_finite() && c.f_aa_n > 0.0) {
            return Err(bad(
                "controller.f_aa_n",
                format!(
                    "controller.f_aa_n, the assist threshold, must be positive (F_aa > 0), got {}",
                    c.f_aa_n
                ),
            ));
        }
        if !(c.f_sa_n.is_finite() && c.f_sa_n < 0.0) {
            return Err(bad(
                "controller.f_sa_n",
                format!("controller.f_sa_n, the spasticity threshold, must be negative (F_sa < 0), got {}", c.f_sa_n),
            ));
        }
        for (key, v) in [
            ("md_kgm2", c.md_kgm2),
            ("pulley_inertia_kgm2", c.pulley_inertia_kgm2),
            ("observer_cutoff_hz", c.observer_cutoff_hz),
            ("max_torque_nm", c.max_torque_nm),
            ("table_bin_deg", c.table_bin_deg),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(
                    &format!("controller.{key}"),
                    format!("controller.{key} must be positive, got {v}"),
                ));
            }
        }
        for (key, v) in [
            ("k_high_nm_per_rad", c.k_high_nm_per_rad),
            ("d_high_nms_per_rad", c.d_high_nms_per_rad),
            ("k_low_nm_per_rad", c.k_low_nm_per_rad),
            ("d_low_nms_per_rad", c.d_low_nms_per_rad),
            ("tension_ref_n", c.tension_ref_n),
            ("tension_kp", c.tension_kp),
            ("tension_kd", c.tension_kd),
            ("force_filter_s", c.force_filter_s),
            ("load_cell_filter_s", c.load_cell_filter_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(
                    &format!("controller.{key}"),
                    format!("controller.{key} must be >= 0, got {v}"),
                ));
            }
        }
        scenario.check_range(
            "controller.release_fraction",
            c.release_fraction,
            0.0..1.0,
            "a fraction",
        )?;
        // The calibration must sweep the range both ways.
        let sweep_s = 2.0 * (hi - lo) / w;
        if !(c.calibration_s.is_finite() && c.calibration_s >= sweep_s) {
            return Err(bad(
                "controller.calibration_s",
                format!(
                    "controller.calibration_s = {} s is shorter than one cycle of the range: {}..{} deg both ways at {} deg/s takes {:.1} s, and the lookup table F_g(theta) needs all of it",
                    c.calibration_s, ex.theta_min_deg, ex.theta_max_deg, ex.speed_deg_per_s, sweep_s
                ),
            ));
        }
        let el = &file.elevators;
        for (key, v) in [
            ("cp_per_s", el.cp_per_s),
            ("rate_max_mps", el.rate_max_mps),
            ("servo_time_constant_s", el.servo_time_constant_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(
                    &format!("elevators.{key}"),
                    format!("elevators.{key} must be positive, got {v}"),
                ));
            }
        }
        if !(el.cd.is_finite()
            && el.cd >= 0.0
            && el.angle_filter_s.is_finite()
            && el.angle_filter_s >= 0.0)
        {
            return Err(bad(
                "elevators.cd",
                "elevators.cd and elevators.angle_filter_s must be >= 0".into(),
            ));
        }
        if el.servo_time_constant_s < schedule.dt_s {
            return Err(bad(
                "elevators.servo_time_constant_s",
                format!(
                    "elevators.servo_time_constant_s must be at least physics.dt_s = {} s",
                    schedule.dt_s
                ),
            ));
        }
        let cab = &file.cables;
        for (key, v) in [
            ("axial_stiffness_n", cab.axial_stiffness_n),
            ("initial_tension_n", cab.initial_tension_n),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(
                    &format!("cables.{key}"),
                    format!("cables.{key} must be positive, got {v}"),
                ));
            }
        }
        if !(cab.damping_ns_per_m.is_finite() && cab.damping_ns_per_m >= 0.0) {
            return Err(bad(
                "cables.damping_ns_per_m",
                "cables.damping_ns_per_m must be >= 0".into(),
            ));
        }
        let sn = &file.sensors;
        for (key, v) in [
            ("load_cell_noise_n", sn.load_cell_noise_n),
            ("inclinometer_noise_deg", sn.inclinometer_noise_deg),
            ("inclinometer_delay_s", sn.inclinometer_delay_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(
                    &format!("sensors.{key}"),
                    format!("sensors.{key} must be >= 0, got {v}"),
                ));
            }
        }
        if !(sn.encoder_counts_per_turn >= 1.0 && sn.elevator_resolution_m > 0.0) {
            return Err(bad(
                "sensors.encoder_counts_per_turn",
                "sensors: encoder_counts_per_turn >= 1 and elevator_resolution_m > 0".into(),
            ));
        }
        let theta0 = file.initial.limb_deg.to_radians();
        if let Some([a, b]) = model.joints[limb].limits {
            if theta0 < a || theta0 > b {
                return Err(bad(
                    "initial.limb_deg",
                    format!(
                        "initial.limb_deg = {} is outside joint 'limb''s limits",
                        file.initial.limb_deg
                    ),
                ));
            }
        }
        for (k, p) in file.patient.push.iter().enumerate() {
            if !(p.start_s.is_finite()
                && p.start_s >= 0.0
                && p.duration_s.is_finite()
                && p.duration_s > 0.0
                && p.force_n.is_finite())
            {
                return Err(bad(&format!("patient.push[{k}].start_s"), format!("patient.push[{k}]: start_s >= 0, duration_s > 0 and a finite force_n, got {p:?}")));
            }
        }
        let rec = &file.record;
        let per_sample = rec.sample_period_s / c.period_s;
        if !(per_sample.is_finite()
            && per_sample >= 1.0 - 1e-9
            && (per_sample - per_sample.round()).abs() < 1e-6)
        {
            return Err(bad(
                "record.sample_period_s",
                format!("record.sample_period_s = {} must be a whole multiple of controller.period_s = {}", rec.sample_period_s, c.period_s),
            ));
        }
        if let Some(st) = &file.step {
            if !(st.step_rad.is_finite() && st.step_rad != 0.0) {
                return Err(bad(
                    "step.step_rad",
                    format!(
                        "step.step_rad must be a non-zero angle, got {}",
                        st.step_rad
                    ),
                ));
            }
            if !(st.at_s >= 0.0 && st.at_s + st.settle_s + 0.5 <= scenario.meta.duration_s) {
                return Err(bad("step.at_s", format!("step.at_s + step.settle_s must leave the last 0.5 s of the run ({} s) to judge the response", scenario.meta.duration_s)));
            }
            if !(st.reach_tolerance_rad > 0.0
                && st.oscillation_crossings_per_s > 0.0
                && st.settle_s >= 0.0)
            {
                return Err(bad("step.reach_tolerance_rad", "step: reach_tolerance_rad and oscillation_crossings_per_s must be positive, settle_s >= 0".into()));
            }
        }
        let fit = identify::fit();
        let machine = MachineSettings {
            theta_min: lo,
            theta_max: hi,
            f_aa_n: c.f_aa_n,
            f_sa_n: c.f_sa_n,
            speed_radps: w,
            impulse_period_s: ex.impulse_period_s.max(0.0),
            impulse_duration_s: ex.impulse_duration_s,
            impulse_speed_radps: ex
                .impulse_speed_deg_per_s
                .unwrap_or(ex.speed_deg_per_s)
                .to_radians(),
            spasticity_speed_radps: ex
                .spasticity_speed_deg_per_s
                .unwrap_or(ex.speed_deg_per_s)
                .to_radians(),
            release: c.release_fraction,
            range_tolerance: 2f64.to_radians(),
        };
        let controller = ControllerSettings {
            period_s: c.period_s,
            geometry,
            machine,
            md: c.md_kgm2,
            inertia_kgm2: c.pulley_inertia_kgm2,
            high: [c.k_high_nm_per_rad, c.d_high_nms_per_rad],
            low: [c.k_low_nm_per_rad, c.d_low_nms_per_rad],
            observer: c.disturbance_observer,
            observer_cutoff_hz: c.observer_cutoff_hz,
            tension_ref_n: c.tension_ref_n,
            tension_pd: [c.tension_kp, c.tension_kd],
            elevator_pd: [el.cp_per_s, el.cd],
            travel_m: travel,
            elevator_rate_max_mps: el.rate_max_mps,
            elevator_angle_filter_s: el.angle_filter_s,
            max_torque_nm: c.max_torque_nm,
            calibration_until_s: c.calibration_s,
            table_bin_rad: c.table_bin_deg.to_radians(),
            force_filter_s: c.force_filter_s,
            load_cell_filter_s: c.load_cell_filter_s,
            step: file.step.as_ref().map(|st| [st.step_rad, st.at_s]),
        };
        Ok(Self {
            control_steps_per_sample: per_sample.round() as u64,
            schedule: Schedule {
                control_steps_per_sample: per_sample.round() as u64,
                ..schedule
            },
            parts: Parts {
                limb,
                elevator,
                pulley,
                splint,
                pulley_centre,
            },
            elevator_mass_kg: [mass(0), mass(1)],
            travel_m: travel,
            psi_offset_rad: fit.psi_offset_rad,
            geometry,
            controller,
            model,
            file,
        })
    }

    /// The initial joint state: the limb at `[initial] limb_deg`, each elevator at the height
    /// that makes its cable perpendicular (within its travel), each pulley at Table B.1's angle
    /// for that geometry.
    pub fn initial_state(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.model.ndofs();
        let mut q = vec![0.0; n];
        let theta = self.file.initial.limb_deg.to_radians();
        let p = &self.parts;
        q[p.limb] = theta;
        for i in 0..2 {
            let [lo, hi] = self.travel_m[i];
            let h = self.geometry.perpendicular_height(i, theta).clamp(lo, hi);
            q[p.elevator[i]] = h;
            let l = self.geometry.cable_length(i, theta, h);
            let r = self.geometry.pulley_radius_m[i];
            q[p.pulley[i]] = if i == 0 {
                self.psi_offset_rad[0] - l / r
            } else {
                l / r - self.psi_offset_rad[1]
            };
        }
        (q, vec![0.0; n])
    }
}
