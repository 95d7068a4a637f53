//! One error type for the whole library, grouped by category as in image-rs.

use std::path::PathBuf;

/// Everything that can go wrong in parvo. Every variant that concerns a file
/// names it; scene errors also name the line or field.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A file's contents could not be decoded (truncated, corrupt, malformed).
    #[error("{}: cannot decode: {message}", path.display())]
    Decoding {
        /// The file concerned.
        path: PathBuf,
        /// What went wrong, and where in the file if known.
        message: String,
    },
    /// An image could not be encoded or written.
    #[error("{}: cannot encode: {message}", path.display())]
    Encoding {
        /// The file concerned.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A value passed by the caller is out of its domain (NaN, zero size, ...).
    #[error("invalid parameter: {0}")]
    Parameter(String),
    /// A request would exceed a configured resource limit.
    #[error("limit exceeded: {0}")]
    Limits(String),
    /// A feature or format that parvo does not support.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// The caller cancelled the work (see `RenderOptions::cancel`).
    #[error("cancelled")]
    Cancelled,
    /// A scene, material or asset description is invalid.
    #[error("{}{}: {message}", path.display(), location.as_deref().map(|l| format!(":{l}")).unwrap_or_default())]
    Scene {
        /// The file concerned (may be empty for scenes built in code).
        path: PathBuf,
        /// Line, field or element, e.g. `"12: materials.brick.shininess"`.
        location: Option<String>,
        /// What was expected.
        message: String,
    },
}

/// Result type of the library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// A decoding error on `path`.
    pub fn decoding(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Decoding {
            path: path.into(),
            message: message.into(),
        }
    }

    /// An encoding error on `path`.
    pub fn encoding(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Encoding {
            path: path.into(),
            message: message.into(),
        }
    }

    /// A scene error on `path` at `location`.
    pub fn scene(
        path: impl Into<PathBuf>,
        location: Option<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Scene {
            path: path.into(),
            location,
            message: message.into(),
        }
    }
}
