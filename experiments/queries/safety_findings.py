"""The findings of experiments/safety.toml: is the forced approach safer, and how passively safe are the circles?

    python experiments/queries/safety_findings.py data/runs/safety

Prints, from the runs themselves (the summary's shares and tails recomputed, so that a reader can check
them): (1) the V-bar approach, forced straight line against the CW transfer, undispersed: the flight's
closest approach and the worst two-revolution drift after a failed burn; (2) the same dispersed, with the
share of runs whose drift enters the 100 m sphere, its Clopper-Pearson interval and the runs the
stopping rule needed; (3) the NMC and the forced circle of 1-100 km when a correction burn fails; (4) the
safety ellipse (cross-track phase 0) against its twin (90 degrees) over ten revolutions.
"""
import sys

import polars as pl

root = sys.argv[1] if len(sys.argv) > 1 else "data/runs/safety"
runs = pl.read_parquet(f"{root}/runs/*.parquet")
if "abort_range_min_m" not in runs.columns or runs["abort_range_min_m"].null_count() == runs.height:
    print("(not a dataset of experiments/safety.toml: no abort drifts)")
    sys.exit(0)
pl.Config.set_tbl_rows(80)
pl.Config.set_tbl_cols(14)
pl.Config.set_tbl_width_chars(170)
ok = runs.filter(pl.col("status") == "ok")
print(f"{runs.height} runs, {runs.height - ok.height} failed")


def clopper_pearson(k, n, level=0.95):
    """The exact binomial interval, by bisection on the binomial tails (no scipy needed)."""
    from math import comb

    def tail_ge(p):  # P(X >= k), rising in p
        return sum(comb(n, i) * p**i * (1 - p) ** (n - i) for i in range(k, n + 1))

    def tail_le(p):  # P(X <= k), falling in p
        return sum(comb(n, i) * p**i * (1 - p) ** (n - i) for i in range(0, k + 1))

    def solve(rising, target):
        lo, hi = 0.0, 1.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if rising(mid) < target else (lo, mid)
        return 0.5 * (lo + hi)

    a = (1 - level) / 2
    low = 0.0 if k == 0 else solve(tail_ge, a)
    high = 1.0 if k == n else solve(lambda p: -tail_le(p), -a)
    return low, high


def shares(frame, keys):
    t = (frame.group_by(keys)
         .agg(pl.len().alias("n"),
              pl.col("abort_violation").sum().alias("k_abort"),
              pl.col("keep_out_violation").sum().alias("k_keep_out"),
              pl.col("range_min_m").quantile(0.05, "linear").alias("range_min_p05_m"),
              pl.col("abort_range_min_m").quantile(0.05, "linear").alias("abort_min_p05_m"),
              pl.col("dv_total_mps").mean().alias("dv_mean_mps"))
         .sort(keys))
    cis = [clopper_pearson(int(k), int(n)) for k, n in zip(t["k_abort"], t["n"])]
    return t.with_columns(
        (pl.col("k_abort") / pl.col("n")).alias("p_abort"),
        pl.Series("p_abort_ci95_low", [c[0] for c in cis]),
        pl.Series("p_abort_ci95_high", [c[1] for c in cis]),
        (pl.col("k_keep_out") / pl.col("n")).alias("p_keep_out"),
    )


approach = ok.filter(pl.col("maneuver").is_in(["intercept-line", "intercept-cw"]))
nominal = approach.filter(pl.col("initial_position_m") == 0)
print("\n1. The V-bar approach (10 km to 200 m behind, a 100 m sphere), undispersed: the flight's closest")
print("   approach and the closest any two-revolution drift from a failed burn comes (m):")
print(nominal.select("truth", "maneuver", "impulses", "dv_total_mps", "range_min_m", "keep_out_violation",
                     "abort_range_min_m", "abort_worst_burn", "abort_violation")
      .sort("truth", "impulses", "maneuver"))

dispersed = approach.filter(pl.col("initial_position_m") > 0)
print("\n2. The same dispersed: the share of runs whose abort drift enters the sphere (95 % Clopper-Pearson),")
print("   the share whose flight itself does, and n, the runs the stopping rule needed to decide against 1 %:")
print(shares(dispersed, ["truth", "impulses", "maneuver"]).select(
    "truth", "impulses", "maneuver", "n", "p_abort", "p_abort_ci95_low", "p_abort_ci95_high", "p_keep_out",
    "range_min_p05_m", "abort_min_p05_m", "dv_mean_mps"))

circles = ok.filter(pl.col("maneuver").is_in(["nmc", "forced-circle"]) & (pl.col("cross_track_km").fill_null(0) == 0))
print("\n3. The NMC and the forced circle when a correction burn fails (a 200 m sphere, two revolutions):")
print("   the worst drift's 5th percentile (m) and the share of runs that enter the sphere:")
print(shares(circles, ["truth", "maneuver", "impulses", "size_km"]).select(
    "truth", "maneuver", "impulses", "size_km", "n", "abort_min_p05_m", "p_abort", "p_abort_ci95_high",
    "dv_mean_mps"))

ellipse = ok.filter(pl.col("cross_track_km") > 0)
print("\n4. The 1 km NMC with 500 m cross-track, ten revolutions of drift: the safety ellipse (phase 0)")
print("   against its twin (90 degrees); rc is the radial/cross-track separation (m):")
print(ellipse.group_by("truth", "cross_track_phase_deg").agg(
    pl.len().alias("n"),
    pl.col("rc_separation_min_m").median().alias("flight_rc_min_median_m"),
    pl.col("abort_range_min_m").quantile(0.05, "linear").alias("abort_min_p05_m"),
    pl.col("abort_rc_separation_min_m").median().alias("abort_rc_min_median_m"),
    pl.col("abort_violation").mean().alias("p_abort"),
).sort("truth", "cross_track_phase_deg"))
