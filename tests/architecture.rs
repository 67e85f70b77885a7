//! The layout rules of `ARCHITECTURE.md`, checked on the sources so that a violation shows as a
//! failing test:
//! - a controller stays behind its port: a robot's controller modules (`controller.rs`, or any
//!   file under a `controller` folder) name neither the physics `World` nor rapier;
//! - a robot's folder holds only what is its own: it does not reach into another robot's;
//! - every robot is in the registry;
//! - no source file grows past 650 lines (split it by concern).

use std::path::{Path, PathBuf};

fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(rust_files(&p));
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
    out.sort();
    out
}

fn src() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The robot folders under `src/robots/`.
fn robots() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(src().join("robots"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

/// Source lines without comments (line comments and doc comments).
fn code(path: &Path) -> Vec<(usize, String)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim_start().starts_with("//"))
        .map(|(i, l)| (i + 1, l.to_string()))
        .collect()
}

#[test]
fn controllers_see_sensors_not_the_engine() {
    let mut found = 0;
    let mut bad = Vec::new();
    for robot in robots() {
        for f in rust_files(&src().join("robots").join(&robot)) {
            let rel = f.strip_prefix(src()).unwrap().to_string_lossy().to_string();
            if !rel.contains("controller") {
                continue;
            }
            found += 1;
            for (n, line) in code(&f) {
                for word in ["World", "rapier", "physics::"] {
                    if line.contains(word) {
                        bad.push(format!("{rel}:{n}: {}", line.trim()));
                    }
                }
            }
        }
    }
    assert!(
        found >= robots().len(),
        "every robot has a controller module"
    );
    assert!(
        bad.is_empty(),
        "controllers reaching the engine:\n{}",
        bad.join("\n")
    );
}

#[test]
fn a_robot_folder_does_not_reach_into_another() {
    let names = robots();
    let mut bad = Vec::new();
    for robot in &names {
        for f in rust_files(&src().join("robots").join(robot)) {
            for (n, line) in code(&f) {
                for other in names.iter().filter(|o| *o != robot) {
                    if line.contains(&format!("robots::{other}"))
                        || line.contains(&format!("super::super::{other}"))
                    {
                        bad.push(format!("{}:{n}: {}", f.display(), line.trim()));
                    }
                }
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn every_robot_folder_is_registered() {
    let registered = rehabsim::robots::names();
    for robot in robots() {
        assert!(
            registered.contains(&robot.as_str()),
            "src/robots/{robot} is not in robots::REGISTRY ({registered:?})"
        );
    }
}

#[test]
fn no_source_file_is_longer_than_650_lines() {
    let long: Vec<String> = rust_files(&src())
        .into_iter()
        .filter_map(|f| {
            let n = std::fs::read_to_string(&f).unwrap().lines().count();
            (n > 650).then(|| format!("{} ({n} lines)", f.display()))
        })
        .collect();
    assert!(long.is_empty(), "split by concern: {long:?}");
}
