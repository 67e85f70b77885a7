//! What a ROMRES recording shows: the limb on the bed, the elevators moving on their rails, the
//! pulleys and the two cables coloured by tension; and over time the limb angle against its
//! range, the pulleys and the elevators against their references, the load cells, the
//! patient's force estimated against the force applied, the motor torques and the observer's
//! estimate, the state machine's state (each transition is also a text event) and the cables'
//! strain; in an active-resisted exercise, the resistance commanded and delivered.
//!
//! A `[limb]` exercise draws the subject's limb as its outline (joints, toes), the fixed
//! segment it turns on and the bed or seat under it; where the posture turns the rig's frame
//! over (seated), the picture is turned back, so that the world's up is up.

use super::config::Active;
use super::config::NAME;
use super::controller::Command;
use super::setup::limb::LimbSetup;
use super::setup::Setup;
use crate::human::patient::JointTorques;
use crate::physics::force::CableState;
use crate::trace::style::{self, rgb};
use crate::trace::{GeometryKind, Layout, SeriesId, StaticStrips, Trace, TrackId};

/// Pulleys are drawn at this many times their radius, to be seen beside 2.5 m of rig.
pub(super) const PULLEY_DRAW_SCALE: f32 = 4.0;

/// One recorded instant.
pub(super) struct Sample<'a> {
    pub t: f64,
    pub step: i64,
    pub theta: f64,
    pub theta_measured: f64,
    pub psi: [f64; 2],
    pub elevator: [f64; 2],
    pub load_cell_n: [f64; 2],
    pub applied_force_n: f64,
    pub cmd: &'a Command,
    pub cables: [CableState; 2],
    pub pulley_centre: [[f64; 2]; 2],
    pub splint: [f64; 2],
    pub strain: [f64; 2],
    /// The resistance commanded and delivered, low-passed (an active-resisted exercise).
    pub resistance_nm: Option<[f64; 2]>,
    /// The patient layer's torques at the joint (a `[patient]`).
    pub body: Option<JointTorques>,
    /// The torques the pulley motors applied over the last physics step, N·m: the command
    /// as the faults and the supervisor's brakes left it.
    pub applied_nm: [f64; 2],
}

/// The series and tracks, declared.
pub(super) struct Recorder {
    limb: [SeriesId; 4],
    pulley: [SeriesId; 4],
    elevator: [SeriesId; 4],
    load: [SeriesId; 3],
    force: [SeriesId; 4],
    torque: [SeriesId; 4],
    state: SeriesId,
    strain: [SeriesId; 2],
    /// In a step test: pulley 1 and its reference from where it started, and the target's
    /// tolerance band (rad).
    step: Option<[SeriesId; 4]>,
    /// In an active-resisted exercise: the resistance commanded and delivered (N·m).
    resistance: Option<[SeriesId; 2]>,
    /// With a `[patient]`: its reflex, tissue and whole torque at the joint (N·m).
    body: Option<[SeriesId; 3]>,
    /// With faults or a supervisor: the motors' torques as applied (N·m), beside the command.
    applied: Option<[SeriesId; 2]>,
    limb_track: TrackId,
    joints: TrackId,
    pulleys: TrackId,
    cables: TrackId,
    f_max: f64,
    /// The written limb's outline in its body frame (absent: the joint to the splint).
    outline: Option<Vec<[f64; 2]>>,
    /// −1 where the rig's frame is the world turned over (its y down), else +1.
    up: f64,
}

impl Recorder {
    pub(super) fn declare(setup: &Setup) -> (Self, Trace) {
        let mut t = Trace::default();
        let (b, o, g, r) = (style::BLUE, style::ORANGE, style::GREEN, style::RED);
        let limb = [
            t.add_plot_series("limb_deg", "deg", "limb", "actual", b),
            t.add_plot_series("limb_deg", "deg", "limb", "measured", style::light(0)),
            t.add_plot_series("limb_deg", "deg", "theta_min", "", style::GREY),
            t.add_plot_series("limb_deg", "deg", "theta_max", "", style::DARK_GREY),
        ];
        let pulley = [
            t.add_plot_series("pulley_rad", "rad", "pulley1", "actual", b),
            t.add_plot_series("pulley_rad", "rad", "pulley1", "reference", style::light(0)),
            t.add_plot_series("pulley_rad", "rad", "pulley2", "actual", o),
            t.add_plot_series("pulley_rad", "rad", "pulley2", "reference", style::light(1)),
        ];
        let elevator = [
            t.add_plot_series("elevator_mm", "mm", "elevator1", "actual", b),
            t.add_plot_series(
                "elevator_mm",
                "mm",
                "elevator1",
                "reference",
                style::light(0),
            ),
            t.add_plot_series("elevator_mm", "mm", "elevator2", "actual", o),
            t.add_plot_series(
                "elevator_mm",
                "mm",
                "elevator2",
                "reference",
                style::light(1),
            ),
        ];
        let load = [
            t.add_plot_series("load_cell_n", "n", "load_cell1", "", b),
            t.add_plot_series("load_cell_n", "n", "load_cell2", "", o),
            t.add_plot_series("load_cell_n", "n", "tension", "reference", style::GREY),
        ];
        let force = [
            t.add_plot_series("force_n", "n", "patient", "estimated", b),
            t.add_plot_series("force_n", "n", "patient", "applied", r),
            t.add_plot_series("force_n", "n", "F_aa", "", g),
            t.add_plot_series("force_n", "n", "F_sa", "", style::PURPLE),
        ];
        let torque = [
            t.add_plot_series("torque_nm", "nm", "motor1", "", b),
            t.add_plot_series("torque_nm", "nm", "motor2", "", o),
            t.add_plot_series("torque_nm", "nm", "observer1", "", style::light(0)),
            t.add_plot_series("torque_nm", "nm", "observer2", "", style::light(1)),
        ];
        let state = t.add_plot_series("state", "number", "state", "", style::PURPLE);
        let strain = [
            t.add_plot_series("strain_pct", "pct", "cable1", "strain", b),
            t.add_plot_series("strain_pct", "pct", "cable2", "strain", o),
        ];
        let (step, resistance, body, applied) = optional_series(&mut t, setup);
        let outline = setup.limb.as_ref().map(|l| l.limb.outline());
        let up = match &setup.limb {
            Some(l) if l.posture.gravity_up => -1.0,
            _ => 1.0,
        };
        let limb_track = t.add_track(
            &format!("{NAME}/body/limb"),
            GeometryKind::Strip { strips: 1 },
            outline.as_ref().map_or(2, Vec::len),
            &[rgb(60, 60, 200)],
            &[0.03],
        );
        let joints = t.add_track(
            &format!("{NAME}/body/joints"),
            GeometryKind::Points,
            2,
            &[style::INK, rgb(230, 200, 40)],
            &[0.025, 0.02],
        );
        let radii: Vec<f32> = setup
            .geometry
            .pulley_radius_m
            .iter()
            .map(|&r| PULLEY_DRAW_SCALE * r as f32)
            .collect();
        let pulleys = t.add_track(
            &format!("{NAME}/body/pulleys"),
            GeometryKind::Points,
            2,
            &[rgb(90, 90, 90)],
            &radii,
        );
        let cables = t.add_track(
            &format!("{NAME}/cables"),
            GeometryKind::Strip { strips: 2 },
            4,
            &[style::GREY],
            &[0.005],
        );
        static_geometry(&mut t, setup, up);
        t.layout = Some(layout(step.is_some(), resistance.is_some(), body.is_some()));
        let f_max = 2.0 * setup.file.controller.tension_ref_n;
        (
            Self {
                limb,
                pulley,
                elevator,
                load,
                force,
                torque,
                state,
                strain,
                step,
                resistance,
                body,
                applied,
                limb_track,
                joints,
                pulleys,
                cables,
                f_max,
                outline,
                up,
            },
            t,
        )
    }

    pub(super) fn sample(&self, t: &mut Trace, setup: &Setup, s: Sample) {
        let c = s.cmd;
        t.begin_sample(s.t, s.step);
        let ex = &setup.file.exercise;
        for (id, v) in self.limb.iter().zip([
            s.theta.to_degrees(),
            s.theta_measured.to_degrees(),
            ex.theta_min_deg,
            ex.theta_max_deg,
        ]) {
            t.push(*id, v);
        }
        for i in 0..2 {
            t.push(self.pulley[2 * i], s.psi[i]);
            t.push(self.pulley[2 * i + 1], c.pulley_ref_rad[i]);
            t.push(self.elevator[2 * i], 1000.0 * s.elevator[i]);
            t.push(self.elevator[2 * i + 1], 1000.0 * c.elevator_ref_m[i]);
            t.push(self.load[i], s.load_cell_n[i]);
            t.push(self.torque[i], c.pulley_torque_nm[i]);
            t.push(self.torque[2 + i], c.disturbance_nm[i]);
            t.push(self.strain[i], 100.0 * s.strain[i]);
        }
        t.push(self.load[2], setup.file.controller.tension_ref_n);
        let d = c.state.direction.sign();
        let ctl = &setup.file.controller;
        for (id, v) in self.force.iter().zip([
            c.force_estimate_n.unwrap_or(f64::NAN),
            s.applied_force_n,
            d * ctl.f_aa_n,
            d * ctl.f_sa_n,
        ]) {
            t.push(*id, v);
        }
        t.push(self.state, f64::from(c.state.number()));
        if let (Some(ids), Some(st)) = (&self.step, &setup.file.step) {
            // The reference is the start plus the step once it is given.
            let given = if s.t >= st.at_s { st.step_rad } else { 0.0 };
            let start = c.pulley_ref_rad[0] - given;
            for (id, v) in ids.iter().zip([
                s.psi[0] - start,
                given,
                st.step_rad - st.reach_tolerance_rad,
                st.step_rad + st.reach_tolerance_rad,
            ]) {
                t.push(*id, v);
            }
        }
        if let (Some(ids), Some(v)) = (&self.resistance, s.resistance_nm) {
            t.push(ids[0], v[0]);
            t.push(ids[1], v[1]);
        } else if let Some(ids) = &self.resistance {
            t.push(ids[0], f64::NAN);
            t.push(ids[1], f64::NAN);
        }
        if let Some(ids) = &self.applied {
            t.push(ids[0], s.applied_nm[0]);
            t.push(ids[1], s.applied_nm[1]);
        }
        if let (Some(ids), Some(b)) = (&self.body, &s.body) {
            t.push(ids[0], b.reflex_nm);
            t.push(ids[1], b.passive_nm);
            t.push(ids[2], b.total_nm());
        }
        let w = |p: [f64; 2]| [p[0], self.up * p[1]];
        match &self.outline {
            None => t.push_points(self.limb_track, &[[0.0, 0.0], s.splint]),
            Some(outline) => {
                let (sn, cs) = s.theta.sin_cos();
                let points: Vec<[f64; 2]> = outline
                    .iter()
                    .map(|p| w([p[0] * cs - p[1] * sn, p[0] * sn + p[1] * cs]))
                    .collect();
                t.push_points(self.limb_track, &points);
            }
        }
        t.push_points(self.joints, &[[0.0, 0.0], w(s.splint)]);
        t.push_points(
            self.pulleys,
            &[w(s.pulley_centre[0]), w(s.pulley_centre[1])],
        );
        for cable in &s.cables {
            t.push_points(self.cables, &[w(cable.from_point), w(cable.to_point)]);
            let (color, radius) = style::tension(cable.tension_n, 0.0, self.f_max);
            t.push_style(self.cables, color, radius);
        }
    }
}

/// The series only some runs have: a step test's, an active-resisted exercise's, a patient
/// layer's, and (with faults or a supervisor) the motors' torques as applied.
#[allow(clippy::type_complexity)]
fn optional_series(
    t: &mut Trace,
    setup: &Setup,
) -> (
    Option<[SeriesId; 4]>,
    Option<[SeriesId; 2]>,
    Option<[SeriesId; 3]>,
    Option<[SeriesId; 2]>,
) {
    let (b, g, r) = (style::BLUE, style::GREEN, style::RED);
    let step = setup.file.step.as_ref().map(|_| {
        [
            t.add_plot_series("step_rad", "rad", "pulley1", "from start", b),
            t.add_plot_series(
                "step_rad",
                "rad",
                "reference",
                "from start",
                style::light(0),
            ),
            t.add_plot_series("step_rad", "rad", "target", "- tolerance", style::GREY),
            t.add_plot_series("step_rad", "rad", "target", "+ tolerance", style::GREY),
        ]
    });
    let resistance = (setup.file.exercise.active == Active::Resisted).then(|| {
        [
            t.add_plot_series("resistance_nm", "nm", "resistance", "commanded", b),
            t.add_plot_series("resistance_nm", "nm", "resistance", "delivered", r),
        ]
    });
    let body = setup.patient.as_ref().map(|_| {
        [
            t.add_plot_series("patient_nm", "nm", "reflex", "", r),
            t.add_plot_series("patient_nm", "nm", "tissue", "", g),
            t.add_plot_series("patient_nm", "nm", "body", "total", b),
        ]
    });
    let applied = setup.safety.as_ref().map(|_| {
        [
            t.add_plot_series("torque_nm", "nm", "motor1", "applied", r),
            t.add_plot_series("torque_nm", "nm", "motor2", "applied", g),
        ]
    });
    (step, resistance, body, applied)
}

/// What never moves: the bed (or seat) under the limb, a `[limb]`'s fixed segment, and the
/// elevators' rails over their travel, in the world's frame (`up`: −1 where the rig's frame is
/// turned over).
fn static_geometry(t: &mut Trace, setup: &Setup, up: f64) {
    // The bed under the limb, and the elevators' rails over their travel.
    let g = &setup.geometry;
    let world = |p: [f64; 2]| [p[0], up * p[1]];
    let rail = |i: usize| {
        let [lo, hi] = setup.travel_m[i];
        vec![world(g.pulley(i, lo)), world(g.pulley(i, hi))]
    };
    let bed = match &setup.limb {
        None => vec![[g.pulley(0, 0.0)[0] + 0.3, -0.08], [g.z_m - 0.3, -0.08]],
        Some(l) => {
            let (proximal, bed) = proximal_and_bed(l, up);
            t.static_strips.push(StaticStrips {
                path: format!("{NAME}/body/proximal"),
                strips: vec![proximal],
                color: rgb(120, 120, 200),
                radius_m: 0.03,
            });
            bed
        }
    };
    t.static_strips.push(StaticStrips {
        path: format!("{NAME}/bed"),
        strips: vec![bed],
        color: rgb(140, 110, 80),
        radius_m: 0.04,
    });
    t.static_strips.push(StaticStrips {
        path: format!("{NAME}/rails"),
        strips: vec![rail(0), rail(1)],
        color: rgb(120, 120, 120),
        radius_m: 0.012,
    });
}

/// A `[limb]` exercise's fixed segment (from the joint along the posture's direction; the
/// trunk, for the shoulder and the hip, drawn half a metre long) and the bed or seat under
/// it, in the world's frame (`up`: −1 where the rig's frame is turned over).
fn proximal_and_bed(l: &LimbSetup, up: f64) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let length = l.limb.proximal_m.unwrap_or(0.5);
    let (s, c) = l.posture.proximal_deg.to_radians().sin_cos();
    let end = [length * c, up * length * s];
    // The bed's top a limb's half-thickness under the lower of the joint and the segment's
    // end, along the segment (seated: under the thigh, to the knee).
    let y = end[1].min(0.0) - 0.08;
    let (a, b) = (end[0].min(0.0) - 0.3, end[0].max(0.0));
    let bed = if (end[0]).abs() < 1e-9 {
        vec![[-0.4, y], [0.4, y]]
    } else {
        vec![[a, y], [b, y]]
    };
    (vec![[0.0, 0.0], end], bed)
}

/// The view: in a step test, pulley 1's step response takes the pulley plot's place (which
/// moves to a tab beside the torques); with a `[patient]`, its torques at the joint under the
/// forces.
fn layout(step: bool, resisted: bool, patient: bool) -> Layout {
    Layout::Horizontal(
        vec![
            Layout::Vertical(vec![
                Layout::spatial(
                    "Limb, elevators and cables (pulleys at 4x)",
                    &format!("/{NAME}"),
                    &[],
                ),
                Layout::text_log("State transitions", "/events"),
            ]),
            Layout::Vertical(vec![
                Layout::time_series("Limb angle and range (deg)", "/plots/limb_deg"),
                if step {
                    Layout::time_series(
                        "Pulley 1 step response from its start, target band (rad)",
                        "/plots/step_rad",
                    )
                } else {
                    Layout::time_series("Pulley angles and references (rad)", "/plots/pulley_rad")
                },
                Layout::time_series("Elevator heights and references (mm)", "/plots/elevator_mm"),
            ]),
            Layout::Vertical(
                [Layout::time_series(
                    "Patient force: estimated, applied, thresholds (N)",
                    "/plots/force_n",
                )]
                .into_iter()
                .chain(patient.then(|| {
                    Layout::time_series(
                        "Patient's joint torques: reflex, tissue, total (N·m)",
                        "/plots/patient_nm",
                    )
                }))
                .chain([
                    Layout::time_series("Load cells (N)", "/plots/load_cell_n"),
                    Layout::time_series("State (1-5 flexion, 6-10 extension)", "/plots/state"),
                    Layout::Tabs(
                        [
                            Layout::time_series(
                                "Motor torques and observer (N·m)",
                                "/plots/torque_nm",
                            ),
                            Layout::time_series("Cable strain (%)", "/plots/strain_pct"),
                        ]
                        .into_iter()
                        .chain(resisted.then(|| {
                            Layout::time_series(
                                "Resistance: commanded, delivered (N·m)",
                                "/plots/resistance_nm",
                            )
                        }))
                        .chain(step.then(|| {
                            Layout::time_series(
                                "Pulley angles and references (rad)",
                                "/plots/pulley_rad",
                            )
                        }))
                        .collect(),
                    ),
                ])
                .collect(),
            ),
        ],
        vec![0.36, 0.34, 0.30],
    )
}
