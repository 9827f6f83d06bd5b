"""The findings of experiments/far-world.toml: which force costs the CW mismatch at GEO, whether the
forced circle ever beats the NMC there, what station keeping costs a day against a mismatch of
area-to-mass ratios, and whether the third body matters at LEO.

    python experiments/queries/far_findings.py data/runs/far-world

Prints, from the runs themselves: (1) at GEO, the mismatch Δv a revolution of each force alone and of
all together, by size (16 burns a revolution, 10 revolutions); (2) the NMC's total Δv against the forced
circle's, every GEO cell; (3) a 1 km NMC's Δv a day against the continuous thrust that cancels the
differential radiation pressure, f × 1 day, f = P (AU/d)² Δ(Cr A/m), and the same over a dispersed
ratio; (4) MEO and the eccentric orbit; (5) LEO: the Sun and Moon's increment over J2 and drag.
"""
import sys

import polars as pl

root = sys.argv[1] if len(sys.argv) > 1 else "data/runs/far-world"
runs = pl.read_parquet(f"{root}/runs/*.parquet")
if "dv_per_rev_mps" not in runs.columns:
    print("(not a dataset of experiments/far-world.toml: no far-world columns)")
    sys.exit(0)
pl.Config.set_tbl_rows(60)
pl.Config.set_tbl_cols(12)
pl.Config.set_tbl_width_chars(170)
pl.Config.set_float_precision(4)
ok = runs.filter(pl.col("status") == "ok")
print(f"{runs.height} runs, {runs.height - ok.height} failed")

SIDEREAL_DAY_S = 86_164.0905
# Radiation pressure at 1 AU (N/m²) and the Sun's distance at the June solstice 2026 (AU, near aphelion).
P_SUN, SUN_AU_JUNE = 4.56e-6, 1.0163

print("\n(1) GEO, 16 burns a revolution, 10 revolutions, chaser Cr·A/m 0.02 against the target's 0.01:")
print("    the mismatch Δv a revolution (mm/s) of each world; the far terms' share beside J2's")
geo = ok.filter(pl.col("scenario") == 0, pl.col("impulses") == 16, pl.col("revolutions") == 10)
table = (
    geo.with_columns((pl.col("dv_mismatch_mps") / pl.col("revolutions") * 1e3).alias("mm_s_per_rev"))
    .pivot(on="truth", index=["maneuver", "size_km"], values="mm_s_per_rev")
    .sort("maneuver", "size_km")
)
print(table)
increments = table.select(
    "maneuver",
    "size_km",
    *[
        (pl.col(t) - pl.col("two-body")).alias(f"{t} − two-body")
        for t in ["j2", "two-body+sun", "two-body+moon", "two-body+srp"]
    ],
)
print("    each term's increment over two-body (mm/s a revolution):")
print(increments)

print("\n(2) GEO: cells where the forced circle costs less than the NMC (every size, burns, revolutions, world)")
geo_all = ok.filter(pl.col("scenario").is_in([0, 1]))
pair = geo_all.pivot(
    on="maneuver",
    index=["scenario", "size_km", "impulses", "revolutions", "truth"],
    values="dv_total_mps",
)
wins = pair.filter(pl.col("forced-circle") < pl.col("nmc"))
print(f"    {wins.height} of {pair.height} cells")
print(
    "    the least ratio forced circle / NMC:",
    f"{pair.select((pl.col('forced-circle') / pl.col('nmc')).min()).item():.1f}",
)

print("\n(3) A 1 km NMC at GEO for 30 days (June: no eclipse), the chaser's Cr·A/m against the target's 0.01:")
f_per = P_SUN / SUN_AU_JUNE**2  # m/s² per m²/kg of Δ(Cr A/m)
keep = (
    ok.filter(pl.col("scenario") == 2)
    .with_columns((pl.col("srp_chaser_m2_kg") - pl.col("srp_target_m2_kg")).alias("delta_m2_kg"))
    .with_columns(
        (pl.col("dv_per_rev_mps") * 1e3).alias("dv_mm_s_a_day"),
        (f_per * pl.col("delta_m2_kg") * SIDEREAL_DAY_S * 1e3).alias("f_times_day_mm_s"),
    )
    .with_columns((pl.col("dv_mm_s_a_day") / pl.col("f_times_day_mm_s")).alias("ratio"))
    .select("impulses", "delta_m2_kg", "dv_mm_s_a_day", "f_times_day_mm_s", "ratio")
    .sort("impulses", "delta_m2_kg")
)
print(keep)
disp = ok.filter(pl.col("scenario") == 3)
mean_abs = (disp["srp_chaser_m2_kg"] - 0.01).abs().mean()
print(
    f"    dispersed (1σ 0.002 m²/kg, {disp.height} runs): {disp['dv_per_rev_mps'].mean() * 1e3:.4f} mm/s a day on average,"
    f" p95 {disp['dv_per_rev_mps'].quantile(0.95) * 1e3:.4f}; f × 1 day at the mean |Δ| ({mean_abs:.5f} m²/kg):"
    f" {f_per * mean_abs * SIDEREAL_DAY_S * 1e3:.4f}"
)

print("\n(4) MEO (20 000 km) and the eccentric orbit (periapsis 20 000 km, e = 0.3), 16 burns, 10 revolutions:")
print("    the mismatch Δv a revolution (mm/s), CW- and YA-guided")
meo = ok.filter(pl.col("scenario") == 4, pl.col("impulses") == 16, pl.col("revolutions") == 10)
print(
    meo.with_columns((pl.col("dv_mismatch_mps") / pl.col("revolutions") * 1e3).alias("mm_s_per_rev"))
    .pivot(on="truth", index=["eccentricity", "guidance", "maneuver", "size_km"], values="mm_s_per_rev")
    .sort("eccentricity", "guidance", "maneuver", "size_km")
)

print("\n(5) LEO (500 km, 51.6°), 16 burns: the Sun and Moon (and radiation pressure) over J2 and drag")
leo = ok.filter(pl.col("scenario") == 5).pivot(
    on="truth", index=["maneuver", "size_km", "revolutions"], values="dv_total_mps"
)
print(
    leo.with_columns(
        ((pl.col("j2+drag+sun+moon") - pl.col("j2+drag")) / pl.col("j2+drag") * 1e6).alias("sun+moon, ppm"),
        ((pl.col("j2+drag+sun+moon+srp") - pl.col("j2+drag")) / pl.col("j2+drag") * 1e6).alias("+srp too, ppm"),
    ).sort("maneuver", "size_km", "revolutions")
)
