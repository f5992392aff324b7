//! The checks every validated value goes through, each naming its key.

use nalgebra::Vector3;

use super::error::{ConfigError, ConfigResult};

pub(super) fn positive(key: &str, v: f64) -> ConfigResult<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ConfigError::new(
            key,
            format!("must be a positive number, got {v}"),
        ))
    }
}

pub(super) fn non_negative(key: &str, v: f64) -> ConfigResult<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(ConfigError::new(
            key,
            format!("must be zero or positive, got {v}"),
        ))
    }
}

pub(super) fn finite(key: &str, v: f64) -> ConfigResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ConfigError::new(
            key,
            format!("must be a finite number, got {v}"),
        ))
    }
}

pub(super) fn require(key: &str, v: Option<f64>, model: &str) -> ConfigResult<f64> {
    v.ok_or_else(|| ConfigError::new(key, format!("required by soil.model = \"{model}\"")))
}

pub(super) fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// A config's `name` names its output folder (`envelopes/<name>`): a plain
/// file name, so a run never writes outside the folder it was given.
pub fn plain_name(key: &str, name: &str) -> ConfigResult<()> {
    let plain = !name.is_empty()
        && name != "."
        && name != ".."
        && !name.contains(['/', '\\', '\0'])
        && name.trim() == name;
    if plain {
        Ok(())
    } else {
        Err(ConfigError::new(
            key,
            format!(
                "{name:?} is not a plain file name: it names the output folder \
                 envelopes/<name>, so it takes no path separator, no `..` and no \
                 surrounding spaces (e.g. name = \"mars-lander\"; --out sets another folder)"
            ),
        ))
    }
}
