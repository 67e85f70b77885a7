//! The healthy subject's assisted and spasticity exercises of Appendix B (issue 21: Tables B.2
//! and B.3) on the geometry identified from Table B.1: the run keeps the session's clock, the
//! subject's pushes come as the tables' F_p columns time them, and `run --table` writes each
//! table's rows beside the run's at the table's times with the error per column.
//!
//! Table B.2 runs whole (412 s); Table B.3's run (652 s) is the README's and the bench's, and
//! here its comparison is checked on a trace whose values are known.

mod common;

use rehabsim::metrics::Metrics;
use rehabsim::robots::prepare;
use rehabsim::robots::romres::config::TimedTable;
use rehabsim::robots::romres::metrics::timed_table;
use rehabsim::scenario::Scenario;
use rehabsim::trace::Trace;

fn get(m: &Metrics, key: &str) -> f64 {
    m.get(key)
        .unwrap_or_else(|| panic!("no metric {key}: {:?}", m.0))
}

/// The CSV's rows as numbers by column name.
fn rows(csv: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = csv.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|x| x.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (header, rows)
}

#[test]
fn table_b2_row_by_row_on_the_geometry_of_table_b1() {
    let path = common::repo("scenarios/romres_subject_assisted.toml");
    let scenario = Scenario::load(&path, &[]).unwrap();
    let prepared = prepare(&scenario).unwrap();
    let out = prepared.simulate(true).unwrap();
    let m = &out.metrics;
    // Every row reached; the pushes detected as assists, none imagined.
    assert_eq!(get(m, "table_b2_rows_matched"), 10.0);
    assert_eq!(get(m, "undetected_assist_pushes"), 0.0);
    assert!(get(m, "assist_detection_latency_s") <= 0.1);
    assert_eq!(get(m, "spurious_assist_transitions"), 0.0);
    // The figures README's comparison quotes, within what this run gives (an honest test of
    // the geometry, not a fit: Ψ drifts by radians from Table B.1's offsets).
    assert!(get(m, "table_b2_theta_rms_err_deg") < 10.0, "{m:?}");
    assert!(get(m, "table_b2_fp_rms_err_n") < 1.0, "{m:?}");
    assert!(get(m, "table_b2_t1_rms_err_nm") < 0.1, "{m:?}");
    assert!(get(m, "table_b2_direction_agreement") >= 0.7, "{m:?}");
    // The table: a row per Table B.2 row, the paper's, the run's and the error per column,
    // the misprinted 1189° read as 118.9°.
    let text = prepared.table(&out).unwrap();
    let (header, rows) = rows(&text);
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    assert_eq!(rows.len(), 10);
    for name in ["theta", "psi1", "psi2", "t1", "t2", "fp", "faa"] {
        assert!(header
            .iter()
            .any(|h| h.starts_with(&format!("{name}_paper_"))));
    }
    let (t, paper, run, err) = (
        col("time_s"),
        col("theta_paper_deg"),
        col("theta_run_deg"),
        col("theta_err_deg"),
    );
    assert_eq!(rows[4][t], 385.0);
    assert_eq!(rows[4][paper], 118.9);
    for r in &rows {
        assert!((r[run] - r[paper] - r[err]).abs() < 2e-3, "{r:?}");
    }
    // Each row's run value is the trace's at the row's time.
    let theta = common::series(&out, "limb_actual_deg");
    let i = out
        .trace
        .time_s
        .iter()
        .position(|&x| x >= 400.0 - 1e-9)
        .unwrap();
    assert!((rows[7][run] - theta[i]).abs() < 1e-3);
    // The session's clock: before the pushes, Table B.1's angles at its times within a few
    // degrees (the initial angle puts the turns where the table's are).
    let table = rehabsim::robots::romres::identify::rows();
    let mut sq = 0.0;
    for row in &table {
        let i = out
            .trace
            .time_s
            .iter()
            .position(|&x| x >= row.t_s - 1e-9)
            .unwrap();
        let e = theta[i] - row.theta.to_degrees();
        assert!(e.abs() < 5.0, "{}: {e}", row.t_s);
        sq += e * e;
    }
    assert!((sq / table.len() as f64).sqrt() < 2.5);
}

#[test]
fn table_b3_is_compared_at_its_own_times_with_its_threshold_column() {
    // The scenario prepares with Table B.3's keys among its metrics.
    let path = common::repo("scenarios/romres_subject_spasticity.toml");
    let names = prepare(&Scenario::load(&path, &[]).unwrap())
        .unwrap()
        .metric_names();
    for key in [
        "table_b3_theta_rms_err_deg",
        "table_b3_fp_rms_err_n",
        "table_b3_direction_agreement",
    ] {
        assert!(names.contains(&key.to_string()), "{key}");
    }
    assert!(!names.iter().any(|n| n.starts_with("table_b2")));
    // A trace at Θ = 70° throughout, flexing (F_sa = −20 N) with no force: every row's error
    // is 70 less the paper's angle, the force's minus the paper's F_p.
    let mut trace = Trace::default();
    let th = trace.add_series("/plots/limb_deg", "limb_actual_deg", "limb", 0);
    let fp = trace.add_series("/plots/force_n", "patient_estimated_n", "estimated", 0);
    let fsa = trace.add_series("/plots/force_n", "F_sa_n", "F_sa", 0);
    for k in 0..=700 {
        trace.begin_sample(k as f64, k);
        trace.push(th, 70.0);
        trace.push(fp, 0.0);
        trace.push(fsa, -20.0);
    }
    let text = timed_table(TimedTable::B3, &trace);
    let (header, rows) = rows(&text);
    assert_eq!(
        header,
        [
            "time_s",
            "theta_paper_deg",
            "theta_run_deg",
            "theta_err_deg",
            "fp_paper_n",
            "fp_run_n",
            "fp_err_n",
            "fsa_paper_n",
            "fsa_run_n",
            "fsa_err_n"
        ]
    );
    let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(
        times,
        [425.0, 450.0, 475.0, 500.0, 525.0, 550.0, 580.0, 600.0, 625.0, 650.0]
    );
    assert!((rows[2][3] - (70.0 - 71.8)).abs() < 1e-9 && (rows[2][6] - 21.39).abs() < 1e-9);
    // Extending from 550 s in the table: the run's flexing sign differs there.
    assert_eq!((rows[5][7], rows[5][8]), (20.0, -20.0));
}
