"""Study throughput: the same sweep with the serial, local (process pool) and dask executors.

32 variants of the seed rig's full apply (modulator build area 8..40 mm^2,
0.3 s each). Prints a table and JSON: wall time per executor, variants per
second, the speed-up over serial, and whether the tables are identical.

Run: ``.venv/bin/python benchmarks/study.py [n_variants]``.
"""

from __future__ import annotations

import json
import os
import sys
import time

import numpy as np
import pandas as pd

import netsim
from layouts import seed_rig
from netsim import metrics
from netsim.units import psig


def make_study(n: int) -> netsim.Study:
    return netsim.Study(
        base=seed_rig.build(), variants=netsim.grid({"mod.supply_area": list(np.linspace(8e-6, 40e-6, n))}),
        t_end=0.3, inputs={"mod.command": 1.0},
        metrics={"t60": metrics.time_to("chamber.p", psig(60.0)), "p_end": metrics.final("chamber.p")})


def main(n: int = 32) -> int:
    study = make_study(n)
    study.run(executor="serial", progress=False)   # warm-up: compile the kernels in this process
    rows, tables = [], {}
    for ex in ("serial", "local", "dask"):
        if ex == "dask":
            try:
                import dask.distributed  # noqa: F401
            except ImportError:
                print("dask not installed: skipped")
                continue
        t0 = time.perf_counter()
        tables[ex] = study.run(executor=ex, progress=False)
        wall = time.perf_counter() - t0
        rows.append({"executor": ex, "variants": n, "wall_s": round(wall, 3), "variants_per_s": round(n / wall, 2)})
    base = rows[0]["wall_s"]
    for r in rows:
        r["speedup_vs_serial"] = round(base / r["wall_s"], 2)
        r["identical_to_serial"] = bool(tables[r["executor"]].equals(tables["serial"]))
    print(f"study of {n} seed-rig variants on {os.cpu_count()} cores")
    print(pd.DataFrame(rows).to_string(index=False))
    print(json.dumps(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else 32))
