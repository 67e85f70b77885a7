//! `rehabsim cohort` on the bundled six-bar cohort (issue 22): subjects drawn from ANSUR II,
//! each run passive and active as the paper's section 3.1. The same seed gives the same cohort
//! byte for byte (subjects.csv, summary.md); another seed other subjects; the figures the paper
//! has over subjects are written (Fig. 5's curve beside the empty robot, Fig. 8's box plots),
//! and Table 1 over subjects: every subject's passive peaks above its active ones, the rank-sum
//! over subjects at its exact two-sided floor for a complete separation.

mod common;

use std::path::Path;
use std::process::Command;

/// Runs the bundled cohort with `subjects` and `seed` into `out`; its stdout.
fn cohort(out: &Path, subjects: usize, seed: u64) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_rehabsim"))
        .arg("cohort")
        .arg(common::repo("scenarios/sixbar_cohort.toml"))
        .args(["--subjects", &subjects.to_string()])
        .args(["--seed", &seed.to_string()])
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

fn read(dir: &Path, file: &str) -> Vec<u8> {
    std::fs::read(dir.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// The `column` of every row of `condition` in a subjects.csv.
fn column(csv: &str, condition: &str, column: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (c, k) = (
        head.iter().position(|h| *h == "condition").unwrap(),
        head.iter().position(|h| *h == column).unwrap(),
    );
    lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| f[c] == condition)
        .map(|f| f[k].parse().unwrap())
        .collect()
}

#[test]
fn the_same_seed_gives_the_same_cohort_byte_for_byte_with_the_paper_s_figures() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        dir.path().join("a"),
        dir.path().join("b"),
        dir.path().join("c"),
    );
    cohort(&a, 3, 5);
    cohort(&b, 3, 5);
    for file in ["subjects.csv", "summary.md"] {
        assert_eq!(read(&a, file), read(&b, file), "{file}");
    }
    cohort(&c, 3, 6);
    assert_ne!(read(&a, "subjects.csv"), read(&c, "subjects.csv"));
    // Fig. 5 (the crank torque over the cycle beside the empty robot) and Fig. 8 (a box plot
    // per Table 1 row): PNGs.
    for png in [
        "curve.png",
        "box_peak_abs_t_rob_nm.png",
        "box_peak_abs_f_sh_n.png",
        "box_peak_abs_f_th_n.png",
    ] {
        let bytes = read(&a, png);
        assert!(
            bytes.len() > 10_000 && bytes.starts_with(b"\x89PNG"),
            "{png}"
        );
    }
    // Table 1 over subjects: each subject carried passive needs more crank torque and loads
    // the shank brace more than walking; the rank-sum of 3 against 3 separated completely is
    // U = 9, p = 2/20 = 0.1, the exact test's floor.
    let csv = String::from_utf8(read(&a, "subjects.csv")).unwrap();
    for key in ["peak_abs_t_rob_nm", "peak_abs_f_sh_n"] {
        let (p, q) = (column(&csv, "passive", key), column(&csv, "active", key));
        assert_eq!((p.len(), q.len()), (3, 3));
        assert!(p.iter().zip(&q).all(|(p, q)| p > q), "{key}: {p:?} {q:?}");
    }
    let summary = String::from_utf8(read(&a, "summary.md")).unwrap();
    assert!(
        summary.contains("| peak_abs_t_rob_nm | passive vs active | 3 / 3 |")
            && summary.contains("| 9 | 0.1000 |"),
        "{summary}"
    );
}
