//! Bad input gets one clear error naming the file and the key or element, a non-zero exit, no
//! panic, and no output file left behind looking complete.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

struct Case {
    dir: tempfile::TempDir,
}

impl Case {
    /// A copy of the passive scenario and the leg URDF in a fresh folder, each patched.
    fn new(
        patch_scenario: impl Fn(String) -> String,
        patch_urdf: impl Fn(String) -> String,
    ) -> Self {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("urdf")).unwrap();
        std::fs::create_dir(dir.path().join("scenarios")).unwrap();
        let urdf = std::fs::read_to_string(common::repo("urdf/cable_leg.urdf")).unwrap();
        std::fs::write(dir.path().join("urdf/cable_leg.urdf"), patch_urdf(urdf)).unwrap();
        let sc = std::fs::read_to_string(common::repo("scenarios/cable_leg_passive.toml")).unwrap();
        std::fs::write(dir.path().join("scenarios/s.toml"), patch_scenario(sc)).unwrap();
        Self { dir }
    }

    fn scenario(&self) -> PathBuf {
        self.dir.path().join("scenarios/s.toml")
    }

    fn run(&self, extra: &[&str]) -> (i32, String) {
        let out = Command::new(env!("CARGO_BIN_EXE_rehabsim"))
            .current_dir(self.dir.path())
            .arg("run")
            .arg(self.scenario())
            .args(["--rrd", "out.rrd", "--json", "out.json", "--csv", "out.csv"])
            .args(extra)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        (out.status.code().unwrap_or(-1), stderr)
    }

    fn assert_fails(&self, extra: &[&str], needles: &[&str]) {
        let (code, stderr) = self.run(extra);
        assert_ne!(code, 0, "should fail: {stderr}");
        assert!(!stderr.contains("panicked"), "panicked: {stderr}");
        assert_eq!(
            stderr.lines().filter(|l| l.starts_with("error:")).count(),
            1,
            "{stderr}"
        );
        for n in needles {
            assert!(stderr.contains(n), "'{n}' not in: {stderr}");
        }
        for f in ["out.rrd", "out.json", "out.csv", "out.rrd.partial"] {
            assert!(!self.dir.path().join(f).exists(), "{f} left behind");
        }
    }
}

fn id(s: String) -> String {
    s
}

/// The scenario shortened to `duration` seconds, its steady-state window from 0.
fn short(s: String, duration: &str) -> String {
    s.replace("duration_s = 20.0", &format!("duration_s = {duration}"))
        .replace("steady_state_from_s = 2.0", "steady_state_from_s = 0.0")
}

#[test]
fn a_good_run_succeeds_and_writes_every_output() {
    let c = Case::new(|s| short(s, "0.5"), id);
    let (code, stderr) = c.run(&[]);
    assert_eq!(code, 0, "{stderr}");
    for f in ["out.rrd", "out.json", "out.csv"] {
        assert!(c.dir.path().join(f).metadata().unwrap().len() > 0, "{f}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(c.dir.path().join("out.json")).unwrap())
            .unwrap();
    assert_eq!(json["robot"], "cable_leg");
    assert_eq!(json["physics_steps"], 500);
    assert!(json["wall_time_s"].as_f64().unwrap() > 0.0);
    assert!(json["metrics"]["peak_force_n"]["cable2"].as_f64().is_some());
}

#[test]
fn missing_scenario_file() {
    let c = Case::new(id, id);
    std::fs::remove_file(c.scenario()).unwrap();
    c.assert_fails(&[], &["s.toml", "cannot read"]);
}

#[test]
fn missing_urdf_file() {
    let c = Case::new(|s| s.replace("cable_leg.urdf", "nope.urdf"), id);
    c.assert_fails(&[], &["nope.urdf", "cannot read"]);
}

#[test]
fn malformed_urdf() {
    let c = Case::new(id, |u| u.replace("</robot>", ""));
    c.assert_fails(&[], &["cable_leg.urdf", "malformed"]);
}

#[test]
fn revolute_axis_out_of_the_plane() {
    let c = Case::new(id, |u| {
        u.replacen("<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 0 1\"/>", 1)
    });
    c.assert_fails(
        &[],
        &["cable_leg.urdf", "joint 'hip'", "normal to the x-z plane"],
    );
}

#[test]
fn joint_on_an_undefined_link() {
    let c = Case::new(id, |u| {
        u.replace("<child link=\"shank\"/>", "<child link=\"shin\"/>")
    });
    c.assert_fails(&[], &["joint 'knee'", "'shin' is not defined"]);
}

#[test]
fn cable_on_an_unknown_frame() {
    let c = Case::new(
        |s| s.replace("attachment = \"cuff_3\"", "attachment = \"cuff_9\""),
        id,
    );
    c.assert_fails(&[], &["s.toml", "cables[2]", "cuff_9", "not a frame"]);
}

#[test]
fn f_min_above_f_max() {
    let c = Case::new(|s| s.replacen("f_min_n = 0.1", "f_min_n = 200.0", 1), id);
    c.assert_fails(
        &[],
        &["s.toml", "cables[0]", "f_min_n = 200", "f_max_n = 100"],
    );
}

#[test]
fn non_positive_physics_step() {
    let c = Case::new(|s| s.replace("dt_s = 0.001", "dt_s = 0.0"), id);
    c.assert_fails(&[], &["s.toml", "physics.dt_s", "positive"]);
    let c = Case::new(|s| s.replace("dt_s = 0.001", "dt_s = -0.001"), id);
    c.assert_fails(&[], &["physics.dt_s"]);
}

#[test]
fn control_period_not_a_multiple_of_the_step() {
    let c = Case::new(|s| s.replace("period_s = 0.01 ", "period_s = 0.0105 "), id);
    c.assert_fails(&[], &["controller.period_s", "whole multiple"]);
}

#[test]
fn unknown_key_and_wrong_type() {
    let c = Case::new(|s| s.replace("kd = 25.0", "kd = 25.0\nkdd = 3.0"), id);
    c.assert_fails(&[], &["s.toml", "kdd"]);
    let c = Case::new(|s| s.replace("kd = 25.0", "kd = \"stiff\""), id);
    c.assert_fails(&[], &["s.toml", "kd"]);
    let c = Case::new(id, id);
    c.assert_fails(&["--set", "controller.gain=3"], &["gain"]);
}

#[test]
fn unknown_robot() {
    let c = Case::new(
        |s| s.replace("robot = \"cable_leg\"", "robot = \"exoskeleton\""),
        id,
    );
    c.assert_fails(&[], &["exoskeleton", "cable_leg"]);
}

#[test]
fn unwritable_output() {
    let c = Case::new(|s| short(s, "0.2"), id);
    let out = Command::new(env!("CARGO_BIN_EXE_rehabsim"))
        .current_dir(c.dir.path())
        .arg("run")
        .arg(c.scenario())
        .args(["--rrd", "no/such/folder/x.rrd", "--json", "out.json"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_ne!(out.status.code(), Some(0));
    assert!(
        stderr.contains("no/such/folder/x.rrd") && stderr.contains("does not exist"),
        "{stderr}"
    );
    assert!(!Path::new(&c.dir.path().join("out.json")).exists());
}

#[test]
fn non_physical_mass() {
    let c = Case::new(id, |u| {
        u.replace("<mass value=\"3.6\"/>", "<mass value=\"-3.6\"/>")
    });
    c.assert_fails(&[], &["link 'shank'", "mass"]);
}
