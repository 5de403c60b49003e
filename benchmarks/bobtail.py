"""Benchmark: the bobtail layout (issue 6 targets 3, 4 and 6).

Prints, as a table and as JSON: first-call latency (import, build, assembly,
first right-hand side with the numba ufuncs, cached on disk after the first
run), the cost of one right-hand-side call, the wall time of a 1 s full
application, of 0.5 s of ABS cycling on one wheel end (build/hold/exhaust
every 20 ms: 25 switching times) and of one linearization at a solved
operating point.

    python benchmarks/bobtail.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
import warnings

t_import = time.perf_counter()
import netsim  # noqa: E402
from layouts import bobtail  # noqa: E402

t_import = time.perf_counter() - t_import


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    t = time.perf_counter()
    net = bobtail.build()
    asm = net.assemble()
    asm.rhs(0.0, asm.x0, asm.u0)
    first = t_import + time.perf_counter() - t
    n = 500
    t = time.perf_counter()
    for _ in range(n):
        asm.rhs(0.0, asm.x0, asm.u0)
    rhs_us = (time.perf_counter() - t) / n * 1e6
    sc = bobtail.SCENARIOS["full-application"]
    walls = []
    for _ in range(args.repeat):
        t = time.perf_counter()
        res = net.simulate(t_end=1.0, inputs=sc["inputs"])
        walls.append(time.perf_counter() - t)
    apply_wall = statistics.median(walls)
    abs_inputs = {"foot_valve.pedal": netsim.signals.Step(0.0, 0.0, 1.0), **bobtail._abs_cycle("rl", 0.0, 0.5)}
    t = time.perf_counter()
    res_abs = net.simulate(t_end=0.5, inputs=abs_inputs)
    abs_wall = time.perf_counter() - t
    t = time.perf_counter()
    op = net.operating_point(inputs={"foot_valve.pedal": 1.0}, initial=res.states[-1])
    op_wall = time.perf_counter() - t
    lins = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(args.repeat):
            t = time.perf_counter()
            net.linearize(["foot_valve.pedal"], ["chamber_rl.p"], at=op)
            lins.append(time.perf_counter() - t)
    row = {
        "states": asm.n_states,
        "first_call_s": first,
        "rhs_us": rhs_us,
        "apply_wall_per_sim_s": apply_wall,
        "apply_realtime_factor": 1.0 / apply_wall,
        "apply_rhs_calls": int(res.stats["nfev"]),
        "abs_wall_per_sim_s": abs_wall / 0.5,
        "abs_segments": int(res_abs.stats["segments"]),
        "operating_point_s": op_wall,
        "linearize_ms": statistics.median(lins) * 1e3,
    }
    print(f"bobtail benchmark (median of {args.repeat})")
    for k, v in row.items():
        print(f"  {k:<24}{v:>14.4g}")
    print(json.dumps({"benchmark": "bobtail", **row}))


if __name__ == "__main__":
    main()
