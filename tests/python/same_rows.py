"""Compares the cases table of a sharded results folder with a reference
run of the same grid: every case exactly once, the same columns, and every
value bit-identical (floats compared by their bits), wall_time aside.

usage: same_rows.py REFERENCE_DIR SHARDED_DIR [EXPECTED_CASES [SHARD_TAG]]

Prints one "ok - ..." or "FAIL - ..." line per check and, with SHARD_TAG
(e.g. 1of4), the rows that shard's part files hold per run (one run per
attempt of a task). Exit code: the number of failed checks.
"""

import collections
import pathlib
import struct
import sys

import pyarrow.parquet as pq

IGNORED = {"wall_time"}


def rows(table):
    """case_id -> {column: value} for every row of `table`."""
    cols = [c for c in table.column_names if c not in IGNORED]
    data = {c: table.column(c).to_pylist() for c in cols}
    out = collections.defaultdict(list)
    for k, cid in enumerate(data["case_id"]):
        out[cid].append({c: data[c][k] for c in cols})
    return cols, out


def same(a, b):
    """Bit-identical: floats by their IEEE bits (NaN, -0.0), others by ==."""
    if isinstance(a, float) and isinstance(b, float):
        return struct.pack("<d", a) == struct.pack("<d", b)
    if isinstance(a, float) or isinstance(b, float):
        return False
    return a == b


def main():
    ref_dir, dir_ = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    expected = int(sys.argv[3]) if len(sys.argv) > 3 else None
    tag = sys.argv[4] if len(sys.argv) > 4 else None
    failed = 0

    def check(ok, what):
        nonlocal failed
        print(("ok - " if ok else "FAIL - ") + what)
        failed += 0 if ok else 1

    ref_cols, ref = rows(pq.read_table(ref_dir / "cases"))
    cols, got = rows(pq.read_table(dir_ / "cases"))
    dups = sorted(c for c, r in got.items() if len(r) > 1)
    missing = sorted(set(ref) - set(got))
    extra = sorted(set(got) - set(ref))
    n = sum(len(r) for r in got.values())
    check(
        not dups and not missing and not extra and (expected is None or n == expected),
        f"every case exactly once: {n} rows, {len(got)} case ids, reference {len(ref)}"
        + (f", expected {expected}" if expected is not None else "")
        + f"; {len(dups)} duplicated, {len(missing)} missing, {len(extra)} unknown",
    )
    check(cols == ref_cols, f"same columns as the reference ({len(cols)} without wall_time)")
    differ = collections.Counter()
    for cid in set(ref) & set(got):
        a, b = ref[cid][0], got[cid][0]
        for c in ref_cols:
            if c in b and not same(a[c], b[c]):
                differ[c] += 1
    check(
        not differ,
        "values bit-identical to the unsharded run"
        + ("" if not differ else ": differing cells per column " + dict(differ).__repr__()),
    )

    if tag:
        # part-<i>of<n>-<run>-<seq>.parquet: rows per run token, in the
        # order the runs first wrote
        runs = collections.OrderedDict()
        parts = sorted((dir_ / "cases").glob(f"part-{tag}-*.parquet"), key=lambda p: p.stat().st_mtime)
        for p in parts:
            run = p.name.split("-")[2]
            runs[run] = runs.get(run, 0) + pq.read_metadata(p).num_rows
        print(f"shard {tag}: rows per run, in order: " + ", ".join(f"{r}: {k}" for r, k in runs.items()))
    return failed


if __name__ == "__main__":
    sys.exit(main())
