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
    /// A config file that cannot be read, parsed or extended (naming the
    /// file; a key's problem is a [`Error::Config`]).
    #[error("{0}")]
    ConfigFile(String),
    /// Flags that do not go together (naming them and the way that works).
    #[error("{0}")]
    Usage(String),
    /// An output folder in a state the command cannot go on from: in use,
    /// another run's, unfinished, or changed since (naming the fix).
    #[error("{0}")]
    Folder(String),
    /// A file of a run that does not hold what this tool writes (no
    /// embedded config, a missing column or row, an unknown value).
    #[error("{0}")]
    Stored(String),
    /// An output file that cannot be written (naming it).
    #[error("{0}")]
    Write(String),
    /// A figure the plotting backend cannot draw.
    #[error("{0}")]
    Plot(String),
    /// Stopped by SIGINT or SIGTERM (the binary exits 130; `--resume`
    /// goes on).
    #[error("interrupted (SIGINT or SIGTERM)")]
    Interrupted,
    /// Anything else, said in words (a worker pool's start, a broken
    /// invariant of the tool itself).
    #[error("{0}")]
    Msg(String),
}

/// Result of library operations.
pub type Result<T> = std::result::Result<T, Error>;

/// An [`Error`] of kind `Kind` (`err!(Folder, "...", ...)`), or an
/// [`Error::Msg`], from a format string.
#[macro_export]
#[doc(hidden)]
macro_rules! err {
    ($kind:ident, $fmt:literal $($arg:tt)*) => {
        $crate::error::Error::$kind(format!($fmt $($arg)*))
    };
    ($($arg:tt)*) => { $crate::error::Error::Msg(format!($($arg)*)) };
}

/// Return an [`Error`] from a format string (kinds as [`err!`]).
#[macro_export]
#[doc(hidden)]
macro_rules! bail {
    ($($arg:tt)*) => { return Err($crate::err!($($arg)*)) };
}
