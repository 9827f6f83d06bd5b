"""The findings of experiments/navigation.toml: the seed circles with a filter in the loop.

    python experiments/queries/navigation_findings.py data/runs/navigation

Prints: (1) the median Δv of the NMC and forced circle with white navigation errors against a
range-angles sensor at 1, 10 and 60 s and angles alone at 10 s; (2) the estimate's error at the burns
and the filter's consistency (mean NEES, 6 when consistent); (3) the 1 km NMC's p95 Δv over the sensor
trade (angle noise against rate); (4) angles alone at a V-bar hold and on an approach to it.
"""
import sys

import polars as pl

root = sys.argv[1] if len(sys.argv) > 1 else "data/runs/navigation"
runs = pl.read_parquet(f"{root}/runs/*.parquet")
if "nees_mean" not in runs.columns:
    print("(not a dataset of experiments/navigation.toml: no navigated runs)")
    sys.exit(0)
pl.Config.set_tbl_rows(80)
pl.Config.set_tbl_cols(12)
pl.Config.set_tbl_width_chars(170)
ok = runs.filter(pl.col("status") == "ok")
print(f"{runs.height} runs, {runs.height - ok.height} failed")
nav = pl.when(pl.col("sensor").is_null()).then(pl.lit("white")).otherwise(
    pl.col("sensor") + pl.lit("@") + pl.col("rate_s").cast(pl.Int64).cast(pl.Utf8) + pl.lit("s"))
# Scenarios 0-2: the seed circles with white errors, range-angles at three rates, angles alone.
circles = ok.filter(pl.col("scenario") <= 2).with_columns(nav.alias("navigation"))
keys = ["maneuver", "size_km", "impulses"]
t = circles.group_by(keys + ["navigation"]).agg(
    pl.col("dv_total_mps").median().alias("dv_median_mps"),
    pl.col("nav_error_position_rms_m").median().alias("nav_error_m"),
    pl.col("nees_mean").median().alias("nees"),
    pl.col("miss_m").median().alias("miss_m"),
    pl.col("measurements").mean().alias("measurements"))
for what in ["dv_median_mps", "nav_error_m", "nees", "miss_m"]:
    print(f"\n{what} by navigation:")
    print(t.pivot(on="navigation", index=keys, values=what).sort(keys))

trade = ok.filter(pl.col("scenario") == 3)
if trade.height:
    print("\n3. The 1 km NMC, 16 burns: p95 of the total Δv (m/s), angle noise (rows) against rate (columns):")
    p95 = trade.group_by("angle_sigma_deg", "rate_s").agg(
        pl.col("dv_total_mps").quantile(0.95, "linear").alias("p95"))
    print(p95.sort("rate_s").pivot(on="rate_s", index="angle_sigma_deg", values="p95").sort("angle_sigma_deg"))

hold = ok.filter(pl.col("scenario") == 4)
if hold.height:
    print("\n4. Angles alone, one revolution: at the V-bar hold (start -0.2 km) and on the approach from -2 km:")
    print(hold.group_by("start_y_km").agg(
        pl.len().alias("n"),
        pl.col("nav_error_position_rms_m").median().alias("nav_error_rms_m"),
        pl.col("nees_mean").median().alias("nees"),
        pl.col("miss_m").median().alias("miss_m"),
        pl.col("dv_total_mps").median().alias("dv_median_mps")).sort("start_y_km"))

import os
lincov_path = f"{root}/lincov.parquet"
if os.path.exists(lincov_path):
    # `rpod lincov experiments/navigation.toml` beside the Monte Carlo: Monte Carlo / LinCov by cell,
    # against the filter's consistency (mean NEES; 6 is consistent).
    lc = pl.read_parquet(lincov_path).select(
        "cell", "sensor", "dv_total_sigma_mps", "miss_sigma_m",
        pl.col("nav_error_position_rms_m").alias("lc_nav_m"))
    mc = ok.group_by("cell").agg(
        pl.col("dv_total_mps").std().alias("mc_dv_sd"),
        (pl.col("miss_m") ** 2).mean().sqrt().alias("mc_miss"),
        (pl.col("nav_error_position_rms_m") ** 2).mean().sqrt().alias("mc_nav"),
        pl.col("nees_mean").mean().alias("nees"),
        pl.col("maneuver").first(), pl.col("size_km").first(), pl.col("impulses").first(),
        pl.col("rate_s").first())
    j = lc.join(mc, on="cell").filter(pl.col("sensor").is_not_null()).with_columns(
        # An NMC's nominal burns are zero in CW: it has no first-order Δv σ.
        pl.when(pl.col("dv_total_sigma_mps") > 0)
        .then(pl.col("mc_dv_sd") / pl.col("dv_total_sigma_mps")).alias("dv_ratio"),
        (pl.col("mc_miss") / pl.col("miss_sigma_m")).alias("miss_ratio"),
        (pl.col("mc_nav") / pl.col("lc_nav_m")).alias("nav_ratio"))
    consistent = pl.col("nees").fill_null(1e9) < 7.0
    print("\nLinCov with the filter against the Monte Carlo (ratios MC / LinCov), navigated cells:")
    print(j.group_by(consistent.alias("mean NEES < 7")).agg(
        pl.len().alias("cells"),
        *[pl.col(c).min().alias(f"{c}_min") for c in ["dv_ratio", "miss_ratio", "nav_ratio"]],
        *[pl.col(c).max().alias(f"{c}_max") for c in ["dv_ratio", "miss_ratio", "nav_ratio"]]))
    print(j.filter(~consistent).sort("cell").select(
        "cell", "maneuver", "size_km", "impulses", "sensor", "rate_s", "nees",
        "dv_ratio", "miss_ratio", "nav_ratio"))
