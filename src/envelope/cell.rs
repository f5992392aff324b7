//! One cell of an envelope (a row of `envelope.parquet`): its landings,
//! failures and the landings with no verdict on its criterion, and the
//! intervals that hold whatever those were.

use super::ALPHA;
use crate::landing::outcome::PerMode;
use crate::stats::interval;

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
    /// Landings with no verdict for the criterion: the numerical failures,
    /// for a single mode's criterion ([`Criterion::verdict`]); 0 for
    /// `any_failure`, where a numerical failure is a failure.
    pub numerical_failures: u64,
    /// Landings per mode flag (modes combine).
    pub per_mode: PerMode<u64>,
}

impl BinRow {
    /// The empty `overall` row (the whole campaign, any failure).
    pub fn overall() -> BinRow {
        BinRow {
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
            numerical_failures: 0,
            per_mode: PerMode::default(),
        }
    }

    /// Failure probability estimate over the decided landings.
    pub fn p_failure(&self) -> f64 {
        let decided = self.n - self.numerical_failures;
        if decided == 0 {
            f64::NAN
        } else {
            self.failures as f64 / decided as f64
        }
    }

    /// A two-sided interval of the failure probability that holds whatever
    /// the undecided landings were: its lower end counts them safe, its
    /// upper end failed (`bounds` is [`interval::wilson`] or
    /// [`interval::clopper_pearson`]).
    pub fn interval(&self, bounds: fn(u64, u64, f64) -> (f64, f64)) -> (f64, f64) {
        let lo = bounds(self.failures, self.n, ALPHA).0;
        let hi = bounds(self.failures + self.numerical_failures, self.n, ALPHA).1;
        (lo, hi)
    }

    /// The one-sided 95 % lower bound on P(safe), the undecided landings
    /// counted as failed.
    pub fn p_safe_lower_95(&self) -> f64 {
        1.0 - interval::clopper_pearson_upper(
            self.failures + self.numerical_failures,
            self.n,
            ALPHA,
        )
    }
}
