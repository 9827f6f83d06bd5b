"""The README's polars query, as a script (scripts/first-hour.sh runs every README code block)."""
import polars as pl

runs = pl.scan_parquet("data/runs/paper/runs/*.parquet")
circles = (
    runs.filter((pl.col("status") == "ok") & pl.col("size_km").is_not_null())
    .group_by("maneuver", "size_km", "impulses")
    .agg(pl.col("dv_total_mps").mean(), pl.col("dv_mismatch_mps").mean())
    .sort("maneuver", "size_km", "impulses")
    .collect()
)
print(circles)
# The intercepts have no size: they are told apart by their start and span.
intercepts = (
    runs.filter((pl.col("status") == "ok") & pl.col("size_km").is_null())
    .group_by("maneuver", "start_x_km", "start_y_km", "span_s", "impulses")
    .agg(pl.col("dv_total_mps").mean())
    .sort("maneuver", "start_x_km", "start_y_km", "span_s", "impulses")
    .collect()
)
print(intercepts)
