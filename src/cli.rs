//! Command-line interface.

use crate::error::{Error, Result};
use crate::metrics::fmt;
use crate::record::{self, AtomicFile};
use crate::robots::{self, RunOutput};
use crate::scenario::Scenario;
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// rehabsim: rehabilitation robots and human limbs co-simulated on rapier, recorded to Rerun.
#[derive(Debug, Parser)]
#[command(name = "rehabsim", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one scenario: print its metrics, write a Rerun recording (and optionally JSON, CSV).
    Run(RunArgs),
    /// Compare a robot's analytic model with the rigid-body physics: trajectories, energy,
    /// convergence order, and the paper's printed matrices against the engine.
    Validate(RunArgs),
    /// Run several scenarios, or variants of one (each `--set` is a variant), side by side.
    Compare(CompareArgs),
    /// Run the Cartesian product of parameter grids in parallel; write results, a summary and
    /// plots. With `--shard K/N`, run one shard of the grid and write its file for
    /// `sweep-merge`.
    Sweep(SweepArgs),
    /// Merge the shard files of a sharded sweep into the outputs of an unsharded one.
    SweepMerge(MergeArgs),
    /// Run a scenario over many subjects drawn from its `[cohort]` section (anthropometry,
    /// impairments, conditions), in parallel or sharded; write subjects.csv, summary.md (mean ±
    /// SD and the rank-sum over subjects) and plots.
    Cohort(crate::cohort::command::CohortArgs),
    /// Inject every fault kind (cables, actuators, sensors, timing, patient) at several onsets
    /// into a scenario, with its safety supervisor on (or `--supervisor off`), in parallel;
    /// write matrix.csv, matrix.md and matrix.png.
    Faults(crate::faults::FaultArgs),
    /// Merge the shard files of a sharded cohort into the outputs of an unsharded one.
    CohortMerge(crate::cohort::command::CohortMergeArgs),
    /// Synthesise the six-bar gait trainer's linkage to normative gait: write its URDF and a
    /// JSON report of every case searched.
    SynthSixbar(crate::robots::sixbar::command::SynthArgs),
    /// Train the six-bar's human-torque estimator (4-32-1, Eqs. 10-12) on data the simulation
    /// generates; write its weights and a training report.
    TrainEstimator(crate::robots::sixbar::training::TrainArgs),
    /// Write a commented starting device (a URDF and a scenario for robot `device`) that runs
    /// as written.
    NewDevice(crate::robots::device::template::NewDeviceArgs),
    /// Write an FMI 2.0 co-simulation FMU of a scenario's plant (the robot, the human, the
    /// sensors), driven by a controller outside (Simulink, Modelica, FMPy) or by its own.
    Fmu(FmuArgs),
}

/// Arguments of `fmu`.
#[derive(Debug, clap::Args)]
pub struct FmuArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// The `.fmu` to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Override a scenario key, e.g. `--set sensors.angle_noise_rad=0.001` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Keep the robot's own controller inside the FMU (then it has no inputs).
    #[arg(long)]
    pub controller_inside: bool,
    /// The FMU's binary (default: librehabsim_fmu.so beside this program, built by
    /// `cargo build --release -p rehabsim-fmu`).
    #[arg(long)]
    pub library: Option<PathBuf>,
}

fn fmu(args: &FmuArgs) -> Result<()> {
    let written = crate::fmi::export::export(&crate::fmi::export::Request {
        scenario: args.scenario.clone(),
        overrides: args.set.clone(),
        out: args.out.clone(),
        mode: match args.controller_inside {
            true => crate::fmi::Mode::Inside,
            false => crate::fmi::Mode::External,
        },
        library: args.library.clone(),
    })?;
    let count = |c| written.layout.refs(c).len();
    use crate::fmi::Causality as C;
    emit(&format!(
        "wrote {} ({} bytes, {} files): {} inputs, {} outputs, {} truth outputs, {} calculated parameters, {} parameters + rrd; communication step a multiple of {} s\n",
        args.out.display(),
        written.bytes,
        written.files.len(),
        count(C::Input),
        count(C::Output),
        count(C::Truth),
        count(C::Constant),
        count(C::Parameter),
        written.layout.period_s
    ));
    Ok(())
}

/// Arguments of `compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// Scenario files (TOML).
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// A variant: the scenario(s) with this override, e.g. `--set controller.kd=10`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Write one recording with every run under `/runs/<name>/`.
    #[arg(long)]
    pub rrd: Option<PathBuf>,
    /// Table format.
    #[arg(long, value_enum, default_value = "markdown")]
    pub format: crate::study::TableFormat,
    /// Parallel runs (default: the machine's cores).
    #[arg(long)]
    pub jobs: Option<usize>,
}

/// Arguments of `sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// The scenario file, or a sweep file (TOML with a `[sweep]` table naming the scenario,
    /// its grid and its ranking metric).
    pub scenario: PathBuf,
    /// A swept parameter: `KEY=V1,V2,...` (repeat for a grid; added to a sweep file's).
    #[arg(long = "grid", value_name = "KEY=V1,V2,...")]
    pub grid: Vec<String>,
    /// Output folder (created): results.csv, summary.md, PNG plots.
    #[arg(long)]
    pub out: PathBuf,
    /// Ranking, recording and parallelism.
    #[command(flatten)]
    pub outputs: SweepOutputArgs,
    /// Run one shard of the grid: `K/N` (K from 0; every N-th cell from the K-th), or `env`
    /// (the batch array task: `SLURM_ARRAY_TASK_ID`/`SLURM_ARRAY_TASK_COUNT`, or
    /// `JOB_COMPLETION_INDEX` with `--shard-count`). Writes `<out>/shard-K-of-N.json`.
    #[arg(long, value_name = "K/N|env")]
    pub shard: Option<String>,
    /// N for `--shard env` where the environment does not say it (Kubernetes).
    #[arg(long, value_name = "N")]
    pub shard_count: Option<usize>,
}

/// Arguments of `sweep-merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The folder the shards wrote into (`sweep --shard K/N --out DIR`).
    pub dir: PathBuf,
    /// Output folder (created): results.csv, summary.md, PNG plots, as an unsharded sweep.
    #[arg(long)]
    pub out: PathBuf,
    /// Merge what is there: report done / total and write the outputs of the cells so far.
    #[arg(long)]
    pub partial: bool,
    /// Ranking, recording and parallelism.
    #[command(flatten)]
    pub outputs: SweepOutputArgs,
}

/// What `sweep` and `sweep-merge` share.
#[derive(Debug, clap::Args)]
pub struct SweepOutputArgs {
    /// Metric that ranks the runs, lower is better (default: the sweep file's, else the first
    /// `ss_max_abs_err_*`).
    #[arg(long)]
    pub metric: Option<String>,
    /// Record the N best runs by `--metric` into `<out>/best.rrd` (simulated again).
    #[arg(long, default_value_t = 0)]
    pub rrd_best: usize,
    /// Parallel runs (default: the machine's cores).
    #[arg(long)]
    pub jobs: Option<usize>,
}

/// Arguments of `run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    /// Where to write the Rerun recording (default: `<scenario name>.rrd` when the scenario
    /// records, which is the default).
    #[arg(long)]
    pub rrd: Option<PathBuf>,
    /// Do not write a recording.
    #[arg(long, conflicts_with = "rrd")]
    pub no_rrd: bool,
    /// Write the metrics as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the time series as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write the robot's table of the run as CSV (ROMRES: sampled like the paper's Appendix B
    /// tables); `run` only.
    #[arg(long)]
    pub table: Option<PathBuf>,
    /// Override a scenario value by its dotted key, e.g. `--set controller.kd=50`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Writes to stdout; a closed pipe (`rehabsim ... | head`) ends the output quietly instead of
/// panicking as `println!` would.
fn emit(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes()).and_then(|_| out.flush());
}

/// Entry point of the binary: parses arguments, runs, prints errors once, sets the exit code.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    crate::interrupt::install();
    let result = match cli.command {
        Command::Run(args) => run(&args),
        Command::Validate(args) => validate(&args),
        Command::Compare(args) => compare(&args),
        Command::Sweep(args) => sweep(&args),
        Command::SweepMerge(args) => sweep_merge(&args),
        Command::Cohort(args) => crate::cohort::command::cohort(&args, jobs(args.jobs), &emit),
        Command::Faults(args) => crate::faults::command(&args, jobs(args.jobs), &emit),
        Command::CohortMerge(args) => crate::cohort::command::merge(&args, &emit),
        Command::SynthSixbar(args) => crate::robots::sixbar::command::synth(&args),
        Command::TrainEstimator(args) => crate::robots::sixbar::training::command(&args),
        Command::NewDevice(args) => crate::robots::device::template::command(&args),
        Command::Fmu(args) => fmu(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The result of `run` with its timing.
pub struct Timed {
    /// The run.
    pub output: RunOutput,
    /// Wall time of the simulation loop and recording (and of the wait for a faulted
    /// scenario's healthy run, [`robots::prepare_concurrent`]), s.
    pub wall_time_s: f64,
}

/// Prepares a scenario, runs it and writes its recording; times the run and the recording.
pub fn run_and_record(scenario: &Scenario, rrd: Option<&Path>, keep_trace: bool) -> Result<Timed> {
    let (prepared, healthy) = robots::prepare_concurrent(scenario)?;
    record_prepared(prepared.as_ref(), scenario, rrd, keep_trace, healthy)
}

/// Runs a prepared scenario and writes its recording; times both. With `healthy` (the check
/// of [`robots::prepare_concurrent`]), the recording is kept only once that check has passed:
/// its error is the run's, and no recording is left.
pub fn record_prepared(
    prepared: &dyn robots::Prepared,
    scenario: &Scenario,
    rrd: Option<&Path>,
    keep_trace: bool,
    healthy: Option<robots::HealthyCheck>,
) -> Result<Timed> {
    let app = format!("rehabsim/{}", scenario.meta.name);
    let mut writer = rrd
        .map(|p| record::rerun::RrdWriter::create(p, &app))
        .transpose()?;
    let start = Instant::now();
    let sink = writer
        .as_mut()
        .map(|w| w as &mut dyn crate::trace::TraceSink);
    let output = prepared.run(keep_trace || rrd.is_some(), sink);
    // The recording is kept only once the healthy run has passed its supervisor; a
    // mis-configured supervisor is the error to report even when the faulted run failed.
    if let Some(h) = healthy {
        h.wait()?;
    }
    let output = output?;
    if let Some(w) = writer {
        w.finish(&output.trace)?;
    }
    Ok(Timed {
        output,
        wall_time_s: start.elapsed().as_secs_f64(),
    })
}

/// The JSON report of a run.
pub fn json_report(t: &Timed) -> serde_json::Value {
    let mut v = serde_json::json!({
        "scenario": t.output.scenario,
        "robot": t.output.robot,
        "sim_time_s": t.output.sim_time_s,
        "wall_time_s": t.wall_time_s,
        "physics_steps": t.output.physics_steps,
        "metrics": t.output.metrics.to_json(),
    });
    if let (Some(why), Some(map)) = (&t.output.incomplete, v.as_object_mut()) {
        map.insert("incomplete".into(), serde_json::Value::String(why.clone()));
    }
    v
}

/// The recording to write: `--rrd FILE`, none with `--no-rrd`, else `<scenario name>.rrd` when
/// `by_default`.
fn rrd_path(args: &RunArgs, scenario: &Scenario, by_default: bool) -> Option<PathBuf> {
    match (&args.rrd, args.no_rrd) {
        (Some(p), _) => Some(p.clone()),
        (None, true) => None,
        (None, false) if by_default => Some(PathBuf::from(format!("{}.rrd", scenario.meta.name))),
        (None, false) => None,
    }
}

/// Writes `value` as pretty JSON to `path`, atomically.
fn write_json(path: &Path, value: &serde_json::Value) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Error::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    AtomicFile::new(path)?.write_all(text.as_bytes())
}

fn run(args: &RunArgs) -> Result<()> {
    let scenario = Scenario::load(&args.scenario, &args.set)?;
    // Fail on unwritable outputs before spending time on the simulation.
    for p in [&args.json, &args.csv, &args.table].into_iter().flatten() {
        AtomicFile::new(p)?;
    }
    let (prepared, healthy) = robots::prepare_concurrent(&scenario)?;
    if args.table.is_some() && !prepared.has_table() {
        return Err(scenario.error(format!(
            "--table: robot '{}' has no table of its runs",
            scenario.meta.robot
        )));
    }
    let rrd = rrd_path(args, &scenario, prepared.record_by_default());
    let timed = record_prepared(
        prepared.as_ref(),
        &scenario,
        rrd.as_deref(),
        args.csv.is_some() || args.table.is_some(),
        healthy,
    )
    .map_err(|e| of_scenario(&scenario, e))?;
    emit(&table(&timed));
    if let Some(p) = &rrd {
        emit(&format!("recording: {}\n", p.display()));
    }
    if let Some(p) = &args.json {
        write_json(p, &json_report(&timed))?;
    }
    if let Some(p) = &args.csv {
        record::csv::write_csv(&timed.output.trace, timed.output.incomplete.as_deref(), p)?;
    }
    if let (Some(p), Some(mut text)) = (&args.table, prepared.table(&timed.output)) {
        if let Some(why) = &timed.output.incomplete {
            text.push_str(&format!("# INCOMPLETE: {why}\n"));
        }
        AtomicFile::new(p)?.write_all(text.as_bytes())?;
        emit(&format!("table: {}\n", p.display()));
    }
    match &timed.output.incomplete {
        Some(why) => Err(Error::Simulation(format!(
            "the run stopped early ({why}); what it recorded is kept and marked incomplete"
        ))),
        None => Ok(()),
    }
}

/// The metrics as a Markdown table, with the published figures beside them.
pub fn table(t: &Timed) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let o = &t.output;
    let _ = writeln!(
        s,
        "scenario {} (robot {}): {} s simulated in {} physics steps, wall {:.3} s",
        o.scenario,
        o.robot,
        fmt(o.sim_time_s),
        o.physics_steps,
        t.wall_time_s
    );
    let rows = o.metrics.rows();
    let width = rows.iter().map(|(k, _)| k.len()).max().unwrap_or(6).max(6);
    let has_ref = !o.reference.is_empty();
    let rule = "-".repeat(width + 2);
    if has_ref {
        let _ = writeln!(
            s,
            "| {:width$} | {:>12} | {:>12} |",
            "metric", "rehabsim", "paper"
        );
        let _ = writeln!(s, "|{rule}|{}|{}|", "-".repeat(14), "-".repeat(14));
    } else {
        let _ = writeln!(s, "| {:width$} | {:>12} |", "metric", "value");
        let _ = writeln!(s, "|{rule}|{}|", "-".repeat(14));
    }
    for (k, v) in rows {
        if has_ref {
            let r = o
                .reference
                .iter()
                .find(|(rk, _)| *rk == k)
                .map(|(_, x)| fmt(*x))
                .unwrap_or_default();
            let _ = writeln!(s, "| {k:width$} | {v:>12} | {r:>12} |");
        } else {
            let _ = writeln!(s, "| {k:width$} | {v:>12} |");
        }
    }
    s
}

/// A simulation's failure, said of the scenario that ran it.
fn of_scenario(scenario: &Scenario, e: Error) -> Error {
    match e {
        Error::Simulation(m) => scenario.error(format!("simulation failed: {m}")),
        other => other,
    }
}

fn validate(args: &RunArgs) -> Result<()> {
    let scenario = Scenario::load(&args.scenario, &args.set)?;
    if args.table.is_some() {
        return Err(scenario.error("--table is an option of `run`, not of `validate`"));
    }
    let rrd = rrd_path(args, &scenario, true);
    for p in [&args.json, &args.csv, &rrd].into_iter().flatten() {
        AtomicFile::new(p)?;
    }
    let (report, model) = robots::validate(&scenario).map_err(|e| of_scenario(&scenario, e))?;
    emit(&report.text());
    if let Some(p) = &rrd {
        record::rerun::write_rrd(
            &report.trace(&model),
            &format!("rehabsim/{}", scenario.meta.name),
            p,
        )?;
        emit(&format!("recording: {}\n", p.display()));
    }
    if let Some(p) = &args.json {
        write_json(p, &report.to_json())?;
    }
    if let Some(p) = &args.csv {
        AtomicFile::new(p)?.write_all(report.to_csv().as_bytes())?;
    }
    Ok(())
}

fn jobs(j: Option<usize>) -> usize {
    j.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    })
}

fn progress(n: usize, what: &str) -> indicatif::ProgressBar {
    let pb = indicatif::ProgressBar::new(n as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{msg} [{bar:40}] {pos}/{len} runs, {elapsed} elapsed, ETA {eta}",
    ) {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_message(what.to_string());
    pb
}

fn compare(args: &CompareArgs) -> Result<()> {
    use crate::study;
    if let Some(p) = &args.rrd {
        AtomicFile::new(p)?;
    }
    let variants = study::compare_variants(&args.scenarios, &args.set)?;
    let pb = progress(variants.len(), "compare");
    let results = study::run_all(&variants, args.rrd.is_some(), jobs(args.jobs), &|| {
        pb.inc(1)
    });
    pb.finish_and_clear();
    emit(&study::metrics_table(&results, args.format));
    if matches!(args.format, study::TableFormat::Markdown) {
        emit(&crate::stats::rank_sum_table(&crate::stats::rank_sums(
            &results,
        )));
    }
    if let Some(p) = &args.rrd {
        study::write_comparison_rrd(&results, "rehabsim/compare", p)?;
        emit(&format!("recording: {}\n", p.display()));
    }
    if crate::interrupt::requested() {
        return Err(Error::Simulation(
            "interrupted (Ctrl-C): the table and recording hold what ran, the rest is marked failed".into(),
        ));
    }
    let failed: Vec<&str> = results
        .iter()
        .filter(|r| r.output.is_err())
        .map(|r| r.name.as_str())
        .collect();
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Error::Simulation(format!(
            "runs failed: {}",
            failed.join(", ")
        )))
    }
}

fn sweep(args: &SweepArgs) -> Result<()> {
    use crate::study;
    let (scenario, grids, file_metric) = match study::read_sweep_file(&args.scenario)? {
        Some((s, mut g, m)) => {
            g.extend(args.grid.iter().cloned());
            (s, g, m)
        }
        None => (args.scenario.clone(), args.grid.clone(), None),
    };
    if grids.is_empty() {
        return Err(Error::Scenario {
            file: args.scenario.display().to_string(),
            message:
                "nothing to sweep: give --grid KEY=V1,V2,... or a sweep file with [[sweep.grid]]"
                    .into(),
        });
    }
    let metric_choice = args.outputs.metric.clone().or(file_metric);
    let grid = study::sweep_grid(&grids)?;
    std::fs::create_dir_all(&args.out).map_err(|e| Error::Write {
        path: args.out.clone(),
        message: e.to_string(),
    })?;
    if let Some(spec) = &args.shard {
        let shard = crate::sweep::Shard::parse(spec, args.shard_count)?;
        let sweep_file = (scenario != args.scenario).then_some(args.scenario.as_path());
        let id = crate::sweep::SweepIdentity {
            grid: grids.clone(),
            scenario: scenario.clone(),
            sweep_file: sweep_file.map(Path::to_path_buf),
            scenario_hash: crate::sweep::scenario_hash(&scenario, sweep_file)?,
            build: crate::sweep::build_id(),
            cells: grid.len(),
        };
        let cells = shard.cells(grid.len());
        let mine: Vec<Vec<(String, String)>> = cells.iter().map(|c| grid[*c].clone()).collect();
        let variants = study::sweep_variants(&scenario, &mine)?;
        let pb = progress(
            variants.len(),
            &format!("shard {}/{}", shard.index, shard.count),
        );
        let results = study::run_all(&variants, false, jobs(args.outputs.jobs), &|| pb.inc(1));
        pb.finish_and_clear();
        let path = crate::sweep::write_shard(&args.out, shard, &id, &cells, &results)?;
        let failed = results.iter().filter(|r| r.output.is_err()).count();
        emit(&format!(
            "shard {}/{}: {} of {} cells ({failed} failed), wrote {}\n",
            shard.index,
            shard.count,
            cells.len(),
            grid.len(),
            path.display()
        ));
        return Ok(());
    }
    let variants = study::sweep_variants(&scenario, &grid)?;
    let pb = progress(variants.len(), "sweep");
    let results = study::run_all(&variants, false, jobs(args.outputs.jobs), &|| pb.inc(1));
    pb.finish_and_clear();
    let cells: Vec<Option<study::RunResult>> = results.into_iter().map(Some).collect();
    crate::sweep::write_outputs(
        &cells,
        &|rows: &[usize]| Ok(rows.iter().map(|i| variants[*i].clone()).collect()),
        &crate::sweep::Outputs {
            out: &args.out,
            grids: &grids,
            metric: metric_choice,
            rrd_best: args.outputs.rrd_best,
            jobs: jobs(args.outputs.jobs),
        },
        &emit,
    )
}

fn sweep_merge(args: &MergeArgs) -> Result<()> {
    use crate::study;
    let merged = crate::sweep::merge(&args.dir, args.partial)?;
    let id = &merged.identity;
    let grid = study::sweep_grid(&id.grid)?;
    let done: Vec<usize> = (0..merged.results.len())
        .filter(|&c| merged.results[c].is_some())
        .collect();
    emit(&format!(
        "{} shard files: {} of {} cells done\n",
        merged.shards.len(),
        done.len(),
        grid.len()
    ));
    if done.is_empty() {
        return Ok(());
    }
    // The sweep file's ranking metric, when the sweep came from one and it is still there.
    let file_metric = match &id.sweep_file {
        Some(f) => study::read_sweep_file(f)
            .ok()
            .flatten()
            .and_then(|(_, _, m)| m),
        None => None,
    };
    std::fs::create_dir_all(&args.out).map_err(|e| Error::Write {
        path: args.out.clone(),
        message: e.to_string(),
    })?;
    crate::sweep::write_outputs(
        &merged.results,
        &|rows: &[usize]| {
            let cells: Vec<Vec<(String, String)>> =
                rows.iter().map(|r| grid[done[*r]].clone()).collect();
            study::sweep_variants(&id.scenario, &cells)
        },
        &crate::sweep::Outputs {
            out: &args.out,
            grids: &id.grid,
            metric: args.outputs.metric.clone().or(file_metric),
            rrd_best: args.outputs.rrd_best,
            jobs: jobs(args.outputs.jobs),
        },
        &emit,
    )
}
