//! The human-torque estimator the stiffness controller uses (Eqs. 9–12): the learned network
//! h(F_sh, F_th, θ, θ̇) read from a weights file (`rehabsim-mlp/1`, see [`crate::nn`]), or,
//! for comparison, the truth (the ceiling a learned estimator can reach).
//!
//! On the bilateral trainer one motor carries both legs, and Fig. 3's one estimate τ̂_h feeds
//! its one stiffness law: the `learned` estimator there is one network for the crank,
//! h(F_sh,R, F_th,R, F_sh,L, F_th,L, θ, θ̇), trained on the crank's Eq. 12 target
//! ([`BILATERAL_INPUTS`]); `learned_per_side` runs the one-leg network on each side's load
//! cells at that side's gait phase and sums the two (one estimator per side).

use super::config::{EstimatorSection, Kind, DEFAULT_BILATERAL_WEIGHTS, DEFAULT_WEIGHTS};
use crate::error::{Error, Result};
use crate::nn::Mlp;
use crate::scenario::Scenario;
use std::f64::consts::TAU;

/// The network's inputs, in the order it takes them (Eq. 9's x = [F_sh, F_th, Θ, Θ̇]).
pub const INPUTS: [&str; 4] = ["f_sh_n", "f_th_n", "crank_rad", "crank_speed_radps"];

/// The bilateral trainer's crank estimator's inputs: both legs' load cells, right then left,
/// and the crank.
pub const BILATERAL_INPUTS: [&str; 6] = [
    "f_sh_right_n",
    "f_th_right_n",
    "f_sh_left_n",
    "f_th_left_n",
    "crank_rad",
    "crank_speed_radps",
];

/// h's inputs from the load cells (`[F_th, F_sh]`, as the sensors deliver them), the crank
/// encoder's angle (taken within the gait cycle, [0, 2π)) and the controller's crank speed.
pub fn inputs(load_cells_n: [f64; 2], crank_rad: f64, speed_radps: f64) -> [f64; 4] {
    [
        load_cells_n[1],
        load_cells_n[0],
        crank_rad.rem_euclid(TAU),
        speed_radps,
    ]
}

/// The crank estimator's inputs ([`BILATERAL_INPUTS`]) from both legs' load cells (each
/// `[F_th, F_sh]`, right then left), the crank encoder's angle and the controller's speed.
pub fn bilateral_inputs(load_cells_n: [[f64; 2]; 2], crank_rad: f64, speed_radps: f64) -> [f64; 6] {
    let [r, l] = load_cells_n;
    [
        r[1],
        r[0],
        l[1],
        l[0],
        crank_rad.rem_euclid(TAU),
        speed_radps,
    ]
}

/// The inputs a network for the trainer takes (`bilateral`: the bilateral trainer's crank
/// estimator's).
pub fn input_names(bilateral: bool) -> &'static [&'static str] {
    if bilateral {
        &BILATERAL_INPUTS
    } else {
        &INPUTS
    }
}

/// A human-torque estimator.
#[derive(Clone, Debug, PartialEq)]
pub enum Estimator {
    /// The one-leg trainer's network ([`INPUTS`]).
    Learned(Box<Mlp>),
    /// The bilateral trainer's network for the crank ([`BILATERAL_INPUTS`]).
    Crank(Box<Mlp>),
    /// The one-leg network on each side of the bilateral trainer, summed; the left side's
    /// crank input is the crank less the left's phase lag (rad), its angle in its own cycle.
    PerSide(Box<Mlp>, f64),
    /// The truth.
    Truth,
}

impl Estimator {
    /// The estimator of `section` (`[estimator]`, if the file has one), `human`: whether a
    /// subject is strapped in, `left_phase`: on the bilateral trainer, how far the left leg's
    /// cycle lags the right's (a fraction); an error when its weights are missing or do not
    /// fit, or when it has no human to estimate.
    pub fn from_scenario(
        scenario: &Scenario,
        section: Option<&EstimatorSection>,
        human: bool,
        left_phase: Option<f64>,
    ) -> Result<Option<Estimator>> {
        let Some(section) = section else {
            return Ok(None);
        };
        if !human {
            return Err(scenario.error_at(
                "estimator",
                "[estimator] estimates a human's torque: it needs a [subject] strapped in",
            ));
        }
        let weights = |default: &str| section.weights.as_deref().unwrap_or(default).to_string();
        Ok(Some(match (section.kind, left_phase) {
            (Kind::Truth, _) => Estimator::Truth,
            (Kind::Learned, None) => {
                Estimator::Learned(Box::new(learned(scenario, &weights(DEFAULT_WEIGHTS), false)?))
            }
            (Kind::Learned, Some(_)) => Estimator::Crank(Box::new(learned(
                scenario,
                &weights(DEFAULT_BILATERAL_WEIGHTS),
                true,
            )?)),
            (Kind::LearnedPerSide, Some(phase)) => Estimator::PerSide(
                Box::new(learned(scenario, &weights(DEFAULT_WEIGHTS), false)?),
                TAU * phase,
            ),
            (Kind::LearnedPerSide, None) => {
                return Err(scenario.error_at(
                    "estimator.kind",
                    "estimator.kind = \"learned_per_side\" sums an estimate per leg of the bilateral trainer: it needs a [bilateral] section (the one-leg trainer's is \"learned\")",
                ))
            }
        }))
    }

    /// τ̂_h (N·m) from the load cells (each leg's `[F_th, F_sh]`, N: the right (or only) leg's,
    /// then the left's), the crank encoder's angle (rad), the controller's crank speed (rad/s)
    /// and, for the truth estimator, the true human torque at the crank (N·m; 0 when it is not
    /// delivered).
    pub fn estimate(
        &self,
        load_cells_n: [[f64; 2]; 2],
        crank_rad: f64,
        speed_radps: f64,
        true_human_torque_nm: Option<f64>,
    ) -> f64 {
        match self {
            Estimator::Learned(net) => {
                net.predict(&inputs(load_cells_n[0], crank_rad, speed_radps))
            }
            Estimator::Crank(net) => {
                net.predict(&bilateral_inputs(load_cells_n, crank_rad, speed_radps))
            }
            Estimator::PerSide(net, lag) => {
                net.predict(&inputs(load_cells_n[0], crank_rad, speed_radps))
                    + net.predict(&inputs(load_cells_n[1], crank_rad - lag, speed_radps))
            }
            Estimator::Truth => true_human_torque_nm.unwrap_or(0.0),
        }
    }
}

/// The network of `weights` (`estimator.weights`, or its default), resolved against the
/// scenario's folder: the one-leg network's [`INPUTS`], or with `bilateral` the crank
/// network's [`BILATERAL_INPUTS`].
fn learned(scenario: &Scenario, weights: &str, bilateral: bool) -> Result<Mlp> {
    let path = scenario.resolve(weights);
    let training = if bilateral {
        "scenarios/sixbar_bilateral_training.toml --out assets/sixbar_bilateral_estimator.json"
    } else {
        "scenarios/sixbar_training.toml"
    };
    let text = std::fs::read_to_string(&path).map_err(|e| {
        scenario.error_at(
            "estimator.weights",
            format!(
                "estimator.weights = \"{weights}\": cannot read {} ({e}); write it with `rehabsim train-estimator {training}`",
                path.display()
            ),
        )
    })?;
    Mlp::from_json(&text, &path.display().to_string(), input_names(bilateral))
        .map_err(|e| scenario.error_at("estimator.weights", format!("estimator.weights: {e}")))
}

/// Reads a one-leg weights file outside a scenario (the training's own checks).
pub fn load(path: &std::path::Path) -> Result<Mlp> {
    load_with(path, &INPUTS)
}

/// Reads a weights file of the network with `inputs` outside a scenario.
pub fn load_with(path: &std::path::Path, inputs: &[&str]) -> Result<Mlp> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let file = path.display().to_string();
    // The loader's messages name the file already.
    Mlp::from_json(&text, &file, inputs).map_err(|m| Error::Scenario {
        message: m
            .strip_prefix(&format!("{file}: "))
            .unwrap_or(&m)
            .to_string(),
        file,
    })
}
