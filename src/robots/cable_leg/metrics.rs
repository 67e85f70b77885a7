//! The cable leg's metrics, gathered while the run goes: the tracking errors of the thigh, the
//! knee and the absolute shank angle (the shared [`TrackingErrors`]), and what the cables did,
//! measured where their tensions enter the physics.

use super::controller::{CableLimits, Case, Command, Trajectory};
use super::Setup;
use crate::cosim::tracking::{Channel, Classification, Running, TrackingErrors, Window};
use crate::human::patient::JointTorques;
use crate::metrics::Metrics;

/// Metrics gathered while the run goes.
pub(super) struct Accumulator {
    tracking: TrackingErrors,
    limits: [CableLimits; 4],
    /// Control periods in which an applied tension broke a limit.
    violations: u64,
    violated_now: bool,
    last_applied: Option<[f64; 4]>,
    peak: [f64; 4],
    at_min: [u64; 4],
    periods: u64,
    infeasible: u64,
    singular: u64,
    switches: u64,
    last_case: Option<Case>,
    patient_abs: f64,
    cable_abs: f64,
    /// Per joint: Σ|τ_cable| and Σ|τ_p| over control steps.
    joint_abs: [[f64; 2]; 2],
    /// The active-resistive mode's figures.
    resisted: Option<Resisted>,
    /// The patient layer's figures: the peak |reflex torque| per joint and when the reflex
    /// first turned on, when the scenario has a `[patient]`.
    body: Option<Body>,
}

/// What the patient layer's model did (its own figures, not measurements of the engine).
#[derive(Clone, Copy, Debug, Default)]
struct Body {
    peak_reflex_nm: [f64; 2],
    peak_involuntary_nm: [f64; 2],
    min_residual_capacity: f64,
}

/// What the robot delivered against the patient, and what the patient did.
struct Resisted {
    window: Window,
    /// Delivered − commanded resistance, per joint, in the steady-state window.
    error: [Running; 2],
    /// The commanded resistance, per joint, in the window.
    commanded: [Running; 2],
    /// The path's period, s.
    period_s: f64,
    /// The patient's work per cycle of the path (from t = 0), per joint, J.
    work_j: Vec<[f64; 2]>,
    last_t_s: f64,
}

/// Tension within this of a limit counts as on it, N.
const EPS_N: f64 = 1e-9;

impl Accumulator {
    pub(super) fn new(setup: &Setup) -> Self {
        let channels = ["thigh", "knee", "shank_abs"]
            .into_iter()
            .map(Channel::angle_deg)
            .collect();
        Self {
            tracking: TrackingErrors::new(channels, setup.file.metrics.steady_state_from_s),
            limits: setup.limits,
            violations: 0,
            violated_now: false,
            // The cables start at their initial tension.
            last_applied: Some(setup.initial_forces()),
            peak: [0.0; 4],
            at_min: [0; 4],
            periods: 0,
            infeasible: 0,
            singular: 0,
            switches: 0,
            last_case: None,
            patient_abs: 0.0,
            cable_abs: 0.0,
            joint_abs: [[0.0; 2]; 2],
            body: setup.patient.as_ref().map(|_| Body {
                min_residual_capacity: 1.0,
                ..Body::default()
            }),
            resisted: setup.resistance.map(|_| Resisted {
                window: Window::From(setup.file.metrics.steady_state_from_s),
                error: [Running::default(); 2],
                commanded: [Running::default(); 2],
                period_s: setup.file.trajectory.period_s,
                work_j: Vec::new(),
                last_t_s: 0.0,
            }),
        }
    }

    /// The active-resistive mode, before a physics step at `t_s` of `dt_s`: the resistance the
    /// cables deliver (their generalised force as the engine receives it), the one the
    /// controller commanded, the patient's torques and the joint rates.
    pub(super) fn resisted(
        &mut self,
        t_s: f64,
        delivered_nm: [f64; 2],
        commanded_nm: [f64; 2],
        patient_nm: [f64; 2],
        qd: [f64; 2],
        dt_s: f64,
    ) {
        let Some(r) = self.resisted.as_mut() else {
            return;
        };
        if r.window.contains(t_s) {
            for j in 0..2 {
                r.error[j].push(delivered_nm[j] - commanded_nm[j]);
                r.commanded[j].push(commanded_nm[j]);
            }
        }
        let cycle = (t_s / r.period_s).floor() as usize;
        if r.work_j.len() <= cycle {
            r.work_j.resize(cycle + 1, [0.0; 2]);
        }
        for j in 0..2 {
            r.work_j[cycle][j] += patient_nm[j] * qd[j] * dt_s;
        }
        r.last_t_s = t_s + dt_s;
    }

    /// The patient layer's torques after a physics step (hip, knee).
    pub(super) fn body(&mut self, out: &[JointTorques]) {
        if let Some(b) = self.body.as_mut() {
            for (j, o) in out.iter().enumerate().take(2) {
                b.peak_reflex_nm[j] = b.peak_reflex_nm[j].max(o.reflex_nm.abs());
                let inv = o.passive_nm + o.reflex_nm + o.rigidity_nm;
                b.peak_involuntary_nm[j] = b.peak_involuntary_nm[j].max(inv.abs());
                b.min_residual_capacity = b.min_residual_capacity.min(o.residual_capacity);
            }
        }
    }

    /// The patient's work in each whole cycle of the path in the steady-state window, J (hip
    /// and knee together), for rank-sum tests between runs.
    pub(super) fn per_cycle(&self, setup: &Setup) -> Vec<(String, Vec<f64>)> {
        match &self.resisted {
            Some(r) => vec![(
                "patient_work_j".into(),
                r.whole_cycles(setup.file.metrics.steady_state_from_s)
                    .map(|w| w[0] + w[1])
                    .collect(),
            )],
            None => Vec::new(),
        }
    }

    /// The tracking errors after a physics step at time `t`.
    pub(super) fn physics_step(&mut self, t: f64, q: [f64; 2], qd: [f64; 2], path: &Trajectory) {
        let (d, dv) = (path.position(t), path.velocity(t));
        let e = [d[0] - q[0], d[1] - q[1], d[0] + d[1] - q[0] - q[1]];
        let ev = [dv[0] - qd[0], dv[1] - qd[1], dv[0] + dv[1] - qd[0] - qd[1]];
        self.tracking.push(t, &e, &ev);
    }

    /// The tensions the physics received this step (`first`: the first step of a control
    /// period, where the held tensions change).
    pub(super) fn applied(&mut self, applied: &[f64; 4], first: bool) {
        if first {
            self.violations += u64::from(self.violated_now);
            self.violated_now = false;
            self.periods += 1;
        }
        for (i, (&f, l)) in applied.iter().zip(&self.limits).enumerate() {
            let jump = self
                .last_applied
                .is_some_and(|prev| (f - prev[i]).abs() > l.df_max_n + EPS_N);
            if f < l.f_min_n - EPS_N || f > l.f_max_n + EPS_N || jump {
                self.violated_now = true;
            }
            if first {
                self.peak[i] = self.peak[i].max(f);
                if (f - l.f_min_n).abs() <= EPS_N {
                    self.at_min[i] += 1;
                }
            }
        }
        self.last_applied = Some(*applied);
    }

    /// The controller's command at a control instant, the cable torques it makes and the
    /// patient's torque.
    pub(super) fn control_step(&mut self, cmd: &Command, cable_torque: [f64; 2], tau_p: [f64; 2]) {
        self.infeasible += u64::from(!cmd.allocation.acceptable);
        self.singular += u64::from(cmd.allocation.singular_cases > 0);
        if let Some(c) = self.last_case {
            if c != cmd.allocation.case {
                self.switches += 1;
            }
        }
        self.last_case = Some(cmd.allocation.case);
        self.patient_abs += tau_p[0].abs() + tau_p[1].abs();
        self.cable_abs += cable_torque[0].abs() + cable_torque[1].abs();
        for j in 0..2 {
            self.joint_abs[j][0] += cable_torque[j].abs();
            self.joint_abs[j][1] += tau_p[j].abs();
        }
    }

    /// Control steps so far in which an allocation case was singular.
    pub(super) fn singular(&self) -> u64 {
        self.singular
    }

    pub(super) fn finish(mut self, setup: &Setup) -> Metrics {
        // The last period's violation, if any.
        self.violations += u64::from(self.violated_now);
        let mut m = Metrics::default();
        self.tracking.write(&mut m);
        m.number("cable_limit_violations", self.violations as f64);
        m.number("infeasible_control_steps", self.infeasible as f64);
        m.number("singular_control_steps", self.singular as f64);
        m.number("case_switches", self.switches as f64);
        let names: Vec<String> = setup.cables.iter().map(|c| c.name.clone()).collect();
        m.by_name(
            "peak_force_n",
            names.iter().cloned().zip(self.peak).collect(),
        );
        // A run has at least one control period (the controller runs at t = 0).
        let periods = self.periods.max(1) as f64;
        m.by_name(
            "time_at_f_min_fraction",
            names
                .iter()
                .cloned()
                .zip(self.at_min.iter().map(|&c| c as f64 / periods))
                .collect(),
        );
        // The patient's share of the torque the leg received; nothing to share when neither
        // the patient nor the cables gave any.
        let total = self.patient_abs + self.cable_abs;
        m.maybe(
            "patient_torque_share",
            (total > 0.0).then(|| self.patient_abs / total),
        );
        // The cables' share of the torque each joint received from cables and patient together
        // (the paper's 97.984 % "for the shank").
        let shares: Vec<(String, f64)> = ["hip", "knee"]
            .iter()
            .zip(self.joint_abs)
            .filter(|(_, [c, p])| c + p > 0.0)
            .map(|(n, [c, p])| (n.to_string(), c / (c + p)))
            .collect();
        if shares.len() == 2 {
            m.by_name("cable_torque_share", shares);
        } else {
            m.absent_by_name("cable_torque_share", &["hip", "knee"]);
        }
        if let Some(r) = &self.resisted {
            r.write(&mut m, setup.file.metrics.steady_state_from_s);
        }
        if let Some(b) = &self.body {
            let by = |v: [f64; 2]| vec![("hip".to_string(), v[0]), ("knee".to_string(), v[1])];
            m.by_name("peak_reflex_torque_nm", by(b.peak_reflex_nm));
            m.by_name("peak_involuntary_torque_nm", by(b.peak_involuntary_nm));
            m.number("min_residual_capacity", b.min_residual_capacity);
        }
        let cfg = &setup.file.metrics;
        self.tracking.write_classification(
            &mut m,
            setup.file.trajectory.period_s,
            &Classification {
                reach_tolerance: cfg.reach_tolerance_deg,
                oscillation_crossings_per_period: cfg.oscillation_crossings_per_period,
            },
        );
        m
    }
}

impl Resisted {
    /// The work of each whole cycle of the path from `from_s` on, per joint, J.
    fn whole_cycles(&self, from_s: f64) -> impl Iterator<Item = [f64; 2]> + '_ {
        let first = (from_s / self.period_s - 1e-9).ceil().max(0.0) as usize;
        let end = ((self.last_t_s / self.period_s) + 1e-9).floor() as usize;
        self.work_j.iter().take(end).skip(first).copied()
    }

    fn write(&self, m: &mut Metrics, from_s: f64) {
        let pct: Vec<Option<(String, f64)>> = ["hip", "knee"]
            .iter()
            .enumerate()
            .map(|(j, n)| {
                let (e, c) = (self.error[j].rms()?, self.commanded[j].rms()?);
                (c > 0.0).then(|| (n.to_string(), 100.0 * e / c))
            })
            .collect();
        match pct.into_iter().collect::<Option<Vec<_>>>() {
            Some(v) => m.by_name("resistance_torque_rms_err_pct", v),
            None => m.absent_by_name("resistance_torque_rms_err_pct", &["hip", "knee"]),
        }
        let cycles: Vec<[f64; 2]> = self.whole_cycles(from_s).collect();
        if cycles.is_empty() {
            m.absent_by_name("patient_work_per_cycle_j", &["hip", "knee"]);
        } else {
            let n = cycles.len() as f64;
            m.by_name(
                "patient_work_per_cycle_j",
                vec![
                    ("hip".into(), cycles.iter().map(|w| w[0]).sum::<f64>() / n),
                    ("knee".into(), cycles.iter().map(|w| w[1]).sum::<f64>() / n),
                ],
            );
        }
    }
}
