"""The Python package against the command line, side by side: the same manifest from `rpod.run` and
from `rpod run` (wall time, best of five), and `rpod.fly` of a 16-burn two-body run a call. Prints
markdown for bench/results.md.

    python bench/python.py RPOD MANIFEST...   (a python with the release package: pip install ./python)
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rpod

rpod_bin, manifests = sys.argv[1], [Path(m) for m in sys.argv[2:]]
work = Path(tempfile.mkdtemp(prefix="rpod-pybench."))
REPEAT = 5


def best(f: object) -> float:
    times = []
    for _ in range(REPEAT):
        t = time.perf_counter()
        f()  # type: ignore[operator]
        times.append(time.perf_counter() - t)
    return min(times)


print("| manifest | runs | `rpod run` (s) | `rpod.run` (s) | Python / CLI |")
print("|---|---|---|---|---|")
for m in manifests:
    out = work / m.stem
    cli = best(lambda: subprocess.run(
        [rpod_bin, "run", str(m), "--out", str(out), "--quiet", "--force"], check=True))
    py = best(lambda: rpod.run(m, out, force=True, progress=False))
    runs = rpod.open(out).run_count
    print(f"| {m} | {runs:,} | {cli:.3f} | {py:.3f} | {py / cli:.3f} |")

args = {"size_km": 10.0, "impulses": 16, "altitude_km": 2000}
n = 20000
for label, touch in (("the result", False), ("the result and its burns frame", True)):
    rpod.fly("forced-circle", **args)
    t = time.perf_counter()
    for _ in range(n):
        f = rpod.fly("forced-circle", **args)
        if touch:
            f.burns
    us = (time.perf_counter() - t) / n * 1e6
    print(f"\n`rpod.fly` of a 16-burn two-body forced circle, {label}: {us:.1f} µs a call ({n} calls)")
