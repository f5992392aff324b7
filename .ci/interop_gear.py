"""Read the gear analysis tables as an analyst would and assert the types.

Usage: python3 .ci/interop_gear.py DIR [SIMULATE_DIR] (an `envelope gear` output
folder, and optionally an `envelope simulate` one whose tables get the same
metadata checks).
"""
import sys

import pandas as pd
import polars as pl

d = sys.argv[1]
cap = pd.read_parquet(d + "/gear_capability.parquet")
for c in ["surface_angle_deg", "friction_coefficient", "max_energy_j"]:
    assert str(cap[c].dtype) == "float64", (c, cap[c].dtype)
assert str(cap["footpad_slid"].dtype) == "bool"
assert cap["limiting_member"].map(type).eq(str).all()
hist = pl.read_parquet(d + "/gear_history.parquet")
assert hist["normal_force_n"].dtype == pl.Float64
assert hist["iterations"].dtype == pl.UInt64
# The capability curve per friction, as one would plot Fig. 6.
curve = cap.pivot_table(index="surface_angle_deg", columns="friction_coefficient", values="max_energy_j")
assert curve.shape[1] == cap["friction_coefficient"].nunique()
# Units on every float column, the config in every file's metadata.
import glob

import pyarrow as pa
import pyarrow.parquet as pq

for f in glob.glob(d + "/*.parquet") + glob.glob(sys.argv[2] + "/*.parquet" if len(sys.argv) > 2 else "/nonexistent/*"):
    assert b"envelope.config" in pq.read_metadata(f).metadata, f
    for field in pq.read_schema(f):
        if pa.types.is_floating(field.type):
            assert field.metadata and b"unit" in field.metadata, (f, field.name)
print(f"gear interop ok: {len(cap)} cases, {hist.height} steps")
