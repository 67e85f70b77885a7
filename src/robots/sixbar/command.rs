//! `rehabsim synth-sixbar`: the synthesis from the command line, its URDF and its report;
//! with `--bilateral-out`, also the bilateral trainer's URDF of the design (two copies of the
//! linkage on one crank), and with `--from`, that URDF of an existing design without a search.

use super::gait::Gait;
use super::synthesis::{synthesise, Case, Constraints, Effort, Synthesis};
use super::urdf;
use crate::error::{Error, Result};
use crate::record::AtomicFile;
use std::path::PathBuf;

/// Arguments of `synth-sixbar`.
#[derive(Debug, clap::Args)]
pub struct SynthArgs {
    /// The URDF to write.
    #[arg(long, default_value = "urdf/sixbar.urdf")]
    pub out: PathBuf,
    /// The JSON report to write (design, errors, transmission angles, margins, every case).
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Seed of the search: the same seed gives the same design.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Seeded starts per case (crank direction × branch of C × branch of H: 8 cases).
    #[arg(long, default_value_t = 8)]
    pub restarts: usize,
    /// CMA-ES generations per start.
    #[arg(long, default_value_t = 1000)]
    pub generations: u64,
    /// Gait CSV with the columns gait_pct, thigh_global_est_deg, knee_flex_mean_deg
    /// (default: the bundled normative gait, assets/gait_normative_cgm23.csv).
    #[arg(long)]
    pub gait: Option<PathBuf>,
    /// Largest distance of the crank pivot A from the hip G (m).
    #[arg(long, default_value_t = 0.25)]
    pub max_crank_pivot_m: f64,
    /// Largest distance of the rocker pivot B from the hip (m).
    #[arg(long, default_value_t = 0.6)]
    pub max_rocker_pivot_m: f64,
    /// The transmission angles' band, `MIN,MAX` (deg).
    #[arg(long, default_value = "30,150", value_name = "MIN,MAX")]
    pub transmission_deg: String,
    /// The stature of the subject the device is built for (m): its thigh link is the subject's
    /// thigh (0.245 H, within 0.5 mm, so that the knees align) and its ankle the subject's shank
    /// length from the knee (0.246 H), Winter's proportions.
    #[arg(long, default_value_t = 1.75)]
    pub subject_height_m: f64,
    /// Also write the bilateral trainer's URDF of the design here (the paper's Fig. 1a: two
    /// copies of the linkage on one crank, the left `--left-phase-pct` of the cycle behind).
    #[arg(long)]
    pub bilateral_out: Option<PathBuf>,
    /// How far the bilateral trainer's left leg lags the right, % of the gait cycle (the
    /// paper's half a cycle: 50).
    #[arg(long, default_value_t = 50.0)]
    pub left_phase_pct: f64,
    /// No search: the design of this one-leg six-bar URDF (as `--out` writes), for
    /// `--bilateral-out` (which it needs; nothing else is written).
    #[arg(long)]
    pub from: Option<PathBuf>,
}

/// An error of the command line's flags.
fn flag_error(message: String) -> Error {
    Error::Scenario {
        file: "synth-sixbar".into(),
        message,
    }
}

/// The bilateral URDF of design `d` (`--left-phase-pct` apart), `what` says what made it.
fn bilateral_text(args: &SynthArgs, d: &super::geometry::Design, what: &str) -> Result<String> {
    let pct = args.left_phase_pct;
    if !(0.0..100.0).contains(&pct) {
        return Err(flag_error(format!(
            "--left-phase-pct {pct} must be a phase lag in [0, 100) % of the gait cycle"
        )));
    }
    let comment = format!(
        "Written by `rehabsim synth-sixbar` (bilateral-out): the bilateral trainer of {what}, two copies of the linkage on one crank, the left leg {pct} % of the gait cycle behind the right"
    );
    urdf::write_bilateral(d, pct / 100.0, &comment).ok_or_else(|| {
        Error::Simulation(format!(
            "the design ({what}) does not assemble at the bilateral URDF's zero"
        ))
    })
}

/// `--from`: the bilateral URDF of an existing design, no search.
fn from_urdf(args: &SynthArgs, from: &std::path::Path) -> Result<()> {
    let Some(path) = &args.bilateral_out else {
        return Err(flag_error(
            "--from writes the bilateral trainer's URDF of the design: it needs --bilateral-out"
                .into(),
        ));
    };
    let out = AtomicFile::new(path)?;
    let model = crate::model::urdf::load_file(from)?;
    let linkage = super::model::Linkage::from_model(&model, 9.81)?;
    let text = bilateral_text(args, &linkage.design, &from.display().to_string())?;
    out.write_all(text.as_bytes())?;
    eprintln!("wrote {}", path.display());
    Ok(())
}

/// Runs the synthesis and writes its outputs (each complete or not at all).
pub fn synth(args: &SynthArgs) -> Result<()> {
    if let Some(from) = &args.from {
        return from_urdf(args, from);
    }
    let gait = match &args.gait {
        None => Gait::normative()?,
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|source| Error::Read {
                path: p.clone(),
                source,
            })?;
            Gait::parse(&text, &p.display().to_string())?
        }
    };
    let band: Vec<f64> = args
        .transmission_deg
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .ok()
        .filter(|v: &Vec<f64>| v.len() == 2)
        .ok_or_else(|| Error::Scenario {
            file: "synth-sixbar".into(),
            message: format!(
                "--transmission-deg: '{}' must be MIN,MAX in degrees",
                args.transmission_deg
            ),
        })?;
    let constraints = Constraints {
        max_crank_pivot_from_hip_m: args.max_crank_pivot_m,
        max_rocker_pivot_from_hip_m: args.max_rocker_pivot_m,
        transmission_min_rad: band[0].to_radians(),
        transmission_max_rad: band[1].to_radians(),
        ..Constraints::for_subject(args.subject_height_m)
    };
    let (lo, hi) = crate::human::anthropometry::HEIGHT_RANGE_M;
    if !(lo..=hi).contains(&args.subject_height_m) {
        return Err(Error::Scenario {
            file: "synth-sixbar".into(),
            message: format!(
                "--subject-height-m {} is outside the adult range [{lo}, {hi}] m",
                args.subject_height_m
            ),
        });
    }
    constraints.check()?;
    // Fail on an unwritable output before the search, not after it.
    let out = AtomicFile::new(&args.out)?;
    let report = args
        .report
        .as_ref()
        .map(|p| AtomicFile::new(p))
        .transpose()?;
    let bilateral = args
        .bilateral_out
        .as_ref()
        .map(|p| AtomicFile::new(p))
        .transpose()?;
    let effort = Effort {
        seed: args.seed,
        restarts: args.restarts,
        generations: args.generations,
    };
    let start = std::time::Instant::now();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let total = Case::all().len() * args.restarts;
    let s = synthesise(&gait, &constraints, &effort, &|line| {
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        eprintln!("[{n}/{total}] {line}");
    })?;
    let w = &s.cases[s.winner];
    let e = &w.evaluation;
    println!("{}", summary(&s));
    if !e.feasible {
        return Err(Error::Simulation(format!(
            "no case found a design that meets the constraints (best: {}, {} unassembled crank angles, transmission {:.1} deg outside its band)",
            w.case.label(),
            e.unassembled,
            e.transmission_violation_deg
        )));
    }
    let comment = format!(
        "Written by `rehabsim synth-sixbar` (seed {}, {} starts per case, {} generations): case {}, thigh RMS {:.2} deg / max {:.2}, knee RMS {:.2} / max {:.2}",
        args.seed, args.restarts, args.generations, w.case.label(), e.thigh_rms_err_deg, e.thigh_max_err_deg, e.knee_rms_err_deg, e.knee_max_err_deg
    );
    let text = urdf::write(&w.design, &comment).ok_or_else(|| {
        Error::Simulation(format!(
            "the winning design ({}) does not assemble at heel strike",
            w.case.label()
        ))
    })?;
    out.write_all(text.as_bytes())?;
    if let Some(b) = bilateral {
        let what = format!(
            "the synthesis' case {} (seed {})",
            w.case.label(),
            args.seed
        );
        b.write_all(bilateral_text(args, &w.design, &what)?.as_bytes())?;
    }
    if let Some(r) = report {
        let json = serde_json::json!({
            "seed": args.seed,
            "effort": effort,
            "constraints": constraints,
            "search_space": super::synthesis::search_space(&constraints)
                .into_iter()
                .map(|(name, lo, hi)| serde_json::json!({ "parameter": name, "lower": lo, "upper": hi }))
                .collect::<Vec<_>>(),
            "winner": w.case.label(),
            "design": w.design,
            "evaluation": w.evaluation,
            "margins": super::synthesis::margins(w, &constraints),
            "cases": s.cases,
            "elapsed_s": start.elapsed().as_secs_f64(),
        });
        r.write_all(
            serde_json::to_string_pretty(&json)
                .map_err(|e| Error::Simulation(e.to_string()))?
                .as_bytes(),
        )?;
    }
    eprintln!(
        "wrote {} in {:.1} s",
        args.out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// A table of every case's best, the winner marked.
pub fn summary(s: &Synthesis) -> String {
    let mut t = String::from("| case | feasible | thigh RMS (deg) | thigh max (deg) | knee RMS (deg) | knee max (deg) | transmission C (deg) | transmission H (deg) | cost |\n|---|---|---|---|---|---|---|---|---|\n");
    for (i, c) in s.cases.iter().enumerate() {
        let e = &c.evaluation;
        t += &format!(
            "| {}{} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.0}–{:.0} | {:.0}–{:.0} | {:.3} |\n",
            c.case.label(),
            if i == s.winner { " (winner)" } else { "" },
            if e.feasible { "yes" } else { "no" },
            e.thigh_rms_err_deg,
            e.thigh_max_err_deg,
            e.knee_rms_err_deg,
            e.knee_max_err_deg,
            e.transmission_c_deg.0,
            e.transmission_c_deg.1,
            e.transmission_h_deg.0,
            e.transmission_h_deg.1,
            c.cost
        );
    }
    t
}
