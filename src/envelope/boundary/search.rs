//! The scan from below and bisection on one line of y ([`search`]).

/// What [`search`] found on one line of y.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bracket {
    /// Midpoint of the lower crossing's final bracket (NaN: never fails,
    /// or no decided safe value below the first failure).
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
    /// Landings with no verdict for the criterion (a `numerical_failure`
    /// judged on one failure mode).
    pub numerical_failures: u64,
    /// A bracket end, or a scan point between them, is next to a landing
    /// with no verdict: the crossing may lie anywhere up to it.
    pub near_numerical_failure: bool,
}

/// Scan `[lo, hi]` at `n` points from below, then bisect the first
/// safe-to-failing interval down to `tol (hi − lo)` (the lower crossing).
/// Where a scan point above the first failure is safe, the outcome is not
/// monotonic: the interval from the last safe scan point to the failing one
/// above it (if any) is bisected too, so that the band between the lowest
/// failing and the highest safe value is reported, not one crossing.
///
/// `verdict_at(y)` is `Some(fails)`, or `None` for a landing with no
/// verdict (a numerical failure judged on one mode): such a landing is
/// neither side. Brackets are taken between decided landings only; a
/// bisection whose midpoint has no verdict stops there, and the crossing
/// is flagged `near_numerical_failure` (never read across as safe).
pub fn search(
    (lo, hi): (f64, f64),
    n: usize,
    tol: f64,
    mut verdict_at: impl FnMut(f64) -> crate::Result<Option<bool>>,
) -> crate::Result<Bracket> {
    let grid: Vec<f64> = (0..n)
        .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
        .collect();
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
        numerical_failures: 0,
        near_numerical_failure: false,
    };
    let mut outcome = Vec::with_capacity(n);
    for y in &grid {
        let v = verdict_at(*y)?;
        b.numerical_failures += u64::from(v.is_none());
        outcome.push(v);
    }
    let (mut unknown, mut near) = (0u64, false);
    let mut bisect = |mut safe: f64, mut fail: f64| -> crate::Result<(f64, f64)> {
        while (fail - safe).abs() > tol * (hi - lo) {
            let mid = 0.5 * (safe + fail);
            match verdict_at(mid)? {
                Some(true) => fail = mid,
                Some(false) => safe = mid,
                None => {
                    unknown += 1;
                    near = true;
                    break;
                }
            }
        }
        Ok((safe, fail))
    };
    let decided = |j: usize, fails: bool| outcome[j] == Some(fails);
    let Some(first) = (0..n).find(|&j| decided(j, true)) else {
        // Never fails where decided: safe up to the highest decided value.
        if let Some(top) = (0..n).rev().find(|&j| decided(j, false)) {
            b.safe = grid[top];
            b.highest_safe = grid[top];
            b.safe_at_max = top == n - 1;
        }
        b.near_numerical_failure = b.numerical_failures > 0;
        return Ok(b);
    };
    let unknown_between = |a: usize, z: usize| (a + 1..z).any(|j| outcome[j].is_none());
    match (0..first).rev().find(|&j| decided(j, false)) {
        None if first == 0 => {
            b.fails_at_min = true;
            b.fail = lo;
            b.critical = lo;
        }
        // Only landings with no verdict below the first failure.
        None => {
            b.fail = grid[first];
            b.near_numerical_failure = true;
        }
        Some(j) => {
            b.near_numerical_failure |= unknown_between(j, first);
            let (safe, fail) = bisect(grid[j], grid[first])?;
            b.safe = safe;
            b.fail = fail;
            b.critical = 0.5 * (safe + fail);
        }
    }
    b.lowest_fail = b.fail;
    b.highest_safe = b.safe;
    if let Some(last_safe) = (first + 1..n).rev().find(|&j| decided(j, false)) {
        b.non_monotonic = true;
        b.highest_safe = match (last_safe + 1..n).find(|&j| decided(j, true)) {
            None => {
                b.near_numerical_failure |= last_safe < n - 1;
                if last_safe == n - 1 {
                    hi
                } else {
                    grid[last_safe]
                }
            }
            Some(above) => {
                b.near_numerical_failure |= unknown_between(last_safe, above);
                bisect(grid[last_safe], grid[above])?.0
            }
        };
    }
    b.numerical_failures += unknown;
    b.near_numerical_failure |= near;
    Ok(b)
}
