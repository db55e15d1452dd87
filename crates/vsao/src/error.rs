//! Typed errors of the library. The CLI turns each into one line and a non-zero exit.

use std::path::PathBuf;

/// Everything that can go wrong in vsao, from a malformed file to a lost GPU device.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene file could not be read or parsed.
    #[error("{path}: {reason}")]
    Load { path: PathBuf, reason: String },
    /// A scene was built, but its content is unusable (empty, NaN, bad indices).
    #[error("invalid scene: {0}")]
    Scene(String),
    /// A setting or flag is outside its accepted range.
    #[error("invalid setting: {0}")]
    Setting(String),
    /// No GPU adapter could be found or a device could not be created.
    #[error("no usable GPU adapter: {0}")]
    Adapter(String),
    /// The adapter lacks a feature or limit that a pass needs.
    #[error("the GPU adapter {adapter:?} lacks {missing}")]
    Unsupported { adapter: String, missing: String },
    /// The GPU reported an error (out of memory, validation, device lost).
    #[error("GPU error: {0}")]
    Gpu(String),
    /// A window could not be opened or drawn into (`vsao view`).
    #[error("{0}")]
    Window(String),
    /// An image or data file could not be written or read.
    #[error("{path}: {reason}")]
    Io { path: PathBuf, reason: String },
}

impl Error {
    pub(crate) fn load(path: impl Into<PathBuf>, reason: impl std::fmt::Display) -> Self {
        Error::Load { path: path.into(), reason: reason.to_string() }
    }
    pub(crate) fn io(path: impl Into<PathBuf>, reason: impl std::fmt::Display) -> Self {
        Error::Io { path: path.into(), reason: reason.to_string() }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
