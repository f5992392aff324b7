//! The process's interrupt: SIGINT and SIGTERM raise one flag that every
//! landing looks at every [`CHECK_STEPS`] steps, so a long landing, a
//! sweep or a subset level stops within a second of the signal, not at
//! its end. The binary installs the flag it registers for the signals;
//! without one (tests, library users) no landing is ever interrupted.
//!
//! An interrupted landing is no verdict: its [`LandingResult`] says
//! `interrupted`, and every caller throws it away (a campaign's chunk, a
//! sweep's point, a subset level), to be landed again on `--resume`.
//!
//! [`LandingResult`]: super::outcome::LandingResult

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// Steps between two looks at the flag: a few milliseconds of landing.
pub const CHECK_STEPS: u64 = 4096;

static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// Make `flag` the process's interrupt (the first call wins).
pub fn install(flag: Arc<AtomicBool>) {
    let _ = FLAG.set(flag);
}

/// Whether the interrupt has been raised.
pub fn raised() -> bool {
    FLAG.get().is_some_and(|f| f.load(Ordering::Relaxed))
}
