//! The paper's bilateral trainer (Section 2.1, Fig. 1a: "a bilateral system for both right
//! and left leg", "actuated by a single motor"), read from its URDF
//! ([`super::urdf::write_bilateral`]): two copies of the linkage on one crank, in the one
//! sagittal plane, the left's crank pin a fraction of a turn behind the right's. The setup
//! checks that the left linkage is the right's (the same design and bodies but the crank's
//! phase) and that the phase is the paper's half a cycle, or that the scenario says which it
//! is (`bilateral.left_phase_pct`).
//!
//! Both sides are read in the one crank coordinate q (the right at heel strike at q = 0): the
//! left side's linkage at q is the design at q − φ, φ = 2π × the phase, so its gait fraction
//! is q / 2π − phase and its heel strike is at q = φ.

use super::config::{BilateralSection, SixbarFile};
use super::model::{Linkage, Shaft};
use super::urdf::SIDE_SUFFIXES;
use crate::error::Result;
use crate::model::PlanarModel;
use crate::scenario::Scenario;
use std::f64::consts::TAU;

/// How close the URDF's phase must be to the one the scenario says (or to half a cycle),
/// in cycles: the URDF's nine decimals of a metre put the crank pins within 1e-8 of a turn.
pub const PHASE_TOLERANCE: f64 = 1e-6;

/// How close the left linkage's dimensions (m, rad) and bodies (kg, kg·m², m) must be to the
/// right's: the URDF's nine decimals, with room.
pub const COPY_TOLERANCE: f64 = 1e-6;

/// The half cycle apart the paper's trainer walks its legs, as a fraction of the cycle.
pub const HALF_CYCLE: f64 = 0.5;

/// The bilateral trainer's left side (the right is the setup's linkage).
#[derive(Clone, Debug, PartialEq)]
pub struct Left {
    /// The left linkage, in the crank coordinate (with the crank's body, as the URDF has it).
    pub linkage: Linkage,
    /// How far the left leg's gait cycle lags the right's, a fraction in [0, 1).
    pub phase: f64,
}

impl Left {
    /// The crank's shaft: the right side's model (with the crank) and the left's without it.
    pub fn shaft(&self, right: &Linkage) -> Shaft {
        Shaft {
            sides: vec![right.clone(), self.linkage.without_crank()],
        }
    }
}

/// An error about `model.urdf`, naming the file.
fn urdf_error(scenario: &Scenario, file: &SixbarFile, e: impl std::fmt::Display) -> crate::Error {
    scenario.error_at(
        "model.urdf",
        format!("model.urdf = \"{}\": {e}", file.model.urdf),
    )
}

/// Whether `model` is the bilateral trainer's URDF (it has a right side's coupler).
pub fn is_bilateral(model: &PlanarModel) -> bool {
    model
        .joint_index(&format!("coupler_joint{}", SIDE_SUFFIXES[0]))
        .is_some()
}

/// Reads both sides of the bilateral trainer from `model` and checks them against
/// `section`: the right linkage, and the left.
pub fn read(
    scenario: &Scenario,
    file: &SixbarFile,
    model: &PlanarModel,
    section: &BilateralSection,
) -> Result<(Linkage, Left)> {
    let g = file.physics.gravity_mps2;
    let [right, left] = SIDE_SUFFIXES.map(|sfx| Linkage::side_of(model, g, sfx));
    let (right, left) = match (right, left) {
        (Ok(r), Ok(l)) => (r, l),
        (Err(e), _) | (_, Err(e)) => {
            return Err(urdf_error(
                scenario,
                file,
                format!("[bilateral] needs the bilateral trainer's URDF (two linkages on one crank, `rehabsim synth-sixbar --bilateral-out`): {e}"),
            ))
        }
    };
    if let Some(what) = difference(&right, &left) {
        return Err(urdf_error(
            scenario,
            file,
            format!("the left linkage is not a copy of the right's: {what}"),
        ));
    }
    let phase = phase_of(&right, &left);
    check_phase(scenario, file, section, phase)?;
    Ok((
        right,
        Left {
            linkage: left,
            phase,
        },
    ))
}

/// How far the left crank pin is behind the right's, a fraction of the turn in [0, 1).
fn phase_of(right: &Linkage, left: &Linkage) -> f64 {
    let (r, l) = (&right.design, &left.design);
    (r.crank_direction * (r.crank_at_heel_strike_rad - l.crank_at_heel_strike_rad) / TAU)
        .rem_euclid(1.0)
}

/// The distance between two phases on the cycle (fractions).
fn phase_distance(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(1.0);
    d.min(1.0 - d)
}

/// Checks the URDF's `phase` against what the scenario says (`bilateral.left_phase_pct`) or,
/// when it says nothing, against the paper's half a cycle.
fn check_phase(
    scenario: &Scenario,
    file: &SixbarFile,
    section: &BilateralSection,
    phase: f64,
) -> Result<()> {
    let key = "bilateral.left_phase_pct";
    let urdf = &file.model.urdf;
    let pct = 100.0 * phase;
    match section.left_phase_pct {
        None if phase_distance(phase, HALF_CYCLE) > PHASE_TOLERANCE => Err(scenario.error_at(
            key,
            format!(
                "model.urdf = \"{urdf}\" puts the left leg {pct:.4} % of the gait cycle behind the right, not half a cycle (50 %) as the paper's bilateral trainer walks its legs; to simulate this device, say so: {key} = {pct:.4}"
            ),
        )),
        None => Ok(()),
        Some(said) => {
            scenario.check_range(key, said, 0.0..100.0, "a phase lag (% of the gait cycle)")?;
            if phase_distance(phase, said / 100.0) > PHASE_TOLERANCE {
                return Err(scenario.error_at(
                    key,
                    format!(
                        "{key} = {said}, but model.urdf = \"{urdf}\" puts the left leg {pct:.4} % of the gait cycle behind the right"
                    ),
                ));
            }
            Ok(())
        }
    }
}

/// What differs between the two sides beyond the crank's phase (and the crank body they
/// share), if anything.
fn difference(right: &Linkage, left: &Linkage) -> Option<String> {
    let (r, l) = (&right.design, &left.design);
    let dims = [
        ("crank pivot A x (m)", r.a[0], l.a[0]),
        ("crank pivot A y (m)", r.a[1], l.a[1]),
        ("rocker pivot B x (m)", r.b[0], l.b[0]),
        ("rocker pivot B y (m)", r.b[1], l.b[1]),
        ("crank |AD| (m)", r.crank_m, l.crank_m),
        ("coupler |DC| (m)", r.coupler_m, l.coupler_m),
        ("rocker |BC| (m)", r.rocker_m, l.rocker_m),
        (
            "coupler point E x (m)",
            r.e_in_coupler[0],
            l.e_in_coupler[0],
        ),
        (
            "coupler point E y (m)",
            r.e_in_coupler[1],
            l.e_in_coupler[1],
        ),
        ("thigh |GH| (m)", r.thigh_m, l.thigh_m),
        ("shank |HE| (m)", r.shank_he_m, l.shank_he_m),
        ("shank |HK| (m)", r.shank_hk_m, l.shank_hk_m),
        ("ankle offset (rad)", r.ankle_offset_rad, l.ankle_offset_rad),
        ("assembly branch of C", r.branch_c, l.branch_c),
        ("assembly branch of H", r.branch_h, l.branch_h),
    ];
    let names = super::geometry::LINKS;
    let bodies = (1..5).flat_map(|k| {
        let (a, b) = (&right.bodies[k], &left.bodies[k]);
        [
            (format!("{} mass (kg)", names[k]), a.mass_kg, b.mass_kg),
            (
                format!("{} inertia (kg·m²)", names[k]),
                a.inertia_kgm2,
                b.inertia_kgm2,
            ),
            (
                format!("{} centre of mass along its pins (m)", names[k]),
                a.com_in_pins[0],
                b.com_in_pins[0],
            ),
            (
                format!("{} centre of mass across its pins (m)", names[k]),
                a.com_in_pins[1],
                b.com_in_pins[1],
            ),
        ]
    });
    dims.into_iter()
        .map(|(n, a, b)| (n.to_string(), a, b))
        .chain(bodies)
        .find(|(_, a, b)| (a - b).abs() > COPY_TOLERANCE)
        .map(|(n, a, b)| format!("its {n} is {b:.9} against the right's {a:.9}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_are_measured_round_the_cycle() {
        assert!((phase_distance(0.999_999_9, 0.0) - 1e-7).abs() < 1e-12);
        assert!((phase_distance(0.3, 0.5) - 0.2).abs() < 1e-12);
        assert!((phase_distance(0.9, 0.1) - 0.2).abs() < 1e-12);
    }
}
