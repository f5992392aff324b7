//! The library's error: what a command reports when a run cannot go on.
//! Config and input problems keep their key ([`ConfigError`]); everything
//! else says what failed. Only the binary turns these into `anyhow`
//! messages and exit codes.

use crate::config::error::ConfigError;

/// Why a library operation failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A config, flag or value problem (exit 2), naming the key.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A file operation, naming it and its path.
    #[error(transparent)]
    File(#[from] crate::io::fs::FileError),
    /// Another I/O error (a pipe, a thread).
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// Reading or writing Parquet.
    #[error(transparent)]
    Parquet(#[from] parquet::errors::ParquetError),
    /// Building Arrow arrays.
    #[error(transparent)]
    Arrow(#[from] arrow::error::ArrowError),
    /// JSON of a manifest or progress file.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// A config file that is not TOML.
    #[error(transparent)]
    Toml(#[from] toml::de::Error),
    /// A worker pool that could not start.
    #[error(transparent)]
    Threads(#[from] rayon::ThreadPoolBuildError),
    /// Anything else, said in words.
    #[error("{0}")]
    Msg(String),
}

/// Result of library operations.
pub type Result<T> = std::result::Result<T, Error>;

/// An [`Error::Msg`] from a format string.
#[macro_export]
#[doc(hidden)]
macro_rules! err {
    ($($arg:tt)*) => { $crate::error::Error::Msg(format!($($arg)*)) };
}

/// Return an [`Error::Msg`] from a format string.
#[macro_export]
#[doc(hidden)]
macro_rules! bail {
    ($($arg:tt)*) => { return Err($crate::err!($($arg)*)) };
}
