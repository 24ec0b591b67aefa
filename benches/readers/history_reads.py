"""Whether hive-style partitioning of the histories by case_id serves readers:
one `sweep run` results folder with histories, its `histories/` table read as
flexlink writes it (a few large parts, row groups with min/max statistics) and
as a hive-partitioned copy (`histories_hive/case_id=<id>/…`, written by
pyarrow), timing the reads a user makes: one case by `case_id` (filter
pushdown or partition pruning) and the whole table, with polars, duckdb and
pyarrow.

    python benches/readers/history_reads.py RESULTS_DIR [REPS]

RESULTS_DIR must hold a grid run with `histories = true` (benches/readers.sh
makes one). Prints one line per reader and read, medians over REPS (default 7).
"""
import os
import random
import statistics
import sys
import time

import duckdb
import polars as pl
import pyarrow.dataset as ds

folder = sys.argv[1]
reps = int(sys.argv[2]) if len(sys.argv) > 2 else 7
flat = os.path.join(folder, "histories")
hive = os.path.join(folder, "histories_hive")
if not os.path.isdir(hive):
    ds.write_dataset(ds.dataset(flat, format="parquet"), hive, format="parquet",
                     partitioning=["case_id"], partitioning_flavor="hive")


def files(d):
    return sum(len([f for f in fs if f.endswith(".parquet")]) for _, _, fs in os.walk(d))


ids = sorted(set(pl.read_parquet(flat, columns=["case_id"])["case_id"].to_list()))
rows = pl.scan_parquet(f"{flat}/**/*.parquet").select(pl.len()).collect().item()
random.seed(1)
picks = [random.choice(ids) for _ in range(reps)]
print(f"{len(ids)} cases, {rows} history rows; flat: {files(flat)} files, hive: {files(hive)} files")

reads = {
    "polars one case": (
        lambda i: pl.scan_parquet(f"{flat}/**/*.parquet").filter(pl.col("case_id") == i).collect(),
        lambda i: pl.scan_parquet(f"{hive}/**/*.parquet", hive_partitioning=True)
        .filter(pl.col("case_id") == i).collect(),
    ),
    "duckdb one case": (
        lambda i: duckdb.sql(f"select * from read_parquet('{flat}/**/*.parquet') where case_id = '{i}'").fetchall(),
        lambda i: duckdb.sql(f"select * from read_parquet('{hive}/**/*.parquet', hive_partitioning = true) "
                             f"where case_id = '{i}'").fetchall(),
    ),
    "pyarrow one case": (
        lambda i: ds.dataset(flat, format="parquet").to_table(filter=ds.field("case_id") == i),
        lambda i: ds.dataset(hive, format="parquet", partitioning="hive").to_table(filter=ds.field("case_id") == i),
    ),
    "polars whole table": (
        lambda i: pl.read_parquet(flat),
        lambda i: pl.scan_parquet(f"{hive}/**/*.parquet", hive_partitioning=True).collect(),
    ),
    "duckdb whole table": (
        lambda i: duckdb.sql(f"select count(*), sum(t) from read_parquet('{flat}/**/*.parquet')").fetchall(),
        lambda i: duckdb.sql(f"select count(*), sum(t) from read_parquet('{hive}/**/*.parquet', "
                             f"hive_partitioning = true)").fetchall(),
    ),
}
for name, (a, b) in reads.items():
    ta, tb = [], []
    for i in picks:          # alternate the two layouts
        t0 = time.perf_counter(); ra = a(i); ta.append(time.perf_counter() - t0)
        t0 = time.perf_counter(); rb = b(i); tb.append(time.perf_counter() - t0)
        na = ra.num_rows if hasattr(ra, "num_rows") else (ra.height if hasattr(ra, "height") else len(ra))
        nb = rb.num_rows if hasattr(rb, "num_rows") else (rb.height if hasattr(rb, "height") else len(rb))
        assert na == nb, (name, na, nb)
    ma, mb = statistics.median(ta), statistics.median(tb)
    print(f"{name:20s} flat {1e3 * ma:8.2f} ms   hive {1e3 * mb:8.2f} ms   hive/flat {mb / ma:6.2f}")
