//! Profiling aid: the passive cable-leg scenario for 5 s (5000 physics steps) with its
//! controller, sensors and body torques, no recording. Run under
//! `valgrind --tool=callgrind ./target/release/examples/profile_cosim`; the instructions beyond
//! `profile_bare_step`'s are the co-simulation's overhead.

use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenario = rehabsim::scenario::Scenario::load(
        Path::new("scenarios/cable_leg_passive.toml"),
        &["scenario.duration_s=5".into()],
    )?;
    rehabsim::robots::prepare(&scenario)?.simulate(false)?;
    Ok(())
}
