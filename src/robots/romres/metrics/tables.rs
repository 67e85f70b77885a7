//! The run against the healthy subject's Appendix B tables: Table B.1 at the table's angles,
//! Tables B.2 and B.3 at the tables' times ([`TimedComparison`]).

use super::by_name;
use crate::metrics::Metrics;
use crate::robots::romres::identify::{self, Row};
use crate::trace::Trace;

/// The run against Table B.1 at the table's angles: the first time the limb passes each row's
/// angle in the row's direction after the calibration, what the elevators, pulleys and motors
/// were doing.
pub(crate) struct TableComparison {
    rows: Vec<Row>,
    rising: Vec<bool>,
    /// Per row: H₁, H₂ (m), Ψ₁, Ψ₂ (rad), T₁, T₂ (N·m) in the run.
    found: Vec<Option<[f64; 6]>>,
    previous_theta: Option<f64>,
}

impl TableComparison {
    pub(crate) fn new() -> Self {
        let rows = identify::rows();
        let n = rows.len();
        let rising = (0..n)
            .map(|i| {
                let (a, b) = if i + 1 < n { (i, i + 1) } else { (i - 1, i) };
                rows[b].theta > rows[a].theta
            })
            .collect();
        Self {
            rows,
            rising,
            found: vec![None; n],
            previous_theta: None,
        }
    }

    /// A control step after the calibration: the limb angle and what to record.
    pub(crate) fn step(&mut self, theta: f64, values: [f64; 6]) {
        if let Some(prev) = self.previous_theta {
            for (k, row) in self.rows.iter().enumerate() {
                let crossed = if self.rising[k] {
                    prev < row.theta && theta >= row.theta
                } else {
                    prev > row.theta && theta <= row.theta
                };
                if crossed && self.found[k].is_none() {
                    self.found[k] = Some(values);
                }
            }
        }
        self.previous_theta = Some(theta);
    }

    /// The rows matched: (table row, the run's values).
    pub(crate) fn matched(&self) -> Vec<(Row, [f64; 6])> {
        self.rows
            .iter()
            .zip(&self.found)
            .filter_map(|(r, f)| f.map(|v| (*r, v)))
            .collect()
    }

    /// The rows matched, and over them (none matched: absent) the RMS of the heights' error,
    /// of the pulley angles' relative error, and the mean motor torques beside the table's.
    pub(crate) fn write(&self, m: &mut Metrics) {
        let matched = self.matched();
        m.number("table_b1_rows_matched", matched.len() as f64);
        if matched.is_empty() {
            m.absent("table_b1_h_rms_mm");
            m.absent("table_b1_psi_rel_rms");
            by_name(m, "table_b1_mean_motor_torque_nm", None);
            return;
        }
        let n = matched.len() as f64;
        let (mut h, mut psi, mut t_sim, mut t_table) = (0.0, 0.0, [0.0; 2], [0.0; 2]);
        for (row, v) in &matched {
            for i in 0..2 {
                h += (v[i] - row.h[i]).powi(2);
                psi += ((v[2 + i] - row.psi[i]) / row.psi[i]).powi(2);
                t_sim[i] += v[4 + i] / n;
                t_table[i] += row.torque_nm[i] / n;
            }
        }
        m.number("table_b1_h_rms_mm", 1000.0 * (h / (2.0 * n)).sqrt());
        m.number("table_b1_psi_rel_rms", (psi / (2.0 * n)).sqrt());
        by_name(
            m,
            "table_b1_mean_motor_torque_nm",
            Some(vec![t_sim[0], t_table[0], t_sim[1], t_table[1]]),
        );
    }
}

/// Table B.2, as shipped (one misprint read as meant: see its first line).
pub const TABLE_B2: &str = include_str!("../../../../assets/romres_table_b2.csv");
/// Table B.3, as shipped.
pub const TABLE_B3: &str = include_str!("../../../../assets/romres_table_b3.csv");

/// What the run is doing at an instant, in the tables' columns: Θ (deg), Ψ₁, Ψ₂ (rad),
/// T₁, T₂ (N·m), F_p (N, the force calculator's estimate; NaN while it calibrates), F_aa and
/// F_sa signed by the exercise's direction (N).
pub(crate) type TableValues = [f64; 8];

/// The tables' columns, in [`TableValues`]' order: (CSV column, metric name, unit).
pub(crate) const COLUMNS: [(&str, &str, &str); 8] = [
    ("theta_deg", "theta", "deg"),
    ("psi1_rad", "psi1", "rad"),
    ("psi2_rad", "psi2", "rad"),
    ("t1_nm", "t1", "nm"),
    ("t2_nm", "t2", "nm"),
    ("fp_n", "fp", "n"),
    ("faa_n", "faa", "n"),
    ("fsa_n", "fsa", "n"),
];

/// One of the tables compared at its times, parsed: each row's time and its values by column
/// (`None`: the table has no such column).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct TimedTable {
    /// `b2` or `b3`, as the metrics name it.
    pub name: &'static str,
    /// Rows: time (s), values in [`COLUMNS`]' order.
    pub rows: Vec<(f64, [Option<f64>; 8])>,
}

impl TimedTable {
    /// The table `which` (`b2` or `b3`).
    pub(crate) fn parse(which: crate::robots::romres::config::TimedTable) -> Self {
        use crate::robots::romres::config::TimedTable as T;
        let (name, text) = match which {
            T::B2 => ("b2", TABLE_B2),
            T::B3 => ("b3", TABLE_B3),
        };
        let mut lines = text.lines().filter(|l| !l.starts_with('#'));
        let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
        let index: Vec<Option<usize>> = COLUMNS
            .iter()
            .map(|(c, _, _)| header.iter().position(|h| h == c))
            .collect();
        let rows = lines
            .filter_map(|l| {
                let v: Vec<f64> = l.split(',').filter_map(|x| x.trim().parse().ok()).collect();
                (v.len() == header.len()).then(|| {
                    let cols = std::array::from_fn(|k| index[k].map(|i| v[i]));
                    (v[0], cols)
                })
            })
            .collect();
        Self { name, rows }
    }

    /// The columns the table has (by index into [`COLUMNS`]).
    pub(crate) fn columns(&self) -> Vec<usize> {
        (0..COLUMNS.len())
            .filter(|&k| self.rows.first().is_some_and(|r| r.1[k].is_some()))
            .collect()
    }
}

/// The run against Table B.2 or B.3 at the table's times: at the first control instant at or
/// after each row's time, what the run was doing; per column, the RMS of the run's error over
/// the rows (the direction columns: the fraction of rows whose sign the run shares).
pub(crate) struct TimedComparison {
    table: TimedTable,
    found: Vec<Option<TableValues>>,
}

impl TimedComparison {
    pub(crate) fn new(table: TimedTable) -> Self {
        let n = table.rows.len();
        Self {
            table,
            found: vec![None; n],
        }
    }

    /// A control instant at `t_s`.
    pub(crate) fn step(&mut self, t_s: f64, values: TableValues) {
        for (k, (time, _)) in self.table.rows.iter().enumerate() {
            if self.found[k].is_none() && t_s + 1e-9 >= *time {
                self.found[k] = Some(values);
            }
        }
    }

    pub(crate) fn write(&self, m: &mut Metrics) {
        let n = self.table.name;
        let matched: Vec<(&[Option<f64>; 8], &TableValues)> = self
            .table
            .rows
            .iter()
            .zip(&self.found)
            .filter_map(|((_, row), f)| f.as_ref().map(|v| (row, v)))
            .collect();
        m.number(&format!("table_{n}_rows_matched"), matched.len() as f64);
        for k in self.table.columns() {
            let (_, name, unit) = COLUMNS[k];
            let pairs = matched
                .iter()
                .filter_map(|(row, v)| row[k].map(|paper| (paper, v[k])))
                .filter(|(_, run)| run.is_finite());
            if matches!(name, "faa" | "fsa") {
                let (mut same, mut all) = (0.0, 0.0);
                for (paper, run) in pairs {
                    all += 1.0;
                    same += f64::from(u8::from(paper.signum() == run.signum()));
                }
                let key = format!("table_{n}_direction_agreement");
                m.maybe(&key, (all > 0.0).then(|| same / all));
            } else {
                let mut rms = crate::cosim::tracking::Running::default();
                pairs.for_each(|(paper, run)| rms.push(run - paper));
                m.maybe(&format!("table_{n}_{name}_rms_err_{unit}"), rms.rms());
            }
        }
    }
}

/// The trace's series of each of [`COLUMNS`] (`run --table`'s).
const TRACE_SERIES: [&str; 8] = [
    "limb_actual_deg",
    "pulley1_actual_rad",
    "pulley2_actual_rad",
    "motor1_nm",
    "motor2_nm",
    "patient_estimated_n",
    "F_aa_n",
    "F_sa_n",
];

/// `run --table` of a run compared with Table B.2 or B.3: a row at each of the table's times
/// (the first trace sample at or after it), and for each of the table's columns the paper's
/// value, the run's and the run's error (run − paper), as `theta_paper_deg`, `theta_run_deg`,
/// `theta_err_deg`; a row the run did not reach has the paper's values only.
pub fn timed_table(which: crate::robots::romres::config::TimedTable, trace: &Trace) -> String {
    let table = TimedTable::parse(which);
    let columns = table.columns();
    let series: Vec<Option<&Vec<f64>>> = TRACE_SERIES
        .iter()
        .map(|name| {
            trace
                .series
                .iter()
                .find(|s| s.csv_name == *name)
                .map(|s| &s.values)
        })
        .collect();
    let mut out = String::from("time_s");
    for &k in &columns {
        let (_, name, unit) = COLUMNS[k];
        for what in ["paper", "run", "err"] {
            out.push_str(&format!(",{name}_{what}_{unit}"));
        }
    }
    out.push('\n');
    for (time, row) in &table.rows {
        let at = trace.time_s.iter().position(|&t| t + 1e-9 >= *time);
        out.push_str(&crate::metrics::fmt(*time));
        for &k in &columns {
            let paper = row[k].unwrap_or(f64::NAN);
            let run = at
                .and_then(|i| series[k].and_then(|v| v.get(i)).copied())
                .filter(|v| v.is_finite());
            let text = |v: f64| format!("{v:.3}");
            out.push_str(&format!(",{}", text(paper)));
            match run {
                Some(v) => out.push_str(&format!(",{},{}", text(v), text(v - paper))),
                None => out.push_str(",,"),
            }
        }
        out.push('\n');
    }
    out
}
