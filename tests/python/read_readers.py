"""Reads every table of `sweep run` results folders with each reader a user
has, in every form docs/results.md gives, and checks that they all see the
same table: every case once, the same values, histories joinable on case_id,
the provenance in the metadata (pyarrow, polars, duckdb, pandas attrs).

    python read_readers.py DIR=CASES [DIR=CASES ...]

CASES is the number of cases (or stability cells) the folder must hold.
"""
import math
import os
import sys

import duckdb
import pandas as pd
import polars as pl
import pyarrow.dataset as ds
import pyarrow.parquet as pq

TABLES = ["cases", "stability", "histories"]
KEYS = ["flexlink.grid", "flexlink.base_scenario", "flexlink.git_commit", "flexlink.model_version",
        "flexlink.schema_version", "flexlink.table", "flexlink.shard", "flexlink.created"]


def reads(t):
    """Every documented read of table folder t, as a list of row dicts."""
    return {
        "pyarrow dataset": ds.dataset(t, format="parquet").to_table().to_pylist(),
        "pyarrow read_table": pq.read_table(t).to_pylist(),
        "pandas read_parquet": pd.read_parquet(t).to_dict("records"),
        "polars read_parquet": pl.read_parquet(t).to_dicts(),
        "polars scan_parquet glob": pl.scan_parquet(f"{t}/**/*.parquet").collect().to_dicts(),
        "duckdb glob": duckdb.sql(f"select * from read_parquet('{t}/**/*.parquet')").df().to_dict("records"),
    }


def same(a, b):
    none = lambda v: v is None or (isinstance(v, float) and math.isnan(v)) or v is pd.NaT
    if none(a) or none(b):
        return none(a) and none(b)
    return a == b


def check_table(t, name):
    got = reads(t)
    key = (lambda r: (r["case_id"], r["t"])) if name == "histories" else (lambda r: r["case_id"])
    ref = sorted(got["pyarrow dataset"], key=key)
    assert ref, t
    assert len({key(r) for r in ref}) == len(ref), f"{t}: a key twice"
    for how, rows in got.items():
        rows = sorted(rows, key=key)
        assert len(rows) == len(ref), (t, how, len(rows), len(ref))
        assert set(rows[0]) == set(ref[0]), (t, how, set(rows[0]) ^ set(ref[0]))
        for a, b in zip(ref, rows):
            for c in ref[0]:
                assert same(a[c], b[c]), (t, how, c, a[c], b[c])
    return ref, len(got)


def check_provenance(t):
    f = os.path.join(t, sorted(p for p in os.listdir(t) if p.endswith(".parquet"))[0])
    arrow = {k.decode() for k in pq.read_table(f).schema.metadata}
    polars = set(pl.read_parquet_metadata(f))
    duck = {r[0] for r in duckdb.sql(f"select key::varchar from parquet_kv_metadata('{f}')").fetchall()}
    attrs = set(pd.read_parquet(t).attrs)
    for who, keys in [("pyarrow", arrow), ("polars", polars), ("duckdb", duck), ("pandas attrs", attrs)]:
        missing = [k for k in KEYS if k not in keys]
        assert not missing, (t, who, missing)
    assert "flexlink.content_hash" in duck, t


checks = 0
for arg in sys.argv[1:]:
    folder, expected = arg.rsplit("=", 1)
    present = [n for n in TABLES if os.path.isdir(os.path.join(folder, n))]
    assert present, folder
    seen = {}
    for name in present:
        t = os.path.join(folder, name)
        seen[name], n = check_table(t, name)
        check_provenance(t)
        checks += n
        print(f"python: {t}: {len(seen[name])} rows, the same from {n} reads")
        if name != "histories":
            assert len(seen[name]) == int(expected), (t, len(seen[name]), expected)
    if "histories" in seen:
        ids = {r["case_id"] for r in seen["cases"]}
        assert {r["case_id"] for r in seen["histories"]} == ids, folder
        joined = duckdb.sql(
            f"select count(*) from read_parquet('{folder}/histories/**/*.parquet') h "
            f"join read_parquet('{folder}/cases/**/*.parquet') c using (case_id)"
        ).fetchall()[0][0]
        assert joined == len(seen["histories"]), (joined, len(seen["histories"]))
print(f"python: {checks} reads of {len(sys.argv) - 1} folders agree: 1 passed, 0 failed")
