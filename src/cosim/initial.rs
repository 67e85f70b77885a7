//! The initial joint state from a scenario's `[initial]` table, by joint name.
//!
//! For a revolute joint `j`: `j_deg` and `j_rate_deg_per_s`; for a prismatic one: `j_m` and
//! `j_rate_m_per_s`. Absent keys are 0. A key that names no coordinate of the model is an error
//! naming the known keys; a coordinate outside its joint's limits is an error.

use crate::error::Result;
use crate::model::{JointKind, PlanarModel};
use crate::scenario::Scenario;
use std::collections::BTreeMap;

/// The keys `[initial]` may hold for `model`'s joints, with the joint index, whether it is a
/// rate, and the factor from the key's unit to SI.
fn keys(model: &PlanarModel) -> Vec<(String, usize, bool, f64)> {
    let mut out = Vec::new();
    for (j, joint) in model.joints.iter().enumerate() {
        match joint.kind {
            JointKind::Revolute { .. } => {
                let r = std::f64::consts::PI / 180.0;
                out.push((format!("{}_deg", joint.name), j, false, r));
                out.push((format!("{}_rate_deg_per_s", joint.name), j, true, r));
            }
            JointKind::Prismatic { .. } => {
                out.push((format!("{}_m", joint.name), j, false, 1.0));
                out.push((format!("{}_rate_m_per_s", joint.name), j, true, 1.0));
            }
        }
    }
    out
}

/// The coordinates and rates (SI, model convention) that `[section]` `values` give `model`'s
/// joints; `other` are the section's keys that are not joint coordinates (read by the robot).
pub fn joint_state(
    model: &PlanarModel,
    values: &BTreeMap<String, f64>,
    scenario: &Scenario,
    section: &str,
    other: &[&str],
) -> Result<(Vec<f64>, Vec<f64>)> {
    let known = keys(model);
    let n = model.ndofs();
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    for (key, &value) in values {
        let path = format!("{section}.{key}");
        if other.contains(&key.as_str()) {
            continue;
        }
        let Some((_, j, rate, factor)) = known.iter().find(|(k, ..)| k == key) else {
            let names: Vec<&str> = known
                .iter()
                .map(|(k, ..)| k.as_str())
                .chain(other.iter().copied())
                .collect();
            return Err(scenario.error_at(
                &path,
                format!(
                    "{path} names no joint coordinate of {}; known keys: {}",
                    model.source,
                    names.join(", ")
                ),
            ));
        };
        if !value.is_finite() {
            return Err(scenario.error_at(&path, format!("{path} must be finite, got {value}")));
        }
        let si = value * factor;
        if *rate {
            qd[*j] = si;
        } else {
            if let Some([lo, hi]) = model.joints[*j].limits {
                if si < lo - 1e-12 || si > hi + 1e-12 {
                    return Err(scenario.error_at(
                        &path,
                        format!(
                            "{path} = {value} is outside the limits [{}, {}] of joint '{}' (in the key's unit)",
                            crate::metrics::fmt(lo / factor),
                            crate::metrics::fmt(hi / factor),
                            model.joints[*j].name,
                        ),
                    ));
                }
            }
            q[*j] = si;
        }
    }
    Ok((q, qd))
}
