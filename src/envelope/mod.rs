//! Stability envelopes: failure probability per bin of one or two input
//! columns, with Wilson and Clopper–Pearson 95 % intervals and a per-mode
//! breakdown, written as `envelope.parquet` (at the end of every campaign
//! and by `envelope aggregate DIR`), plus the overall P(safe) with its
//! one-sided 95 % lower bound.

pub mod boundary;
pub mod interval;
pub mod requirements;
pub mod sensitivity;
pub mod worst;

use std::collections::HashMap;
use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use arrow::array::{ArrayRef, BooleanArray, Float64Array, StringArray, UInt64Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use crate::config::error::{ConfigError, ConfigResult};
use crate::config::{RawBins, RawConfig, RawEnvelope};
use crate::io::parquet::{typed, with_unit};
use crate::landing::outcome::{LandingResult, Outcome, PerMode};

/// Confidence level of every interval here.
pub const ALPHA: f64 = 0.05;

/// How one axis is binned.
#[derive(Debug, Clone, PartialEq)]
pub enum Bins {
    /// Equal bins over the observed range.
    Count(usize),
    /// Explicit ascending edges.
    Edges(Vec<f64>),
}

/// What counts as a failure in an envelope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Criterion {
    /// Any outcome but `stable`.
    AnyFailure,
    /// One mode's flag.
    Mode(Outcome),
}

impl Criterion {
    /// Read the `criterion` of the table at `path` (default
    /// `any_failure`).
    pub fn parse(value: Option<&str>, path: &str) -> ConfigResult<Criterion> {
        match value.unwrap_or("any_failure") {
            "any_failure" => Ok(Criterion::AnyFailure),
            m => Criterion::from_name(m).ok_or_else(|| {
                let names: Vec<&str> = Outcome::FAILURES.iter().map(|m| m.name()).collect();
                ConfigError::new(
                    format!("{path}.criterion"),
                    format!("expected \"any_failure\" or one of {}", names.join(", ")),
                )
            }),
        }
    }

    /// The criterion of a column value (`any_failure` or a mode name).
    pub fn from_name(name: &str) -> Option<Criterion> {
        match name {
            "any_failure" => Some(Criterion::AnyFailure),
            m => Outcome::FAILURES
                .into_iter()
                .find(|x| x.name() == m)
                .map(Criterion::Mode),
        }
    }

    /// The column value.
    pub fn name(&self) -> &'static str {
        match self {
            Criterion::AnyFailure => "any_failure",
            Criterion::Mode(m) => m.name(),
        }
    }

    /// Whether a landing fails this criterion.
    pub fn fails(&self, r: &LandingResult) -> bool {
        match self {
            Criterion::AnyFailure => r.outcome != Outcome::Stable,
            Criterion::Mode(m) => r.flags[*m],
        }
    }
}

/// One `[[envelope]]` table.
#[derive(Debug, Clone, PartialEq)]
pub struct Definition {
    /// Name (default `x` or `x × y`).
    pub name: String,
    /// X column and its bins.
    pub x: (String, Bins),
    /// Optional Y column and its bins.
    pub y: Option<(String, Bins)>,
    /// Failure criterion.
    pub criterion: Criterion,
    /// Failure-probability levels of the Monte Carlo boundary (2-D only).
    pub levels: Vec<f64>,
}

fn bins(b: &Option<RawBins>, key: &str, path: &str) -> ConfigResult<Bins> {
    match b {
        None => Ok(Bins::Count(10)),
        Some(RawBins::Count(n)) if (1..=MAX_BINS).contains(n) => Ok(Bins::Count(*n as usize)),
        Some(RawBins::Count(n)) => Err(ConfigError::new(
            format!("{path}.{key}"),
            format!("{n} bins: give 1 to {MAX_BINS}"),
        )),
        Some(RawBins::Edges(e))
            if e.len() >= 2
                && e.len() as u64 <= MAX_BINS + 1
                && e.iter().all(|x| x.is_finite())
                && e.windows(2).all(|w| w[1] > w[0]) =>
        {
            Ok(Bins::Edges(e.clone()))
        }
        Some(RawBins::Edges(_)) => Err(ConfigError::new(
            format!("{path}.{key}"),
            format!("expected 2 to {} finite ascending bin edges", MAX_BINS + 1),
        )),
    }
}

/// Most bins of one envelope axis: a 2-D table of 1000 × 1000 cells is
/// about 100 MB of rows, the most an envelope table should hold.
pub const MAX_BINS: u64 = 1000;

/// Envelope definitions of a config: its `[[envelope]]` tables, or, with
/// none, one 10-bin table per dispersed key. `columns` are the numeric
/// columns of the runs, to check names against.
pub fn definitions(
    tables: Option<&[RawEnvelope]>,
    dispersed: &[String],
    columns: &[String],
) -> ConfigResult<Vec<Definition>> {
    let Some(list) = tables else {
        return Ok(dispersed
            .iter()
            .map(|k| Definition {
                name: k.clone(),
                x: (k.clone(), Bins::Count(10)),
                y: None,
                criterion: Criterion::AnyFailure,
                levels: Vec::new(),
            })
            .collect());
    };
    let mut out = Vec::new();
    for (k, t) in list.iter().enumerate() {
        let path = format!("envelope.{k}");
        let column = |key: &str, c: &str| -> ConfigResult<String> {
            if !columns.iter().any(|x| x == c) {
                return Err(ConfigError::new(
                    format!("{path}.{key}"),
                    format!(
                        "no numeric column `{c}` in runs.parquet (dispersed keys and metrics are)"
                    ),
                ));
            }
            Ok(c.to_owned())
        };
        let x = column("x", &t.x)?;
        let y = t.y.as_deref().map(|y| column("y", y)).transpose()?;
        let criterion = Criterion::parse(t.criterion.as_deref(), &path)?;
        let name = t.name.clone().unwrap_or_else(|| match &y {
            Some(y) => format!("{x} x {y}"),
            None => x.clone(),
        });
        let levels = match &t.levels {
            None => vec![0.5],
            Some(l) if l.iter().all(|x| *x > 0.0 && *x < 1.0) => l.clone(),
            Some(_) => {
                return Err(ConfigError::new(
                    format!("{path}.levels"),
                    "expected a list of probabilities in (0, 1), e.g. [0.5, 0.01]",
                ))
            }
        };
        out.push(Definition {
            name,
            x: (x, bins(&t.x_bins, "x_bins", &path)?),
            y: match y {
                Some(y) => Some((y, bins(&t.y_bins, "y_bins", &path)?)),
                None => None,
            },
            criterion,
            levels,
        });
    }
    Ok(out)
}

/// Weighted isotonic (non-decreasing) regression by pool-adjacent-violators.
/// Returns the fitted values and whether any pooling was needed.
pub fn isotonic(values: &[f64], weights: &[f64]) -> (Vec<f64>, bool) {
    let mut blocks: Vec<(f64, f64, usize)> = Vec::new(); // (mean, weight, count)
    let mut pooled = false;
    for (v, w) in values.iter().zip(weights) {
        blocks.push((*v, *w, 1));
        while blocks.len() > 1 && blocks[blocks.len() - 2].0 > blocks[blocks.len() - 1].0 {
            let (m2, w2, c2) = blocks.pop().unwrap_or((0.0, 0.0, 0));
            let (m1, w1, c1) = blocks.pop().unwrap_or((0.0, 0.0, 0));
            let w = w1 + w2;
            let m = if w > 0.0 {
                (m1 * w1 + m2 * w2) / w
            } else {
                0.5 * (m1 + m2)
            };
            blocks.push((m, w, c1 + c2));
            pooled = true;
        }
    }
    (
        blocks
            .iter()
            .flat_map(|(m, _, c)| std::iter::repeat_n(*m, *c))
            .collect(),
        pooled,
    )
}

/// Where the monotone curve `p` over bin centres `c` first reaches `level`
/// (linear between centres); `Err(true)` if at the first bin already,
/// `Err(false)` if never.
fn crossing(c: &[f64], p: &[f64], level: f64) -> Result<f64, bool> {
    match p.iter().position(|v| *v >= level) {
        None => Err(false),
        Some(0) => Err(true),
        Some(j) => {
            let t = if p[j] > p[j - 1] {
                (level - p[j - 1]) / (p[j] - p[j - 1])
            } else {
                1.0
            };
            Ok(c[j - 1] + t * (c[j] - c[j - 1]))
        }
    }
}

/// Monte Carlo boundaries of the 2-D envelopes: for each x bin, the y at
/// which the monotone (isotonic, bin-count weighted) fit of the failure
/// probability crosses each level; the uncertainty band comes from the same
/// fit of the 95 % Wilson bounds (upper bound ⇒ lower y, and vice versa).
pub fn monte_carlo_boundaries(rows: &[BinRow], defs: &[Definition]) -> Vec<boundary::Point> {
    let mut out = Vec::new();
    for d in defs.iter().filter(|d| d.y.is_some()) {
        let cells: Vec<&BinRow> = rows.iter().filter(|r| r.envelope == d.name).collect();
        let mut xs: Vec<(f64, f64)> = cells.iter().map(|r| (r.x_lo, r.x_hi)).collect();
        xs.dedup();
        for (x_lo, x_hi) in xs {
            let col: Vec<&&BinRow> = cells
                .iter()
                .filter(|r| r.x_lo == x_lo && r.x_hi == x_hi && r.n > 0)
                .collect();
            if col.is_empty() {
                continue;
            }
            let c: Vec<f64> = col.iter().map(|r| 0.5 * (r.y_lo + r.y_hi)).collect();
            let w: Vec<f64> = col.iter().map(|r| r.n as f64).collect();
            let (p, pooled) = isotonic(&col.iter().map(|r| r.p_failure()).collect::<Vec<_>>(), &w);
            let (hi_p, _) = isotonic(
                &col.iter()
                    .map(|r| interval::wilson(r.failures, r.n, ALPHA).1)
                    .collect::<Vec<_>>(),
                &w,
            );
            let (lo_p, _) = isotonic(
                &col.iter()
                    .map(|r| interval::wilson(r.failures, r.n, ALPHA).0)
                    .collect::<Vec<_>>(),
                &w,
            );
            let (y_min, y_max) = (col[0].y_lo, col[col.len() - 1].y_hi);
            for level in &d.levels {
                let at = |v: Result<f64, bool>, below: f64, above: f64| match v {
                    Ok(y) => y,
                    Err(true) => below,
                    Err(false) => above,
                };
                let cross = crossing(&c, &p, *level);
                out.push(boundary::Point {
                    method: "monte_carlo",
                    level: *level,
                    boundary: d.name.clone(),
                    series: String::new(),
                    series_value: f64::NAN,
                    x: d.x.0.clone(),
                    x_value: 0.5 * (x_lo + x_hi),
                    y: d.y.as_ref().map_or(String::new(), |y| y.0.clone()),
                    y_critical: at(cross, y_min, f64::NAN),
                    y_safe: at(crossing(&c, &hi_p, *level), y_min, f64::NAN),
                    y_fail: at(crossing(&c, &lo_p, *level), y_min, y_max),
                    landings: col.iter().map(|r| r.n).sum(),
                    non_monotonic: pooled,
                    fails_at_min: cross == Err(true),
                    safe_at_max: cross == Err(false),
                    criterion: d.criterion.name(),
                });
            }
        }
    }
    out
}

/// A batch of `runs.parquet` rows: the columns the envelopes need.
#[derive(Debug, Clone, Default)]
pub struct Runs {
    /// The `Float64` columns read, by name.
    pub numeric: HashMap<String, Vec<f64>>,
    /// `sample_id`.
    pub sample_id: Vec<u64>,
    /// Outcome per row.
    pub outcome: Vec<String>,
    /// Per-mode flags.
    pub modes: PerMode<Vec<bool>>,
}

impl Runs {
    /// Rows.
    pub fn len(&self) -> usize {
        self.sample_id.len()
    }

    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.sample_id.is_empty()
    }

    /// Whether row `i` fails `criterion`.
    pub fn fails(&self, i: usize, criterion: &Criterion) -> bool {
        match criterion {
            Criterion::AnyFailure => self.outcome[i] != "stable",
            Criterion::Mode(m) => self.modes[*m][i],
        }
    }
}

/// What a `runs.parquet` holds, read from its footer alone.
#[derive(Debug, Clone, Default)]
pub struct Inspect {
    /// `Float64` column names in file order.
    pub numeric_names: Vec<String>,
    /// Key-value metadata.
    pub metadata: HashMap<String, String>,
    /// Rows.
    pub rows: u64,
}

fn open(path: &Path) -> anyhow::Result<ParquetRecordBatchReaderBuilder<File>> {
    let file =
        File::open(path).map_err(|e| anyhow::anyhow!("cannot open {}: {e}", path.display()))?;
    Ok(ParquetRecordBatchReaderBuilder::try_new(file)?)
}

/// The footer of `runs.parquet`: columns, metadata, row count.
pub fn inspect(path: &Path) -> anyhow::Result<Inspect> {
    let builder = open(path)?;
    let mut out = Inspect {
        rows: builder.metadata().file_metadata().num_rows() as u64,
        ..Default::default()
    };
    if let Some(kv) = builder.metadata().file_metadata().key_value_metadata() {
        for e in kv {
            out.metadata
                .insert(e.key.clone(), e.value.clone().unwrap_or_default());
        }
    }
    for f in builder.schema().fields() {
        if f.data_type() == &DataType::Float64 {
            out.numeric_names.push(f.name().clone());
        }
    }
    Ok(out)
}

/// Stream `runs.parquet` batch by batch, reading only `sample_id`,
/// `outcome`, the mode flags and the `Float64` columns in `columns`
/// (memory is one batch, whatever the number of rows).
pub fn scan(
    path: &Path,
    columns: &[String],
    mut f: impl FnMut(&Runs) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let builder = open(path)?;
    let schema = builder.schema().clone();
    let wanted: Vec<usize> = schema
        .fields()
        .iter()
        .enumerate()
        .filter(|(_, fl)| {
            let n = fl.name().as_str();
            n == "sample_id"
                || n == "outcome"
                || Outcome::from_name(n).is_some()
                || columns.iter().any(|c| c == n)
        })
        .map(|(i, _)| i)
        .collect();
    let mask =
        parquet::arrow::ProjectionMask::roots(builder.parquet_schema(), wanted.iter().copied());
    for batch in builder.with_projection(mask).build()? {
        let batch = batch?;
        let mut runs = Runs::default();
        for (i, fl) in batch.schema().fields().iter().enumerate() {
            let col = batch.column(i);
            match (fl.name().as_str(), fl.data_type()) {
                ("sample_id", _) => {
                    let a = typed::<UInt64Array>(col.as_ref(), "sample_id")?;
                    runs.sample_id.extend(a.values().iter());
                }
                ("outcome", _) => {
                    let s = arrow::compute::cast(col, &DataType::Utf8)?;
                    let s = typed::<StringArray>(s.as_ref(), "outcome")?;
                    runs.outcome
                        .extend(s.iter().map(|v| v.unwrap_or("").to_owned()));
                }
                (name, DataType::Boolean) => {
                    if let Some(m) = Outcome::from_name(name).filter(|m| *m != Outcome::Stable) {
                        let a = typed::<BooleanArray>(col.as_ref(), name)?;
                        runs.modes[m].extend(a.iter().map(|v| v.unwrap_or(false)));
                    }
                }
                (name, DataType::Float64) => {
                    // Nulls (a margin a mode does not have) read as NaN.
                    let a = typed::<Float64Array>(col.as_ref(), name)?;
                    runs.numeric.insert(
                        name.to_owned(),
                        a.iter().map(|v| v.unwrap_or(f64::NAN)).collect(),
                    );
                }
                _ => {}
            }
        }
        f(&runs)?;
    }
    Ok(())
}

/// One row of `envelope.parquet`.
#[derive(Debug, Clone, PartialEq)]
pub struct BinRow {
    /// Envelope name (`overall` for the whole campaign).
    pub envelope: String,
    /// Criterion name.
    pub criterion: &'static str,
    /// X column.
    pub x: String,
    /// X bin lower edge.
    pub x_lo: f64,
    /// X bin upper edge.
    pub x_hi: f64,
    /// Y column ("" for 1-D).
    pub y: String,
    /// Y bin lower edge (NaN for 1-D).
    pub y_lo: f64,
    /// Y bin upper edge.
    pub y_hi: f64,
    /// Landings in the bin.
    pub n: u64,
    /// Landings failing the criterion.
    pub failures: u64,
    /// Landings per mode flag (modes combine).
    pub per_mode: PerMode<u64>,
}

impl BinRow {
    /// Failure probability estimate.
    pub fn p_failure(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            self.failures as f64 / self.n as f64
        }
    }
}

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

    fn add(&mut self, runs: &Runs) -> anyhow::Result<()> {
        let xv = runs
            .numeric
            .get(&self.def.x.0)
            .ok_or_else(|| anyhow::anyhow!("no column {}", self.def.x.0))?;
        let yv = match &self.def.y {
            Some((y, _)) => Some(
                runs.numeric
                    .get(y)
                    .ok_or_else(|| anyhow::anyhow!("no column {y}"))?,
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
            if runs.fails(i, &self.def.criterion) {
                cell.failures += 1;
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
) -> anyhow::Result<Vec<BinRow>> {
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
    let mut overall = BinRow {
        envelope: "overall".into(),
        criterion: "any_failure",
        x: String::new(),
        x_lo: f64::NAN,
        x_hi: f64::NAN,
        y: String::new(),
        y_lo: f64::NAN,
        y_hi: f64::NAN,
        n: 0,
        failures: 0,
        per_mode: PerMode::default(),
    };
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
pub fn write(path: &Path, rows: &[BinRow], metadata: &[(String, String)]) -> anyhow::Result<()> {
    let mut fields = vec![
        Field::new("envelope", DataType::Utf8, false),
        Field::new("criterion", DataType::Utf8, false),
        Field::new("x", DataType::Utf8, false),
        Field::new("x_lo", DataType::Float64, false),
        Field::new("x_hi", DataType::Float64, false),
        Field::new("y", DataType::Utf8, false),
        Field::new("y_lo", DataType::Float64, false),
        Field::new("y_hi", DataType::Float64, false),
        Field::new("n", DataType::UInt64, false),
        Field::new("failures", DataType::UInt64, false),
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
    let schema = Arc::new(Schema::new(fields));
    let s = |f: &dyn Fn(&BinRow) -> String| {
        Arc::new(StringArray::from_iter_values(rows.iter().map(f))) as ArrayRef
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
        s(&|r| r.x.clone()),
        f(&|r| r.x_lo),
        f(&|r| r.x_hi),
        s(&|r| r.y.clone()),
        f(&|r| r.y_lo),
        f(&|r| r.y_hi),
        u(&|r| r.n),
        u(&|r| r.failures),
        f(&|r| r.p_failure()),
        f(&|r| interval::wilson(r.failures, r.n, ALPHA).0),
        f(&|r| interval::wilson(r.failures, r.n, ALPHA).1),
        f(&|r| interval::clopper_pearson(r.failures, r.n, ALPHA).0),
        f(&|r| interval::clopper_pearson(r.failures, r.n, ALPHA).1),
        f(&|r| 1.0 - interval::clopper_pearson_upper(r.failures, r.n, ALPHA)),
    ];
    for m in Outcome::FAILURES {
        cols.push(u(&|r| r.per_mode[m]));
    }
    let batch = RecordBatch::try_new(schema.clone(), cols)?;
    let mut w = crate::io::parquet::Writer::create(path, schema, metadata, &[])?;
    w.write(&batch)?;
    w.finish()
}

/// Recompute `envelope.parquet` in `dir` from its `runs.parquet`, with the
/// envelope definitions of `config` (a TOML table) or, without one, of the
/// config stored in the runs; rank the worst landings per mode on the way
/// (`worst.parquet`).
pub fn aggregate(dir: &Path, config: Option<&RawConfig>) -> anyhow::Result<Aggregate> {
    let runs_path = dir.join("runs.parquet");
    let info = inspect(&runs_path)?;
    let text = info.metadata.get("envelope.config").ok_or_else(|| {
        anyhow::anyhow!(
            "{} holds no envelope config: not a runs.parquet of this tool",
            runs_path.display()
        )
    })?;
    let stored = crate::config::Document::parse(text, "runs")
        .and_then(|d| Ok(d.raw()?))
        .map_err(|e| {
            anyhow::anyhow!(
                "{} holds a config this version cannot read: {e}",
                runs_path.display()
            )
        })?;
    let chosen = config.unwrap_or(&stored);
    let dispersed: Vec<String> = stored.dispersions.keys().cloned().collect();
    let defs = definitions(chosen.envelope.as_deref(), &dispersed, &info.numeric_names)?;
    let mut extra = dispersed.clone();
    extra.extend(worst::columns());
    let mut ranking = worst::Ranking::new();
    let mut histograms: Vec<Histogram> = Outcome::with_margins()
        .filter_map(|m| m.margin_column())
        .filter(|c| info.numeric_names.iter().any(|n| n == c))
        .map(|c| Histogram::new(c, c, -1.0, 1.0, 40, 0.0))
        .collect();
    let rows = tables(&runs_path, &defs, &extra, |runs| {
        ranking.add(runs, &dispersed);
        for h in &mut histograms {
            h.add(runs);
        }
    })?;
    let meta = crate::io::parquet::metadata(text, &[]);
    let path = dir.join("envelope.parquet");
    write(&path, &rows, &meta)?;
    let monte_carlo = monte_carlo_boundaries(&rows, &defs);
    if !monte_carlo.is_empty() {
        boundary::write_replacing(
            &dir.join("boundary.parquet"),
            "monte_carlo",
            &monte_carlo,
            &meta,
        )?;
    }
    let sens = sensitivity::analyse(&runs_path, &dispersed, info.rows)?;
    let sensitivity_path = dir.join("sensitivity.parquet");
    sensitivity::write(&sensitivity_path, &sens, &meta)?;
    let worst_path = dir.join("worst.parquet");
    worst::write(&worst_path, &ranking, &meta)?;
    Ok(Aggregate {
        requirements: chosen.requirements.clone(),
        landings: info.rows,
        rows,
        worst: ranking,
        worst_path,
        histograms,
        path,
        sensitivity: sens,
        sensitivity_path,
        monte_carlo,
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
) -> anyhow::Result<Vec<std::path::PathBuf>> {
    let mut files = Vec::new();
    let mut names: Vec<&str> = agg.rows[1..]
        .iter()
        .filter(|r| !r.y.is_empty())
        .map(|r| r.envelope.as_str())
        .collect();
    names.dedup();
    for (k, env) in names.iter().enumerate() {
        let rows: Vec<&BinRow> = agg.rows.iter().filter(|r| r.envelope == *env).collect();
        let cells: Vec<_> = rows
            .iter()
            .map(|r| (r.x_lo, r.x_hi, r.y_lo, r.y_hi, r.p_failure(), r.n))
            .collect();
        let (x, y) = (rows[0].x.as_str(), rows[0].y.as_str());
        let curve: Vec<(f64, f64)> = boundary
            .iter()
            .filter(|p| {
                p.x == x && p.y == y && p.criterion == rows[0].criterion && p.y_critical.is_finite()
            })
            .filter(|p| {
                p.series_value.is_nan()
                    || Some(p.series_value)
                        == boundary.iter().find(|q| q.x == x).map(|q| q.series_value)
            })
            .map(|p| (p.x_value, p.y_critical))
            .collect();
        let title = format!("{name}: P({}) — {env}", rows[0].criterion);
        files.extend(crate::io::plot::heat_map(
            &dir.join(format!("envelope_{k}")),
            &title,
            (x, y),
            &cells,
            &curve,
        )?);
    }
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

/// What `aggregate` computed.
#[derive(Debug, Clone)]
pub struct Aggregate {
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn isotonic_pools_violators_and_crossing_interpolates() {
        let (fit, pooled) = isotonic(&[0.0, 0.4, 0.2, 0.9], &[1.0, 1.0, 1.0, 2.0]);
        assert!(pooled);
        for (a, b) in fit.iter().zip([0.0, 0.3, 0.3, 0.9]) {
            assert!((a - b).abs() < 1e-12, "{fit:?}");
        }
        let (fit, pooled) = isotonic(&[0.1, 0.2], &[5.0, 5.0]);
        assert!(!pooled && fit == vec![0.1, 0.2]);
        let c = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(crossing(&c, &[0.0, 0.3, 0.3, 0.9], 0.6), Ok(3.5));
        assert_eq!(crossing(&c, &[0.7, 0.8, 0.9, 1.0], 0.5), Err(true));
        assert_eq!(crossing(&c, &[0.0, 0.1, 0.1, 0.2], 0.5), Err(false));
    }
}
