"""The findings of experiments/guidance.toml: the seed study's mismatch taken apart by guidance model.

    python experiments/queries/guidance_findings.py data/runs/guidance

Exact guidance's cost is what the plan's path really costs in that world. Prints: how much of CW's
mismatch (CW-guided cost less CW's ideal) is CW's aiming (CW-guided less exact) rather than the path
(exact less CW's ideal); whether the forced circle's advantage at 4 burns near 1000 km survives
exact guidance; and where Schweighart–Sedwick (ss) or Yamanaka–Ankersen (ya) guidance pays off.
"""
import sys

import polars as pl

root = sys.argv[1] if len(sys.argv) > 1 else "data/runs/guidance"
runs = pl.read_parquet(f"{root}/runs/*.parquet")
if "guidance" not in runs.columns or runs.filter(pl.col("guidance") == "exact").height == 0:
    print("(not a dataset of experiments/guidance.toml: no exact-guided runs)")
    sys.exit(0)
pl.Config.set_tbl_rows(80)
pl.Config.set_tbl_cols(14)
pl.Config.set_tbl_width_chars(160)
ok = runs.filter(pl.col("status") == "ok")
print(f"{runs.height} runs, {runs.height - ok.height} failed:",
      runs.filter(pl.col("status") != "ok").group_by("status").len().sort("status").rows())

circles = ok.filter(pl.col("maneuver").is_in(["nmc", "forced-circle"]))
keys = ["altitude_km", "eccentricity", "inclination_deg", "truth", "maneuver", "impulses", "size_km"]
by_model = circles.pivot(on="guidance", index=keys, values="dv_total_mps", aggregate_function="first")
ideal = (circles.filter(pl.col("guidance") == "cw").select(keys + ["dv_ideal_mps"])
         .rename({"dv_ideal_mps": "cw_ideal"}))
t = by_model.join(ideal, on=keys, how="left").drop_nulls(["cw", "exact"])

# 1. CW's mismatch = path (exact - CW ideal) + aiming (CW - exact), two-body truth, circular target.
aim = (t.filter((pl.col("truth") == "two-body") & (pl.col("eccentricity") == 0)
                & pl.col("inclination_deg").is_in([0.0, 51.6]) & pl.col("ss").is_not_null())
       .with_columns((pl.col("cw") - pl.col("cw_ideal")).alias("cw_mismatch"),
                     (pl.col("exact") - pl.col("cw_ideal")).alias("path_part"),
                     (pl.col("cw") - pl.col("exact")).alias("aiming_part"))
       .with_columns((pl.col("aiming_part") / pl.col("cw_mismatch")).alias("aiming_share"))
       .sort("altitude_km", "maneuver", "impulses", "size_km"))
print("\n1. CW's two-body mismatch split into the path's own part and CW's aiming (m/s):")
print(aim.select("altitude_km", "maneuver", "impulses", "size_km", "cw_ideal", "exact", "cw",
                 "cw_mismatch", "path_part", "aiming_part", "aiming_share"))
print("\n   The aiming share of the mismatch, range over sizes, by maneuver and burns:")
print(aim.group_by("altitude_km", "maneuver", "impulses").agg(
    pl.col("aiming_share").min().alias("min"), pl.col("aiming_share").median().alias("median"),
    pl.col("aiming_share").max().alias("max")).sort("altitude_km", "maneuver", "impulses"))

# 2. The forced circle against the NMC at 4 and 8 burns about 2000 km, CW and exact guidance.
seed = t.filter(pl.col("altitude_km") == 2000)
ratio = (seed.pivot(on="maneuver", index=["truth", "impulses", "size_km"], values=["cw", "exact"],
                    aggregate_function="first")
         .with_columns((pl.col("cw_forced-circle") / pl.col("cw_nmc")).alias("circle_over_nmc_cw"),
                       (pl.col("exact_forced-circle") / pl.col("exact_nmc")).alias("circle_over_nmc_exact"))
         .sort("truth", "impulses", "size_km"))
print("\n2. Forced circle / NMC about 2000 km (below 1: the circle is cheaper):")
print(ratio.select("truth", "impulses", "size_km", "cw_nmc", "exact_nmc", "cw_forced-circle",
                   "exact_forced-circle", "circle_over_nmc_cw", "circle_over_nmc_exact"))

# 3. Where SS or YA pays off: what each model adds above the exact cost, against CW's.
lin = (t.filter(pl.col("altitude_km") == 400).with_columns(pl.col("ya").fill_null(pl.col("cw")))
       .with_columns((pl.col("cw") - pl.col("exact")).alias("cw_added"),
                     (pl.col("ss") - pl.col("exact")).alias("ss_added"),
                     (pl.col("ya") - pl.col("exact")).alias("ya_added"))
       .with_columns((pl.col("ss_added").abs() / pl.col("cw_added").abs()).alias("ss_over_cw"),
                     (pl.col("ya_added").abs() / pl.col("cw_added").abs()).alias("ya_over_cw"))
       .sort("eccentricity", "truth", "maneuver", "impulses", "size_km"))
print("\n3. What each model adds above exact (m/s), and SS's and YA's added cost over CW's:")
print(lin.filter(pl.col("size_km").is_in([1.0, 10.0, 100.0])).select(
    "eccentricity", "inclination_deg", "truth", "maneuver", "impulses", "size_km", "exact", "cw_added", "ss_added",
    "ya_added", "ss_over_cw", "ya_over_cw"))
print("\n   Median of SS's and YA's added cost over CW's, by orbit and truth (below 1: it pays off):")
print(lin.group_by("eccentricity", "inclination_deg", "truth", "maneuver").agg(
    pl.col("ss_over_cw").median().alias("ss_over_cw"), pl.col("ya_over_cw").median().alias("ya_over_cw"),
    (pl.col("cw") - pl.col("ss")).median().alias("ss_saves_mps"),
    (pl.col("cw") - pl.col("ya")).median().alias("ya_saves_mps")).sort("eccentricity", "inclination_deg", "truth", "maneuver"))

# 4. Intercepts: the same split, 60 min from 10 and 100 km.
icp = ok.filter(pl.col("maneuver").str.starts_with("intercept"))
ik = ["eccentricity", "truth", "maneuver", "start_x_km", "start_y_km", "impulses"]
ip = icp.pivot(on="guidance", index=ik, values="dv_total_mps", aggregate_function="first").sort(ik)
print("\n4. Intercepts over 60 min about 400 km at 51.6° (m/s), by guidance model:")
print(ip.filter(pl.col("impulses") == 4))
