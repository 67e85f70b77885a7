//! The six-bar's run scenario checked, with the model and the linkage it describes, the
//! human strapped in and the estimator: every setting of the file checked here, nothing
//! simulated yet. With `[bilateral]`, the bilateral trainer: both linkages on the one crank,
//! and a leg strapped into each.

use super::bilateral::{self, Left};
use super::config::SixbarFile;
use super::controller;
use super::estimator::Estimator;
use super::gait::Gait;
use super::human::{Human, LegSide, Sections};
use super::model::{Linkage, Shaft};
use super::urdf::SIDE_SUFFIXES;
use crate::cosim::Schedule;
use crate::error::Result;
use crate::model::PlanarModel;
use crate::scenario::Scenario;

/// A checked six-bar scenario.
pub struct Setup {
    /// The file.
    pub file: SixbarFile,
    /// The planar model (the URDF's tree and loops; with a subject, their leg's too).
    pub model: PlanarModel,
    /// The linkage read from it: the truth's geometry and masses (the controller's estimate
    /// is its own copy of the same, as a nominal model); on the bilateral trainer, the right
    /// side's.
    pub linkage: Linkage,
    /// The bilateral trainer's left side, its linkage and its leg's phase (`[bilateral]`).
    pub left: Option<Left>,
    /// The left leg strapped in, on the bilateral trainer with a subject.
    pub left_human: Option<Human>,
    /// Timing: the control period and, every `metrics.sample_period_s`, a sample.
    pub schedule: Schedule,
    /// The normative gait the link angles are judged against.
    pub gait: Gait,
    /// The human strapped in, if there is one (on the bilateral trainer, the right leg).
    pub human: Option<Human>,
    /// The human-torque estimator, if the controller uses one.
    pub estimator: Option<Estimator>,
    /// Every joint's start, positions and rates.
    initial: (Vec<f64>, Vec<f64>),
}

/// The largest loop gap the initial pose may leave (m).
pub const ASSEMBLY_TOLERANCE_M: f64 = 1e-6;

impl Setup {
    /// Reads and checks a scenario.
    pub fn new(scenario: &Scenario) -> Result<Setup> {
        let file: SixbarFile = scenario.parse()?;
        let robot = scenario.load_urdf("model.urdf", &file.model.urdf)?;
        let (linkage, left) = linkages(scenario, &file, &robot)?;
        let schedule = Schedule::from_scenario(
            scenario,
            &file.physics,
            file.controller.period_s,
            "controller.period_s",
        )?;
        controller::check(
            scenario,
            &file.controller,
            &file.motor,
            file.estimator.is_some(),
        )?;
        check_sensors_start_and_metrics(scenario, &file)?;
        let schedule = schedule.sampled_every(
            scenario,
            "metrics.sample_period_s",
            file.metrics.sample_period_s,
        )?;
        check_start(scenario, &file, &robot, &linkage, left.as_ref())?;
        let gait = Gait::normative()?;
        let right = match &left {
            Some(_) => LegSide {
                suffix: SIDE_SUFFIXES[0],
                phase: 0.0,
            },
            None => LegSide::ONLY,
        };
        let (human, model) = strap_in(scenario, &file, robot, (&linkage, right), &gait)?;
        let (left_human, model) = match &left {
            Some(l) => {
                let side = LegSide {
                    suffix: SIDE_SUFFIXES[1],
                    phase: l.phase,
                };
                strap_in(scenario, &file, model, (&l.linkage, side), &gait)?
            }
            None => (None, model),
        };
        let estimator = Estimator::from_scenario(
            scenario,
            file.estimator.as_ref(),
            human.is_some(),
            left.as_ref().map(|l| l.phase),
        )?;
        let sides = [
            Some((&linkage, human.as_ref())),
            left.as_ref().map(|l| (&l.linkage, left_human.as_ref())),
        ];
        let initial = initial(&model, &sides, &file).ok_or_else(|| {
            scenario.error_at(
                "initial.gait_pct",
                format!(
                    "the linkage's rates are not defined at initial.gait_pct = {}",
                    file.initial.gait_pct
                ),
            )
        })?;
        Ok(Setup {
            file,
            model,
            linkage,
            left,
            left_human,
            schedule,
            gait,
            human,
            estimator,
            initial,
        })
    }

    /// The initial joint state from the position analysis (every joint, the model's order).
    pub fn initial_state(&self) -> (Vec<f64>, Vec<f64>) {
        self.initial.clone()
    }

    /// What the crank motor turns: the linkage, or on the bilateral trainer both (the 1-DOF
    /// model the controller's feed-forward is, [`Shaft`]).
    pub fn shaft(&self) -> Shaft {
        match &self.left {
            Some(l) => l.shaft(&self.linkage),
            None => Shaft::one(self.linkage.clone()),
        }
    }
}

/// The linkage of the URDF (on the bilateral trainer, the right side's) and, with
/// `[bilateral]`, the left side.
fn linkages(
    scenario: &Scenario,
    file: &SixbarFile,
    robot: &PlanarModel,
) -> Result<(Linkage, Option<Left>)> {
    match &file.bilateral {
        Some(section) => {
            let (right, left) = bilateral::read(scenario, file, robot, section)?;
            Ok((right, Some(left)))
        }
        None if bilateral::is_bilateral(robot) => Err(urdf_error(
            scenario,
            file,
            "the bilateral trainer's URDF (two linkages on one crank): a scenario for it needs a [bilateral] section",
        )),
        None => Ok((
            Linkage::from_model(robot, file.physics.gravity_mps2)
                .map_err(|e| urdf_error(scenario, file, e))?,
            None,
        )),
    }
}

/// An error about `model.urdf`, naming the file.
fn urdf_error(scenario: &Scenario, file: &SixbarFile, e: impl std::fmt::Display) -> crate::Error {
    scenario.error_at(
        "model.urdf",
        format!("model.urdf = \"{}\": {e}", file.model.urdf),
    )
}

/// Checks `[sensors]`, `[initial]` and `[metrics]`' numbers.
fn check_sensors_start_and_metrics(scenario: &Scenario, file: &SixbarFile) -> Result<()> {
    let (s, i, m) = (&file.sensors, &file.initial, &file.metrics);
    for (key, value, range, what) in [
        (
            "sensors.encoder_counts_per_turn",
            s.encoder_counts_per_turn,
            4.0..1e9,
            "counts per turn",
        ),
        (
            "sensors.speed_filter_s",
            s.speed_filter_s,
            0.0..10.0,
            "a time constant (s)",
        ),
        (
            "initial.gait_pct",
            i.gait_pct,
            0.0..100.0,
            "a gait phase (%)",
        ),
        (
            "initial.crank_speed_radps",
            i.crank_speed_radps,
            -50.0..50.0,
            "a crank speed (rad/s)",
        ),
        (
            "metrics.skip_cycles",
            m.skip_cycles,
            0.0..1e3,
            "a number of gait cycles",
        ),
        (
            "metrics.sample_period_s",
            m.sample_period_s,
            1e-4..10.0,
            "a sample period (s)",
        ),
    ] {
        scenario.check_range(key, value, range, what)?;
    }
    Ok(())
}

/// The linkage (on the bilateral trainer both) assembles at the start (`[initial]`), its
/// loops closed to [`ASSEMBLY_TOLERANCE_M`].
fn check_start(
    scenario: &Scenario,
    file: &SixbarFile,
    model: &PlanarModel,
    linkage: &Linkage,
    left: Option<&Left>,
) -> Result<()> {
    let gait_pct = file.initial.gait_pct;
    let mut full = vec![0.0; model.ndofs()];
    for linkage in std::iter::once(linkage).chain(left.map(|l| &l.linkage)) {
        let q = linkage
            .joint_positions(file.initial.crank_rad())
            .ok_or_else(|| {
                scenario.error_at(
                    "initial.gait_pct",
                    format!("the linkage does not assemble at initial.gait_pct = {gait_pct}"),
                )
            })?;
        for (k, &j) in linkage.index.joints.iter().enumerate() {
            full[j] = q[k];
        }
    }
    model
        .check_loops(
            &full,
            ASSEMBLY_TOLERANCE_M,
            &format!("initial.gait_pct = {gait_pct}"),
        )
        .map_err(|e| urdf_error(scenario, file, e))
}

/// The human of `[subject]` (with `[human]` and `[braces]`) strapped into the `robot`'s
/// `linkage` as the leg `side`, and the model the run simulates: the robot's alone without a
/// subject, else the two combined.
fn strap_in(
    scenario: &Scenario,
    file: &SixbarFile,
    robot: PlanarModel,
    (linkage, side): (&Linkage, LegSide<'_>),
    gait: &Gait,
) -> Result<(Option<Human>, PlanarModel)> {
    let Some(subject) = &file.subject else {
        return match (&file.human, &file.braces) {
            (None, None) => Ok((None, robot)),
            (human, _) => {
                let key = if human.is_some() { "human" } else { "braces" };
                Err(scenario.error_at(
                    key,
                    format!("[{key}] needs a [subject] to strap in (mass_kg, height_m)"),
                ))
            }
        };
    };
    let (human, braces) = (
        file.human.clone().unwrap_or_default(),
        file.braces.clone().unwrap_or_default(),
    );
    let sections = Sections {
        subject,
        human: &human,
        braces: &braces,
        initial: &file.initial,
        side,
    };
    let (human, model) = Human::resolve(scenario, &robot, linkage, gait, sections)?;
    Ok((Some(human), model))
}

/// A linkage on the crank and the leg strapped into it, if any.
type SideRef<'a> = (&'a Linkage, Option<&'a Human>);

/// Every joint's start (the model's order): each side's linkage's from the position analysis
/// at `[initial]`, the strapped-in legs' along their links.
fn initial(
    model: &PlanarModel,
    sides: &[Option<SideRef<'_>>],
    file: &SixbarFile,
) -> Option<(Vec<f64>, Vec<f64>)> {
    let (q0, w0) = (file.initial.crank_rad(), file.initial.crank_speed_radps);
    let (mut fq, mut fqd) = (vec![0.0; model.ndofs()], vec![0.0; model.ndofs()]);
    for (linkage, human) in sides.iter().flatten() {
        let (q, qd) = (
            linkage.joint_positions(q0)?,
            linkage.joint_velocities(q0, w0)?,
        );
        for (k, &j) in linkage.index.joints.iter().enumerate() {
            fq[j] = q[k];
            fqd[j] = qd[k];
        }
        if let Some(h) = human {
            let (hq, hqd) = h.initial;
            for i in 0..2 {
                fq[h.joints[i]] = hq[i];
                fqd[h.joints[i]] = hqd[i];
            }
        }
    }
    Some((fq, fqd))
}
