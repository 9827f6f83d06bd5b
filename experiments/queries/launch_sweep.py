"""Launch a sweep from Python, query it with polars and draw one figure with matplotlib.

    pip install ./python matplotlib        # once, into a venv (README, "Python")
    python experiments/queries/launch_sweep.py [OUT_DIR]

The sweep is a dict comprehension over altitudes: the seed paper's NMC against the forced circle
at 10 km, 16 burns a revolution, dispersed, under J2 truth. Then the question the paper asks of
each altitude: how much dearer is the forced circle, and how much does the model mismatch cost.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Dict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import polars as pl  # noqa: E402

import rpod  # noqa: E402

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("data/runs/python-altitudes")
altitudes_km = [500, 1000, 2000, 5000]


def scenario(altitude_km: float) -> Dict[str, Any]:
    return {
        "maneuver": ["nmc", "forced-circle"],
        "size_km": 10.0,
        "impulses": 16,
        "altitude_km": altitude_km,
        "truth": "j2",
        "dispersion": {"initial_position_m": 10.0, "burn_magnitude": 0.0067, "nav_position_m": 5.0},
    }


manifest: Dict[str, Any] = {
    "name": "python-altitudes",
    "seed": 2025,
    "samples": 200,
    "scenario": [scenario(h) for h in altitudes_km],
}
print(rpod.check(manifest))
ds = rpod.run(manifest, out, force=True)
assert ds.report is not None
print(f"{ds.report.runs_done} runs in {ds.report.elapsed_s:.2f} s into {ds.path}")

# The runs, lazily: mean Δv and mismatch per altitude and maneuver.
table = (
    ds.runs()
    .filter(pl.col("status") == "ok")
    .group_by("altitude_km", "maneuver")
    .agg(
        pl.col("dv_total_mps").mean().alias("dv_mean_mps"),
        pl.col("dv_mismatch_mps").mean().alias("mismatch_mps"),
        pl.len().alias("runs"),
    )
    .sort("altitude_km", "maneuver")
    .collect()
)
print(table)
assert table.height == 2 * len(altitudes_km) and (table["runs"] == 200).all()

# The summary holds the same means (summed in another order), with their intervals.
summary = ds.summary().sort("altitude_km", "maneuver")
for a, b in zip(summary["dv_mean_mps"], table["dv_mean_mps"]):
    assert abs(a - b) <= 1e-12 * abs(b), (a, b)
print(summary.select("altitude_km", "maneuver", "dv_mean_mps", "dv_mean_ci95_mps", "dv_p95_mps"))

# One flight shown burn by burn: the notebook's "show me one".
flight = rpod.fly("forced-circle", size_km=10.0, impulses=16, altitude_km=2000, truth="j2")
print(flight)
print(flight.burns.select("t_s", "dv_mps", "cmd_mps").head(4))

fig, ax = plt.subplots(figsize=(7, 4.5))
for maneuver, rows in table.group_by("maneuver", maintain_order=True):
    ax.plot(rows["altitude_km"], rows["dv_mean_mps"], marker="o", label=str(maneuver[0]))
ax.set_xscale("log")
ax.set_yscale("log")
ax.set_xlabel("target altitude (km)")
ax.set_ylabel("mean Δv per run (m/s)")
ax.set_title("10 km circles, 16 burns a revolution, J2 truth, dispersed (200 runs each)")
ax.legend()
ax.grid(True, which="both", alpha=0.3)
figure = ds.path / "plots" / "python-dv-vs-altitude.png"
figure.parent.mkdir(exist_ok=True)
fig.savefig(figure, dpi=120, bbox_inches="tight")
print(f"figure: {figure}")
