//! Faults during a run: a divergence or a Ctrl-C stops the run with an error naming what
//! happened; what was recorded is kept, marked incomplete, and the exit is non-zero. And the
//! same scenario and seed give byte-identical outputs.

mod common;

use std::process::{Command, Stdio};

fn rehabsim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rehabsim"))
}

#[test]
fn a_divergence_stops_the_run_and_keeps_what_it_recorded_marked_incomplete() {
    let dir = tempfile::tempdir().unwrap();
    let o = rehabsim()
        .current_dir(dir.path())
        .arg("run")
        .arg(common::repo("scenarios/cable_leg_passive.toml"))
        // A speed bound the leg exceeds within a fraction of a second: the injected divergence.
        .args(["--set", "physics.max_joint_speed_radps=0.8"])
        .args(["--rrd", "d.rrd", "--csv", "d.csv", "--json", "d.json"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("diverged at t = ")
            && stderr.contains("joint 'hip' speed")
            && stderr.contains("rad/s"),
        "{stderr}"
    );
    assert!(stderr.contains("max_joint_speed_radps = 0.8") && !stderr.contains("panicked"));
    let csv = std::fs::read_to_string(dir.path().join("d.csv")).unwrap();
    assert!(csv
        .lines()
        .last()
        .unwrap()
        .starts_with("# INCOMPLETE: diverged"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("d.json")).unwrap()).unwrap();
    assert!(json["incomplete"].as_str().unwrap().contains("diverged"));
    assert!(json["physics_steps"].as_u64().unwrap() < 20_000);
    // The partial recording opens, with the leg and the final event.
    let s = rehabsim::record::rerun::read_rrd(&dir.path().join("d.rrd")).unwrap();
    assert!(s.entities.contains_key("/leg/body/segments") && s.entities.contains_key("/events"));
}

#[test]
fn ctrl_c_midway_leaves_no_output_that_looks_complete() {
    let dir = tempfile::tempdir().unwrap();
    let child = rehabsim()
        .current_dir(dir.path())
        .arg("run")
        .arg(common::repo("scenarios/cable_leg_passive.toml"))
        .args(["--set", "scenario.duration_s=3000"])
        .args(["--rrd", "i.rrd", "--csv", "i.csv"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{stderr}");
    assert!(
        stderr.contains("interrupted") && !stderr.contains("panicked"),
        "{stderr}"
    );
    // Either nothing under the final names, or files marked incomplete.
    let csv = dir.path().join("i.csv");
    if csv.exists() {
        let text = std::fs::read_to_string(&csv).unwrap();
        assert!(text
            .lines()
            .last()
            .unwrap()
            .starts_with("# INCOMPLETE: interrupted"));
    }
    let rrd = dir.path().join("i.rrd");
    if rrd.exists() {
        rehabsim::record::rerun::read_rrd(&rrd).unwrap();
    }
    assert!(
        !dir.path().join("i.rrd.partial").exists() && !dir.path().join("i.csv.partial").exists()
    );
}

#[test]
fn the_same_scenario_twice_gives_byte_identical_csv_and_metrics() {
    let dir = tempfile::tempdir().unwrap();
    for i in 0..2 {
        let o = rehabsim()
            .current_dir(dir.path())
            .arg("run")
            .arg(common::repo("scenarios/cable_leg_active_assistive.toml"))
            .args([
                "--set",
                "scenario.duration_s=4",
                "--set",
                "sensors.angle_noise_rad=0.001",
            ])
            .args([
                "--no-rrd",
                "--csv",
                &format!("{i}.csv"),
                "--json",
                &format!("{i}.json"),
            ])
            .output()
            .unwrap();
        assert!(o.status.success());
    }
    let read = |f: &str| std::fs::read(dir.path().join(f)).unwrap();
    assert_eq!(read("0.csv"), read("1.csv"));
    let metrics = |f: &str| -> String {
        let v: serde_json::Value = serde_json::from_slice(&read(f)).unwrap();
        serde_json::to_string(&v["metrics"]).unwrap()
    };
    assert_eq!(metrics("0.json"), metrics("1.json"));
}
