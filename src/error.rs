//! The library's error type. Every error names the file, the key or element, and what was
//! expected, so that the CLI can print it once and exit non-zero.

use std::path::PathBuf;

/// Any failure the library reports. Messages are complete sentences for a user.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read.
    #[error("{}: cannot read file: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// A URDF file is malformed or describes something rehabsim cannot simulate.
    #[error("{file}: {message}")]
    Urdf {
        /// The URDF file (or `<string>` when parsed from memory).
        file: String,
        /// What is wrong, naming the element.
        message: String,
    },
    /// A scenario file is malformed, has unknown keys or non-physical values.
    #[error("{file}: {message}")]
    Scenario {
        /// The scenario file (or `<string>`).
        file: String,
        /// What is wrong, naming the key.
        message: String,
    },
    /// An output file could not be written.
    #[error("{}: cannot write output: {message}", path.display())]
    Write {
        /// The output file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The simulation produced non-finite values or otherwise failed.
    #[error("simulation failed: {0}")]
    Simulation(String),
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
