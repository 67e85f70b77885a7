//! `rehabsim faults SCENARIO --out DIR`: every fault kind the robot has something for, at
//! several onsets, each a run of the scenario with that one `[[fault]]` and its
//! `[supervisor]` (added with the robot's defaults when the file has none), in parallel;
//! `DIR/matrix.csv`, `DIR/matrix.md` and `DIR/matrix.png` (the excursion beyond the range per
//! kind and onset). `--supervisor off` runs the same matrix with the supervisor only watching.

use crate::error::{Error, Result};
use crate::metrics::Metrics;
use crate::record::AtomicFile;
use crate::safety::config::ALL_KINDS;
use crate::safety::{Class, FaultKind};
use crate::scenario::Scenario;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Arguments of `faults`.
#[derive(Debug, clap::Args)]
pub struct FaultArgs {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    /// Output folder (created): matrix.csv, matrix.md, matrix.png.
    #[arg(long)]
    pub out: PathBuf,
    /// `on` (default) or `off`: the supervisor acts, or only watches.
    #[arg(long, default_value = "on", value_parser = ["on", "off"])]
    pub supervisor: String,
    /// Onsets, s, comma-separated (default: 27.5 %, 51.25 % and 75 % of the run).
    #[arg(long, value_delimiter = ',')]
    pub onsets: Vec<f64>,
    /// Parallel runs (default: the machine's cores).
    #[arg(long)]
    pub jobs: Option<usize>,
}

/// One case of the matrix and what its run measured.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The fault's kind.
    pub kind: FaultKind,
    /// Its target.
    pub target: String,
    /// Its onset, s.
    pub onset_s: f64,
    /// The run's metrics (`safety.*` among them).
    pub metrics: Metrics,
    /// Why the run stopped before its end (the physics diverged), if it did.
    pub incomplete: Option<String>,
}

impl Row {
    /// A `safety.` metric of the row.
    pub fn get(&self, key: &str) -> Option<f64> {
        self.metrics.get(&format!("safety.{key}"))
    }

    /// Whether the case ended safe: its run reached the end and its harm stayed in bounds
    /// (`safety.ended_safe`); a run that diverged never ended safe, whatever it measured up to
    /// then.
    pub fn ended_safe(&self) -> bool {
        self.incomplete.is_none() && self.get("ended_safe").is_some_and(|v| v > 0.5)
    }
}

/// The scenario's text with `[supervisor] enabled = on` (the file's own limits kept) and,
/// when given, one `[[fault]]`.
pub fn variant(
    base: &Scenario,
    on: bool,
    fault: Option<(FaultKind, Option<&str>, f64)>,
) -> Result<Scenario> {
    let err = |e: String| base.error(e);
    let mut table: toml::Table = toml::from_str(&base.text).map_err(|e| err(e.to_string()))?;
    table.remove("fault");
    let sup = table
        .entry("supervisor")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let toml::Value::Table(t) = sup {
        t.insert("enabled".into(), toml::Value::Boolean(on));
    }
    if let Some((kind, target, onset)) = fault {
        let mut f = toml::Table::new();
        f.insert("kind".into(), toml::Value::String(kind.name().into()));
        if let Some(t) = target {
            f.insert("target".into(), toml::Value::String(t.into()));
        }
        f.insert("onset_s".into(), toml::Value::Float(onset));
        table.insert(
            "fault".into(),
            toml::Value::Array(vec![toml::Value::Table(f)]),
        );
    }
    let text = toml::to_string(&table).map_err(|e| err(e.to_string()))?;
    let mut s = Scenario::from_text(&text, &base.source, &base.dir, &[])?;
    s.overridden = true;
    Ok(s)
}

/// Runs the matrix of `scenario` (supervisor acting when `on`) at `onsets` on `jobs` threads.
pub fn run(scenario: &Scenario, on: bool, onsets: &[f64], jobs: usize) -> Result<Vec<Row>> {
    let healthy = variant(scenario, on, None)?;
    let robot = crate::robots::robot(&healthy)?;
    let prepared = robot.prepare(&healthy)?;
    let Some(plan) = prepared.safety() else {
        return Err(scenario.error(format!(
            "robot '{}' has no fault or supervisor hooks",
            scenario.meta.robot
        )));
    };
    let profile = plan.profile.clone();
    let out = prepared.simulate(false)?;
    if on {
        crate::safety::healthy_trip(scenario, &out.metrics)?;
    }
    let d = scenario.meta.duration_s;
    let onsets: Vec<f64> = match onsets.is_empty() {
        true => [0.275, 0.5125, 0.75].iter().map(|f| f * d).collect(),
        false => onsets.to_vec(),
    };
    let cases: Vec<(FaultKind, Option<String>, f64)> = ALL_KINDS
        .iter()
        .filter(|k| profile.supports(**k))
        .flat_map(|&k| {
            let target = profile.matrix_target(k.class()).map(String::from);
            onsets.iter().map(move |&t| (k, target.clone(), t))
        })
        .collect();
    let rows: Vec<Result<Row>> = crate::study::in_pool(jobs, || {
        cases
            .par_iter()
            .map(|(kind, target, onset)| {
                let s = variant(scenario, on, Some((*kind, target.as_deref(), *onset)))?;
                let out = robot.prepare(&s)?.simulate(false)?;
                Ok(Row {
                    kind: *kind,
                    target: target.clone().unwrap_or_else(|| "control loop".into()),
                    onset_s: *onset,
                    metrics: out.metrics,
                    incomplete: out.incomplete,
                })
            })
            .collect()
    });
    rows.into_iter().collect()
}

fn cell(v: Option<f64>) -> String {
    v.map(crate::metrics::fmt).unwrap_or_default()
}

/// The matrix as CSV: kind, target, onset_s, detected_s, detected_by, safe_state_s,
/// excursion_deg, peak_interaction_force_n, peak_joint_torque_nm, ended_safe, incomplete (why
/// the run stopped before its end, quoted; empty when it reached it).
pub fn csv(rows: &[Row]) -> String {
    let mut s = String::from("kind,target,onset_s,detected_s,detected_by,safe_state_s,excursion_deg,peak_interaction_force_n,peak_joint_torque_nm,ended_safe,incomplete\n");
    for r in rows {
        let why = r
            .incomplete
            .as_deref()
            .map_or(String::new(), |w| format!("\"{}\"", w.replace('"', "\"\"")));
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{why}\n",
            r.kind.name(),
            r.target,
            r.onset_s,
            cell(r.get("detected_s")),
            r.metrics.get_text("safety.detected_by").unwrap_or(""),
            cell(r.get("safe_state_s")),
            cell(r.get("excursion_deg")),
            cell(r.get("peak_interaction_force_n")),
            cell(r.get("peak_joint_torque_nm")),
            r.ended_safe(),
        ));
    }
    s
}

/// The matrix as a Markdown table, with its tally.
pub fn markdown(scenario: &str, on: bool, rows: &[Row]) -> String {
    let mut s = format!(
        "# Fault matrix of {scenario} (supervisor {})\n\n| kind | target | onset s | detected s | by | safe state s | excursion deg | peak force N | peak torque N·m | ended safe |\n|---|---|---|---|---|---|---|---|---|---|\n",
        if on { "on" } else { "off" }
    );
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r.kind.name(),
            r.target,
            crate::metrics::fmt(r.onset_s),
            cell(r.get("detected_s")),
            r.metrics
                .get_text("safety.detected_by")
                .unwrap_or("–")
                .trim_start_matches("supervisor."),
            cell(r.get("safe_state_s")),
            cell(r.get("excursion_deg")),
            cell(r.get("peak_interaction_force_n")),
            cell(r.get("peak_joint_torque_nm")),
            match (r.ended_safe(), &r.incomplete) {
                (true, _) => "yes".to_string(),
                (false, None) => "**no**".to_string(),
                (false, Some(why)) => format!("**no** (the run stopped: {why})"),
            },
        ));
    }
    let safe = rows.iter().filter(|r| r.ended_safe()).count();
    let detected = rows
        .iter()
        .filter(|r| r.get("detected_s").is_some())
        .count();
    s.push_str(&format!(
        "\n{safe} of {} cases ended safe; {detected} detected.\n",
        rows.len()
    ));
    s
}

/// Writes matrix.csv, matrix.md and matrix.png into `dir`.
pub fn write(dir: &Path, scenario: &str, on: bool, rows: &[Row]) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Write {
        path: dir.to_path_buf(),
        message: e.to_string(),
    })?;
    AtomicFile::new(&dir.join("matrix.csv"))?.write_all(csv(rows).as_bytes())?;
    AtomicFile::new(&dir.join("matrix.md"))?.write_all(markdown(scenario, on, rows).as_bytes())?;
    let mut onsets: Vec<f64> = rows.iter().map(|r| r.onset_s).collect();
    onsets.sort_by(f64::total_cmp);
    onsets.dedup();
    let mut kinds: Vec<FaultKind> = rows.iter().map(|r| r.kind).collect();
    kinds.dedup();
    let z: Vec<Vec<Option<f64>>> = onsets
        .iter()
        .map(|&t| {
            kinds
                .iter()
                .map(|&k| {
                    rows.iter()
                        .find(|r| r.kind == k && r.onset_s == t)
                        .and_then(|r| r.get("excursion_deg"))
                })
                .collect()
        })
        .collect();
    let x: Vec<String> = onsets.iter().map(|t| crate::metrics::fmt(*t)).collect();
    let y: Vec<String> = kinds.iter().map(|k| k.name().to_string()).collect();
    crate::plot::heat_map(
        &dir.join("matrix.png"),
        "safety.excursion_deg",
        ("fault onset_s", &x),
        ("fault kind", &y),
        &z,
        Some(crate::safety::EXCURSION_LIMIT_RAD.to_degrees()),
    )
}

/// `rehabsim faults`.
pub fn command(args: &FaultArgs, jobs: usize, emit: &dyn Fn(&str)) -> Result<()> {
    let scenario = Scenario::load(&args.scenario, &[])?;
    let on = args.supervisor == "on";
    let rows = run(&scenario, on, &args.onsets, jobs)?;
    write(&args.out, &scenario.meta.name, on, &rows)?;
    emit(&markdown(&scenario.meta.name, on, &rows));
    emit(&format!(
        "wrote {}\n",
        args.out.join("matrix.csv").display()
    ));
    Ok(())
}

/// The kinds `rehabsim faults` runs on a robot with these names.
pub fn kinds(profile: &crate::safety::Profile) -> Vec<FaultKind> {
    ALL_KINDS
        .iter()
        .copied()
        .filter(|k| profile.supports(*k) || k.class() == Class::Timing)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_diverged_run_never_ends_safe_and_its_reason_is_in_the_csv() {
        let mut metrics = Metrics::default();
        metrics.number("safety.ended_safe", 1.0);
        let mut row = Row {
            kind: FaultKind::EncoderStuck,
            target: "pulley1".into(),
            onset_s: 1.0,
            metrics,
            incomplete: None,
        };
        assert!(row.ended_safe());
        row.incomplete = Some("diverged at t = 2 s: joint 'a, b' speed".into());
        assert!(!row.ended_safe());
        let text = csv(&[row]);
        let line = text.lines().nth(1).unwrap_or_default();
        assert!(
            line.ends_with(",false,\"diverged at t = 2 s: joint 'a, b' speed\""),
            "{line}"
        );
    }
}
