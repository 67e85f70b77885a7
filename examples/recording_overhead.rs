//! What the `.rrd` recording adds to a run, measured in pairs: a scenario (default the bundled
//! passive cable leg, 20 s) is run `N` times (default 15) with its recording written to the
//! temporary folder, each run followed by the same scenario without one, so that the slow spells
//! of a shared machine fall on both alike. Prints the minimum and the median wall time of each
//! and their ratio:
//!
//! `cargo run --release --example recording_overhead [N] [SCENARIO]`

use std::path::Path;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let pairs: usize = match std::env::args().nth(1) {
        Some(n) => n.parse()?,
        None => 15,
    };
    let file = std::env::args()
        .nth(2)
        .unwrap_or_else(|| "scenarios/cable_leg_passive.toml".into());
    let scenario = rehabsim::scenario::Scenario::load(Path::new(&file), &[])?;
    let rrd = std::env::temp_dir().join(format!("rehabsim-overhead-{}.rrd", std::process::id()));
    let prepared = rehabsim::robots::prepare(&scenario)?;
    let (mut with, mut without) = (Vec::new(), Vec::new());
    for _ in 0..pairs.max(1) {
        // As in a fresh process: nothing kept from the previous run.
        rehabsim::robots::forget_kept();
        let t = Instant::now();
        rehabsim::cli::run_and_record(&scenario, Some(&rrd), false)?;
        with.push(t.elapsed().as_secs_f64() * 1e3);
        rehabsim::robots::forget_kept();
        let t = Instant::now();
        prepared.simulate(false)?;
        without.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let size = std::fs::metadata(&rrd)?.len();
    std::fs::remove_file(&rrd)?;
    let summary = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (v[0], v[v.len() / 2])
    };
    let (w_min, w_med) = summary(&mut with);
    let (o_min, o_med) = summary(&mut without);
    println!(
        "{} pairs, {file} ({} s simulated)",
        with.len(),
        scenario.meta.duration_s
    );
    println!(
        "with the .rrd ({:.2} MB): min {w_min:.1} ms, median {w_med:.1} ms",
        size as f64 / 1e6
    );
    println!("without:              min {o_min:.1} ms, median {o_med:.1} ms");
    println!(
        "recording adds {:+.1} % (minima), {:+.1} % (medians)",
        100.0 * (w_min / o_min - 1.0),
        100.0 * (w_med / o_med - 1.0)
    );
    Ok(())
}
