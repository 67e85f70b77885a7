//! Seeded random streams, sensor delays and the sensors' first-order low-pass.
//!
//! Every random draw of a run comes from the scenario's seed, on a stream of its own (sensor
//! noise, the patient, the model estimate, ...), so that the same scenario and seed give
//! bit-identical results and one stream's draws never shift another's.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;

/// The streams of a run's seed, one per source of randomness, named once for every robot (a
/// stream's draws never shift another's, so adding a source never changes the others).
pub mod stream {
    /// Sensor noise: encoders, load cells, inclinometers, torque meters.
    pub const SENSORS: u64 = 1;
    /// The patient's own draws (Appendix B's random effort).
    pub const PATIENT: u64 = 2;
    /// The controller's model of the plant, drawn within its configured error.
    pub const MODEL_ESTIMATE: u64 = 3;
    /// The body's true parameters, drawn within their tolerance of the published ones.
    pub const BODY: u64 = 4;
    /// Faults' draws (a load cell's noise burst, `crate::safety`).
    pub const FAULTS: u64 = 5;
    /// The winches' cable-length encoders (the cable leg's supervisor, `crate::safety`).
    pub const WINCHES: u64 = 6;
}

/// The generator of stream `stream` of seed `seed`.
pub fn rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

/// A zero-mean Gaussian noise source on its own stream.
#[derive(Clone, Debug)]
pub struct Gaussian {
    rng: ChaCha8Rng,
}

impl Gaussian {
    /// The noise of stream `stream` of seed `seed`.
    pub fn new(seed: u64, stream: u64) -> Self {
        Self {
            rng: rng(seed, stream),
        }
    }

    /// A draw with standard deviation `std` (Box–Muller); no draw at all when `std` is 0, so
    /// that a noise-free sensor does not depend on the generator.
    pub fn draw(&mut self, std: f64) -> f64 {
        if std == 0.0 {
            return 0.0;
        }
        let u1: f64 = self.rng.random::<f64>().max(f64::MIN_POSITIVE);
        let u2: f64 = self.rng.random();
        std * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    /// `value` plus a draw of standard deviation `std`.
    pub fn add(&mut self, value: f64, std: f64) -> f64 {
        value + self.draw(std)
    }
}

/// A delay line of whole samples: what is put in comes out `delay` samples later (the first
/// value stands in for the samples before it).
#[derive(Clone, Debug)]
pub struct Delay<T> {
    line: VecDeque<T>,
    delay: usize,
}

impl<T: Clone> Delay<T> {
    /// A line delaying by `delay` samples (0 passes values through).
    pub fn new(delay: usize) -> Self {
        Self {
            line: VecDeque::with_capacity(delay + 1),
            delay,
        }
    }

    /// Puts in the newest sample and returns the one from `delay` samples ago.
    pub fn push(&mut self, value: T) -> T {
        if self.line.is_empty() {
            for _ in 0..self.delay {
                self.line.push_back(value.clone());
            }
        }
        self.line.push_back(value.clone());
        // The line holds `delay + 1` samples here, so there is always one to take.
        self.line.pop_front().unwrap_or(value)
    }
}

/// The weight of a new sample in a first-order low-pass of time constant `tau_s` sampled every
/// `dt_s` (y ← y + w·(x − y), w = dt/(τ + dt), the backward-Euler discretisation); 1 (no
/// filtering) for τ = 0.
pub fn low_pass_weight(dt_s: f64, tau_s: f64) -> f64 {
    if tau_s > 0.0 {
        dt_s / (tau_s + dt_s)
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_delay_line_returns_what_went_in_that_many_samples_ago() {
        let mut d = Delay::new(2);
        let out: Vec<i32> = (1..=5).map(|x| d.push(x)).collect();
        assert_eq!(out, [1, 1, 1, 2, 3]);
        let mut none = Delay::new(0);
        assert_eq!(none.push(7), 7);
    }

    #[test]
    fn gaussian_draws_have_the_asked_spread_and_are_seeded() {
        let mut g = Gaussian::new(5, 1);
        let xs: Vec<f64> = (0..20_000).map(|_| g.draw(2.0)).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64).sqrt();
        assert!(mean.abs() < 0.05 && (sd - 2.0).abs() < 0.05, "{mean} {sd}");
        let mut again = Gaussian::new(5, 1);
        assert_eq!(again.draw(2.0), xs[0]);
        let mut other = Gaussian::new(5, 2);
        assert_ne!(other.draw(2.0), xs[0]);
    }
}
