//! One FMU instance: its state machine (instantiated, initialising, stepping, terminated), its
//! values, and the run of the robot's loop in lockstep with `doStep`.
//!
//! The run is the scenario's normal loop ([`crate::cosim::run`]) in a coroutine of its own (a
//! stack of its own on the host's thread, `corosensei`): at a control instant it hands the
//! outputs (sensors, then truth) to the instance and is suspended until the next `doStep`
//! resumes it with the inputs and the number of control periods `h / period` to hold them for,
//! or with the end. A `doStep` is a switch of stacks there and back (no thread, no wake-up;
//! with one thread per instance, two wake-ups per `doStep` cost a third of the work of a
//! control period on a virtual machine). The instance is therefore stepped on the thread that
//! started its run (`fmi2ExitInitializationMode`); a call from another thread is an error.
//! Two instances share nothing: each has its own scenario, prepared robot, coroutine and tap
//! (taken out of the thread's slot while its run is suspended), and the library keeps no
//! global state a run writes. Every misuse is an `Err` with a message naming the variable or
//! the call, never a panic.

use super::{Causality, Layout, Mode, Port, MANIFEST};
use crate::cosim::{tap, Flow};
use crate::robots::{Prepared, RunOutput};
use crate::scenario::Scenario;
use corosensei::stack::DefaultStack;
use corosensei::{Coroutine, CoroutineResult, Yielder};
use std::cell::{Cell, RefCell};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::thread::ThreadId;

/// What an instance's function returns, as FMI's `fmi2Status`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(i32)]
pub enum Status {
    /// fmi2OK.
    Ok = 0,
    /// fmi2Warning.
    Warning = 1,
    /// fmi2Discard.
    Discard = 2,
    /// fmi2Error.
    Error = 3,
    /// fmi2Fatal.
    Fatal = 4,
}

/// The FMU's manifest (`resources/fmu.toml`), written by `rehabsim fmu`.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// The scenario file, relative to `resources/`.
    pub scenario: String,
    /// The GUID of the model description.
    pub guid: String,
    /// `external` or `inside`.
    pub controller: String,
    /// `--set` overrides given at export.
    pub overrides: Vec<String>,
}

impl Manifest {
    /// The mode it names.
    pub fn mode(&self) -> Result<Mode, String> {
        match self.controller.as_str() {
            "external" => Ok(Mode::External),
            "inside" => Ok(Mode::Inside),
            other => Err(format!(
                "{MANIFEST}: controller = \"{other}\", expected \"external\" or \"inside\""
            )),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Instantiated,
    Initializing,
    Stepping,
    Terminated,
}

/// What a resume of the run brings it.
enum Go {
    /// Run this many control periods with these inputs (held).
    Step(Vec<f64>, u64),
    /// End the run at its next control instant.
    Stop,
}

/// A control instant's outputs from the run.
struct Instant {
    t_s: f64,
    values: Vec<f64>,
}

type RunResult = crate::error::Result<RunOutput>;

/// The run's stack, bytes: mapped, and touched only as deep as the loop goes (rapier's solver
/// and the recording use well under a megabyte); the rest is never committed.
const STACK_BYTES: usize = 16 << 20;

/// The run of an instance: the loop in its coroutine, the thread that steps it, and its
/// output once it has returned.
struct Worker {
    run: Option<Coroutine<Go, Instant, RunResult, DefaultStack>>,
    thread: ThreadId,
    out: Option<Result<RunOutput, String>>,
}

impl Worker {
    /// The run of `prepared` in `mode`, not yet started.
    fn new(prepared: Box<dyn Prepared>, mode: Mode, keep_trace: bool) -> Result<Worker, String> {
        let stack = DefaultStack::new(STACK_BYTES)
            .map_err(|e| format!("cannot map the simulation's stack: {e}"))?;
        let run = Coroutine::with_stack(stack, move |y: &Yielder<Go, Instant>, _: Go| {
            work(prepared, mode, keep_trace, y)
        });
        Ok(Worker {
            run: Some(run),
            thread: std::thread::current().id(),
            out: None,
        })
    }

    /// Resumes the run with `go`: its next control instant, or `None` once it has returned
    /// (its output kept for [`Worker::finish`]).
    fn resume(&mut self, go: Go) -> Result<Option<Instant>, String> {
        if std::thread::current().id() != self.thread {
            return Err("called from another thread than fmi2ExitInitializationMode's: an instance's run is stepped on the thread that started it".into());
        }
        let Some(run) = self.run.as_mut() else {
            return Ok(None);
        };
        let out = match catch_unwind(AssertUnwindSafe(|| run.resume(go))) {
            Ok(CoroutineResult::Yield(i)) => return Ok(Some(i)),
            Ok(CoroutineResult::Return(r)) => r.map_err(|e| e.to_string()),
            Err(_) => Err("the simulation panicked".into()),
        };
        self.run = None;
        self.out = Some(out);
        Ok(None)
    }

    /// Ends the run (it stops at its next control instant) and returns its output.
    fn finish(&mut self) -> Result<Option<RunOutput>, String> {
        while self.run.is_some() {
            self.resume(Go::Stop)?;
        }
        self.out.take().transpose()
    }
}

/// One FMU instance.
pub struct Instance {
    resources: PathBuf,
    manifest: Manifest,
    layout: Layout,
    values: Vec<f64>,
    rrd: String,
    phase: Phase,
    stop_time_s: Option<f64>,
    /// Control instants reached (time = instants × period).
    instants: u64,
    worker: Option<Worker>,
}

fn load(
    resources: &Path,
    manifest: &Manifest,
    more: &[String],
) -> Result<(Scenario, Box<dyn Prepared>), String> {
    let path = resources.join(&manifest.scenario);
    if !path.is_file() {
        return Err(format!(
            "missing resource: {} (the FMU's resources/{}; unpack the whole .fmu)",
            path.display(),
            manifest.scenario
        ));
    }
    let mut overrides = manifest.overrides.clone();
    overrides.extend_from_slice(more);
    let scenario = Scenario::load(&path, &overrides).map_err(|e| e.to_string())?;
    let prepared = crate::robots::prepare(&scenario).map_err(|e| e.to_string())?;
    Ok((scenario, prepared))
}

impl Instance {
    /// Instantiates the FMU whose resources are in `resources`, checking `guid` against its
    /// manifest.
    pub fn new(resources: &Path, guid: &str) -> Result<Instance, String> {
        let mpath = resources.join(MANIFEST);
        let text = std::fs::read_to_string(&mpath)
            .map_err(|e| format!("missing resource: {} ({e})", mpath.display()))?;
        let manifest: Manifest =
            toml::from_str(&text).map_err(|e| format!("{}: {e}", mpath.display()))?;
        if manifest.guid != guid {
            return Err(format!(
                "GUID {guid} does not match the FMU's resources ({}): the modelDescription.xml and resources/ come from different exports",
                manifest.guid
            ));
        }
        let (scenario, prepared) = load(resources, &manifest, &[])?;
        let layout = Layout::of(&scenario, prepared.as_ref(), manifest.mode()?)
            .map_err(|e| e.to_string())?;
        let values = layout.reals.iter().map(|v| v.signal.start).collect();
        Ok(Instance {
            resources: resources.to_path_buf(),
            manifest,
            layout,
            values,
            rrd: String::new(),
            phase: Phase::Instantiated,
            stop_time_s: None,
            instants: 0,
            worker: None,
        })
    }

    /// The instance's variables.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The FMU's time, s.
    pub fn time_s(&self) -> f64 {
        self.instants as f64 * self.layout.period_s
    }

    /// `fmi2SetupExperiment`: the run starts at 0; a stop time makes it that long.
    pub fn setup_experiment(&mut self, start_s: f64, stop_s: Option<f64>) -> Result<(), String> {
        if self.phase != Phase::Instantiated {
            return Err("fmi2SetupExperiment after fmi2EnterInitializationMode".into());
        }
        if start_s != 0.0 {
            return Err(format!(
                "startTime = {start_s}: the scenario starts at 0 s (expected startTime = 0)"
            ));
        }
        if let Some(s) = stop_s {
            if !(s.is_finite() && s > 0.0) {
                return Err(format!(
                    "stopTime = {s}: expected a positive number of seconds"
                ));
            }
        }
        self.stop_time_s = stop_s;
        Ok(())
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization(&mut self) -> Result<(), String> {
        if self.phase != Phase::Instantiated {
            return Err("fmi2EnterInitializationMode called twice or after the run started".into());
        }
        self.phase = Phase::Initializing;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`: prepares the scenario with the parameters set, starts the
    /// run and waits for its outputs at t = 0.
    pub fn exit_initialization(&mut self) -> Result<(), String> {
        if self.phase != Phase::Initializing {
            return Err("fmi2ExitInitializationMode before fmi2EnterInitializationMode".into());
        }
        let mut more = Vec::new();
        for (i, v) in self.layout.reals.iter().enumerate() {
            if let (Causality::Parameter, Some(key)) = (v.causality, v.key) {
                if self.values[i] != v.signal.start {
                    more.push(format!("{key}={:?}", self.values[i]));
                }
            }
        }
        if let Some(stop) = self.stop_time_s {
            // One control period past the stop time, so that the outputs at the stop time exist.
            more.push(format!(
                "scenario.duration_s={:?}",
                stop + self.layout.period_s
            ));
        }
        let (scenario, prepared) = load(&self.resources, &self.manifest, &more)?;
        let layout = Layout::of(&scenario, prepared.as_ref(), self.layout.mode)
            .map_err(|e| e.to_string())?;
        if layout.reals.len() != self.layout.reals.len() || layout.period_s != self.layout.period_s
        {
            return Err(format!(
                "the parameters {more:?} change the FMU's variables or control period; the FMU keeps them fixed"
            ));
        }
        let keep_trace = !self.rrd.is_empty();
        self.worker = Some(Worker::new(prepared, self.layout.mode, keep_trace)?);
        self.phase = Phase::Stepping;
        self.advance(Go::Step(Vec::new(), 0))
    }

    fn input_values(&self) -> Vec<f64> {
        self.layout
            .refs(Causality::Input)
            .into_iter()
            .map(|i| self.values[i])
            .collect()
    }

    /// Resumes the run with `go` to its next control instant and takes its outputs; the run's
    /// instant must be the FMU's time after the step (`Go::Step`'s periods on from now).
    fn advance(&mut self, go: Go) -> Result<(), String> {
        let t = self.time_s();
        let after = match &go {
            Go::Step(_, n) => (self.instants + n) as f64 * self.layout.period_s,
            Go::Stop => t,
        };
        let Some(w) = self.worker.as_mut() else {
            return Err("no run".into());
        };
        match w.resume(go)? {
            Some(msg) => {
                let first = self.layout.refs(Causality::Input).len();
                if (msg.t_s - after).abs() > 1e-9 * after.max(1.0) {
                    return Err(format!(
                        "the run is at t = {} s where the FMU expects {after} s: out of step",
                        msg.t_s
                    ));
                }
                self.values[first..first + msg.values.len()].copy_from_slice(&msg.values);
                Ok(())
            }
            None => {
                let out = w.finish();
                self.phase = Phase::Terminated;
                Err(match out {
                    Ok(Some(o)) => format!(
                        "the run ended at t = {:.4} s before the FMU's time {t:.4} s + one control period: {}",
                        o.sim_time_s,
                        o.incomplete.unwrap_or_else(|| "the end of the scenario (scenario.duration_s, or the experiment's stopTime); set a later stopTime".into())
                    ),
                    Ok(None) => "the run has ended".into(),
                    Err(e) => e,
                })
            }
        }
    }

    /// `fmi2DoStep`.
    pub fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), String> {
        match self.phase {
            Phase::Stepping => {}
            Phase::Instantiated => {
                return Err("fmi2DoStep before fmi2EnterInitializationMode".into())
            }
            Phase::Initializing => {
                return Err("fmi2DoStep before fmi2ExitInitializationMode".into())
            }
            Phase::Terminated => return Err("fmi2DoStep after the run ended".into()),
        }
        let p = self.layout.period_s;
        if !(h_s.is_finite() && h_s > 0.0) {
            return Err(format!(
                "communicationStepSize = {h_s}: expected a positive number of seconds, a whole number of control periods ({p} s)"
            ));
        }
        let now = self.time_s();
        if (t_s - now).abs() > 1e-9 * now.abs().max(1.0) {
            return Err(format!(
                "currentCommunicationPoint = {t_s} s, but the FMU is at {now} s"
            ));
        }
        let n = h_s / p;
        if (n - n.round()).abs() > 1e-6 * n.max(1.0) || n.round() < 1.0 {
            return Err(format!(
                "communicationStepSize = {h_s} s is not a whole number of control periods ({p} s)"
            ));
        }
        let n = n.round() as u64;
        self.advance(Go::Step(self.input_values(), n))?;
        self.instants += n;
        Ok(())
    }

    fn variable(&self, vr: u32) -> Result<usize, String> {
        let i = vr as usize;
        if i < self.values.len() {
            Ok(i)
        } else {
            Err(format!(
                "unknown value reference {vr} (this FMU's Real variables are 0 to {})",
                self.values.len().saturating_sub(1)
            ))
        }
    }

    /// `fmi2SetReal`.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), String> {
        for (&vr, &x) in vrs.iter().zip(values) {
            let i = self.variable(vr)?;
            let v = &self.layout.reals[i];
            let name = &v.signal.name;
            match v.causality {
                Causality::Input if self.phase != Phase::Terminated => {}
                Causality::Parameter
                    if matches!(self.phase, Phase::Instantiated | Phase::Initializing) => {}
                Causality::Parameter => {
                    return Err(format!(
                        "parameter '{name}' (vr {vr}) is fixed after fmi2ExitInitializationMode"
                    ))
                }
                _ => {
                    return Err(format!(
                    "variable '{name}' (vr {vr}) is not an input or a parameter; it cannot be set"
                ))
                }
            }
            if !x.is_finite() {
                return Err(format!(
                    "variable '{name}' (vr {vr}) = {x}: expected a finite number in {}",
                    if v.signal.unit.is_empty() {
                        "its unit"
                    } else {
                        v.signal.unit
                    }
                ));
            }
            self.values[i] = x;
        }
        Ok(())
    }

    /// `fmi2GetReal`.
    pub fn get_real(&self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
            *o = self.values[self.variable(vr)?];
        }
        Ok(())
    }

    /// `fmi2SetString`: value reference 0 is `rrd`, the recording to write.
    pub fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<(), String> {
        for (&vr, x) in vrs.iter().zip(values) {
            if vr != 0 {
                return Err(format!(
                    "unknown String value reference {vr} (only 0, 'rrd')"
                ));
            }
            if !matches!(self.phase, Phase::Instantiated | Phase::Initializing) {
                return Err("parameter 'rrd' is fixed after fmi2ExitInitializationMode".into());
            }
            self.rrd = x.clone();
        }
        Ok(())
    }

    /// `fmi2GetString`.
    pub fn get_string(&self, vrs: &[u32]) -> Result<Vec<String>, String> {
        vrs.iter()
            .map(|&vr| match vr {
                0 => Ok(self.rrd.clone()),
                _ => Err(format!(
                    "unknown String value reference {vr} (only 0, 'rrd')"
                )),
            })
            .collect()
    }

    /// `fmi2Terminate`: ends the run and writes the recording when `rrd` names one.
    pub fn terminate(&mut self) -> Result<(), String> {
        self.phase = Phase::Terminated;
        let Some(mut w) = self.worker.take() else {
            return Ok(());
        };
        let out = w.finish()?;
        if let (Some(out), false) = (out, self.rrd.is_empty()) {
            let app = format!("rehabsim/{}", out.scenario);
            crate::record::rerun::write_rrd(&out.trace, &app, Path::new(&self.rrd))
                .map_err(|e| format!("parameter 'rrd': {e}"))?;
        }
        Ok(())
    }

    /// `fmi2Reset`: back to the state after instantiation (the run, if any, is dropped).
    pub fn reset(&mut self) -> Result<(), String> {
        if let Some(mut w) = self.worker.take() {
            let _ = w.finish();
        }
        self.values = self.layout.reals.iter().map(|v| v.signal.start).collect();
        self.rrd.clear();
        self.phase = Phase::Instantiated;
        self.stop_time_s = None;
        self.instants = 0;
        Ok(())
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if let Some(mut w) = self.worker.take() {
            let _ = w.finish();
        }
    }
}

/// The run's port: outputs then truth out to the instance, the next period's inputs back,
/// through the coroutine's suspension.
struct CoroPort {
    /// The coroutine's yielder.
    yielder: *const Yielder<Go, Instant>,
    /// The host's inputs, held, and the control instants still to pass with them before the
    /// next exchange (a `doStep` of several periods is one suspension).
    held: Vec<f64>,
    remaining: u64,
    truth: Rc<RefCell<(f64, Vec<f64>)>>,
    stopped: Rc<Cell<bool>>,
}

impl CoroPort {
    /// Hands `values` then `truth` to the instance; `Some(inputs)` for the next period, `None`
    /// at the end.
    fn exchange_values(&mut self, values: &[f64]) -> Option<&[f64]> {
        if self.remaining > 0 {
            self.remaining -= 1;
            return Some(&self.held);
        }
        let msg = {
            let (t_s, truth) = &*self.truth.borrow();
            let mut all = values.to_vec();
            all.extend_from_slice(truth);
            Instant {
                t_s: *t_s,
                values: all,
            }
        };
        // SAFETY: `yielder` is the reference the coroutine's body was given (`work`); the port
        // lives in that body, in its frame or in the tap it installs, which `TapGuard` takes
        // off before the body returns or unwinds, so the yielder outlives every use; and the
        // port is only called from the loop, on the coroutine's own stack.
        let yielder = unsafe { &*self.yielder };
        match tap::without(|| yielder.suspend(msg)) {
            Go::Step(u, n) => {
                self.held = u;
                self.remaining = n.saturating_sub(1);
                Some(&self.held)
            }
            Go::Stop => None,
        }
    }
}

/// Takes the thread's tap off when the run's body returns or unwinds.
struct TapGuard;

impl Drop for TapGuard {
    fn drop(&mut self) {
        tap::remove();
    }
}

impl Port for CoroPort {
    fn exchange(&mut self, outputs: &[f64], inputs: &mut [f64]) {
        if self.stopped.get() {
            return;
        }
        match self.exchange_values(outputs) {
            Some(u) => inputs.copy_from_slice(&u[..inputs.len().min(u.len())]),
            None => self.stopped.set(true),
        }
    }
}

/// The run's body: the scenario's loop with the FMU's tap, in `mode`.
fn work(
    prepared: Box<dyn Prepared>,
    mode: Mode,
    keep_trace: bool,
    yielder: &Yielder<Go, Instant>,
) -> RunResult {
    let guard = TapGuard;
    let truth = Rc::new(RefCell::new((0.0, Vec::new())));
    let stopped = Rc::new(Cell::new(false));
    let mut port = CoroPort {
        yielder,
        held: Vec::new(),
        remaining: 0,
        truth: truth.clone(),
        stopped: stopped.clone(),
    };
    let out = match mode {
        Mode::External => {
            let (t, s) = (truth.clone(), stopped.clone());
            tap::install(Box::new(move |state, at| {
                if s.get() {
                    return Flow::Stop("the FMI host terminated the run".into());
                }
                fill_truth(&mut t.borrow_mut(), state, at.t_s);
                Flow::Continue
            }));
            match prepared.fmi_external() {
                Some(ext) => ext.run_external(&mut port, keep_trace),
                None => Err(crate::error::Error::Simulation(
                    "this robot has no external-controller FMU".into(),
                )),
            }
        }
        Mode::Inside => {
            let mut port = port;
            tap::install(Box::new(move |state, at| {
                fill_truth(&mut truth.borrow_mut(), state, at.t_s);
                match port.exchange_values(&[]) {
                    Some(_) => Flow::Continue,
                    None => Flow::Stop("the FMI host terminated the run".into()),
                }
            }));
            prepared.run(keep_trace, None)
        }
    };
    drop(guard);
    out
}

fn fill_truth(t: &mut (f64, Vec<f64>), state: &crate::cosim::JointState, t_s: f64) {
    t.0 = t_s;
    t.1.clear();
    for (q, qd) in state.q.iter().zip(&state.qd) {
        t.1.push(*q);
        t.1.push(*qd);
    }
}
