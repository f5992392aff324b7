//! The worst landings per failure mode, ranked by that mode's margin (the
//! most negative first), streamed from `runs.parquet` in bounded memory and
//! written as `worst.parquet` (`mode`, `rank`, `sample_id`, `margin`,
//! `outcome`), each with the inputs that replay it.

use std::path::Path;
use std::sync::Arc;

use arrow::array::{ArrayRef, Float64Array, StringArray, UInt64Array};
use arrow::datatypes::{DataType, Field, Schema};

use super::Runs;
use crate::landing::outcome::Outcome;

/// How many worst landings are kept per mode.
pub const WORST: usize = 5;

/// One of the worst landings of a mode.
#[derive(Debug, Clone, PartialEq)]
pub struct Worst {
    /// The mode whose margin ranks it.
    pub mode: Outcome,
    /// Rank within the mode, 1 = worst.
    pub rank: u64,
    /// Case index.
    pub sample_id: u64,
    /// Outcome of the landing.
    pub outcome: String,
    /// The mode's margin (dimensionless, negative failed).
    pub margin: f64,
    /// Dispersed inputs `(key, value)` that replay the case.
    pub inputs: Vec<(String, f64)>,
}

/// The margin columns the ranking reads.
pub fn columns() -> Vec<String> {
    Outcome::with_margins()
        .filter_map(|m| m.margin_column())
        .map(str::to_owned)
        .collect()
}

/// The `n` lowest-margin landings of every mode seen so far.
#[derive(Debug, Clone, Default)]
pub struct Ranking {
    /// Per mode with a margin, worst first.
    pub lists: Vec<(Outcome, Vec<Worst>)>,
}

impl Ranking {
    /// An empty ranking over every mode with a margin.
    pub fn new() -> Ranking {
        Ranking {
            lists: Outcome::with_margins().map(|m| (m, Vec::new())).collect(),
        }
    }

    /// Take in one batch of runs (rows with a null margin, such as
    /// numerical failures, are not ranked).
    pub fn add(&mut self, runs: &Runs, dispersed: &[String]) {
        for (mode, list) in &mut self.lists {
            let Some(margins) = mode.margin_column().and_then(|c| runs.numeric.get(c)) else {
                continue;
            };
            for (i, m) in margins.iter().enumerate() {
                if !m.is_finite() || (list.len() == WORST && *m >= list[WORST - 1].margin) {
                    continue;
                }
                let at = list.partition_point(|w| w.margin <= *m);
                list.insert(
                    at,
                    Worst {
                        mode: *mode,
                        rank: 0,
                        sample_id: runs.sample_id[i],
                        outcome: runs.outcome[i].clone(),
                        margin: *m,
                        inputs: dispersed
                            .iter()
                            .filter_map(|k| runs.numeric.get(k).map(|c| (k.clone(), c[i])))
                            .collect(),
                    },
                );
                list.truncate(WORST);
            }
        }
        for (_, list) in &mut self.lists {
            for (k, w) in list.iter_mut().enumerate() {
                w.rank = k as u64 + 1;
            }
        }
    }

    /// Every kept landing, mode by mode, worst first.
    pub fn all(&self) -> impl Iterator<Item = &Worst> {
        self.lists.iter().flat_map(|(_, l)| l.iter())
    }
}

/// Write `worst.parquet`.
pub fn write(path: &Path, ranking: &Ranking, metadata: &[(String, String)]) -> crate::Result<()> {
    let rows: Vec<&Worst> = ranking.all().collect();
    let schema = Arc::new(Schema::new(vec![
        Field::new("mode", DataType::Utf8, false),
        Field::new("rank", DataType::UInt64, false),
        Field::new("sample_id", DataType::UInt64, false),
        crate::io::parquet::with_unit(Field::new("margin", DataType::Float64, false), "_fraction"),
        Field::new("outcome", DataType::Utf8, false),
    ]));
    let cols: Vec<ArrayRef> = vec![
        Arc::new(StringArray::from_iter_values(
            rows.iter().map(|w| w.mode.name()),
        )),
        Arc::new(UInt64Array::from_iter_values(rows.iter().map(|w| w.rank))),
        Arc::new(UInt64Array::from_iter_values(
            rows.iter().map(|w| w.sample_id),
        )),
        Arc::new(Float64Array::from_iter_values(
            rows.iter().map(|w| w.margin),
        )),
        Arc::new(StringArray::from_iter_values(
            rows.iter().map(|w| w.outcome.as_str()),
        )),
    ];
    crate::io::parquet::write_table(path, schema, cols, metadata)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_lowest_margins_in_order_across_batches() {
        let mut r = Ranking::new();
        let col = Outcome::TipOver.margin_column().unwrap();
        for batch in [vec![0.5, -0.2, 0.1, 0.9], vec![-0.7, 0.3, f64::NAN, 0.0]] {
            let n = batch.len();
            let mut runs = Runs {
                sample_id: (0..n as u64).collect(),
                outcome: vec!["stable".into(); n],
                ..Default::default()
            };
            runs.numeric.insert(col.to_owned(), batch);
            r.add(&runs, &[]);
        }
        let tip: Vec<f64> = r.lists[0].1.iter().map(|w| w.margin).collect();
        assert_eq!(tip, vec![-0.7, -0.2, 0.0, 0.1, 0.3]);
        assert_eq!(
            r.lists[0].1.iter().map(|w| w.rank).collect::<Vec<_>>(),
            vec![1, 2, 3, 4, 5]
        );
        assert!(r.lists[1].1.is_empty());
    }
}
