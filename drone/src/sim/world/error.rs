//! Typed errors of the simulated world: bad scenarios name the offending field.

use std::path::PathBuf;

/// Everything that can go wrong loading a scenario, building a world or rendering it.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// The scenario file could not be read.
    #[error("cannot read scenario {path}: {source}")]
    Io {
        /// The file that failed.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// The scenario is not valid TOML or does not match the schema (the message names the field).
    #[error("scenario {path}: {message}")]
    Parse {
        /// The file (or `<string>` for in-memory text).
        path: PathBuf,
        /// The TOML decoder's message, which names the key and line.
        message: String,
    },
    /// A value is syntactically fine but not allowed (negative height, empty path, ...).
    #[error("scenario field `{field}`: {reason}")]
    Invalid {
        /// Dotted path of the bad field, e.g. `people[1].height_m`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A person photo or mask could not be loaded or cut out.
    #[error("person image {path}: {reason}")]
    Photo {
        /// The image file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// Writing a recorded sequence failed.
    #[error("recording to {path}: {reason}")]
    Record {
        /// The file or directory being written.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// An OpenCV call failed (a bug or an out-of-memory condition, never bad input).
    #[error("opencv: {0}")]
    OpenCv(#[from] opencv::Error),
}

impl WorldError {
    /// Shorthand for a validation error on `field`.
    pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        WorldError::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }
}
