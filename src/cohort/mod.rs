//! Cohorts: many subjects, statistics over subjects (`rehabsim cohort`).
//!
//! A scenario's `[cohort]` section (read by every robot's scenario, ignored by `run`) says how
//! to draw its subjects: body mass and stature from an anthropometric survey (ANSUR II, 2012,
//! `assets/anthropometry_ansur_ii_2012.csv`: a bivariate normal of stature and mass per sex, with
//! the survey's correlation, kept within the adult range de Leva's tables hold), sex, and any
//! scenario key drawn from a list or a uniform range (`[[cohort.sample]]`: a spasticity grade, a
//! strength, an effort). Each subject is run in each condition (`[[cohort.condition]]`, a set
//! of overrides: passive against active), each as its own scenario, in parallel and, like a
//! sweep, shardable. The outputs: `subjects.csv` (a row per subject and condition: what was
//! drawn and what the run measured), `summary.md` (mean ± SD over subjects per condition, and a
//! Wilcoxon rank-sum over subjects of every metric between the first condition and each other),
//! and PNGs (box plots of per-subject values; a metric's mean ± SD curve over a cycle, e.g. the
//! six-bar paper's Fig. 5).
//!
//! ```toml
//! [cohort]
//! subjects = 8                       # default; --subjects overrides
//! sex = "male"                       # "male", "female", or "both" (female_share of them women)
//! keys = { mass = "subject.mass_kg", height = "subject.height_m", sex = "subject.sex" }
//! plots = ["peak_abs_t_rob_nm"]      # box plots (default: every metric that varies)
//!
//! [[cohort.sample]]
//! key = "patient.knee.mas"
//! values = ["1", "1+", "2"]          # each subject one of these, equally likely
//! [[cohort.sample]]
//! key = "patient.knee.strength"
//! uniform = [0.3, 0.8]
//!
//! [[cohort.condition]]
//! name = "passive"
//! set = ["human.effort=0"]
//! ```
//!
//! The same scenario and seed give the same subjects and the same outputs, byte for byte.

pub mod command;
mod figures;
mod report;

use crate::cosim::noise;
use crate::error::Result;
use crate::human::anthropometry::{HEIGHT_RANGE_M, MASS_RANGE_KG};
use crate::human::table::Table;
use crate::scenario::Scenario;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

/// The seed's stream the cohort's draws come from.
pub const COHORT_STREAM: u64 = 6;

/// The bundled survey.
pub const ANSUR_II: &str = include_str!("../../assets/anthropometry_ansur_ii_2012.csv");
const ANSUR_FILE: &str = "assets/anthropometry_ansur_ii_2012.csv";

/// `[cohort]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CohortSection {
    /// How many subjects (default 8, the six-bar paper's; `--subjects` overrides).
    #[serde(default = "default_subjects")]
    pub subjects: usize,
    /// `male`, `female` or `both`.
    #[serde(default)]
    pub sex: CohortSex,
    /// With `sex = "both"`: the share of women.
    #[serde(default = "half")]
    pub female_share: f64,
    /// The scenario keys the drawn subject goes to.
    #[serde(default)]
    pub keys: SubjectKeys,
    /// Further keys drawn per subject.
    #[serde(default)]
    pub sample: Vec<Sampled>,
    /// The conditions each subject is run in (none: the scenario as it is).
    #[serde(default)]
    pub condition: Vec<Condition>,
    /// The metrics drawn as box plots (default: every number that varies over subjects).
    #[serde(default)]
    pub plots: Vec<String>,
    /// A series of the run's trace averaged over a cycle, as mean ± SD over subjects.
    #[serde(default)]
    pub curve: Option<CurveSection>,
}

fn default_subjects() -> usize {
    8
}
fn half() -> f64 {
    0.5
}

/// Which sexes a cohort draws.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum CohortSex {
    /// Men and women (`female_share` of them women).
    #[default]
    Both,
    /// Men.
    Male,
    /// Women.
    Female,
}

/// Where a subject's body goes in the scenario.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SubjectKeys {
    /// The body mass's key (default `subject.mass_kg`).
    pub mass: String,
    /// The stature's key (default `subject.height_m`).
    pub height: String,
    /// The sex's key (default `subject.sex`).
    pub sex: String,
}

impl Default for SubjectKeys {
    fn default() -> Self {
        SubjectKeys {
            mass: "subject.mass_kg".into(),
            height: "subject.height_m".into(),
            sex: "subject.sex".into(),
        }
    }
}

/// `[[cohort.sample]]`: a key drawn per subject, from `values` or `uniform`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Sampled {
    /// The scenario key.
    pub key: String,
    /// Equally likely values (numbers or strings).
    #[serde(default)]
    pub values: Vec<toml::Value>,
    /// A uniform range `[min, max]`.
    #[serde(default)]
    pub uniform: Option<[f64; 2]>,
}

/// `[[cohort.condition]]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Condition {
    /// Its name in tables and files.
    pub name: String,
    /// Its overrides, `KEY=VALUE`.
    #[serde(default)]
    pub set: Vec<String>,
}

/// `[cohort.curve]`: a trace series `y` binned against a cycle's phase `x` (both CSV column
/// names), each subject's mean per bin, then mean ± SD over subjects.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CurveSection {
    /// The phase's column (e.g. the crank angle).
    pub x: String,
    /// The series' column.
    pub y: String,
    /// The phase's period in the column's unit (a cycle), e.g. 360 for degrees.
    pub period: f64,
    /// Bins over a cycle (default 50).
    #[serde(default = "default_bins")]
    pub bins: usize,
    /// Leave out the first this many cycles of each run (default 1).
    #[serde(default = "one")]
    pub skip_cycles: f64,
    /// A scenario run once beside the cohort's curve (e.g. the robot without a subject),
    /// relative to the scenario file.
    #[serde(default)]
    pub beside: Option<String>,
}

fn default_bins() -> usize {
    50
}
fn one() -> f64 {
    1.0
}

/// A cohort ready to run: its scenario, subjects and the runs they make.
pub struct Plan {
    /// The scenario file.
    pub path: std::path::PathBuf,
    /// Its `[cohort]`.
    pub cohort: CohortSection,
    /// The drawn subjects.
    pub subjects: Vec<Subject>,
    /// One run per subject and condition (subject-major).
    pub variants: Vec<crate::study::Variant>,
    /// The seed the subjects were drawn from.
    pub seed: u64,
}

/// One drawn subject: its body and its drawn keys.
#[derive(Clone, Debug, PartialEq)]
pub struct Subject {
    /// `s01`, `s02`, ….
    pub id: String,
    /// `male` or `female`.
    pub sex: &'static str,
    /// kg.
    pub mass_kg: f64,
    /// m.
    pub height_m: f64,
    /// The drawn keys, `(key, TOML value)`.
    pub drawn: Vec<(String, String)>,
}

impl Subject {
    /// Every override of this subject (its body, then its drawn keys).
    pub fn overrides(&self, keys: &SubjectKeys) -> Vec<(String, String)> {
        let mut out = vec![
            (keys.mass.clone(), format!("{}", self.mass_kg)),
            (keys.height.clone(), format!("{}", self.height_m)),
            (keys.sex.clone(), format!("\"{}\"", self.sex)),
        ];
        out.extend(self.drawn.iter().cloned());
        out
    }
}

/// The survey's statistics of one sex: stature mean and SD (m), mass mean and SD (kg), r.
fn survey(sex: &str) -> Result<[f64; 5]> {
    let t = Table::parse(ANSUR_II, ANSUR_FILE);
    let r = t.row(&[sex], sex)?;
    Ok([
        r.number("stature_mean_m")?,
        r.number("stature_sd_m")?,
        r.number("mass_mean_kg")?,
        r.number("mass_sd_kg")?,
        r.number("r_stature_mass")?,
    ])
}

/// A standard normal draw (Box–Muller).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// Checks a cohort against its scenario (`subjects` from the command line when given).
pub fn check(scenario: &Scenario, c: &CohortSection, subjects: usize) -> Result<()> {
    if subjects == 0 {
        return Err(scenario.error_at(
            "cohort.subjects",
            "cohort.subjects (or --subjects) = 0: a cohort needs at least 1 subject",
        ));
    }
    if subjects < 2 && !c.condition.is_empty() {
        return Err(scenario.error_at(
            "cohort.subjects",
            format!(
                "cohort.subjects (or --subjects) = {subjects}: a cohort of {subjects} subject cannot compare its {} conditions: the rank-sum over subjects needs at least 2",
                c.condition.len()
            ),
        ));
    }
    scenario.check_range(
        "cohort.female_share",
        c.female_share,
        0.0..1.0 + 1e-12,
        "a share",
    )?;
    for (i, s) in c.sample.iter().enumerate() {
        let key = format!("cohort.sample[{i}]");
        match (&s.values.is_empty(), &s.uniform) {
            (false, None) => {}
            (true, Some([lo, hi])) if lo.is_finite() && hi.is_finite() && lo <= hi => {}
            _ => {
                return Err(scenario.error_at(
                    &key,
                    format!(
                        "{key} ('{}'): give either values = [...] or uniform = [min, max] with min <= max",
                        s.key
                    ),
                ))
            }
        }
    }
    let mut names: Vec<&str> = c.condition.iter().map(|k| k.name.as_str()).collect();
    names.sort();
    names.dedup();
    if names.len() != c.condition.len() {
        return Err(scenario.error_at(
            "cohort.condition",
            "two [[cohort.condition]] have the same name",
        ));
    }
    if let Some(curve) = &c.curve {
        scenario.check_all(
            "cohort.curve",
            &[
                ("period", curve.period, 1e-9..1e12, "a positive period"),
                ("bins", curve.bins as f64, 2.0..1e5, "a number of bins"),
                (
                    "skip_cycles",
                    curve.skip_cycles,
                    0.0..1e6,
                    "a number of cycles",
                ),
            ],
        )?;
    }
    Ok(())
}

/// Draws `n` subjects of cohort `c` from `seed`.
pub fn draw(c: &CohortSection, n: usize, seed: u64) -> Result<Vec<Subject>> {
    let mut rng = noise::rng(seed, COHORT_STREAM);
    let (male, female) = (survey("male")?, survey("female")?);
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let is_female = match c.sex {
            CohortSex::Male => false,
            CohortSex::Female => true,
            CohortSex::Both => rng.random::<f64>() < c.female_share,
        };
        let [hm, hs, mm, ms, r] = if is_female { female } else { male };
        // Stature and mass jointly normal with the survey's correlation, redrawn until adult.
        let (height_m, mass_kg) = loop {
            let (z1, z2) = (normal(&mut rng), normal(&mut rng));
            let h = hm + hs * z1;
            let m = mm + ms * (r * z1 + (1.0 - r * r).sqrt() * z2);
            if (HEIGHT_RANGE_M.0..=HEIGHT_RANGE_M.1).contains(&h)
                && (MASS_RANGE_KG.0..=MASS_RANGE_KG.1).contains(&m)
            {
                break (round(h, 3), round(m, 1));
            }
        };
        let drawn = c
            .sample
            .iter()
            .map(|s| {
                let value = match s.uniform {
                    Some([lo, hi]) => format!("{}", round(lo + (hi - lo) * rng.random::<f64>(), 4)),
                    None => {
                        let k = rng.random_range(0..s.values.len());
                        s.values[k].to_string()
                    }
                };
                (s.key.clone(), value)
            })
            .collect();
        out.push(Subject {
            id: format!("s{:02}", i + 1),
            sex: if is_female { "female" } else { "male" },
            mass_kg,
            height_m,
            drawn,
        });
    }
    Ok(out)
}

/// `x` to `digits` decimals (so that a subject's values read as written in the CSV).
fn round(x: f64, digits: i32) -> f64 {
    let p = 10f64.powi(digits);
    (x * p).round() / p
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cohort(text: &str) -> CohortSection {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn the_same_seed_draws_the_same_adults_with_the_survey_s_spread() {
        let c = cohort("sex = \"male\"\n[[sample]]\nkey = \"patient.knee.mas\"\nvalues = [\"1\", \"1+\", 2]\n[[sample]]\nkey = \"patient.knee.strength\"\nuniform = [0.3, 0.8]");
        let a = draw(&c, 400, 7).unwrap();
        assert_eq!(a, draw(&c, 400, 7).unwrap());
        assert_ne!(a, draw(&c, 400, 8).unwrap());
        let n = a.len() as f64;
        let mean_h = a.iter().map(|s| s.height_m).sum::<f64>() / n;
        let mean_m = a.iter().map(|s| s.mass_kg).sum::<f64>() / n;
        // ANSUR II men: 1.756 ± 0.069 m, 85.5 ± 14.2 kg (the mean within ~3 standard errors).
        assert!((mean_h - 1.756).abs() < 0.011, "{mean_h}");
        assert!((mean_m - 85.5).abs() < 2.2, "{mean_m}");
        assert!(a
            .iter()
            .all(|s| s.sex == "male" && s.mass_kg >= 40.0 && s.mass_kg <= 150.0));
        let grades: Vec<&str> = a.iter().map(|s| s.drawn[0].1.as_str()).collect();
        for g in ["\"1\"", "\"1+\"", "2"] {
            let share = grades.iter().filter(|x| **x == g).count() as f64 / n;
            assert!((share - 1.0 / 3.0).abs() < 0.08, "{g}: {share}");
        }
        assert!(a.iter().all(|s| {
            let v: f64 = s.drawn[1].1.parse().unwrap();
            (0.3..=0.8).contains(&v)
        }));
    }
}
