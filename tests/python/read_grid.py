"""Reads a `sweep run` results folder written by two shards as one table
(pyarrow dataset, as polars/duckdb users do with a glob) and checks it: every
case exactly once, the documented columns and units, the reference case at
zero difference, histories joinable on case_id."""
import sys
import pyarrow.dataset as ds

folder = sys.argv[1]
t = ds.dataset(folder + "/cases", format="parquet").to_table()
assert t.num_rows == 6, t.num_rows
ids = t.column("case_id").to_pylist()
assert len(set(ids)) == 6, ids
for c in ["case_index", "rigid_ratio", "elements_per_link", "link1_ea", "outcome", "steps",
          "tip_deflection_max", "static_tip_deflection", "reference_diff_max", "energy_balance_relative"]:
    assert c in t.column_names, c
assert t.schema.field("tip_deflection_max").metadata[b"unit"] == b"m"
# every number has a unit ("1" when dimensionless), inputs included
import pyarrow as pa
for f in t.schema:
    if not pa.types.is_string(f.type) and not pa.types.is_large_string(f.type):
        assert (f.metadata or {}).get(b"unit"), f.name
assert t.schema.field("link1_ea").metadata[b"unit"] == b"N"
assert t.schema.field("simulation_time_step").metadata[b"unit"] == b"s"
assert t.schema.field("rigid_ratio").metadata[b"unit"] == b"1"
rows = sorted(t.to_pylist(), key=lambda r: r["case_index"])
assert all(r["outcome"] == "completed" for r in rows)
assert rows[1]["reference_diff_max"] == 0.0            # the reference case itself
assert all(r["energy_balance_relative"] < 1e-8 for r in rows)
# provenance in the Arrow schema, where pyarrow, polars and duckdb look
import glob
import pyarrow.parquet as pq
for f in sorted(glob.glob(folder + "/cases/*.parquet")):
    meta = pq.read_table(f).schema.metadata
    for key in ["grid", "grid_hash", "base_scenario", "shard", "schema_version", "version",
                "git_commit", "git_dirty", "rustc", "target", "host", "created"]:
        assert meta.get(b"flexlink." + key.encode()), (f, key)
    assert pq.read_metadata(f).metadata[b"flexlink.content_hash"], f
h = ds.dataset(folder + "/histories", format="parquet").to_table()
assert set(h.column("case_id").to_pylist()) == set(ids)
print(f"python: {folder}: {t.num_rows} cases from two shards, {h.num_rows} history rows: 1 passed, 0 failed")
