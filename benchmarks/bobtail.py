"""Benchmark: the bobtail layout (issue 6 targets 3, 4 and 6).

Prints, as a table and as JSON: first-call latency (import, build, assembly,
first right-hand side with the numba kernels, cached on disk after the first
run), the cost of one right-hand-side call (compiled whole-network kernel
and numpy kernels), the integrator's floor (CVODE's cost per call on a
trivial right-hand side of the same size and band), the wall time of a 1 s
full application per integrator (``--methods``: CVODE and the compiled
``Rosenbrock23`` and ``NDF``) and tolerance (``--rtol``) with its
right-hand-side calls (a Jacobian counts its colors) and Jacobians, 0.5 s of
ABS cycling on one wheel end (build/hold/exhaust every 20 ms: 25 switching
times; CVODE, and NDF when the network is compiled), and one linearization
at a solved operating point.

    python benchmarks/bobtail.py [--repeat 3] [--methods CVODE Rosenbrock23 NDF] [--rtol 1e-6 1e-4]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
import warnings

t_import = time.perf_counter()
import numpy as np  # noqa: E402

import netsim  # noqa: E402
from layouts import bobtail  # noqa: E402

from abs_cycling import integrator_floor_us  # noqa: E402
from netsim.solver import _band_order  # noqa: E402

t_import = time.perf_counter() - t_import


def _apply(net, sc, method, rtol, repeat):
    """Median wall time of the 1 s full application, and the last result."""
    walls = []
    for _ in range(repeat):
        t = time.perf_counter()
        res = net.simulate(t_end=1.0, inputs=sc["inputs"], method=method, rtol=rtol, atol=rtol)
        walls.append(time.perf_counter() - t)
    return statistics.median(walls), res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--methods", nargs="+", default=["CVODE", "Rosenbrock23", "NDF"])
    ap.add_argument("--rtol", nargs="+", type=float, default=[1e-6, 1e-4])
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
    compiled = asm._compiled_rhs() is not None
    asm.compiled = False
    t = time.perf_counter()
    for _ in range(n):
        asm.rhs(0.0, asm.x0, asm.u0)
    rhs_numpy_us = (time.perf_counter() - t) / n * 1e6
    asm.compiled = True
    sc = bobtail.SCENARIOS["full-application"]
    runs = []
    ref = None
    for method in args.methods:
        if method in ("Rosenbrock23", "NDF") and not compiled:
            continue
        for rtol in args.rtol:
            net.simulate(t_end=0.06, inputs=sc["inputs"], method=method, rtol=rtol, atol=rtol)  # warm-up
            wall, r = _apply(net, sc, method, rtol, args.repeat)
            if ref is None:
                ref, res = r, r
            dp = max(float(np.max(np.abs(r[f"chamber_{k}.p"] - ref[f"chamber_{k}.p"]))) for k in bobtail.WHEEL_ENDS)
            runs.append({"method": method, "rtol": rtol, "wall_s": wall, "realtime_factor": 1.0 / wall,
                         "rhs_calls": int(r.stats["rhs_calls"]), "jacobians": int(r.stats["njev"]),
                         "us_per_rhs_call_all_in": wall / r.stats["rhs_calls"] * 1e6,
                         "max_chamber_dp_vs_first_kPa": dp / 1e3})
    apply_wall = runs[0]["wall_s"]
    abs_inputs = {"foot_valve.pedal": netsim.signals.Step(0.0, 0.0, 1.0), **bobtail._abs_cycle("rl", 0.0, 0.5)}
    t = time.perf_counter()
    res_abs = net.simulate(t_end=0.5, inputs=abs_inputs)
    abs_wall = time.perf_counter() - t
    abs_wall_ndf = None
    if compiled:
        net.simulate(t_end=0.03, inputs=abs_inputs, method="NDF")  # warm-up (numba cache)
        t = time.perf_counter()
        net.simulate(t_end=0.5, inputs=abs_inputs, method="NDF")
        abs_wall_ndf = time.perf_counter() - t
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
        "compiled_rhs": compiled,
        "rhs_us": rhs_us,
        "rhs_numpy_kernels_us": rhs_numpy_us,
        "integrator_floor_us": integrator_floor_us(asm.n_states, args.repeat, _band_order(asm)[1]),
        "apply_wall_per_sim_s": apply_wall,
        "apply_realtime_factor": 1.0 / apply_wall,
        "apply_rhs_calls": int(res.stats["rhs_calls"]),
        "abs_wall_per_sim_s": abs_wall / 0.5,
        "abs_ndf_wall_per_sim_s": abs_wall_ndf / 0.5 if abs_wall_ndf is not None else None,
        "abs_segments": int(res_abs.stats["segments"]),
        "operating_point_s": op_wall,
        "linearize_ms": statistics.median(lins) * 1e3,
    }
    print(f"bobtail benchmark (median of {args.repeat}), load {os.getloadavg()[0]:.2f}")
    for k, v in row.items():
        print(f"  {k:<24}{v:>14.4g}" if v is not None else f"  {k:<24}{'-':>14}")
    print("  1 s full application:")
    cols = [k for k in runs[0] if k not in ("method", "rtol")]
    print(f"  {'method':<14}{'rtol':>8}" + "".join(f"{k[:16]:>18}" for k in cols))
    for r in runs:
        print(f"  {r['method']:<14}{r['rtol']:>8.0e}" + "".join(f"{r[k]:>18.4g}" for k in cols))
    print(json.dumps({"benchmark": "bobtail", **row, "apply_runs": runs}))


if __name__ == "__main__":
    main()
