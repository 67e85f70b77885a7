//! ROMRES's metrics: what the limb, the pulleys, the elevators and the cables did in the
//! physics, what the state machine did and how quickly it saw the dummy's pushes, how well the
//! force calculator estimated the force really applied, and the energy book of the whole rig.

mod reflex;
mod resisted;
mod step;
mod tables;

use super::config::{Active, RomresFile, StepSection};
use super::controller::machine::{Direction, Mode, State};
use super::controller::Command;
use crate::cosim::tracking::{Running, Window};
use crate::metrics::Metrics;
use std::collections::BTreeMap;

pub(super) use reflex::Body;
pub use reflex::{REVERSAL_WINDOW_S, TENSION_RATE_FILTER_S};
pub(super) use resisted::Resisted;
pub(super) use step::StepJudge;
pub use step::{FINAL_WINDOW_S, SIGN_DEAD_BAND};
pub use tables::timed_table;
pub(super) use tables::{TableComparison, TimedComparison};

/// The pulley and elevator tracking errors and the cables' angles to the limb's normal count
/// from this time on, s: the run's first second, while the controller's filters, rate
/// estimates and observer start from rest, is left out.
pub const SETTLED_FROM_S: f64 = 1.0;

/// How long after its end a push may still be answered by a transition of the state machine,
/// s: rehabsim's margin for the estimate's lag behind the force (its filter, the angle's
/// delay), well beyond it in the bundled scenarios.
pub const ANSWER_WINDOW_S: f64 = 0.5;

/// Below this rate (rad/s), pulley 1 is still, for the counting of its reversals.
pub const REVERSAL_DEAD_BAND_RADPS: f64 = 1e-4;

/// The per-name metrics, and their names: a run writes them whole or not at all, and
/// [`names`] lists them flattened, as the tables show them (`key.name`).
const BY_NAME: [(&str, &[&str]); 4] = [
    ("peak_motor_torque_nm", &["pulley1", "pulley2"]),
    (
        "table_b1_mean_motor_torque_nm",
        &["t1_run", "t1_table", "t2_run", "t2_table"],
    ),
    ("rig_pulley_x_m", &["pulley1", "pulley2"]),
    ("rig_elevator_zero_m", &["elevator1", "elevator2"]),
];

/// Writes the per-name metric `key` of [`BY_NAME`] with `values` in its names' order, or
/// absent when there are none.
fn by_name(m: &mut Metrics, key: &str, values: Option<Vec<f64>>) {
    let names = BY_NAME
        .iter()
        .find(|(k, _)| *k == key)
        .map_or(&[][..], |(_, n)| *n);
    match values {
        Some(v) => m.by_name(key, names.iter().map(|n| n.to_string()).zip(v).collect()),
        None => m.absent(key),
    }
}

/// Every key a ROMRES run can write, flattened as in the tables (`key.name` for a per-name
/// metric; the state transitions, named by the states a run visits, aside): the step test's
/// and the Table B.1 comparison's too, and those of the features `file` configures (the
/// resisted exercise's, a `[limb]`'s, Table B.2's or B.3's, a `patient`'s: the patient layer's).
pub fn names(file: &RomresFile, patient: bool) -> Vec<String> {
    let mut acc = Accumulator::new(file, Vec::new());
    if patient {
        acc.body = Some(Body::new(1.0, -1.0, 0.0));
    }
    acc.table = Some(TableComparison::new());
    if file.limb.is_some() {
        acc.placement = Some([[0.0; 2]; 2]);
    }
    let step = StepSection {
        step_rad: 1.0,
        at_s: 0.0,
        reach_tolerance_rad: 1.0,
        oscillation_crossings_per_s: 1.0,
        settle_s: 0.0,
    };
    acc.step = Some(StepJudge::new(0.0, &step, 1.0));
    let mut out = Vec::new();
    for (key, _) in acc.finish().0 {
        match BY_NAME.iter().find(|(k, _)| *k == key) {
            Some((_, names)) => out.extend(names.iter().map(|n| format!("{key}.{n}"))),
            None if key == "state_transitions" => {}
            None => out.push(key),
        }
    }
    out
}

/// One push as the plant applied it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct AppliedPush {
    /// When it begins, s.
    pub start_s: f64,
    /// When it ends, s.
    pub end_s: f64,
    /// Along the limb's motion when it began (an assist) or against it (spasticity); `None`
    /// until it begins (a push after the run's end never does, and counts for neither).
    pub assist: Option<bool>,
}

/// Metrics gathered while the run goes.
pub(super) struct Accumulator {
    /// Where the force calculator estimates (after its calibration).
    estimating: Window,
    /// Where the tracking errors count.
    settled: Window,
    no_force_n: f64,
    /// The cables are tied to the splint (not in a step test).
    cables: bool,
    /// The state machine runs the exercise (not in a step test, which holds it).
    exercise: bool,
    /// The limb's smallest and largest angle, rad.
    range: Option<[f64; 2]>,
    transitions: BTreeMap<String, u64>,
    spurious: u64,
    force_err: Running,
    pulley_err: [Running; 2],
    elevator_err: Running,
    angle_to_normal: Running,
    strain: Running,
    pushes: Vec<AppliedPush>,
    /// For each push, when the machine answered it.
    answered: Vec<Option<f64>>,
    reversals: u64,
    last_rate_sign: i8,
    assist_lead: Option<f64>,
    spasticity_reversal: Option<f64>,
    spasticity_entry: Option<(f64, Direction)>,
    resumed: u64,
    peak_torque: [Running; 2],
    energy: Energy,
    /// The comparison with Table B.1, when the scenario asks for it.
    pub(super) table: Option<TableComparison>,
    /// The step test's judgement, in a step test.
    pub(super) step: Option<StepJudge>,
    /// The active-resisted exercise's figures.
    resisted: Option<Resisted>,
    /// The comparison with Table B.2 or B.3 at its times, when the scenario asks for it.
    timed: Option<TimedComparison>,
    /// F_aa and F_sa, N (the tables' threshold columns).
    thresholds_n: [f64; 2],
    /// The cables' least tension after the settled start (`Some` where it is reported: a
    /// `[limb]` or an active-resisted exercise; the inner `None` until a value).
    min_tension_n: Option<Option<f64>>,
    /// A `[limb]` exercise's towers: each pulley's x and each elevator's zero, m.
    pub(super) placement: Option<[[f64; 2]; 2]>,
    /// The patient layer's figures, with a `[patient]`.
    pub(super) body: Option<Body>,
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
    /// E − E₀ − input + dissipated at each check of the book, J.
    pub residual_j: Running,
    /// The cables' elastic energy after each step, J.
    pub elastic_j: Running,
}

impl Accumulator {
    /// The metrics of a run of `file` whose patient pushes `pushes`.
    pub(super) fn new(file: &RomresFile, pushes: Vec<AppliedPush>) -> Self {
        let n = pushes.len();
        let resisted = file.exercise.active == Active::Resisted;
        Self {
            estimating: Window::From(file.controller.calibration_s),
            settled: Window::From(SETTLED_FROM_S),
            no_force_n: file.metrics.no_force_below_n,
            cables: file.cables.attached,
            exercise: file.step.is_none(),
            range: None,
            transitions: BTreeMap::new(),
            spurious: 0,
            force_err: Running::default(),
            pulley_err: [Running::default(); 2],
            elevator_err: Running::default(),
            angle_to_normal: Running::default(),
            strain: Running::default(),
            pushes,
            answered: vec![None; n],
            reversals: 0,
            last_rate_sign: 0,
            assist_lead: None,
            spasticity_reversal: None,
            spasticity_entry: None,
            resumed: 0,
            peak_torque: [Running::default(); 2],
            energy: Energy::default(),
            table: file.metrics.compare_table_b1.then(TableComparison::new),
            step: None,
            resisted: resisted
                .then(|| Resisted::new(file.scripted.drive.as_ref().map_or(0.0, |d| d.start_s))),
            timed: file
                .metrics
                .compare_table
                .map(|t| TimedComparison::new(tables::TimedTable::parse(t))),
            thresholds_n: [file.controller.f_aa_n, file.controller.f_sa_n],
            min_tension_n: (resisted || file.limb.is_some()).then_some(None),
            placement: None,
            body: None,
        }
    }

    /// After a physics step of `dt_s` at `t_s`: the cables' tensions (N), and in an
    /// active-resisted exercise the delivered resistance (N·m) and the patient's work (J).
    pub(super) fn physics_extras(
        &mut self,
        t_s: f64,
        dt_s: f64,
        tension_n: [f64; 2],
        delivered_nm: f64,
        patient_work_j: f64,
    ) {
        if let (Some(min), true) = (self.min_tension_n.as_mut(), self.settled.contains(t_s)) {
            let t = tension_n[0].min(tension_n[1]);
            *min = Some(min.map_or(t, |m: f64| m.min(t)));
        }
        if let Some(r) = self.resisted.as_mut() {
            r.physics_step(dt_s, delivered_nm, patient_work_j);
        }
    }

    /// The resistance commanded and delivered now, low-passed, in the active-resisted state.
    pub(super) fn resistance_now(&self) -> Option<[f64; 2]> {
        self.resisted.as_ref().and_then(Resisted::now)
    }

    /// Whether the figures of the active-resisted exercise are gathered.
    pub(super) fn resisted(&self) -> bool {
        self.resisted.is_some()
    }

    /// A control step of `dt_s` at `t_s`, for the resisted exercise and the timed tables:
    /// the command, and the run's values in the tables' columns but the thresholds (Θ in
    /// deg, Ψ₁, Ψ₂, T₁, T₂, F_p).
    pub(super) fn control_extras(&mut self, t_s: f64, dt_s: f64, cmd: &Command, values: [f64; 6]) {
        let d = cmd.state.direction.sign();
        if let Some(r) = self.resisted.as_mut() {
            // The turn at θ_min: into flexion from extension, passive or active.
            let turn = cmd.transition.is_some_and(|(from, to)| {
                from.direction == Direction::Extension
                    && to.direction == Direction::Flexion
                    && matches!(to.mode, Mode::Passive | Mode::ActiveResisted)
            });
            r.control_step(t_s, dt_s, cmd.resistance_nm, turn);
        }
        if let Some(tc) = self.timed.as_mut() {
            let [theta, p1, p2, t1, t2, fp] = values;
            let [faa, fsa] = self.thresholds_n;
            tc.step(t_s, [theta, p1, p2, t1, t2, fp, d * faa, d * fsa]);
        }
    }

    /// The energy book so far.
    pub(super) fn energy_mut(&mut self) -> &mut Energy {
        &mut self.energy
    }

    /// Push `k` began, along the limb's motion (`assist`) or against it.
    pub(super) fn push_began(&mut self, k: usize, assist: bool) {
        if let Some(p) = self.pushes.get_mut(k) {
            p.assist = Some(assist);
        }
    }

    /// After a physics step: the limb angle, the pulley rates, the cables' strains.
    pub(super) fn physics_step(
        &mut self,
        theta: f64,
        pulley1_rate: f64,
        strain: [f64; 2],
        passive: bool,
    ) {
        self.range = Some(match self.range {
            Some([lo, hi]) => [lo.min(theta), hi.max(theta)],
            None => [theta, theta],
        });
        if self.cables {
            strain.iter().for_each(|&s| self.strain.push(s));
        }
        if passive {
            let sign = if pulley1_rate > REVERSAL_DEAD_BAND_RADPS {
                1
            } else if pulley1_rate < -REVERSAL_DEAD_BAND_RADPS {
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
            self.transition(t, theta, from, to, applied_force_n);
        }
        if let (Mode::Spasticity | Mode::SpasticityLimit, Some((entry, d))) =
            (state.mode, self.spasticity_entry)
        {
            let back = -d.sign() * (theta - entry);
            self.spasticity_reversal = Some(self.spasticity_reversal.map_or(back, |m| m.max(back)));
        }
        if self.estimating.contains(t) {
            if let Some(f) = cmd.force_estimate_n {
                self.force_err.push(f - applied_force_n);
            }
        }
        let settled = self.settled.contains(t);
        if matches!(state.mode, Mode::Passive | Mode::PassiveOutside) && settled {
            for i in 0..2 {
                self.pulley_err[i].push(psi[i] - cmd.pulley_ref_rad[i]);
            }
        }
        if state.mode == Mode::ActiveAssisted {
            let lead = state.direction.sign() * (psi[0] - cmd.pulley_ref_rad[0]) * lead_per_rad;
            self.assist_lead = Some(self.assist_lead.map_or(lead, |m| m.max(lead)));
        }
        for i in 0..2 {
            if !cmd.elevator_saturated[i] && settled {
                self.elevator_err.push(elevator[i] - cmd.elevator_ref_m[i]);
                if self.cables {
                    self.angle_to_normal.push(angle_to_normal[i]);
                }
            }
            self.peak_torque[i].push(cmd.pulley_torque_nm[i]);
        }
    }

    /// A transition of the state machine at `t`, the limb at `theta`, the dummy pushing with
    /// `applied_force_n`: counted, a push it answers timed, a spasticity entry noted.
    fn transition(&mut self, t: f64, theta: f64, from: State, to: State, applied_force_n: f64) {
        *self
            .transitions
            .entry(format!("{}->{}", from.name(), to.name()))
            .or_default() += 1;
        if to.mode.is_active() && applied_force_n.abs() < self.no_force_n {
            self.spurious += 1;
        }
        let answers = |assist: bool| {
            (assist && to.mode.is_active()) || (!assist && to.mode == Mode::Spasticity)
        };
        for (k, p) in self.pushes.iter().enumerate() {
            if self.answered[k].is_none()
                && t >= p.start_s
                && t <= p.end_s + ANSWER_WINDOW_S
                && p.assist.is_some_and(answers)
            {
                self.answered[k] = Some(t - p.start_s);
            }
        }
        if to.mode == Mode::Spasticity {
            self.spasticity_entry = Some((theta, to.direction));
        }
        let resumes = State {
            mode: Mode::Passive,
            direction: from.direction,
        };
        // From the spasticity state, or from its position limit at the range's end.
        let spastic = matches!(from.mode, Mode::Spasticity | Mode::SpasticityLimit);
        if spastic && to == resumes {
            self.resumed += 1;
        }
    }

    /// The pushes' metrics of one kind (assists or spastic pushes): the slowest answer (a push
    /// never answered counts its whole length and [`ANSWER_WINDOW_S`]) and how many went
    /// unanswered; absent without a push of that kind.
    fn write_pushes(&self, m: &mut Metrics, assist: bool) {
        let (latency, undetected) = if assist {
            ("assist_detection_latency_s", "undetected_assist_pushes")
        } else {
            (
                "spasticity_detection_latency_s",
                "undetected_spasticity_pushes",
            )
        };
        let of_kind: Vec<(&AppliedPush, Option<f64>)> = self
            .pushes
            .iter()
            .zip(self.answered.iter().copied())
            .filter(|(p, _)| p.assist == Some(assist))
            .collect();
        m.maybe(
            latency,
            of_kind
                .iter()
                .map(|(p, a)| a.unwrap_or(p.end_s - p.start_s + ANSWER_WINDOW_S))
                .reduce(f64::max),
        );
        let missed = of_kind.iter().filter(|(_, a)| a.is_none()).count();
        m.maybe(undetected, (!of_kind.is_empty()).then_some(missed as f64));
    }

    /// The metrics, each absent where the run had nothing to measure (no push of its kind, no
    /// spasticity, no estimate after the calibration, the cables untied, the machine held by a
    /// step test, no control step in a window): 0 is always a measured zero.
    pub(super) fn finish(&self) -> Metrics {
        let mut m = Metrics::default();
        let deg = |x: f64| x.to_degrees();
        m.maybe("range_min_deg", self.range.map(|r| deg(r[0])));
        m.maybe("range_max_deg", self.range.map(|r| deg(r[1])));
        m.by_name(
            "state_transitions",
            self.transitions
                .iter()
                .map(|(k, v)| (k.clone(), *v as f64))
                .collect(),
        );
        let count = |n: u64, measured: bool| measured.then_some(n as f64);
        m.maybe(
            "spurious_assist_transitions",
            count(self.spurious, self.exercise),
        );
        self.write_pushes(&mut m, true);
        self.write_pushes(&mut m, false);
        m.maybe("force_estimate_rms_err_n", self.force_err.rms());
        m.maybe("pulley1_tracking_rms_rad", self.pulley_err[0].rms());
        m.maybe("pulley2_tracking_rms_rad", self.pulley_err[1].rms());
        m.maybe(
            "elevator_tracking_rms_mm",
            self.elevator_err.rms().map(|e| 1000.0 * e),
        );
        m.maybe(
            "max_cable_angle_to_normal_deg",
            self.angle_to_normal.max_abs().map(deg),
        );
        m.maybe(
            "max_cable_strain_pct",
            self.strain.max_abs().map(|s| 100.0 * s),
        );
        m.maybe("impulse_reversals", count(self.reversals, self.exercise));
        m.maybe("max_assist_lead_deg", self.assist_lead.map(deg));
        m.maybe(
            "max_spasticity_reversal_deg",
            self.spasticity_reversal.map(deg),
        );
        m.maybe(
            "exercise_resumed_after_spasticity",
            count(self.resumed, self.spasticity_entry.is_some()),
        );
        let peaks = self.peak_torque.map(|r| r.max_abs());
        by_name(
            &mut m,
            "peak_motor_torque_nm",
            peaks[0].zip(peaks[1]).map(|(a, b)| vec![a, b]),
        );
        let e = &self.energy;
        m.number("energy_exchanged_j", e.exchanged_j);
        let residual = e.residual_j.max_abs();
        m.maybe("energy_book_residual_j", residual);
        m.maybe(
            "energy_book_residual_pct",
            residual
                .filter(|_| e.exchanged_j > 0.0)
                .map(|r| 100.0 * r / e.exchanged_j),
        );
        m.maybe(
            "max_cable_elastic_energy_j",
            e.elastic_j.max_abs().filter(|_| self.cables),
        );
        if let Some(t) = &self.table {
            t.write(&mut m);
        }
        if let Some(s) = &self.step {
            s.write(&mut m);
        }
        if let Some(r) = &self.resisted {
            r.write(&mut m);
        }
        if let Some(t) = &self.timed {
            t.write(&mut m);
        }
        if let Some(min) = self.min_tension_n {
            m.maybe("min_cable_tension_n", min);
        }
        if let Some([x, zero]) = self.placement {
            by_name(&mut m, "rig_pulley_x_m", Some(x.to_vec()));
            by_name(&mut m, "rig_elevator_zero_m", Some(zero.to_vec()));
        }
        if let Some(b) = &self.body {
            b.write(&mut m);
        }
        m
    }
}
