//! Gives the binary an identity of what it was built from, `REHABSIM_BUILD_ID`: the FNV-1a 64
//! of every file under `src/` (by path, in sorted order), of `Cargo.toml` and `Cargo.lock`,
//! and of the profile and target. Sharded sweeps compare it so that shards built from
//! different sources are not merged (`src/sweep/`).

use std::path::{Path, PathBuf};

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                files(&p, out);
            } else {
                out.push(p);
            }
        }
    }
}

fn main() {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h = (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    let mut list = Vec::new();
    files(Path::new("src"), &mut list);
    list.push(PathBuf::from("Cargo.toml"));
    list.push(PathBuf::from("Cargo.lock"));
    list.sort();
    for p in &list {
        eat(p.to_string_lossy().as_bytes());
        eat(&std::fs::read(p).unwrap_or_default());
    }
    for var in ["PROFILE", "TARGET", "OPT_LEVEL"] {
        eat(std::env::var(var).unwrap_or_default().as_bytes());
    }
    println!("cargo:rustc-env=REHABSIM_BUILD_ID={h:016x}");
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=Cargo.toml");
    println!("cargo:rerun-if-changed=Cargo.lock");
}
