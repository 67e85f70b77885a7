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
use crate::trace::{GeometryKind, Layout, Trace, TraceSink};
use re_sdk_types::archetypes::{LineStrips2D, Points2D, Scalars, SeriesLines, TextLog};
use re_sdk_types::components::{Color, LineStrip2D, Position2D, Radius};
use rerun::blueprint::components::PlayState;
use rerun::blueprint::{
    Blueprint, BlueprintActivation, ContainerLike, Horizontal, Spatial2DView, Tabs, TextLogView,
    TimePanel, TimeSeriesView, Vertical,
};
use rerun::log::TimeColumn;
use rerun::{RecordingStream, RecordingStreamBuilder};
use std::ops::Range;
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

/// Writes `trace` to `path` as application `app_id`, atomically, in one go.
pub fn write_rrd(trace: &Trace, app_id: &str, path: &Path) -> Result<()> {
    RrdWriter::create(path, app_id)?.finish(trace)
}

/// An `.rrd` being written while a run goes: each block of samples is copied and handed to a
/// worker thread that logs it, so that encoding runs beside the simulation on another core. The
/// file appears under its name only after [`RrdWriter::finish`].
pub struct RrdWriter {
    tx: Option<std::sync::mpsc::Sender<Block>>,
    /// Blocks the worker is done with, handed back to be freed here: memory is freed by the
    /// thread that allocated it, so the two threads never wait on each other's allocator lock.
    done: std::sync::mpsc::Receiver<Trace>,
    worker: Option<std::thread::JoinHandle<Result<(), String>>>,
    target: std::path::PathBuf,
    file: Option<AtomicFile>,
    sent: usize,
}

enum Block {
    Samples(Trace, bool),
    Finish(Option<Layout>),
}

/// Opens a recording stream for application `app_id` writing to `<path>.partial`; the returned
/// file moves it into place on commit.
pub fn open_recording(path: &Path, app_id: &str) -> Result<(AtomicFile, RecordingStream)> {
    let file = AtomicFile::new(path)?;
    let rec = stream_to(file.partial_path(), path, app_id)?;
    Ok((file, rec))
}

/// A recording stream writing `partial` (errors name `target`).
fn stream_to(partial: &Path, target: &Path, app_id: &str) -> Result<RecordingStream> {
    let err = rr_err(target);
    let app = rerun::external::re_log_types::ApplicationId::try_from(app_id.to_string())
        .map_err(|e| err(format!("invalid application id '{app_id}': {e}")))?;
    RecordingStreamBuilder::new(app)
        .save(partial)
        .map_err(|e| err(e.to_string()))
}

/// Gives the calling thread the lowest scheduling priority (nice 19). The recording threads
/// Rerun spawns from it inherit it, so they run on the core the simulation leaves free and
/// never preempt the simulation (measured on the 20 s passive run: without it the simulation
/// thread was preempted 2–17 times, with it 0–5). Linux only: there the nice value is a
/// per-thread attribute; elsewhere the same call would slow the whole process.
fn background_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: `setpriority` takes plain integers and touches no memory of ours; with
    // `PRIO_PROCESS` and `who = 0` Linux applies it to the calling thread only. A failure
    // leaves the priority unchanged, which is harmless.
    unsafe {
        libc::setpriority(libc::PRIO_PROCESS, 0, 19);
    }
}

impl RrdWriter {
    /// Opens `<path>.partial` for application `app_id`. The stream is opened on the worker
    /// thread, at background priority (see `background_priority`), so that Rerun's own
    /// encoding and writing threads inherit that priority.
    pub fn create(path: &Path, app_id: &str) -> Result<Self> {
        let file = AtomicFile::new(path)?;
        let (partial, target, app) = (
            file.partial_path().to_path_buf(),
            path.to_path_buf(),
            app_id.to_string(),
        );
        let (tx, rx) = std::sync::mpsc::channel::<Block>();
        let (done_tx, done) = std::sync::mpsc::channel::<Trace>();
        let (ready_tx, ready_rx) = std::sync::mpsc::sync_channel::<Result<()>>(1);
        let worker = std::thread::spawn(move || -> Result<(), String> {
            background_priority();
            let rec = match stream_to(&partial, &target, &app) {
                Ok(rec) => {
                    let _ = ready_tx.send(Ok(()));
                    rec
                }
                Err(e) => {
                    // Reported to `create` through `ready`.
                    let _ = ready_tx.send(Err(e));
                    return Ok(());
                }
            };
            let run = || -> Result<(), Dyn> {
                // The blueprint goes out with the first block, while the run goes on, unless
                // the trace has none yet.
                let mut blueprint_sent = false;
                for block in rx {
                    match block {
                        Block::Samples(t, first) => {
                            if first {
                                log_styles(&rec, &t, "")?;
                                if let Some(layout) = &t.layout {
                                    log_blueprint(&rec, layout)?;
                                    blueprint_sent = true;
                                }
                            }
                            log_samples(&rec, &t, "")?;
                            let _ = done_tx.send(t);
                        }
                        Block::Finish(layout) => {
                            if let (Some(layout), false) = (layout, blueprint_sent) {
                                log_blueprint(&rec, &layout)?;
                            }
                            rec.flush_blocking()?;
                            return Ok(());
                        }
                    }
                }
                Err("the run ended without finishing the recording".into())
            };
            run().map_err(|e| e.to_string())
        });
        match ready_rx.recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => {
                let _ = worker.join();
                return Err(e);
            }
            Err(_) => return Err(rr_err(path)("the recording worker stopped".into())),
        }
        Ok(Self {
            tx: Some(tx),
            done,
            worker: Some(worker),
            target: path.to_path_buf(),
            file: Some(file),
            sent: 0,
        })
    }

    fn send(&mut self, block: Block) -> Result<()> {
        // Free what the worker has finished with.
        while self.done.try_recv().is_ok() {}
        let ok = self.tx.as_ref().is_some_and(|tx| tx.send(block).is_ok());
        if ok {
            Ok(())
        } else {
            self.join()
                .and(Err("the recording worker stopped".to_string()))
                .map_err(|m| rr_err(&self.target)(m))
        }
    }

    fn join(&mut self) -> Result<(), String> {
        self.tx = None;
        match self.worker.take().map(|w| w.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err("the recording worker panicked".into()),
            None => Ok(()),
        }
    }

    /// Sends whatever of `trace` has not been sent and the blueprint, waits for the file to be
    /// written, and moves it into place.
    pub fn finish(mut self, trace: &Trace) -> Result<()> {
        if self.sent < trace.len() || self.sent == 0 {
            let first = self.sent == 0;
            self.send(Block::Samples(trace.slice(self.sent..trace.len()), first))?;
        }
        self.send(Block::Finish(trace.layout.clone()))?;
        let target = self.target.clone();
        self.join().map_err(|m| rr_err(&target)(m))?;
        match self.file.take() {
            Some(file) => file.commit(),
            None => Ok(()),
        }
    }
}

impl TraceSink for RrdWriter {
    fn samples(&mut self, trace: &Trace, range: Range<usize>) -> Result<()> {
        if range.is_empty() {
            return Ok(());
        }
        let first = self.sent == 0;
        self.send(Block::Samples(trace.slice(range.clone()), first))?;
        self.sent = self.sent.max(range.end);
        Ok(())
    }

    fn beside(&self, name: &std::path::Path) -> std::path::PathBuf {
        match self.target.parent() {
            Some(dir) if !name.is_absolute() => dir.join(name),
            _ => name.to_path_buf(),
        }
    }
}

impl Drop for RrdWriter {
    fn drop(&mut self) {
        // An unfinished recording: stop the worker; the partial file is removed by AtomicFile.
        let _ = self.join();
    }
}

type Dyn = Box<dyn std::error::Error>;

fn prefixed(prefix: &str, path: &str) -> String {
    if prefix.is_empty() {
        path.to_string()
    } else {
        format!("{prefix}/{path}")
    }
}

/// The static parts: series styles, fixed track styles, static geometry.
fn log_styles(rec: &RecordingStream, trace: &Trace, prefix: &str) -> Result<(), Dyn> {
    log_styles_as(rec, trace, prefix, None)
}

/// Logs `trace` under `prefix` as run `label` number `index` of a comparison: series are
/// labelled `<label> · <series>` and shaded per run so overlaid runs can be told apart.
pub fn log_run(
    rec: &RecordingStream,
    trace: &Trace,
    prefix: &str,
    label: &str,
    index: usize,
) -> Result<(), Dyn> {
    log_styles_as(rec, trace, prefix, Some((label, index)))?;
    log_samples(rec, trace, prefix)
}

/// Darkens an RGBA colour for run `index` (run 0 unchanged).
fn shade(color: u32, index: usize) -> u32 {
    let f = [1.0, 0.55, 1.35, 0.35, 1.6][index % 5];
    let ch = |shift: u32| -> u32 {
        let c = ((color >> shift) & 0xff) as f64;
        let v = if f <= 1.0 {
            c * f
        } else {
            c + (255.0 - c) * (f - 1.0)
        };
        (v.round().clamp(0.0, 255.0) as u32) << shift
    };
    ch(24) | ch(16) | ch(8) | (color & 0xff)
}

fn log_styles_as(
    rec: &RecordingStream,
    trace: &Trace,
    prefix: &str,
    run: Option<(&str, usize)>,
) -> Result<(), Dyn> {
    for (path, members) in trace.series_groups() {
        let names = members.iter().map(|s| match run {
            Some((name, _)) => format!("{name} · {}", s.label),
            None => s.label.clone(),
        });
        let colors = members.iter().map(|s| {
            Color::from_u32(match run {
                Some((_, i)) => shade(s.color, i),
                None => s.color,
            })
        });
        rec.log_static(
            prefixed(prefix, path),
            &SeriesLines::new()
                .with_colors(colors)
                .with_names(names)
                .with_widths(std::iter::repeat_n(1.5f32, members.len())),
        )?;
    }
    for g in trace.geometry.iter().filter(|g| g.colors.is_empty()) {
        let path = prefixed(prefix, &g.path);
        let colors = g.default_colors.iter().map(|&c| Color::from_u32(c));
        let radii = g
            .default_radii_m
            .iter()
            .map(|&r| Radius::new_scene_units(r));
        match g.kind {
            GeometryKind::Strip { .. } => rec.log_static(
                path,
                &LineStrips2D::update_fields()
                    .with_colors(colors)
                    .with_radii(radii),
            )?,
            GeometryKind::Points => rec.log_static(
                path,
                &Points2D::update_fields()
                    .with_colors(colors)
                    .with_radii(radii),
            )?,
        }
    }
    for s in &trace.static_strips {
        rec.log_static(
            prefixed(prefix, &s.path),
            &LineStrips2D::new(
                s.strips
                    .iter()
                    .map(|strip| LineStrip2D::from_iter(strip.iter().map(|&q| screen(q)))),
            )
            .with_colors([Color::from_u32(s.color)])
            .with_radii([Radius::new_scene_units(s.radius_m)]),
        )?;
    }
    for s in &trace.statics {
        rec.log_static(
            prefixed(prefix, &s.path),
            &Points2D::new(s.points.iter().map(|&q| screen(q)))
                .with_labels(s.labels.clone())
                .with_colors([Color::from_u32(s.color)])
                .with_radii([Radius::new_scene_units(s.radius_m)]),
        )?;
    }
    Ok(())
}

/// Every sample of every series and track of `trace` (a whole trace or a slice of one),
/// column-wise, and its events. One chunk per entity: a plot's series are the instances of one
/// scalar entity, a track's strips (or points) the instances of one geometry entity, because a
/// chunk's fixed encoding cost, not its rows, is most of what a recording costs.
fn log_samples(rec: &RecordingStream, trace: &Trace, prefix: &str) -> Result<(), Dyn> {
    trace.check()?;
    let n = trace.len();
    let times = || {
        [
            TimeColumn::new_duration_secs("sim_time", trace.time_s.iter().copied()),
            TimeColumn::new_sequence("step", trace.step.iter().copied()),
        ]
    };
    for (path, members) in trace.series_groups() {
        let k = members.len();
        let values = (0..n).flat_map(|i| members.iter().map(move |s| s.values[i]));
        rec.send_columns(
            prefixed(prefix, path),
            times(),
            Scalars::new(values).columns(std::iter::repeat_n(k, n))?,
        )?;
    }
    for g in &trace.geometry {
        let path = prefixed(prefix, &g.path);
        let colors = g.colors.iter().map(|&c| Color::from_u32(c));
        let radii = g.radii_m.iter().map(|&r| Radius::new_scene_units(r));
        let styled = !g.colors.is_empty();
        let lengths = std::iter::repeat_n(g.instances(), n);
        match g.kind {
            GeometryKind::Strip { strips } => {
                let per = (g.points_per_sample / strips.max(1)).max(1);
                let strips: Vec<LineStrip2D> = g
                    .points
                    .chunks(per)
                    .map(|c| LineStrip2D::from_iter(c.iter().map(|&q| screen(q))))
                    .collect();
                let mut arch = LineStrips2D::update_fields().with_strips(strips);
                if styled {
                    arch = arch.with_colors(colors).with_radii(radii);
                }
                rec.send_columns(path, times(), arch.columns(lengths)?)?;
            }
            GeometryKind::Points => {
                let mut arch = Points2D::update_fields()
                    .with_positions(g.points.iter().map(|&q| Position2D::from(screen(q))));
                if styled {
                    arch = arch.with_colors(colors).with_radii(radii);
                }
                rec.send_columns(path, times(), arch.columns(lengths)?)?;
            }
        }
    }
    // A slice of a trace holds its own events (see `Trace::slice`).
    for e in &trace.events {
        rec.set_duration_secs("sim_time", e.time_s);
        rec.set_time_sequence("step", e.step);
        rec.log(prefixed(prefix, "events"), &TextLog::new(e.text.clone()))?;
    }
    Ok(())
}

/// Sends `layout` as the recording's default blueprint.
pub fn log_blueprint(rec: &RecordingStream, layout: &Layout) -> Result<(), Dyn> {
    Blueprint::new(container(layout))
        .with_time_panel(
            TimePanel::new()
                .with_timeline("sim_time")
                .with_play_state(PlayState::Paused),
        )
        .send(rec, BlueprintActivation::default())?;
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
        Layout::TimeSeriesOf { name, contents } => TimeSeriesView::new(name.clone())
            .with_contents(contents.iter().map(String::as_str))
            .into(),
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
    /// For each entity, its temporal (non-static) components, e.g. `Scalars:scalars`, with
    /// their instances summed over all rows.
    pub instances: std::collections::BTreeMap<String, std::collections::BTreeMap<String, u64>>,
    /// Timelines used by the recording's chunks.
    pub timelines: std::collections::BTreeSet<String>,
    /// Whether a blueprint is stored in the file.
    pub has_blueprint: bool,
}

/// Decodes `path` and summarises it.
pub fn read_rrd(path: &Path) -> Result<RrdSummary> {
    use re_log_encoding::DecoderApp;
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
                let entity = chunk.entity_path().to_string();
                *summary.entities.entry(entity.clone()).or_default() += chunk.num_rows() as u64;
                if !chunk.is_static() {
                    use rerun::external::arrow::array::Array as _;
                    let counts = summary.instances.entry(entity).or_default();
                    for column in chunk.components().values() {
                        *counts
                            .entry(column.descriptor.component.to_string())
                            .or_default() += column.list_array.values().len() as u64;
                    }
                }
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
