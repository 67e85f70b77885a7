//! The device's recording: the bodies drawn from the URDF (a strip from each joint to its
//! child's joints and frames), the human arm, the controlled coordinates against their
//! reference, the actuators' efforts and the interaction force; and, logged once, what never
//! moves: the ground pivots and, for a task-space controller, the handle's desired path (with a
//! protocol's targets), which also give the view its extent.

use super::controller::Law;
use super::setup::Setup;
use crate::trace::style::{self, rgb};
use crate::trace::{GeometryKind, Layout, SeriesId, StaticPoints, StaticStrips, Trace, TrackId};

/// The trace's series and tracks.
pub struct Ids {
    /// Per controlled coordinate: actual and desired.
    pub coords: Vec<(SeriesId, SeriesId)>,
    /// Per motor.
    pub motors: Vec<SeriesId>,
    /// Per cable.
    pub cables: Vec<SeriesId>,
    /// Interaction force magnitude.
    pub interaction: Option<SeriesId>,
    /// The device's bodies: one strip per body.
    pub body: TrackId,
    /// The segments drawn: (from point, to point) as (link, point in link).
    pub segments: Vec<Segment>,
}

/// A segment drawn: from a point to a point, each (link, point in the link's frame, m).
pub type Segment = ((usize, [f64; 2]), (usize, [f64; 2]));

/// Segments to draw: each moving joint to its child's joints, frames and loop pins.
pub fn segments(setup: &Setup) -> Vec<Segment> {
    let m = &setup.model;
    let mut out = Vec::new();
    for j in &m.joints {
        let child = j.child;
        for k in m.joints.iter().filter(|k| k.parent == child) {
            out.push((
                (child, [0.0, 0.0]),
                (child, k.parent_from_joint.translation),
            ));
        }
        for f in m.frames.iter().filter(|f| f.link == child) {
            out.push(((child, [0.0, 0.0]), (child, f.point_in_link)));
        }
        for c in &m.loops {
            for (l, p) in [(c.link_a, c.point_a), (c.link_b, c.point_b)] {
                if l == child {
                    out.push(((child, [0.0, 0.0]), (child, p)));
                }
            }
        }
    }
    out
}

/// The human arm's colour (the device's bodies are blue).
const HUMAN: u32 = rgb(230, 170, 120);

/// Whether `link` belongs to the human arm's tree (its chain ends at the shoulder's root).
fn is_human(setup: &Setup, link: usize) -> bool {
    let Some(h) = &setup.human else {
        return false;
    };
    let m = &setup.model;
    let mut l = link;
    while let Some(j) = m.links[l].parent_joint {
        l = m.joints[j].parent;
    }
    l == m.joints[h.shoulder_joint].parent
}

/// The ground pivots: every joint whose parent is a fixed root, at its place in the world,
/// labelled with the joint's name.
pub fn ground_pivots(setup: &Setup) -> (Vec<[f64; 2]>, Vec<String>) {
    let m = &setup.model;
    m.joints
        .iter()
        .filter(|j| m.links[j.parent].parent_joint.is_none())
        .map(|j| (j.parent_from_joint.translation, j.name.clone()))
        .unzip()
}

/// What never moves: the ground pivots, and for a task-space law the handle's desired path
/// over the run (and a minimum-jerk path's waypoints: a protocol's centre and targets).
pub fn statics(setup: &Setup, trace: &mut Trace) {
    let (points, labels) = ground_pivots(setup);
    trace.statics.push(StaticPoints {
        path: "device/ground".into(),
        points,
        labels,
        color: style::DARK_GREY,
        radius_m: 0.012,
    });
    let c = &setup.controller;
    if !matches!(c.law, Law::Task { .. }) {
        return;
    }
    let until = c
        .trajectory
        .duration_s()
        .max(setup.file.scenario.duration_s);
    let n = 2000;
    let path: Vec<[f64; 2]> = (0..=n)
        .map(|k| c.trajectory.at(until * k as f64 / n as f64).x)
        .filter(|x| x.len() == 2)
        .map(|x| [x[0], x[1]])
        .collect();
    if path.is_empty() {
        return;
    }
    trace.static_strips.push(StaticStrips {
        path: "device/desired_path".into(),
        strips: vec![path],
        color: rgb(170, 170, 170),
        radius_m: 0.002,
    });
    let targets = c.trajectory.waypoints();
    if !targets.is_empty() {
        trace.statics.push(StaticPoints {
            path: "device/targets".into(),
            labels: Vec::new(),
            points: targets,
            color: style::ORANGE,
            radius_m: 0.008,
        });
    }
}

/// Declares the trace and its layout.
pub fn declare(setup: &Setup, trace: &mut Trace, names: &[(String, String)]) -> Ids {
    let coords = names
        .iter()
        .enumerate()
        .map(|(i, (name, unit))| {
            let group = format!("{name}_{unit}");
            (
                trace.add_plot_series(&group, unit, name, "actual", style::series(i)),
                trace.add_plot_series(&group, unit, name, "desired", style::light(i)),
            )
        })
        .collect();
    let motors = setup
        .hardware
        .motors
        .iter()
        .enumerate()
        .map(|(i, m)| {
            trace.add_plot_series(
                "effort",
                "n_m",
                &setup.device.joints[m.joint].name,
                "",
                style::series(i),
            )
        })
        .collect();
    let cables = setup
        .hardware
        .cables
        .iter()
        .enumerate()
        .map(|(i, c)| trace.add_plot_series("tension_n", "n", &c.name, "", style::series(i)))
        .collect();
    let interaction = setup
        .human
        .as_ref()
        .map(|_| trace.add_plot_series("interaction_n", "n", "brace", "", style::RED));
    statics(setup, trace);
    let segments = segments(setup);
    let n = segments.len().max(1);
    let colours: Vec<u32> = (0..n)
        .map(|k| match segments.get(k) {
            Some(&((link, _), _)) if is_human(setup, link) => HUMAN,
            _ => style::BLUE,
        })
        .collect();
    let body = trace.add_track(
        "device/bodies",
        GeometryKind::Strip { strips: n },
        2 * n,
        &colours,
        &vec![0.008; n],
    );
    let mut plots: Vec<Layout> = names
        .iter()
        .map(|(n, u)| Layout::time_series(&format!("{n} ({u})"), &format!("/plots/{n}_{u}")))
        .collect();
    if !setup.hardware.motors.is_empty() {
        plots.push(Layout::time_series("Motor effort", "/plots/effort"));
    }
    if !setup.hardware.cables.is_empty() {
        plots.push(Layout::time_series("Cable tension (N)", "/plots/tension_n"));
    }
    if setup.human.is_some() {
        plots.push(Layout::time_series(
            "Interaction force (N)",
            "/plots/interaction_n",
        ));
    }
    trace.layout = Some(Layout::Horizontal(
        vec![
            Layout::spatial("Device", "/device", &[]),
            Layout::Vertical(plots),
        ],
        vec![0.5, 0.5],
    ));
    Ids {
        coords,
        motors,
        cables,
        interaction,
        body,
        segments,
    }
}
