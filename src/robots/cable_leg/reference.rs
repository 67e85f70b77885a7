//! The passive reference of an active-assistive run (Appendix B): τ_d(k) = B f of every control
//! step of the same scenario run in passive mode.
//!
//! It is streamed from the passive run going on another thread, one control step at a time, so
//! that the two runs overlap on two cores (the patient at step k needs τ_d(k) and τ_d(k − 1)
//! only). The passive run reads nothing of `[exercise]`, so the runs of a sweep or comparison that
//! differ only there share one: each reference simulated in full is kept (the last [`KEPT`]),
//! keyed by the rest of the scenario and the model, and a later run with the same key replays it
//! (bit-identical: the passive run is deterministic in its key). A reference whose run stopped
//! early is not kept, and the active-assistive run that needed it stops too, saying why.

use super::config::ExerciseSection;
use super::Setup;
use crate::cosim::memo::Memo;
use crate::error::{Error, Result};
use std::sync::mpsc::{Receiver, Sender};
use std::sync::Arc;

/// How many references are kept (about 32 kB each for a 20 s run at T = 10 ms).
pub const KEPT: usize = 16;

static KNOWN: Memo<[[f64; 2]]> = Memo::new(KEPT);

/// How many references are kept now.
pub fn kept() -> usize {
    KNOWN.len()
}

/// Forgets every reference, so that the next active-assistive run simulates its own (as a run
/// in a fresh process does; the benchmarks measure that).
pub fn forget() {
    KNOWN.clear();
}

/// One message of a streamed reference.
#[derive(Clone, Debug, PartialEq)]
pub enum Feed {
    /// τ_d of the next control step, N·m.
    Value([f64; 2]),
    /// The passive run stopped early, for this reason.
    Stopped(String),
}

/// τ_d(k), the passive run's cable torques per control step: recorded, or streamed from a run
/// going on at the same time.
pub struct Reference {
    known: Vec<[f64; 2]>,
    feed: Option<Receiver<Feed>>,
    ended: Option<String>,
}

impl Reference {
    /// A recorded reference.
    pub fn recorded(values: Arc<[[f64; 2]]>) -> Self {
        Self {
            known: values.to_vec(),
            feed: None,
            ended: None,
        }
    }

    /// A reference arriving over `feed`, one control step at a time.
    pub fn streamed(feed: Receiver<Feed>) -> Self {
        Self {
            known: Vec::new(),
            feed: Some(feed),
            ended: None,
        }
    }

    /// τ_d(i), or why the reference has none.
    pub fn at(&mut self, i: usize) -> std::result::Result<[f64; 2], String> {
        while self.known.len() <= i && self.ended.is_none() {
            match self.feed.as_ref().map(|f| f.recv()) {
                Some(Ok(Feed::Value(v))) => self.known.push(v),
                Some(Ok(Feed::Stopped(why))) => self.ended = Some(why),
                _ => {
                    self.ended = Some(format!(
                        "the passive reference ended after {} control steps",
                        self.known.len()
                    ))
                }
            }
        }
        match self.known.get(i) {
            Some(v) => Ok(*v),
            None => Err(self.ended.clone().unwrap_or_else(|| {
                format!(
                    "the passive reference ended after {} control steps",
                    self.known.len()
                )
            })),
        }
    }
}

/// What the passive reference run depends on: every setting but `[exercise]` (the patient's
/// body, `[patient]`, is the same in both runs), and the model.
fn key(setup: &Setup) -> String {
    let mut file = setup.file.clone();
    file.exercise = ExerciseSection::default();
    format!("{file:?}\n{:?}", setup.model)
}

/// Runs `main` with the passive reference of `setup`'s scenario: replayed if this process has
/// simulated it already, otherwise streamed from the passive run going on another thread.
pub(super) fn with_reference<T>(
    setup: &Setup,
    main: impl FnOnce(Reference) -> Result<T>,
) -> Result<T> {
    let key = key(setup);
    if let Some(known) = KNOWN.get(&key) {
        return main(Reference::recorded(known));
    }
    std::thread::scope(|scope| {
        let (tx, rx) = std::sync::mpsc::channel();
        let passive = scope.spawn(move || -> Result<(Option<String>, Vec<[f64; 2]>)> {
            let tx: Sender<Feed> = tx;
            let mut fed = Vec::with_capacity(setup.schedule.control_steps() as usize);
            let mut feed = |v: [f64; 2]| {
                fed.push(v);
                // A closed receiver means the main run stopped; it reports why.
                let _ = tx.send(Feed::Value(v));
            };
            let out = setup.simulate_passive(Some(&mut feed));
            let incomplete = match &out {
                Ok(o) => o.incomplete.clone(),
                Err(e) => Some(e.to_string()),
            };
            if let Some(why) = &incomplete {
                let _ = tx.send(Feed::Stopped(format!(
                    "the passive reference run stopped early: {why}"
                )));
            }
            out.map(|_| (incomplete, fed))
        });
        let out = main(Reference::streamed(rx));
        match passive.join() {
            Ok(Ok((None, fed))) => {
                KNOWN.put(key, fed.into());
                out
            }
            // An incomplete reference is not kept; the main run has stopped on it.
            Ok(Ok((Some(_), _))) => out,
            Ok(Err(e)) => out.and(Err(e)),
            Err(_) => Err(Error::Simulation(
                "the passive reference run panicked".into(),
            )),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_streamed_reference_that_stopped_says_why_at_the_step_it_lacks() {
        let (tx, rx) = std::sync::mpsc::channel();
        for k in 0..3 {
            let _ = tx.send(Feed::Value([k as f64, 0.0]));
        }
        let _ = tx.send(Feed::Stopped("diverged at t = 0.03 s".into()));
        let mut r = Reference::streamed(rx);
        assert_eq!(r.at(2), Ok([2.0, 0.0]));
        assert_eq!(r.at(3), Err("diverged at t = 0.03 s".to_string()));
        // A feed that just ends (its run gone) is an error too, never the last value held.
        let (tx, rx) = std::sync::mpsc::channel();
        let _ = tx.send(Feed::Value([1.0, 1.0]));
        drop(tx);
        let mut r = Reference::streamed(rx);
        assert_eq!(r.at(0), Ok([1.0, 1.0]));
        let e = r.at(1).err().unwrap_or_default();
        assert!(e.contains("ended after 1 control steps"), "{e}");
    }
}
