//! `[[boundary]]` tables ⇒ checked, resolved sweeps.

use super::*;

fn non_empty(v: &[f64], path: &str, key: &str) -> ConfigResult<Vec<f64>> {
    if v.is_empty() || v.iter().any(|x| !x.is_finite()) {
        return Err(ConfigError::new(
            format!("{path}.{key}"),
            "expected a non-empty list of finite numbers",
        ));
    }
    Ok(v.to_vec())
}

/// Check and resolve the `[[boundary]]` tables of `plan` (each named key
/// must be a number of the model, and the sweep's corners valid models).
pub fn sweeps(plan: &StudyPlan) -> ConfigResult<Vec<Sweep>> {
    let mut out = Vec::new();
    for (k, b) in plan.boundaries().iter().enumerate() {
        out.push(sweep(plan, &format!("boundary.{k}"), b)?);
    }
    Ok(out)
}

fn sweep(plan: &StudyPlan, path: &str, b: &RawBoundary) -> ConfigResult<Sweep> {
    let x = (b.x.clone(), non_empty(&b.x_values, path, "x_values")?);
    let y = (b.y.clone(), b.y_min, b.y_max);
    if !(y.1.is_finite() && y.2.is_finite()) || y.2 <= y.1 {
        return Err(ConfigError::new(
            format!("{path}.y_max"),
            format!("y_max {} must exceed y_min {}", y.2, y.1),
        ));
    }
    let (tolerance, scan_points, series) = bisection(b, path)?;
    let criterion = Criterion::parse(b.criterion.as_deref(), path)?;
    let method = method(b, path)?;
    if matches!(method, Method::Adaptive { .. }) {
        let (lo, hi) = min_max(&x.1);
        if hi <= lo {
            return Err(ConfigError::new(
                format!("{path}.x_values"),
                "an adaptive boundary needs at least two different x values: \
                 their smallest and largest bound the square it lands in",
            ));
        }
    }
    let name = b
        .name
        .clone()
        .unwrap_or_else(|| format!("critical {} vs {}", y.0, x.0));
    // `set` may hold any config value (a soil model, a list): applied once
    // to the plan; the swept keys are numbers set per point.
    let fixed = plan.with_set(&b.set, &format!("{path}.set"))?;
    let mut keys = vec![x.0.clone(), y.0.clone()];
    if let Some((k, _)) = &series {
        keys.push(k.clone());
    }
    let builder = fixed
        .case_builder(&keys)
        .map_err(|e| ConfigError::new(path, format!("`{}`: {}", e.key, e.message)))?;
    let held: Vec<(String, f64)> = fixed
        .dispersed_keys()
        .into_iter()
        .filter(|k| !keys.contains(k))
        .filter_map(|k| fixed.number(&k).map(|v| (k, v)))
        .collect();
    let sweep = Sweep {
        name,
        x,
        y,
        series,
        tolerance,
        scan_points,
        criterion,
        method,
        builder,
        plan: fixed,
        keys,
        fixed: held,
    };
    sweep.check_corners(path)?;
    if let Method::Adaptive {
        dispersed: true,
        budget,
        ..
    } = &sweep.method
    {
        Others::new(&sweep.plan, &sweep.keys, *budget, path)
            .map_err(|e| ConfigError::new(path, format!("`{}`: {}", e.key, e.message)))?;
    }
    Ok(sweep)
}

/// Finest bisection tolerance, a fraction of the y range: 20 halvings
/// past the scan; at 1e-16 the bracket could never close (the numbers
/// between its ends run out) and the sweep ran for ever.
pub const MIN_TOLERANCE: f64 = 1e-6;

/// A sweep's bisection settings: its tolerance (a fraction of the y
/// range, default 0.01), its scan points (default 4) and its series.
type Bisection = (f64, usize, Option<(String, Vec<f64>)>);

/// `tolerance`, `scan_points`, `series` and `series_values` of
/// `[[boundary]]` `path`.
fn bisection(b: &RawBoundary, path: &str) -> ConfigResult<Bisection> {
    let tolerance = match b.tolerance {
        None => 0.01,
        Some(t) if (MIN_TOLERANCE..1.0).contains(&t) => t,
        Some(_) => {
            return Err(ConfigError::new(
                format!("{path}.tolerance"),
                format!(
                    "expected a fraction of the y range in [{MIN_TOLERANCE:e}, 1), e.g. 0.01 \
                     (a finer one the bisection cannot reach in double precision)"
                ),
            ))
        }
    };
    let scan_points = match b.scan_points {
        None => 4,
        Some(n) if (2..=100).contains(&n) => n as usize,
        Some(_) => {
            return Err(ConfigError::new(
                format!("{path}.scan_points"),
                "expected an integer from 2 to 100",
            ))
        }
    };
    let series = match (&b.series, &b.series_values) {
        (None, None) => None,
        (Some(k), Some(v)) => Some((k.clone(), non_empty(v, path, "series_values")?)),
        (Some(_), None) => {
            return Err(ConfigError::new(
                format!("{path}.series_values"),
                "required with series: the values of one curve each",
            ))
        }
        (None, Some(_)) => {
            return Err(ConfigError::new(
                format!("{path}.series"),
                "required with series_values: the key they are values of",
            ))
        }
    };
    Ok((tolerance, scan_points, series))
}

pub(super) fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        })
}

/// `method` and the keys that belong to it: each key of the other method
/// is refused by name.
fn method(b: &RawBoundary, path: &str) -> ConfigResult<Method> {
    let count = |v: Option<u64>, key: &str, default: u64, least: u64| match v {
        None => Ok(default as usize),
        Some(n) if n >= least && n <= 100_000 => Ok(n as usize),
        Some(_) => Err(ConfigError::new(
            format!("{path}.{key}"),
            format!("expected an integer from {least} to 100000"),
        )),
    };
    match b.method.as_deref().unwrap_or("sweep") {
        "sweep" => {
            for (set, key) in [
                (b.budget.is_some(), "budget"),
                (b.initial_landings.is_some(), "initial_landings"),
                (b.batch.is_some(), "batch"),
                (b.levels.is_some(), "levels"),
                (b.others.is_some(), "others"),
            ] {
                if set {
                    return Err(ConfigError::new(
                        format!("{path}.{key}"),
                        "belongs to method = \"adaptive\"; a sweep bisects each x value \
                         (remove the key, or set method = \"adaptive\")",
                    ));
                }
            }
            Ok(Method::Sweep)
        }
        "adaptive" => {
            if b.scan_points.is_some() {
                return Err(ConfigError::new(
                    format!("{path}.scan_points"),
                    "belongs to method = \"sweep\"; an adaptive boundary starts from \
                     initial_landings space-filling landings instead",
                ));
            }
            let initial = count(b.initial_landings, "initial_landings", 16, 4)?;
            let budget = count(b.budget, "budget", 200, 1)?;
            if budget < initial {
                return Err(ConfigError::new(
                    format!("{path}.budget"),
                    format!("{budget} landings cannot hold the {initial} initial_landings"),
                ));
            }
            let batch = count(b.batch, "batch", 4, 1)?;
            let dispersed = match b.others.as_deref().unwrap_or("fixed") {
                "fixed" => false,
                "dispersed" => true,
                other => {
                    return Err(ConfigError::new(
                        format!("{path}.others"),
                        format!("unknown {other:?}: expected \"fixed\" or \"dispersed\""),
                    ))
                }
            };
            let levels = b.levels.clone().unwrap_or_else(|| vec![0.5]);
            if levels.is_empty() || levels.iter().any(|l| !(*l > 0.0 && *l < 1.0)) {
                return Err(ConfigError::new(
                    format!("{path}.levels"),
                    "expected failure probabilities strictly between 0 and 1, e.g. [0.5]",
                ));
            }
            Ok(Method::Adaptive {
                initial,
                budget,
                batch,
                levels,
                dispersed,
            })
        }
        other => Err(ConfigError::new(
            format!("{path}.method"),
            format!("unknown method {other:?}: expected \"sweep\" or \"adaptive\""),
        )),
    }
}
