//! Observers that write a run's [`Trace`](crate::trace::Trace) to files: Rerun `.rrd` and CSV.
//!
//! Every writer writes to `<file>.partial` and renames it into place only once the file is
//! complete, so an interrupted or failed run never leaves a file that looks finished.

pub mod csv;
pub mod rerun;

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// A file being written: `<path>.partial` until [`AtomicFile::commit`].
pub struct AtomicFile {
    target: PathBuf,
    partial: PathBuf,
    committed: bool,
}

impl AtomicFile {
    /// Prepares to write `target`; fails early when its folder does not exist.
    pub fn new(target: &Path) -> Result<Self> {
        let parent = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if !parent.is_dir() {
            return Err(Error::Write {
                path: target.to_path_buf(),
                message: format!("folder {} does not exist", parent.display()),
            });
        }
        if target.is_dir() {
            return Err(Error::Write {
                path: target.to_path_buf(),
                message: "is a folder".into(),
            });
        }
        let mut partial = target.as_os_str().to_owned();
        partial.push(".partial");
        Ok(Self {
            target: target.to_path_buf(),
            partial: PathBuf::from(partial),
            committed: false,
        })
    }

    /// Where to write until commit.
    pub fn partial_path(&self) -> &Path {
        &self.partial
    }

    /// The final path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Writes `bytes` to the partial file and commits it.
    pub fn write_all(self, bytes: &[u8]) -> Result<()> {
        std::fs::write(&self.partial, bytes).map_err(|e| Error::Write {
            path: self.target.clone(),
            message: e.to_string(),
        })?;
        self.commit()
    }

    /// Moves the partial file into place.
    pub fn commit(mut self) -> Result<()> {
        std::fs::rename(&self.partial, &self.target).map_err(|e| Error::Write {
            path: self.target.clone(),
            message: e.to_string(),
        })?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}
