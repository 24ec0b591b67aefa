"""Reads a `sweep simulate` history with pyarrow and checks it independently:
documented columns and units, the scenario in the metadata, 501 rows, and the
energy balance KE + U - W + D - W_M = 0 recomputed from the file's columns,
and the numerical_dissipation column as its residual."""
import sys
import pyarrow.parquet as pq

path = sys.argv[1]
table = pq.read_table(path)
meta = {k.decode(): v.decode() for k, v in pq.ParquetFile(path).metadata.metadata.items()}
assert meta["flexlink.outcome"] == "completed", meta["flexlink.outcome"]
assert "[[link]]" in meta["flexlink.scenario"]
names = table.column_names
expected = ["t"] + [f"node{i}_{c}" for i in range(5) for c in ("x", "y", "theta")] \
    + [f"link1_tip_{c}" for c in ("x", "y", "theta", "deflection")] + ["joint0_angle"] \
    + ["kinetic_energy", "strain_energy", "external_work", "dissipated_energy", "neglected_inertia_work",
       "numerical_dissipation"]
assert names == expected, names
units = {f.name: f.metadata[b"unit"].decode() for f in table.schema}
assert units["t"] == "s" and units["node2_theta"] == "rad" and units["link1_tip_deflection"] == "m"
assert units["kinetic_energy"] == "J"
assert table.num_rows == 501, table.num_rows
d = table.to_pydict()
worst = max(abs(k + u - w + q - m) for k, u, w, q, m in zip(
    d["kinetic_energy"], d["strain_energy"], d["external_work"], d["dissipated_energy"],
    d["neglected_inertia_work"]))
scale = max(d["external_work"])
assert worst < 1e-9 * scale, (worst, scale)
# numerical_dissipation is that balance's residual, relative to t = 0
e0 = d["kinetic_energy"][0] + d["strain_energy"][0]
nd = max(abs(n - (w - q + m - (k + u - e0))) for k, u, w, q, m, n in zip(
    d["kinetic_energy"], d["strain_energy"], d["external_work"], d["dissipated_energy"],
    d["neglected_inertia_work"], d["numerical_dissipation"]))
assert nd < 1e-12 * scale, (nd, scale)
peak = max(d["link1_tip_deflection"])
assert 0.01 < peak < 0.03, peak
print(f"python: {path}: {table.num_rows} rows, {len(names)} columns, "
      f"peak tip deflection {peak:.6e} m, energy balance {worst:.2e} J of {scale:.2e} J: 1 passed, 0 failed")
