//! Parquet writing shared by every table: ZSTD, dictionary encoding only on
//! the string columns named, unit field metadata, key-value metadata, and an
//! atomic finish (write to a temporary name, then rename).

use std::collections::HashMap;
use std::fs::File;

use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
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

/// The unit suffix of a name (`_mps`), if it has one.
pub fn unit_suffix(name: &str) -> Option<&'static str> {
    UNITS
        .iter()
        .filter(|(suffix, _)| name.ends_with(suffix))
        .max_by_key(|(suffix, _)| suffix.len())
        .map(|(suffix, _)| *suffix)
}

/// The unit of a column: by its whole name for the columns whose unit is
/// that of another column (`x_lo` in the unit of the key named in `x`) or
/// none of the suffixes, else read off its name's suffix.
pub fn unit_of(name: &str) -> Option<&'static str> {
    const NAMED: [(&str, &str); 18] = [
        ("level", "1"),
        (
            "value",
            "1 (method spearman) or log-odds per standard deviation (logistic)",
        ),
        ("x_lo", "unit of the key named in x"),
        ("x_hi", "unit of the key named in x"),
        ("x_value", "unit of the key named in x"),
        ("y_lo", "unit of the key named in y"),
        ("y_hi", "unit of the key named in y"),
        ("y_critical", "unit of the key named in y"),
        ("y_safe", "unit of the key named in y"),
        ("y_fail", "unit of the key named in y"),
        ("y_lowest_fail", "unit of the key named in y"),
        ("y_highest_safe", "unit of the key named in y"),
        ("series_value", "unit of the key named in series"),
        ("mean_iterations", "count"),
        ("max_iterations", "count"),
        ("rocks_met", "count"),
        ("craters_met", "count"),
        (
            "first_contact_pad",
            "pad index (legs' order; NaN when no pad touched)",
        ),
    ];
    if let Some((_, u)) = NAMED.iter().find(|(k, _)| *k == name) {
        return Some(u);
    }
    unit_suffix(name).and_then(|s| UNITS.iter().find(|(k, _)| *k == s).map(|(_, u)| *u))
}

/// Unit suffixes of names and their units.
const UNITS: [(&str, &str); 18] = [
    ("_coefficient", "1"),
    ("_in_contact", "1 in contact, 0 not"),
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

/// A column of `array` (one column of a batch named `name`) as its Arrow
/// array type, or an error naming the column and the type expected.
pub fn typed<'a, T: arrow::array::Array + 'static>(
    array: &'a dyn arrow::array::Array,
    name: &str,
) -> crate::Result<&'a T> {
    array.as_any().downcast_ref::<T>().ok_or_else(|| {
        crate::err!(
            Stored,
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
        .ok_or_else(|| crate::err!(Stored, "{file} has no column {name}"))?;
    typed(c.as_ref(), name)
}

/// Attach `unit` field metadata when the name carries one.
pub fn with_unit(field: Field, name: &str) -> Field {
    match unit_of(name) {
        Some(u) => field.with_metadata(HashMap::from([("unit".to_string(), u.to_string())])),
        None => field,
    }
}

/// Open a Parquet file for reading (errors name the file).
pub fn reader(path: &Path) -> crate::Result<ParquetRecordBatchReaderBuilder<File>> {
    let file = crate::io::fs::open(path)?;
    ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| crate::err!(Stored, "cannot read {} as Parquet: {e}", path.display()))
}

/// The value of key-value metadata `key` in an opened file's footer.
pub fn footer_value(builder: &ParquetRecordBatchReaderBuilder<File>, key: &str) -> Option<String> {
    builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .and_then(|kv| kv.iter().find(|e| e.key == key))
        .and_then(|e| e.value.clone())
}

/// Every batch of a Parquet file (errors name the file).
pub fn read_all(path: &Path) -> crate::Result<Vec<RecordBatch>> {
    let named =
        |e: &dyn std::fmt::Display| crate::err!(Stored, "cannot read {}: {e}", path.display());
    let batches = reader(path)?.build().map_err(|e| named(&e))?;
    batches
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| named(&e))
}

/// Write one small table (one batch of `columns`) to `path`, atomically.
pub fn write_table(
    path: &Path,
    schema: SchemaRef,
    columns: Vec<arrow::array::ArrayRef>,
    metadata: &[(String, String)],
) -> crate::Result<()> {
    let batch = RecordBatch::try_new(schema.clone(), columns)?;
    let mut w = Writer::create(path, schema, metadata, &[])?;
    w.write(&batch)?;
    w.finish()
}

/// A Parquet file being written under a temporary name (removed if the
/// writer is dropped unfinished, e.g. on a full disk).
pub struct Writer {
    inner: Option<ArrowWriter<File>>,
    tmp: PathBuf,
    path: PathBuf,
    done: bool,
}

impl Drop for Writer {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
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
        let file = crate::io::fs::at("create", &tmp, File::create(&tmp))?;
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
        let inner = ArrowWriter::try_new(file, Arc::clone(&schema), Some(props.build()))
            .map_err(|e| crate::err!(Write, "cannot write {}: {e}", tmp.display()))?;
        Ok(Writer {
            inner: Some(inner),
            tmp,
            path: path.to_path_buf(),
            done: false,
        })
    }

    /// Append a batch.
    pub fn write(&mut self, batch: &RecordBatch) -> crate::Result<()> {
        let r = self.writer()?.write(batch);
        r.map_err(|e| self.failed(e))
    }

    /// Close the row group in flight (bounds memory).
    pub fn flush(&mut self) -> crate::Result<()> {
        let r = self.writer()?.flush();
        r.map_err(|e| self.failed(e))
    }

    /// Close the file, flush it to the disk and move it into place.
    pub fn finish(mut self) -> crate::Result<()> {
        let inner = self.inner.take();
        let inner = inner.ok_or_else(|| self.closed())?;
        let file = inner.into_inner().map_err(|e| self.failed(e))?;
        crate::io::fs::at("write", &self.tmp, file.sync_all())?;
        crate::io::fs::rename(&self.tmp, &self.path)?;
        self.done = true;
        Ok(())
    }

    fn writer(&mut self) -> crate::Result<&mut ArrowWriter<File>> {
        match self.inner.as_mut() {
            Some(w) => Ok(w),
            None => Err(crate::err!(
                Write,
                "{} is already closed",
                self.tmp.display()
            )),
        }
    }

    fn closed(&self) -> crate::Error {
        crate::err!(Write, "{} is already closed", self.tmp.display())
    }

    /// A write error, naming the file.
    fn failed(&self, e: parquet::errors::ParquetError) -> crate::Error {
        crate::err!(Write, "cannot write {}: {e}", self.tmp.display())
    }
}
