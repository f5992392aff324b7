//! Files out (every error naming its path, [`fs`]): Parquet tables (ZSTD, units, metadata, atomic rename), the
//! time-history recorder of one landing, and the SVG/PNG figures.

pub mod fault;
pub mod fs;
pub mod parquet;
pub mod plot;
pub mod timeseries;
