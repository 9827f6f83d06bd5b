"""The findings of experiments/error-budget.toml: which error source drives the spread, and where linear
covariance stops describing the Monte Carlo.

    rpod run experiments/error-budget.toml
    rpod sensitivity data/runs/error-budget
    rpod lincov experiments/error-budget.toml
    python experiments/queries/budget_findings.py data/runs/error-budget

Prints, per maneuver and burn count, the source with the largest total Sobol index of the Δv and of the
miss at each size, the sizes where the Monte Carlo's Δv σ and RMS miss part from LinCov's by more than
10 %, and the same ratios for the intercepts.
"""
import os
import sys

import polars as pl

root = sys.argv[1] if len(sys.argv) > 1 else "data/runs/error-budget"
if not (os.path.exists(f"{root}/sensitivity.parquet") and os.path.exists(f"{root}/lincov.parquet")):
    print("(no sensitivity.parquet and lincov.parquet: run `rpod sensitivity` and `rpod lincov` first)")
    sys.exit(0)
pl.Config.set_tbl_rows(80)
pl.Config.set_tbl_cols(16)
pl.Config.set_tbl_width_chars(200)
budget = pl.read_parquet(f"{root}/sensitivity.parquet")
summary = pl.read_parquet(f"{root}/summary.parquet")
lincov = pl.read_parquet(f"{root}/lincov.parquet")


def by_size(df, values):
    """`values` pivoted to one column a size, the sizes in order."""
    wide = df.pivot(on="size_km", index=["maneuver", "impulses"], values=values, aggregate_function="first")
    sizes = sorted((c for c in wide.columns if c not in ("maneuver", "impulses")), key=float)
    return wide.select(["maneuver", "impulses", *sizes]).sort(["maneuver", "impulses"])


# The dominant source of each cell and output (largest total index), as "source S_T".
top = (budget.sort("total", descending=True)
       .group_by(["cell", "output"], maintain_order=True).first()
       .with_columns(top=pl.col("source") + " " + pl.col("total").round(2).cast(pl.String)))
circles = top.filter(pl.col("maneuver").is_in(["nmc", "forced-circle"]))
for output in ["dv_total_mps", "miss_m"]:
    print(f"\nDominant source of {output}'s spread (total Sobol index), by size:")
    print(by_size(circles.filter(pl.col("output") == output), "top"))



mc = summary.select("cell", "maneuver", "size_km", "start_x_km", "start_y_km", "impulses", "n_ok",
                    "dv_std_mps",
                    miss_rms_m=(pl.col("miss_mean_m") ** 2
                                + pl.col("miss_std_m") ** 2 * (pl.col("n_ok") - 1) / pl.col("n_ok")).sqrt())
# How large each burn's dispersion is against the burn itself (LinCov's per-burn σ over its nominal).
noise = lincov.select("cell", noise_to_burn=(pl.col("burn_dv_sigma_mps").list.mean()
                                              / pl.col("burn_dv_nominal_mps").list.mean()))
both = (mc.join(lincov.select("cell", "dv_total_sigma_mps", "miss_sigma_m", "zero_burns"), on="cell")
        .join(noise, on="cell"))
both = both.with_columns(
    dv_ratio=pl.when(pl.col("dv_total_sigma_mps") > 0)
    .then(pl.col("dv_std_mps") / pl.col("dv_total_sigma_mps")),
    miss_ratio=pl.col("miss_rms_m") / pl.col("miss_sigma_m"))
print("\nMonte Carlo / LinCov (1: LinCov describes it; Δv ratio null where every nominal burn is zero):")
for what in ["dv_ratio", "miss_ratio", "noise_to_burn"]:
    print(f"\n{what} by size:")
    print(by_size(both.filter(pl.col("size_km").is_not_null()), what))
print("\nFrom which size the Monte Carlo parts from LinCov by more than 10 %:")
parted = (both.filter(pl.col("size_km").is_not_null())
          .group_by(["maneuver", "impulses"])
          .agg(dv_from_km=pl.col("size_km").filter((pl.col("dv_ratio") - 1).abs() > 0.1).min(),
               dv_small_km=pl.col("size_km").filter((pl.col("dv_ratio") - 1).abs() > 0.1).max(),
               miss_from_km=pl.col("size_km").filter((pl.col("miss_ratio") - 1).abs() > 0.1).min())
          .sort(["maneuver", "impulses"]))
print(parted)
print("\nIntercepts:")
print(both.filter(pl.col("size_km").is_null())
      .select("maneuver", "start_x_km", "start_y_km", "impulses", "zero_burns", "dv_std_mps",
              "dv_total_sigma_mps", "dv_ratio", "noise_to_burn", "miss_rms_m", "miss_sigma_m", "miss_ratio"))
