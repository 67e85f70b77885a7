//! Which cells a shard runs, and what identifies a sweep's scenario and build.

use crate::error::{Error, Result};
use std::path::Path;

/// Which part of a grid one process runs: cells `index`, `index + count`, `index + 2 count`...
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// K, from 0.
    pub index: usize,
    /// N, at least 1.
    pub count: usize,
}

impl Shard {
    /// `K/N` (K from 0, below N), or `env`: the array task of a batch scheduler, from
    /// `SLURM_ARRAY_TASK_ID` and `SLURM_ARRAY_TASK_COUNT` (less `SLURM_ARRAY_TASK_MIN`, for
    /// arrays that start at 1), else Kubernetes' `JOB_COMPLETION_INDEX` with `count`
    /// (`--shard-count`).
    pub fn parse(spec: &str, count: Option<usize>) -> Result<Shard> {
        let bad = |message: String| Error::Scenario {
            file: "--shard".into(),
            message,
        };
        if spec == "env" {
            return Self::from_env(&|k| std::env::var(k).ok(), count).map_err(bad);
        }
        let (k, n) = spec
            .split_once('/')
            .ok_or_else(|| bad(format!("'{spec}': expected K/N (K from 0 to N-1) or 'env'")))?;
        let parse = |x: &str, what: &str| {
            x.trim()
                .parse::<usize>()
                .map_err(|_| bad(format!("'{spec}': {what} '{x}' is not a whole number")))
        };
        Self::new(parse(k, "K")?, parse(n, "N")?).map_err(bad)
    }

    fn new(index: usize, count: usize) -> std::result::Result<Shard, String> {
        if count == 0 {
            return Err(format!("{index}/{count}: N must be at least 1"));
        }
        if index >= count {
            return Err(format!(
                "{index}/{count}: K counts from 0 and must be below N (the last shard of {count} is {}/{count})",
                count - 1
            ));
        }
        Ok(Shard { index, count })
    }

    /// The shard of the scheduler's environment (`var` reads a variable).
    pub fn from_env(
        var: &dyn Fn(&str) -> Option<String>,
        count: Option<usize>,
    ) -> std::result::Result<Shard, String> {
        let num = |k: &str| -> std::result::Result<Option<usize>, String> {
            var(k)
                .map(|v| {
                    v.trim()
                        .parse::<usize>()
                        .map_err(|_| format!("{k}='{v}' is not a whole number"))
                })
                .transpose()
        };
        if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let n = match (num("SLURM_ARRAY_TASK_COUNT")?, count) {
                (_, Some(n)) | (Some(n), None) => n,
                (None, None) => return Err(
                    "SLURM_ARRAY_TASK_ID is set but not SLURM_ARRAY_TASK_COUNT: give --shard-count"
                        .into(),
                ),
            };
            let k = id.checked_sub(min).ok_or_else(|| {
                format!("SLURM_ARRAY_TASK_ID={id} is below SLURM_ARRAY_TASK_MIN={min}")
            })?;
            return Self::new(k, n);
        }
        if let Some(k) = num("JOB_COMPLETION_INDEX")? {
            let n = count.ok_or(
                "JOB_COMPLETION_INDEX is set: give the job's completions as --shard-count",
            )?;
            return Self::new(k, n);
        }
        Err("--shard env: neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set".into())
    }

    /// The grid cells (indices in the grid's order) this shard runs.
    pub fn cells(&self, total: usize) -> Vec<usize> {
        (self.index..total).step_by(self.count).collect()
    }

    /// Its file in the output folder.
    pub fn file_name(&self) -> String {
        format!("shard-{}-of-{}.json", self.index, self.count)
    }
}

/// FNV-1a, 64 bits, over the bytes taken eight at a time (little-endian words, the tail
/// byte by byte): a content fingerprint, not a cryptographic hash.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut words = bytes.chunks_exact(8);
    for w in &mut words {
        let mut b = [0u8; 8];
        b.copy_from_slice(w);
        h = (h ^ u64::from_le_bytes(b)).wrapping_mul(PRIME);
    }
    for b in words.remainder() {
        h = (h ^ u64::from(*b)).wrapping_mul(PRIME);
    }
    h
}

/// The scenario's identity: the hash of its file's bytes, and of the sweep file's when the
/// sweep came from one.
pub fn scenario_hash(scenario: &Path, sweep_file: Option<&Path>) -> Result<String> {
    let read = |p: &Path| {
        std::fs::read(p).map_err(|source| Error::Read {
            path: p.to_path_buf(),
            source,
        })
    };
    let mut bytes = read(scenario)?;
    if let Some(f) = sweep_file {
        bytes.extend(read(f)?);
    }
    Ok(format!("{:016x}", fnv1a64(&bytes)))
}

/// This build: rehabsim's version and the fingerprint of the sources it was built from
/// (`build.rs`: every file under `src/`, `Cargo.toml`, `Cargo.lock`, the profile and target).
pub fn build_id() -> String {
    format!(
        "{} {}",
        env!("CARGO_PKG_VERSION"),
        env!("REHABSIM_BUILD_ID")
    )
}
