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
use crate::config::plan::StudyPlan;
use crate::config::RawBoundary;
use crate::io::parquet::with_unit;
use crate::landing::simulate;

mod figure;
pub mod finished;
pub mod plan;
mod run;
mod search;
mod table;

pub use figure::caption;
use figure::plot_boundaries;
pub use plan::sweeps;
pub use search::{search, Bracket};
pub use table::{read, write, write_replacing};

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
    /// The study with `set` applied.
    plan: StudyPlan,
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
    fn new(plan: &StudyPlan, keys: &[String], budget: usize, path: &str) -> ConfigResult<Others> {
        let plan = plan.without_dispersions(keys)?;
        let ov = crate::campaign::Overrides {
            samples: Some(budget as u64),
            fixed_sets: true,
            ..Default::default()
        };
        let campaign = crate::campaign::Campaign::new(plan.clone(), &ov)?;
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
        let builder = plan.case_builder(&all)?;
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

/// How a boundary point was found (its `method` in `boundary.parquet`),
/// in the table's order: by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum PointMethod {
    /// The classifier-guided design.
    Adaptive,
    /// The isotonic fit of a 2-D envelope.
    MonteCarlo,
    /// Direct scan and bisection.
    Sweep,
}

impl PointMethod {
    /// The column value.
    pub fn name(self) -> &'static str {
        match self {
            PointMethod::Adaptive => "adaptive",
            PointMethod::MonteCarlo => "monte_carlo",
            PointMethod::Sweep => "sweep",
        }
    }

    /// The method of a column value (a sweep unless named otherwise).
    pub fn from_name(name: &str) -> PointMethod {
        match name {
            "monte_carlo" => PointMethod::MonteCarlo,
            "adaptive" => PointMethod::Adaptive,
            _ => PointMethod::Sweep,
        }
    }
}

impl PartialEq<&str> for PointMethod {
    fn eq(&self, name: &&str) -> bool {
        self.name() == *name
    }
}

impl std::fmt::Display for PointMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One point of a boundary curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// `sweep` (direct bisection), `adaptive` (classifier-guided design)
    /// or `monte_carlo` (from an envelope).
    pub method: PointMethod,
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
    /// Landings with no verdict for the criterion (`numerical_failure`
    /// judged on one failure mode; with `any_failure` they fail).
    pub numerical_failures: u64,
    /// The crossing lies next to a landing with no verdict (the bracket
    /// could not be narrowed past it): read it like `non_monotonic`.
    pub near_numerical_failure: bool,
    /// Failure criterion.
    pub criterion: Criterion,
}

/// Run every `[[boundary]]` sweep of `plan` on `threads` workers (0: all
/// cores) and write their rows to `dir/boundary.parquet` (keeping its Monte
/// Carlo rows) with a plot per sweep; returns the points and the files.
pub fn run_all(
    plan: &StudyPlan,
    dir: &Path,
    threads: usize,
) -> crate::Result<(Vec<Point>, Vec<std::path::PathBuf>)> {
    let sweeps = sweeps(plan)?;
    if sweeps.is_empty() {
        return Ok((Vec::new(), Vec::new()));
    }
    let _lock = crate::io::folder::FolderLock::acquire(dir)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let meta = crate::io::parquet::metadata(&plan.text(), &[]);
    let mut points = Vec::new();
    // Each finished sweep is kept on disk: an interrupt loses only the
    // sweep in flight.
    for (k, s) in sweeps.iter().enumerate() {
        if let Some(found) = finished::reused(plan, dir, k, &s.name)? {
            points.extend(found);
            continue;
        }
        let found = pool.install(|| s.run())?;
        finished::keep(plan, dir, k, &s.name, &found, &meta)?;
        points.extend(found);
    }
    crate::io::fs::create_dir_all(dir)?;
    let path = dir.join("boundary.parquet");
    write_replacing(
        &path,
        &[PointMethod::Sweep.name(), PointMethod::Adaptive.name()],
        &points,
        &meta,
    )?;
    crate::io::folder::remove_kept_sweeps(dir)?;
    crate::io::fault::point("sweeps");
    let mut files = vec![path];
    files.extend(plot_boundaries(&plan.name(), dir, &points)?);
    Ok((points, files))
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
        let b = search((0.0, 10.0), 11, tol, |y| Ok(Some((2.0..=5.0).contains(&y)))).unwrap();
        assert!(b.non_monotonic && !b.fails_at_min && !b.safe_at_max);
        assert!((b.lowest_fail - 2.0).abs() <= 10.0 * tol, "{b:?}");
        assert!(
            (b.highest_safe - 10.0).abs() < 1e-12,
            "safe again to the top: {b:?}"
        );
        let b = search((0.0, 10.0), 11, tol, |y| {
            Ok(Some((2.5..=5.5).contains(&y) || y > 8.3))
        })
        .unwrap();
        assert!(b.non_monotonic);
        assert!((b.lowest_fail - 2.5).abs() <= 10.0 * tol, "{b:?}");
        assert!((b.highest_safe - 8.3).abs() <= 10.0 * tol, "{b:?}");
        assert!(b.highest_safe < 8.3 && b.lowest_fail >= 2.5);
        let m = search((0.0, 10.0), 11, tol, |y| Ok(Some(y > 3.3))).unwrap();
        assert!(!m.non_monotonic);
        assert_eq!((m.lowest_fail, m.highest_safe), (m.fail, m.safe));
        assert!((m.critical - 3.3).abs() <= 10.0 * tol);
        assert_eq!((m.numerical_failures, m.near_numerical_failure), (0, false));
    }

    /// Landings with no verdict are neither side: the bracket is taken
    /// between decided landings, a bisection stops at an undecided
    /// midpoint, and the crossing is flagged and counted, never moved onto
    /// them as if they were safe (the 30 deg friction-leg sweep read 2.08
    /// m/s safe over numerical failures below it).
    #[test]
    fn sweeps_do_not_bisect_across_numerical_failures() {
        let tol = 1e-3;
        // Fails from 3.5, no verdict on [3, 4]: scan 0..10 by 1.
        let b = search((0.0, 10.0), 11, tol, |y| {
            Ok((!(3.0..=4.0).contains(&y)).then_some(y >= 3.5))
        })
        .unwrap();
        assert!(b.near_numerical_failure, "{b:?}");
        assert_eq!(
            (b.safe, b.fail),
            (2.0, 5.0),
            "stopped at the first undecided midpoint"
        );
        assert_eq!(
            b.numerical_failures, 3,
            "3 and 4 in the scan, 3.5 as the midpoint: {b:?}"
        );
        // Every landing below the first failure undecided: no safe value,
        // no critical value.
        let u = search((0.0, 4.0), 5, tol, |y| Ok((y >= 2.08).then_some(true))).unwrap();
        assert!(u.critical.is_nan() && u.safe.is_nan(), "{u:?}");
        assert!(u.near_numerical_failure && !u.fails_at_min);
        assert_eq!((u.fail, u.numerical_failures), (3.0, 3));
        // Never failing where decided, the top undecided: not safe to the top.
        let t = search((0.0, 10.0), 11, tol, |y| Ok((y < 9.5).then_some(false))).unwrap();
        assert!(!t.safe_at_max && t.near_numerical_failure);
        assert_eq!((t.safe, t.numerical_failures), (9.0, 1));
    }
}
