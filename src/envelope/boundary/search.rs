//! The scan from below and bisection on one line of y ([`search`]).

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
