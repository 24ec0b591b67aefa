"""Reads one `sweep run` results folder (two shards, with histories) with
each reader a user has (pyarrow, pandas, polars, duckdb) in the forms the
README gives, and checks that they all see the same table: every case once,
the same values, the histories joinable on case_id, the provenance in the
metadata."""
import sys

import duckdb
import pandas as pd
import polars as pl
import pyarrow.dataset as ds

folder = sys.argv[1]
cols = ["case_id", "case_index", "rigid_ratio", "elements_per_link", "tip_deflection_max"]

arrow = ds.dataset(folder, format="parquet").to_table().select(cols).sort_by("case_index").to_pylist()
pandas = pd.read_parquet(folder)[cols].sort_values("case_index").to_dict("records")
polars = pl.read_parquet(folder + "/*.parquet").select(cols).sort("case_index").to_dicts()
duck = duckdb.sql(
    f"select {', '.join(cols)} from read_parquet('{folder}/*.parquet') order by case_index"
).fetchall()
duck = [dict(zip(cols, r)) for r in duck]

n = len(arrow)
assert n == 6 and len({r["case_id"] for r in arrow}) == n, arrow
for name, rows in [("pandas", pandas), ("polars", polars), ("duckdb", duck)]:
    assert len(rows) == n, (name, len(rows))
    for a, b in zip(arrow, rows):
        for c in cols:
            assert a[c] == b[c], (name, c, a[c], b[c])

# histories: every reader, the same rows, joinable on case_id
h_arrow = ds.dataset(folder + "/_histories", format="parquet").to_table().num_rows
h_pandas = len(pd.read_parquet(folder + "/_histories"))
h_polars = pl.read_parquet(folder + "/_histories/*.parquet").height
h_duck = duckdb.sql(
    f"select count(*), count(distinct h.case_id) from read_parquet('{folder}/_histories/*.parquet') h "
    f"join read_parquet('{folder}/*.parquet') c using (case_id)"
).fetchall()[0]
assert h_arrow == h_pandas == h_polars == h_duck[0] > 0, (h_arrow, h_pandas, h_polars, h_duck)
assert h_duck[1] == n, h_duck

# provenance through duckdb's key-value metadata reader
keys = {
    r[0]
    for r in duckdb.sql(f"select key::varchar from parquet_kv_metadata('{folder}/*.parquet')").fetchall()
}
for k in ["flexlink.grid", "flexlink.base_scenario", "flexlink.git_commit", "flexlink.model_version",
          "flexlink.content_hash"]:
    assert k in keys, k
print(f"python: {folder}: pyarrow, pandas, polars and duckdb read the same {n} cases and "
      f"{h_arrow} history rows: 1 passed, 0 failed")
