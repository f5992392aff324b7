//! Statistics: pure estimators and intervals, importing nothing from the
//! crate. The normal distribution ([`normal`]), binomial intervals
//! ([`interval`]), the isotonic fit ([`isotonic`]), the adaptive boundary
//! classifier ([`adaptive`]) and subset simulation ([`subset`]).

pub mod adaptive;
pub mod interval;
pub mod isotonic;
pub mod normal;
pub mod subset;
