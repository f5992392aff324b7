//! `[[envelope]]` definitions: the binned columns, the bins, the failure
//! criterion and the Monte Carlo boundary levels.

use crate::config::error::{ConfigError, ConfigResult};
use crate::config::{RawBins, RawEnvelope};
use crate::landing::outcome::{Criterion, Outcome};

/// How one axis is binned.
#[derive(Debug, Clone, PartialEq)]
pub enum Bins {
    /// Equal bins over the observed range.
    Count(usize),
    /// Explicit ascending edges.
    Edges(Vec<f64>),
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

/// Most cells of one envelope (x bins times y bins): a 200 × 200 table is
/// a readable heat map; a 1000 × 1000 one took 600 MB to build and wrote
/// an 86 MB figure, twice (its SVG and `report.html`).
pub const MAX_CELLS: usize = 40_000;

/// Most cells of all a config's envelopes together.
pub const MAX_TOTAL_CELLS: usize = 200_000;

impl Bins {
    /// How many bins.
    fn count(&self) -> usize {
        match self {
            Bins::Count(n) => *n,
            Bins::Edges(e) => e.len() - 1,
        }
    }
}

/// Refuse an envelope of more than [`MAX_CELLS`] cells, or envelopes of
/// more than [`MAX_TOTAL_CELLS`] together, naming the table.
fn bounded(defs: &[Definition]) -> ConfigResult<()> {
    let mut total = 0;
    for (k, d) in defs.iter().enumerate() {
        let cells = d.x.1.count() * d.y.as_ref().map_or(1, |y| y.1.count());
        if cells > MAX_CELLS {
            return Err(ConfigError::new(
                format!("envelope.{k}"),
                format!(
                    "{cells} cells (x_bins times y_bins): at most {MAX_CELLS} an envelope; \
                     use fewer bins (e.g. 50 x 50)"
                ),
            ));
        }
        total += cells;
        if total > MAX_TOTAL_CELLS {
            return Err(ConfigError::new(
                format!("envelope.{k}"),
                format!(
                    "the envelopes up to this one hold {total} cells: at most \
                     {MAX_TOTAL_CELLS} together; drop envelopes or use fewer bins"
                ),
            ));
        }
    }
    Ok(())
}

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
    bounded(&out)?;
    Ok(out)
}
