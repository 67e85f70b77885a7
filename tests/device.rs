//! The device robot: a device from its URDF and scenario alone.

use rehabsim::scenario::Scenario;
use std::path::Path;

fn repo(p: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

#[test]
fn the_five_bar_trainer_reaches_centre_out_within_5_mm_with_its_loop_closed() {
    let s = Scenario::load(&repo("scenarios/device_reaching_passive.toml"), &[]).unwrap();
    let o = rehabsim::robots::simulate(&s, false).unwrap();
    assert!(o.incomplete.is_none());
    let path = o.metrics.get("path_error_rms_mm").unwrap();
    assert!(path <= 5.0, "path error RMS {path} mm");
    let gap = o.metrics.get("loop_gap_max_mm").unwrap();
    assert!(gap <= 0.05, "loop gap {gap} mm");
    assert_eq!(o.metrics.get("movements"), Some(16.0));
    // Minimum-jerk peak speed 1.875 d / T = 0.2625 m/s for 14 cm in 1 s.
    let v = o.metrics.get("peak_speed_mps").unwrap();
    assert!((v - 0.2625).abs() < 0.02, "peak speed {v}");
    assert!(o.metrics.get("interaction_force_rms_n").unwrap() > 0.1);
}

#[test]
fn no_source_file_names_the_trainer() {
    let mut stack = vec![repo("src")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let t = std::fs::read_to_string(&p).unwrap().to_lowercase();
                for name in ["planar_trainer", "five-bar", "five_bar", "fivebar"] {
                    assert!(!t.contains(name), "{} names {name}", p.display());
                }
            }
        }
    }
}

#[test]
fn new_device_writes_files_that_run_and_validate_as_written() {
    let dir = tempfile::tempdir().unwrap();
    let [_, scenario] = rehabsim::robots::device::template::write(dir.path()).unwrap();
    let s = Scenario::load(&scenario, &[]).unwrap();
    let o = rehabsim::robots::simulate(&s, false).unwrap();
    assert!(o.incomplete.is_none());
    for k in ["rms_err_shoulder_deg", "rms_err_elbow_deg"] {
        let e = o.metrics.get(k).unwrap();
        assert!(e < 1.0, "{k} = {e}");
    }
    assert_eq!(o.metrics.get("saturated_fraction"), Some(0.0));
    let (report, _) = rehabsim::robots::validate(&s).unwrap();
    assert!(
        report.max_abs_diff.iter().all(|d| *d < 0.2),
        "{:?}",
        report.max_abs_diff
    );
    let (_, order) = report.convergence.clone().unwrap();
    assert!((0.9..1.1).contains(&order), "order {order}");
    // It refuses to overwrite.
    assert!(rehabsim::robots::device::template::write(dir.path()).is_err());
}

/// `compare` and `sweep` work on a device with no device code of theirs: the passive and the
/// assist-as-needed reaching runs side by side (the assisting run, with the human's own effort
/// and a learning law, tracks worse than the stiff passive one, as the README's figures say),
/// and a sweep of the task stiffness whose path error falls as the stiffness rises (500 N/m
/// against the bundled 2000).
#[test]
fn compare_and_sweep_run_on_a_device() {
    let bin = env!("CARGO_BIN_EXE_rehabsim");
    let dir = tempfile::tempdir().unwrap();
    let passive = repo("scenarios/device_reaching_passive.toml");
    let assist = repo("scenarios/device_reaching_assist.toml");
    let o = std::process::Command::new(bin)
        .args(["compare", "--format", "csv"])
        .arg(&passive)
        .arg(&assist)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let row = out
        .lines()
        .find(|l| l.starts_with("path_error_rms_mm"))
        .unwrap_or_else(|| panic!("no path error row in\n{out}"));
    let v: Vec<f64> = row
        .split(',')
        .skip(1)
        .filter_map(|x| x.parse().ok())
        .collect();
    assert!(v.len() >= 2 && v[0] < v[1], "passive against assist: {row}");

    let sweep = dir.path().join("sweep.toml");
    std::fs::write(
        &sweep,
        format!(
            "[sweep]\ndescription = \"task stiffness\"\nscenario = \"{}\"\nmetric = \"path_error_rms_mm\"\n\n[[sweep.grid]]\nkey = \"controller.stiffness\"\nvalues = [500.0, 2000.0]\n",
            passive.display()
        ),
    )
    .unwrap();
    let out_dir = dir.path().join("out");
    let o = std::process::Command::new(bin)
        .arg("sweep")
        .arg(&sweep)
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out_dir.join("results.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3, "{csv}");
    let col = rows[0]
        .iter()
        .position(|c| *c == "path_error_rms_mm")
        .unwrap();
    let err = |r: &Vec<&str>| r[col].parse::<f64>().unwrap();
    assert!(
        err(&rows[1]) > err(&rows[2]),
        "a softer handle should track worse: {csv}"
    );

    // The same sweep as two shard processes, merged: the unsharded results, byte for byte.
    let shards = dir.path().join("shards");
    for k in ["0/2", "1/2"] {
        let o = std::process::Command::new(bin)
            .arg("sweep")
            .arg(&sweep)
            .arg("--out")
            .arg(&shards)
            .args(["--shard", k, "--jobs", "1"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let merged = dir.path().join("merged");
    let o = std::process::Command::new(bin)
        .arg("sweep-merge")
        .arg(&shards)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read_to_string(merged.join("results.csv")).unwrap(),
        csv,
        "the merged shards differ from the unsharded sweep"
    );
}

/// A cohort on a device: the subjects' bodies go to the device's `[human]` keys (the cohort's
/// `keys`), each subject's arm is de Leva-scaled from them, and the runs see it: the same
/// condition gives each subject its own interaction force.
#[test]
fn a_cohort_runs_on_a_device_with_its_subjects_in_the_human_section() {
    let bin = env!("CARGO_BIN_EXE_rehabsim");
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(repo("scenarios/device_reaching_passive.toml"))
        .unwrap()
        .replace("\"../urdf/", &format!("\"{}/", repo("urdf").display()));
    let scenario = dir.path().join("cohort.toml");
    std::fs::write(
        &scenario,
        text + "\n[cohort]\nsubjects = 3\nsex = \"male\"\n\
                keys = { mass = \"human.mass_kg\", height = \"human.height_m\", sex = \"human.sex\" }\n\
                plots = [\"interaction_force_rms_n\"]\n\n\
                [[cohort.condition]]\nname = \"stiff\"\nset = [\"scenario.duration_s=3\"]\n\n\
                [[cohort.condition]]\nname = \"soft\"\nset = [\"scenario.duration_s=3\", \"controller.stiffness=800\"]\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = std::process::Command::new(bin)
        .arg("cohort")
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("subjects.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 1 + 3 * 2, "{csv}");
    let col = |name: &str| rows[0].iter().position(|c| *c == name).unwrap();
    let (mass, force, error) = (col("mass_kg"), col("interaction_force_rms_n"), col("error"));
    assert!(rows[1..].iter().all(|r| r[error].is_empty()), "{csv}");
    let stiff: Vec<(f64, f64)> = rows[1..]
        .iter()
        .filter(|r| r[1] == "stiff")
        .map(|r| (r[mass].parse().unwrap(), r[force].parse().unwrap()))
        .collect();
    assert_eq!(stiff.len(), 3);
    for (i, a) in stiff.iter().enumerate() {
        for b in &stiff[i + 1..] {
            assert!(a.0 != b.0 && a.1 != b.1, "subjects alike: {csv}");
        }
    }
    assert!(
        out.join("summary.md").is_file() && out.join("box_interaction_force_rms_n.png").is_file()
    );
}

/// The device's run takes any controller (the FMU's external one): the library's behind a
/// wrapper runs bit for bit as the built-in run, and one that gives no desired state (as the
/// FMU's host gives none) is measured against the scenario's trajectory at each control
/// instant, which for the joint law is the desired state it would have given: the same figures.
#[test]
fn the_device_run_takes_any_controller_and_one_without_a_desired_state_is_measured_on_the_trajectory(
) {
    use rehabsim::cosim::Controller;
    use rehabsim::robots::device::controller::{Command, DeviceController, Sensors};
    use rehabsim::robots::device::{run, Setup};
    struct Plain(DeviceController, bool);
    impl Controller for Plain {
        type Sensors = Sensors;
        type Command = Command;
        fn update(&mut self, s: &Sensors) -> Command {
            let c = self.0.update(s);
            match self.1 {
                true => c,
                false => Command {
                    desired: Vec::new(),
                    ..c
                },
            }
        }
    }
    let s = Scenario::load(&repo("scenarios/device_arm.toml"), &[]).unwrap();
    let setup = Setup::new(&s).unwrap();
    let built_in = run::run(&setup, true, None).unwrap();
    for keep_desired in [true, false] {
        let c = Plain(setup.controller(), keep_desired);
        let o = run::run_controlled(&setup, c, true, None).unwrap();
        assert_eq!(o.metrics, built_in.metrics, "desired kept: {keep_desired}");
        // The recording too: its desired series drawn from the trajectory.
        assert!(o.trace == built_in.trace, "desired kept: {keep_desired}");
    }
    let e = built_in.metrics.get("rms_err_shoulder_deg").unwrap();
    assert!(e > 0.0 && e < 0.5, "shoulder RMS error {e} deg");
}
