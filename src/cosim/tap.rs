//! An observer of the loop on the thread that runs it: at every control instant, before the
//! sensors are read, [`crate::cosim::run`] hands the engine's joint state to the closure
//! [`install`]ed on its thread, which may ask the loop to stop there.
//!
//! The FMU (`crate::fmi`) runs a robot's loop in a coroutine of its own per instance, on the
//! host's thread, and installs its tap there: it reads the truth the importing tool may log
//! (every joint's coordinate and rate), paces the loop by the host's `doStep` when the robot's
//! controller runs inside, and stops a run the host terminated. A thread without a tap (every
//! other run) pays one thread-local look-up per control instant, and its results do not depend
//! on this module.
//!
//! Several instances may share the host's thread, so a tap is never left in the thread-local
//! slot while its loop is suspended: [`at_instant`] takes it out for the call (a tap that
//! suspends its coroutine does so from inside the call), and a loop suspended elsewhere does
//! so inside [`without`].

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

/// Runs `f` with the current thread's tap taken out of its slot, and puts it back after (the
/// FMU suspends its coroutine inside this, so that another instance's loop on the same thread
/// finds no tap but its own).
pub fn without<R>(f: impl FnOnce() -> R) -> R {
    let tap = TAP.with(|t| t.borrow_mut().take());
    let r = f();
    if tap.is_some() {
        TAP.with(|t| *t.borrow_mut() = tap);
    }
    r
}

/// Called by the loop at a control instant: the tap's answer, [`Flow::Continue`] without one.
/// The tap is out of its slot while it runs.
pub(super) fn at_instant(state: &JointState, at: ControlInstant) -> Flow {
    let Some(mut tap) = TAP.with(|t| t.borrow_mut().take()) else {
        return Flow::Continue;
    };
    let flow = tap(state, at);
    TAP.with(|t| *t.borrow_mut() = Some(tap));
    flow
}
