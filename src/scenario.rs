//! Scenario files (TOML): the shared sections, overrides, and strict parsing.
//!
//! A scenario names its robot in `[scenario] robot = "..."`; the robot module deserialises the
//! whole file into its own struct with `deny_unknown_fields`, embedding the shared sections
//! defined here. Units are in the key names (`dt_s`, `f_max_n`); angles are radians unless the
//! key ends in `_deg`. Paths inside a scenario are relative to the scenario file.

use crate::error::{Error, Result};
use crate::physics::PhysicsSettings;
use serde::de::DeserializeOwned;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// One value check: the key within its section, the value, the range it must lie in, and what
/// it is (with its unit), as the error message says it.
pub type RangeCheck<'a> = (&'a str, f64, std::ops::Range<f64>, &'a str);

/// `[scenario]`: what the run is.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    /// Run name, used in reports and as the default output name.
    pub name: String,
    /// Robot module, e.g. `cable_leg`.
    pub robot: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Seed of every random draw in the run (noise, patient effort, estimate errors).
    #[serde(default)]
    pub seed: u64,
    /// Simulated time, s.
    pub duration_s: f64,
}

/// `[physics]`: the integrator.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsSection {
    /// Physics step, s (default 0.001).
    pub dt_s: f64,
    /// rapier solver iterations (default 4).
    pub solver_iterations: usize,
    /// Gravity along URDF −z, m/s² (default 9.81).
    pub gravity_mps2: f64,
    /// Gauss–Seidel sweeps over the constraints per solver iteration (default 1).
    pub pgs_iterations: usize,
    /// A revolute joint faster than this is a diverged run: it stops with an error, rad/s
    /// (default 100).
    pub max_joint_speed_radps: f64,
    /// A prismatic joint faster than this is a diverged run, m/s (default 10).
    pub max_joint_speed_mps: f64,
}

impl Default for PhysicsSection {
    fn default() -> Self {
        Self {
            dt_s: 1e-3,
            solver_iterations: 4,
            gravity_mps2: 9.81,
            pgs_iterations: 1,
            max_joint_speed_radps: 100.0,
            max_joint_speed_mps: 10.0,
        }
    }
}

impl PhysicsSection {
    /// As engine settings.
    pub fn settings(&self) -> PhysicsSettings {
        PhysicsSettings {
            dt_s: self.dt_s,
            solver_iterations: self.solver_iterations,
            gravity_mps2: [0.0, -self.gravity_mps2],
            pgs_iterations: self.pgs_iterations,
        }
    }
}

/// `[record]`: whether `run` writes a recording by default.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RecordSection {
    /// Write the `.rrd` (default true).
    pub enabled: bool,
}

impl Default for RecordSection {
    fn default() -> Self {
        Self { enabled: true }
    }
}

/// `[model]` of a robot whose whole model is its URDF.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// The URDF file, relative to the scenario.
    pub urdf: String,
}

#[derive(Deserialize)]
struct Head {
    scenario: Meta,
}

/// A loaded scenario file, not yet interpreted by its robot.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// The file (or a name for in-memory text).
    pub source: String,
    /// Folder that relative paths inside the file are resolved against.
    pub dir: PathBuf,
    /// The TOML text after overrides.
    pub text: String,
    /// `[scenario]`.
    pub meta: Meta,
    /// Whether `--set` overrides were applied (then the text is re-serialised and line numbers
    /// would not be the file's).
    pub overridden: bool,
}

impl Scenario {
    /// Reads a scenario file and applies `KEY=VALUE` overrides (dotted paths).
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let dir = path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        Self::from_text(&text, &path.display().to_string(), &dir, overrides)
    }

    /// Parses scenario text; `source` names it in errors, `dir` anchors relative paths.
    pub fn from_text(text: &str, source: &str, dir: &Path, overrides: &[String]) -> Result<Self> {
        let err = |message: String| Error::Scenario {
            file: source.to_string(),
            message,
        };
        let mut text = text.to_string();
        if !overrides.is_empty() {
            let mut table: toml::Table = toml::from_str(&text).map_err(|e| err(e.to_string()))?;
            for o in overrides {
                apply_override(&mut table, o).map_err(|m| err(format!("--set {o}: {m}")))?;
            }
            text = toml::to_string(&table).map_err(|e| err(e.to_string()))?;
        }
        let head: Head = toml::from_str(&text).map_err(|e| err(e.to_string()))?;
        let meta = head.scenario;
        if !(meta.duration_s.is_finite() && meta.duration_s > 0.0) {
            return Err(err(format!(
                "scenario.duration_s must be a positive number of seconds, got {}",
                meta.duration_s
            )));
        }
        Ok(Self {
            source: source.to_string(),
            dir: dir.to_path_buf(),
            text,
            meta,
            overridden: !overrides.is_empty(),
        })
    }

    /// Deserialises the whole file into a robot's scenario struct, strictly.
    pub fn parse<T: DeserializeOwned>(&self) -> Result<T> {
        toml::from_str(&self.text).map_err(|e| self.error(e.to_string().trim_end().to_string()))
    }

    /// An error about this scenario.
    pub fn error(&self, message: impl Into<String>) -> Error {
        Error::Scenario {
            file: self.source.clone(),
            message: message.into(),
        }
    }

    /// An error about the value of `key` (`table.key` or `array[i].key`), with its line and
    /// column in the file when it is written there.
    pub fn error_at(&self, key: &str, message: impl Into<String>) -> Error {
        let message = message.into();
        match self.locate(key) {
            Some((line, column)) => self.error(format!("line {line}, column {column}: {message}")),
            None if self.overridden => self.error(format!("{message} (after --set overrides)")),
            None => self.error(message),
        }
    }

    /// Line and column (1-based) where `key` is written: `table.key`, `table[i].key` (the i-th
    /// `[[table]]`), or `table` for a table header.
    pub fn locate(&self, key: &str) -> Option<(usize, usize)> {
        if self.overridden {
            return None;
        }
        let (table, leaf) = match key.rsplit_once('.') {
            Some((t, l)) => (t, Some(l)),
            None => (key, None),
        };
        let (name, index) = match table.split_once('[') {
            Some((n, rest)) => (n, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (table, None),
        };
        let header = match index {
            Some(_) => format!("[[{name}]]"),
            None => format!("[{name}]"),
        };
        let lines: Vec<&str> = self.text.lines().collect();
        let mut seen = 0usize;
        let start = lines.iter().position(|l| {
            let hit = l.trim_start().starts_with(&header);
            if hit && index.is_some_and(|i| seen < i) {
                seen += 1;
                return false;
            }
            hit
        })?;
        let Some(leaf) = leaf else {
            return Some((start + 1, lines[start].find('[').unwrap_or(0) + 1));
        };
        for (n, l) in lines.iter().enumerate().skip(start + 1) {
            let t = l.trim_start();
            if t.starts_with('[') {
                break;
            }
            if let Some(rest) = t.strip_prefix(leaf) {
                if rest.trim_start().starts_with('=') {
                    return Some((n + 1, l.len() - t.len() + 1));
                }
            }
        }
        Some((start + 1, 1))
    }

    /// Resolves a path written in the scenario.
    pub fn resolve(&self, path: &str) -> PathBuf {
        let p = Path::new(path);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.dir.join(p)
        }
    }

    /// Checks the shared physics section.
    pub fn check_physics(&self, physics: &PhysicsSection) -> Result<()> {
        if !(physics.dt_s.is_finite() && physics.dt_s > 0.0) {
            return Err(self.error_at(
                "physics.dt_s",
                format!(
                    "physics.dt_s must be a positive step in seconds, got {}",
                    physics.dt_s
                ),
            ));
        }
        if physics.solver_iterations == 0 {
            return Err(self.error_at(
                "physics.solver_iterations",
                "physics.solver_iterations must be at least 1",
            ));
        }
        if physics.pgs_iterations == 0 {
            return Err(self.error_at(
                "physics.pgs_iterations",
                "physics.pgs_iterations must be at least 1",
            ));
        }
        if !physics.gravity_mps2.is_finite() {
            return Err(self.error_at(
                "physics.gravity_mps2",
                "physics.gravity_mps2 must be finite",
            ));
        }
        for (key, v) in [
            ("max_joint_speed_radps", physics.max_joint_speed_radps),
            ("max_joint_speed_mps", physics.max_joint_speed_mps),
        ] {
            if v.is_nan() || v <= 0.0 {
                return Err(self.error_at(
                    &format!("physics.{key}"),
                    format!("physics.{key} must be positive, got {v}"),
                ));
            }
        }
        Ok(())
    }

    /// Loads the URDF file `path` that the scenario names under `key` (e.g. `model.urdf`); an
    /// error names the scenario, the key and the file.
    pub fn load_urdf(&self, key: &str, path: &str) -> Result<crate::model::PlanarModel> {
        crate::model::urdf::load_file(&self.resolve(path))
            .map_err(|e| self.error_at(key, format!("{key} = \"{path}\": {e}")))
    }

    /// Checks every `(key, value, range, what)` of section `section` with
    /// [`Scenario::check_range`] (the key named `section.key`), in order.
    pub fn check_all(&self, section: &str, checks: &[RangeCheck<'_>]) -> Result<()> {
        for (key, value, range, what) in checks {
            self.check_range(&format!("{section}.{key}"), *value, range.clone(), what)?;
        }
        Ok(())
    }

    /// A number that must be finite and lie in `range`; an error names the key.
    pub fn check_range(
        &self,
        key: &str,
        value: f64,
        range: std::ops::Range<f64>,
        what: &str,
    ) -> Result<()> {
        if value.is_finite() && range.contains(&value) {
            Ok(())
        } else {
            Err(self.error_at(
                key,
                format!(
                    "{key} must be {what} in [{}, {}), got {value}",
                    range.start, range.end
                ),
            ))
        }
    }
}

/// Sets `a.b.c = value` in a TOML table; `value` is read as TOML (a bare word as a string).
pub fn apply_override(
    table: &mut toml::Table,
    assignment: &str,
) -> std::result::Result<(), String> {
    let (key, raw) = assignment
        .split_once('=')
        .ok_or_else(|| "expected KEY=VALUE".to_string())?;
    let key = key.trim();
    let value: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or(toml::Value::String(raw.to_string())),
        Err(_) => toml::Value::String(raw.trim().to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!("'{key}' is not a dotted key path"));
    }
    let mut node = table;
    for part in &parts[..parts.len() - 1] {
        let entry = node
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        node = match entry {
            toml::Value::Table(t) => t,
            _ => return Err(format!("'{part}' in '{key}' is not a table")),
        };
    }
    node.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

/// `true`: a serde default (`#[serde(default = "crate::scenario::yes")]`).
pub fn yes() -> bool {
    true
}

/// Declares a robot's scenario file (a struct deserialised from TOML, unknown keys refused)
/// with the shared sections spliced in before the robot's own: `scenario: Meta`,
/// `physics: PhysicsSection` and `record: RecordSection` (both defaulted). serde cannot combine
/// `#[serde(flatten)]` with `deny_unknown_fields`, hence a macro rather than a shared struct.
#[macro_export]
macro_rules! scenario_file {
    ($(#[$attr:meta])* pub struct $name:ident { $($fields:tt)* }) => {
        $(#[$attr])*
        #[derive(Clone, Debug, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            /// `[scenario]`.
            pub scenario: $crate::scenario::Meta,
            /// `[physics]`.
            #[serde(default)]
            pub physics: $crate::scenario::PhysicsSection,
            /// `[record]`.
            #[serde(default)]
            pub record: $crate::scenario::RecordSection,
            /// `[cohort]`: how `rehabsim cohort` draws this scenario's subjects (read there,
            /// see [`crate::cohort`]; a run ignores it).
            #[serde(default)]
            pub cohort: Option<toml::Value>,
            /// `[[fault]]`: faults injected into the run (see `crate::safety`).
            #[serde(default)]
            pub fault: Vec<$crate::fault_sections::FaultSection>,
            /// `[supervisor]`: the safety supervisor (see `crate::safety`).
            #[serde(default)]
            pub supervisor: Option<$crate::fault_sections::SupervisorSection>,
            $($fields)*
        }
    };
}
