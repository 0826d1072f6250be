//! Errors of scenario loading and validation: each names the file, the field and the value.

use crate::env::EnvError;
use std::path::PathBuf;
use thiserror::Error;

/// A scenario that cannot be planned.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The scenario file could not be read.
    #[error("{}: cannot read scenario file: {cause}", path.display())]
    Io {
        /// The scenario file.
        path: PathBuf,
        /// The operating system's reason.
        cause: std::io::Error,
    },
    /// Neither .toml nor .json.
    #[error("{}: unknown scenario format; use a .toml or .json file, or a built-in name ({})", path.display(), super::builtin::NAMES.join(", "))]
    UnknownFormat {
        /// The scenario file.
        path: PathBuf,
    },
    /// Syntax error, a missing key, an unknown key or a wrong type.
    #[error("{}: {message}", path.display())]
    Parse {
        /// The scenario file.
        path: PathBuf,
        /// The parser's message (it names the key and, for TOML, the line).
        message: String,
    },
    /// A value that parses but cannot be planned with.
    #[error("{source_name}: {field} = {value}: {reason}")]
    Invalid {
        /// The scenario file or built-in name.
        source_name: String,
        /// The offending key.
        field: String,
        /// Its value.
        value: String,
        /// Why it is rejected, and what would be accepted.
        reason: String,
    },
    /// The mesh could not be loaded.
    #[error(transparent)]
    Env(#[from] EnvError),
}
