//! A joint's model from its `[patient.<joint>]` section: every value checked, the grade's table
//! applied, then Tardieu's R1 and the explicit reflex parameters.

use super::config::{JointSection, MuscleGroup, PatientSection};
use super::fatigue::Fatigue;
use super::reflex::{self, Reflex};
use super::strength::Strength;
use super::tissue::Tissue;
use super::{JointModel, LimbJoint, Subject, STRETCH_TEST_V3_RADPS};
use crate::error::Result;
use crate::scenario::Scenario;

/// One joint's model from its section.
pub(super) fn joint_model(
    scenario: &Scenario,
    section: &PatientSection,
    j: LimbJoint,
    js: &JointSection,
    subject: Subject,
) -> Result<JointModel> {
    let key = |k: &str| format!("patient.{}.{k}", j.name());
    scenario.check_range(
        &key("strength"),
        js.strength,
        1e-6..1.0 + 1e-12,
        "a share of a healthy joint's torque",
    )?;
    let healthy = Strength::of(
        j,
        subject.mass_kg,
        subject.height_m,
        subject.sex,
        &section.age_group,
    )?;
    let range = crate::human::rom::normal(j.name())?;
    let grade = match &js.mas {
        Some(g) => Some(g.row().ok_or_else(|| {
            scenario.error_at(
                &key("mas"),
                format!(
                    "{} = {g}: expected a Modified Ashworth grade, 0, 1, \"1+\", 2, 3 or 4",
                    key("mas")
                ),
            )
        })?),
        None => None,
    };
    let row = grade.as_deref().map(reflex::grade_row).transpose()?;
    let mut tissue = js.passive.then(|| Tissue::of(j)).transpose()?;
    if let (Some(t), Some(r)) = (tissue.as_mut(), row.as_ref()) {
        t.stiffness_multiplier = r.tissue_multiplier;
        t.damping_nms_per_rad *= r.damping_multiplier;
    }
    let reflex = spastic_reflex(scenario, j, js, row.as_ref(), &healthy, subject, range.deg)?;
    let rigidity = match &js.rigidity {
        Some(r) => {
            scenario.check_all(
                &format!("patient.{}.rigidity", j.name()),
                &[
                    ("torque_nm", r.torque_nm, 0.0..1e3, "a torque (N·m)"),
                    (
                        "stiffness_nm_per_rad",
                        r.stiffness_nm_per_rad,
                        0.0..1e4,
                        "a stiffness (N·m/rad)",
                    ),
                    (
                        "damping_nms_per_rad",
                        r.damping_nms_per_rad,
                        0.0..1e3,
                        "a damping (N·m·s/rad)",
                    ),
                ],
            )?;
            Some([r.torque_nm, r.stiffness_nm_per_rad, r.damping_nms_per_rad])
        }
        None => None,
    };
    let fatigue = if section.fatigue {
        let mut f = Fatigue::of(j)?;
        if let Some(x) = js.fatigue_f_per_s {
            scenario.check_range(&key("fatigue_f_per_s"), x, 1e-9..1.0, "a rate (1/s)")?;
            f.f_per_s = x;
        }
        if let Some(x) = js.fatigue_r_per_s {
            scenario.check_range(&key("fatigue_r_per_s"), x, 1e-9..1.0, "a rate (1/s)")?;
            f.r_per_s = x;
        }
        Some(f)
    } else {
        None
    };
    Ok(JointModel {
        joint: j,
        tissue,
        reflex,
        rigidity,
        healthy,
        strength: js.strength,
        fatigue,
    })
}

/// The reflex of a spastic joint: the grade's parameters, Tardieu's R1, then explicit ones.
fn spastic_reflex(
    scenario: &Scenario,
    j: LimbJoint,
    js: &JointSection,
    row: Option<&reflex::GradeRow>,
    healthy: &Strength,
    subject: Subject,
    range_deg: [f64; 2],
) -> Result<Option<Reflex>> {
    let key = |k: &str| format!("patient.{}.{k}", j.name());
    let explicit = js.reflex.clone().unwrap_or_default();
    if row.is_none() && js.reflex.is_none() {
        if js.tardieu_r1_deg.is_some() {
            return Err(scenario.error_at(
                &key("tardieu_r1_deg"),
                format!(
                    "{} needs a grade ({}) or [{}] parameters for the reflex it places",
                    key("tardieu_r1_deg"),
                    key("mas"),
                    key("reflex")
                ),
            ));
        }
        return Ok(None);
    }
    let group = js
        .spastic_muscles
        .unwrap_or_else(|| reflex::default_group(j));
    let [lo, hi] = [range_deg[0].to_radians(), range_deg[1].to_radians()];
    let (sigma, shortest) = match group {
        MuscleGroup::Flexors => (-1.0, hi),
        MuscleGroup::Extensors => (1.0, lo),
    };
    let span = hi - lo;
    let mu = explicit.mu_s.unwrap_or(0.1);
    let delay = explicit.delay_s.unwrap_or(0.03);
    let mut lambda = row.map_or(span * 2.0, |r| r.lambda_fraction * span);
    // The grade's torque, scaled from the elbow flexors' to this group by isometric peaks.
    let elbow_flexors = Strength::of(
        LimbJoint::Elbow,
        subject.mass_kg,
        subject.height_m,
        subject.sex,
        "18-25",
    )?
    .peak_isometric_nm(true);
    let scale = healthy.peak_isometric_nm(group == MuscleGroup::Flexors) / elbow_flexors;
    let target = row.map_or(0.0, |r| r.torque_at_100dps_nm) * scale;
    if let Some(r1) = js.tardieu_r1_deg {
        scenario.check_range(
            &key("tardieu_r1_deg"),
            r1,
            range_deg[0]..range_deg[1] + 1e-9,
            "an angle within the joint's normal range (deg)",
        )?;
        // R1 is the catch at V3; rehabsim's V3 is the fastest stretch of its stretch test.
        let v3 = STRETCH_TEST_V3_RADPS;
        lambda = sigma * (r1.to_radians() - shortest) + mu * v3 - v3 * delay;
    }
    if let Some(t) = explicit.threshold_deg {
        scenario.check_range(
            &key("reflex.threshold_deg"),
            t,
            range_deg[0] - 360.0..range_deg[1] + 360.0,
            "an angle (deg)",
        )?;
        lambda = sigma * (t.to_radians() - shortest);
    }
    let v_ref = reflex::REFERENCE_RATE_RADPS;
    let drive_at_end = (span - lambda + mu * v_ref).max(1e-6);
    let gain = explicit.gain_nm_per_rad.unwrap_or(target / drive_at_end);
    let r = Reflex {
        sigma,
        shortest_rad: shortest,
        lambda_rad: lambda,
        mu_s: mu,
        gain_nm_per_rad: gain,
        velocity_share: 1.0,
        delay_s: delay,
        activation_s: explicit.activation_s.unwrap_or(0.04),
        max_nm: explicit.max_nm.unwrap_or(12.0 * scale),
        release_fraction: explicit
            .release_fraction
            .unwrap_or(row.map_or(1.0, |r| r.release_fraction)),
        release_rad: explicit
            .release_deg
            .map(f64::to_radians)
            .unwrap_or(row.map_or(0.0, |r| r.release_rad)),
    };
    scenario.check_all(
        &format!("patient.{}.reflex", j.name()),
        &[
            ("mu_s", r.mu_s, 0.0..1.0, "a threshold slope (s)"),
            (
                "gain_nm_per_rad",
                r.gain_nm_per_rad,
                0.0..1e4,
                "a stiffness (N·m/rad)",
            ),
            ("delay_s", r.delay_s, 1e-4..0.5, "a positive delay (s)"),
            (
                "activation_s",
                r.activation_s,
                1e-4..1.0,
                "a time constant (s)",
            ),
            ("max_nm", r.max_nm, 0.0..1e4, "a torque (N·m)"),
            (
                "release_fraction",
                r.release_fraction,
                0.0..1.0 + 1e-12,
                "a share in [0, 1]",
            ),
            (
                "release_deg",
                r.release_rad.to_degrees(),
                0.0..360.0,
                "an angle (deg)",
            ),
        ],
    )?;
    Ok(Some(r))
}
