//! What a run leaves behind for its observers: sampled time series, geometry and events.
//!
//! A robot's run loop pushes one sample per control step into a [`Trace`]; the recorders
//! (Rerun, CSV) read it afterwards, column by column. Nothing here knows about a robot.
//! [`style`] holds the colours every robot draws with.

pub mod style;

/// A scalar time series.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Rerun entity path of the plot the series belongs to, e.g. `plots/angle_deg`. Series that
    /// share a path are one entity in the recording, one scalar instance each in declaration
    /// order, labelled and coloured per instance (see [`Trace::series_groups`]).
    pub path: String,
    /// CSV column name, with its unit, e.g. `thigh_deg`.
    pub csv_name: String,
    /// Line colour, RGBA.
    pub color: u32,
    /// Short legend label.
    pub label: String,
    /// Samples, one per trace sample.
    pub values: Vec<f64>,
}

impl Series {
    fn clone_empty(&self) -> Series {
        Series {
            path: self.path.clone(),
            csv_name: self.csv_name.clone(),
            color: self.color,
            label: self.label.clone(),
            values: Vec::new(),
        }
    }
}

/// How a geometry track is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GeometryKind {
    /// Line strips: each sample's points split into `strips` strips of equal length.
    Strip {
        /// Strips per sample.
        strips: usize,
    },
    /// Separate points.
    Points,
}

/// Geometry that moves: a fixed number of plane points per sample (m, URDF x–z plane), drawn
/// as one entity whose instances are its strips (or points).
#[derive(Clone, Debug, PartialEq)]
pub struct GeometryTrack {
    /// Rerun entity path.
    pub path: String,
    /// Strips or points.
    pub kind: GeometryKind,
    /// Points per sample, every strip's in turn.
    pub points_per_sample: usize,
    /// All samples' points, concatenated.
    pub points: Vec<[f64; 2]>,
    /// One colour (RGBA) per instance per sample, or empty for `default_colors`.
    pub colors: Vec<u32>,
    /// One radius (m) per instance per sample, or empty for `default_radii_m`.
    pub radii_m: Vec<f32>,
    /// Colours when `colors` is empty: one for every instance, or one per instance.
    pub default_colors: Vec<u32>,
    /// Radii when `radii_m` is empty, m: one for every instance, or one per instance.
    pub default_radii_m: Vec<f32>,
}

impl GeometryTrack {
    fn clone_empty(&self) -> GeometryTrack {
        GeometryTrack {
            path: self.path.clone(),
            kind: self.kind,
            points_per_sample: self.points_per_sample,
            points: Vec::new(),
            colors: Vec::new(),
            radii_m: Vec::new(),
            default_colors: self.default_colors.clone(),
            default_radii_m: self.default_radii_m.clone(),
        }
    }

    /// Instances per sample: strips, or points.
    pub fn instances(&self) -> usize {
        match self.kind {
            GeometryKind::Strip { strips } => strips,
            GeometryKind::Points => self.points_per_sample,
        }
    }
}

/// Geometry that never moves (anchors, the floor), logged once.
#[derive(Clone, Debug, PartialEq)]
pub struct StaticPoints {
    /// Rerun entity path.
    pub path: String,
    /// Points, m.
    pub points: Vec<[f64; 2]>,
    /// One label per point.
    pub labels: Vec<String>,
    /// Colour, RGBA.
    pub color: u32,
    /// Radius, m.
    pub radius_m: f32,
}

/// Line strips that never move (a bed, rails), logged once.
#[derive(Clone, Debug, PartialEq)]
pub struct StaticStrips {
    /// Rerun entity path.
    pub path: String,
    /// The strips, each a polyline, m.
    pub strips: Vec<Vec<[f64; 2]>>,
    /// Colour, RGBA.
    pub color: u32,
    /// Line radius, m.
    pub radius_m: f32,
}

/// A discrete event (a case switch, a warning).
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// When, s.
    pub time_s: f64,
    /// Physics step.
    pub step: i64,
    /// What happened.
    pub text: String,
}

/// A view layout, turned into a Rerun blueprint by the recorder.
#[derive(Clone, Debug, PartialEq)]
pub enum Layout {
    /// Side by side, with relative shares.
    Horizontal(Vec<Layout>, Vec<f32>),
    /// Stacked.
    Vertical(Vec<Layout>),
    /// Tabs.
    Tabs(Vec<Layout>),
    /// A 2D view of the entities under `origin`.
    Spatial2D {
        /// View title.
        name: String,
        /// Entity root.
        origin: String,
        /// Entity queries to show (e.g. `/leg/body/**`); empty for everything under `origin`.
        contents: Vec<String>,
    },
    /// A time-series view of the entities under `origin`.
    TimeSeries {
        /// View title.
        name: String,
        /// Entity root.
        origin: String,
    },
    /// A time-series view of an explicit set of entity queries (e.g. across runs).
    TimeSeriesOf {
        /// View title.
        name: String,
        /// Entity queries, e.g. `/runs/a/plots/error_deg/**`.
        contents: Vec<String>,
    },
    /// A text log view.
    TextLog {
        /// View title.
        name: String,
        /// Entity root.
        origin: String,
    },
}

impl Layout {
    /// A time-series view of the entities under `origin`.
    pub fn time_series(name: &str, origin: &str) -> Layout {
        Layout::TimeSeries {
            name: name.into(),
            origin: origin.into(),
        }
    }

    /// A 2D view of `contents` (entity queries) under `origin`.
    pub fn spatial(name: &str, origin: &str, contents: &[&str]) -> Layout {
        Layout::Spatial2D {
            name: name.into(),
            origin: origin.into(),
            contents: contents.iter().map(|c| c.to_string()).collect(),
        }
    }

    /// A text log view of the entities under `origin`.
    pub fn text_log(name: &str, origin: &str) -> Layout {
        Layout::TextLog {
            name: name.into(),
            origin: origin.into(),
        }
    }
}

/// Everything a run recorded.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// Physics step of each sample.
    pub step: Vec<i64>,
    /// Scalar series.
    pub series: Vec<Series>,
    /// Moving geometry.
    pub geometry: Vec<GeometryTrack>,
    /// Static geometry: points.
    pub statics: Vec<StaticPoints>,
    /// Static geometry: line strips.
    pub static_strips: Vec<StaticStrips>,
    /// Events.
    pub events: Vec<Event>,
    /// The layout the recording should open with.
    pub layout: Option<Layout>,
}

/// Index of a series in a trace.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SeriesId(pub usize);

/// A plot's subjects (see [`Trace::subjects`]).
#[derive(Clone, Debug, PartialEq)]
pub struct PlotSubjects {
    /// The plot's entity path, `/plots/<plot>`.
    pub path: String,
    /// Its subjects, in order.
    pub subjects: Vec<String>,
    /// Its series.
    pub series: usize,
}

/// Index of a geometry track in a trace.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TrackId(pub usize);

impl Trace {
    /// Declares a series (entity path, CSV column, legend label, colour) and returns its id.
    pub fn add_series(&mut self, path: &str, csv_name: &str, label: &str, color: u32) -> SeriesId {
        self.series.push(Series {
            path: path.to_string(),
            csv_name: csv_name.to_string(),
            label: label.to_string(),
            color,
            values: Vec::new(),
        });
        SeriesId(self.series.len() - 1)
    }

    /// Declares one series of plot `plots/<group>` by the naming every robot uses: CSV column
    /// `<name>_<which>_<unit>` (or `<name>_<unit>` when `which` is empty), legend label
    /// `<name> <which>` (or `<name>`).
    pub fn add_plot_series(
        &mut self,
        group: &str,
        unit: &str,
        name: &str,
        which: &str,
        color: u32,
    ) -> SeriesId {
        let (csv, label) = if which.is_empty() {
            (format!("{name}_{unit}"), name.to_string())
        } else {
            (format!("{name}_{which}_{unit}"), format!("{name} {which}"))
        };
        self.add_series(&format!("plots/{group}"), &csv, &label, color)
    }

    /// Memory one sample holds, bytes: its time and step, every series value, every point, a
    /// style per instance of every track, and room for events and the vectors' growth.
    pub fn bytes_per_sample(&self) -> f64 {
        let points: usize = self.geometry.iter().map(|g| g.points_per_sample).sum();
        let instances: usize = self.geometry.iter().map(|g| g.instances()).sum();
        let raw = 16 + 8 * self.series.len() + 16 * points + 8 * instances + 64;
        1.5 * raw as f64
    }

    /// Declares a geometry track of `points_per_sample` points per sample (every strip's in
    /// turn for [`GeometryKind::Strip`]), with default colours and radii (one for all instances,
    /// or one per instance), and returns its id.
    pub fn add_track(
        &mut self,
        path: &str,
        kind: GeometryKind,
        points_per_sample: usize,
        colors: &[u32],
        radii_m: &[f32],
    ) -> TrackId {
        self.geometry.push(GeometryTrack {
            path: path.to_string(),
            kind,
            points_per_sample,
            points: Vec::new(),
            colors: Vec::new(),
            radii_m: Vec::new(),
            default_colors: colors.to_vec(),
            default_radii_m: radii_m.to_vec(),
        });
        TrackId(self.geometry.len() - 1)
    }

    /// The series grouped by entity path, in order of first declaration: each group is one
    /// plot entity whose instances are the listed series.
    pub fn series_groups(&self) -> Vec<(&str, Vec<&Series>)> {
        let mut groups: Vec<(&str, Vec<&Series>)> = Vec::new();
        for s in &self.series {
            match groups.iter_mut().find(|(p, _)| *p == s.path) {
                Some((_, members)) => members.push(s),
                None => groups.push((&s.path, vec![s])),
            }
        }
        groups
    }

    /// A series' subject: the first word of its label ("thigh" of "thigh actual", "cables" of
    /// "cables hip"), made safe for an entity path.
    pub fn subject(label: &str) -> String {
        let word = label.split_whitespace().next().unwrap_or("series");
        word.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    }

    /// This trace with every plot split into one entity per subject
    /// (`plots/<plot>/<subject>`), for comparisons: a view can then show one subject of every
    /// run, and its legend lists a few curves instead of all of them.
    pub fn by_subject(&self) -> Trace {
        let mut t = self.clone();
        for s in &mut t.series {
            s.path = format!("{}/{}", s.path, Trace::subject(&s.label));
        }
        t
    }

    /// Each plot's subjects in order of first declaration, with its number of series.
    pub fn subjects(&self) -> Vec<PlotSubjects> {
        let mut out: Vec<PlotSubjects> = Vec::new();
        for s in &self.series {
            let path = format!("/{}", s.path);
            let subject = Trace::subject(&s.label);
            let i = match out.iter().position(|p| p.path == path) {
                Some(i) => i,
                None => {
                    out.push(PlotSubjects {
                        path,
                        subjects: vec![],
                        series: 0,
                    });
                    out.len() - 1
                }
            };
            out[i].series += 1;
            if !out[i].subjects.contains(&subject) {
                out[i].subjects.push(subject);
            }
        }
        out
    }

    /// Starts a sample at time `t` (s) and physics step `step`.
    pub fn begin_sample(&mut self, t: f64, step: i64) {
        self.time_s.push(t);
        self.step.push(step);
    }

    /// Sets a series' value for the current sample.
    pub fn push(&mut self, id: SeriesId, value: f64) {
        self.series[id.0].values.push(value);
    }

    /// Sets a track's points for the current sample.
    pub fn push_points(&mut self, id: TrackId, points: &[[f64; 2]]) {
        self.geometry[id.0].points.extend_from_slice(points);
    }

    /// Sets the colour and radius of a track's next instance in the current sample (called once
    /// per instance per sample, or never for the track's defaults).
    pub fn push_style(&mut self, id: TrackId, color: u32, radius_m: f32) {
        let g = &mut self.geometry[id.0];
        g.colors.push(color);
        g.radii_m.push(radius_m);
    }

    /// Adds an event.
    pub fn event(&mut self, time_s: f64, step: i64, text: String) {
        self.events.push(Event { time_s, step, text });
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Whether no sample was taken.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// A copy of samples `range` (all declarations, the events of that span; the last block also
    /// takes events after its last sample).
    pub fn slice(&self, range: std::ops::Range<usize>) -> Trace {
        let r = range.clone();
        let (t0, t1) = if r.is_empty() {
            (f64::INFINITY, f64::NEG_INFINITY)
        } else {
            (self.time_s[r.start], self.time_s[r.end - 1])
        };
        let last = r.end == self.len();
        Trace {
            time_s: self.time_s[r.clone()].to_vec(),
            step: self.step[r.clone()].to_vec(),
            series: self
                .series
                .iter()
                .map(|s| Series {
                    values: s.values[r.clone()].to_vec(),
                    ..s.clone_empty()
                })
                .collect(),
            geometry: self
                .geometry
                .iter()
                .map(|g| GeometryTrack {
                    points: g.points[r.start * g.points_per_sample..r.end * g.points_per_sample]
                        .to_vec(),
                    colors: if g.colors.is_empty() {
                        Vec::new()
                    } else {
                        g.colors[r.start * g.instances()..r.end * g.instances()].to_vec()
                    },
                    radii_m: if g.radii_m.is_empty() {
                        Vec::new()
                    } else {
                        g.radii_m[r.start * g.instances()..r.end * g.instances()].to_vec()
                    },
                    ..g.clone_empty()
                })
                .collect(),
            statics: self.statics.clone(),
            static_strips: self.static_strips.clone(),
            events: self
                .events
                .iter()
                .filter(|e| e.time_s >= t0 && (e.time_s <= t1 || (last && e.time_s > t1)))
                .cloned()
                .collect(),
            layout: self.layout.clone(),
        }
    }

    /// Checks that every series and track has one entry per sample.
    pub fn check(&self) -> Result<(), String> {
        let n = self.len();
        for s in &self.series {
            if s.values.len() != n {
                return Err(format!(
                    "series {} has {} of {n} samples",
                    s.path,
                    s.values.len()
                ));
            }
        }
        for g in &self.geometry {
            if g.points.len() != n * g.points_per_sample {
                return Err(format!(
                    "track {} has {} points for {n} samples",
                    g.path,
                    g.points.len()
                ));
            }
            let styles = n * g.instances();
            if (!g.colors.is_empty() || !g.radii_m.is_empty())
                && (g.colors.len() != styles || g.radii_m.len() != styles)
            {
                return Err(format!(
                    "track {} has {} colours and {} radii for {n} samples of {} instances",
                    g.path,
                    g.colors.len(),
                    g.radii_m.len(),
                    g.instances()
                ));
            }
            if let GeometryKind::Strip { strips } = g.kind {
                if strips == 0 || g.points_per_sample % strips != 0 {
                    return Err(format!(
                        "track {} has {} points per sample, not a whole number per strip for {strips} strips",
                        g.path, g.points_per_sample
                    ));
                }
            }
        }
        Ok(())
    }
}

pub use style::rgb;

/// An observer that receives a trace's samples while the run goes, in blocks.
pub trait TraceSink {
    /// Receives samples `range` of `trace` (the series and tracks declared so far are final).
    fn samples(&mut self, trace: &Trace, range: std::ops::Range<usize>) -> crate::Result<()>;

    /// Where a file the run writes beside its recording goes: `name` in the recording's folder
    /// (a sink without a folder leaves `name` as written).
    fn beside(&self, name: &std::path::Path) -> std::path::PathBuf {
        name.to_path_buf()
    }
}

/// Samples per block handed to a [`TraceSink`] during a run.
pub const SINK_BLOCK: usize = 250;

#[cfg(test)]
mod tests {
    use super::*;

    /// A trace with two plots (three series) and a two-strip track styled per strip, `n` samples.
    fn sample_trace(n: usize) -> (Trace, TrackId) {
        let mut t = Trace::default();
        let a = t.add_series("plots/a", "a1", "a1", 1);
        let b = t.add_series("plots/b", "b1", "b1", 2);
        let a2 = t.add_series("plots/a", "a2", "a2", 3);
        let strips = t.add_track("leg", GeometryKind::Strip { strips: 2 }, 4, &[0], &[0.1]);
        for k in 0..n {
            t.begin_sample(k as f64, k as i64);
            t.push(a, k as f64);
            t.push(b, 10.0 + k as f64);
            t.push(a2, 20.0 + k as f64);
            t.push_points(strips, &[[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 0.0]]);
            t.push_style(strips, 100 + 2 * k as u32, 0.01);
            t.push_style(strips, 101 + 2 * k as u32, 0.02);
        }
        (t, strips)
    }

    #[test]
    fn series_sharing_a_path_are_one_group_in_declaration_order() {
        let (t, _) = sample_trace(1);
        let groups: Vec<(&str, Vec<&str>)> = t
            .series_groups()
            .into_iter()
            .map(|(p, m)| (p, m.iter().map(|s| s.label.as_str()).collect()))
            .collect();
        assert_eq!(
            groups,
            vec![("plots/a", vec!["a1", "a2"]), ("plots/b", vec!["b1"])]
        );
    }

    #[test]
    fn a_slice_keeps_each_strips_style_with_its_sample() {
        let (t, id) = sample_trace(4);
        assert_eq!(t.check(), Ok(()));
        let s = t.slice(1..3);
        assert_eq!(s.check(), Ok(()));
        let g = &s.geometry[id.0];
        assert_eq!(g.instances(), 2);
        assert_eq!(g.colors, vec![102, 103, 104, 105]);
        assert_eq!(g.radii_m, vec![0.01, 0.02, 0.01, 0.02]);
        assert_eq!(g.points.len(), 2 * 4);
        assert_eq!(s.series[2].values, vec![21.0, 22.0]);
    }

    #[test]
    fn a_strip_without_its_style_is_refused() {
        let (mut t, id) = sample_trace(2);
        t.begin_sample(2.0, 2);
        for s in 0..3 {
            t.push(SeriesId(s), 0.0);
        }
        t.push_points(id, &[[0.0, 0.0]; 4]);
        t.push_style(id, 7, 0.01); // one style for two strips
        let e = t.check().err().unwrap_or_default();
        assert!(
            e.contains("5 colours and 5 radii for 3 samples of 2 instances"),
            "{e}"
        );
    }
}
