//! A test-only fault hook: `ENVELOPE_TEST_KILL_AT=<point>` makes the
//! process SIGKILL itself when it reaches the named point
//! (`<point>:int` raises SIGINT instead, as a Ctrl-C there would;
//! `<point>:stop` SIGSTOPs it until the test sends SIGCONT), so the
//! tests can stop a run at a deterministic place inside each phase and
//! check that `--resume` completes it exactly. Unset (always, outside the
//! tests), a point costs one environment lookup.
//!
//! Points: `part:<first sample id>` (after that part is committed),
//! `join` (runs.parquet written, manifest not yet), `envelopes`
//! (envelope.parquet written, the other tables not yet), `sweeps`
//! (boundary.parquet written, its plots not yet), `plots` (heat maps
//! drawn, margins not yet), `report` (every table and plot done,
//! summary.json not yet).

/// The environment variable naming the point to stop at.
pub const KILL_AT: &str = "ENVELOPE_TEST_KILL_AT";

/// Stop here if the tests asked for it.
pub fn point(name: &str) {
    let Ok(v) = std::env::var(KILL_AT) else {
        return;
    };
    if v == name {
        let _ = signal_hook::low_level::raise(signal_hook::consts::SIGKILL);
    } else if v.strip_suffix(":int") == Some(name) {
        let _ = signal_hook::low_level::raise(signal_hook::consts::SIGINT);
    } else if v.strip_suffix(":stop") == Some(name) {
        let _ = signal_hook::low_level::raise(signal_hook::consts::SIGSTOP);
    }
}
