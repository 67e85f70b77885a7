//! What a six-bar recording shows: the linkage turning (crank, coupler triangle, rocker,
//! thigh link, shank triangle, pins) with the normative leg drawn grey behind the thigh and
//! shank links at the same gait phase; and over time the thigh and knee angles against the
//! normative curves, the crank speed against its reference, the crank torque (asked,
//! applied, the model's T_rob), both loop-closure gaps and both transmission angles.

use super::controller::Command;
use super::geometry::Pose;
use super::setup::Setup;
use super::NAME;
use crate::trace::style::{self, rgb};
use crate::trace::{GeometryKind, Layout, SeriesId, StaticPoints, StaticStrips, Trace, TrackId};

/// The path of one of the recording's entities, under the robot's name.
pub(super) fn entity(path: &str) -> String {
    format!("{NAME}/{path}")
}

/// One recorded instant.
pub(super) struct Sample<'a> {
    pub t: f64,
    pub step: i64,
    pub pins: Pose,
    pub crank: f64,
    pub speed: f64,
    pub thigh: f64,
    pub knee: f64,
    pub normative: (f64, f64),
    pub cmd: &'a Command,
    pub applied_nm: f64,
    pub gaps_m: [f64; 2],
    pub transmission: [f64; 2],
    pub human: Option<HumanSample>,
}

/// The strapped-in human at a recorded instant.
pub(super) struct HumanSample {
    /// Hip and knee positions (the human links' origins), m.
    pub hip: [f64; 2],
    pub knee: [f64; 2],
    /// Knee to ankle, m, and the shank link's angle (its zero hangs straight down).
    pub ankle_m: f64,
    pub shank_angle: f64,
    /// Hip and knee flexion, rad.
    pub leg: [f64; 2],
    /// Load cells as read and the true forces (thigh, shank), N.
    pub cells: [f64; 2],
    pub forces: [f64; 2],
    /// The true human torque at the crank, N·m.
    pub truth_nm: f64,
    pub effort: f64,
    /// The leg's mean residual capacity RC, with a `[patient]` (the fatigue model's; 1 without).
    pub capacity: Option<f64>,
    /// Each brace's two ends (human, robot), m.
    pub braces: [[[f64; 2]; 2]; 2],
}

/// The human's series and tracks.
struct HumanTracks {
    leg: TrackId,
    braces: TrackId,
    hip: SeriesId,
    knee: SeriesId,
    forces: [SeriesId; 4],
    torque: [SeriesId; 2],
    stiffness: SeriesId,
    assistance: [SeriesId; 2],
    capacity: Option<SeriesId>,
}

/// The series and tracks, declared.
pub(super) struct Recorder {
    thigh: [SeriesId; 2],
    knee: [SeriesId; 2],
    speed: [SeriesId; 2],
    torque: [SeriesId; 3],
    gap: [SeriesId; 2],
    transmission: [SeriesId; 2],
    phase: SeriesId,
    links: [TrackId; 5],
    ghost: TrackId,
    pins: TrackId,
    human: Option<HumanTracks>,
}

impl Recorder {
    pub(super) fn declare(setup: &Setup) -> (Self, Trace) {
        let mut t = Trace::default();
        let (b, o, g, r) = (style::BLUE, style::ORANGE, style::GREEN, style::RED);
        let thigh = [
            t.add_plot_series("thigh_deg", "deg", "thigh", "link GH", b),
            t.add_plot_series("thigh_deg", "deg", "thigh", "normative", style::GREY),
        ];
        let knee = [
            t.add_plot_series("knee_deg", "deg", "knee", "link HEK", o),
            t.add_plot_series("knee_deg", "deg", "knee", "normative", style::GREY),
        ];
        let speed = [
            t.add_plot_series("crank_speed_radps", "radps", "crank", "speed", b),
            t.add_plot_series(
                "crank_speed_radps",
                "radps",
                "crank",
                "reference",
                style::GREY,
            ),
        ];
        let torque = [
            t.add_plot_series("crank_torque_nm", "nm", "crank", "applied", b),
            t.add_plot_series("crank_torque_nm", "nm", "crank", "asked", style::light(0)),
            t.add_plot_series("crank_torque_nm", "nm", "T_rob", "model", g),
        ];
        let gap = [
            t.add_plot_series("loop_gap_mm", "mm", "loop C", "gap", b),
            t.add_plot_series("loop_gap_mm", "mm", "loop E", "gap", o),
        ];
        let transmission = [
            t.add_plot_series("transmission_deg", "deg", "at C", "", b),
            t.add_plot_series("transmission_deg", "deg", "at H", "", o),
        ];
        let phase = t.add_plot_series("gait_pct", "pct", "gait phase", "", style::PURPLE);
        let colours = [r, rgb(60, 60, 200), g, b, o];
        let counts = [2, 4, 2, 2, 4];
        let names = ["crank", "coupler", "rocker", "thigh", "shank"];
        let links = std::array::from_fn(|i| {
            t.add_track(
                &entity(&format!("links/{}", names[i])),
                GeometryKind::Strip { strips: 1 },
                counts[i],
                &[colours[i]],
                &[0.008],
            )
        });
        let ghost = t.add_track(
            &entity("normative_leg"),
            GeometryKind::Strip { strips: 1 },
            3,
            &[rgb(170, 170, 170)],
            &[0.012],
        );
        let pins = t.add_track(
            &entity("pins"),
            GeometryKind::Points,
            8,
            &[style::INK],
            &[0.012],
        );
        statics(&mut t, setup);
        let human = setup.human.as_ref().map(|_| HumanTracks {
            leg: t.add_track(
                &entity("human_leg"),
                GeometryKind::Strip { strips: 1 },
                3,
                &[rgb(205, 133, 63)],
                &[0.03],
            ),
            braces: t.add_track(
                &entity("braces"),
                GeometryKind::Points,
                4,
                &[style::PURPLE],
                &[0.018],
            ),
            hip: t.add_plot_series("thigh_deg", "deg", "thigh", "human", style::light(3)),
            knee: t.add_plot_series("knee_deg", "deg", "knee", "human", style::light(1)),
            forces: [
                t.add_plot_series("brace_force_n", "n", "F_th", "load cell", b),
                t.add_plot_series("brace_force_n", "n", "F_th", "true", style::light(0)),
                t.add_plot_series("brace_force_n", "n", "F_sh", "load cell", o),
                t.add_plot_series("brace_force_n", "n", "F_sh", "true", style::light(1)),
            ],
            torque: [
                t.add_plot_series("human_torque_nm", "nm", "human", "true", rgb(235, 235, 235)),
                t.add_plot_series("human_torque_nm", "nm", "human", "estimated", r),
            ],
            stiffness: t.add_plot_series("stiffness_nm_per_rad", "nm_per_rad", "stiffness", "K", b),
            assistance: [
                t.add_plot_series("assistance", "", "assistance", "a", b),
                t.add_plot_series("assistance", "", "human", "effort", g),
            ],
            capacity: setup
                .has_patient()
                .then(|| t.add_plot_series("assistance", "", "patient", "capacity RC", r)),
        });
        t.layout = Some(layout(human.is_some()));
        (
            Recorder {
                thigh,
                knee,
                speed,
                torque,
                gap,
                transmission,
                phase,
                links,
                ghost,
                pins,
                human,
            },
            t,
        )
    }

    pub(super) fn sample(&self, t: &mut Trace, setup: &Setup, s: &Sample) {
        t.begin_sample(s.t, s.step);
        let deg = f64::to_degrees;
        t.push(self.thigh[0], deg(s.thigh));
        t.push(self.thigh[1], deg(s.normative.0));
        t.push(self.knee[0], deg(s.knee));
        t.push(self.knee[1], deg(s.normative.1));
        t.push(self.speed[0], s.speed);
        t.push(self.speed[1], s.cmd.reference[1]);
        t.push(self.torque[0], s.applied_nm);
        t.push(self.torque[1], s.cmd.torque_nm);
        t.push(self.torque[2], s.cmd.feedforward_nm);
        t.push(self.gap[0], 1e3 * s.gaps_m[0]);
        t.push(self.gap[1], 1e3 * s.gaps_m[1]);
        t.push(self.transmission[0], deg(s.transmission[0]));
        t.push(self.transmission[1], deg(s.transmission[1]));
        t.push(
            self.phase,
            100.0 * (s.crank / std::f64::consts::TAU).rem_euclid(1.0),
        );
        let p = &s.pins;
        let strips: [&[[f64; 2]]; 5] = [
            &[p.a, p.d],
            &[p.d, p.c, p.e, p.d],
            &[p.b, p.c],
            &[p.g, p.h],
            &[p.h, p.e, p.k, p.h],
        ];
        for (id, pts) in self.links.iter().zip(strips) {
            t.push_points(*id, pts);
        }
        // The normative leg at this gait phase: thigh and shank of the links' lengths.
        t.push_points(self.ghost, &normative_leg(setup, s.normative));
        t.push_points(self.pins, &[p.a, p.b, p.g, p.d, p.c, p.e, p.h, p.k]);
        if let (Some(h), Some(tr)) = (&s.human, &self.human) {
            t.push_points(tr.leg, &human_leg(h));
            let b = h.braces;
            t.push_points(tr.braces, &[b[0][0], b[0][1], b[1][0], b[1][1]]);
            t.push(tr.hip, deg(h.leg[0]));
            t.push(tr.knee, deg(h.leg[1]));
            for (i, v) in [h.cells[0], h.forces[0], h.cells[1], h.forces[1]]
                .into_iter()
                .enumerate()
            {
                t.push(tr.forces[i], v);
            }
            t.push(tr.torque[0], h.truth_nm);
            t.push(tr.torque[1], s.cmd.human_estimate_nm);
            t.push(tr.stiffness, s.cmd.stiffness[0]);
            t.push(tr.assistance[0], s.cmd.stiffness[1]);
            t.push(tr.assistance[1], h.effort);
            if let (Some(id), Some(c)) = (tr.capacity, h.capacity) {
                t.push(id, c);
            }
        }
    }
}

/// What never moves: the ground pivots, the frame that holds them, and the treadmill under
/// the ankle's path (which also gives the view its extent).
pub(super) fn statics(t: &mut Trace, setup: &Setup) {
    let d = &setup.linkage.design;
    t.statics.push(StaticPoints {
        path: entity("ground"),
        points: vec![d.a, d.b, [0.0, 0.0]],
        labels: vec!["A (crank motor)".into(), "B".into(), "G (hip)".into()],
        color: style::DARK_GREY,
        radius_m: 0.02,
    });
    let ankles: Vec<[f64; 2]> = (0..360)
        .filter_map(|i| setup.linkage.pose(std::f64::consts::TAU * i as f64 / 360.0))
        .map(|p| p.k)
        .collect();
    let (x0, x1, y0) = ankles
        .iter()
        .fold((0.0f64, 0.0f64, 0.0f64), |(a, b, c), k| {
            (a.min(k[0]), b.max(k[0]), c.min(k[1]))
        });
    t.static_strips.push(StaticStrips {
        path: entity("frame"),
        strips: vec![vec![d.a, [0.0, 0.0], d.b, d.a]],
        color: rgb(110, 110, 110),
        radius_m: 0.006,
    });
    t.static_strips.push(StaticStrips {
        path: entity("treadmill"),
        strips: vec![vec![[x0 - 0.2, y0 - 0.02], [x1 + 0.2, y0 - 0.02]]],
        color: rgb(140, 110, 80),
        radius_m: 0.015,
    });
}

/// The normative leg at gait phase (thigh, knee) `normative`: hip, knee and ankle of a thigh
/// and shank of the links' lengths.
pub(super) fn normative_leg(setup: &Setup, normative: (f64, f64)) -> [[f64; 2]; 3] {
    let d = &setup.linkage.design;
    let (th, kn) = normative;
    let knee = [d.thigh_m * th.sin(), -d.thigh_m * th.cos()];
    let sh = th - kn;
    let ankle = [
        knee[0] + d.shank_hk_m * sh.sin(),
        knee[1] - d.shank_hk_m * sh.cos(),
    ];
    [[0.0, 0.0], knee, ankle]
}

/// The strapped-in leg's hip, knee and ankle.
pub(super) fn human_leg(h: &HumanSample) -> [[f64; 2]; 3] {
    let ankle = [
        h.knee[0] + h.ankle_m * h.shank_angle.sin(),
        h.knee[1] - h.ankle_m * h.shank_angle.cos(),
    ];
    [h.hip, h.knee, ankle]
}

/// The views: the linkage beside the leg's angles and the crank's plots; with a human, the
/// brace forces, the human torque and the controller's stiffness join them.
fn layout(human: bool) -> Layout {
    let ts = Layout::time_series;
    let who = if human { ", human" } else { "" };
    let speed = ts(
        "Crank speed and reference (rad/s)",
        "/plots/crank_speed_radps",
    );
    let gaps = ts("Loop-closure gaps at C and E (mm)", "/plots/loop_gap_mm");
    let transmission = ts(
        "Transmission angles at C and H; the synthesis kept them in 30-150 (deg)",
        "/plots/transmission_deg",
    );
    let phase = ts("Gait phase from the crank (%)", "/plots/gait_pct");
    let mut left = vec![
        ts(
            &format!("Thigh angle from vertical: link GH{who}, normative (deg)"),
            "/plots/thigh_deg",
        ),
        ts(
            &format!("Knee flexion: link HEK{who}, normative (deg)"),
            "/plots/knee_deg",
        ),
    ];
    let (spatial, right, widths) = if human {
        left.push(ts(
            "Brace forces across the links: load cell and true (N)",
            "/plots/brace_force_n",
        ));
        (
            "Six-bar with the human leg strapped in (brown), braces purple, normative leg grey",
            vec![
                ts(
                    "Crank torque: applied (T_rob), asked, empty-robot model (N·m)",
                    "/plots/crank_torque_nm",
                ),
                ts(
                    "Human torque at the crank: true and estimated (N·m)",
                    "/plots/human_torque_nm",
                ),
                Layout::Tabs(vec![
                    ts(
                        "Assistance a, the human's effort and the patient's capacity (0-1)",
                        "/plots/assistance",
                    ),
                    ts(
                        "Stiffness on the crank error (N·m/rad)",
                        "/plots/stiffness_nm_per_rad",
                    ),
                    speed,
                    gaps,
                    transmission,
                    phase,
                ]),
            ],
            vec![0.34, 0.33, 0.33],
        )
    } else {
        left.push(Layout::Tabs(vec![transmission, phase]));
        (
            "Six-bar linkage, normative leg in grey",
            vec![
                speed,
                ts(
                    "Crank torque: applied, asked, model T_rob (N·m)",
                    "/plots/crank_torque_nm",
                ),
                gaps,
            ],
            vec![0.36, 0.34, 0.30],
        )
    };
    Layout::Horizontal(
        vec![
            Layout::spatial(spatial, &format!("/{NAME}"), &[]),
            Layout::Vertical(left),
            Layout::Vertical(right),
        ],
        widths,
    )
}
