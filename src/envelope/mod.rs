//! Stability envelopes: failure probability per bin of one or two input
//! columns, with Wilson and Clopper–Pearson 95 % intervals and a per-mode
//! breakdown, written as `envelope.parquet` (at the end of every campaign
//! and by `envelope aggregate DIR`), plus the overall P(safe) with its
//! one-sided 95 % lower bound.

/// Slack, in probability, when a boundary's level is matched to 50 %.
const LEVEL_MATCH: f64 = 1e-9;

pub mod boundary;
pub mod cell;
pub mod definition;
pub mod derived;
pub mod monte_carlo;
pub mod post;
pub mod report;
pub mod report_subset;
pub mod requirements;
pub mod runs;
pub mod sensitivity;
pub mod summary;
pub mod validate;
pub mod worst;

pub use crate::landing::outcome::Criterion;
pub use cell::BinRow;
pub use definition::{definitions, Bins, Definition, MAX_BINS};
pub use monte_carlo::monte_carlo_boundaries;
pub use runs::{inspect, scan, Inspect, Runs};

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use arrow::array::{ArrayRef, Float64Array, StringArray, UInt64Array};
use arrow::datatypes::{DataType, Field, Schema};

use crate::config::plan::StudyPlan;
use crate::io::parquet::with_unit;
use crate::landing::outcome::{Outcome, PerMode};
use crate::stats::interval;

/// Confidence level of every interval here.
pub const ALPHA: f64 = 0.05;

fn edges(range: (f64, f64), b: &Bins) -> Vec<f64> {
    match b {
        Bins::Edges(e) => e.clone(),
        Bins::Count(n) => {
            let (lo, hi) = range;
            let (lo, hi) = if lo.is_finite() {
                (lo, if hi > lo { hi } else { lo + 1.0 })
            } else {
                (0.0, 1.0)
            };
            (0..=*n)
                .map(|k| lo + (hi - lo) * k as f64 / *n as f64)
                .collect()
        }
    }
}

/// Bin index of `v` (last bin closed), or None outside.
fn bin_of(edges: &[f64], v: f64) -> Option<usize> {
    if !(v >= edges[0] && v <= edges[edges.len() - 1]) {
        return None;
    }
    let k = edges.partition_point(|e| *e <= v);
    Some(k.saturating_sub(1).min(edges.len() - 2))
}

/// One envelope's cells being filled.
struct Table {
    def: Definition,
    xe: Vec<f64>,
    ye: Vec<f64>,
    cells: Vec<BinRow>,
}

impl Table {
    fn new(def: &Definition, ranges: &HashMap<String, (f64, f64)>) -> Table {
        let range = |c: &str| {
            ranges
                .get(c)
                .copied()
                .unwrap_or((f64::INFINITY, f64::NEG_INFINITY))
        };
        let xe = edges(range(&def.x.0), &def.x.1);
        let ye = match &def.y {
            Some((y, b)) => edges(range(y), b),
            None => vec![f64::NAN, f64::NAN],
        };
        let (nx, ny) = (xe.len() - 1, ye.len() - 1);
        let cells = (0..nx * ny)
            .map(|c| {
                let (ix, iy) = (c / ny, c % ny);
                BinRow {
                    envelope: def.name.clone(),
                    criterion: def.criterion.name(),
                    x: def.x.0.clone(),
                    x_lo: xe[ix],
                    x_hi: xe[ix + 1],
                    y: def.y.as_ref().map_or(String::new(), |y| y.0.clone()),
                    y_lo: ye[iy],
                    y_hi: ye[iy + 1],
                    n: 0,
                    failures: 0,
                    numerical_failures: 0,
                    per_mode: PerMode::default(),
                }
            })
            .collect();
        Table {
            def: def.clone(),
            xe,
            ye,
            cells,
        }
    }

    fn add(&mut self, runs: &Runs) -> crate::Result<()> {
        let xv = runs
            .numeric
            .get(&self.def.x.0)
            .ok_or_else(|| crate::err!(Stored, "no column {}", self.def.x.0))?;
        let yv = match &self.def.y {
            Some((y, _)) => Some(
                runs.numeric
                    .get(y)
                    .ok_or_else(|| crate::err!(Stored, "no column {y}"))?,
            ),
            None => None,
        };
        let ny = self.ye.len() - 1;
        for i in 0..runs.len() {
            let Some(ix) = bin_of(&self.xe, xv[i]) else {
                continue;
            };
            let iy = match yv {
                Some(v) => match bin_of(&self.ye, v[i]) {
                    Some(iy) => iy,
                    None => continue,
                },
                None => 0,
            };
            let cell = &mut self.cells[ix * ny + iy];
            cell.n += 1;
            match runs.verdict(i, &self.def.criterion) {
                Some(true) => cell.failures += 1,
                Some(false) => {}
                None => cell.numerical_failures += 1,
            }
            for m in Outcome::FAILURES {
                if runs.modes[m][i] {
                    cell.per_mode[m] += 1;
                }
            }
        }
        Ok(())
    }
}

/// Columns that need an observed range (count bins).
fn ranged_columns(defs: &[Definition]) -> Vec<String> {
    let mut out = Vec::new();
    for d in defs {
        if matches!(d.x.1, Bins::Count(_)) {
            out.push(d.x.0.clone());
        }
        if let Some((y, Bins::Count(_))) = &d.y {
            out.push(y.clone());
        }
    }
    out.sort();
    out.dedup();
    out
}

/// Compute every table of `defs` over `path` in two streaming passes (the
/// first only for count bins, to find the observed ranges); the overall row
/// comes first. `extra` columns are passed to `visit` with every batch.
pub fn tables(
    path: &Path,
    defs: &[Definition],
    extra: &[String],
    mut visit: impl FnMut(&Runs),
) -> crate::Result<Vec<BinRow>> {
    let ranged = ranged_columns(defs);
    let mut ranges: HashMap<String, (f64, f64)> = HashMap::new();
    if !ranged.is_empty() {
        scan(path, &ranged, |runs| {
            for c in &ranged {
                if let Some(v) = runs.numeric.get(c) {
                    let r = ranges
                        .entry(c.clone())
                        .or_insert((f64::INFINITY, f64::NEG_INFINITY));
                    for x in v.iter().filter(|x| x.is_finite()) {
                        *r = (r.0.min(*x), r.1.max(*x));
                    }
                }
            }
            Ok(())
        })?;
    }
    let mut tables: Vec<Table> = defs.iter().map(|d| Table::new(d, &ranges)).collect();
    let mut overall = BinRow::overall();
    let mut columns: Vec<String> = defs
        .iter()
        .flat_map(|d| std::iter::once(d.x.0.clone()).chain(d.y.iter().map(|y| y.0.clone())))
        .collect();
    columns.extend(extra.iter().cloned());
    scan(path, &columns, |runs| {
        overall.n += runs.len() as u64;
        for i in 0..runs.len() {
            if runs.fails(i, &Criterion::AnyFailure) {
                overall.failures += 1;
            }
            for m in Outcome::FAILURES {
                if runs.modes[m][i] {
                    overall.per_mode[m] += 1;
                }
            }
        }
        for t in &mut tables {
            t.add(runs)?;
        }
        visit(runs);
        Ok(())
    })?;
    let mut rows = vec![overall];
    for t in tables {
        rows.extend(t.cells);
    }
    Ok(rows)
}

/// Write `envelope.parquet`.
pub fn write(path: &Path, rows: &[BinRow], metadata: &[(String, String)]) -> crate::Result<()> {
    let mut fields = vec![
        Field::new("envelope", DataType::Utf8, false),
        Field::new("criterion", DataType::Utf8, false),
        // Null where the row has no such axis (the overall row, 1-D rows).
        Field::new("x", DataType::Utf8, true),
        Field::new("x_lo", DataType::Float64, false),
        Field::new("x_hi", DataType::Float64, false),
        Field::new("y", DataType::Utf8, true),
        Field::new("y_lo", DataType::Float64, false),
        Field::new("y_hi", DataType::Float64, false),
        Field::new("n", DataType::UInt64, false),
        Field::new("failures", DataType::UInt64, false),
        Field::new("numerical_failures", DataType::UInt64, false),
    ];
    for name in [
        "p_failure",
        "wilson_lo",
        "wilson_hi",
        "clopper_pearson_lo",
        "clopper_pearson_hi",
        "p_safe_lower_95",
    ] {
        fields.push(with_unit(
            Field::new(name, DataType::Float64, false),
            "_fraction",
        ));
    }
    for m in Outcome::FAILURES {
        fields.push(Field::new(
            format!("n_{}", m.name()),
            DataType::UInt64,
            false,
        ));
    }
    let fields: Vec<Field> = fields
        .into_iter()
        .map(|f| {
            let name = f.name().clone();
            if f.metadata().is_empty() {
                with_unit(f, &name)
            } else {
                f
            }
        })
        .collect();
    let schema = Arc::new(Schema::new(fields));
    let s = |f: &dyn Fn(&BinRow) -> String| {
        Arc::new(StringArray::from_iter_values(rows.iter().map(f))) as ArrayRef
    };
    let axis = |f: &dyn Fn(&BinRow) -> &str| {
        Arc::new(StringArray::from_iter(
            rows.iter().map(|r| Some(f(r)).filter(|a| !a.is_empty())),
        )) as ArrayRef
    };
    let f = |g: &dyn Fn(&BinRow) -> f64| {
        Arc::new(Float64Array::from_iter_values(rows.iter().map(g))) as ArrayRef
    };
    let u = |g: &dyn Fn(&BinRow) -> u64| {
        Arc::new(UInt64Array::from_iter_values(rows.iter().map(g))) as ArrayRef
    };
    let mut cols: Vec<ArrayRef> = vec![
        s(&|r| r.envelope.clone()),
        s(&|r| r.criterion.to_string()),
        axis(&|r| &r.x),
        f(&|r| r.x_lo),
        f(&|r| r.x_hi),
        axis(&|r| &r.y),
        f(&|r| r.y_lo),
        f(&|r| r.y_hi),
        u(&|r| r.n),
        u(&|r| r.failures),
        u(&|r| r.numerical_failures),
        f(&|r| r.p_failure()),
        f(&|r| r.interval(interval::wilson).0),
        f(&|r| r.interval(interval::wilson).1),
        f(&|r| r.interval(interval::clopper_pearson).0),
        f(&|r| r.interval(interval::clopper_pearson).1),
        f(&|r| r.p_safe_lower_95()),
    ];
    for m in Outcome::FAILURES {
        cols.push(u(&|r| r.per_mode[m]));
    }
    crate::io::parquet::write_table(path, schema, cols, metadata)
}

/// Recompute `envelope.parquet` in `dir` from its `runs.parquet`, with the
/// envelope definitions and requirements of the study `config` or, without
/// one, of the config stored in the runs; rank the worst landings per mode
/// on the way (`worst.parquet`).
pub fn aggregate(dir: &Path, config: Option<&StudyPlan>) -> crate::Result<Aggregate> {
    // A folder that is not there is not made (with a lock) on the way to
    // saying so.
    if !dir.join(crate::io::folder::MANIFEST).exists() {
        crate::io::folder::verified_manifest(dir)?;
    }
    let _lock = crate::io::folder::FolderLock::acquire(dir)?;
    let manifest = crate::io::folder::verified_manifest(dir)?;
    let runs_path = dir.join("runs.parquet");
    let info = inspect(&runs_path)?;
    let text = info.metadata.get("envelope.config").ok_or_else(|| {
        crate::err!(
            Stored,
            "{} holds no envelope config: not a runs.parquet of this tool",
            runs_path.display()
        )
    })?;
    let stored = StudyPlan::stored(text, "runs").map_err(|e| {
        crate::err!(
            Stored,
            "{} holds a config this version cannot read: {e}",
            runs_path.display()
        )
    })?;
    let chosen = config.unwrap_or(&stored);
    let dispersed = stored.dispersed_keys();
    let defs = definitions(chosen.envelopes(), &dispersed, &info.numeric_names)?;
    let mut extra = dispersed.clone();
    extra.extend(worst::columns());
    let mut ranking = worst::Ranking::new();
    let mut histograms: Vec<Histogram> = Outcome::with_margins()
        .filter_map(|m| m.margin_column())
        .filter(|c| info.numeric_names.iter().any(|n| n == c))
        .map(|c| Histogram::new(c, c, -1.0, 1.0, 40, 0.0))
        .collect();
    let mut numerical_failures = std::collections::BTreeMap::new();
    let rows = tables(&runs_path, &defs, &extra, |runs| {
        StageFailures::add(&mut numerical_failures, runs);
        ranking.add(runs, &dispersed);
        for h in &mut histograms {
            h.add(runs);
        }
    })?;
    let meta = crate::io::parquet::metadata(text, &[]);
    let path = dir.join("envelope.parquet");
    write(&path, &rows, &meta)?;
    crate::io::fault::point("envelopes");
    let monte_carlo = monte_carlo_boundaries(&rows, &defs);
    if !monte_carlo.is_empty() {
        boundary::write_replacing(
            &dir.join("boundary.parquet"),
            &[boundary::PointMethod::MonteCarlo.name()],
            &monte_carlo,
            &meta,
        )?;
    }
    let geometry = derived::Geometry::of(stored.lander(), &dispersed);
    let sens = sensitivity::analyse(&runs_path, &dispersed, &geometry, info.rows)?;
    let sensitivity_path = dir.join("sensitivity.parquet");
    sensitivity::write(&sensitivity_path, &sens, &meta)?;
    let worst_path = dir.join("worst.parquet");
    worst::write(&worst_path, &ranking, &meta)?;
    let box_description = stored.box_description();
    Ok(Aggregate {
        box_description,
        requirements: chosen.requirements().clone(),
        landings: info.rows,
        rows,
        worst: ranking,
        worst_path,
        histograms,
        path,
        sensitivity: sens,
        sensitivity_path,
        monte_carlo,
        manifest,
        numerical_failures,
    })
}

/// A histogram of one metric column, out-of-range values in the end bins.
#[derive(Debug, Clone)]
pub struct Histogram {
    /// Column.
    pub column: &'static str,
    /// Axis label with unit.
    pub label: &'static str,
    /// Bin edges.
    pub edges: Vec<f64>,
    /// Counts.
    pub counts: Vec<u64>,
    /// The limit to draw.
    pub limit: f64,
    /// Finite values seen.
    pub n: u64,
    /// Least finite value seen.
    pub min: f64,
    /// Values below the limit (failed).
    pub below: u64,
    /// Values within [`NEAR_BOUNDARY`] of the limit.
    pub near: u64,
}

/// How close to its limit a margin counts as at the boundary.
pub const NEAR_BOUNDARY: f64 = 0.05;

impl Histogram {
    fn new(
        column: &'static str,
        label: &'static str,
        lo: f64,
        hi: f64,
        bins: usize,
        limit: f64,
    ) -> Self {
        Histogram {
            column,
            label,
            edges: (0..=bins)
                .map(|k| lo + (hi - lo) * k as f64 / bins as f64)
                .collect(),
            counts: vec![0; bins],
            limit,
            n: 0,
            min: f64::INFINITY,
            below: 0,
            near: 0,
        }
    }

    fn add(&mut self, runs: &Runs) {
        let Some(v) = runs.numeric.get(self.column) else {
            return;
        };
        let (lo, hi, n) = (
            self.edges[0],
            self.edges[self.edges.len() - 1],
            self.counts.len(),
        );
        for x in v.iter().filter(|x| x.is_finite()) {
            let k = (((x - lo) / (hi - lo)) * n as f64)
                .floor()
                .clamp(0.0, (n - 1) as f64) as usize;
            self.counts[k] += 1;
            self.n += 1;
            self.min = self.min.min(*x);
            self.below += u64::from(*x < self.limit);
            self.near += u64::from((x - self.limit).abs() < NEAR_BOUNDARY);
        }
    }
}

/// Plots of a campaign: a heat map per 2-D envelope (with the matching
/// boundary curve of each series drawn on it) and the margin histograms.
pub fn plot(
    dir: &Path,
    name: &str,
    agg: &Aggregate,
    boundary: &[boundary::Point],
) -> crate::Result<Vec<std::path::PathBuf>> {
    let mut files = Vec::new();
    let mut names: Vec<&str> = agg.rows[1..]
        .iter()
        .filter(|r| !r.y.is_empty())
        .map(|r| r.envelope.as_str())
        .collect();
    names.dedup();
    for env in &names {
        let rows: Vec<&BinRow> = agg.rows.iter().filter(|r| r.envelope == *env).collect();
        let cells: Vec<_> = rows
            .iter()
            .map(|r| (r.x_lo, r.x_hi, r.y_lo, r.y_hi, r.p_failure(), r.n))
            .collect();
        let (x, y) = (rows[0].x.as_str(), rows[0].y.as_str());
        let criterion = rows[0].criterion;
        let curve: Vec<(f64, f64)> = drawn(boundary, "sweep", (x, y), criterion)
            .filter(|p| p.y_critical.is_finite())
            .map(|p| (p.x_value, p.y_critical))
            .collect();
        // The Monte Carlo boundary of this envelope at P = 50 %, with its
        // band (y_safe..y_fail from the Wilson bounds of the fit).
        let monte_carlo: Vec<(f64, f64, f64, f64)> = agg
            .monte_carlo
            .iter()
            .filter(|p| p.boundary == **env && (p.level - 0.5).abs() < LEVEL_MATCH)
            .map(|p| (p.x_value, p.y_critical, p.y_safe, p.y_fail))
            .collect();
        // The adaptive contour at P = 50 % on the same inputs and
        // criterion, with its band (the first curve of its series).
        let adaptive: Vec<(f64, f64, f64, f64)> = drawn(boundary, "adaptive", (x, y), criterion)
            .filter(|p| (p.level - 0.5).abs() < LEVEL_MATCH)
            .map(|p| {
                let y = if p.safe_at_max {
                    p.y_safe
                } else {
                    p.y_critical
                };
                (p.x_value, y, p.y_safe, p.y_fail)
            })
            .collect();
        let title = format!("{name}: P({}) — {env}", rows[0].criterion);
        files.extend(crate::io::plot::heat_map(
            &dir.join(format!("envelope_{}", crate::io::plot::slug(env))),
            &title,
            (x, y),
            &cells,
            &curve,
            &monte_carlo,
            &adaptive,
        )?);
    }
    crate::io::fault::point("plots");
    let panels: Vec<_> = agg
        .histograms
        .iter()
        .map(|h| {
            (
                h.label.to_string(),
                h.edges.clone(),
                h.counts.clone(),
                h.limit,
            )
        })
        .collect();
    files.extend(crate::io::plot::histograms(
        &dir.join("margins"),
        &format!("{name}: margins over {} landings", agg.landings),
        &panels,
    )?);
    Ok(files)
}

/// The rows of `method` over the inputs `(x, y)` with `criterion` that a
/// heat map draws: those without series, or of the method's first series
/// value on those inputs.
fn drawn<'a>(
    boundary: &'a [boundary::Point],
    method: &'a str,
    (x, y): (&'a str, &'a str),
    criterion: &'a str,
) -> impl Iterator<Item = &'a boundary::Point> {
    let on = move |p: &&boundary::Point| p.method == method && p.x == x && p.y == y;
    let first = boundary.iter().find(on).map(|p| p.series_value);
    boundary
        .iter()
        .filter(on)
        .filter(move |p| p.criterion == criterion)
        .filter(move |p| p.series_value.is_nan() || Some(p.series_value) == first)
}

/// What `aggregate` computed.
#[derive(Debug, Clone)]
pub struct Aggregate {
    /// The box P(safe) refers to: `campaign.box` of the run's config, or
    /// its dispersed keys counted.
    pub box_description: String,
    /// The `[requirements]` of the config the tables were made with.
    pub requirements: crate::config::RawRequirements,
    /// Rows of runs.parquet.
    pub landings: u64,
    /// The table rows written (overall first).
    pub rows: Vec<BinRow>,
    /// The worst landings per mode, worst first.
    pub worst: worst::Ranking,
    /// `worst.parquet`.
    pub worst_path: std::path::PathBuf,
    /// Margin histograms.
    pub histograms: Vec<Histogram>,
    /// `envelope.parquet`.
    pub path: std::path::PathBuf,
    /// Sensitivities.
    pub sensitivity: Vec<sensitivity::Row>,
    /// `sensitivity.parquet`.
    pub sensitivity_path: std::path::PathBuf,
    /// Monte Carlo boundary points of the 2-D envelopes.
    pub monte_carlo: Vec<boundary::Point>,
    /// The run's manifest, verified against its `runs.parquet` on the way.
    pub manifest: serde_json::Value,
    /// The numerical failures per `failure_stage`.
    pub numerical_failures: std::collections::BTreeMap<String, StageFailures>,
}

/// Sample ids kept per `failure_stage` to replay.
pub const STAGE_SAMPLES: usize = 5;

/// The numerical failures of one `failure_stage`.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct StageFailures {
    /// Landings.
    pub landings: u64,
    /// The least sample ids (at most [`STAGE_SAMPLES`]), to replay.
    pub samples: Vec<u64>,
}

impl StageFailures {
    /// Count the numerical failures of a batch of rows into `by_stage`.
    fn add(by_stage: &mut std::collections::BTreeMap<String, StageFailures>, runs: &Runs) {
        for (i, stage) in runs.failure_stage.iter().enumerate() {
            let Some(stage) = stage else { continue };
            let e = by_stage.entry(stage.clone()).or_default();
            e.landings += 1;
            e.samples.push(runs.sample_id[i]);
            e.samples.sort_unstable();
            e.samples.truncate(STAGE_SAMPLES);
        }
    }
}
