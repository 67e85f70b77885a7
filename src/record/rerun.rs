//! Rerun writer: a [`Trace`] to an `.rrd` file, column by column, with a blueprint.
//!
//! - Timelines: `sim_time` (a duration, s) and `step` (the physics step).
//! - Scalar series and moving geometry are sent with `send_columns`: one chunk per entity, so a
//!   20 s run is written in milliseconds.
//! - Rerun's 2D views draw +y **downwards** (image convention); the plane's y (URDF z, up) is
//!   therefore negated on the way out so that a leg hangs down on screen.
//! - The blueprint from [`Trace::layout`] is stored in the same file and made the default.

use super::AtomicFile;
use crate::error::{Error, Result};
use crate::trace::{GeometryKind, Layout, Trace};
use rerun::blueprint::components::PlayState;
use rerun::blueprint::{
    Blueprint, BlueprintActivation, ContainerLike, Horizontal, Spatial2DView, Tabs, TextLogView,
    TimePanel, TimeSeriesView, Vertical,
};
use rerun::{
    Color, LineStrip2D, LineStrips2D, Points2D, Position2D, Radius, RecordingStream,
    RecordingStreamBuilder, Scalars, SeriesLines, TextLog, TimeColumn,
};
use std::path::Path;

fn screen(p: [f64; 2]) -> [f32; 2] {
    [p[0] as f32, -p[1] as f32]
}

fn rr_err(path: &Path) -> impl Fn(String) -> Error + '_ {
    move |message| Error::Write {
        path: path.to_path_buf(),
        message,
    }
}

/// Writes `trace` to `path` as application `app_id`, atomically.
pub fn write_rrd(trace: &Trace, app_id: &str, path: &Path) -> Result<()> {
    let file = AtomicFile::new(path)?;
    let err = rr_err(path);
    let app = rerun::external::re_log_types::ApplicationId::try_from(app_id.to_string())
        .map_err(|e| err(format!("invalid application id '{app_id}': {e}")))?;
    let rec = RecordingStreamBuilder::new(app)
        .save(file.partial_path())
        .map_err(|e| err(e.to_string()))?;
    log_trace(&rec, trace, "").map_err(|e| err(e.to_string()))?;
    rec.flush_blocking().map_err(|e| err(e.to_string()))?;
    drop(rec);
    file.commit()
}

/// Logs `trace` into `rec`, every entity path under `prefix` (empty for none), with its
/// blueprint when `prefix` is empty.
pub fn log_trace(
    rec: &RecordingStream,
    trace: &Trace,
    prefix: &str,
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    trace.check()?;
    let p = |path: &str| {
        if prefix.is_empty() {
            path.to_string()
        } else {
            format!("{prefix}/{path}")
        }
    };
    let times = || {
        [
            TimeColumn::new_duration_secs("sim_time", trace.time_s.iter().copied()),
            TimeColumn::new_sequence("step", trace.step.iter().copied()),
        ]
    };
    for s in &trace.series {
        let name = s.path.rsplit('/').next().unwrap_or(&s.path).to_string();
        let label = s.path.split('/').skip(1).collect::<Vec<_>>().join(" ");
        let label = if label.is_empty() { name } else { label };
        rec.log_static(
            p(&s.path),
            &SeriesLines::new()
                .with_colors([Color::from_u32(s.color)])
                .with_names([label])
                .with_widths([1.5f32]),
        )?;
        rec.send_columns(
            p(&s.path),
            times(),
            Scalars::new(s.values.iter().copied()).columns_of_unit_batches()?,
        )?;
    }
    for g in &trace.geometry {
        let n = trace.len();
        let k = g.points_per_sample;
        match g.kind {
            GeometryKind::Strip => {
                let strips: Vec<LineStrip2D> = g
                    .points
                    .chunks(k.max(1))
                    .map(|c| LineStrip2D::from_iter(c.iter().map(|&q| screen(q))))
                    .collect();
                let mut arch = LineStrips2D::update_fields().with_strips(strips);
                if g.colors.is_empty() {
                    rec.log_static(
                        p(&g.path),
                        &LineStrips2D::update_fields()
                            .with_colors([Color::from_u32(g.default_color)])
                            .with_radii([Radius::new_scene_units(g.default_radius_m)]),
                    )?;
                } else {
                    arch = arch
                        .with_colors(g.colors.iter().map(|&c| Color::from_u32(c)))
                        .with_radii(g.radii_m.iter().map(|&r| Radius::new_scene_units(r)));
                }
                rec.send_columns(p(&g.path), times(), arch.columns_of_unit_batches()?)?;
            }
            GeometryKind::Points => {
                rec.log_static(
                    p(&g.path),
                    &Points2D::update_fields()
                        .with_colors([Color::from_u32(g.default_color)])
                        .with_radii([Radius::new_scene_units(g.default_radius_m)]),
                )?;
                let arch = Points2D::update_fields()
                    .with_positions(g.points.iter().map(|&q| Position2D::from(screen(q))));
                rec.send_columns(
                    p(&g.path),
                    times(),
                    arch.columns(std::iter::repeat_n(k, n))?,
                )?;
            }
        }
    }
    for s in &trace.statics {
        rec.log_static(
            p(&s.path),
            &Points2D::new(s.points.iter().map(|&q| screen(q)))
                .with_labels(s.labels.clone())
                .with_colors([Color::from_u32(s.color)])
                .with_radii([Radius::new_scene_units(s.radius_m)]),
        )?;
    }
    for e in &trace.events {
        rec.set_duration_secs("sim_time", e.time_s);
        rec.set_time_sequence("step", e.step);
        rec.log(p("events"), &TextLog::new(e.text.clone()))?;
    }
    if prefix.is_empty() {
        if let Some(layout) = &trace.layout {
            Blueprint::new(container(layout))
                .with_time_panel(
                    TimePanel::new()
                        .with_timeline("sim_time")
                        .with_play_state(PlayState::Paused),
                )
                .send(rec, BlueprintActivation::default())?;
        }
    }
    Ok(())
}

/// Turns a [`Layout`] into a Rerun blueprint container.
pub fn container(layout: &Layout) -> ContainerLike {
    match layout {
        Layout::Horizontal(items, shares) => {
            let h = Horizontal::new(items.iter().map(container));
            if shares.is_empty() {
                h.into()
            } else {
                h.with_column_shares(shares.clone()).into()
            }
        }
        Layout::Vertical(items) => Vertical::new(items.iter().map(container)).into(),
        Layout::Tabs(items) => Tabs::new(items.iter().map(container)).into(),
        Layout::Spatial2D {
            name,
            origin,
            contents,
        } => {
            let view = Spatial2DView::new(name.clone()).with_origin(origin.as_str());
            if contents.is_empty() {
                view.into()
            } else {
                view.with_contents(contents.iter().map(String::as_str))
                    .into()
            }
        }
        Layout::TimeSeries { name, origin } => TimeSeriesView::new(name.clone())
            .with_origin(origin.as_str())
            .into(),
        Layout::TextLog { name, origin } => TextLogView::new(name.clone())
            .with_origin(origin.as_str())
            .into(),
    }
}

/// What an `.rrd` file holds, read back with Rerun's own decoder.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RrdSummary {
    /// Entity paths of the recording (not the blueprint), with the number of rows in each.
    pub entities: std::collections::BTreeMap<String, u64>,
    /// Timelines used by the recording's chunks.
    pub timelines: std::collections::BTreeSet<String>,
    /// Whether a blueprint is stored in the file.
    pub has_blueprint: bool,
}

/// Decodes `path` and summarises it.
pub fn read_rrd(path: &Path) -> Result<RrdSummary> {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::external::re_log_types::{LogMsg, StoreKind};
    let err = |m: String| Error::Write {
        path: path.to_path_buf(),
        message: format!("cannot decode recording: {m}"),
    };
    let file = std::fs::File::open(path).map_err(|source| Error::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let mut summary = RrdSummary::default();
    let messages =
        DecoderApp::decode_eager(std::io::BufReader::new(file)).map_err(|e| err(e.to_string()))?;
    for msg in messages {
        match msg.map_err(|e| err(e.to_string()))? {
            LogMsg::ArrowMsg(store, arrow) => {
                if store.kind() == StoreKind::Blueprint {
                    summary.has_blueprint = true;
                    continue;
                }
                let chunk =
                    rerun::log::Chunk::from_arrow_msg(&arrow).map_err(|e| err(e.to_string()))?;
                *summary
                    .entities
                    .entry(chunk.entity_path().to_string())
                    .or_default() += chunk.num_rows() as u64;
                for t in chunk.timelines().keys() {
                    summary.timelines.insert(t.to_string());
                }
            }
            LogMsg::SetStoreInfo(info) => {
                if info.info.store_id.kind() == StoreKind::Blueprint {
                    summary.has_blueprint = true;
                }
            }
            LogMsg::BlueprintActivationCommand(_) => summary.has_blueprint = true,
        }
    }
    Ok(summary)
}
