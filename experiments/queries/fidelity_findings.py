"""The findings of experiments/fidelity.toml: what J2 and drag change in the seed paper's answers.

    python experiments/queries/fidelity_findings.py data/runs/fidelity

Prints, per target orbit and truth: where the forced circle becomes cheaper than the NMC; the NMC's
mismatch under each truth and the size below which J2's part of it exceeds the two-body part; and
how J2's part depends on the inclination and the starting argument of latitude.
"""
import sys

import polars as pl

root = sys.argv[1] if len(sys.argv) > 1 else "data/runs/fidelity"
runs = pl.read_parquet(f"{root}/runs/*.parquet")
if "truth" not in runs.columns or not {"j2", "j2+drag"} <= set(runs["truth"].unique().to_list()):
    print("(not a dataset of experiments/fidelity.toml: no j2 and j2+drag runs)")
    sys.exit(0)
if "guidance" in runs.columns and runs.filter(pl.col("guidance") != "cw").height > 0:
    print("(not a dataset of experiments/fidelity.toml: it is flown with guidance models other than cw)")
    sys.exit(0)
pl.Config.set_tbl_rows(60)
pl.Config.set_tbl_cols(12)
ok = runs.filter(pl.col("status") == "ok")
print(f"{runs.height} runs, {runs.height - ok.height} failed:",
      runs.filter(pl.col("status") != "ok").group_by("status", "altitude_km").len().sort("altitude_km").rows())

# 1. Forced circle against NMC, per orbit, truth and burn count: the sizes where the circle is cheaper.
circles = ok.filter(pl.col("maneuver").is_in(["nmc", "forced-circle"]) & (pl.col("arg_latitude_deg") == 0)
                    & (pl.col("inclination_deg").is_in([0.0, 51.6])) & (pl.col("ballistic_chaser_m2_kg") == 0.01))
pairs = (
    circles.pivot(on="maneuver", index=["altitude_km", "inclination_deg", "truth", "impulses", "size_km"],
                  values="dv_total_mps", aggregate_function="first")
    .drop_nulls(["nmc", "forced-circle"])
    .with_columns((pl.col("forced-circle") / pl.col("nmc")).alias("circle_over_nmc"))
)
print("\nWhere the forced circle is cheaper than the NMC (circle / NMC < 1):")
print(pairs.filter(pl.col("circle_over_nmc") < 1).sort("altitude_km", "truth", "impulses", "size_km"))
print("\nThe largest NMC flown and its circle / NMC ratio, by orbit, truth and burns:")
print(pairs.sort("size_km").group_by("altitude_km", "truth", "impulses", maintain_order=True)
      .agg(pl.col("size_km").last(), pl.col("circle_over_nmc").last()).sort("altitude_km", "impulses", "truth"))

# 2. The NMC's mismatch under each truth, and J2's part against the two-body part.
nmc = circles.filter(pl.col("maneuver") == "nmc")
m = nmc.pivot(on="truth", index=["altitude_km", "impulses", "size_km"], values="dv_mismatch_mps",
              aggregate_function="first").sort("altitude_km", "impulses", "size_km")
m = m.with_columns(
    (pl.col("j2") - pl.col("two-body")).alias("j2_part"),
    (pl.col("j2+drag") - pl.col("j2")).alias("drag_part"),
)
print("\nNMC mismatch (m/s) by truth, and J2's and drag's parts:")
print(m.filter(pl.col("impulses").is_in([4, 16, 64])))


def crossover(df, keys):
    """The size (log-log interpolated) where J2's part of the mismatch falls to the two-body part."""
    rows = []
    for key, g in df.sort("size_km").group_by(keys, maintain_order=True):
        g = g.drop_nulls(["j2_part", "two-body"])
        ratio = (g["j2_part"].abs() / g["two-body"].abs()).to_list()
        size = g["size_km"].to_list()
        found = None
        for i in range(len(ratio) - 1):
            if ratio[i] > 1 >= ratio[i + 1]:
                import math
                f = math.log(ratio[i]) / (math.log(ratio[i]) - math.log(ratio[i + 1]))
                found = math.exp(math.log(size[i]) + f * (math.log(size[i + 1]) - math.log(size[i])))
                break
        rows.append(dict(zip(keys, key), j2_dominates_below_km=found, j2_over_two_body_at_1km=ratio[0]))
    return pl.DataFrame(rows)


print("\nThe size below which J2's part of the NMC mismatch exceeds the two-body part:")
print(crossover(m, ["altitude_km", "impulses"]))

# 3. J2's part against inclination and the starting argument of latitude (16 burns, 400 km).
sweep = ok.filter((pl.col("maneuver") == "nmc") & (pl.col("impulses") == 16) & (pl.col("altitude_km") == 400)
                  & pl.col("truth").is_in(["two-body", "j2"]))
s = sweep.pivot(on="truth", index=["inclination_deg", "arg_latitude_deg", "size_km"],
                values="dv_mismatch_mps", aggregate_function="first").drop_nulls()
s = s.with_columns((pl.col("j2") - pl.col("two-body")).alias("j2_part"),
                   (pl.col("j2") / pl.col("two-body")).alias("j2_over_two_body"))
print("\nNMC, 16 burns, 400 km: J2's part of the mismatch by inclination and starting argument of latitude:")
print(s.filter(pl.col("size_km") < 2).sort("inclination_deg", "arg_latitude_deg"))
print(crossover(s, ["inclination_deg", "arg_latitude_deg"]))

# 4. Drag with a ballistic coefficient the target's or larger (400 km, 51.6°, J2 and drag).
drag = ok.filter((pl.col("truth") == "j2+drag") & (pl.col("altitude_km") == 400) & pl.col("size_km").is_in([1.0, 10.0, 100.0])
                 & pl.col("impulses").is_in([4, 16, 64]) & (pl.col("inclination_deg") == 51.6) & (pl.col("arg_latitude_deg") == 0))
d = drag.pivot(on="ballistic_chaser_m2_kg", index=["maneuver", "impulses", "size_km"], values="dv_total_mps",
               aggregate_function="first").sort("maneuver", "impulses", "size_km")
print("\nTotal Δv (m/s) under J2 and drag by the chaser's ballistic coefficient (the target's is 0.01 m²/kg):")
print(d)

# 5. The intercepts across spans and truths: one burn alike, and the CW transfer cheaper with more.
ic = ok.filter(pl.col("maneuver").is_in(["intercept-cw", "intercept-line"]))
p = ic.pivot(on="maneuver", index=["truth", "altitude_km", "span_s", "start_x_km", "start_y_km", "impulses"],
             values="dv_total_mps", aggregate_function="first").drop_nulls()
p = p.with_columns((pl.col("intercept-line") / pl.col("intercept-cw")).alias("line_over_cw"))
print("\nIntercepts: line / CW transfer by burns, over every truth, altitude, span and start (min, max):")
print(p.group_by("impulses").agg(pl.col("line_over_cw").min().alias("min"), pl.col("line_over_cw").max().alias("max"))
      .sort("impulses"))
print("Of intercepts with more than one burn, those where the line is cheaper:",
      p.filter((pl.col("impulses") > 1) & (pl.col("line_over_cw") < 1)).height)
