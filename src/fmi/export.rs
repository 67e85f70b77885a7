//! `rehabsim fmu SCENARIO --out robot.fmu`: the FMU of a scenario's plant, a stored zip with
//! `modelDescription.xml`, `binaries/linux64/rehabsim_fmu.so` (the `fmu/` crate's cdylib) and
//! `resources/` (the scenario, every file it refers to, and the manifest `fmu.toml`).

use super::instance::Manifest;
use super::{description, zip, Layout, Mode, MANIFEST, MODEL_IDENTIFIER};
use crate::error::{Error, Result};
use crate::scenario::Scenario;
use std::path::{Path, PathBuf};

/// What `rehabsim fmu` is asked for.
#[derive(Clone, Debug)]
pub struct Request {
    /// The scenario file.
    pub scenario: PathBuf,
    /// `--set` overrides.
    pub overrides: Vec<String>,
    /// The `.fmu` to write.
    pub out: PathBuf,
    /// Who controls the plant.
    pub mode: Mode,
    /// The cdylib to put inside (default: `librehabsim_fmu.so` beside the running binary).
    pub library: Option<PathBuf>,
}

/// What was written.
#[derive(Clone, Debug)]
pub struct Written {
    /// The FMU's variables.
    pub layout: Layout,
    /// Paths inside the archive.
    pub files: Vec<String>,
    /// Its size, bytes.
    pub bytes: usize,
}

/// A file of the archive: its path inside it and its contents.
pub type File = (String, Vec<u8>);

/// The cdylib's file name as cargo builds it.
pub const LIBRARY_FILE: &str = "librehabsim_fmu.so";

/// The cdylib beside the running binary.
fn default_library() -> Result<PathBuf> {
    let exe = std::env::current_exe().map_err(|e| Error::Simulation(e.to_string()))?;
    Ok(exe
        .parent()
        .map(|d| d.join(LIBRARY_FILE))
        .unwrap_or_else(|| PathBuf::from(LIBRARY_FILE)))
}

/// Every string of a TOML value that names an existing file relative to the scenario.
fn referenced(scenario: &Scenario, v: &toml::Value, out: &mut Vec<PathBuf>) {
    match v {
        toml::Value::String(s) => {
            let p = scenario.resolve(s);
            if p.is_file() {
                out.push(p);
            }
        }
        toml::Value::Array(a) => a.iter().for_each(|x| referenced(scenario, x, out)),
        toml::Value::Table(t) => t.values().for_each(|x| referenced(scenario, x, out)),
        _ => {}
    }
}

/// The folder holding every path.
fn common_root(paths: &[PathBuf]) -> PathBuf {
    let mut root = paths
        .first()
        .and_then(|p| p.parent())
        .map(Path::to_path_buf)
        .unwrap_or_default();
    for p in paths {
        while !p.starts_with(&root) {
            if !root.pop() {
                break;
            }
        }
    }
    root
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|source| Error::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes the FMU of `req`.
pub fn export(req: &Request) -> Result<Written> {
    let (layout, files) = contents(req)?;
    let bytes = zip::archive(&files).map_err(|m| Error::Write {
        path: req.out.clone(),
        message: m,
    })?;
    crate::record::AtomicFile::new(&req.out)?.write_all(&bytes)?;
    Ok(Written {
        layout,
        files: files.into_iter().map(|(n, _)| n).collect(),
        bytes: bytes.len(),
    })
}

/// The FMU's variables and files (path in the archive, contents) for `req`, not yet zipped
/// (`req.out` unused).
pub fn contents(req: &Request) -> Result<(Layout, Vec<File>)> {
    let scenario = Scenario::load(&req.scenario, &req.overrides)?;
    let prepared = crate::robots::prepare(&scenario)?;
    let layout = Layout::of(&scenario, prepared.as_ref(), req.mode)?;
    if let Some(v) = layout
        .reals
        .iter()
        .find(|v| !description::known_unit(v.signal.unit))
    {
        return Err(Error::Simulation(format!(
            "FMI variable '{}' has unit '{}', which the model description cannot define",
            v.signal.name, v.signal.unit
        )));
    }
    let library = match &req.library {
        Some(p) => p.clone(),
        None => default_library()?,
    };
    if !library.is_file() {
        return Err(Error::Simulation(format!(
            "the FMU's binary {} is missing: build it with `cargo build --release -p rehabsim-fmu` (it lands beside the rehabsim binary), or name it with --library",
            library.display()
        )));
    }
    let table: toml::Value =
        toml::from_str(&scenario.text).map_err(|e| scenario.error(e.to_string()))?;
    let canon = |p: &Path| {
        std::fs::canonicalize(p).map_err(|source| Error::Read {
            path: p.to_path_buf(),
            source,
        })
    };
    let mut paths = vec![canon(&req.scenario)?];
    let mut refs = Vec::new();
    referenced(&scenario, &table, &mut refs);
    for r in refs {
        let c = canon(&r)?;
        if !paths.contains(&c) {
            paths.push(c);
        }
    }
    let root = common_root(&paths);
    let rel = |p: &Path| -> String {
        p.strip_prefix(&root)
            .unwrap_or(p)
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect::<Vec<_>>()
            .join("/")
    };
    let guid = description::guid(&layout, &scenario.text);
    let manifest = Manifest {
        scenario: rel(&paths[0]),
        guid: guid.clone(),
        controller: req.mode.word().into(),
        overrides: req.overrides.clone(),
    };
    let manifest_text = toml::to_string(&manifest).map_err(|e| Error::Simulation(e.to_string()))?;
    let md = description::xml(
        &layout,
        &scenario.meta.name,
        &scenario.meta.description,
        &guid,
    );
    let mut files = vec![
        ("modelDescription.xml".to_string(), md.into_bytes()),
        (
            format!("binaries/linux64/{MODEL_IDENTIFIER}.so"),
            read(&library)?,
        ),
        (format!("resources/{MANIFEST}"), manifest_text.into_bytes()),
    ];
    for p in &paths {
        files.push((format!("resources/{}", rel(p)), read(p)?));
    }
    Ok((layout, files))
}
