//! The subset campaign's tables: its level files, `runs.parquet` (every
//! level joined) and `reliability.parquet`.

use super::*;

/// The schema of a level file and of a subset campaign's `runs.parquet`:
/// the campaign's row layout plus the subset columns.
pub(super) fn subset_schema(c: &Campaign) -> (SchemaRef, SchemaRef) {
    let base = rows::schema(&c.spec.dims, &c.layout());
    let mut fields: Vec<Field> = base.fields().iter().map(|f| f.as_ref().clone()).collect();
    fields.push(Field::new("subset_mode", DataType::Utf8, false));
    for k in ["level", "chain", "step"] {
        fields.push(Field::new(k, DataType::UInt64, false));
    }
    fields.push(unit_field(
        "limit_state",
        "1 (the subset mode's margin, g; -inf: no margin, counted as failed)",
    ));
    for d in &c.spec.dims {
        fields.push(unit_field(
            &format!("u.{}", d.key),
            "1 (standard-normal coordinate of the key)",
        ));
    }
    (base, Arc::new(Schema::new(fields)))
}

pub(super) fn subset_writer(
    c: &Campaign,
    path: &Path,
    schema: SchemaRef,
) -> crate::Result<crate::io::parquet::Writer> {
    let meta = crate::io::parquet::metadata(
        &c.plan.text(),
        &[
            ("method", "subset".to_string()),
            ("seed", c.spec.seed.to_string()),
        ],
    );
    crate::io::parquet::Writer::create(path, schema, &meta, &["outcome", "failure_stage"])
}

/// One level shard's rows (mode `index`), atomically.
pub(super) fn write_level(
    c: &Campaign,
    plan: &Plan,
    path: &Path,
    (index, level): (usize, usize),
    records: &[Record],
) -> crate::Result<()> {
    crate::io::fs::create_dir_all(path.parent().unwrap_or(Path::new(".")))?;
    let layout = c.layout();
    let (base, schema) = subset_schema(c);
    let mut w = subset_writer(c, path, schema.clone())?;
    for chunk in records.chunks(4096) {
        let rows: Vec<Row> = chunk.iter().map(|r| r.3.clone()).collect();
        let b = rows::batch(&base, &rows, &layout)?;
        let mut cols: Vec<ArrayRef> = b.columns().to_vec();
        cols.push(Arc::new(StringArray::from_iter_values(
            chunk.iter().map(|_| plan.modes[index].name()),
        )));
        let key = |f: fn(&Key) -> usize| -> ArrayRef {
            Arc::new(UInt64Array::from_iter_values(
                chunk.iter().map(|r| f(&r.0) as u64),
            ))
        };
        cols.push(key(|k| k.level));
        cols.push(key(|k| k.chain));
        cols.push(key(|k| k.step));
        cols.push(Arc::new(Float64Array::from_iter_values(
            chunk.iter().map(|r| r.2),
        )));
        for j in 0..c.spec.dims.len() {
            cols.push(Arc::new(Float64Array::from_iter_values(
                chunk.iter().map(|r| r.1[j]),
            )));
        }
        w.write(&RecordBatch::try_new(schema.clone(), cols)?)?;
    }
    w.finish()?;
    let expected = level_expected(c, plan.modes[index], level, records.len() as u64);
    crate::io::folder::write_digest(path, &expected)
}

/// `runs.parquet`: the level files' rows, mode by mode and level by level
/// (each level's shards in order); the rows it holds.
pub(super) fn join_levels(c: &Campaign, path: &Path, files: &[Vec<PathBuf>]) -> crate::Result<u64> {
    let (_, schema) = subset_schema(c);
    let mut w = subset_writer(c, path, schema.clone())?;
    let mut rows = 0;
    for f in files.iter().flatten() {
        for b in crate::io::parquet::read_all(f)? {
            rows += b.num_rows() as u64;
            let b = RecordBatch::try_new(schema.clone(), b.columns().to_vec())
                .map_err(|e| crate::err!(Stored, "{}: {e}", f.display()))?;
            w.write(&b)?;
        }
    }
    w.finish()?;
    Ok(rows)
}

pub(super) fn unit_field(name: &str, unit: &str) -> Field {
    Field::new(name, DataType::Float64, false).with_metadata(std::collections::HashMap::from([(
        "unit".to_string(),
        unit.to_string(),
    )]))
}

/// `reliability.parquet`: one row per mode.
pub(super) fn write_reliability(
    c: &Campaign,
    path: &std::path::Path,
    modes: &[ModeEstimate],
) -> crate::Result<()> {
    let schema = Arc::new(Schema::new(vec![
        Field::new("mode", DataType::Utf8, false),
        unit_field("p_failure", "1 (probability)"),
        unit_field(
            "cov",
            "1 (coefficient of variation, chain and sibling-chain correlation included)",
        ),
        unit_field("p_failure_lower_95", "1 (probability)"),
        unit_field("p_failure_upper_95", "1 (probability)"),
        Field::new("levels", DataType::UInt64, false),
        Field::new("thresholds", DataType::Utf8, false),
        Field::new("landings", DataType::UInt64, false),
        Field::new("numerical_failures", DataType::UInt64, false),
        Field::new("converged", DataType::Boolean, false),
        unit_field(
            "p_failure_bound",
            "1 (probability; not converged: P(fail) is at most this, NaN when converged)",
        ),
    ]));
    let f = |get: fn(&ModeEstimate) -> f64| -> ArrayRef {
        Arc::new(Float64Array::from_iter_values(modes.iter().map(get)))
    };
    let cols: Vec<ArrayRef> = vec![
        Arc::new(StringArray::from_iter_values(
            modes.iter().map(|m| m.mode.name()),
        )),
        f(|m| m.estimate.probability),
        f(|m| m.estimate.cov),
        f(|m| m.estimate.interval_95.0),
        f(|m| m.estimate.interval_95.1),
        Arc::new(UInt64Array::from_iter_values(
            modes.iter().map(|m| m.estimate.levels.len() as u64),
        )),
        Arc::new(StringArray::from_iter_values(modes.iter().map(|m| {
            m.estimate
                .levels
                .iter()
                .map(|l| format!("{:e}", l.threshold))
                .collect::<Vec<_>>()
                .join(";")
        }))),
        Arc::new(UInt64Array::from_iter_values(
            modes.iter().map(|m| m.landings),
        )),
        Arc::new(UInt64Array::from_iter_values(
            modes.iter().map(|m| m.numerical_failures),
        )),
        Arc::new(BooleanArray::from_iter(
            modes.iter().map(|m| Some(m.estimate.converged)),
        )),
        f(|m| m.estimate.bound()),
    ];
    let meta = crate::io::parquet::metadata(&c.plan.text(), &[("method", "subset".into())]);
    crate::io::parquet::write_table(path, schema, cols, &meta)
}
