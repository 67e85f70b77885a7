//! A bounded, seeded global minimiser behind an interface of our own: callers give a cost on
//! a box and get the best point back; which crate does the search (today basin's bounded
//! CMA-ES, pinned in `Cargo.toml`) stays in this file.
//!
//! The search runs on the unit cube (each coordinate scaled to its bounds), so one initial
//! step size fits every parameter whatever its unit. A cost may be `+∞` or NaN for a point
//! that cannot be evaluated; such points rank last.

use basin::{
    BoundedCmaEs, BoxBounds, Constrained, ConstraintSet, CostFunction, DenseMatrix, Executor,
};
use std::convert::Infallible;

/// One bounded search: where it starts, how far it looks, how long, and its seed.
#[derive(Debug, Clone)]
pub struct Search {
    /// Lower bound of each parameter.
    pub lower: Vec<f64>,
    /// Upper bound of each parameter (> lower).
    pub upper: Vec<f64>,
    /// Start, inside the bounds.
    pub start: Vec<f64>,
    /// Initial step as a fraction of each parameter's range, in (0, 1].
    pub step_fraction: f64,
    /// Population per generation; `None` for the method's default (4 + ⌊3 ln n⌋).
    pub population: Option<usize>,
    /// Generations at most.
    pub max_generations: u64,
    /// Seed of the search's random numbers: the same seed gives the same result.
    pub seed: u64,
}

/// The best point a search found.
#[derive(Debug, Clone, PartialEq)]
pub struct Minimum {
    /// The point, in the caller's units.
    pub x: Vec<f64>,
    /// Its cost.
    pub cost: f64,
    /// How many times the cost was evaluated.
    pub evaluations: u64,
}

struct Scaled<'a, F> {
    cost: &'a F,
    lower: &'a [f64],
    upper: &'a [f64],
}

/// From the unit cube to the caller's units.
fn unscale(u: &[f64], lower: &[f64], upper: &[f64]) -> Vec<f64> {
    u.iter()
        .zip(lower.iter().zip(upper))
        .map(|(u, (lo, hi))| lo + u.clamp(0.0, 1.0) * (hi - lo))
        .collect()
}

impl<F: Fn(&[f64]) -> f64> CostFunction for Scaled<'_, F> {
    type Param = Vec<f64>;
    type Output = f64;
    type Error = Infallible;

    fn cost(&self, u: &Self::Param) -> Result<f64, Self::Error> {
        let c = (self.cost)(&unscale(u, self.lower, self.upper));
        Ok(if c.is_nan() { f64::INFINITY } else { c })
    }
}

/// Minimise `cost` over the box with bounded CMA-ES. Errors on a malformed search (lengths
/// that differ, empty or inverted bounds, a start outside them, a step outside (0, 1]).
pub fn minimize(cost: impl Fn(&[f64]) -> f64, search: &Search) -> Result<Minimum, String> {
    let n = search.lower.len();
    if n == 0 || search.upper.len() != n || search.start.len() != n {
        return Err(format!(
            "bounds and start must have one entry per parameter (lower {}, upper {}, start {})",
            n,
            search.upper.len(),
            search.start.len()
        ));
    }
    for i in 0..n {
        let (lo, hi, x) = (search.lower[i], search.upper[i], search.start[i]);
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(format!(
                "parameter {i}: bounds [{lo}, {hi}] must be finite with lower < upper"
            ));
        }
        if !(lo..=hi).contains(&x) {
            return Err(format!("parameter {i}: start {x} is outside [{lo}, {hi}]"));
        }
    }
    if !(search.step_fraction > 0.0 && search.step_fraction <= 1.0) {
        return Err(format!(
            "step fraction {} must be in (0, 1]",
            search.step_fraction
        ));
    }
    let scaled = Scaled {
        cost: &cost,
        lower: &search.lower,
        upper: &search.upper,
    };
    let start: Vec<f64> = (0..n)
        .map(|i| (search.start[i] - search.lower[i]) / (search.upper[i] - search.lower[i]))
        .collect();
    let bounds = BoxBounds::new(Some(vec![0.0; n]), Some(vec![1.0; n]));
    let problem = Constrained::new(scaled, ConstraintSet::new().with_bounds(bounds));
    let mut solver = BoundedCmaEs::<Vec<f64>, DenseMatrix>::new(search.seed, search.step_fraction)
        .with_absolute_distribution_size_tolerance(1e-9);
    if let Some(l) = search.population {
        solver = solver.with_lambda(l.max(2));
    }
    let result = Executor::from_start(problem, solver, start)
        .max_iter(search.max_generations)
        .run()
        .map_err(|e| format!("the optimiser failed: {e:?}"))?;
    let evaluations = result.cost_evals();
    let best = result
        .selected_record()
        .ok_or_else(|| "the optimiser returned no point".to_string())?;
    let cost = best.cost.unwrap_or(f64::INFINITY);
    Ok(Minimum {
        x: unscale(best.param.as_slice(), &search.lower, &search.upper),
        cost,
        evaluations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn search(seed: u64) -> Search {
        Search {
            lower: vec![-5.0, 0.0, 10.0],
            upper: vec![5.0, 2.0, 30.0],
            start: vec![4.0, 1.9, 11.0],
            step_fraction: 0.3,
            population: None,
            max_generations: 400,
            seed,
        }
    }

    #[test]
    fn finds_a_shifted_minimum_in_the_callers_units_and_repeats_with_its_seed() {
        let f =
            |x: &[f64]| (x[0] - 1.5).powi(2) + 10.0 * (x[1] - 0.25).powi(2) + (x[2] - 20.0).abs();
        let a = minimize(f, &search(7)).unwrap();
        assert!(
            (a.x[0] - 1.5).abs() < 1e-3 && (a.x[1] - 0.25).abs() < 1e-3,
            "{a:?}"
        );
        assert!((a.x[2] - 20.0).abs() < 1e-2, "{a:?}");
        assert!(a.evaluations > 100);
        assert_eq!(a, minimize(f, &search(7)).unwrap());
    }

    #[test]
    fn infinite_and_nan_costs_rank_last_and_a_bound_holds() {
        // The minimum of the smooth part (x0 = −3) lies where the cost is infinite.
        let f = |x: &[f64]| {
            if x[0] < 0.0 {
                f64::NAN
            } else if x[1] > 1.0 {
                f64::INFINITY
            } else {
                (x[0] + 3.0).powi(2) + (x[1] - 3.0).powi(2) + x[2]
            }
        };
        let m = minimize(f, &search(3)).unwrap();
        assert!(
            m.x[0] >= 0.0 && m.x[0] < 0.05 && m.x[1] <= 1.0 && m.x[1] > 0.95,
            "{m:?}"
        );
        assert!((m.x[2] - 10.0).abs() < 0.05, "{m:?}");
    }

    #[test]
    fn a_malformed_search_is_an_error() {
        let f = |_: &[f64]| 0.0;
        let mut s = search(1);
        s.start[1] = 3.0;
        assert!(minimize(f, &s).unwrap_err().contains("outside"));
        let mut s = search(1);
        s.upper[0] = -5.0;
        assert!(minimize(f, &s).unwrap_err().contains("lower < upper"));
        let mut s = search(1);
        s.step_fraction = 0.0;
        assert!(minimize(f, &s).is_err());
    }
}
