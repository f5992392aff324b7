"""Read runs.parquet as an analyst would and assert the column types.

Usage: python3 .ci/interop.py DIR (a campaign output folder).
"""
import sys

import pandas as pd
import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq

path = sys.argv[1] + "/runs.parquet"

t = pq.read_table(path)
s = t.schema
assert s.field("sample_id").type == pa.uint64() and not s.field("sample_id").nullable
assert pa.types.is_dictionary(s.field("outcome").type), s.field("outcome").type
assert s.field("tip_over").type == pa.bool_()
assert s.field("max_stroke_fraction").type == pa.float64()
assert s.field("touchdown.vertical_velocity_mps").type == pa.float64()
assert s.field("min_stability_margin_m").metadata[b"unit"] == b"m"
meta = pq.read_metadata(path).metadata
assert b"envelope.config" in meta and b"envelope.version" in meta and b"envelope.seed" in meta

df = pd.read_parquet(path)
assert str(df["sample_id"].dtype) == "uint64", df["sample_id"].dtype
assert str(df["outcome"].dtype) == "category", df["outcome"].dtype
assert str(df["tip_over"].dtype) == "bool", df["tip_over"].dtype
assert str(df["peak_cg_accel_g"].dtype) == "float64"
assert df["sample_id"].is_monotonic_increasing and df["sample_id"].is_unique
assert set(df["outcome"].cat.categories) <= {
    "stable", "tip_over", "stroke_exceedance", "body_contact", "over_g", "numerical_failure"}

p = pl.read_parquet(path)
assert p.schema["sample_id"] == pl.UInt64
assert p.schema["outcome"] in (pl.Categorical, pl.Enum) or isinstance(p.schema["outcome"], pl.Categorical)
assert p.schema["tip_over"] == pl.Boolean
assert p.schema["max_stroke_fraction"] == pl.Float64
print(f"interop ok: {len(df)} rows, {len(df.columns)} columns; outcomes "
      + ", ".join(f"{k} {v}" for k, v in df["outcome"].value_counts().items()))
