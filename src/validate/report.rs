//! A validation report as text, JSON, CSV and a recording. Each coordinate's figures are in its
//! unit: degrees for a revolute joint, millimetres for a prismatic one.

use super::{Mismatch, Report, Unit};
use crate::model::PlanarModel;
use crate::trace::style::{self, rgb};
use crate::trace::{GeometryKind, Layout, StaticPoints, Trace};
use serde_json::{json, Value};

impl Report {
    /// The printed entries that disagree with the engine.
    pub fn mismatches(&self) -> Vec<&Mismatch> {
        self.printed
            .iter()
            .filter(|m| m.max_rel_error > self.printed_tolerance)
            .collect()
    }

    /// `<coordinate>_<unit>` for each coordinate: the key of its figures in JSON.
    fn keyed(&self, values: &[f64]) -> Value {
        Value::Object(
            self.coordinates
                .iter()
                .zip(&self.units)
                .zip(values)
                .map(|((c, u), x)| (format!("{c}_{}", u.symbol()), json!(x)))
                .collect(),
        )
    }

    /// The JSON report.
    pub fn to_json(&self) -> Value {
        let convergence = self.convergence.as_ref().map(|(errs, _)| {
            Value::Object(
                self.coordinates
                    .iter()
                    .zip(&self.units)
                    .zip(errs)
                    .map(|((c, u), e)| (format!("{c}_{}", u.symbol()), json!(e)))
                    .collect(),
            )
        });
        let entry = |m: &Mismatch| json!({ "equation": m.equation, "entry": m.entry, "max_rel_error": m.max_rel_error });
        json!({
            "scenario": self.scenario,
            "robot": self.robot,
            "metrics": {
                "max_abs_diff": self.keyed(&self.max_abs_diff),
                "rms_diff": self.keyed(&self.rms_diff),
                "energy_drift_j": self.energy_drift.map(|e| e.0),
                "energy_drift_pct": self.energy_drift.map(|e| e.1),
                "energy_reference_j": self.energy_reference_j,
                "energy_reference": "peak kinetic energy of the motion",
                "convergence_max_diff_at_dt_dt2_dt4": convergence,
                "convergence_order": self.convergence.as_ref().map(|c| c.1),
                "mass_matrix_max_rel_error": self.mass_matrix_max_rel_error,
                "gravity_max_rel_error": self.gravity_max_rel_error,
                "coriolis_max_rel_error": self.coriolis_max_rel_error,
                "printed_equation_mismatches": self.mismatches().into_iter().map(entry).collect::<Vec<_>>(),
                "printed_equation_checks": self.printed.iter().map(entry).collect::<Vec<_>>(),
                "notes": Value::Object(self.notes.iter().map(|(k, v)| (k.clone(), json!(v))).collect()),
            }
        })
    }

    /// The CSV: `t_s`, then `<joint>.physics_<unit>`, `<joint>.analytic_<unit>` per coordinate.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("t_s");
        for (c, u) in self.coordinates.iter().zip(&self.units) {
            let u = u.symbol();
            s.push_str(&format!(",{c}.physics_{u},{c}.analytic_{u}"));
        }
        s.push('\n');
        for (i, t) in self.physics.t.iter().enumerate() {
            s.push_str(&format!("{t}"));
            for (j, u) in self.units.iter().enumerate() {
                s.push_str(&format!(
                    ",{},{}",
                    u.from_si(self.physics.q[i][j]),
                    u.from_si(self.analytic.q[i][j])
                ));
            }
            s.push('\n');
        }
        s
    }

    /// The report as text.
    pub fn text(&self) -> String {
        let mut s = format!(
            "validation {} (robot {}): rapier against the analytic model (RK4)\n",
            self.scenario, self.robot
        );
        s.push_str("| coordinate | unit | max |diff| | RMS diff |\n|---|---|---|---|\n");
        for (j, c) in self.coordinates.iter().enumerate() {
            s.push_str(&format!(
                "| {c} | {} | {:.5} | {:.5} |\n",
                self.units[j].symbol(),
                self.max_abs_diff[j],
                self.rms_diff[j]
            ));
        }
        if let Some((j, pct)) = self.energy_drift {
            s.push_str(&format!(
                "energy drift: {j:.3e} J ({pct:.4} % of the motion's peak kinetic energy, {:.4} J)\n",
                self.energy_reference_j
            ));
        }
        if let Some((errs, order)) = &self.convergence {
            for (j, e) in errs.iter().enumerate() {
                s.push_str(&format!(
                    "convergence {}: max diff {:.5} / {:.5} / {:.5} {} at dt, dt/2, dt/4\n",
                    self.coordinates[j],
                    e[0],
                    e[1],
                    e[2],
                    self.units[j].symbol()
                ));
            }
            s.push_str(&format!(
                "observed order (lowest of the coordinates): {order:.3}\n"
            ));
        }
        s.push_str(&format!(
            "engine vs derived model at sampled states (max relative error): M {:.2e}, g {:.2e}, Coriolis {:.2e}\n",
            self.mass_matrix_max_rel_error, self.gravity_max_rel_error, self.coriolis_max_rel_error
        ));
        for (k, v) in &self.notes {
            s.push_str(&format!("{k}: {v}\n"));
        }
        s.push_str("printed equations vs engine (max relative error):\n");
        for m in &self.printed {
            let verdict = if m.max_rel_error > self.printed_tolerance {
                "DISAGREES"
            } else {
                "agrees"
            };
            s.push_str(&format!(
                "  Eq. {} {}: {:.3e} {verdict}\n",
                m.equation, m.entry, m.max_rel_error
            ));
        }
        s
    }

    /// A trace overlaying both trajectories (angles and positions in their own plots), their
    /// difference, the energy and both skeletons.
    pub fn trace(&self, model: &PlanarModel) -> Trace {
        let mut t = Trace::default();
        let group = |u: Unit| match u {
            Unit::Deg => ("angle", "Angles (deg)", "Physics − analytic (deg)"),
            Unit::Mm => ("position", "Positions (mm)", "Physics − analytic (mm)"),
        };
        let mut ids = Vec::new();
        for (j, (c, u)) in self.coordinates.iter().zip(&self.units).enumerate() {
            let (g, sym) = (group(*u).0, u.symbol());
            ids.push((
                t.add_series(
                    &format!("validate/{g}_{sym}"),
                    &format!("{c}.physics_{sym}"),
                    &format!("{c} physics"),
                    style::series(j),
                ),
                t.add_series(
                    &format!("validate/{g}_{sym}"),
                    &format!("{c}.analytic_{sym}"),
                    &format!("{c} analytic"),
                    style::light(j),
                ),
                t.add_series(
                    &format!("validate/diff_{sym}"),
                    &format!("{c}.diff_{sym}"),
                    c,
                    style::series(j),
                ),
            ));
        }
        let energy = (
            t.add_series(
                "validate/energy_j",
                "energy_physics_j",
                "physics",
                style::BLUE,
            ),
            t.add_series(
                "validate/energy_j",
                "energy_analytic_j",
                "analytic",
                style::light(1),
            ),
        );
        let links = skeleton_links(model);
        // One entity per side, one strip per link.
        let strips = GeometryKind::Strip {
            strips: links.len(),
        };
        let k = 2 * links.len();
        let body = (
            t.add_track(
                "validate/body/physics",
                strips,
                k,
                &[rgb(60, 60, 200)],
                &[0.02],
            ),
            t.add_track(
                "validate/body/analytic",
                strips,
                k,
                &[rgb(255, 160, 40)],
                &[0.01],
            ),
        );
        let every = (self.physics.t.len() / 2000).max(1);
        // The box the skeletons sweep (with the root), so the 2D view frames the whole motion.
        let (mut lo, mut hi) = ([0.0f64; 2], [0.0f64; 2]);
        let mut extend = |p: [f64; 2]| {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        };
        for i in (0..self.physics.t.len()).step_by(every) {
            t.begin_sample(self.physics.t[i], i as i64);
            for (j, id) in ids.iter().enumerate() {
                let u = self.units[j];
                let (p, a) = (
                    u.from_si(self.physics.q[i][j]),
                    u.from_si(self.analytic.q[i][j]),
                );
                t.push(id.0, p);
                t.push(id.1, a);
                t.push(id.2, p - a);
            }
            t.push(energy.0, self.energy_physics_j[i]);
            t.push(energy.1, self.energy_analytic_j[i]);
            let pp = model.forward_kinematics(&self.physics.q[i]);
            let pa = model.forward_kinematics(&self.analytic.q[i]);
            for (_, link, tip) in &links {
                let (a, b) = (pp[*link].translation, pp[*link].transform_point(*tip));
                extend(a);
                extend(b);
                t.push_points(body.0, &[a, b]);
            }
            for (_, link, tip) in &links {
                t.push_points(
                    body.1,
                    &[pa[*link].translation, pa[*link].transform_point(*tip)],
                );
            }
        }
        let m = 0.1 * (hi[0] - lo[0]).max(hi[1] - lo[1]).max(0.1);
        let (lo, hi) = ([lo[0] - m, lo[1] - m], [hi[0] + m, hi[1] + m]);
        t.statics.push(StaticPoints {
            path: "validate/body/frame".into(),
            points: vec![[0.0, 0.0], lo, [hi[0], lo[1]], [lo[0], hi[1]], hi],
            labels: vec![
                model.links[0].name.clone(),
                String::new(),
                String::new(),
                String::new(),
                String::new(),
            ],
            color: rgb(110, 110, 110),
            radius_m: 0.015,
        });
        let mut plots = Vec::new();
        for u in [Unit::Deg, Unit::Mm] {
            if self.units.contains(&u) {
                let (g, title, diff) = group(u);
                let sym = u.symbol();
                plots.push(Layout::time_series(title, &format!("/validate/{g}_{sym}")));
                plots.push(Layout::time_series(diff, &format!("/validate/diff_{sym}")));
            }
        }
        plots.push(Layout::time_series(
            "Energy (J): kinetic + potential (the six-bar: less the crank torque's work)",
            "/validate/energy_j",
        ));
        t.layout = Some(Layout::Horizontal(
            vec![
                Layout::spatial(
                    "Physics (blue) and analytic (orange)",
                    "/validate/body",
                    &[],
                ),
                Layout::Vertical(plots),
            ],
            vec![0.35, 0.65],
        ));
        t
    }
}

/// For every moving body, a segment from its link origin to its farthest child joint or frame.
fn skeleton_links(model: &PlanarModel) -> Vec<(String, usize, [f64; 2])> {
    (1..model.links.len())
        .filter(|&l| model.links[l].parent_joint.is_some())
        .map(|l| {
            let mut tip = [0.0, 0.0];
            let mut best = 0.0;
            let candidates = model
                .joints
                .iter()
                .filter(|j| j.parent == l)
                .map(|j| j.parent_from_joint.translation)
                .chain(
                    model
                        .frames
                        .iter()
                        .filter(|f| f.link == l)
                        .map(|f| f.point_in_link),
                );
            for p in candidates {
                let d = p[0].hypot(p[1]);
                if d > best {
                    best = d;
                    tip = p;
                }
            }
            (model.links[l].name.clone(), l, tip)
        })
        .collect()
}
