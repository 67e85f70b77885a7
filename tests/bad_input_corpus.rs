//! The bad-input corpus: every file under `tests/bad_inputs/` (URDF and scenario) with the error
//! it must produce, listed in `tests/bad_inputs/expected.toml`. Each runs through the real
//! binary: a non-zero exit, one `error:` line naming the file and what is wrong, no panic, no
//! output left.

mod common;

use serde::Deserialize;
use std::process::Command;

#[derive(Deserialize)]
struct Expected {
    case: Vec<Case>,
}

#[derive(Deserialize)]
struct Case {
    file: String,
    why: String,
    expect: Vec<String>,
    #[serde(default)]
    args: Vec<String>,
    /// The scenario a URDF runs through (default `scenarios/cable_leg_passive.toml`).
    #[serde(default)]
    scenario: Option<String>,
    /// The command the file goes to (default `run`; `cohort` writes into a folder `cohort`).
    #[serde(default)]
    command: Option<String>,
}

#[test]
fn every_bad_input_gets_its_error() {
    let dir = common::repo("tests/bad_inputs");
    let expected: Expected =
        toml::from_str(&std::fs::read_to_string(dir.join("expected.toml")).unwrap()).unwrap();
    assert!(
        expected.case.len() >= 30,
        "the corpus has {} cases",
        expected.case.len()
    );
    // Every file of the corpus is listed, and every listed file exists.
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().to_string()))
        .filter(|n| n != "expected.toml")
        .collect();
    files.sort();
    let mut listed: Vec<String> = expected.case.iter().map(|c| c.file.clone()).collect();
    listed.sort();
    assert_eq!(files, listed);

    let out = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    for case in &expected.case {
        let path = dir.join(&case.file);
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_rehabsim"));
        cmd.current_dir(out.path());
        if case.command.as_deref() == Some("cohort") {
            cmd.arg("cohort").arg(&path).args(["--out", "cohort"]);
            cmd.args(&case.args);
        } else {
            run_args(&mut cmd, case, &path);
        }
        let o = cmd.output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr).to_string();
        let errors = stderr.lines().filter(|l| l.starts_with("error:")).count();
        // Every message names the file it is about, and says what the case expects.
        let missing: Vec<&String> = std::iter::once(&case.file)
            .chain(&case.expect)
            .filter(|e| !stderr.contains(e.as_str()))
            .collect();
        let leftovers: Vec<String> = std::fs::read_dir(out.path())
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().to_string()))
            .collect();
        if o.status.success()
            || stderr.contains("panicked")
            || errors != 1
            || !missing.is_empty()
            || !leftovers.is_empty()
        {
            failures.push(format!(
                "{} ({}): exit {:?}, missing {missing:?}, left {leftovers:?}\n{stderr}",
                case.file,
                case.why,
                o.status.code()
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        expected.case.len(),
        failures.join("\n")
    );
}

/// `run`'s arguments for a case: a URDF through its scenario, a weights file through the
/// six-bar's, a scenario as it is; then the case's own, and every output asked for.
fn run_args(cmd: &mut Command, case: &Case, path: &std::path::Path) {
    cmd.arg("run");
    // A URDF runs through a scenario, and a six-bar estimator's weights file through the
    // scenario that names it.
    let through = if case.file.ends_with(".urdf") {
        Some(("scenarios/cable_leg_passive.toml", "model.urdf"))
    } else if case.file.ends_with(".json") {
        Some(("scenarios/sixbar_active.toml", "estimator.weights"))
    } else {
        None
    };
    match through {
        Some((default, key)) => {
            let scenario = case.scenario.as_deref().unwrap_or(default);
            cmd.arg(common::repo(scenario))
                .arg("--set")
                .arg(format!("{key}=\"{}\"", path.display()));
        }
        None => {
            cmd.arg(path);
        }
    }
    cmd.args(&case.args);
    cmd.args(["--rrd", "out.rrd", "--json", "out.json", "--csv", "out.csv"]);
}
