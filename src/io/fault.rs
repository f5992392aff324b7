//! A test-only fault hook: `ENVELOPE_TEST_KILL_AT=<point>` makes the
//! process SIGKILL itself when it reaches the named point, so the tests can
//! kill a run at a deterministic place inside each phase and check that
//! `--resume` completes it exactly. Unset (always, outside the tests), a
//! point costs one environment lookup.

/// The environment variable naming the point to die at.
pub const KILL_AT: &str = "ENVELOPE_TEST_KILL_AT";

/// Die here if the tests asked for it.
pub fn point(name: &str) {
    if std::env::var(KILL_AT).is_ok_and(|v| v == name) {
        let _ = signal_hook::low_level::raise(signal_hook::consts::SIGKILL);
    }
}
