//! Profiling aid: a cable-leg scenario (default the passive one; give another file as the
//! argument) for 5 s (5000 physics steps) with its controller, sensors, body torques and patient
//! model, no recording. Run under
//! `valgrind --tool=callgrind ./target/release/examples/profile_cosim`; the instructions beyond
//! `profile_bare_step`'s are the co-simulation's overhead. For an active-assistive scenario add
//! `--separate-threads=yes`: its passive reference runs on a second thread.

use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let file = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "scenarios/cable_leg_passive.toml".into());
    let scenario =
        rehabsim::scenario::Scenario::load(Path::new(&file), &["scenario.duration_s=5".into()])?;
    rehabsim::robots::prepare(&scenario)?.simulate(false)?;
    Ok(())
}
