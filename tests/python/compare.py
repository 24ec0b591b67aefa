"""The polars snippet of docs/model.md ("The paper's figures"), run on a proposed-vs-conventional results
folder: the paper's error measure max |proposed − conventional| /
max |conventional| of the tip deflection at one rigid ratio and 4 elements,
checked against the number `sweep plot fig10` printed for that line (read
from the file given as the second argument)."""
import re
import sys

folder, plot_output, ratio = sys.argv[1], sys.argv[2], float(sys.argv[3])

# --- the docs/model.md snippet (with `d` and the ratio as arguments) ---
import polars as pl
d = folder
cases = pl.read_parquet(f"{d}/cases").select("case_id", "formulation", "rigid_ratio", "link1_elements")
h = pl.read_parquet(f"{d}/histories").select("case_id", "t", "link1_tip_deflection")
tip = (h.join(cases, on="case_id")
        .filter(pl.col("rigid_ratio") == ratio, pl.col("link1_elements") == 4)
        .pivot(on="formulation", index="t", values="link1_tip_deflection"))
err = (tip["proposed"] - tip["conventional"]).abs().max() / tip["conventional"].abs().max()
print(f"{100 * ratio:g} %, 4 elements: {100 * err:.4f} %")
# --- end of the snippet ---

label = f"Lr/Lbm = {100 * ratio:g} %"
lines = [l for l in open(plot_output, encoding="utf-8") if l.startswith(label + " |")]
assert len(lines) == 1, (label, open(plot_output, encoding="utf-8").read())
printed = float(lines[0].rsplit("|", 1)[1])          # ratio (%) column
assert err > 0.0, err
assert abs(100 * err - printed) <= 1e-4 * printed + 1e-4, (100 * err, printed)
print(f"python: polars comparison {100 * err:.4f} % equals sweep plot's {printed} %: 1 passed, 0 failed")
