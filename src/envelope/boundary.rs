//! Direct boundary sweeps: for each `x` value (and each value of an
//! optional series key, e.g. one curve per downhill orientation) find the
//! critical `y` at which landings start to fail, by a coarse scan from below
//! and bisection, every other input at its configured or named value.
//!
//! The scan reports the *first failure from below*: `y` is scanned at
//! `scan_points` evenly spaced values; the bracket is the last safe point
//! below the first failing one, bisected to `tolerance × (y_max − y_min)`.
//! A scan point above the first failure that is safe again flags the curve
//! `non_monotonic`; `fails_at_min` and `safe_at_max` flag ends that never
//! bracket.
//!
//! `method = "adaptive"` instead lands over the whole square of x (from the
//! smallest to the largest x value) and y where a classifier of failure is
//! least sure ([`crate::stats::adaptive`]), and reports the contour at each x value
//! with its uncertainty band.

use std::path::Path;
use std::sync::Arc;

use arrow::array::{ArrayRef, BooleanArray, Float64Array, StringArray, UInt64Array};
use arrow::datatypes::{DataType, Field, Schema};
use rayon::prelude::*;

use super::Criterion;
use crate::config::case::CaseBuilder;
use crate::config::error::{ConfigError, ConfigResult};
use crate::config::{self, Document, RawBoundary};
use crate::io::parquet::with_unit;
use crate::landing::outcome::LandingResult;
use crate::landing::simulate;

/// One `[[boundary]]` table.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// Name.
    pub name: String,
    /// The swept key and its values.
    pub x: (String, Vec<f64>),
    /// The key whose critical value is sought, and its range.
    pub y: (String, f64, f64),
    /// Optional series: one curve per value of this key.
    pub series: Option<(String, Vec<f64>)>,
    /// Bisection tolerance as a fraction of the y range.
    pub tolerance: f64,
    /// Points of the coarse scan from below.
    pub scan_points: usize,
    /// Failure criterion.
    pub criterion: Criterion,
    /// Bisection per x value, or the adaptive design.
    pub method: Method,
    /// The config with `set` applied, and the x, y (and series) keys
    /// resolved to their numbers.
    builder: CaseBuilder,
    /// The config with `set` applied.
    doc: Document,
    /// The x, y (and series) keys.
    keys: Vec<String>,
    /// The campaign's other dispersed keys and the configured values the
    /// sweep holds them at (its fixed conditions).
    pub fixed: Vec<(String, f64)>,
}

/// How a `[[boundary]]` finds its curve.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// Scan and bisection per x value.
    Sweep,
    /// The classifier-guided design: its start, budget, batch and levels
    /// (the tolerance is the sweep's).
    Adaptive {
        /// Landings of the space-filling start.
        initial: usize,
        /// Most landings per design (per series value).
        budget: usize,
        /// Landings per round.
        batch: usize,
        /// Failure-probability levels.
        levels: Vec<f64>,
        /// Each landing draws the other dispersed inputs.
        dispersed: bool,
    },
}

/// The other dispersed inputs of an adaptive design's landings: design
/// landing `i` takes campaign case `i`'s values of them (and its rocks and
/// craters), with the design's two inputs (and series) set on top.
struct Others {
    campaign: crate::campaign::Campaign,
    builder: CaseBuilder,
    /// The design's own keys (x, y and the series).
    own: usize,
}

impl Others {
    fn new(doc: &Document, keys: &[String], budget: usize, path: &str) -> ConfigResult<Others> {
        let mut doc = doc.clone();
        if let Some(t) = doc
            .table
            .get_mut("dispersions")
            .and_then(|v| v.as_table_mut())
        {
            for k in keys {
                t.remove(k);
            }
        }
        let ov = crate::campaign::Overrides {
            samples: Some(budget as u64),
            fixed_sets: true,
            ..Default::default()
        };
        let campaign = crate::campaign::Campaign::new(doc.clone(), &ov)?;
        if campaign.cases < budget as u64 {
            return Err(ConfigError::new(
                format!("{path}.others"),
                format!(
                    "the campaign's sampler gives {} cases, fewer than the budget of {budget}: \
                     use sampler \"random\", \"lhs\" or \"sobol\"",
                    campaign.cases
                ),
            ));
        }
        let mut all = keys.to_vec();
        all.extend(campaign.spec.dims.iter().map(|d| d.key.clone()));
        let builder = CaseBuilder::new(&doc, &all)?;
        Ok(Others {
            campaign,
            builder,
            own: keys.len(),
        })
    }

    /// The model of design landing `id` with the design's keys `set`.
    fn model(&self, id: u64, set: &[(usize, f64)]) -> ConfigResult<crate::Model> {
        let mut all = set.to_vec();
        let inputs = self.campaign.case_inputs(id);
        all.extend(inputs.iter().enumerate().map(|(j, v)| (self.own + j, *v)));
        let mut model = self.builder.model_with(&all)?;
        model.place_features(self.campaign.spec.seed, id);
        Ok(model)
    }
}

/// One point of a boundary curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// `sweep` (direct bisection), `adaptive` (classifier-guided design)
    /// or `monte_carlo` (from an envelope).
    pub method: &'static str,
    /// Failure-probability level of a Monte Carlo or adaptive boundary
    /// (NaN: sweep).
    pub level: f64,
    /// Sweep or envelope name.
    pub boundary: String,
    /// Series key ("" without).
    pub series: String,
    /// Series value (NaN without).
    pub series_value: f64,
    /// X key.
    pub x: String,
    /// X value.
    pub x_value: f64,
    /// Y key.
    pub y: String,
    /// Critical y: midpoint of the final bracket (NaN if never failing);
    /// adaptive: the contour's first crossing from below.
    pub y_critical: f64,
    /// Highest y found safe below the first failure (adaptive: the bottom
    /// of the contour's band).
    pub y_safe: f64,
    /// Lowest y found failing (adaptive: the top of the band).
    pub y_fail: f64,
    /// Bottom of the failing band: the lowest failing y found (sweeps; a
    /// Monte Carlo boundary repeats `y_fail`).
    pub y_lowest_fail: f64,
    /// Top of the band: the highest safe y found, above `y_lowest_fail`
    /// where the outcome is not monotonic (NaN: none safe).
    pub y_highest_safe: f64,
    /// Landings simulated. An adaptive design's landings are counted on
    /// the rows of its first level, each landing on its nearest x value, so
    /// that the column sums to the landings run.
    pub landings: u64,
    /// A safe scan point above the first failure.
    pub non_monotonic: bool,
    /// Fails already at `y_min`.
    pub fails_at_min: bool,
    /// Safe up to `y_max`.
    pub safe_at_max: bool,
    /// Criterion name.
    pub criterion: &'static str,
}

fn non_empty(v: &[f64], path: &str, key: &str) -> ConfigResult<Vec<f64>> {
    if v.is_empty() || v.iter().any(|x| !x.is_finite()) {
        return Err(ConfigError::new(
            format!("{path}.{key}"),
            "expected a non-empty list of finite numbers",
        ));
    }
    Ok(v.to_vec())
}

/// Check and resolve the `[[boundary]]` tables of `doc` (each named key
/// must be a number of the model, and the sweep's corners valid models).
pub fn sweeps(doc: &Document) -> ConfigResult<Vec<Sweep>> {
    let raw = doc.raw()?;
    let mut out = Vec::new();
    for (k, b) in raw.boundary.iter().enumerate() {
        out.push(sweep(doc, &format!("boundary.{k}"), b)?);
    }
    Ok(out)
}

fn sweep(doc: &Document, path: &str, b: &RawBoundary) -> ConfigResult<Sweep> {
    let x = (b.x.clone(), non_empty(&b.x_values, path, "x_values")?);
    let y = (b.y.clone(), b.y_min, b.y_max);
    if !(y.1.is_finite() && y.2.is_finite()) || y.2 <= y.1 {
        return Err(ConfigError::new(
            format!("{path}.y_max"),
            format!("y_max {} must exceed y_min {}", y.2, y.1),
        ));
    }
    let tolerance = match b.tolerance {
        None => 0.01,
        Some(t) if t > 0.0 && t < 1.0 => t,
        Some(_) => {
            return Err(ConfigError::new(
                format!("{path}.tolerance"),
                "expected a fraction of the y range in (0, 1), e.g. 0.01",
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
    // to the document; the swept keys are numbers set per point.
    let mut fixed = doc.clone();
    for (k, v) in &b.set {
        config::set_path(&mut fixed.table, k, v.clone())
            .map_err(|e| ConfigError::new(format!("{path}.set.{k}"), e.message))?;
    }
    let mut keys = vec![x.0.clone(), y.0.clone()];
    if let Some((k, _)) = &series {
        keys.push(k.clone());
    }
    let builder = CaseBuilder::new(&fixed, &keys)
        .map_err(|e| ConfigError::new(path, format!("`{}`: {}", e.key, e.message)))?;
    let raw = fixed.raw()?;
    let held: Vec<(String, f64)> = raw
        .dispersions
        .keys()
        .filter(|k| !keys.contains(k))
        .filter_map(|k| raw.number(k).map(|v| (k.clone(), v)))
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
        doc: fixed,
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
        Others::new(&sweep.doc, &sweep.keys, *budget, path)
            .map_err(|e| ConfigError::new(path, format!("`{}`: {}", e.key, e.message)))?;
    }
    Ok(sweep)
}

fn min_max(v: &[f64]) -> (f64, f64) {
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

impl Sweep {
    /// Every corner of the sweep (ends of x and y, every series value) must
    /// give a valid model.
    fn check_corners(&self, path: &str) -> ConfigResult<()> {
        let xs = [self.x.1[0], self.x.1[self.x.1.len() - 1]];
        let ss: Vec<Option<f64>> = match &self.series {
            Some((_, v)) => v.iter().map(|s| Some(*s)).collect(),
            None => vec![None],
        };
        for xv in xs {
            for yv in [self.y.1, self.y.2] {
                for sv in &ss {
                    self.model(xv, yv, *sv).map_err(|e| {
                        ConfigError::new(
                            path,
                            format!(
                                "at {} = {xv}, {} = {yv}: `{}`: {}",
                                self.x.0, self.y.0, e.key, e.message
                            ),
                        )
                    })?;
                }
            }
        }
        Ok(())
    }

    /// The model of one sweep point.
    pub fn model(&self, x: f64, y: f64, series: Option<f64>) -> ConfigResult<crate::Model> {
        let mut set = vec![(0, x), (1, y)];
        if let Some(s) = series {
            set.push((2, s));
        }
        self.builder.model_with(&set)
    }

    fn fails(&self, r: &LandingResult) -> bool {
        self.criterion.fails(r)
    }

    /// Landings of the whole sweep at most: per point the scan plus the
    /// bisection of one scan interval, `(n − 1)` intervals down to the
    /// tolerance, i.e. `⌈log2(1 / ((n − 1) tol))⌉` halvings.
    pub fn landings(&self) -> u64 {
        let curves = self.series.as_ref().map_or(1, |s| s.1.len()) as u64;
        if let Method::Adaptive { budget, .. } = &self.method {
            return curves * *budget as u64;
        }
        let points = self.x.1.len() * self.series.as_ref().map_or(1, |s| s.1.len());
        let interval = 1.0 / (self.scan_points.max(2) - 1) as f64;
        let halvings = (interval / self.tolerance).log2().ceil().max(0.0) as u64;
        points as u64 * (self.scan_points as u64 + halvings)
    }

    /// One curve point: [`search`] of this sweep's y range at `x`.
    pub fn point(&self, x: f64, series: Option<f64>) -> crate::Result<Point> {
        let mut landings = 0u64;
        let fails_at = |y: f64| -> crate::Result<bool> {
            landings += 1;
            let model = self.model(x, y, series)?;
            Ok(self.fails(&simulate(&model, None)))
        };
        let b = search(
            (self.y.1, self.y.2),
            self.scan_points,
            self.tolerance,
            fails_at,
        )?;
        Ok(Point {
            method: "sweep",
            level: f64::NAN,
            boundary: self.name.clone(),
            series: self.series.as_ref().map_or(String::new(), |s| s.0.clone()),
            series_value: series.unwrap_or(f64::NAN),
            x: self.x.0.clone(),
            x_value: x,
            y: self.y.0.clone(),
            y_critical: b.critical,
            y_safe: b.safe,
            y_fail: b.fail,
            y_lowest_fail: b.lowest_fail,
            y_highest_safe: b.highest_safe,
            landings,
            non_monotonic: b.non_monotonic,
            fails_at_min: b.fails_at_min,
            safe_at_max: b.safe_at_max,
            criterion: self.criterion.name(),
        })
    }

    /// The adaptive design of one curve (series value), each round's
    /// landings in parallel; its rows per level and x value.
    fn adaptive(&self, series: Option<f64>) -> crate::Result<Vec<Point>> {
        let Method::Adaptive {
            initial,
            budget,
            batch,
            levels,
            dispersed,
        } = &self.method
        else {
            unreachable!("adaptive() of a sweep");
        };
        let (x0, x1) = min_max(&self.x.1);
        let (y0, y1) = (self.y.1, self.y.2);
        let xs: Vec<f64> = self.x.1.iter().map(|x| (x - x0) / (x1 - x0)).collect();
        let settings = crate::stats::adaptive::Settings {
            initial: *initial,
            budget: *budget,
            batch: *batch,
            tolerance: self.tolerance,
            levels: levels.clone(),
            seed: 0,
            noisy: *dispersed,
        };
        let others = if *dispersed {
            Some(Others::new(&self.doc, &self.keys, *budget, &self.name)?)
        } else {
            None
        };
        // Design landing `i` is campaign case `i` for the other inputs.
        let mut landed = 0u64;
        let found = crate::stats::adaptive::run(&settings, &xs, |pts| {
            let first = landed;
            landed += pts.len() as u64;
            pts.par_iter()
                .enumerate()
                .map(|(k, z)| {
                    let (xv, yv) = (x0 + z[0] * (x1 - x0), y0 + z[1] * (y1 - y0));
                    let model = match &others {
                        None => self.model(xv, yv, series)?,
                        Some(o) => {
                            let mut set = vec![(0, xv), (1, yv)];
                            set.extend(series.map(|s| (2, s)));
                            o.model(first + k as u64, &set)?
                        }
                    };
                    Ok(self.fails(&simulate(&model, None)))
                })
                .collect::<crate::Result<Vec<bool>>>()
        })?;
        // Each landing counted on its nearest column.
        let mut per_column = vec![0u64; xs.len()];
        for l in &found.design {
            let j = l.column.unwrap_or_else(|| {
                (0..xs.len())
                    .min_by(|a, b| (xs[*a] - l.z[0]).abs().total_cmp(&(xs[*b] - l.z[0]).abs()))
                    .unwrap_or(0)
            });
            per_column[j] += 1;
        }
        let y = |v: f64| y0 + v * (y1 - y0);
        let mut out = Vec::new();
        for (k, (level, crossings)) in found.contours.iter().enumerate() {
            for (j, c) in crossings.iter().enumerate() {
                out.push(Point {
                    method: "adaptive",
                    level: *level,
                    boundary: self.name.clone(),
                    series: self.series.as_ref().map_or(String::new(), |s| s.0.clone()),
                    series_value: series.unwrap_or(f64::NAN),
                    x: self.x.0.clone(),
                    x_value: self.x.1[j],
                    y: self.y.0.clone(),
                    y_critical: y(c.critical),
                    y_safe: y(c.lower),
                    y_fail: y(c.upper),
                    y_lowest_fail: y(c.upper),
                    y_highest_safe: y(c.lower),
                    landings: if k == 0 { per_column[j] } else { 0 },
                    non_monotonic: c.non_monotonic,
                    fails_at_min: c.fails_at_min,
                    safe_at_max: c.safe_at_max,
                    criterion: self.criterion.name(),
                });
            }
        }
        Ok(out)
    }

    /// Every point of the sweep, in parallel.
    pub fn run(&self) -> crate::Result<Vec<Point>> {
        let series: Vec<Option<f64>> = match &self.series {
            Some((_, v)) => v.iter().map(|s| Some(*s)).collect(),
            None => vec![None],
        };
        if matches!(self.method, Method::Adaptive { .. }) {
            let mut out = Vec::new();
            for s in series {
                out.extend(self.adaptive(s)?);
            }
            return Ok(out);
        }
        let jobs: Vec<(Option<f64>, f64)> = series
            .iter()
            .flat_map(|s| self.x.1.iter().map(move |x| (*s, *x)))
            .collect();
        jobs.par_iter().map(|(s, x)| self.point(*x, *s)).collect()
    }
}

/// What [`search`] found on one line of y.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bracket {
    /// Midpoint of the lower crossing's final bracket (NaN: never fails).
    pub critical: f64,
    /// Safe end of the lower crossing's bracket.
    pub safe: f64,
    /// Failing end of the lower crossing's bracket.
    pub fail: f64,
    /// Lowest failing value found (the bottom of the failing band).
    pub lowest_fail: f64,
    /// Highest safe value found (above `lowest_fail` when the outcome is not
    /// monotonic: the top of the band within which the verdict flips).
    pub highest_safe: f64,
    /// A safe value lies above a failing one.
    pub non_monotonic: bool,
    /// Fails already at the bottom of the range.
    pub fails_at_min: bool,
    /// Safe up to the top of the range.
    pub safe_at_max: bool,
}

/// Scan `[lo, hi]` at `n` points from below, then bisect the first
/// safe-to-failing interval down to `tol (hi − lo)` (the lower crossing).
/// Where a scan point above the first failure is safe, the outcome is not
/// monotonic: the interval from the last safe scan point to the failing one
/// above it (if any) is bisected too, so that the band between the lowest
/// failing and the highest safe value is reported, not one crossing.
pub fn search(
    (lo, hi): (f64, f64),
    n: usize,
    tol: f64,
    mut fails_at: impl FnMut(f64) -> crate::Result<bool>,
) -> crate::Result<Bracket> {
    let grid: Vec<f64> = (0..n)
        .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
        .collect();
    let mut outcome = Vec::with_capacity(n);
    for y in &grid {
        outcome.push(fails_at(*y)?);
    }
    let nan = f64::NAN;
    let mut b = Bracket {
        critical: nan,
        safe: nan,
        fail: nan,
        lowest_fail: nan,
        highest_safe: nan,
        non_monotonic: false,
        fails_at_min: false,
        safe_at_max: false,
    };
    let mut bisect = |mut safe: f64, mut fail: f64| -> crate::Result<(f64, f64)> {
        while (fail - safe).abs() > tol * (hi - lo) {
            let mid = 0.5 * (safe + fail);
            if fails_at(mid)? {
                fail = mid;
            } else {
                safe = mid;
            }
        }
        Ok((safe, fail))
    };
    let Some(first) = outcome.iter().position(|f| *f) else {
        b.safe_at_max = true;
        b.safe = hi;
        b.highest_safe = hi;
        return Ok(b);
    };
    if first == 0 {
        b.fails_at_min = true;
        b.fail = lo;
        b.critical = lo;
    } else {
        let (safe, fail) = bisect(grid[first - 1], grid[first])?;
        b.safe = safe;
        b.fail = fail;
        b.critical = 0.5 * (safe + fail);
    }
    b.lowest_fail = b.fail;
    b.highest_safe = b.safe;
    if let Some(last_safe) = outcome.iter().rposition(|f| !f).filter(|j| *j > first) {
        b.non_monotonic = true;
        b.highest_safe = if last_safe == n - 1 {
            hi
        } else {
            bisect(grid[last_safe], grid[last_safe + 1])?.0
        };
    }
    Ok(b)
}

/// Write `boundary.parquet`.
pub fn write(path: &Path, points: &[Point], metadata: &[(String, String)]) -> crate::Result<()> {
    let fields = vec![
        Field::new("method", DataType::Utf8, false),
        Field::new("level", DataType::Float64, false),
        Field::new("boundary", DataType::Utf8, false),
        Field::new("criterion", DataType::Utf8, false),
        // Null for a sweep without series, and Monte Carlo rows.
        Field::new("series", DataType::Utf8, true),
        Field::new("series_value", DataType::Float64, false),
        Field::new("x", DataType::Utf8, false),
        Field::new("x_value", DataType::Float64, false),
        Field::new("y", DataType::Utf8, false),
        Field::new("y_critical", DataType::Float64, false),
        Field::new("y_safe", DataType::Float64, false),
        Field::new("y_fail", DataType::Float64, false),
        Field::new("y_lowest_fail", DataType::Float64, false),
        Field::new("y_highest_safe", DataType::Float64, false),
        Field::new("landings", DataType::UInt64, false),
        Field::new("non_monotonic", DataType::Boolean, false),
        Field::new("fails_at_min", DataType::Boolean, false),
        Field::new("safe_at_max", DataType::Boolean, false),
    ];
    let fields: Vec<Field> = fields
        .into_iter()
        .map(|f| with_unit(f.clone(), f.name()))
        .collect();
    let schema = Arc::new(Schema::new(fields));
    let s = |f: &dyn Fn(&Point) -> String| {
        Arc::new(StringArray::from_iter_values(points.iter().map(f))) as ArrayRef
    };
    let f = |g: &dyn Fn(&Point) -> f64| {
        Arc::new(Float64Array::from_iter_values(points.iter().map(g))) as ArrayRef
    };
    let b = |g: &dyn Fn(&Point) -> bool| {
        Arc::new(BooleanArray::from_iter(points.iter().map(|p| Some(g(p))))) as ArrayRef
    };
    let cols: Vec<ArrayRef> = vec![
        s(&|p| p.method.to_string()),
        f(&|p| p.level),
        s(&|p| p.boundary.clone()),
        s(&|p| p.criterion.to_string()),
        Arc::new(StringArray::from_iter(
            points
                .iter()
                .map(|p| Some(p.series.as_str()).filter(|v| !v.is_empty())),
        )) as ArrayRef,
        f(&|p| p.series_value),
        s(&|p| p.x.clone()),
        f(&|p| p.x_value),
        s(&|p| p.y.clone()),
        f(&|p| p.y_critical),
        f(&|p| p.y_safe),
        f(&|p| p.y_fail),
        f(&|p| p.y_lowest_fail),
        f(&|p| p.y_highest_safe),
        Arc::new(UInt64Array::from_iter_values(
            points.iter().map(|p| p.landings),
        )),
        b(&|p| p.non_monotonic),
        b(&|p| p.fails_at_min),
        b(&|p| p.safe_at_max),
    ];
    crate::io::parquet::write_table(path, schema, cols, metadata)
}

/// Read `boundary.parquet` back (for replacing one method's rows).
pub fn read(path: &Path) -> crate::Result<Vec<Point>> {
    let reader = crate::io::parquet::reader(path)?.build()?;
    let mut out = Vec::new();
    for b in reader {
        let b = b?;
        use crate::io::parquet::column;
        let st = |n: &str| column::<StringArray>(&b, n, "boundary.parquet");
        let fl = |n: &str| column::<Float64Array>(&b, n, "boundary.parquet");
        let bo = |n: &str| column::<BooleanArray>(&b, n, "boundary.parquet");
        let (method, boundary, criterion, series, x, y) = (
            st("method")?,
            st("boundary")?,
            st("criterion")?,
            st("series")?,
            st("x")?,
            st("y")?,
        );
        let (level, sv, xv, yc, ys, yf) = (
            fl("level")?,
            fl("series_value")?,
            fl("x_value")?,
            fl("y_critical")?,
            fl("y_safe")?,
            fl("y_fail")?,
        );
        let (ylf, yhs) = (fl("y_lowest_fail")?, fl("y_highest_safe")?);
        let (nm, fm, sm) = (
            bo("non_monotonic")?,
            bo("fails_at_min")?,
            bo("safe_at_max")?,
        );
        let landings = column::<UInt64Array>(&b, "landings", "boundary.parquet")?;
        for i in 0..b.num_rows() {
            let method = match method.value(i) {
                "monte_carlo" => "monte_carlo",
                "adaptive" => "adaptive",
                _ => "sweep",
            };
            let criterion = Criterion::from_name(criterion.value(i))
                .ok_or_else(|| {
                    crate::err!("boundary.parquet: unknown criterion {}", criterion.value(i))
                })?
                .name();
            out.push(Point {
                method,
                level: level.value(i),
                boundary: boundary.value(i).to_owned(),
                series: if arrow::array::Array::is_null(series, i) {
                    String::new()
                } else {
                    series.value(i).to_owned()
                },
                series_value: sv.value(i),
                x: x.value(i).to_owned(),
                x_value: xv.value(i),
                y: y.value(i).to_owned(),
                y_critical: yc.value(i),
                y_safe: ys.value(i),
                y_fail: yf.value(i),
                y_lowest_fail: ylf.value(i),
                y_highest_safe: yhs.value(i),
                landings: landings.value(i),
                non_monotonic: nm.value(i),
                fails_at_min: fm.value(i),
                safe_at_max: sm.value(i),
                criterion,
            });
        }
    }
    Ok(out)
}

/// Write `boundary.parquet` with `points` replacing the rows of the
/// `methods` that wrote them, keeping the other methods' rows already in
/// the file.
pub fn write_replacing(
    path: &Path,
    methods: &[&str],
    points: &[Point],
    metadata: &[(String, String)],
) -> crate::Result<()> {
    let mut all: Vec<Point> = if path.exists() {
        read(path)?
            .into_iter()
            .filter(|p| !methods.contains(&p.method))
            .collect()
    } else {
        Vec::new()
    };
    all.extend(points.iter().cloned());
    // One row order whichever method wrote last (a resumed run's table is
    // the uninterrupted run's): by method, stable within it.
    all.sort_by(|a, b| a.method.cmp(b.method));
    write(path, &all, metadata)
}

/// The caption of sweep figure `boundary_<name>` (and of the heat map its curve
/// is drawn on): the conditions the sweep holds fixed.
pub fn caption(s: &Sweep) -> String {
    let held: Vec<String> = s
        .fixed
        .iter()
        .map(|(k, v)| {
            format!(
                "{} = {v}",
                crate::io::plot::lower_first(&crate::io::plot::label(k))
            )
        })
        .collect();
    let (y, x) = (
        crate::io::plot::lower_first(&crate::io::plot::label(&s.y.0)),
        crate::io::plot::lower_first(&crate::io::plot::label(&s.x.0)),
    );
    let mut text = match &s.method {
        Method::Sweep => format!(
            "Direct sweep ({}): critical {y} against {x}, bisected to {} of its range",
            s.criterion.name(),
            s.tolerance
        ),
        Method::Adaptive { budget, levels, .. } => format!(
            "Adaptive boundary ({}): the contour of P(fail) = {} in {y} against {x}, from at \
             most {budget} landings placed where a local logistic classifier was least sure; \
             thin lines bound its band (where the classifier cannot tell the side at 95 %, \
             narrowed by the landings on each x value), the design stopping when every band \
             is under {} of the y range",
            s.criterion.name(),
            levels
                .iter()
                .map(|l| l.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            s.tolerance
        ),
    };
    let dispersed = matches!(
        s.method,
        Method::Adaptive {
            dispersed: true,
            ..
        }
    );
    if dispersed {
        text.push_str(
            "; every other dispersed input (and the rocks and craters) drawn per landing as \
             the campaign's case of the same index",
        );
    } else if !held.is_empty() {
        text.push_str(&format!(
            "; every other dispersed input held at its configured value: {}",
            held.join(", ")
        ));
    }
    text.push_str(
        ". A marker at the top of the range means safe up to it; where the verdict turns safe \
         again above the crossing, a second line marks the highest safe value found (the band \
         in which it flips).",
    );
    text
}

/// Run every `[[boundary]]` sweep of `doc` on `threads` workers (0: all
/// cores) and write their rows to `dir/boundary.parquet` (keeping its Monte
/// Carlo rows) with a plot per sweep; returns the points and the files.
pub fn run_all(
    doc: &Document,
    dir: &Path,
    threads: usize,
) -> crate::Result<(Vec<Point>, Vec<std::path::PathBuf>)> {
    let sweeps = sweeps(doc)?;
    if sweeps.is_empty() {
        return Ok((Vec::new(), Vec::new()));
    }
    let _lock = crate::io::folder::FolderLock::acquire(dir)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let mut points = Vec::new();
    for s in &sweeps {
        points.extend(pool.install(|| s.run())?);
    }
    crate::io::fs::create_dir_all(dir)?;
    let path = dir.join("boundary.parquet");
    let meta = crate::io::parquet::metadata(&doc.to_toml(), &[]);
    write_replacing(&path, &["sweep", "adaptive"], &points, &meta)?;
    crate::io::fault::point("sweeps");
    let mut files = vec![path];
    files.extend(plot_boundaries(doc, dir, &points)?);
    Ok((points, files))
}

/// Critical y against x, one line per series value, per sweep.
fn plot_boundaries(
    doc: &Document,
    dir: &Path,
    points: &[Point],
) -> crate::Result<Vec<std::path::PathBuf>> {
    let mut names: Vec<&str> = points.iter().map(|p| p.boundary.as_str()).collect();
    names.dedup();
    let mut files = Vec::new();
    for name in &names {
        let pts: Vec<_> = points.iter().filter(|p| p.boundary == *name).collect();
        let mut series: Vec<f64> = pts.iter().map(|p| p.series_value).collect();
        series.dedup_by(|a, b| a == b || (a.is_nan() && b.is_nan()));
        let mut data: Vec<(String, Vec<f64>, Vec<f64>)> = Vec::new();
        for s in &series {
            let of: Vec<_> = pts
                .iter()
                .filter(|p| p.series_value == *s || (s.is_nan() && p.series_value.is_nan()))
                .collect();
            let label = if s.is_nan() {
                crate::io::plot::label(&pts[0].y)
            } else {
                format!("{} = {s}", crate::io::plot::label(&pts[0].series))
            };
            let x: Vec<f64> = of.iter().map(|p| p.x_value).collect();
            // Each point's critical value, or `other` where `when` holds.
            let curve = |when: fn(&Point) -> bool, other: fn(&Point) -> f64| -> Vec<f64> {
                of.iter()
                    .map(|p| if when(p) { other(p) } else { p.y_critical })
                    .collect()
            };
            // Safe to the top of the range: drawn there (the curve's lower
            // bound), not left out.
            let y = curve(|p| p.safe_at_max, |p| p.y_safe);
            let adaptive = of.iter().any(|p| p.method == "adaptive");
            let levels: Vec<f64> = {
                let mut l: Vec<f64> = of.iter().map(|p| p.level).collect();
                l.dedup_by(|a, b| a == b || (a.is_nan() && b.is_nan()));
                l
            };
            if adaptive {
                // One curve and its band per level.
                for level in levels {
                    let at: Vec<_> = of.iter().filter(|p| p.level == level).collect();
                    let xs: Vec<f64> = at.iter().map(|p| p.x_value).collect();
                    let name = match pts[0].series.is_empty() {
                        true => format!("P(fail) = {level}"),
                        false => format!("{label}, P = {level}"),
                    };
                    let line = |f: fn(&Point) -> f64| at.iter().map(|p| f(p)).collect::<Vec<_>>();
                    data.push((
                        name.clone(),
                        xs.clone(),
                        line(|p| {
                            if p.safe_at_max {
                                p.y_safe
                            } else {
                                p.y_critical
                            }
                        }),
                    ));
                    data.push((format!("{name}: band from"), xs.clone(), line(|p| p.y_safe)));
                    data.push((format!("{name}: band to"), xs, line(|p| p.y_fail)));
                }
                continue;
            }
            data.push((label.clone(), x.clone(), y));
            // Where the verdict is not monotonic, the top of the band in
            // which it flips (the highest safe value found).
            if of.iter().any(|p| p.non_monotonic) {
                let top = curve(|p| p.non_monotonic, |p| p.y_highest_safe);
                data.push((format!("{label}: safe again up to"), x, top));
            }
        }
        let panel = crate::io::plot::Panel {
            y_label: format!(
                "Critical {}",
                crate::io::plot::lower_first(&crate::io::plot::label(&pts[0].y))
            ),
            series: data
                .iter()
                .map(|(l, x, y)| crate::io::plot::Series {
                    label: l.clone(),
                    x,
                    y,
                })
                .collect(),
        };
        files.extend(crate::io::plot::line_figure(
            &dir.join(format!("boundary_{}", crate::io::plot::slug(name))),
            &format!("{}: {name} ({})", doc.name(), pts[0].criterion),
            &crate::io::plot::label(&pts[0].x),
            &[panel],
        )?);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A verdict that fails only inside [2, 5] on [0, 10]: the band is
    /// found to the tolerance at both ends and flagged non-monotonic; a
    /// monotonic one gives a band of one bracket.
    #[test]
    fn non_monotonic_sweeps_report_the_band() {
        let tol = 1e-3;
        let b = search((0.0, 10.0), 11, tol, |y| Ok((2.0..=5.0).contains(&y))).unwrap();
        assert!(b.non_monotonic && !b.fails_at_min && !b.safe_at_max);
        assert!((b.lowest_fail - 2.0).abs() <= 10.0 * tol, "{b:?}");
        assert!(
            (b.highest_safe - 10.0).abs() < 1e-12,
            "safe again to the top: {b:?}"
        );
        let b = search((0.0, 10.0), 11, tol, |y| {
            Ok((2.5..=5.5).contains(&y) || y > 8.3)
        })
        .unwrap();
        assert!(b.non_monotonic);
        assert!((b.lowest_fail - 2.5).abs() <= 10.0 * tol, "{b:?}");
        assert!((b.highest_safe - 8.3).abs() <= 10.0 * tol, "{b:?}");
        assert!(b.highest_safe < 8.3 && b.lowest_fail >= 2.5);
        let m = search((0.0, 10.0), 11, tol, |y| Ok(y > 3.3)).unwrap();
        assert!(!m.non_monotonic);
        assert_eq!((m.lowest_fail, m.highest_safe), (m.fail, m.safe));
        assert!((m.critical - 3.3).abs() <= 10.0 * tol);
    }
}
