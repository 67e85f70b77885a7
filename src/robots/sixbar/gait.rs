//! The normative gait the six-bar is synthesised to and its links are judged against: the
//! thigh's angle from vertical and the knee's flexion over one stride, read from a gait CSV
//! (by default the bundled `assets/gait_normative_cgm23.csv`).

use crate::error::{Error, Result};

/// The normative gait bundled with rehabsim (`assets/gait_normative_cgm23.csv`, with its
/// source in its first lines).
pub const NORMATIVE_GAIT: &str = include_str!("../../../assets/gait_normative_cgm23.csv");
/// The gait file's column of gait phase (%).
pub const PHASE_COLUMN: &str = "gait_pct";
/// The thigh's angle from vertical (deg, flexion +).
pub const THIGH_COLUMN: &str = "thigh_global_est_deg";
/// The knee's flexion (deg).
pub const KNEE_COLUMN: &str = "knee_flex_mean_deg";

/// The target curves, one sample per gait percent over one stride.
#[derive(Debug, Clone, PartialEq)]
pub struct Gait {
    /// Gait phase of each sample, as a fraction of the stride in [0, 1).
    pub phase: Vec<f64>,
    /// Thigh angle from vertical (rad).
    pub thigh: Vec<f64>,
    /// Knee flexion (rad).
    pub knee: Vec<f64>,
}

impl Gait {
    /// Reads a gait CSV (`#` comment lines, a header, one row per phase); needs the columns
    /// [`PHASE_COLUMN`], [`THIGH_COLUMN`] and [`KNEE_COLUMN`]. A row at 100 % repeats 0 % and
    /// is dropped. `file` names the source in errors.
    pub fn parse(text: &str, file: &str) -> Result<Gait> {
        let err = |message: String| Error::Scenario {
            file: file.to_string(),
            message,
        };
        let mut lines = text
            .lines()
            .filter(|l| !l.trim().is_empty() && !l.starts_with('#'));
        let header: Vec<&str> = lines
            .next()
            .ok_or_else(|| err("no header line: expected a CSV with a header".into()))?
            .split(',')
            .map(str::trim)
            .collect();
        let col = |name: &str| {
            header.iter().position(|h| *h == name).ok_or_else(|| {
                err(format!(
                    "no column '{name}' (found: {}); the synthesis needs '{PHASE_COLUMN}', \
                     '{THIGH_COLUMN}' and '{KNEE_COLUMN}'",
                    header.join(", ")
                ))
            })
        };
        let (ip, it, ik) = (col(PHASE_COLUMN)?, col(THIGH_COLUMN)?, col(KNEE_COLUMN)?);
        let mut g = Gait {
            phase: vec![],
            thigh: vec![],
            knee: vec![],
        };
        for (n, line) in lines.enumerate() {
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            let num = |i: usize, name: &str| -> Result<f64> {
                cells
                    .get(i)
                    .and_then(|c| c.parse::<f64>().ok())
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        err(format!(
                            "data row {}: column '{name}' is not a number",
                            n + 1
                        ))
                    })
            };
            let pct = num(ip, PHASE_COLUMN)?;
            if !(0.0..=100.0).contains(&pct) {
                return Err(err(format!(
                    "data row {}: {PHASE_COLUMN} {pct} is outside [0, 100]",
                    n + 1
                )));
            }
            if g.phase.last().is_some_and(|&p| pct / 100.0 <= p) {
                return Err(err(format!(
                    "data row {}: {PHASE_COLUMN} must increase",
                    n + 1
                )));
            }
            if pct >= 100.0 {
                continue;
            }
            g.phase.push(pct / 100.0);
            g.thigh.push(num(it, THIGH_COLUMN)?.to_radians());
            g.knee.push(num(ik, KNEE_COLUMN)?.to_radians());
        }
        if g.phase.len() < 20 {
            return Err(err(format!(
                "{} samples over the stride; at least 20 are needed",
                g.phase.len()
            )));
        }
        Ok(g)
    }

    /// The bundled normative gait.
    pub fn normative() -> Result<Gait> {
        Gait::parse(NORMATIVE_GAIT, "assets/gait_normative_cgm23.csv")
    }

    /// Thigh and knee (rad) at a gait fraction, interpolated linearly and periodically.
    pub fn at(&self, fraction: f64) -> (f64, f64) {
        let f = fraction.rem_euclid(1.0);
        let n = self.phase.len();
        let i = self.phase.partition_point(|&p| p <= f).saturating_sub(1);
        let (j, p1) = if i + 1 < n {
            (i + 1, self.phase[i + 1])
        } else {
            (0, 1.0 + self.phase[0])
        };
        let w = if p1 > self.phase[i] {
            (f - self.phase[i]) / (p1 - self.phase[i])
        } else {
            0.0
        };
        (
            self.thigh[i] + w * (self.thigh[j] - self.thigh[i]),
            self.knee[i] + w * (self.knee[j] - self.knee[i]),
        )
    }
}
