//! A cohort's outputs: `subjects.csv`, `summary.md` (mean ± SD over subjects, and the rank-sum
//! over subjects between conditions), and its figures.

use super::CurveSection;
use super::Plan;
use crate::error::Result;
use crate::metrics::{fmt, MetricValue};
use crate::record::AtomicFile;
use crate::robots::RunOutput;
use crate::study::{self, csv_field, RunResult};
use std::path::Path;

/// The metric a run's cycle curve is kept under: one value per bin, named by the bin's start.
pub const CURVE_METRIC: &str = "cohort_curve";

/// Folds a run's trace into its metrics as its curve: `y` averaged in `bins` bins of `x` over
/// a cycle of `period`, from `skip_cycles` cycles on (absent where the trace lacks a column or a
/// bin has no sample). A phase column that wraps at each cycle (a gait percentage) is unwrapped
/// first: a fall of more than half a period is a new cycle.
pub fn fold_curve(c: &CurveSection, o: &mut RunOutput) {
    let col = |name: &str| {
        o.trace
            .series
            .iter()
            .find(|s| s.csv_name == name)
            .map(|s| s.values.clone())
    };
    let names: Vec<String> = (0..c.bins).map(|b| bin_name(c, b)).collect();
    let (Some(x), Some(y)) = (col(&c.x), col(&c.y)) else {
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        o.metrics.absent_by_name(CURVE_METRIC, &refs);
        return;
    };
    let mut sum = vec![0.0; c.bins];
    let mut n = vec![0usize; c.bins];
    for (xi, &yi) in unwrapped(&x, c.period).into_iter().zip(&y) {
        if xi < c.skip_cycles * c.period || !yi.is_finite() {
            continue;
        }
        let phase = (xi / c.period).rem_euclid(1.0);
        let b = ((phase * c.bins as f64) as usize).min(c.bins - 1);
        sum[b] += yi;
        n[b] += 1;
    }
    if n.contains(&0) {
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        o.metrics.absent_by_name(CURVE_METRIC, &refs);
        return;
    }
    o.metrics.by_name(
        CURVE_METRIC,
        names
            .into_iter()
            .zip(sum.iter().zip(&n).map(|(s, k)| s / *k as f64))
            .collect(),
    );
}

/// `x` with a period added at every fall of more than half a period (a wrapped phase made
/// continuous; a continuous one is unchanged).
fn unwrapped(x: &[f64], period: f64) -> Vec<f64> {
    let mut offset = 0.0;
    let mut last = f64::NAN;
    x.iter()
        .map(|&xi| {
            if xi < last - 0.5 * period {
                offset += period;
            }
            if xi.is_finite() {
                last = xi;
            }
            xi + offset
        })
        .collect()
}

fn bin_name(c: &CurveSection, b: usize) -> String {
    fmt(b as f64 * c.period / c.bins as f64)
}

/// Mean and sample standard deviation.
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

/// The condition of a run's name (`s01/passive` → `passive`; `` without conditions).
fn condition_of(name: &str) -> &str {
    name.split_once('/').map_or("", |(_, c)| c)
}

/// Per metric key (flattened), per condition, the subjects' values (in subject order).
fn values_by_condition(
    plan: &Plan,
    results: &[RunResult],
) -> (Vec<String>, Vec<String>, Vec<Vec<Vec<f64>>>) {
    let conditions: Vec<String> = if plan.cohort.condition.is_empty() {
        vec![String::new()]
    } else {
        plan.cohort
            .condition
            .iter()
            .map(|c| c.name.clone())
            .collect()
    };
    let keys: Vec<String> = study::metric_keys(results)
        .into_iter()
        .filter(|k| !k.starts_with(CURVE_METRIC))
        .collect();
    let mut values = vec![vec![Vec::new(); conditions.len()]; keys.len()];
    for r in results {
        let Ok(o) = &r.output else { continue };
        let Some(ci) = conditions.iter().position(|c| c == condition_of(&r.name)) else {
            continue;
        };
        for (ki, k) in keys.iter().enumerate() {
            if let Some(v) = study::number(&o.metrics, k).filter(|v| v.is_finite()) {
                values[ki][ci].push(v);
            }
        }
    }
    (conditions, keys, values)
}

/// `subjects.csv`: a row per subject and condition.
fn subjects_csv(plan: &Plan, results: &[RunResult]) -> String {
    let drawn: Vec<&str> = plan.cohort.sample.iter().map(|s| s.key.as_str()).collect();
    let keys: Vec<String> = study::metric_keys(results)
        .into_iter()
        .filter(|k| !k.starts_with(CURVE_METRIC))
        .collect();
    let mut out = String::from("subject,condition,sex,mass_kg,height_m");
    for d in &drawn {
        out.push(',');
        out.push_str(&csv_field(d));
    }
    out.push_str(",error");
    for k in &keys {
        out.push(',');
        out.push_str(&csv_field(k));
    }
    out.push('\n');
    for r in results {
        let id = r.name.split('/').next().unwrap_or_default();
        let Some(s) = plan.subjects.iter().find(|s| s.id == id) else {
            continue;
        };
        out.push_str(&format!(
            "{},{},{},{},{}",
            s.id,
            csv_field(condition_of(&r.name)),
            s.sex,
            s.mass_kg,
            s.height_m
        ));
        for (_, v) in &s.drawn {
            out.push(',');
            out.push_str(&csv_field(v.trim_matches('"')));
        }
        match &r.output {
            Ok(o) => {
                out.push(',');
                for k in &keys {
                    out.push(',');
                    let rows = o.metrics.rows();
                    if let Some((_, v)) = rows.iter().find(|(name, _)| name == k) {
                        out.push_str(&csv_field(v));
                    }
                }
            }
            Err(e) => {
                out.push(',');
                out.push_str(&csv_field(e));
                out.push_str(&",".repeat(keys.len()));
            }
        }
        out.push('\n');
    }
    out
}

/// `summary.md`.
fn summary(plan: &Plan, results: &[RunResult]) -> String {
    let (conditions, keys, values) = values_by_condition(plan, results);
    let n = plan.subjects.len();
    let failed = results.iter().filter(|r| r.output.is_err()).count();
    let mut s = format!(
        "# Cohort of {n} subjects: {}\n\nDrawn from seed {} ({}). {} runs, {failed} failed.\n\n",
        plan.path.display(),
        plan.seed,
        describe_draws(plan),
        results.len()
    );
    let heads: Vec<String> = conditions
        .iter()
        .map(|c| {
            if c.is_empty() {
                "mean ± SD".into()
            } else {
                c.clone()
            }
        })
        .collect();
    s.push_str(&format!(
        "| metric | {} |\n|---|{}\n",
        heads.join(" | "),
        "---|".repeat(heads.len())
    ));
    for (ki, k) in keys.iter().enumerate() {
        let cells: Vec<String> = values[ki]
            .iter()
            .map(|v| {
                if v.is_empty() {
                    crate::metrics::ABSENT.to_string()
                } else {
                    let (m, sd) = mean_sd(v);
                    format!("{} ± {} (n = {})", fmt(m), fmt(sd), v.len())
                }
            })
            .collect();
        s.push_str(&format!("| {k} | {} |\n", cells.join(" | ")));
    }
    if conditions.len() >= 2 {
        s.push_str(&format!(
            "\nWilcoxon rank-sum (Mann-Whitney U, two-sided) over subjects, one value per subject, each condition against `{}`:\n\n| metric | conditions | subjects | medians | U | p |\n|---|---|---|---|---:|---:|\n",
            conditions[0]
        ));
        for (ki, k) in keys.iter().enumerate() {
            let first = &values[ki][0];
            for ci in 1..conditions.len() {
                let other = &values[ki][ci];
                if let Some((u, p)) = crate::stats::rank_sum(first, other) {
                    s.push_str(&format!(
                        "| {k} | {} vs {} | {} / {} | {} / {} | {} | {} |\n",
                        conditions[0],
                        conditions[ci],
                        first.len(),
                        other.len(),
                        fmt(median(first)),
                        fmt(median(other)),
                        fmt(u),
                        fmt(p)
                    ));
                }
            }
        }
    }
    s
}

/// The median of `v` (non-empty).
pub fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

fn describe_draws(plan: &Plan) -> String {
    let c = &plan.cohort;
    let sex = match c.sex {
        super::CohortSex::Male => "men".to_string(),
        super::CohortSex::Female => "women".to_string(),
        super::CohortSex::Both => format!("{} % women", fmt(100.0 * c.female_share)),
    };
    let mut parts = vec![format!("{sex}, stature and mass from ANSUR II")];
    for s in &c.sample {
        parts.push(match s.uniform {
            Some([lo, hi]) => format!("{} uniform in [{}, {}]", s.key, fmt(lo), fmt(hi)),
            None => format!(
                "{} one of {}",
                s.key,
                s.values
                    .iter()
                    .map(|v| v.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        });
    }
    parts.join("; ")
}

/// Writes `subjects.csv` and `summary.md` of a cohort's `results` into `out`; an error naming
/// the runs that failed, if any did.
pub fn write(plan: &Plan, results: &[RunResult], out: &Path, emit: &dyn Fn(&str)) -> Result<()> {
    AtomicFile::new(&out.join("subjects.csv"))?
        .write_all(subjects_csv(plan, results).as_bytes())?;
    let text = summary(plan, results);
    AtomicFile::new(&out.join("summary.md"))?.write_all(text.as_bytes())?;
    emit(&text);
    emit(&format!(
        "wrote {}/subjects.csv and summary.md\n",
        out.display()
    ));
    if results.iter().any(|r| r.output.is_err()) {
        return Err(crate::error::Error::Simulation(format!(
            "runs failed: {}",
            results
                .iter()
                .filter(|r| r.output.is_err())
                .map(|r| r.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    Ok(())
}

/// The per-subject values of `key` by condition, for figures.
pub fn by_condition(plan: &Plan, results: &[RunResult], key: &str) -> Vec<(String, Vec<f64>)> {
    let (conditions, keys, values) = values_by_condition(plan, results);
    match keys.iter().position(|k| k == key) {
        Some(ki) => conditions.into_iter().zip(values[ki].clone()).collect(),
        None => Vec::new(),
    }
}

/// The metrics whose values vary over the cohort's runs (for the default box plots).
pub fn varying(plan: &Plan, results: &[RunResult]) -> Vec<String> {
    let (_, keys, values) = values_by_condition(plan, results);
    keys.into_iter()
        .zip(values)
        .filter(|(_, per)| {
            let all: Vec<f64> = per.iter().flatten().copied().collect();
            all.len() > 1
                && all
                    .iter()
                    .any(|v| (v - all[0]).abs() > 1e-12 * all[0].abs().max(1.0))
        })
        .map(|(k, _)| k)
        .collect()
}

/// A curve: its name, the bins' starts, the means and SDs over subjects.
pub type Curve = (String, Vec<f64>, Vec<f64>, Vec<f64>);

/// A run's curve as folded into its metrics, if it has one.
fn curve_of(o: &RunOutput) -> Option<Vec<f64>> {
    o.metrics.0.iter().find_map(|(k, v)| match v {
        MetricValue::ByName(xs) if k == CURVE_METRIC => Some(xs.iter().map(|(_, x)| *x).collect()),
        _ => None,
    })
}

/// The mean curve per condition over subjects, then `beside`'s (SD 0), named by `beside_name`.
pub fn curves(
    plan: &Plan,
    results: &[RunResult],
    beside: Option<(&str, &RunOutput)>,
) -> Vec<Curve> {
    let Some(c) = &plan.cohort.curve else {
        return Vec::new();
    };
    let (conditions, _, _) = values_by_condition(plan, results);
    let starts: Vec<f64> = (0..c.bins)
        .map(|b| b as f64 * c.period / c.bins as f64)
        .collect();
    conditions
        .into_iter()
        .map(|cond| {
            let per_subject: Vec<Vec<f64>> = results
                .iter()
                .filter(|r| condition_of(&r.name) == cond)
                .filter_map(|r| r.output.as_ref().ok())
                .filter_map(curve_of)
                .collect();
            let (means, sds): (Vec<f64>, Vec<f64>) = (0..c.bins)
                .map(|b| {
                    let v: Vec<f64> = per_subject.iter().map(|s| s[b]).collect();
                    if v.is_empty() {
                        (f64::NAN, f64::NAN)
                    } else {
                        mean_sd(&v)
                    }
                })
                .unzip();
            (cond, starts.clone(), means, sds)
        })
        .chain(beside.and_then(|(name, o)| {
            let means = curve_of(o)?;
            let sds = vec![0.0; means.len()];
            Some((name.to_string(), starts.clone(), means, sds))
        }))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wrapped_phase_is_unwrapped_and_a_continuous_one_is_left_alone() {
        let wrapped = [90.0, 99.0, 2.0, 50.0, 98.5, 0.5];
        assert_eq!(
            unwrapped(&wrapped, 100.0),
            [90.0, 99.0, 102.0, 150.0, 198.5, 200.5]
        );
        let continuous = [0.0, 60.0, 120.0, 130.0];
        assert_eq!(unwrapped(&continuous, 100.0), continuous);
    }
}
