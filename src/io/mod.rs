//! Files out (every error naming its path, [`fs`]): Parquet tables (ZSTD,
//! units, metadata, atomic rename), the time-history recorder of one
//! landing, the SVG/PNG figures, and the output folder's protocol
//! ([`folder`]: lock, progress, digests, manifest).

pub mod fault;
pub mod folder;
pub mod fs;
pub mod parquet;
pub mod plot;
pub mod timeseries;
