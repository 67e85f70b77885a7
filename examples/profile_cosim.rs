//! Profiling aid: a scenario (default the cable leg's passive one; give another file as the
//! first argument) for 5 s with its controller, sensors, loads and patient model, no recording;
//! further arguments are `key=value` overrides (`scenario.duration_s=2`, `physics.dt_s=...`).
//! Run under `valgrind --tool=callgrind ./target/release/examples/profile_cosim`; the
//! instructions beyond `profile_bare_step`'s are the co-simulation's overhead, and
//! `benches/step_instructions.sh` divides `World::step`'s by its calls. For an
//! active-assistive scenario add `--separate-threads=yes`: its passive reference runs on a
//! second thread.

use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let file = args
        .next()
        .unwrap_or_else(|| "scenarios/cable_leg_passive.toml".into());
    let mut overrides = vec!["scenario.duration_s=5".to_string()];
    overrides.extend(args);
    let scenario = rehabsim::scenario::Scenario::load(Path::new(&file), &overrides)?;
    rehabsim::robots::prepare(&scenario)?.simulate(false)?;
    Ok(())
}
