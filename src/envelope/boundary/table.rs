//! `boundary.parquet`: its rows written, read back, and replaced by method.

use super::*;

/// Write `boundary.parquet`.
pub fn write(path: &Path, points: &[Point], metadata: &[(String, String)]) -> crate::Result<()> {
    let fields = vec![
        Field::new("method", DataType::Utf8, false),
        Field::new("level", DataType::Float64, false),
        Field::new("boundary", DataType::Utf8, false),
        Field::new("criterion", DataType::Utf8, false),
        // Null for a sweep without series, and Monte Carlo rows.
        Field::new("series", DataType::Utf8, true),
        Field::new("series_value", DataType::Float64, false),
        Field::new("x", DataType::Utf8, false),
        Field::new("x_value", DataType::Float64, false),
        Field::new("y", DataType::Utf8, false),
        Field::new("y_critical", DataType::Float64, false),
        Field::new("y_safe", DataType::Float64, false),
        Field::new("y_fail", DataType::Float64, false),
        Field::new("y_lowest_fail", DataType::Float64, false),
        Field::new("y_highest_safe", DataType::Float64, false),
        Field::new("landings", DataType::UInt64, false),
        Field::new("non_monotonic", DataType::Boolean, false),
        Field::new("fails_at_min", DataType::Boolean, false),
        Field::new("safe_at_max", DataType::Boolean, false),
        Field::new("numerical_failures", DataType::UInt64, false),
        Field::new("near_numerical_failure", DataType::Boolean, false),
    ];
    let fields: Vec<Field> = fields
        .into_iter()
        .map(|f| with_unit(f.clone(), f.name()))
        .collect();
    let schema = Arc::new(Schema::new(fields));
    let s = |f: &dyn Fn(&Point) -> String| {
        Arc::new(StringArray::from_iter_values(points.iter().map(f))) as ArrayRef
    };
    let f = |g: &dyn Fn(&Point) -> f64| {
        Arc::new(Float64Array::from_iter_values(points.iter().map(g))) as ArrayRef
    };
    let b = |g: &dyn Fn(&Point) -> bool| {
        Arc::new(BooleanArray::from_iter(points.iter().map(|p| Some(g(p))))) as ArrayRef
    };
    let cols: Vec<ArrayRef> = vec![
        s(&|p| p.method.to_string()),
        f(&|p| p.level),
        s(&|p| p.boundary.clone()),
        s(&|p| p.criterion.to_string()),
        Arc::new(StringArray::from_iter(
            points
                .iter()
                .map(|p| Some(p.series.as_str()).filter(|v| !v.is_empty())),
        )) as ArrayRef,
        f(&|p| p.series_value),
        s(&|p| p.x.clone()),
        f(&|p| p.x_value),
        s(&|p| p.y.clone()),
        f(&|p| p.y_critical),
        f(&|p| p.y_safe),
        f(&|p| p.y_fail),
        f(&|p| p.y_lowest_fail),
        f(&|p| p.y_highest_safe),
        Arc::new(UInt64Array::from_iter_values(
            points.iter().map(|p| p.landings),
        )),
        b(&|p| p.non_monotonic),
        b(&|p| p.fails_at_min),
        b(&|p| p.safe_at_max),
        Arc::new(UInt64Array::from_iter_values(
            points.iter().map(|p| p.numerical_failures),
        )),
        b(&|p| p.near_numerical_failure),
    ];
    crate::io::parquet::write_table(path, schema, cols, metadata)
}

/// Read `boundary.parquet` back (for replacing one method's rows).
pub fn read(path: &Path) -> crate::Result<Vec<Point>> {
    let reader = crate::io::parquet::reader(path)?.build()?;
    let mut out = Vec::new();
    for b in reader {
        let b = b?;
        use crate::io::parquet::column;
        let st = |n: &str| column::<StringArray>(&b, n, "boundary.parquet");
        let fl = |n: &str| column::<Float64Array>(&b, n, "boundary.parquet");
        let bo = |n: &str| column::<BooleanArray>(&b, n, "boundary.parquet");
        let (method, boundary, criterion, series, x, y) = (
            st("method")?,
            st("boundary")?,
            st("criterion")?,
            st("series")?,
            st("x")?,
            st("y")?,
        );
        let (level, sv, xv, yc, ys, yf) = (
            fl("level")?,
            fl("series_value")?,
            fl("x_value")?,
            fl("y_critical")?,
            fl("y_safe")?,
            fl("y_fail")?,
        );
        let (ylf, yhs) = (fl("y_lowest_fail")?, fl("y_highest_safe")?);
        let (nm, fm, sm) = (
            bo("non_monotonic")?,
            bo("fails_at_min")?,
            bo("safe_at_max")?,
        );
        let landings = column::<UInt64Array>(&b, "landings", "boundary.parquet")?;
        // A table written before the columns existed had no undecided
        // landings counted: none and false.
        let failures = b
            .column_by_name("numerical_failures")
            .and_then(|c| c.as_any().downcast_ref::<UInt64Array>().cloned());
        let near = b
            .column_by_name("near_numerical_failure")
            .and_then(|c| c.as_any().downcast_ref::<BooleanArray>().cloned());
        for i in 0..b.num_rows() {
            let method = PointMethod::from_name(method.value(i));
            let criterion = Criterion::from_name(criterion.value(i)).ok_or_else(|| {
                crate::err!(
                    Stored,
                    "boundary.parquet: unknown criterion {}",
                    criterion.value(i)
                )
            })?;
            out.push(Point {
                method,
                level: level.value(i),
                boundary: boundary.value(i).to_owned(),
                series: if arrow::array::Array::is_null(series, i) {
                    String::new()
                } else {
                    series.value(i).to_owned()
                },
                series_value: sv.value(i),
                x: x.value(i).to_owned(),
                x_value: xv.value(i),
                y: y.value(i).to_owned(),
                y_critical: yc.value(i),
                y_safe: ys.value(i),
                y_fail: yf.value(i),
                y_lowest_fail: ylf.value(i),
                y_highest_safe: yhs.value(i),
                landings: landings.value(i),
                non_monotonic: nm.value(i),
                fails_at_min: fm.value(i),
                safe_at_max: sm.value(i),
                numerical_failures: failures.as_ref().map_or(0, |c| c.value(i)),
                near_numerical_failure: near.as_ref().is_some_and(|c| c.value(i)),
                criterion,
            });
        }
    }
    Ok(out)
}

/// Write `boundary.parquet` with `points` replacing the rows of the
/// `methods` that wrote them, keeping the other methods' rows already in
/// the file.
pub fn write_replacing(
    path: &Path,
    methods: &[&str],
    points: &[Point],
    metadata: &[(String, String)],
) -> crate::Result<()> {
    let mut all: Vec<Point> = if path.exists() {
        read(path)?
            .into_iter()
            .filter(|p| !methods.contains(&p.method.name()))
            .collect()
    } else {
        Vec::new()
    };
    all.extend(points.iter().cloned());
    // One row order whichever method wrote last (a resumed run's table is
    // the uninterrupted run's): by method, stable within it.
    all.sort_by_key(|p| p.method);
    write(path, &all, metadata)
}
