//! Profiling aid: the whole 20 s passive cable-leg scenario with its `.rrd` written to the
//! temporary folder, as `rehabsim run` does. Run under
//! `valgrind --tool=callgrind --separate-threads=yes ./target/release/examples/profile_record`;
//! the instructions beyond `profile_cosim`'s (scaled to 20 s) are the recording's.

use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenario =
        rehabsim::scenario::Scenario::load(Path::new("scenarios/cable_leg_passive.toml"), &[])?;
    let rrd = std::env::temp_dir().join(format!("rehabsim-profile-{}.rrd", std::process::id()));
    rehabsim::cli::run_and_record(&scenario, Some(&rrd), false)?;
    std::fs::remove_file(&rrd)?;
    Ok(())
}
