//! Validation of `body.output_points` and `body.flexible` into the
//! flexible body's modes ([`crate::physics::flexible`]).

use nalgebra::Vector3;

use super::error::{ConfigError, ConfigResult};
use super::{RawBody, RawMode};
use crate::physics::flexible::{Flexible, Mode, OutputPoint, MAX_MODES, MAX_POINTS};

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

fn finite(key: &str, a: &[f64; 3]) -> ConfigResult<Vector3<f64>> {
    if a.iter().all(|x| x.is_finite()) {
        Ok(v3(*a))
    } else {
        Err(ConfigError::new(key, "must be three finite numbers"))
    }
}

/// Validate `body.output_points` and `body.flexible` for `legs` legs and
/// step `dt`; the modes only when `enabled`.
pub fn build(
    b: &RawBody,
    legs: usize,
    dt: f64,
) -> ConfigResult<(Vec<OutputPoint>, Option<Flexible>)> {
    if b.output_points.len() > MAX_POINTS {
        return Err(ConfigError::new(
            "body.output_points",
            format!(
                "at most {MAX_POINTS} output points, got {}",
                b.output_points.len()
            ),
        ));
    }
    let mut outputs = Vec::with_capacity(b.output_points.len());
    for (k, p) in b.output_points.iter().enumerate() {
        let key = format!("body.output_points.{k}");
        let ok = !p.name.is_empty()
            && p.name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !ok {
            return Err(ConfigError::new(
                format!("{key}.name"),
                "must be a non-empty name of letters, digits and _ (it names Parquet columns)",
            ));
        }
        if outputs.iter().any(|o: &OutputPoint| o.name == p.name) || p.name == "cg" {
            return Err(ConfigError::new(
                format!("{key}.name"),
                format!(
                    "\"{}\" is taken: output point names must be unique and not \"cg\"",
                    p.name
                ),
            ));
        }
        outputs.push(OutputPoint {
            name: p.name.clone(),
            position_m: finite(&format!("{key}.position_m"), &p.position_m)?,
            over_g: p.over_g,
        });
    }
    let Some(f) = &b.flexible else {
        return Ok((outputs, None));
    };
    if f.modes.len() > MAX_MODES {
        return Err(ConfigError::new(
            "body.flexible.modes",
            format!("at most {MAX_MODES} modes, got {}", f.modes.len()),
        ));
    }
    let mut modes = Vec::with_capacity(f.modes.len());
    for (i, m) in f.modes.iter().enumerate() {
        modes.push(mode(
            &format!("body.flexible.modes.{i}"),
            m,
            legs,
            outputs.len(),
            dt,
        )?);
    }
    if f.enabled && modes.is_empty() {
        return Err(ConfigError::new(
            "body.flexible.modes",
            "enabled with no modes: add [[body.flexible.modes]] or set enabled = false",
        ));
    }
    Ok((outputs, f.enabled.then_some(Flexible { modes })))
}

fn mode(key: &str, m: &RawMode, legs: usize, outputs: usize, dt: f64) -> ConfigResult<Mode> {
    if !(m.frequency_hz.is_finite() && m.frequency_hz > 0.0) {
        return Err(ConfigError::new(
            format!("{key}.frequency_hz"),
            format!("must be a positive frequency in Hz, got {}", m.frequency_hz),
        ));
    }
    if !(m.damping_ratio.is_finite() && (0.0..1.0).contains(&m.damping_ratio)) {
        return Err(ConfigError::new(
            format!("{key}.damping_ratio"),
            format!(
                "must be at least 0 and below 1 (underdamped), got {}",
                m.damping_ratio
            ),
        ));
    }
    let count = |name: &str, n: usize, want: usize, what: &str| -> ConfigResult<()> {
        if n == want {
            Ok(())
        } else {
            Err(ConfigError::new(
                format!("{key}.{name}"),
                format!("needs one entry per {what} ({want}), got {n}"),
            ))
        }
    };
    count("main_attach_shape", m.main_attach_shape.len(), legs, "leg")?;
    count("drag_attach_shape", m.drag_attach_shape.len(), legs, "leg")?;
    if m.output_shape.len() > outputs {
        return Err(ConfigError::new(
            format!("{key}.output_shape"),
            format!(
                "{} entries for {outputs} output points (body.output_points)",
                m.output_shape.len()
            ),
        ));
    }
    let mut out = Mode::new(
        2.0 * std::f64::consts::PI * m.frequency_hz,
        m.damping_ratio,
        dt,
    );
    for (l, p) in m.main_attach_shape.iter().enumerate() {
        out.main
            .push(finite(&format!("{key}.main_attach_shape.{l}"), p)?);
    }
    for (l, [a, b]) in m.drag_attach_shape.iter().enumerate() {
        let k = format!("{key}.drag_attach_shape.{l}");
        out.drag.push([finite(&k, a)?, finite(&k, b)?]);
    }
    for k in 0..outputs {
        out.outputs.push(match m.output_shape.get(k) {
            Some(p) => finite(&format!("{key}.output_shape.{k}"), p)?,
            None => Vector3::zeros(),
        });
    }
    Ok(out)
}
