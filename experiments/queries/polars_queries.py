"""Query an rpod dataset with polars.

    python experiments/queries/polars_queries.py data/runs/paper

Reads every part of runs/ lazily, then answers the seed paper's question: for each size and burn
count, which of the NMC and the forced circle is cheaper, and by how much.
"""
import sys

import polars as pl

root = sys.argv[1] if len(sys.argv) > 1 else "data/runs/paper"
runs = pl.scan_parquet(f"{root}/runs/*.parquet")

# The schema users script against (docs/conventions.md, "The dataset").
schema = runs.collect_schema()
for name in ["run", "cell", "scenario", "maneuver", "size_km", "impulses", "altitude_km", "seed",
             "burns", "dv_total_mps", "dv_ideal_mps", "dv_mismatch_mps", "miss_m", "status"]:
    assert name in schema, f"missing column {name}"
assert schema["run"] == pl.UInt64 and schema["impulses"] == pl.UInt32

n = runs.select(pl.len()).collect().item()
failed = runs.filter(pl.col("status") != "ok").select(pl.len()).collect().item()
print(f"{n} runs, {failed} failed")

circles = (
    runs.filter(pl.col("maneuver").is_in(["nmc", "forced-circle"]) & (pl.col("status") == "ok"))
    .group_by("altitude_km", "size_km", "impulses")
    .agg(
        pl.col("dv_total_mps").filter(pl.col("maneuver") == "nmc").mean().alias("nmc_mps"),
        pl.col("dv_total_mps").filter(pl.col("maneuver") == "forced-circle").mean().alias("circle_mps"),
    )
    .with_columns((pl.col("circle_mps") / pl.col("nmc_mps")).alias("circle_over_nmc"))
    .sort("altitude_km", "impulses", "size_km")
    .collect()
)
if circles.height:
    print("Where the forced circle is cheaper than the NMC:")
    print(circles.filter(pl.col("circle_over_nmc") < 1))
    print("NMC cost per km^2 of size (mismatch grows as size^2):")
    print(
        circles.filter(pl.col("impulses") == 16)
        .with_columns((pl.col("nmc_mps") / pl.col("size_km") ** 2).alias("nmc_mps_per_km2"))
        .select("size_km", "nmc_mps", "nmc_mps_per_km2")
        .head(8)
    )

summary = pl.read_parquet(f"{root}/summary.parquet")
assert summary.height == runs.select(pl.col("cell").n_unique()).collect().item()
print(summary.select("cell", "maneuver", "impulses", "n", "dv_mean_mps", "dv_p95_mps").head())
