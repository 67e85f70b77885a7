//! `rehabsim cohort` and `rehabsim cohort-merge`.

use super::{check, draw, report, CohortSection, Plan};
use crate::error::{Error, Result};
use crate::scenario::Scenario;
use crate::study::{self, RunResult, Variant};
use std::path::{Path, PathBuf};

/// Arguments of `cohort`.
#[derive(Debug, clap::Args)]
pub struct CohortArgs {
    /// The scenario, with its `[cohort]` section.
    pub scenario: PathBuf,
    /// How many subjects (default: the section's `subjects`).
    #[arg(long)]
    pub subjects: Option<usize>,
    /// The seed of the subjects' draws (default: the scenario's seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output folder (created): subjects.csv, summary.md, PNGs.
    #[arg(long)]
    pub out: PathBuf,
    /// Parallel runs (default: the machine's cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run one shard of the subjects × conditions: `K/N` or `env`, as `sweep --shard`; writes
    /// `<out>/shard-K-of-N.json` for `cohort-merge`.
    #[arg(long, value_name = "K/N|env")]
    pub shard: Option<String>,
    /// N for `--shard env` where the environment does not say it.
    #[arg(long, value_name = "N")]
    pub shard_count: Option<usize>,
}

/// Arguments of `cohort-merge`.
#[derive(Debug, clap::Args)]
pub struct CohortMergeArgs {
    /// The folder the shards wrote into.
    pub dir: PathBuf,
    /// Output folder (created), as an unsharded cohort's.
    #[arg(long)]
    pub out: PathBuf,
}

/// The scenario's `[cohort]`, read strictly.
fn cohort_of(scenario: &Scenario) -> Result<CohortSection> {
    let table: toml::Table = toml::from_str(&scenario.text)
        .map_err(|e| scenario.error(e.to_string().trim_end().to_string()))?;
    let section = table
        .get("cohort")
        .cloned()
        .ok_or_else(|| scenario.error("no [cohort] section: it says how to draw the subjects"))?;
    section.try_into().map_err(|e: toml::de::Error| {
        scenario.error(format!("[cohort]: {}", e.to_string().trim_end()))
    })
}

/// The plan of `path` for `subjects` subjects drawn from `seed` (each defaulting to the file's).
pub fn plan(path: &Path, subjects: Option<usize>, seed: Option<u64>) -> Result<Plan> {
    let scenario = Scenario::load(path, &[])?;
    let cohort = cohort_of(&scenario)?;
    let n = subjects.unwrap_or(cohort.subjects);
    check(&scenario, &cohort, n)?;
    let seed = seed.unwrap_or(scenario.meta.seed);
    let subjects = draw(&cohort, n, seed)?;
    let conditions: Vec<(String, Vec<String>)> = if cohort.condition.is_empty() {
        vec![(String::new(), Vec::new())]
    } else {
        cohort
            .condition
            .iter()
            .map(|c| (c.name.clone(), c.set.clone()))
            .collect()
    };
    let mut variants = Vec::new();
    for s in &subjects {
        for (name, set) in &conditions {
            let mut overrides = s.overrides(&cohort.keys);
            for a in set {
                let (k, v) = a.split_once('=').ok_or_else(|| {
                    scenario.error_at(
                        "cohort.condition",
                        format!("condition '{name}': '{a}' is not KEY=VALUE"),
                    )
                })?;
                overrides.push((k.trim().into(), v.trim().into()));
            }
            let sets: Vec<String> = overrides.iter().map(|(k, v)| format!("{k}={v}")).collect();
            let scenario = Scenario::load(path, &sets)?;
            variants.push(Variant {
                name: if name.is_empty() {
                    s.id.clone()
                } else {
                    format!("{}/{name}", s.id)
                },
                overrides,
                scenario,
            });
        }
    }
    // Every run prepares (each subject's values checked) before any runs.
    for v in &variants {
        crate::robots::prepare(&v.scenario).map_err(|e| {
            Error::Simulation(format!("subject run '{}' does not prepare: {e}", v.name))
        })?;
    }
    Ok(Plan {
        path: path.to_path_buf(),
        cohort,
        subjects,
        variants,
        seed,
    })
}

/// What identifies a cohort's shards: its scenario, subjects and seed.
fn identity(plan: &Plan) -> Result<crate::sweep::SweepIdentity> {
    Ok(crate::sweep::SweepIdentity {
        grid: vec![format!(
            "cohort subjects={} seed={}",
            plan.subjects.len(),
            plan.seed
        )],
        scenario: plan.path.clone(),
        sweep_file: None,
        scenario_hash: crate::sweep::scenario_hash(&plan.path, None)?,
        build: crate::sweep::build_id(),
        cells: plan.variants.len(),
    })
}

/// Runs `variants`, the cohort's curve (if any) folded into each run's metrics.
fn run(plan: &Plan, variants: &[Variant], jobs: usize, tick: &(dyn Fn() + Sync)) -> Vec<RunResult> {
    let keep = plan.cohort.curve.is_some();
    let mut results = study::run_all(variants, keep, jobs, tick);
    if let Some(curve) = &plan.cohort.curve {
        for r in &mut results {
            if let Ok(o) = &mut r.output {
                report::fold_curve(curve, o);
                o.trace = Default::default();
            }
        }
    }
    results
}

/// `rehabsim cohort`.
pub fn cohort(args: &CohortArgs, jobs: usize, emit: &dyn Fn(&str)) -> Result<()> {
    let plan = plan(&args.scenario, args.subjects, args.seed)?;
    std::fs::create_dir_all(&args.out).map_err(|e| Error::Write {
        path: args.out.clone(),
        message: e.to_string(),
    })?;
    if let Some(spec) = &args.shard {
        let shard = crate::sweep::Shard::parse(spec, args.shard_count)?;
        let cells = shard.cells(plan.variants.len());
        let mine: Vec<Variant> = cells.iter().map(|&c| plan.variants[c].clone()).collect();
        let results = run(&plan, &mine, jobs, &|| {});
        let path =
            crate::sweep::write_shard(&args.out, shard, &identity(&plan)?, &cells, &results)?;
        emit(&format!(
            "shard {}/{}: {} of {} runs, wrote {}\n",
            shard.index,
            shard.count,
            cells.len(),
            plan.variants.len(),
            path.display()
        ));
        return Ok(());
    }
    let done = std::sync::atomic::AtomicUsize::new(0);
    let total = plan.variants.len();
    let results = run(&plan, &plan.variants, jobs, &|| {
        let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        eprint!("\rcohort: {k} of {total} runs");
    });
    eprintln!();
    let beside = run_beside(&plan)?;
    outputs(&plan, &results, beside.as_ref(), &args.out, emit)
}

/// The cohort's figures, then its tables (whose failed runs make the command fail).
fn outputs(
    plan: &Plan,
    results: &[RunResult],
    beside: Option<&crate::robots::RunOutput>,
    out: &Path,
    emit: &dyn Fn(&str),
) -> Result<()> {
    let figures = super::figures::write(plan, results, beside, out)?;
    emit(&format!("wrote {figures} plots into {}\n", out.display()));
    report::write(plan, results, out, emit)
}

/// The scenario the curve is drawn beside (`[cohort.curve] beside`), run once, its curve folded.
fn run_beside(plan: &Plan) -> Result<Option<crate::robots::RunOutput>> {
    let Some(curve) = &plan.cohort.curve else {
        return Ok(None);
    };
    let Some(file) = &curve.beside else {
        return Ok(None);
    };
    let dir = plan.path.parent().unwrap_or(Path::new("."));
    let scenario = Scenario::load(&dir.join(file), &[])?;
    let mut o = crate::robots::simulate(&scenario, true)?;
    report::fold_curve(curve, &mut o);
    o.trace = Default::default();
    Ok(Some(o))
}

/// `rehabsim cohort-merge`.
pub fn merge(args: &CohortMergeArgs, emit: &dyn Fn(&str)) -> Result<()> {
    let merged = crate::sweep::merge(&args.dir, false)?;
    let id = &merged.identity;
    let (subjects, seed) = id
        .grid
        .first()
        .and_then(|g| {
            let g = g.strip_prefix("cohort subjects=")?;
            let (n, s) = g.split_once(" seed=")?;
            Some((n.parse::<usize>().ok()?, s.parse::<u64>().ok()?))
        })
        .ok_or_else(|| Error::Scenario {
            file: args.dir.display().to_string(),
            message: "these shard files are a sweep's, not a cohort's: merge them with sweep-merge"
                .into(),
        })?;
    let plan = plan(&id.scenario, Some(subjects), Some(seed))?;
    let results: Vec<RunResult> = merged.results.into_iter().flatten().collect();
    std::fs::create_dir_all(&args.out).map_err(|e| Error::Write {
        path: args.out.clone(),
        message: e.to_string(),
    })?;
    let beside = run_beside(&plan)?;
    outputs(&plan, &results, beside.as_ref(), &args.out, emit)
}
