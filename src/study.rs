//! Scenario comparisons and parameter sweeps, for every robot.
//!
//! - [`Variant`]s are scenarios with `--set` overrides applied, each with a name.
//! - [`run_all`] runs them in parallel (rayon) with an optional progress bar; a failed run is a
//!   result holding its error, not a failure of the study.
//! - [`metrics_table`] puts the runs side by side (a column per run, a row per metric);
//!   [`write_comparison_rrd`] writes one recording with every run under `/runs/<name>/` on the
//!   same timelines, with a layout that overlays their plots and shows their geometry side by side.
//! - [`sweep_grid`] expands `--grid KEY=V1,V2,...` options into the Cartesian product.

use crate::error::{Error, Result};
use crate::metrics::{fmt, Metrics};
use crate::robots::{self, RunOutput};
use crate::scenario::Scenario;
use crate::trace::Layout;
use rayon::prelude::*;
use std::path::Path;

/// One scenario with its overrides.
#[derive(Clone, Debug)]
pub struct Variant {
    /// Name shown in tables and entity paths.
    pub name: String,
    /// The overrides that make it (`KEY=VALUE`), for tables.
    pub overrides: Vec<(String, String)>,
    /// The loaded scenario.
    pub scenario: Scenario,
}

/// A run of a variant.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// The variant's name.
    pub name: String,
    /// Its overrides.
    pub overrides: Vec<(String, String)>,
    /// The output, or the error that stopped it.
    pub output: std::result::Result<RunOutput, String>,
}

fn entity_name(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn split(assignment: &str) -> Result<(String, String)> {
    assignment
        .split_once('=')
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .ok_or_else(|| Error::Scenario {
            file: "--set".into(),
            message: format!("'{assignment}': expected KEY=VALUE"),
        })
}

/// The variants of `rehabsim compare`: every scenario file, and for every `--set` one variant
/// of each file with that override (files alone when there is no `--set`).
pub fn compare_variants(paths: &[std::path::PathBuf], sets: &[String]) -> Result<Vec<Variant>> {
    let mut out = Vec::new();
    for path in paths {
        if sets.is_empty() {
            let scenario = Scenario::load(path, &[])?;
            out.push(Variant {
                name: scenario.meta.name.clone(),
                overrides: Vec::new(),
                scenario,
            });
        }
        for set in sets {
            let (k, v) = split(set)?;
            let scenario = Scenario::load(path, std::slice::from_ref(set))?;
            let short = k.rsplit('.').next().unwrap_or(&k).to_string();
            let name = if paths.len() > 1 {
                format!("{}_{short}={v}", scenario.meta.name)
            } else {
                format!("{short}={v}")
            };
            out.push(Variant {
                name,
                overrides: vec![(k, v)],
                scenario,
            });
        }
    }
    dedupe(&mut out);
    Ok(out)
}

fn dedupe(v: &mut [Variant]) {
    for i in 0..v.len() {
        let clashes = (0..i).filter(|&j| v[j].name == v[i].name).count();
        if clashes > 0 {
            v[i].name = format!("{}_{}", v[i].name, clashes + 1);
        }
    }
}

/// The axes of `KEY=V1,V2,...` grids: each key with its values.
pub fn sweep_axes(grids: &[String]) -> Result<Vec<(String, Vec<String>)>> {
    let mut axes = Vec::new();
    for g in grids {
        let (k, vs) = split(g)?;
        let values: Vec<String> = vs
            .split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect();
        if values.is_empty() {
            return Err(Error::Scenario {
                file: "--grid".into(),
                message: format!("'{g}': expected KEY=V1,V2,..."),
            });
        }
        axes.push((k, values));
    }
    Ok(axes)
}

/// Expands `KEY=V1,V2,...` grids into their Cartesian product of override sets.
pub fn sweep_grid(grids: &[String]) -> Result<Vec<Vec<(String, String)>>> {
    let axes = sweep_axes(grids)?;
    let mut product: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for (k, values) in &axes {
        product = product
            .into_iter()
            .flat_map(|p| {
                values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push((k.clone(), v.clone()));
                    q
                })
            })
            .collect();
    }
    Ok(product)
}

/// The variants of a sweep of `path` over `grid` (from [`sweep_grid`]).
pub fn sweep_variants(path: &Path, grid: &[Vec<(String, String)>]) -> Result<Vec<Variant>> {
    grid.iter()
        .map(|sets| {
            let overrides: Vec<String> = sets.iter().map(|(k, v)| format!("{k}={v}")).collect();
            let scenario = Scenario::load(path, &overrides)?;
            let name = sets
                .iter()
                .map(|(k, v)| format!("{}={v}", k.rsplit('.').next().unwrap_or(k)))
                .collect::<Vec<_>>()
                .join(",");
            Ok(Variant {
                name,
                overrides: sets.clone(),
                scenario,
            })
        })
        .collect()
}

/// Runs every variant (in parallel over `jobs` threads), keeping traces when asked. `tick` is
/// called after each run.
pub fn run_all(
    variants: &[Variant],
    keep_trace: bool,
    jobs: usize,
    tick: &(dyn Fn() + Sync),
) -> Vec<RunResult> {
    let run = |v: &Variant| {
        let output = robots::simulate(&v.scenario, keep_trace)
            .map_err(|e| e.to_string())
            .and_then(|o| match &o.incomplete {
                Some(why) => Err(format!("the run stopped early: {why}")),
                None => Ok(o),
            });
        tick();
        RunResult {
            name: v.name.clone(),
            overrides: v.overrides.clone(),
            output,
        }
    };
    in_pool(jobs, || variants.par_iter().map(run).collect())
}

/// Runs `work` on a pool of `jobs` threads (rayon's parallel iterators inside it use them), or
/// on rayon's global pool if a pool cannot be made.
pub fn in_pool<R: Send>(jobs: usize, work: impl FnOnce() -> R + Send) -> R {
    match rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
    {
        Ok(pool) => pool.install(work),
        Err(_) => work(),
    }
}

/// All metric keys (flattened, `key.name` for per-name metrics) in first-seen order.
pub fn metric_keys(results: &[RunResult]) -> Vec<String> {
    let mut keys: Vec<String> = Vec::new();
    for r in results {
        if let Ok(o) = &r.output {
            for (k, _) in o.metrics.rows() {
                if !keys.contains(&k) {
                    keys.push(k);
                }
            }
        }
    }
    keys
}

fn value(m: &Metrics, key: &str) -> Option<String> {
    m.rows().into_iter().find(|(k, _)| k == key).map(|(_, v)| v)
}

/// A number from a flattened metric key.
pub fn number(m: &Metrics, key: &str) -> Option<f64> {
    match key.split_once('.') {
        Some((k, n)) => m.get_named(k, n),
        None => m.get(key),
    }
}

/// Output format of a comparison table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TableFormat {
    /// A Markdown table.
    Markdown,
    /// CSV: a row per metric.
    Csv,
    /// JSON: `{run: {metric: value}}`.
    Json,
}

/// The runs side by side: a column per run, a row per metric.
pub fn metrics_table(results: &[RunResult], format: TableFormat) -> String {
    let keys = metric_keys(results);
    let cell = |r: &RunResult, k: &str| -> String {
        match &r.output {
            Ok(o) => value(&o.metrics, k).unwrap_or_default(),
            Err(_) => "failed".into(),
        }
    };
    match format {
        TableFormat::Markdown => {
            let mut s = String::from("| metric |");
            for r in results {
                s.push_str(&format!(" {} |", r.name));
            }
            s.push_str("\n|---|");
            s.push_str(&"---:|".repeat(results.len()));
            s.push('\n');
            for k in &keys {
                s.push_str(&format!("| {k} |"));
                for r in results {
                    s.push_str(&format!(" {} |", cell(r, k)));
                }
                s.push('\n');
            }
            for r in results {
                if let Err(e) = &r.output {
                    s.push_str(&format!("\n{} failed: {e}\n", r.name));
                }
            }
            s
        }
        TableFormat::Csv => {
            let mut s = String::from("metric");
            for r in results {
                s.push_str(&format!(",{}", csv_field(&r.name)));
            }
            s.push('\n');
            for k in &keys {
                s.push_str(k);
                for r in results {
                    s.push_str(&format!(",{}", csv_field(&cell(r, k))));
                }
                s.push('\n');
            }
            s
        }
        TableFormat::Json => {
            let mut map = serde_json::Map::new();
            for r in results {
                let v = match &r.output {
                    Ok(o) => serde_json::json!({
                        "scenario": o.scenario, "robot": o.robot, "metrics": o.metrics.to_json()
                    }),
                    Err(e) => serde_json::json!({ "error": e }),
                };
                map.insert(r.name.clone(), v);
            }
            serde_json::to_string_pretty(&serde_json::Value::Object(map)).unwrap_or_default()
        }
    }
}

/// Quotes a CSV field when needed.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// A comparison view of one plot lists at most this many curves in its legend before the plot
/// is split into tabs, one per subject (a joint, a cable) with every run.
pub const COMPARISON_LEGEND_MAX: usize = 6;

/// The comparison layout: each spatial view once per run, side by side; each time-series view
/// once, overlaying every run; a plot whose legend would list more than
/// [`COMPARISON_LEGEND_MAX`] curves becomes tabs, one per subject of `subjects` (the plots'
/// subjects, [`crate::trace::Trace::subjects`]; the recording holds one entity per subject,
/// [`crate::trace::Trace::by_subject`]).
pub fn comparison_layout(
    base: &Layout,
    runs: &[String],
    subjects: &[crate::trace::PlotSubjects],
) -> Layout {
    let under = |name: &str, origin: &str| format!("/runs/{name}{origin}");
    let recurse = |items: &Vec<Layout>| {
        items
            .iter()
            .map(|l| comparison_layout(l, runs, subjects))
            .collect()
    };
    match base {
        Layout::Horizontal(items, shares) => Layout::Horizontal(recurse(items), shares.clone()),
        Layout::Vertical(items) => Layout::Vertical(recurse(items)),
        Layout::Tabs(items) => Layout::Tabs(recurse(items)),
        Layout::Spatial2D {
            name,
            origin,
            contents,
        } => Layout::Horizontal(
            runs.iter()
                .map(|r| Layout::Spatial2D {
                    name: format!("{r}: {name}"),
                    origin: under(r, origin),
                    contents: contents.iter().map(|c| under(r, c)).collect(),
                })
                .collect(),
            Vec::new(),
        ),
        Layout::TimeSeries { name, origin } => {
            let plot = subjects.iter().find(|p| p.path == *origin);
            let subs = plot.map_or(&[][..], |p| p.subjects.as_slice());
            let per_run = plot.map_or(0, |p| p.series);
            let curves = |subject: Option<&str>| {
                runs.iter()
                    .map(|r| match subject {
                        Some(s) => format!("{}/{s}/**", under(r, origin)),
                        None => format!("{}/**", under(r, origin)),
                    })
                    .collect()
            };
            if subs.len() > 1 && per_run * runs.len() > COMPARISON_LEGEND_MAX {
                Layout::Tabs(
                    subs.iter()
                        .map(|s| Layout::TimeSeriesOf {
                            name: format!("{name}: {s}"),
                            contents: curves(Some(s)),
                        })
                        .collect(),
                )
            } else {
                Layout::TimeSeriesOf {
                    name: name.clone(),
                    contents: curves(None),
                }
            }
        }
        Layout::TimeSeriesOf { name, contents } => Layout::TimeSeriesOf {
            name: name.clone(),
            contents: runs
                .iter()
                .flat_map(|r| contents.iter().map(move |c| under(r, c)))
                .collect(),
        },
        Layout::TextLog { name, origin } => Layout::Tabs(
            runs.iter()
                .map(|r| Layout::TextLog {
                    name: format!("{r}: {name}"),
                    origin: under(r, origin),
                })
                .collect(),
        ),
    }
}

/// Writes one recording holding every successful run under `/runs/<name>/`, where `<name>` is
/// the run's name with every character other than `[A-Za-z0-9_.-]` replaced by `_` (legends
/// keep the full name).
pub fn write_comparison_rrd(results: &[RunResult], app_id: &str, path: &Path) -> Result<()> {
    let (file, rec) = crate::record::rerun::open_recording(path, app_id)?;
    let err = |m: String| Error::Write {
        path: path.to_path_buf(),
        message: m,
    };
    let mut names = Vec::new();
    let mut layout = None;
    let mut subjects = Vec::new();
    for (i, r) in results.iter().enumerate() {
        if let Ok(o) = &r.output {
            let name = entity_name(&r.name);
            crate::record::rerun::log_run(
                &rec,
                &o.trace.by_subject(),
                &format!("runs/{name}"),
                &r.name,
                i,
            )
            .map_err(|e| err(e.to_string()))?;
            if layout.is_none() {
                layout = o.trace.layout.clone();
                subjects = o.trace.subjects();
            }
            names.push(name);
        }
    }
    if let Some(base) = layout {
        crate::record::rerun::log_blueprint(&rec, &comparison_layout(&base, &names, &subjects))
            .map_err(|e| err(e.to_string()))?;
    }
    rec.flush_blocking().map_err(|e| err(e.to_string()))?;
    drop(rec);
    file.commit()
}

/// One line of a sweep's `results.csv`: swept values, status, then every metric.
pub fn sweep_csv(results: &[RunResult]) -> String {
    let keys = metric_keys(results);
    let swept: Vec<String> = results
        .first()
        .map(|r| r.overrides.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    let mut s = swept.join(",");
    s.push_str(",status");
    for k in &keys {
        s.push(',');
        s.push_str(k);
    }
    s.push_str(",error\n");
    for r in results {
        let vals: Vec<String> = r.overrides.iter().map(|(_, v)| csv_field(v)).collect();
        s.push_str(&vals.join(","));
        match &r.output {
            Ok(o) => {
                s.push_str(",ok");
                for k in &keys {
                    s.push_str(&format!(
                        ",{}",
                        csv_field(&value(&o.metrics, k).unwrap_or_default())
                    ));
                }
                s.push_str(",\n");
            }
            Err(e) => {
                s.push_str(",failed");
                s.push_str(&",".repeat(keys.len()));
                s.push_str(&format!(",{}\n", csv_field(e)));
            }
        }
    }
    s
}

/// `summary.md`: per numeric metric, the runs with the lowest and the highest value.
pub fn sweep_summary(results: &[RunResult], ranking: &str) -> String {
    let keys = metric_keys(results);
    let ok: Vec<(&RunResult, &RunOutput)> = results
        .iter()
        .filter_map(|r| r.output.as_ref().ok().map(|o| (r, o)))
        .collect();
    let mut s = format!(
        "# Sweep summary\n\n{} runs, {} failed. Ranked by `{ranking}` (lower is better).\n\n",
        results.len(),
        results.len() - ok.len()
    );
    let mut ranked: Vec<(&str, f64)> = ok
        .iter()
        .filter_map(|(r, o)| number(&o.metrics, ranking).map(|x| (r.name.as_str(), x)))
        .collect();
    ranked.sort_by(|a, b| a.1.total_cmp(&b.1));
    if let (Some(best), Some(worst)) = (ranked.first(), ranked.last()) {
        s.push_str(&format!(
            "Best: **{}** ({} = {}); worst: **{}** ({}).\n\n",
            best.0,
            ranking,
            fmt(best.1),
            worst.0,
            fmt(worst.1)
        ));
    }
    s.push_str("| metric | lowest | run | highest | run |\n|---|---:|---|---:|---|\n");
    for k in &keys {
        let vals: Vec<(&str, f64)> = ok
            .iter()
            .filter_map(|(r, o)| number(&o.metrics, k).map(|x| (r.name.as_str(), x)))
            .filter(|(_, x)| x.is_finite())
            .collect();
        let lo = vals.iter().min_by(|a, b| a.1.total_cmp(&b.1));
        let hi = vals.iter().max_by(|a, b| a.1.total_cmp(&b.1));
        if let (Some(lo), Some(hi)) = (lo, hi) {
            s.push_str(&format!(
                "| {k} | {} | {} | {} | {} |\n",
                fmt(lo.1),
                lo.0,
                fmt(hi.1),
                hi.0
            ));
        }
    }
    let classes: Vec<(&str, String)> = ok
        .iter()
        .filter_map(|(r, o)| {
            o.metrics
                .get_text("classification")
                .map(|c| (r.name.as_str(), c.to_string()))
        })
        .collect();
    if !classes.is_empty() {
        s.push_str("\n## Classification\n\n| run | class |\n|---|---|\n");
        for (n, c) in classes {
            s.push_str(&format!("| {n} | {c} |\n"));
        }
    }
    for r in results {
        if let Err(e) = &r.output {
            s.push_str(&format!("\n- {} failed: {e}\n", r.name));
        }
    }
    s
}

/// A sweep file: `[sweep] scenario = "...", metric = "...", grid = [{ key, values }]`.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    sweep: SweepSpec,
}

/// The `[sweep]` table of a sweep file.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// The scenario swept (relative to the sweep file).
    pub scenario: String,
    /// Ranking metric (lower is better).
    #[serde(default)]
    pub metric: Option<String>,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The grid axes.
    pub grid: Vec<GridAxis>,
}

/// One axis of a sweep grid.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridAxis {
    /// Dotted scenario key.
    pub key: String,
    /// Values (numbers, strings or booleans, as the key takes).
    pub values: Vec<toml::Value>,
}

/// A sweep file, resolved: the scenario, the grids as `KEY=V1,V2` strings, the ranking metric.
pub type SweepPlan = (std::path::PathBuf, Vec<String>, Option<String>);

/// If `path` is a sweep file, its [`SweepPlan`]; `None` for a plain scenario.
pub fn read_sweep_file(path: &Path) -> Result<Option<SweepPlan>> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let err = |m: String| Error::Scenario {
        file: path.display().to_string(),
        message: m,
    };
    let table: toml::Table = toml::from_str(&text).map_err(|e| err(e.to_string()))?;
    if !table.contains_key("sweep") {
        return Ok(None);
    }
    let file: SweepFile = toml::from_str(&text).map_err(|e| err(e.to_string()))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let grids = file
        .sweep
        .grid
        .iter()
        .map(|a| {
            let vals: Vec<String> = a
                .values
                .iter()
                .map(|v| match v {
                    toml::Value::String(s) => format!("\"{s}\""),
                    other => other.to_string(),
                })
                .collect();
            format!("{}={}", a.key, vals.join(","))
        })
        .collect();
    Ok(Some((
        dir.join(&file.sweep.scenario),
        grids,
        file.sweep.metric,
    )))
}
