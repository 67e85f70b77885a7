//! An observer of the loop on the thread that runs it: at every control instant, before the
//! sensors are read, [`crate::cosim::run`] hands the engine's joint state to the closure
//! [`install`]ed on its thread, which may ask the loop to stop there.
//!
//! The FMU (`crate::fmi`) runs a robot's loop on a worker thread of its own per instance and
//! installs its tap there: it reads the truth the importing tool may log (every joint's
//! coordinate and rate), paces the loop by the host's `doStep` when the robot's controller runs
//! inside, and stops a run the host terminated. A thread without a tap (every other run) pays
//! one thread-local look-up per control instant, and its results do not depend on this module.

use super::{ControlInstant, Flow, JointState};
use std::cell::RefCell;

/// What a tap is: the joint state at a control instant in, whether to go on out.
pub type Tap = Box<dyn FnMut(&JointState, ControlInstant) -> Flow>;

thread_local! {
    static TAP: RefCell<Option<Tap>> = const { RefCell::new(None) };
}

/// Installs `tap` on the current thread (replacing any); [`remove`] takes it off.
pub fn install(tap: Tap) {
    TAP.with(|t| *t.borrow_mut() = Some(tap));
}

/// Removes the current thread's tap.
pub fn remove() {
    TAP.with(|t| *t.borrow_mut() = None);
}

/// Called by the loop at a control instant: the tap's answer, [`Flow::Continue`] without one.
pub(super) fn at_instant(state: &JointState, at: ControlInstant) -> Flow {
    TAP.with(|t| match t.borrow_mut().as_mut() {
        Some(tap) => tap(state, at),
        None => Flow::Continue,
    })
}
