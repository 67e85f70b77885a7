//! The accuracy/cost frontier of the physics settings (`benches/frontier.sh` runs it):
//! reads `INSTR_CSV` (robot, substeps, sweeps, instructions per physics step, from callgrind),
//! measures each setting's accuracy through the library, and writes `OUT/frontier.csv` and a
//! PNG per robot (accuracy against instructions per step, the bundled setting marked).
//!
//! - cable leg: the free swing's largest knee error against the RK4 model
//!   (`validate_cable_leg_free_swing.toml`), deg; the target is 0.06 deg;
//! - six-bar with a leg, and the bilateral six-bar: the largest loop gap of the 20 s passive run
//!   (`sixbar_passive.toml`, `sixbar_bilateral_passive.toml`), mm; the target is 0.05 mm.
//!
//! `cargo run --release --example frontier -- INSTR_CSV OUT`

use rehabsim::scenario::Scenario;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One setting of one robot, and what it costs and gives.
struct Point {
    robot: String,
    substeps: usize,
    sweeps: usize,
    instructions: f64,
}

fn scenario(file: &str, p: &Point) -> Result<Scenario, String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(file);
    let set = vec![
        format!("physics.solver_iterations={}", p.substeps),
        format!("physics.pgs_iterations={}", p.sweeps),
    ];
    Scenario::load(&path, &set).map_err(|e| e.to_string())
}

/// The setting's accuracy figure and the bundled setting's (substeps, sweeps).
fn accuracy(p: &Point) -> Result<f64, String> {
    match p.robot.as_str() {
        "cable_leg" => {
            let s = scenario("validate_cable_leg_free_swing.toml", p)?;
            let (report, _) = rehabsim::robots::validate(&s).map_err(|e| e.to_string())?;
            Ok(report.max_abs_diff.iter().copied().fold(0.0, f64::max))
        }
        "sixbar" | "sixbar_bilateral" => {
            let file = format!("{}_passive.toml", p.robot);
            let s = scenario(&file, p)?;
            let out = rehabsim::robots::simulate(&s, false).map_err(|e| e.to_string())?;
            out.metrics
                .get("max_loop_gap_mm")
                .ok_or_else(|| "no max_loop_gap_mm".to_string())
        }
        r => Err(format!("unknown robot '{r}' in the instructions file")),
    }
}

fn bundled(robot: &str) -> Result<(usize, usize), String> {
    let file = match robot {
        "cable_leg" => "cable_leg_passive.toml",
        "sixbar" => "sixbar_passive.toml",
        _ => "sixbar_bilateral_passive.toml",
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(file);
    let text = std::fs::read_to_string(&path).map_err(|e| e.to_string())?;
    let v: toml::Value = toml::from_str(&text).map_err(|e| e.to_string())?;
    // The file's [physics] with the section's own defaults for what it leaves out.
    let p: rehabsim::scenario::PhysicsSection = match v.get("physics") {
        Some(t) => t.clone().try_into().map_err(|e| format!("{file}: {e}"))?,
        None => Default::default(),
    };
    Ok((p.solver_iterations, p.pgs_iterations))
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [input, out] = args.as_slice() else {
        return Err("usage: frontier INSTR_CSV OUT_DIR".into());
    };
    let text = std::fs::read_to_string(input).map_err(|e| format!("{input}: {e}"))?;
    let mut points = Vec::new();
    for (n, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let bad = || {
            format!(
                "{input}:{}: expected robot,substeps,sweeps,instructions",
                n + 1
            )
        };
        let [robot, n_sub, n_sw, instr] = f.as_slice() else {
            return Err(bad());
        };
        points.push(Point {
            robot: robot.to_string(),
            substeps: n_sub.parse().map_err(|_| bad())?,
            sweeps: n_sw.parse().map_err(|_| bad())?,
            instructions: instr.parse().map_err(|_| bad())?,
        });
    }
    let out = PathBuf::from(out);
    std::fs::create_dir_all(&out).map_err(|e| e.to_string())?;
    let mut csv = String::from("robot,substeps,sweeps,instructions_per_step,accuracy,bundled\n");
    let mut by_robot: BTreeMap<String, Vec<(usize, usize, f64, f64)>> = BTreeMap::new();
    for p in &points {
        let a = accuracy(p)?;
        let b = bundled(&p.robot)? == (p.substeps, p.sweeps);
        eprintln!(
            "{} {} x {}: {:.1}k instructions, {a:.4}",
            p.robot,
            p.substeps,
            p.sweeps,
            p.instructions / 1e3
        );
        csv += &format!(
            "{},{},{},{:.0},{a:.6},{}\n",
            p.robot, p.substeps, p.sweeps, p.instructions, b as u8
        );
        by_robot.entry(p.robot.clone()).or_default().push((
            p.substeps,
            p.sweeps,
            p.instructions / 1e3,
            a,
        ));
    }
    std::fs::write(out.join("frontier.csv"), csv).map_err(|e| e.to_string())?;
    for (robot, pts) in &by_robot {
        let (title, y, target) = match robot.as_str() {
            "cable_leg" => (
                "Cable leg: free swing against RK4, by substeps (1 sweep)",
                "largest joint error (deg)",
                0.06,
            ),
            "sixbar" => (
                "Six-bar with a leg: loop gap, by substeps and sweeps",
                "largest loop gap, 20 s passive run (mm)",
                0.05,
            ),
            _ => (
                "Bilateral six-bar: loop gap, by substeps and sweeps",
                "largest loop gap, 20 s passive run (mm)",
                0.05,
            ),
        };
        // One sweep per substep as the substeps vary, then each number of substeps as its
        // sweeps vary (where there are two settings of it), ordered by cost; the target flat.
        let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        let sorted = |mut v: Vec<(f64, f64)>| {
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            v
        };
        let one: Vec<(f64, f64)> = pts
            .iter()
            .filter(|p| p.1 == 1)
            .map(|p| (p.2, p.3))
            .collect();
        if one.len() > 1 {
            series.push(("1 sweep per substep, substeps vary".into(), sorted(one)));
        }
        let mut by_n: BTreeMap<usize, Vec<(f64, f64)>> = BTreeMap::new();
        for &(n, _, x, a) in pts {
            by_n.entry(n).or_default().push((x, a));
        }
        for (n, v) in by_n {
            if v.len() > 1 && pts.iter().any(|p| p.0 == n && p.1 > 1) {
                series.push((format!("{n} substeps, sweeps vary"), sorted(v)));
            }
        }
        let (x0, x1) = rehabsim::plot::bounds(pts.iter().map(|p| p.2));
        series.push((format!("target {target}"), vec![(x0, target), (x1, target)]));
        let (bs, bw) = bundled(robot)?;
        let marks: Vec<(String, f64)> = pts
            .iter()
            .filter(|p| (p.0, p.1) == (bs, bw))
            .map(|p| (format!("bundled: {bs} x {bw}"), p.2))
            .collect();
        rehabsim::plot::xy_curves(
            &out.join(format!("frontier_{robot}.png")),
            title,
            ("instructions per physics step (thousands, callgrind)", y),
            &series,
            false,
            &marks,
        )
        .map_err(|e| e.to_string())?;
    }
    eprintln!("wrote {}", out.display());
    Ok(())
}
