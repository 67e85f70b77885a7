//! The human-torque estimator the stiffness controller uses (Eqs. 9–12): the learned network
//! h(F_sh, F_th, θ, θ̇) read from a weights file (`rehabsim-mlp/1`, see [`crate::nn`]), or,
//! for comparison, the truth (the ceiling a learned estimator can reach).

use super::controller::Sensors;
use super::setup::{Mode, SixbarFile};
use crate::error::{Error, Result};
use crate::nn::Mlp;
use crate::scenario::Scenario;
use serde::Deserialize;
use std::f64::consts::TAU;

/// The network's inputs, in the order it takes them (Eq. 9's x = [F_sh, F_th, Θ, Θ̇]).
pub const INPUTS: [&str; 4] = ["f_sh_n", "f_th_n", "crank_rad", "crank_speed_radps"];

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

/// Which estimator.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// The learned network in `weights`.
    Learned,
    /// The true human torque (the simulation knows it): the ceiling.
    Truth,
}

/// `[estimator]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimatorSection {
    /// `learned` or `truth`.
    pub kind: Kind,
    /// The weights file of `learned`, relative to the scenario (as `train-estimator` writes).
    #[serde(default = "default_weights")]
    pub weights: String,
}

fn default_weights() -> String {
    "../assets/sixbar_estimator.json".into()
}

/// A human-torque estimator.
#[derive(Clone, Debug, PartialEq)]
pub enum Estimator {
    /// The network.
    Learned(Box<Mlp>),
    /// The truth.
    Truth,
}

impl Estimator {
    /// The scenario's estimator; an error when its weights are missing or do not fit, when it
    /// has no human to estimate, or when stiffness control has none.
    pub fn from_scenario(
        scenario: &Scenario,
        file: &SixbarFile,
        human: bool,
    ) -> Result<Option<Estimator>> {
        let stiffness = file.controller.mode == Mode::Stiffness;
        let Some(section) = &file.estimator else {
            if stiffness {
                return Err(scenario.error_at(
                    "controller.mode",
                    "controller.mode = \"stiffness\" needs an [estimator] (kind = \"learned\" with its weights, or \"truth\")",
                ));
            }
            return Ok(None);
        };
        if !human {
            return Err(scenario.error_at(
                "estimator",
                "[estimator] estimates a human's torque: it needs a [subject] strapped in",
            ));
        }
        if stiffness {
            let st = &file.controller.stiffness;
            let key = |k: &str| format!("controller.stiffness.{k}");
            scenario.check_range(
                &key("k_max_nm_per_rad"),
                st.k_max_nm_per_rad,
                0.0..1e6,
                "a stiffness (N·m/rad)",
            )?;
            scenario.check_range(
                &key("k_min_nm_per_rad"),
                st.k_min_nm_per_rad,
                0.0..st.k_max_nm_per_rad + 1e-9,
                "a stiffness (N·m/rad) no larger than k_max_nm_per_rad",
            )?;
            scenario.check_range(
                &key("carry_torque_nm"),
                st.carry_torque_nm,
                1e-6..1e4,
                "a positive torque (N·m)",
            )?;
            scenario.check_range(
                &key("average_s"),
                st.average_s,
                0.0..1e3,
                "a time constant (s)",
            )?;
            scenario.check_range(
                &key("human_filter_s"),
                st.human_filter_s,
                0.0..10.0,
                "a time constant (s)",
            )?;
        }
        Ok(Some(match section.kind {
            Kind::Truth => Estimator::Truth,
            Kind::Learned => {
                let path = scenario.resolve(&section.weights);
                let text = std::fs::read_to_string(&path).map_err(|e| {
                    scenario.error_at(
                        "estimator.weights",
                        format!(
                            "estimator.weights = \"{}\": cannot read {} ({e}); write it with `rehabsim train-estimator scenarios/sixbar_training.toml`",
                            section.weights,
                            path.display()
                        ),
                    )
                })?;
                let net =
                    Mlp::from_json(&text, &path.display().to_string(), &INPUTS).map_err(|e| {
                        scenario.error_at("estimator.weights", format!("estimator.weights: {e}"))
                    })?;
                Estimator::Learned(Box::new(net))
            }
        }))
    }

    /// τ̂_h (N·m) from the sensors and the controller's crank speed.
    pub fn estimate(&self, s: &Sensors, speed_radps: f64) -> f64 {
        match self {
            Estimator::Learned(net) => {
                net.predict(&inputs(s.load_cells_n, s.crank_rad, speed_radps))
            }
            Estimator::Truth => s.true_human_torque_nm.unwrap_or(0.0),
        }
    }
}

/// Reads a weights file outside a scenario (the training's own checks).
pub fn load(path: &std::path::Path) -> Result<Mlp> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
        path: path.to_path_buf(),
        source,
    })?;
    Mlp::from_json(&text, &path.display().to_string(), &INPUTS).map_err(|m| Error::Scenario {
        file: path.display().to_string(),
        message: m,
    })
}
