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
    let result = match cli.command {
        Command::Run(args) => run(&args),
        Command::Validate(args) => validate(&args),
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
    /// Wall time of the simulation loop and recording, s.
    pub wall_time_s: f64,
}

/// Runs a prepared scenario and writes its recording; times both.
pub fn run_and_record(scenario: &Scenario, rrd: Option<&Path>, keep_trace: bool) -> Result<Timed> {
    let prepared = robots::prepare(scenario)?;
    let app = format!("rehabsim/{}", scenario.meta.name);
    let mut writer = rrd
        .map(|p| record::rerun::RrdWriter::create(p, &app))
        .transpose()?;
    let start = Instant::now();
    let sink = writer
        .as_mut()
        .map(|w| w as &mut dyn crate::trace::TraceSink);
    let output = prepared.simulate_into(keep_trace || rrd.is_some(), sink)?;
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
    serde_json::json!({
        "scenario": t.output.scenario,
        "robot": t.output.robot,
        "sim_time_s": t.output.sim_time_s,
        "wall_time_s": t.wall_time_s,
        "physics_steps": t.output.physics_steps,
        "metrics": t.output.metrics.to_json(),
    })
}

fn run(args: &RunArgs) -> Result<()> {
    let scenario = Scenario::load(&args.scenario, &args.set)?;
    // Fail on unwritable outputs before spending time on the simulation.
    for p in [&args.json, &args.csv].into_iter().flatten() {
        AtomicFile::new(p)?;
    }
    let prepared_records = robots::prepare(&scenario)?.record_by_default();
    let rrd = match (&args.rrd, args.no_rrd) {
        (Some(p), _) => Some(p.clone()),
        (None, true) => None,
        (None, false) if prepared_records => {
            Some(PathBuf::from(format!("{}.rrd", scenario.meta.name)))
        }
        (None, false) => None,
    };
    let timed = run_and_record(&scenario, rrd.as_deref(), args.csv.is_some())?;
    emit(&table(&timed));
    if let Some(p) = &rrd {
        emit(&format!("recording: {}\n", p.display()));
    }
    if let Some(p) = &args.json {
        let text =
            serde_json::to_string_pretty(&json_report(&timed)).map_err(|e| Error::Write {
                path: p.clone(),
                message: e.to_string(),
            })?;
        AtomicFile::new(p)?.write_all(text.as_bytes())?;
    }
    if let Some(p) = &args.csv {
        record::csv::write_csv(&timed.output.trace, p)?;
    }
    Ok(())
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

fn validate(args: &RunArgs) -> Result<()> {
    let scenario = Scenario::load(&args.scenario, &args.set)?;
    let rrd = match (&args.rrd, args.no_rrd) {
        (Some(p), _) => Some(p.clone()),
        (None, true) => None,
        (None, false) => Some(PathBuf::from(format!("{}.rrd", scenario.meta.name))),
    };
    for p in [&args.json, &args.csv, &rrd].into_iter().flatten() {
        AtomicFile::new(p)?;
    }
    let (report, model) = robots::validate(&scenario)?;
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
        let text = serde_json::to_string_pretty(&report.to_json()).map_err(|e| Error::Write {
            path: p.clone(),
            message: e.to_string(),
        })?;
        AtomicFile::new(p)?.write_all(text.as_bytes())?;
    }
    if let Some(p) = &args.csv {
        AtomicFile::new(p)?.write_all(report.to_csv().as_bytes())?;
    }
    Ok(())
}
