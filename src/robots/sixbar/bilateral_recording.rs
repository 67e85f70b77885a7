//! What a bilateral six-bar recording shows. Both linkages and both legs move in the one
//! sagittal plane, half a cycle apart, and overlap in the view as they would seen from the
//! side: the right side is drawn in the one-leg trainer's colours, the left (the far side) in
//! their light tones and thinner, its leg a paler brown, as gait diagrams draw the far leg.
//! Each side's linkage is one track of five strips (a two-pin link's strip repeats its last
//! pin), the pins one track, the normative legs one, the human legs one, the braces one. Over
//! time: each side's thigh and knee (link, human, normative), the crank's speed and torque,
//! each side's loop gaps, transmission angles and gait phase, each side's brace forces (load
//! cell and true), the human torque at the crank (both legs' and each side's) and its
//! estimate, the stiffness and assistance.

use super::bilateral_metrics::SIDES;
use super::controller::Command;
use super::geometry::Pose;
use super::recording::{entity, human_leg, normative_leg, statics, HumanSample};
use super::setup::Setup;
use super::NAME;
use crate::trace::style::{self, rgb};
use crate::trace::{GeometryKind, Layout, SeriesId, Trace, TrackId};

/// One side at a recorded instant.
pub(super) struct SideSample {
    pub pins: Pose,
    /// The side's gait fraction (not wrapped).
    pub fraction: f64,
    /// The thigh and knee link angles, rad.
    pub leg_angles: (f64, f64),
    pub normative: (f64, f64),
    pub gaps_m: [f64; 2],
    pub transmission: [f64; 2],
    pub human: Option<HumanSample>,
}

/// One recorded instant of the bilateral trainer.
pub(super) struct BilateralSample<'a> {
    pub t: f64,
    pub step: i64,
    pub speed: f64,
    pub cmd: &'a Command,
    pub applied_nm: f64,
    /// Right, left.
    pub sides: [SideSample; 2],
}

/// One side's series.
struct SideSeries {
    /// Thigh: link, normative.
    thigh: [SeriesId; 2],
    /// Knee: link, normative.
    knee: [SeriesId; 2],
    gap: [SeriesId; 2],
    transmission: [SeriesId; 2],
    phase: SeriesId,
    human: Option<SideHuman>,
}

/// One side's leg's series.
struct SideHuman {
    thigh: SeriesId,
    knee: SeriesId,
    /// F_th load cell and true, F_sh load cell and true.
    forces: [SeriesId; 4],
    /// The side's true human torque at the crank.
    torque: SeriesId,
}

/// The legs' series and tracks that are the crank's or both legs'.
struct Humans {
    /// The human torque at the crank, true and estimated.
    torque: [SeriesId; 2],
    stiffness: SeriesId,
    assistance: [SeriesId; 2],
    /// The impaired legs' mean residual capacity, with a `[patient]`.
    capacity: Option<SeriesId>,
    legs: TrackId,
    braces: TrackId,
}

/// The series and tracks, declared.
pub(super) struct BilateralRecorder {
    sides: [SideSeries; 2],
    speed: [SeriesId; 2],
    torque: [SeriesId; 3],
    links: [TrackId; 2],
    ghosts: TrackId,
    pins: TrackId,
    human: Option<Humans>,
}

/// The right side's link colours (crank, coupler, rocker, thigh, shank), as the one-leg
/// trainer's.
const LINK_COLOURS: [u32; 5] = [
    style::RED,
    rgb(60, 60, 200),
    style::GREEN,
    style::BLUE,
    style::ORANGE,
];

/// The left side's: lighter.
const LEFT_LINK_COLOURS: [u32; 5] = [
    rgb(240, 150, 150),
    rgb(160, 160, 235),
    rgb(150, 215, 150),
    rgb(150, 190, 225),
    rgb(255, 195, 140),
];

/// The human legs' colours (right, left).
const LEG_COLOURS: [u32; 2] = [rgb(205, 133, 63), rgb(235, 200, 160)];

fn side_series(t: &mut Trace, i: usize, human: bool) -> SideSeries {
    let side = SIDES[i];
    let c = |right: u32, left: usize| if i == 0 { right } else { style::light(left) };
    let n = |what: &str| format!("{what}_{side}");
    let grey = if i == 0 {
        style::GREY
    } else {
        rgb(200, 200, 200)
    };
    let (b, o) = (c(style::BLUE, 0), c(style::ORANGE, 1));
    let mut series = SideSeries {
        thigh: [
            t.add_plot_series("thigh_deg", "deg", &n("thigh"), "link GH", b),
            t.add_plot_series("thigh_deg", "deg", &n("thigh"), "normative", grey),
        ],
        knee: [
            t.add_plot_series("knee_deg", "deg", &n("knee"), "link HEK", o),
            t.add_plot_series("knee_deg", "deg", &n("knee"), "normative", grey),
        ],
        gap: [
            t.add_plot_series("loop_gap_mm", "mm", &n("loop_C"), "gap", b),
            t.add_plot_series("loop_gap_mm", "mm", &n("loop_E"), "gap", o),
        ],
        transmission: [
            t.add_plot_series("transmission_deg", "deg", &n("at_C"), "", b),
            t.add_plot_series("transmission_deg", "deg", &n("at_H"), "", o),
        ],
        phase: t.add_plot_series("gait_pct", "pct", &n("gait_phase"), "", c(style::PURPLE, 4)),
        human: None,
    };
    if human {
        let leg = LEG_COLOURS[i];
        let f = |t: &mut Trace, what: &str, which: &str, colour: u32| {
            t.add_plot_series("brace_force_n", "n", &n(what), which, colour)
        };
        series.human = Some(SideHuman {
            thigh: t.add_plot_series("thigh_deg", "deg", &n("thigh"), "human", leg),
            knee: t.add_plot_series("knee_deg", "deg", &n("knee"), "human", leg),
            forces: [
                f(t, "F_th", "load cell", b),
                f(t, "F_th", "true", style::light(0)),
                f(t, "F_sh", "load cell", o),
                f(t, "F_sh", "true", style::light(1)),
            ],
            torque: t.add_plot_series("human_torque_nm", "nm", &n("human"), "true", leg),
        });
    }
    series
}

/// The crank's human series and the legs' tracks.
fn humans(t: &mut Trace, patient: bool) -> Humans {
    Humans {
        torque: [
            t.add_plot_series("human_torque_nm", "nm", "human", "true", rgb(235, 235, 235)),
            t.add_plot_series("human_torque_nm", "nm", "human", "estimated", style::RED),
        ],
        stiffness: t.add_plot_series(
            "stiffness_nm_per_rad",
            "nm_per_rad",
            "stiffness",
            "K",
            style::BLUE,
        ),
        assistance: [
            t.add_plot_series("assistance", "", "assistance", "a", style::BLUE),
            t.add_plot_series("assistance", "", "human", "effort", style::GREEN),
        ],
        capacity: patient
            .then(|| t.add_plot_series("assistance", "", "patient", "capacity RC", style::RED)),
        legs: t.add_track(
            &entity("human_legs"),
            GeometryKind::Strip { strips: 2 },
            6,
            &LEG_COLOURS,
            &[0.03, 0.022],
        ),
        braces: t.add_track(
            &entity("braces"),
            GeometryKind::Points,
            8,
            &[[style::PURPLE; 4], [rgb(200, 170, 225); 4]].concat(),
            &[0.018],
        ),
    }
}

impl BilateralRecorder {
    pub(super) fn declare(setup: &Setup) -> (Self, Trace) {
        let mut t = Trace::default();
        let human = setup.human.is_some();
        let sides = [side_series(&mut t, 0, human), side_series(&mut t, 1, human)];
        let speed = [
            t.add_plot_series("crank_speed_radps", "radps", "crank", "speed", style::BLUE),
            t.add_plot_series(
                "crank_speed_radps",
                "radps",
                "crank",
                "reference",
                style::GREY,
            ),
        ];
        let torque = [
            t.add_plot_series("crank_torque_nm", "nm", "crank", "applied", style::BLUE),
            t.add_plot_series("crank_torque_nm", "nm", "crank", "asked", style::light(0)),
            t.add_plot_series("crank_torque_nm", "nm", "T_rob", "model", style::GREEN),
        ];
        let strip5 = GeometryKind::Strip { strips: 5 };
        let links = [
            t.add_track(&entity("links/right"), strip5, 20, &LINK_COLOURS, &[0.008]),
            t.add_track(
                &entity("links/left"),
                strip5,
                20,
                &LEFT_LINK_COLOURS,
                &[0.005],
            ),
        ];
        let ghosts = t.add_track(
            &entity("normative_legs"),
            GeometryKind::Strip { strips: 2 },
            6,
            &[rgb(170, 170, 170), rgb(215, 215, 215)],
            &[0.012, 0.008],
        );
        let pins = t.add_track(
            &entity("pins"),
            GeometryKind::Points,
            16,
            &[[style::INK; 8], [rgb(120, 120, 120); 8]].concat(),
            &[[0.012f32; 8], [0.008; 8]].concat(),
        );
        let human = human.then(|| humans(&mut t, setup.has_patient()));
        statics(&mut t, setup);
        t.layout = Some(layout(human.is_some()));
        (
            BilateralRecorder {
                sides,
                speed,
                torque,
                links,
                ghosts,
                pins,
                human,
            },
            t,
        )
    }

    pub(super) fn sample(&self, t: &mut Trace, setup: &Setup, s: &BilateralSample) {
        t.begin_sample(s.t, s.step);
        let deg = f64::to_degrees;
        for (series, side) in self.sides.iter().zip(&s.sides) {
            t.push(series.thigh[0], deg(side.leg_angles.0));
            t.push(series.thigh[1], deg(side.normative.0));
            t.push(series.knee[0], deg(side.leg_angles.1));
            t.push(series.knee[1], deg(side.normative.1));
            for i in 0..2 {
                t.push(series.gap[i], 1e3 * side.gaps_m[i]);
                t.push(series.transmission[i], deg(side.transmission[i]));
            }
            t.push(series.phase, 100.0 * side.fraction.rem_euclid(1.0));
            if let (Some(hs), Some(h)) = (&series.human, &side.human) {
                t.push(hs.thigh, deg(h.leg[0]));
                t.push(hs.knee, deg(h.leg[1]));
                let f = [h.cells[0], h.forces[0], h.cells[1], h.forces[1]];
                for (id, v) in hs.forces.iter().zip(f) {
                    t.push(*id, v);
                }
                t.push(hs.torque, h.truth_nm);
            }
        }
        t.push(self.speed[0], s.speed);
        t.push(self.speed[1], s.cmd.reference[1]);
        t.push(self.torque[0], s.applied_nm);
        t.push(self.torque[1], s.cmd.torque_nm);
        t.push(self.torque[2], s.cmd.feedforward_nm);
        for (id, side) in self.links.iter().zip(&s.sides) {
            let p = &side.pins;
            t.push_points(
                *id,
                &[
                    p.a, p.d, p.d, p.d, // crank
                    p.d, p.c, p.e, p.d, // coupler
                    p.b, p.c, p.c, p.c, // rocker
                    p.g, p.h, p.h, p.h, // thigh
                    p.h, p.e, p.k, p.h, // shank
                ],
            );
        }
        for side in &s.sides {
            t.push_points(self.ghosts, &normative_leg(setup, side.normative));
        }
        for side in &s.sides {
            let p = &side.pins;
            t.push_points(self.pins, &[p.a, p.b, p.g, p.d, p.c, p.e, p.h, p.k]);
        }
        if let Some(h) = &self.human {
            h.sample(t, s);
        }
    }
}

impl Humans {
    fn sample(&self, t: &mut Trace, s: &BilateralSample) {
        let (mut truth, mut effort, mut capacity) = (0.0, 0.0, Vec::new());
        for h in s.sides.iter().filter_map(|side| side.human.as_ref()) {
            capacity.extend(h.capacity);
            t.push_points(self.legs, &human_leg(h));
            let b = h.braces;
            t.push_points(self.braces, &[b[0][0], b[0][1], b[1][0], b[1][1]]);
            truth += h.truth_nm;
            effort = h.effort;
        }
        t.push(self.torque[0], truth);
        t.push(self.torque[1], s.cmd.human_estimate_nm);
        t.push(self.stiffness, s.cmd.stiffness[0]);
        t.push(self.assistance[0], s.cmd.stiffness[1]);
        t.push(self.assistance[1], effort);
        if let Some(id) = self.capacity {
            t.push(
                id,
                capacity.iter().sum::<f64>() / capacity.len().max(1) as f64,
            );
        }
    }
}

/// The views: both sides beside their legs' angles and the crank's plots.
fn layout(human: bool) -> Layout {
    let ts = Layout::time_series;
    let speed = ts(
        "Crank speed and reference (rad/s)",
        "/plots/crank_speed_radps",
    );
    let gaps = ts(
        "Loop-closure gaps at C and E, right and left (mm)",
        "/plots/loop_gap_mm",
    );
    let transmission = ts(
        "Transmission angles at C and H, right and left; the synthesis kept them in 30-150 (deg)",
        "/plots/transmission_deg",
    );
    let phase = ts(
        "Gait phase of each leg from the crank: half a cycle apart (%)",
        "/plots/gait_pct",
    );
    let torque = ts(
        "Crank torque for both legs: applied (T_rob), asked, empty-robot model (N·m)",
        "/plots/crank_torque_nm",
    );
    let mut left = vec![
        ts(
            "Thigh angle from vertical, right and left: link GH, human, normative (deg)",
            "/plots/thigh_deg",
        ),
        ts(
            "Knee flexion, right and left: link HEK, human, normative (deg)",
            "/plots/knee_deg",
        ),
    ];
    let (title, right) = if human {
        left.push(ts(
            "Brace forces across the links, right and left: load cell and true (N, Fig. 7)",
            "/plots/brace_force_n",
        ));
        (
            "Bilateral six-bar, one crank: right side and leg (brown) in full colour, left (far) side light, braces purple",
            vec![
                torque,
                ts(
                    "Human torque at the crank: both legs' true and estimated, each side's true (N·m)",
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
        )
    } else {
        left.push(Layout::Tabs(vec![transmission, phase]));
        (
            "Bilateral six-bar, one crank: right side in full colour, left (far) side light",
            vec![speed, torque, gaps],
        )
    };
    Layout::Horizontal(
        vec![
            Layout::spatial(title, &format!("/{NAME}"), &[]),
            Layout::Vertical(left),
            Layout::Vertical(right),
        ],
        vec![0.34, 0.33, 0.33],
    )
}
