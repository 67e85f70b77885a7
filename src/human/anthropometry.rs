//! Segment parameters of a subject from de Leva (1996) (`assets/anthropometry_de_leva_1996.csv`:
//! mass as % of body mass, centre of mass and sagittal radius of gyration as % of segment length)
//! and segment lengths as fractions of stature from Winter, *Biomechanics and Motor Control of
//! Human Movement* (4th ed., 2009), Fig. 4.1 (Drillis and Contini): thigh 0.245 H (hip to knee),
//! shank 0.246 H (knee to ankle), foot length 0.152 H.

use crate::error::{Error, Result};

/// The bundled table.
pub const DE_LEVA: &str = include_str!("../../assets/anthropometry_de_leva_1996.csv");
const DE_LEVA_FILE: &str = "assets/anthropometry_de_leva_1996.csv";

/// Segment length over stature (Winter 2009, Fig. 4.1).
pub const LENGTH_OVER_HEIGHT: [(&str, f64); 3] =
    [("Thigh", 0.245), ("Shank", 0.246), ("Foot", 0.152)];

/// Statures the length fractions hold for (m): adults.
pub const HEIGHT_RANGE_M: (f64, f64) = (1.40, 2.10);
/// Body masses the mass fractions hold for (kg): adults.
pub const MASS_RANGE_KG: (f64, f64) = (40.0, 150.0);

/// Sex of the table's row (`male`, `female` in scenarios).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sex {
    /// The male rows.
    Male,
    /// The female rows.
    Female,
}

/// `[subject]`: the person, whose body the tables scale (default a 75 kg, 1.75 m man).
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SubjectSection {
    /// Body mass, kg.
    pub mass_kg: f64,
    /// Stature, m.
    pub height_m: f64,
    /// `male` or `female` (de Leva's rows).
    pub sex: Sex,
}

impl Default for SubjectSection {
    fn default() -> Self {
        SubjectSection {
            mass_kg: 75.0,
            height_m: 1.75,
            sex: Sex::Male,
        }
    }
}

impl SubjectSection {
    /// Checks that the subject is an adult the tables hold (errors name `subject.mass_kg`,
    /// `subject.height_m`).
    pub fn check(&self, scenario: &crate::scenario::Scenario) -> Result<()> {
        let (m, h) = (MASS_RANGE_KG, HEIGHT_RANGE_M);
        scenario.check_all(
            "subject",
            &[
                (
                    "mass_kg",
                    self.mass_kg,
                    m.0..m.1 + 1e-9,
                    "an adult's body mass (kg)",
                ),
                (
                    "height_m",
                    self.height_m,
                    h.0..h.1 + 1e-9,
                    "an adult's stature (m)",
                ),
            ],
        )
    }
}

/// One segment of a subject.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    /// Length between its joint centres (m).
    pub length_m: f64,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Centre of mass from its proximal joint, along the segment (m).
    pub com_m: f64,
    /// Moment of inertia about the centre of mass, normal to the sagittal plane (kg·m²).
    pub inertia_kgm2: f64,
}

/// A table row: mass %, CoM %, sagittal radius of gyration %.
fn row(segment: &str, sex: Sex) -> Result<(f64, f64, f64)> {
    let tag = match sex {
        Sex::Male => "M",
        Sex::Female => "F",
    };
    let err = |m: String| Error::Scenario {
        file: DE_LEVA_FILE.into(),
        message: m,
    };
    let mut lines = DE_LEVA.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |n: &str| {
        header
            .iter()
            .position(|h| *h == n)
            .ok_or_else(|| err(format!("no column '{n}'")))
    };
    let (is, ix, im, ic, ir) = (
        col("segment")?,
        col("sex")?,
        col("mass_pct")?,
        col("com_pct")?,
        col("rg_sag_pct")?,
    );
    for l in lines {
        let c: Vec<&str> = l.split(',').collect();
        if c.get(is) == Some(&segment) && c.get(ix) == Some(&tag) {
            let num = |i: usize| {
                c.get(i)
                    .and_then(|x| x.parse::<f64>().ok())
                    .ok_or_else(|| err(format!("{segment}: not a number in column {i}")))
            };
            return Ok((num(im)?, num(ic)?, num(ir)?));
        }
    }
    Err(err(format!("no row for segment '{segment}', sex {tag}")))
}

/// A subject's segment, scaled from the tables; errors name the scenario key the mass or
/// height came from (`key_mass`, `key_height`) when they are outside the tables' adult range.
pub fn segment(
    segment: &str,
    sex: Sex,
    mass_kg: f64,
    height_m: f64,
    keys: (&str, &str),
) -> Result<Segment> {
    let out = |key: &str, v: f64, (lo, hi): (f64, f64), unit: &str| {
        Error::Scenario {
        file: keys.0.split('#').next().unwrap_or("").into(),
        message: format!("{key} = {v} {unit} is outside the anthropometric tables' adult range [{lo}, {hi}] {unit}"),
    }
    };
    if !(MASS_RANGE_KG.0..=MASS_RANGE_KG.1).contains(&mass_kg) {
        return Err(out(keys.0, mass_kg, MASS_RANGE_KG, "kg"));
    }
    if !(HEIGHT_RANGE_M.0..=HEIGHT_RANGE_M.1).contains(&height_m) {
        return Err(out(keys.1, height_m, HEIGHT_RANGE_M, "m"));
    }
    let fraction = LENGTH_OVER_HEIGHT
        .iter()
        .find(|(s, _)| *s == segment)
        .map(|(_, f)| *f)
        .ok_or_else(|| Error::Scenario {
            file: DE_LEVA_FILE.into(),
            message: format!("no length fraction for '{segment}'"),
        })?;
    let (m, c, r) = row(segment, sex)?;
    let length = fraction * height_m;
    let mass = m / 100.0 * mass_kg;
    let rg = r / 100.0 * length;
    Ok(Segment {
        length_m: length,
        mass_kg: mass,
        com_m: c / 100.0 * length,
        inertia_kgm2: mass * rg * rg,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_75_kg_1_75_m_man_has_de_levas_thigh_and_shank() {
        let k = ("subject.mass_kg", "subject.height_m");
        let t = segment("Thigh", Sex::Male, 75.0, 1.75, k).unwrap();
        let s = segment("Shank", Sex::Male, 75.0, 1.75, k).unwrap();
        assert!((t.mass_kg - 0.1416 * 75.0).abs() < 1e-12);
        assert!((t.length_m - 0.245 * 1.75).abs() < 1e-12);
        assert!((t.com_m - 0.4095 * t.length_m).abs() < 1e-12);
        assert!((t.inertia_kgm2 - t.mass_kg * (0.329 * t.length_m).powi(2)).abs() < 1e-12);
        assert!((s.mass_kg - 0.0433 * 75.0).abs() < 1e-12);
        // A heavier subject: mass scales, lengths do not.
        let h = segment("Thigh", Sex::Male, 90.0, 1.75, k).unwrap();
        assert!((h.mass_kg / t.mass_kg - 1.2).abs() < 1e-12 && h.length_m == t.length_m);
    }

    #[test]
    fn a_subject_outside_the_tables_is_an_error_naming_the_key() {
        let k = ("subject.mass_kg", "subject.height_m");
        let e = segment("Thigh", Sex::Female, 20.0, 1.7, k)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("subject.mass_kg = 20 kg") && e.contains("adult range"),
            "{e}"
        );
        let e = segment("Shank", Sex::Male, 70.0, 2.5, k)
            .unwrap_err()
            .to_string();
        assert!(e.contains("subject.height_m = 2.5 m"), "{e}");
        assert!(segment("Wing", Sex::Male, 70.0, 1.7, k).is_err());
    }
}
