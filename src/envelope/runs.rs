//! Reading `runs.parquet` in bounded memory: its footer alone
//! ([`inspect`]), or batch by batch with a column projection ([`scan`]).

use std::collections::HashMap;
use std::fs::File;
use std::path::Path;

use arrow::array::{BooleanArray, Float64Array, StringArray, UInt64Array};
use arrow::datatypes::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use super::Criterion;
use crate::io::parquet::typed;
use crate::landing::outcome::{Outcome, PerMode};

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
    /// `failure_stage` per row (`None` unless a numerical failure).
    pub failure_stage: Vec<Option<String>>,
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

    /// The verdict of row `i` on `criterion`: `None` for a numerical
    /// failure judged on one mode (as [`Criterion::verdict`]).
    pub fn verdict(&self, i: usize, criterion: &Criterion) -> Option<bool> {
        criterion.verdict_given(
            self.fails(i, criterion),
            self.modes[Outcome::NumericalFailure][i],
        )
    }

    /// Whether row `i` could not show `criterion` (it is censored): another
    /// mode that ends the run ([`Outcome::terminal`]: a tip-over, a body
    /// contact, a numerical failure) stopped it with this mode not flagged.
    /// A body contact that stops a landing in its first half second says
    /// nothing about whether it would have tipped over. Never for
    /// `any_failure`.
    pub fn censored(&self, i: usize, criterion: &Criterion) -> bool {
        match criterion {
            Criterion::AnyFailure => false,
            Criterion::Mode(m) => {
                !self.modes[*m][i]
                    && Outcome::FAILURES
                        .into_iter()
                        .any(|o| o != *m && o.terminal() && self.modes[o][i])
            }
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

fn open(path: &Path) -> crate::Result<ParquetRecordBatchReaderBuilder<File>> {
    crate::io::parquet::reader(path)
}

/// The footer of `runs.parquet`: columns, metadata, row count.
pub fn inspect(path: &Path) -> crate::Result<Inspect> {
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
    mut f: impl FnMut(&Runs) -> crate::Result<()>,
) -> crate::Result<()> {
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
                || n == "failure_stage"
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
                ("failure_stage", _) => {
                    let s = arrow::compute::cast(col, &DataType::Utf8)?;
                    let s = typed::<StringArray>(s.as_ref(), "failure_stage")?;
                    runs.failure_stage
                        .extend(s.iter().map(|v| v.map(str::to_owned)));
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows: a tip-over, a body contact, a body contact with a stroke
    /// exceedance before it, a stable landing.
    #[test]
    fn a_terminal_mode_censors_the_modes_it_pre_empts() {
        let mut runs = Runs {
            sample_id: (0..4).collect(),
            outcome: ["tip_over", "body_contact", "body_contact", "stable"]
                .map(String::from)
                .to_vec(),
            ..Default::default()
        };
        for m in Outcome::FAILURES {
            runs.modes[m] = vec![false; 4];
        }
        runs.modes[Outcome::TipOver][0] = true;
        runs.modes[Outcome::BodyContact][1] = true;
        runs.modes[Outcome::BodyContact][2] = true;
        runs.modes[Outcome::StrokeExceedance][2] = true;
        let tip = Criterion::Mode(Outcome::TipOver);
        let stroke = Criterion::Mode(Outcome::StrokeExceedance);
        let contact = Criterion::Mode(Outcome::BodyContact);
        let censored = |c: &Criterion| (0..4).map(|i| runs.censored(i, c)).collect::<Vec<_>>();
        // The body contacts say nothing about tip-over.
        assert_eq!(censored(&tip), [false, true, true, false]);
        // A stroke exceedance flagged before the body contact counts.
        assert_eq!(censored(&stroke), [true, true, false, false]);
        assert_eq!(censored(&contact), [true, false, false, false]);
        assert_eq!(censored(&Criterion::AnyFailure), [false; 4]);
    }
}
