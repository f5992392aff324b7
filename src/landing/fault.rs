//! A test-only fault hook: `ENVELOPE_TEST_DIVERGE=<lo>:<hi>` ends every
//! landing whose touchdown horizontal speed lies in `[lo, hi]` m/s as a
//! `numerical_failure` (stage `integrate`) at its first step, so that the
//! tests can place numerical failures where a sweep or an envelope meets
//! them. Read once per process; unset (always, outside the tests) it costs
//! one load of a cached value per landing.

use std::sync::OnceLock;

/// The environment variable naming the band of touchdown horizontal speed.
pub const DIVERGE: &str = "ENVELOPE_TEST_DIVERGE";

/// The band, parsed once.
fn band() -> Option<(f64, f64)> {
    static BAND: OnceLock<Option<(f64, f64)>> = OnceLock::new();
    *BAND.get_or_init(|| {
        let v = std::env::var(DIVERGE).ok()?;
        let (lo, hi) = v.split_once(':')?;
        Some((lo.trim().parse().ok()?, hi.trim().parse().ok()?))
    })
}

/// Whether the tests asked a landing at this touchdown horizontal speed to
/// fail.
pub fn diverges(horizontal_mps: f64) -> bool {
    band().is_some_and(|(lo, hi)| (lo..=hi).contains(&horizontal_mps))
}
