//! The trajectory from `[trajectory]`: its kind and keys checked against the controller, a
//! CSV read, and a joint-space trajectory checked against the URDF's joint limits.

use crate::analytic::tree::TreeModel;
use crate::error::Result;
use crate::model::{JointKind, PlanarModel};
use crate::robots::device::config::TrajectorySection;
use crate::robots::device::controller::Law;
use crate::robots::device::trajectory::{centre_out, Trajectory};
use crate::scenario::Scenario;

fn need<T: Copy>(scenario: &Scenario, v: Option<T>, key: &str, kind: &str) -> Result<T> {
    v.ok_or_else(|| {
        scenario.error_at(
            &format!("trajectory.{key}"),
            format!("trajectory.kind = \"{kind}\" needs trajectory.{key}"),
        )
    })
}

pub(super) fn trajectory(
    scenario: &Scenario,
    t: &TrajectorySection,
    law: &Law,
    device: &PlanarModel,
    q0: &[f64],
) -> Result<Trajectory> {
    let start: Vec<f64> = match law {
        Law::Joint { joints, .. } => joints.iter().map(|&j| q0[j]).collect(),
        Law::Task { link, point, .. } => TreeModel::new(device, [0.0, 0.0])
            .point(q0, *link, *point)
            .to_vec(),
    };
    let n = start.len();
    let per_joint = |v: &[f64], key: &str| -> Result<Vec<f64>> {
        if v.len() != n {
            return Err(scenario.error_at(
                &format!("trajectory.{key}"),
                format!(
                    "trajectory.{key} has {} values; the controller moves {n} coordinates",
                    v.len()
                ),
            ));
        }
        Ok(v.iter().map(|d| d.to_radians()).collect())
    };
    let task = matches!(law, Law::Task { .. });
    let joint_only = |kind: &str| -> Result<()> {
        if task {
            return Err(scenario.error_at("trajectory.kind", format!("trajectory.kind = \"{kind}\" is a joint-space trajectory; the task-space controller follows \"centre_out\" or \"hold\"")));
        }
        Ok(())
    };
    let move_hold = |kind: &str| -> Result<(f64, f64)> {
        let m = need(scenario, t.move_s, "move_s", kind)?;
        let h = t.hold_s.unwrap_or(0.0);
        scenario.check_range("trajectory.move_s", m, 1e-3..1e4, "a movement time > 0, s")?;
        scenario.check_range("trajectory.hold_s", h, 0.0..1e4, "a pause >= 0, s")?;
        Ok((m, h))
    };
    Ok(match t.kind.as_str() {
        "hold" => Trajectory::Hold(start),
        "centre_out" => {
            if !task {
                return Err(scenario.error_at("trajectory.kind", "trajectory.kind = \"centre_out\" is a task-space protocol: use a task_impedance, admittance or assist_as_needed controller"));
            }
            let (move_s, hold_s) = move_hold("centre_out")?;
            let radius = need(scenario, t.radius_m, "radius_m", "centre_out")?;
            scenario.check_range("trajectory.radius_m", radius, 1e-4..2.0, "a radius > 0, m")?;
            let targets = t.targets.unwrap_or(8);
            scenario.check_range("trajectory.targets", targets as f64, 1.0..361.0, "a number of targets >= 1")?;
            Trajectory::MinimumJerk { points: centre_out([start[0], start[1]], targets, radius), move_s, hold_s }
        }
        "minimum_jerk" => {
            joint_only("minimum_jerk")?;
            let (move_s, hold_s) = move_hold("minimum_jerk")?;
            let mut points = vec![start];
            for p in &t.points_deg {
                points.push(per_joint(p, "points_deg")?);
            }
            Trajectory::MinimumJerk { points, move_s, hold_s }
        }
        "sine" | "ramp" => {
            joint_only(&t.kind)?;
            let amplitude = per_joint(&t.amplitude_deg, "amplitude_deg")?;
            let period_s = need(scenario, t.period_s, "period_s", &t.kind)?;
            scenario.check_range("trajectory.period_s", period_s, 1e-3..1e6, "a time > 0, s")?;
            if t.kind == "sine" {
                Trajectory::Sine { start, amplitude, period_s }
            } else {
                Trajectory::Ramp { start, amplitude, rise_s: period_s }
            }
        }
        "csv" => {
            joint_only("csv")?;
            let Law::Joint { joints, .. } = law else { return Err(scenario.error("csv needs joints")) };
            let names: Vec<String> = joints.iter().map(|&j| device.joints[j].name.clone()).collect();
            table(scenario, t.file.as_deref(), &names)?
        }
        other => return Err(scenario.error_at("trajectory.kind", format!("trajectory.kind = \"{other}\": expected centre_out, minimum_jerk, sine, ramp, csv or hold"))),
    })
}

/// A CSV trajectory: `t_s` and `<joint>_deg` columns.
fn table(scenario: &Scenario, file: Option<&str>, joints: &[String]) -> Result<Trajectory> {
    let file = file.ok_or_else(|| {
        scenario.error_at(
            "trajectory.file",
            "trajectory.kind = \"csv\" needs trajectory.file",
        )
    })?;
    let path = scenario.resolve(file);
    let text = std::fs::read_to_string(&path).map_err(|source| crate::Error::Read {
        path: path.clone(),
        source,
    })?;
    let bad = |m: String| scenario.error_at("trajectory.file", format!("{}: {m}", path.display()));
    let mut lines = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::trim)
        .collect();
    let col = |n: &str| {
        header
            .iter()
            .position(|h| *h == n)
            .ok_or_else(|| bad(format!("no column '{n}'")))
    };
    let tc = col("t_s")?;
    let cols: Vec<usize> = joints
        .iter()
        .map(|j| col(&format!("{j}_deg")))
        .collect::<Result<_>>()?;
    let (mut t, mut x) = (Vec::new(), Vec::new());
    for (i, l) in lines.enumerate() {
        let v: Vec<f64> = l
            .split(',')
            .map(|s| s.trim().parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| bad(format!("row {}: not a number", i + 2)))?;
        let get = |c: usize| {
            v.get(c)
                .copied()
                .ok_or_else(|| bad(format!("row {}: too few columns", i + 2)))
        };
        let ti = get(tc)?;
        if t.last().is_some_and(|&p| ti <= p) {
            return Err(bad(format!("row {}: t_s must increase", i + 2)));
        }
        t.push(ti);
        x.push(
            cols.iter()
                .map(|&c| get(c).map(f64::to_radians))
                .collect::<Result<Vec<_>>>()?,
        );
    }
    if t.is_empty() {
        return Err(bad("no rows".into()));
    }
    Ok(Trajectory::Table { t, x })
}

/// A joint-space trajectory must stay within the joints' limits.
pub(super) fn check_limits(
    scenario: &Scenario,
    t: &Trajectory,
    law: &Law,
    device: &PlanarModel,
) -> Result<()> {
    let Law::Joint { joints, .. } = law else {
        return Ok(());
    };
    let until = if t.duration_s() > 0.0 {
        t.duration_s()
    } else {
        scenario.meta.duration_s
    };
    for (i, r) in t.range(until).iter().enumerate() {
        let j = &device.joints[joints[i]];
        if let Some([lo, hi]) = j.limits {
            if r[0] < lo - 1e-9 || r[1] > hi + 1e-9 {
                let f = |x: f64| match j.kind {
                    JointKind::Revolute { .. } => format!("{:.2} deg", x.to_degrees()),
                    JointKind::Prismatic { .. } => format!("{:.4} m", x),
                };
                return Err(scenario.error_at("trajectory.kind", format!(
                    "the trajectory takes joint '{}' over [{}, {}], outside its URDF limits [{}, {}]",
                    j.name, f(r[0]), f(r[1]), f(lo), f(hi)
                )));
            }
        }
    }
    Ok(())
}
