//! Sharded sweeps: four shard processes merged give byte-identical outputs to the unsharded
//! sweep; every way of mixing or missing shards is a clear error; the Slurm script runs each
//! array task's shard through a stand-in for the scheduler's environment.

mod common;

use std::path::Path;
use std::process::{Command, Output};

fn rehabsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rehabsim"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn fails_with(o: &Output, expect: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "succeeded: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for e in expect {
        assert!(err.contains(e), "'{e}' not in: {err}");
    }
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A quick grid over the passive scenario: 6 cells.
const GRID: [&str; 4] = [
    "--grid",
    "controller.kd=10,25,50",
    "--grid",
    "controller.cd=8,12",
];

/// The same cells, each run cut to its first 4 s: for the tests of what sharding does with its
/// files (the byte-for-byte merge above runs the whole 20 s, as its PNGs need a 2-key grid).
const QUICK: [&str; 6] = [
    GRID[0],
    GRID[1],
    GRID[2],
    GRID[3],
    "--grid",
    "scenario.duration_s=4",
];

fn scenario() -> String {
    common::repo("scenarios/cable_leg_passive.toml")
        .display()
        .to_string()
}

fn shard(out: &Path, spec: &str, extra: &[&str]) -> Output {
    let sc = scenario();
    let mut args = vec![
        "sweep",
        &sc,
        "--out",
        s(out),
        "--shard",
        spec,
        "--jobs",
        "1",
    ];
    args.extend(QUICK);
    args.extend(extra);
    rehabsim(&args)
}

#[test]
fn four_shards_merged_equal_the_unsharded_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let (full, shards, merged) = (
        dir.path().join("full"),
        dir.path().join("shards"),
        dir.path().join("merged"),
    );
    // The passive scenario over a 3 x 2 gains grid, unsharded and as four shard processes at
    // once (tests/study.rs reads the bundled sweep files and their grids).
    let sc = scenario();
    let full_args = [
        &["sweep", sc.as_str(), "--out", s(&full), "--jobs", "1"][..],
        &GRID[..],
    ];
    ok(&rehabsim(&full_args.concat()));
    // Spawned together, then waited for: four processes writing into one folder at once.
    let children: Vec<_> = (0..4)
        .map(|k| {
            Command::new(env!("CARGO_BIN_EXE_rehabsim"))
                .args(["sweep", sc.as_str(), "--out", s(&shards), "--jobs", "1"])
                .args(GRID)
                .args(["--shard", &format!("{k}/4")])
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for c in children {
        ok(&c.wait_with_output().unwrap());
    }
    ok(&rehabsim(&["sweep-merge", s(&shards), "--out", s(&merged)]));
    let mut names: Vec<String> = std::fs::read_dir(&full)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    names.sort();
    assert!(
        names.iter().filter(|n| n.ends_with(".png")).count() > 5,
        "{names:?}"
    );
    for n in &names {
        let (a, b) = (
            std::fs::read(full.join(n)).unwrap(),
            std::fs::read(merged.join(n)).unwrap_or_default(),
        );
        assert!(
            a == b,
            "{n} differs between the unsharded and the merged sweep"
        );
    }
    // Interleaved: shard 1 of 4 ran cells 1 and 5 of the 6.
    let text = std::fs::read_to_string(shards.join("shard-1-of-4.json")).unwrap();
    let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let cells: Vec<u64> = doc["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["cell"].as_u64().unwrap())
        .collect();
    assert_eq!(cells, [1, 5]);
}

#[test]
fn a_missing_or_doubled_shard_and_shards_of_other_sweeps_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("shards");
    for k in [0, 1, 2] {
        ok(&shard(&d, &format!("{k}/3"), &[]));
    }
    // All there: merges.
    ok(&rehabsim(&[
        "sweep-merge",
        s(&d),
        "--out",
        s(&dir.path().join("m")),
    ]));
    // A missing shard names its cells and the shard.
    std::fs::remove_file(d.join("shard-2-of-3.json")).unwrap();
    let o = rehabsim(&["sweep-merge", s(&d), "--out", s(&dir.path().join("m2"))]);
    fails_with(&o, &["2 of 6 cells are missing", "cells 2, 5", "2/3"]);
    // --partial reports progress and writes the table so far.
    let o = rehabsim(&[
        "sweep-merge",
        s(&d),
        "--out",
        s(&dir.path().join("p")),
        "--partial",
    ]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("4 of 6 cells done"));
    let rows = std::fs::read_to_string(dir.path().join("p/results.csv")).unwrap();
    assert_eq!(rows.lines().count(), 5);
    // A shard run twice (a copy beside the first).
    ok(&shard(&d, "2/3", &[]));
    std::fs::copy(
        d.join("shard-1-of-3.json"),
        d.join("shard-1-of-3-again.json"),
    )
    .unwrap();
    let o = rehabsim(&["sweep-merge", s(&d), "--out", s(&dir.path().join("m3"))]);
    fails_with(&o, &["cell 1", "is also in", "shard-1-of-3"]);
    std::fs::remove_file(d.join("shard-1-of-3-again.json")).unwrap();
    // Another split into the same folder.
    ok(&shard(&d, "0/2", &[]));
    let o = rehabsim(&["sweep-merge", s(&d), "--out", s(&dir.path().join("m4"))]);
    fails_with(&o, &["shards of different sweeps"]);
    std::fs::remove_file(d.join("shard-0-of-2.json")).unwrap();

    // A different grid.
    let g = dir.path().join("grid");
    ok(&shard(&g, "0/2", &[]));
    ok(&shard(
        &g,
        "1/2",
        &["--grid", "metrics.reach_tolerance_deg=2"],
    ));
    let o = rehabsim(&["sweep-merge", s(&g), "--out", s(&dir.path().join("m5"))]);
    fails_with(&o, &["ran the grid", "shards of different sweeps"]);

    // The same path, different contents.
    let c = dir.path().join("contents");
    let copy = dir.path().join("scenario.toml");
    let urdf = common::repo("urdf/cable_leg.urdf");
    let text = std::fs::read_to_string(scenario()).unwrap().replace(
        "\"../urdf/cable_leg.urdf\"",
        &format!("{:?}", urdf.display().to_string()),
    );
    std::fs::write(&copy, &text).unwrap();
    let run = |spec: &str| {
        let mut args = vec![
            "sweep",
            s(&copy),
            "--out",
            s(&c),
            "--shard",
            spec,
            "--jobs",
            "1",
        ];
        args.extend(QUICK);
        rehabsim(&args)
    };
    ok(&run("0/2"));
    std::fs::write(&copy, format!("{text}\n# edited\n")).unwrap();
    ok(&run("1/2"));
    let o = rehabsim(&["sweep-merge", s(&c), "--out", s(&dir.path().join("m6"))]);
    fails_with(&o, &["a scenario whose contents hash to"]);

    // Another build.
    let b = dir.path().join("build");
    ok(&shard(&b, "0/2", &[]));
    ok(&shard(&b, "1/2", &[]));
    let f = b.join("shard-1-of-2.json");
    let t = std::fs::read_to_string(&f).unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&t).unwrap();
    doc["build"] = serde_json::json!("0.0.0 0000000000000000");
    std::fs::write(&f, doc.to_string()).unwrap();
    let o = rehabsim(&["sweep-merge", s(&b), "--out", s(&dir.path().join("m7"))]);
    fails_with(&o, &["ran the build", "0.0.0"]);

    // A shard file renamed to another shard's name.
    let r = dir.path().join("renamed");
    ok(&shard(&r, "0/2", &[]));
    std::fs::rename(r.join("shard-0-of-2.json"), r.join("shard-1-of-2.json")).unwrap();
    let o = rehabsim(&["sweep-merge", s(&r), "--out", s(&dir.path().join("m9"))]);
    fails_with(&o, &["shard-1-of-2.json", "holds shard 0/2", "renamed"]);

    // An empty folder.
    let e = dir.path().join("empty");
    std::fs::create_dir_all(&e).unwrap();
    let o = rehabsim(&["sweep-merge", s(&e), "--out", s(&dir.path().join("m8"))]);
    fails_with(&o, &["no shard files"]);
}

#[test]
fn impossible_shard_numbers_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    for (spec, expect) in [
        ("16/16", "must be below N"),
        ("0/0", "N must be at least 1"),
        ("3", "expected K/N"),
        ("a/4", "is not a whole number"),
    ] {
        let o = shard(dir.path(), spec, &[]);
        fails_with(&o, &["--shard", expect]);
    }
    // `env` without a scheduler's variables.
    let sc = scenario();
    let mut args = vec!["sweep", &sc, "--out", s(dir.path()), "--shard", "env"];
    args.extend(QUICK);
    let o = Command::new(env!("CARGO_BIN_EXE_rehabsim"))
        .args(&args)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX")
        .output()
        .unwrap();
    fails_with(
        &o,
        &["neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX"],
    );
}

#[test]
fn shard_env_with_shard_count_runs_the_job_completion_index_shard() {
    // Kubernetes' indexed Job: JOB_COMPLETION_INDEX and the completions as --shard-count.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("k8s");
    for k in 0..3 {
        let sc = scenario();
        let mut args = vec!["sweep", &sc, "--out", s(&out), "--jobs", "1"];
        args.extend(["--shard", "env", "--shard-count", "3"]);
        args.extend(QUICK);
        let o = Command::new(env!("CARGO_BIN_EXE_rehabsim"))
            .args(&args)
            .env_remove("SLURM_ARRAY_TASK_ID")
            .env("JOB_COMPLETION_INDEX", k.to_string())
            .output()
            .unwrap();
        ok(&o);
        let text = std::fs::read_to_string(out.join(format!("shard-{k}-of-3.json"))).unwrap();
        let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
        let cells: Vec<u64> = doc["rows"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["cell"].as_u64().unwrap())
            .collect();
        assert_eq!(
            cells,
            [k, k + 3],
            "shard {k} of 3 runs every third cell from {k}"
        );
    }
    ok(&rehabsim(&[
        "sweep-merge",
        s(&out),
        "--out",
        s(&dir.path().join("all")),
    ]));
    // An index the count does not hold.
    let sc = scenario();
    let mut args = vec!["sweep", &sc, "--out", s(&out), "--shard", "env"];
    args.extend(["--shard-count", "3"]);
    args.extend(QUICK);
    let o = Command::new(env!("CARGO_BIN_EXE_rehabsim"))
        .args(&args)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env("JOB_COMPLETION_INDEX", "3")
        .output()
        .unwrap();
    fails_with(&o, &["--shard", "must be below N"]);
}

#[test]
fn the_slurm_script_runs_each_array_task_through_a_stand_in_scheduler() {
    let script = common::repo("scripts/slurm/sweep.sbatch");
    let check = Command::new("bash")
        .arg("-n")
        .arg(&script)
        .output()
        .unwrap();
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
    // The stand-in: what sbatch --array=1-3 sets for each task (an array starting at 1).
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    for id in 1..=3 {
        let o = Command::new("bash")
            .arg(&script)
            .arg(scenario())
            .arg(&out)
            .args(QUICK)
            .env("REHABSIM", env!("CARGO_BIN_EXE_rehabsim"))
            .env("SLURM_ARRAY_TASK_ID", id.to_string())
            .env("SLURM_ARRAY_TASK_MIN", "1")
            .env("SLURM_ARRAY_TASK_COUNT", "3")
            .env("SLURM_CPUS_PER_TASK", "1")
            .output()
            .unwrap();
        ok(&o);
    }
    for k in 0..3 {
        assert!(out.join(format!("shard-{k}-of-3.json")).exists());
    }
    ok(&rehabsim(&[
        "sweep-merge",
        s(&out),
        "--out",
        s(&dir.path().join("all")),
    ]));
    let rows = std::fs::read_to_string(dir.path().join("all/results.csv")).unwrap();
    assert_eq!(rows.lines().count(), 7);
}

#[test]
fn the_batch_environment_names_the_shard() {
    use rehabsim::sweep::Shard;
    let env = |pairs: &'static [(&'static str, &'static str)]| {
        move |k: &str| {
            pairs
                .iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    };
    let slurm = env(&[
        ("SLURM_ARRAY_TASK_ID", "3"),
        ("SLURM_ARRAY_TASK_COUNT", "16"),
    ]);
    assert_eq!(
        Shard::from_env(&slurm, None),
        Ok(Shard {
            index: 3,
            count: 16
        })
    );
    let from_one = env(&[
        ("SLURM_ARRAY_TASK_ID", "16"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
        ("SLURM_ARRAY_TASK_COUNT", "16"),
    ]);
    assert_eq!(
        Shard::from_env(&from_one, None),
        Ok(Shard {
            index: 15,
            count: 16
        })
    );
    let k8s = env(&[("JOB_COMPLETION_INDEX", "7")]);
    assert_eq!(
        Shard::from_env(&k8s, Some(8)),
        Ok(Shard { index: 7, count: 8 })
    );
    assert!(Shard::from_env(&k8s, None)
        .unwrap_err()
        .contains("--shard-count"));
    assert!(Shard::from_env(&k8s, Some(7))
        .unwrap_err()
        .contains("below N"));
    // Interleaved cells: every shard's share within one cell of the others'.
    let sizes: Vec<usize> = (0..16)
        .map(|k| {
            Shard {
                index: k,
                count: 16,
            }
            .cells(1000)
            .len()
        })
        .collect();
    assert!(sizes.iter().all(|n| *n == 62 || *n == 63), "{sizes:?}");
    assert_eq!(sizes.iter().sum::<usize>(), 1000);
}
