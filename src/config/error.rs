//! Errors for people: every config or input problem names the key path and
//! says what is expected.

use thiserror::Error;

/// A config, flag or value that cannot be turned into a model.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("`{key}`: {message}")]
pub struct ConfigError {
    /// Dotted key path, e.g. `gear.leg.main_strut.stiffness_n_per_m`.
    pub key: String,
    /// What is wrong and what is expected.
    pub message: String,
}

impl ConfigError {
    /// An error at `key`.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        ConfigError {
            key: key.into(),
            message: message.into(),
        }
    }
}

/// Result of config handling.
pub type ConfigResult<T> = Result<T, ConfigError>;
