//! Statistics for comparisons: the Wilcoxon rank-sum (Mann–Whitney U) test of per-cycle
//! quantities between runs, as the six-bar paper's section 3.1 compares passive with active
//! walking. Samples of a periodic signal are correlated from one instant to the next, so each
//! run contributes one value per whole gait cycle (its peak, say), not every sample.
//!
//! The test follows scipy's `mannwhitneyu` (two-sided, `method="auto"`), see [`rank_sum`].

use crate::study::RunResult;

/// U of the first sample and the two-sided p-value, as scipy's `mannwhitneyu` with its
/// default `method="auto"`: the exact distribution of U when a sample has at most 8 values and
/// there are no ties, else the normal approximation with the tie correction of its variance
/// and a continuity correction. `None` when a sample is empty or holds a NaN.
///
/// Not statrs 0.19.1's `mannwhitneyu`: its exact two-sided p-value is wrong for most orders
/// and sizes (measured: [0, 1, 0.5] against [2, 3, 4] gives U = 0, p = 1, where the exact p is
/// 2/20 = 0.1; [2, 3] against [0, 1, 0.5, 0.7] gives p = 1 instead of 2/15), though it matches
/// scipy on the documented example. statrs gives the normal tail (erfc) here.
pub fn rank_sum(x: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    let (n1, n2) = (x.len(), y.len());
    if n1 == 0 || n2 == 0 || x.iter().chain(y).any(|v| v.is_nan()) {
        return None;
    }
    // Ranks, ties averaged.
    let mut all: Vec<(f64, bool)> = x
        .iter()
        .map(|&v| (v, true))
        .chain(y.iter().map(|&v| (v, false)))
        .collect();
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
    let n = all.len();
    let (mut r1, mut ties, mut i) = (0.0, 0.0, 0);
    while i < n {
        let mut j = i;
        while j + 1 < n && all[j + 1].0 == all[i].0 {
            j += 1;
        }
        let rank = 0.5 * ((i + 1) + (j + 1)) as f64;
        let t = (j - i + 1) as f64;
        ties += t * t * t - t;
        r1 += all[i..=j].iter().filter(|a| a.1).count() as f64 * rank;
        i = j + 1;
    }
    let u1 = r1 - (n1 * (n1 + 1)) as f64 / 2.0;
    let prod = (n1 * n2) as f64;
    let u = u1.max(prod - u1);
    let p = if ties == 0.0 && (n1 <= 8 || n2 <= 8) {
        // Exact: the number of orderings giving each U, by recursion on the last value.
        let mut f = vec![vec![vec![0.0f64; n1 * n2 + 1]; n2 + 1]; n1 + 1];
        for a in 0..=n1 {
            for b in 0..=n2 {
                if a == 0 || b == 0 {
                    f[a][b][0] = 1.0;
                    continue;
                }
                for k in 0..=a * b {
                    let from_a = if k >= b { f[a - 1][b][k - b] } else { 0.0 };
                    f[a][b][k] = from_a + f[a][b - 1][k];
                }
            }
        }
        let total: f64 = f[n1][n2].iter().sum();
        let tail: f64 = f[n1][n2][u as usize..].iter().sum();
        (2.0 * tail / total).min(1.0)
    } else {
        let mu = prod / 2.0;
        let nf = n as f64;
        let var = prod / 12.0 * ((nf + 1.0) - ties / (nf * (nf - 1.0)));
        let z = (u - mu - 0.5) / var.sqrt();
        statrs::function::erf::erfc(z / std::f64::consts::SQRT_2).min(1.0)
    };
    Some((u1, p))
}

/// One quantity of one run against the first run.
#[derive(Clone, Debug, PartialEq)]
pub struct RankSum {
    /// The quantity (with its unit).
    pub quantity: String,
    /// The first run's name and the other's.
    pub runs: (String, String),
    /// Cycles in each.
    pub n: (usize, usize),
    /// Each run's median over its cycles.
    pub medians: (f64, f64),
    /// Each run's mean and standard deviation over its cycles (Table 1's "± within-subject").
    pub mean_sd: ((f64, f64), (f64, f64)),
    /// U of the first run's sample.
    pub u: f64,
    /// Two-sided p-value.
    pub p: f64,
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    match s.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => s[n / 2],
        n => 0.5 * (s[n / 2 - 1] + s[n / 2]),
    }
}

/// Mean and (sample) standard deviation.
fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, var.sqrt())
}

/// Every per-cycle quantity the first successful run and another share, tested.
pub fn rank_sums(results: &[RunResult]) -> Vec<RankSum> {
    let ok: Vec<(&str, &crate::robots::RunOutput)> = results
        .iter()
        .filter_map(|r| r.output.as_ref().ok().map(|o| (r.name.as_str(), o)))
        .collect();
    let Some(((first, base), rest)) = ok.split_first() else {
        return vec![];
    };
    let mut out = vec![];
    for (name, o) in rest {
        for (q, x) in &base.per_cycle {
            let Some((_, y)) = o.per_cycle.iter().find(|(k, _)| k == q) else {
                continue;
            };
            if let Some((u, p)) = rank_sum(x, y) {
                out.push(RankSum {
                    quantity: q.clone(),
                    runs: (first.to_string(), name.to_string()),
                    n: (x.len(), y.len()),
                    medians: (median(x), median(y)),
                    mean_sd: (mean_sd(x), mean_sd(y)),
                    u,
                    p,
                });
            }
        }
    }
    out
}

/// The tests as a markdown table (empty when there are none).
pub fn rank_sum_table(tests: &[RankSum]) -> String {
    if tests.is_empty() {
        return String::new();
    }
    let f = crate::metrics::fmt;
    let mut t = String::from(
        "\nWilcoxon rank-sum (Mann-Whitney U, two-sided) on one value per whole gait cycle (the samples of a periodic signal are correlated; one value per cycle is not):\n\n| quantity (per cycle) | runs | cycles | mean ± sd | medians | ratio of medians | U | p |\n|---|---|---|---|---|---:|---:|---:|\n",
    );
    for r in tests {
        let ((m0, s0), (m1, s1)) = r.mean_sd;
        t += &format!(
            "| {} | {} vs {} | {} / {} | {} ± {} / {} ± {} | {} / {} | {} | {} | {} |\n",
            r.quantity,
            r.runs.0,
            r.runs.1,
            r.n.0,
            r.n.1,
            f(m0),
            f(s0),
            f(m1),
            f(s1),
            f(r.medians.0),
            f(r.medians.1),
            f(r.medians.1 / r.medians.0),
            f(r.u),
            f(r.p)
        );
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rank_sum_test_gives_scipys_published_values() {
        // scipy.stats.mannwhitneyu's documented example (ages of male and female staff, after
        // Conover): U = 17, exact two-sided p = 0.1111 (= 14 / 126).
        let (males, females) = ([19.0, 22.0, 16.0, 29.0, 24.0], [20.0, 11.0, 17.0, 12.0]);
        let (u, p) = rank_sum(&males, &females).unwrap();
        assert_eq!(u, 17.0);
        assert!((p - 14.0 / 126.0).abs() < 1e-12, "{p}");
        // Completely separated samples of 10 (beyond the exact method's sizes, as scipy's
        // "auto"): the normal approximation with continuity correction, U = 0 against a mean
        // of 50 and a deviation of √175: p = erfc(49.5 / √175 / √2) = 1.8267e-4.
        let a: Vec<f64> = (0..10).map(f64::from).collect();
        let b: Vec<f64> = (10..20).map(f64::from).collect();
        let (u, p) = rank_sum(&a, &b).unwrap();
        assert_eq!(u, 0.0);
        let expected = statrs::function::erf::erfc(49.5 / 175f64.sqrt() / 2f64.sqrt());
        assert!(
            (p - expected).abs() < 1e-12 * expected && (p - 1.8267e-4).abs() < 1e-8,
            "{p}"
        );
        // Exact p of small samples, against the enumeration of the 20 orderings of 3 + 3.
        let (u, p) = rank_sum(&[0.0, 1.0, 0.5], &[2.0, 3.0, 4.0]).unwrap();
        assert_eq!(u, 0.0);
        assert!((p - 0.1).abs() < 1e-12, "{p}");
        let (u, p) = rank_sum(&[2.0, 0.1, 4.0], &[0.0, 1.0, 0.5]).unwrap();
        assert_eq!(u, 7.0);
        assert!((p - 0.4).abs() < 1e-12, "{p}");
        // Ties: the normal approximation with the tie-corrected variance. [1, 2, 2] against
        // [2, 3, 3, 4]: ranks 1, 3, 3 (the three 2s share 2-4), U = 7 − 6 = 1; the ties (2 ×3,
        // 3 ×2) make Σ(t³ − t) = 30, so σ² = 12/12 (8 − 30/42) and p = erfc((11 − 6 − 0.5) / σ / √2).
        let (u, p) = rank_sum(&[1.0, 2.0, 2.0], &[2.0, 3.0, 3.0, 4.0]).unwrap();
        assert_eq!(u, 1.0);
        let sigma = (8.0f64 - 30.0 / 42.0).sqrt();
        let expected = statrs::function::erf::erfc(4.5 / sigma / 2f64.sqrt());
        assert!((p - expected).abs() < 1e-12, "{p} vs {expected}");
        // The order of the samples does not change a two-sided p.
        let (u, p) = rank_sum(&[2.0, 3.0], &[0.0, 1.0, 0.5, 0.7]).unwrap();
        assert_eq!(u, 8.0);
        assert!((p - 2.0 / 15.0).abs() < 1e-12, "{p}");
        let (u, p2) = rank_sum(&females, &males).unwrap();
        assert_eq!(u, 3.0);
        assert!((p2 - 14.0 / 126.0).abs() < 1e-12, "{p2}");
        assert!(rank_sum(&[1.0, f64::NAN], &[2.0]).is_none());
        assert!(rank_sum(&[], &[2.0]).is_none());
    }

    #[test]
    fn medians_of_odd_and_even_samples() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&[]).is_nan());
    }
}
