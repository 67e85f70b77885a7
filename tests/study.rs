//! `compare` and `sweep`: variants from files and `--set`, a metrics table with a column per
//! run, one recording with every run under `/runs/<name>/`, the Cartesian product of grids run
//! in parallel with the same results as one by one, failed runs kept as rows, and the plots.

mod common;

use rehabsim::study::{self, TableFormat};
use std::process::Command;

fn short(path: &str) -> std::path::PathBuf {
    common::repo(path)
}

#[test]
fn compare_files_and_variants() {
    let files = [short("scenarios/cable_leg_passive.toml")];
    let v = study::compare_variants(
        &files,
        &["controller.kd=10".into(), "controller.kd=50".into()],
    )
    .unwrap();
    let names: Vec<&str> = v.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["kd=10", "kd=50"]);
    let two = [
        files[0].clone(),
        short("scenarios/cable_leg_active_assistive.toml"),
    ];
    let v = study::compare_variants(&two, &[]).unwrap();
    assert_eq!(v[1].name, "cable_leg_active_assistive");
    // A wrong key is refused with the file's validation, when the run is prepared.
    let bad = study::compare_variants(&files, &["controller.kdd=3".into()]).unwrap();
    assert!(rehabsim::robots::prepare(&bad[0].scenario).is_err());
}

#[test]
fn a_stiffer_impedance_tracks_better_and_the_table_shows_it() {
    let files = [short("scenarios/cable_leg_passive.toml")];
    let sets = [
        "controller.kd=10".to_string(),
        "controller.kd=100".to_string(),
    ];
    let v = study::compare_variants(&files, &sets).unwrap();
    let r = study::run_all(&v, false, 2, &|| {});
    let e = |i: usize| {
        r[i].output
            .as_ref()
            .unwrap()
            .metrics
            .get("ss_max_abs_err_thigh_deg")
            .unwrap()
    };
    assert!(e(1) < e(0), "kd 100: {} vs kd 10: {}", e(1), e(0));
    let md = study::metrics_table(&r, TableFormat::Markdown);
    assert!(md.starts_with("| metric | kd=10 | kd=100 |"), "{md}");
    let csv = study::metrics_table(&r, TableFormat::Csv);
    assert!(csv
        .lines()
        .any(|l| l.starts_with("ss_max_abs_err_thigh_deg,")));
    let json: serde_json::Value =
        serde_json::from_str(&study::metrics_table(&r, TableFormat::Json)).unwrap();
    assert!(json["kd=100"]["metrics"]["case_switches"]
        .as_f64()
        .is_some());
}

#[test]
fn a_comparison_plot_with_a_long_legend_becomes_one_tab_per_subject() {
    use rehabsim::trace::Layout;
    let o = rehabsim::robots::simulate(
        &rehabsim::scenario::Scenario::load(
            &short("scenarios/cable_leg_passive.toml"),
            &["scenario.duration_s=3".into()],
        )
        .unwrap(),
        true,
    )
    .unwrap();
    let subjects = o.trace.subjects();
    let runs = ["a".to_string(), "b".to_string()];
    let find = |l: &Layout, name: &str| -> Option<Layout> {
        fn walk(l: &Layout, name: &str) -> Option<Layout> {
            match l {
                Layout::TimeSeriesOf { name: n, .. } if n.starts_with(name) => Some(l.clone()),
                Layout::Tabs(items) if items.iter().any(|i| matches!(i, Layout::TimeSeriesOf { name: n, .. } if n.starts_with(name))) => Some(l.clone()),
                Layout::Horizontal(items, _) | Layout::Vertical(items) | Layout::Tabs(items) => {
                    items.iter().find_map(|i| walk(i, name))
                }
                _ => None,
            }
        }
        walk(l, name)
    };
    let layout = study::comparison_layout(o.trace.layout.as_ref().unwrap(), &runs, &subjects);
    // Six angle series of two runs: twelve curves, so a tab per joint with four each.
    match find(&layout, "Angles").expect("the angles") {
        Layout::Tabs(tabs) => {
            assert_eq!(tabs.len(), 3, "{tabs:?}");
            match &tabs[1] {
                Layout::TimeSeriesOf { name, contents } => {
                    assert!(name.ends_with(": knee"), "{name}");
                    assert_eq!(
                        contents,
                        &vec![
                            "/runs/a/plots/angle_deg/knee/**".to_string(),
                            "/runs/b/plots/angle_deg/knee/**".to_string()
                        ]
                    );
                }
                other => panic!("{other:?}"),
            }
        }
        other => panic!("the angles are one view: {other:?}"),
    }
    // Three errors of two runs: six curves, one view.
    assert!(matches!(
        find(&layout, "Tracking error"),
        Some(Layout::TimeSeriesOf { .. })
    ));
}

#[test]
fn the_comparison_recording_holds_every_run_under_its_own_path() {
    let dir = tempfile::tempdir().unwrap();
    let files = [short("scenarios/cable_leg_passive.toml")];
    let sets = [
        "scenario.duration_s=3".to_string(),
        "scenario.duration_s=4".to_string(),
    ];
    let v = study::compare_variants(&files, &sets).unwrap();
    let r = study::run_all(&v, true, 2, &|| {});
    let path = dir.path().join("cmp.rrd");
    study::write_comparison_rrd(&r, "test", &path).unwrap();
    let s = rehabsim::record::rerun::read_rrd(&path).unwrap();
    // Each plot is split by subject (a joint here), so that a comparison view can hold one
    // joint of every run.
    for run in ["duration_s_3", "duration_s_4"] {
        let p = format!("/runs/{run}/plots/error_deg/thigh");
        assert!(
            s.entities.contains_key(&p),
            "{p} missing: {:?}",
            s.entities.keys().take(5).collect::<Vec<_>>()
        );
        assert!(s
            .entities
            .contains_key(&format!("/runs/{run}/leg/body/segments")));
    }
    assert_eq!(s.entities["/runs/duration_s_3/plots/error_deg/knee"], 301);
    assert_eq!(s.entities["/runs/duration_s_4/plots/error_deg/knee"], 401);
    // The thigh's actual and desired angle: two instances per sample.
    assert_eq!(
        s.instances["/runs/duration_s_4/plots/angle_deg/thigh"]["Scalars:scalars"],
        2 * 400
    );
    assert!(s.has_blueprint);
}

#[test]
fn the_grid_is_the_cartesian_product_and_parallel_equals_sequential() {
    let grid =
        study::sweep_grid(&["controller.kd=10,50".into(), "controller.cd=8,12,24".into()]).unwrap();
    assert_eq!(grid.len(), 6);
    assert_eq!(
        grid[1],
        [
            ("controller.kd".into(), "10".into()),
            ("controller.cd".into(), "12".into())
        ]
    );
    let mut path_grid = grid.clone();
    for g in &mut path_grid {
        g.push(("scenario.duration_s".into(), "3".into()));
    }
    let v = study::sweep_variants(&short("scenarios/cable_leg_passive.toml"), &path_grid).unwrap();
    let parallel = study::run_all(&v, false, 2, &|| {});
    let sequential = study::run_all(&v, false, 1, &|| {});
    for (a, b) in parallel.iter().zip(&sequential) {
        assert_eq!(
            a.output.as_ref().unwrap().metrics,
            b.output.as_ref().unwrap().metrics
        );
    }
    let csv = study::sweep_csv(&parallel);
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("controller.kd,controller.cd,scenario.duration_s,status,"));
    assert_eq!(csv.lines().count(), 7);
}

#[test]
fn a_sweep_writes_results_summary_plots_and_keeps_failed_runs_as_rows() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let status = Command::new(env!("CARGO_BIN_EXE_rehabsim"))
        .args(["sweep"])
        .arg(short("scenarios/cable_leg_active_assistive.toml"))
        .args([
            "--grid",
            "exercise.fraction_max=0.1,0.4,0.8",
            "--grid",
            "scenario.duration_s=3",
            "--out",
        ])
        .arg(&out)
        .args(["--rrd-best", "1", "--metric", "rms_err_knee_deg"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&status.stderr);
    assert!(status.status.success(), "{stderr}");
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 4);
    // 0.1 < fraction_min 0.2: that run fails, with its reason, and the others go on.
    assert!(
        rows[1].contains("failed") && rows[1].contains("fraction_min"),
        "{}",
        rows[1]
    );
    assert!(rows[2].contains(",ok,") && rows[3].contains(",ok,"));
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("Ranked by `rms_err_knee_deg`") && summary.contains("1 failed"));
    // Two swept keys: heat maps.
    let png = std::fs::read(out.join("patient_torque_share.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    assert!(std::fs::metadata(out.join("best.rrd")).unwrap().len() > 1000);
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("partial"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn a_sweep_whose_every_run_fails_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let status = Command::new(env!("CARGO_BIN_EXE_rehabsim"))
        .args(["sweep"])
        .arg(short("scenarios/cable_leg_passive.toml"))
        .args(["--grid", "controller.gain=1,2", "--out"])
        .arg(dir.path().join("s"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&status.stderr);
    assert!(!status.status.success());
    assert!(
        stderr.contains("every run of the sweep failed") && stderr.contains("gain"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"));
}

#[test]
fn the_showcase_sweep_files_parse() {
    for f in [
        "sweep_cable_leg_gains.toml",
        "sweep_cable_leg_patient_effort.toml",
    ] {
        let (scenario, grids, metric) = study::read_sweep_file(&short(&format!("scenarios/{f}")))
            .unwrap()
            .unwrap();
        assert!(scenario.exists(), "{}", scenario.display());
        assert_eq!(grids.len(), 2);
        assert_eq!(metric.as_deref(), Some("ss_max_abs_err_knee_deg"));
        assert_eq!(
            study::sweep_grid(&grids).unwrap().len(),
            if f.contains("gains") { 20 } else { 25 }
        );
    }
}
