"""Query an rpod dataset with pandas (through pyarrow).

    python experiments/queries/pandas_queries.py data/runs/paper

Reads the runs folder as one table and prints intercept costs: the forced straight line against the
CW transfer, by start and burn count.
"""
import sys

import pandas as pd

root = sys.argv[1] if len(sys.argv) > 1 else "data/runs/paper"
runs = pd.read_parquet(f"{root}/runs")  # every part-*.parquet in the folder
summary = pd.read_parquet(f"{root}/summary.parquet")
print(f"{len(runs)} runs in {runs['cell'].nunique()} cells; summary has {len(summary)} rows")
assert len(summary) == runs["cell"].nunique()
assert (runs["dv_mismatch_mps"].dropna() == (runs["dv_total_mps"] - runs["dv_ideal_mps"]).dropna()).all()

ok = runs[runs["status"] == "ok"]
intercepts = ok[ok["maneuver"].isin(["intercept-cw", "intercept-line"])]
if intercepts["maneuver"].nunique() == 2:
    table = intercepts.pivot_table(
        index=["start_x_km", "start_y_km", "impulses"], columns="maneuver", values="dv_total_mps", aggfunc="mean"
    )
    table["line_over_cw"] = table["intercept-line"] / table["intercept-cw"]
    print(table.head(14).to_string())

print(ok.groupby("maneuver")["dv_total_mps"].describe().to_string())
