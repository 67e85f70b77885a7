//! `rehabsim train-estimator`: the human-torque estimator h (Eqs. 10–12) trained on data the
//! simulation generates, as the paper trained it on its recordings.
//!
//! 1. **Data.** A data-collection scenario (the robot at constant speed with a subject
//!    strapped in, as the paper recorded its eight participants passive and walking) is run
//!    for every subject × effort × crank speed of the training file, each with its own seed
//!    for the load cells' noise. Every `metrics.sample_period_s` (the paper's 100 Hz) a row
//!    holds what the controller saw (F_sh, F_th, the crank encoder's angle in the cycle, the
//!    controller's crank speed) and Eq. 12's target τ_motor − τ_r: the applied motor torque
//!    less the torque the empty robot needs at that crank state (part 1's model, which the
//!    validation holds to the engine). The first `skip_s` (the ramp from rest) are left out.
//! 2. **Split.** The rows are shuffled (seeded) and split 60/20/20 into training, validation
//!    and test sets, as the paper split its shuffled samples.
//! 3. **Training.** 4 → 32 → 1 ReLU, Adam (learning rate 1e-3), L2 on the weights, mini-batches,
//!    inputs and target standardised on the training set. The validation loss is evaluated
//!    every epoch; training stops when it has not improved for `patience` epochs, and the
//!    weights of its best epoch are kept. The test set is evaluated once, at the end.
//! 4. **Beyond the paper.** The simulation knows the true human torque (the braces' virtual
//!    work at the crank), so the test set's RMS error against the truth is reported too, and
//!    both again on a held-out subject (a mass and height no training subject has).
//!
//! A collection scenario on the bilateral trainer (`[bilateral]`) gives rows of both legs'
//! load cells and the crank's target (both legs' torque at the one motor): the network trained
//! on them is the crank estimator, 6 → hidden → 1 ([`super::estimator::BILATERAL_INPUTS`]).

use super::config::TrainingFile;
pub use super::config::{Subject, TrainingSection};
use super::estimator::input_names;
use super::run::TrainingRow;
use crate::error::{Error, Result};
use crate::nn::{Adam, Mlp};
use crate::record::AtomicFile;
use crate::scenario::Scenario;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Run seeds a training seed spans: run `i` of the grid (in its fixed order) of training seed
/// `s` has the scenario seed `s · RUN_SEEDS + i`, so that two training seeds' runs draw
/// different noise (grids of up to this many runs).
pub const RUN_SEEDS: u64 = 1000;

/// Added to the training seed for the held-out subject's runs (a prime, away from the
/// training seeds a file would use): their noise is none of the training runs'.
pub const HELD_OUT_SEED_OFFSET: u64 = 7919;

/// The shuffled rows' split, in tenths: training and validation (the test set is the rest),
/// as the paper's 60/20/20.
pub const SPLIT_TENTHS: (usize, usize) = (6, 2);

/// The paper's training MSE ("approximately 0.0835 Nm²", with its Fig. 4), N·m²: drawn and
/// reported beside ours.
pub const PAPER_TRAINING_MSE_NM2: f64 = 0.0835;

/// Arguments of `train-estimator`.
#[derive(Debug, clap::Args)]
pub struct TrainArgs {
    /// The training file (`[training]`).
    pub file: PathBuf,
    /// The weights file to write; its training report goes beside it (`*_training.json`).
    #[arg(long, default_value = "assets/sixbar_estimator.json")]
    pub out: PathBuf,
    /// No progress lines.
    #[arg(long)]
    pub quiet: bool,
}

/// What the training did (the report beside the weights).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Report {
    /// Rows in all, and in each set.
    pub rows: [usize; 4],
    /// Epochs run, and the best one's (1-based).
    pub epochs: [usize; 2],
    /// Training, validation and test MSE at the best epoch, N·m² (on Eq. 12's target).
    pub mse_nm2: [f64; 3],
    /// Test-set RMS error against the true human torque, N·m.
    pub test_rms_err_vs_truth_nm: f64,
    /// The held-out subject's MSE on Eq. 12's target (N·m²) and RMS error against the truth
    /// (N·m).
    pub held_out: (Subject, f64, f64),
    /// The validation MSE after every epoch, N·m².
    pub validation_curve_nm2: Vec<f64>,
    /// The training MSE after every epoch, N·m².
    pub training_curve_nm2: Vec<f64>,
}

fn check(file: &str, t: &TrainingSection) -> Result<()> {
    let bad = |k: &str, m: &str| {
        Err(Error::Scenario {
            file: file.into(),
            message: format!("training.{k}: {m}"),
        })
    };
    if t.subjects.is_empty() || t.efforts.is_empty() || t.speeds_radps.is_empty() {
        return bad(
            "subjects",
            "subjects, efforts and speeds_radps each need at least one value",
        );
    }
    if t.efforts.iter().any(|e| !(0.0..=1.0).contains(e)) {
        return bad("efforts", "every effort must be in [0, 1]");
    }
    if t.speeds_radps.iter().any(|w| !(*w > 0.0 && *w < 50.0)) {
        return bad("speeds_radps", "every crank speed must be in (0, 50) rad/s");
    }
    if t.subjects.contains(&t.held_out) {
        return bad(
            "held_out",
            "the held-out subject must not be one of the training subjects",
        );
    }
    if !(t.duration_s > t.skip_s && t.skip_s >= 0.0) {
        return bad("duration_s", "duration_s must exceed skip_s >= 0");
    }
    if t.hidden == 0 || t.batch_size == 0 || t.max_epochs == 0 {
        return bad(
            "hidden",
            "hidden, batch_size and max_epochs must be positive",
        );
    }
    if !(t.learning_rate > 0.0 && t.l2 >= 0.0) {
        return bad(
            "learning_rate",
            "learning_rate must be positive and l2 non-negative",
        );
    }
    Ok(())
}

/// Runs the collection scenario for every subject × effort × speed (in parallel, in a fixed
/// order); the rows after `skip_s`.
pub fn generate(
    path: &Path,
    t: &TrainingSection,
    subjects: &[Subject],
    seed: u64,
) -> Result<Vec<TrainingRow>> {
    let mut jobs = vec![];
    for s in subjects {
        for &e in &t.efforts {
            for &w in &t.speeds_radps {
                jobs.push((*s, e, w));
            }
        }
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let scenario_path = dir.join(&t.scenario);
    let runs: Vec<Result<Vec<TrainingRow>>> = jobs
        .par_iter()
        .enumerate()
        .map(|(i, (s, e, w))| {
            let overrides = vec![
                format!("subject.mass_kg={}", s.mass_kg),
                format!("subject.height_m={}", s.height_m),
                format!("human.effort={e}"),
                format!("controller.speed_radps={w}"),
                format!("scenario.duration_s={}", t.duration_s),
                format!(
                    "scenario.seed={}",
                    seed.wrapping_mul(RUN_SEEDS).wrapping_add(i as u64)
                ),
                "record.enabled=false".to_string(),
            ];
            let sc = Scenario::load(&scenario_path, &overrides)?;
            let setup = super::Setup::new(&sc)?;
            let (_, rows) = setup.collect()?;
            let per_s = 1.0 / setup.file.metrics.sample_period_s;
            Ok(rows
                .into_iter()
                .skip((t.skip_s * per_s).round() as usize)
                .collect())
        })
        .collect();
    let mut out = vec![];
    for r in runs {
        out.extend(r?);
    }
    Ok(out)
}

fn mse(net: &Mlp, rows: &[&TrainingRow], truth: bool) -> f64 {
    rows.iter()
        .map(|r| {
            let y = if truth { r.truth_nm } else { r.target_nm };
            (net.predict(&r.inputs) - y).powi(2)
        })
        .sum::<f64>()
        / rows.len().max(1) as f64
}

fn mean_std(v: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = v.clone().count().max(1) as f64;
    let m = v.clone().sum::<f64>() / n;
    let s = (v.map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt();
    (m, if s > 0.0 { s } else { 1.0 })
}

/// The inputs of the network the collection scenario of `t` (relative to the training file
/// `path`) gives rows for: the one-leg trainer's, or the bilateral's crank estimator's.
pub fn inputs_of(path: &Path, t: &TrainingSection) -> Result<&'static [&'static str]> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let sc = Scenario::load(&dir.join(&t.scenario), &[])?;
    let setup = super::Setup::new(&sc)?;
    Ok(input_names(setup.left.is_some()))
}

/// Trains on `rows` (each with the network's `inputs.len()` inputs) as the module docs say;
/// `progress` receives each epoch's line.
pub fn train(
    rows: &[TrainingRow],
    t: &TrainingSection,
    inputs: &[&str],
    mut progress: impl FnMut(&str),
) -> (Mlp, Report) {
    let mut rng = ChaCha8Rng::seed_from_u64(t.seed);
    let mut order: Vec<usize> = (0..rows.len()).collect();
    order.shuffle(&mut rng);
    let (n_train, n_val) = (
        rows.len() * SPLIT_TENTHS.0 / 10,
        rows.len() * SPLIT_TENTHS.1 / 10,
    );
    let train_i = &order[..n_train];
    let val: Vec<&TrainingRow> = order[n_train..n_train + n_val]
        .iter()
        .map(|&i| &rows[i])
        .collect();
    let test: Vec<&TrainingRow> = order[n_train + n_val..].iter().map(|&i| &rows[i]).collect();
    let training: Vec<&TrainingRow> = train_i.iter().map(|&i| &rows[i]).collect();
    let mut net = Mlp::new(inputs.len(), t.hidden, t.seed);
    for k in 0..inputs.len() {
        (net.input_mean[k], net.input_std[k]) = mean_std(training.iter().map(|r| r.inputs[k]));
    }
    (net.output_mean, net.output_std) = mean_std(training.iter().map(|r| r.target_nm));
    let mut adam = Adam::new(net.params.len(), t.learning_rate);
    let (mut best, mut best_epoch, mut since) = (f64::INFINITY, 0, 0);
    let mut best_params = net.params.clone();
    let (mut vc, mut tc) = (vec![], vec![]);
    let mut batch_order: Vec<usize> = (0..training.len()).collect();
    for epoch in 1..=t.max_epochs {
        batch_order.shuffle(&mut rng);
        for chunk in batch_order.chunks(t.batch_size) {
            let batch: Vec<(Vec<f64>, f64)> = chunk
                .iter()
                .map(|&i| (training[i].inputs.clone(), training[i].target_nm))
                .collect();
            let (_, g) = net.loss_and_gradient(&batch, t.l2);
            adam.step(&mut net.params, &g);
        }
        let (tr, va) = (mse(&net, &training, false), mse(&net, &val, false));
        tc.push(tr);
        vc.push(va);
        progress(&format!(
            "epoch {epoch:4}: train MSE {tr:.4} N·m², validation MSE {va:.4} N·m²{}",
            if va < best { " (best)" } else { "" }
        ));
        if va < best {
            (best, best_epoch, since) = (va, epoch, 0);
            best_params.clone_from(&net.params);
        } else {
            since += 1;
            if since >= t.patience {
                break;
            }
        }
    }
    net.params = best_params;
    let report = Report {
        rows: [rows.len(), training.len(), val.len(), test.len()],
        epochs: [vc.len(), best_epoch],
        mse_nm2: [mse(&net, &training, false), best, mse(&net, &test, false)],
        test_rms_err_vs_truth_nm: mse(&net, &test, true).sqrt(),
        held_out: (t.held_out, f64::NAN, f64::NAN),
        validation_curve_nm2: vc,
        training_curve_nm2: tc,
    };
    (net, report)
}

/// `train-estimator`: generates the data, trains, evaluates on the held-out subject, writes
/// the weights and the report (each complete or not at all).
pub fn command(args: &TrainArgs) -> Result<()> {
    let file = args.file.display().to_string();
    let text = std::fs::read_to_string(&args.file).map_err(|source| Error::Read {
        path: args.file.clone(),
        source,
    })?;
    let t = toml::from_str::<TrainingFile>(&text)
        .map_err(|e| Error::Scenario {
            file: file.clone(),
            message: e.to_string().trim_end().to_string(),
        })?
        .training;
    check(&file, &t)?;
    let report_path = args.out.with_file_name(format!(
        "{}_training.json",
        args.out
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("estimator")
    ));
    let (out, report_out) = (AtomicFile::new(&args.out)?, AtomicFile::new(&report_path)?);
    let say = |m: &str| {
        if !args.quiet {
            eprintln!("{m}");
        }
    };
    let runs = t.subjects.len() * t.efforts.len() * t.speeds_radps.len();
    say(&format!(
        "train-estimator: simulating {runs} runs of {} s ({} subjects × {} efforts × {} speeds)…",
        t.duration_s,
        t.subjects.len(),
        t.efforts.len(),
        t.speeds_radps.len()
    ));
    let inputs = inputs_of(&args.file, &t)?;
    let rows = generate(&args.file, &t, &t.subjects, t.seed)?;
    say(&format!(
        "train-estimator: {} rows; training {}-{}-1 (Adam, lr {}, L2 {})",
        rows.len(),
        inputs.len(),
        t.hidden,
        t.learning_rate,
        t.l2
    ));
    let (net, mut report) = train(&rows, &t, inputs, |m| say(m));
    say("train-estimator: the held-out subject…");
    let held = generate(
        &args.file,
        &t,
        &[t.held_out],
        t.seed.wrapping_add(HELD_OUT_SEED_OFFSET),
    )?;
    let held: Vec<&TrainingRow> = held.iter().collect();
    report.held_out = (
        t.held_out,
        mse(&net, &held, false),
        mse(&net, &held, true).sqrt(),
    );
    let r = &report;
    say(&format!(
        "train-estimator: best epoch {} of {}; MSE train {:.4}, validation {:.4}, test {:.4} N·m² (paper: about {}); test RMS error against the true human torque {:.3} N·m; held-out subject ({} kg, {} m): MSE {:.4} N·m², RMS error against the truth {:.3} N·m",
        r.epochs[1], r.epochs[0], r.mse_nm2[0], r.mse_nm2[1], r.mse_nm2[2], PAPER_TRAINING_MSE_NM2, r.test_rms_err_vs_truth_nm,
        t.held_out.mass_kg, t.held_out.height_m, r.held_out.1, r.held_out.2
    ));
    let mut weights = net.to_json(inputs);
    weights["training"] = serde_json::json!({
        "written_by": "rehabsim train-estimator",
        "file": file,
        "report": report_path.file_name().and_then(|n| n.to_str()),
    });
    let mut body = serde_json::to_string_pretty(&weights).map_err(json_err)?;
    body.push('\n');
    let summary = serde_json::json!({
        "training_file": file,
        "data": { "rows": r.rows[0], "train": r.rows[1], "validation": r.rows[2], "test": r.rows[3],
                   "subjects": t.subjects, "efforts": t.efforts, "speeds_radps": t.speeds_radps,
                   "duration_s": t.duration_s, "skip_s": t.skip_s },
        "network": { "inputs": inputs, "hidden": t.hidden, "activation": "relu" },
        "optimiser": { "name": "adam", "learning_rate": t.learning_rate, "l2": t.l2, "batch_size": t.batch_size, "seed": t.seed },
        "epochs": r.epochs[0], "best_epoch": r.epochs[1], "patience": t.patience,
        "mse_nm2": { "train": r.mse_nm2[0], "validation": r.mse_nm2[1], "test": r.mse_nm2[2], "paper_train": PAPER_TRAINING_MSE_NM2 },
        "test_rms_err_vs_truth_nm": r.test_rms_err_vs_truth_nm,
        "held_out": { "subject": t.held_out, "mse_nm2": r.held_out.1, "rms_err_vs_truth_nm": r.held_out.2 },
        "input_normalisation": { "mean": net.input_mean, "std": net.input_std, "output_mean": net.output_mean, "output_std": net.output_std },
        "training_curve_nm2": r.training_curve_nm2,
        "validation_curve_nm2": r.validation_curve_nm2,
    });
    let mut rep = serde_json::to_string_pretty(&summary).map_err(json_err)?;
    rep.push('\n');
    let png = report_path.with_extension("png");
    crate::plot::epoch_curves(
        &png,
        if inputs.len() == super::estimator::BILATERAL_INPUTS.len() {
            "Bilateral trainer's crank estimator: training and validation loss (Fig. 4)"
        } else {
            "Human-torque estimator: training and validation loss (Fig. 4)"
        },
        "MSE on tau_motor - tau_r (N·m²)",
        &[
            (
                &format!(
                    "training ({:.4} at the best epoch, {})",
                    r.mse_nm2[0], r.epochs[1]
                ),
                &r.training_curve_nm2,
            ),
            (
                &format!("validation ({:.4}; test {:.4})", r.mse_nm2[1], r.mse_nm2[2]),
                &r.validation_curve_nm2,
            ),
        ],
        Some(("paper, training MSE", PAPER_TRAINING_MSE_NM2)),
    )?;
    out.write_all(body.as_bytes())?;
    report_out.write_all(rep.as_bytes())?;
    say(&format!(
        "train-estimator: wrote {}, {} and {}",
        args.out.display(),
        report_path.display(),
        png.display()
    ));
    Ok(())
}

/// A JSON serialisation error (of numbers and strings only, so never expected) as the crate's.
fn json_err(e: serde_json::Error) -> Error {
    Error::Simulation(format!("JSON of the training's results: {e}"))
}
