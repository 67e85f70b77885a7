//! ROMRES's metrics: what the limb, the pulleys, the elevators and the cables did in the
//! physics, what the state machine did and how quickly it saw the dummy's pushes, how well the
//! force calculator estimated the force really applied, and the energy book of the whole rig.

use super::controller::machine::{Direction, Mode, State};
use super::controller::Command;
use crate::metrics::Metrics;
use std::collections::BTreeMap;

/// One push as the plant applied it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct AppliedPush {
    pub start_s: f64,
    pub end_s: f64,
    /// Along the motion (an assist) or against it (spasticity).
    pub assist: bool,
}

#[derive(Clone, Copy, Default)]
struct Rms {
    sum_sq: f64,
    n: u64,
}

impl Rms {
    fn add(&mut self, x: f64) {
        self.sum_sq += x * x;
        self.n += 1;
    }
    fn value(&self) -> f64 {
        (self.sum_sq / self.n.max(1) as f64).sqrt()
    }
}

/// The run against Table B.1 at the table's angles: the first time the limb passes each row's
/// angle in the row's direction after the calibration, what the elevators, pulleys and motors
/// were doing.
pub(super) struct TableComparison {
    rows: Vec<super::identify::Row>,
    rising: Vec<bool>,
    /// Per row: H₁, H₂ (m), Ψ₁, Ψ₂ (rad), T₁, T₂ (N·m) in the run.
    found: Vec<Option<[f64; 6]>>,
    previous_theta: Option<f64>,
}

impl TableComparison {
    pub(super) fn new() -> Self {
        let rows = super::identify::rows();
        let n = rows.len();
        let rising = (0..n)
            .map(|i| {
                let (a, b) = if i + 1 < n { (i, i + 1) } else { (i - 1, i) };
                rows[b].theta > rows[a].theta
            })
            .collect();
        Self {
            rows,
            rising,
            found: vec![None; n],
            previous_theta: None,
        }
    }

    /// A control step after the calibration: the limb angle and what to record.
    pub(super) fn step(&mut self, theta: f64, values: [f64; 6]) {
        if let Some(prev) = self.previous_theta {
            for (k, row) in self.rows.iter().enumerate() {
                let crossed = if self.rising[k] {
                    prev < row.theta && theta >= row.theta
                } else {
                    prev > row.theta && theta <= row.theta
                };
                if crossed && self.found[k].is_none() {
                    self.found[k] = Some(values);
                }
            }
        }
        self.previous_theta = Some(theta);
    }

    /// The rows matched: (table row, the run's values).
    pub(super) fn matched(&self) -> Vec<(super::identify::Row, [f64; 6])> {
        self.rows
            .iter()
            .zip(&self.found)
            .filter_map(|(r, f)| f.map(|v| (*r, v)))
            .collect()
    }

    fn write(&self, m: &mut Metrics) {
        let matched = self.matched();
        let n = matched.len().max(1) as f64;
        let (mut h, mut psi, mut t_sim, mut t_table) = (0.0, 0.0, [0.0; 2], [0.0; 2]);
        for (row, v) in &matched {
            for i in 0..2 {
                h += (v[i] - row.h[i]).powi(2);
                psi += ((v[2 + i] - row.psi[i]) / row.psi[i]).powi(2);
                t_sim[i] += v[4 + i] / n;
                t_table[i] += row.torque_nm[i] / n;
            }
        }
        m.number("table_b1_rows_matched", matched.len() as f64);
        m.number("table_b1_h_rms_mm", 1000.0 * (h / (2.0 * n)).sqrt());
        m.number("table_b1_psi_rel_rms", (psi / (2.0 * n)).sqrt());
        m.by_name(
            "table_b1_mean_motor_torque_nm",
            vec![
                ("t1_run".into(), t_sim[0]),
                ("t1_table".into(), t_table[0]),
                ("t2_run".into(), t_sim[1]),
                ("t2_table".into(), t_table[1]),
            ],
        );
    }
}

/// Section 5.1's judgement of a step response: does pulley 1 reach its new reference and
/// settle there, keep oscillating, or stop short of it?
///
/// After `settle_s` the error is watched to the end of the run. The pulley oscillates when its
/// error keeps changing sign (more than `oscillation_crossings_per_s`), or when it keeps moving
/// back and forth over the last half second by more than the reach tolerance (its path there
/// less its net displacement: a chatter that need not straddle the target, where a slow creep
/// towards the target moves one way and does not count). Otherwise it has reached the target when its mean error over that
/// last half second is within the tolerance, and has not reached it when not.
pub(super) struct StepJudge {
    target_rad: f64,
    at_s: f64,
    settle_s: f64,
    tolerance: f64,
    crossings_per_s: f64,
    overshoot: f64,
    crossings: u64,
    sign: i8,
    window_s: f64,
    final_sum: f64,
    final_n: u64,
    /// Over the final window: the first position, the last, and the path between.
    final_first: Option<f64>,
    final_last: f64,
    final_path: f64,
    end_s: f64,
}

/// The last stretch of a step run over which reaching and motion are judged, s.
const FINAL_WINDOW_S: f64 = 0.5;

impl StepJudge {
    pub(super) fn new(target_rad: f64, step: &super::config::StepSection, end_s: f64) -> Self {
        Self {
            target_rad,
            at_s: step.at_s,
            settle_s: step.settle_s,
            tolerance: step.reach_tolerance_rad,
            crossings_per_s: step.oscillation_crossings_per_s,
            overshoot: 0.0,
            crossings: 0,
            sign: 0,
            window_s: 0.0,
            final_sum: 0.0,
            final_n: 0,
            final_first: None,
            final_last: 0.0,
            final_path: 0.0,
            end_s,
        }
    }

    /// Pulley 1 at time `t` (`step_sign`: the step's direction).
    pub(super) fn step(&mut self, t: f64, psi: f64, dt: f64, step_sign: f64) {
        if t < self.at_s {
            return;
        }
        let e = psi - self.target_rad;
        self.overshoot = self.overshoot.max(step_sign * e);
        if t < self.at_s + self.settle_s {
            return;
        }
        self.window_s += dt;
        let s = if e > 0.1 * self.tolerance {
            1
        } else if e < -0.1 * self.tolerance {
            -1
        } else {
            0
        };
        if s != 0 {
            if self.sign != 0 && s != self.sign {
                self.crossings += 1;
            }
            self.sign = s;
        }
        if t >= self.end_s - FINAL_WINDOW_S {
            self.final_sum += e.abs();
            self.final_n += 1;
            if self.final_first.is_none() {
                self.final_first = Some(psi);
            } else {
                self.final_path += (psi - self.final_last).abs();
            }
            self.final_last = psi;
        }
    }

    /// The verdict: `(name, code)`, code 0 stable, 1 oscillating, 2 not reaching.
    pub(super) fn verdict(&self) -> (&'static str, f64) {
        let final_error = self.final_error();
        let swing = self.back_and_forth();
        if self.crossings_per_s() > self.crossings_per_s || swing > self.tolerance {
            ("oscillating", 1.0)
        } else if final_error > self.tolerance {
            ("not_reaching", 2.0)
        } else {
            ("stable", 0.0)
        }
    }

    /// The final window's path less its net displacement, rad.
    fn back_and_forth(&self) -> f64 {
        let net = self
            .final_first
            .map_or(0.0, |f| (self.final_last - f).abs());
        (self.final_path - net).max(0.0)
    }

    fn final_error(&self) -> f64 {
        self.final_sum / self.final_n.max(1) as f64
    }

    fn crossings_per_s(&self) -> f64 {
        self.crossings as f64 / self.window_s.max(1e-9)
    }

    fn write(&self, m: &mut Metrics) {
        let (class, code) = self.verdict();
        m.number("step_overshoot_rad", self.overshoot);
        m.number("step_final_error_rad", self.final_error());
        m.number("step_crossings_per_s", self.crossings_per_s());
        m.number("step_back_and_forth_rad", self.back_and_forth());
        m.text("classification", class);
        m.number("step_class_code", code);
    }
}

/// Metrics gathered while the run goes.
pub(super) struct Accumulator {
    calibration_s: f64,
    no_force_n: f64,
    range: [f64; 2],
    transitions: BTreeMap<String, u64>,
    spurious: u64,
    force_err: Rms,
    pulley_err: [Rms; 2],
    elevator_err: Rms,
    max_angle_to_normal: f64,
    max_strain: f64,
    pushes: Vec<AppliedPush>,
    /// For each push, when the machine answered it.
    answered: Vec<Option<f64>>,
    reversals: u64,
    last_rate_sign: i8,
    assist_lead: f64,
    spasticity_reversal: f64,
    spasticity_entry: Option<(f64, Direction)>,
    resumed: u64,
    peak_torque: [f64; 2],
    energy: Energy,
    /// The comparison with Table B.1, when the scenario asks for it.
    pub(super) table: Option<TableComparison>,
    /// The step test's judgement, in a step test.
    pub(super) step: Option<StepJudge>,
}

/// The energy book: what went in and out, against what the rig holds.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Energy {
    /// Work of the motors, the elevator drives and the patient, J.
    pub input_j: f64,
    /// Dissipated by friction, joint damping and the cables' damping, J.
    pub dissipated_j: f64,
    /// Σ |power| dt: how much energy moved, J.
    pub exchanged_j: f64,
    /// The rig's energy at the start, J.
    pub start_j: Option<f64>,
    /// The largest |E − E₀ − input + dissipated|, J.
    pub worst_residual_j: f64,
    /// The cables' largest elastic energy, J.
    pub max_elastic_j: f64,
}

impl Accumulator {
    pub(super) fn new(calibration_s: f64, no_force_n: f64, pushes: Vec<AppliedPush>) -> Self {
        let n = pushes.len();
        Self {
            calibration_s,
            no_force_n,
            range: [f64::INFINITY, f64::NEG_INFINITY],
            transitions: BTreeMap::new(),
            spurious: 0,
            force_err: Rms::default(),
            pulley_err: [Rms::default(); 2],
            elevator_err: Rms::default(),
            max_angle_to_normal: 0.0,
            max_strain: 0.0,
            pushes,
            answered: vec![None; n],
            reversals: 0,
            last_rate_sign: 0,
            assist_lead: 0.0,
            spasticity_reversal: 0.0,
            spasticity_entry: None,
            resumed: 0,
            peak_torque: [0.0; 2],
            energy: Energy::default(),
            table: None,
            step: None,
        }
    }

    /// The energy book so far.
    pub(super) fn energy_mut(&mut self) -> &mut Energy {
        &mut self.energy
    }

    /// After a physics step: the limb angle, the pulley rates, the cables' strains.
    pub(super) fn physics_step(
        &mut self,
        theta: f64,
        pulley1_rate: f64,
        strain: [f64; 2],
        passive: bool,
    ) {
        self.range[0] = self.range[0].min(theta);
        self.range[1] = self.range[1].max(theta);
        self.max_strain = self.max_strain.max(strain[0]).max(strain[1]);
        if passive {
            let sign = if pulley1_rate > 1e-4 {
                1
            } else if pulley1_rate < -1e-4 {
                -1
            } else {
                0
            };
            if sign != 0 {
                if sign != self.last_rate_sign && self.last_rate_sign != 0 {
                    self.reversals += 1;
                }
                self.last_rate_sign = sign;
            }
        } else {
            self.last_rate_sign = 0;
        }
    }

    /// A control step: the command, the true and the sensed state.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn control_step(
        &mut self,
        t: f64,
        cmd: &Command,
        theta: f64,
        psi: [f64; 2],
        elevator: [f64; 2],
        applied_force_n: f64,
        angle_to_normal: [f64; 2],
        lead_per_rad: f64,
    ) {
        let state = cmd.state;
        if let Some((from, to)) = cmd.transition {
            *self
                .transitions
                .entry(format!("{}->{}", from.name(), to.name()))
                .or_default() += 1;
            if to.mode == Mode::ActiveAssisted && applied_force_n.abs() < self.no_force_n {
                self.spurious += 1;
            }
            let answers = |m: Mode, assist: bool| {
                (assist && m == Mode::ActiveAssisted) || (!assist && m == Mode::Spasticity)
            };
            for (k, p) in self.pushes.iter().enumerate() {
                if self.answered[k].is_none()
                    && t >= p.start_s
                    && t <= p.end_s + 0.5
                    && answers(to.mode, p.assist)
                {
                    self.answered[k] = Some(t - p.start_s);
                }
            }
            if to.mode == Mode::Spasticity {
                self.spasticity_entry = Some((theta, to.direction));
            }
            if from.mode == Mode::Spasticity
                && to
                    == (State {
                        mode: Mode::Passive,
                        direction: from.direction,
                    })
            {
                self.resumed += 1;
            }
        }
        if let (Mode::Spasticity | Mode::SpasticityLimit, Some((entry, d))) =
            (state.mode, self.spasticity_entry)
        {
            self.spasticity_reversal = self.spasticity_reversal.max(-d.sign() * (theta - entry));
        }
        if t >= self.calibration_s {
            if let Some(f) = cmd.force_estimate_n {
                self.force_err.add(f - applied_force_n);
            }
        }
        if matches!(state.mode, Mode::Passive | Mode::PassiveOutside) && t >= 1.0 {
            for i in 0..2 {
                self.pulley_err[i].add(psi[i] - cmd.pulley_ref_rad[i]);
            }
        }
        if state.mode == Mode::ActiveAssisted {
            let lead = state.direction.sign() * (psi[0] - cmd.pulley_ref_rad[0]) * lead_per_rad;
            self.assist_lead = self.assist_lead.max(lead);
        }
        for i in 0..2 {
            if !cmd.elevator_saturated[i] && t >= 1.0 {
                self.elevator_err.add(elevator[i] - cmd.elevator_ref_m[i]);
                self.max_angle_to_normal = self.max_angle_to_normal.max(angle_to_normal[i]);
            }
            self.peak_torque[i] = self.peak_torque[i].max(cmd.pulley_torque_nm[i].abs());
        }
    }

    pub(super) fn finish(&self) -> Metrics {
        let mut m = Metrics::default();
        m.number("range_min_deg", self.range[0].to_degrees());
        m.number("range_max_deg", self.range[1].to_degrees());
        m.by_name(
            "state_transitions",
            self.transitions
                .iter()
                .map(|(k, v)| (k.clone(), *v as f64))
                .collect(),
        );
        m.number("spurious_assist_transitions", self.spurious as f64);
        for (key, assist) in [
            ("assist_detection_latency_s", true),
            ("spasticity_detection_latency_s", false),
        ] {
            // A push never answered counts its whole length (and half a second after).
            let latencies: Vec<f64> = self
                .pushes
                .iter()
                .zip(&self.answered)
                .filter(|(p, _)| p.assist == assist)
                .map(|(p, a)| a.unwrap_or(p.end_s - p.start_s + 0.5))
                .collect();
            m.number(key, latencies.iter().copied().fold(0.0, f64::max));
            let undetected = self
                .pushes
                .iter()
                .zip(&self.answered)
                .filter(|(p, a)| p.assist == assist && a.is_none())
                .count();
            m.number(
                &format!(
                    "undetected_{}_pushes",
                    if assist { "assist" } else { "spasticity" }
                ),
                undetected as f64,
            );
        }
        m.number("force_estimate_rms_err_n", self.force_err.value());
        m.number("pulley1_tracking_rms_rad", self.pulley_err[0].value());
        m.number("pulley2_tracking_rms_rad", self.pulley_err[1].value());
        m.number(
            "elevator_tracking_rms_mm",
            1000.0 * self.elevator_err.value(),
        );
        m.number(
            "max_cable_angle_to_normal_deg",
            self.max_angle_to_normal.to_degrees(),
        );
        m.number("max_cable_strain_pct", 100.0 * self.max_strain);
        m.number("impulse_reversals", self.reversals as f64);
        m.number("max_assist_lead_deg", self.assist_lead.to_degrees());
        m.number(
            "max_spasticity_reversal_deg",
            self.spasticity_reversal.to_degrees(),
        );
        m.number("exercise_resumed_after_spasticity", self.resumed as f64);
        m.by_name(
            "peak_motor_torque_nm",
            vec![
                ("pulley1".into(), self.peak_torque[0]),
                ("pulley2".into(), self.peak_torque[1]),
            ],
        );
        let e = &self.energy;
        m.number("energy_exchanged_j", e.exchanged_j);
        m.number("energy_book_residual_j", e.worst_residual_j);
        m.number(
            "energy_book_residual_pct",
            100.0 * e.worst_residual_j / e.exchanged_j.max(1e-12),
        );
        m.number("max_cable_elastic_energy_j", e.max_elastic_j);
        if let Some(t) = &self.table {
            t.write(&mut m);
        }
        if let Some(s) = &self.step {
            s.write(&mut m);
        }
        m
    }
}
