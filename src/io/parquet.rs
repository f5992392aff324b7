//! Parquet writing shared by every table: ZSTD, dictionary encoding only on
//! the string columns named, unit field metadata, key-value metadata, and an
//! atomic finish (write to a temporary name, then rename).

use std::collections::HashMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow::datatypes::{Field, SchemaRef};
use arrow::record_batch::RecordBatch;
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties};
use parquet::schema::types::ColumnPath;

/// The key-value metadata every table carries: the tool's version
/// (`envelope.version`), the resolved config it was made with
/// (`envelope.config`) and any further `envelope.<key>` entries.
pub fn metadata(config_toml: &str, extra: &[(&str, String)]) -> Vec<(String, String)> {
    let mut out = vec![
        (
            "envelope.version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        ("envelope.config".to_string(), config_toml.to_string()),
    ];
    out.extend(
        extra
            .iter()
            .map(|(k, v)| (format!("envelope.{k}"), v.clone())),
    );
    out
}

/// The unit of a column, read off its name's suffix.
pub fn unit_of(name: &str) -> Option<&'static str> {
    const UNITS: [(&str, &str); 16] = [
        ("_mps", "m/s"),
        ("_mps2", "m/s^2"),
        ("_dps", "deg/s"),
        ("_deg", "deg"),
        ("_rad", "rad"),
        ("_m", "m"),
        ("_s", "s"),
        ("_n", "N"),
        ("_j", "J"),
        ("_kg", "kg"),
        ("_g", "g (9.80665 m/s^2)"),
        ("_pa", "Pa"),
        ("_hz", "Hz"),
        ("_kg_m3", "kg/m^3"),
        ("_n_per_m", "N/m"),
        ("_fraction", "1"),
    ];
    UNITS
        .iter()
        .filter(|(suffix, _)| name.ends_with(suffix))
        .max_by_key(|(suffix, _)| suffix.len())
        .map(|(_, unit)| *unit)
}

/// A column of `array` (one column of a batch named `name`) as its Arrow
/// array type, or an error naming the column and the type expected.
pub fn typed<'a, T: arrow::array::Array + 'static>(
    array: &'a dyn arrow::array::Array,
    name: &str,
) -> crate::Result<&'a T> {
    array.as_any().downcast_ref::<T>().ok_or_else(|| {
        crate::err!(
            "column {name} is {}, expected {}",
            array.data_type(),
            std::any::type_name::<T>().rsplit("::").next().unwrap_or("")
        )
    })
}

/// Column `name` of a batch as its Arrow array type (`file` names the table
/// in the error).
pub fn column<'a, T: arrow::array::Array + 'static>(
    batch: &'a RecordBatch,
    name: &str,
    file: &str,
) -> crate::Result<&'a T> {
    let c = batch
        .column_by_name(name)
        .ok_or_else(|| crate::err!("{file} has no column {name}"))?;
    typed(c.as_ref(), name)
}

/// Attach `unit` field metadata when the name carries one.
pub fn with_unit(field: Field, name: &str) -> Field {
    match unit_of(name) {
        Some(u) => field.with_metadata(HashMap::from([("unit".to_string(), u.to_string())])),
        None => field,
    }
}

/// A Parquet file being written under a temporary name.
pub struct Writer {
    inner: ArrowWriter<File>,
    tmp: PathBuf,
    path: PathBuf,
}

impl Writer {
    /// Start `path` (written as `path.tmp` until [`Writer::finish`]).
    pub fn create(
        path: &Path,
        schema: SchemaRef,
        metadata: &[(String, String)],
        dictionary_columns: &[&str],
    ) -> crate::Result<Writer> {
        Self::with_row_groups(path, schema, metadata, dictionary_columns, None)
    }

    /// As [`Writer::create`], cutting row groups every `rows` rows (memory
    /// holds at most one row group; fewer row groups keep the footer small).
    pub fn with_row_groups(
        path: &Path,
        schema: SchemaRef,
        metadata: &[(String, String)],
        dictionary_columns: &[&str],
        rows: Option<usize>,
    ) -> crate::Result<Writer> {
        let tmp = path.with_extension("parquet.tmp");
        let file =
            File::create(&tmp).map_err(|e| crate::err!("cannot create {}: {e}", tmp.display()))?;
        let mut props = WriterProperties::builder()
            .set_compression(Compression::ZSTD(ZstdLevel::try_new(3)?))
            .set_dictionary_enabled(false)
            // Column-chunk statistics only: page-level indexes of every row
            // group would be held in memory until the file closes.
            .set_statistics_enabled(EnabledStatistics::Chunk)
            .set_max_row_group_row_count(rows)
            .set_key_value_metadata(Some(
                metadata
                    .iter()
                    .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
                    .collect(),
            ));
        for c in dictionary_columns {
            props = props.set_column_dictionary_enabled(ColumnPath::from(*c), true);
        }
        let inner = ArrowWriter::try_new(file, Arc::clone(&schema), Some(props.build()))?;
        Ok(Writer {
            inner,
            tmp,
            path: path.to_path_buf(),
        })
    }

    /// Append a batch.
    pub fn write(&mut self, batch: &RecordBatch) -> crate::Result<()> {
        self.inner.write(batch)?;
        Ok(())
    }

    /// Close the row group in flight (bounds memory).
    pub fn flush(&mut self) -> crate::Result<()> {
        self.inner.flush()?;
        Ok(())
    }

    /// Close the file and move it into place.
    pub fn finish(self) -> crate::Result<()> {
        self.inner.close()?;
        std::fs::rename(&self.tmp, &self.path)
            .map_err(|e| crate::err!("cannot move {} into place: {e}", self.path.display()))?;
        Ok(())
    }
}
