"""The README's pandas query, as a script."""
import glob
import pandas as pd

runs = pd.concat(pd.read_parquet(f) for f in sorted(glob.glob("data/runs/paper/runs/part-*.parquet")))
ok = runs[(runs.status == "ok") & runs.size_km.notna()]
print(ok.groupby(["maneuver", "size_km", "impulses"])[["dv_total_mps", "dv_mismatch_mps"]].mean())
