//! Monte Carlo boundaries of the 2-D envelopes: a monotone (isotonic) fit
//! of each x-bin column of failure probabilities, and where it crosses each
//! level, with a band from the same fit of the Wilson bounds.

use super::{boundary, BinRow, Definition};
use crate::stats::interval;
use crate::stats::isotonic::isotonic;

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
                    .map(|r| r.interval(interval::wilson).1)
                    .collect::<Vec<_>>(),
                &w,
            );
            let (lo_p, _) = isotonic(
                &col.iter()
                    .map(|r| r.interval(interval::wilson).0)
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
                let safe = at(crossing(&c, &hi_p, *level), y_min, f64::NAN);
                let fail = at(crossing(&c, &lo_p, *level), y_min, y_max);
                out.push(boundary::Point {
                    method: boundary::PointMethod::MonteCarlo,
                    level: *level,
                    boundary: d.name.clone(),
                    series: String::new(),
                    series_value: f64::NAN,
                    x: d.x.0.clone(),
                    x_value: 0.5 * (x_lo + x_hi),
                    y: d.y.as_ref().map_or(String::new(), |y| y.0.clone()),
                    y_critical: at(cross, y_min, f64::NAN),
                    y_safe: safe,
                    y_fail: fail,
                    y_lowest_fail: fail,
                    y_highest_safe: safe,
                    landings: col.iter().map(|r| r.n).sum(),
                    non_monotonic: pooled,
                    fails_at_min: cross == Err(true),
                    safe_at_max: cross == Err(false),
                    // The column's landings with no verdict (its bins'
                    // band already counts them failed on its safe side).
                    numerical_failures: col.iter().map(|r| r.numerical_failures).sum(),
                    near_numerical_failure: false,
                    criterion: d.criterion,
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_interpolates() {
        let c = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(crossing(&c, &[0.0, 0.3, 0.3, 0.9], 0.6), Ok(3.5));
        assert_eq!(crossing(&c, &[0.7, 0.8, 0.9, 1.0], 0.5), Err(true));
        assert_eq!(crossing(&c, &[0.0, 0.1, 0.1, 0.2], 0.5), Err(false));
    }
}
