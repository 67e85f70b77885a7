//! The device's recording: the bodies drawn from the URDF (a strip from each joint to its
//! child's joints and frames), the human arm, the controlled coordinates against their
//! reference, the actuators' efforts and the interaction force.

use super::setup::Setup;
use crate::trace::{style, GeometryKind, Layout, SeriesId, Trace, TrackId};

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
    let segments = segments(setup);
    let body = trace.add_track(
        "device/bodies",
        GeometryKind::Strip {
            strips: segments.len().max(1),
        },
        2 * segments.len().max(1),
        &vec![style::BLUE; segments.len().max(1)],
        &vec![0.008; segments.len().max(1)],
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
