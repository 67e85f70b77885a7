//! Shared helpers for the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// A file of the repository.
pub fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// The cable-leg URDF text.
pub fn leg_urdf() -> String {
    std::fs::read_to_string(repo("urdf/cable_leg.urdf")).expect("urdf/cable_leg.urdf")
}

/// The cable-leg URDF with joint damping set to `damping` everywhere.
pub fn leg_urdf_with_damping(damping: f64) -> String {
    leg_urdf().replace("damping=\"0.2\"", &format!("damping=\"{damping}\""))
}

/// The cable-leg URDF as a free double pendulum: no damping, no limits (revolute becomes
/// continuous), springs kept.
pub fn leg_urdf_free() -> String {
    leg_urdf_with_damping(0.0)
        .lines()
        .filter(|l| !l.trim_start().starts_with("<limit"))
        .map(|l| l.replace("type=\"revolute\"", "type=\"continuous\""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The free double pendulum without its springs either: gravity only.
pub fn leg_urdf_gravity_only() -> String {
    leg_urdf_free()
        .lines()
        .filter(|l| !l.contains("rehabsim:spring "))
        .map(|l| l.replace("type=\"revolute\"", "type=\"continuous\""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// A series of a run's trace, by its CSV column.
pub fn series<'a>(o: &'a rehabsim::robots::RunOutput, csv: &str) -> &'a [f64] {
    &o.trace
        .series
        .iter()
        .find(|s| s.csv_name == csv)
        .unwrap_or_else(|| panic!("no series {csv}"))
        .values
}

/// Runs the bundled scenario `scenarios/<name>.toml` with `sets` (`KEY=VALUE`), without a
/// trace; it must run to its end.
pub fn run_bundled(name: &str, sets: &[&str]) -> rehabsim::robots::RunOutput {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let path = repo(&format!("scenarios/{name}.toml"));
    let s = rehabsim::scenario::Scenario::load(&path, &sets).unwrap();
    let out = rehabsim::robots::simulate(&s, false).unwrap();
    assert!(out.incomplete.is_none(), "{name}: {:?}", out.incomplete);
    out
}
