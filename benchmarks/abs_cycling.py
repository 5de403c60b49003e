"""Benchmark: ABS cycling of one wheel end (issue 6, target 4).

The seed rig (``layouts/seed_rig.py``: 951 kPa supply -> three-state
modulator -> Type 30 chamber) with the modulator commanded build / hold /
exhaust (+1 / 0 / -1) in turn every 20 ms for 10 s: a ``Schedule`` of 500
commands, i.e. 500 exact switching times at which the integration restarts.
Prints, as a table and as JSON, the wall time per simulated second (median of
``--repeat`` runs), the real-time factor, the segments, right-hand-side calls
and Jacobians, and the chamber pressure band of the cycling (a check that the
run does what it says: the pressure saw-tooths between the hold levels), the
wall time per rhs call all-in, and the floor: the same CVODE's cost per call
on a trivial right-hand side of the same size.

With ``--methods`` (default both): ``CVODE`` (the default integrator, a
Python callback per right-hand side) and ``Rosenbrock23`` (each segment in
compiled code, ``simulate(method="Rosenbrock23")``) and ``NDF`` (the
variable-order compiled NDF, ``simulate(method="NDF")``).

    python benchmarks/abs_cycling.py [--t-end 10] [--step 0.02] [--repeat 5] [--methods CVODE Rosenbrock23]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import numpy as np

from layouts import seed_rig
from netsim.signals import Schedule


def abs_schedule(t_end: float, step: float) -> Schedule:
    """Build (+1), hold (0), exhaust (-1), ``step`` seconds each, from t = 0 to ``t_end``."""
    k = int(round(t_end / step))
    return Schedule([(i * step, (1.0, 0.0, -1.0)[i % 3]) for i in range(k)])


def integrator_floor_us(n_states: int, repeat: int, bandwidth: int | None = None) -> float:
    """Wall time per right-hand-side call [us] of the same CVODE (scikit-sundae,
    dense, or banded with ``bandwidth``) on a trivial right-hand side of the
    same size (dy/dt = -y, one numpy operation): the per-call cost of the
    integrator and its Python callback that no right-hand side can go below."""
    import sksundae

    lin = dict(linsolver="dense") if bandwidth is None else dict(linsolver="band", lband=bandwidth, uband=bandwidth)

    def f(t, y, yp):
        np.negative(y, out=yp)

    best = []
    for _ in range(repeat):
        solver = sksundae.cvode.CVODE(f, rtol=1e-10, atol=1e-12, max_num_steps=10**6, **lin)
        t = time.perf_counter()
        sol = solver.solve(np.array([0.0, 200.0]), np.ones(n_states))
        best.append((time.perf_counter() - t) / sol.nfev * 1e6)
    return statistics.median(best)


def run(t_end: float, step: float, repeat: int, method: str = "CVODE") -> dict:
    net = seed_rig.build()
    net.assemble()
    inputs = {"mod.command": abs_schedule(t_end, step)}
    net.simulate(t_end=min(t_end, 0.1), output_step=1e-3, inputs=inputs, method=method)  # warm-up (numba cache)
    walls = []
    for _ in range(repeat):
        t = time.perf_counter()
        res = net.simulate(t_end=t_end, output_step=1e-3, inputs=inputs, method=method)
        walls.append(time.perf_counter() - t)
    wall = statistics.median(walls)
    p = res["chamber.p"]
    late = res.time > min(1.0, 0.5 * t_end)  # after the first second the cycle is periodic
    return {
        "method": method,
        "t_end_s": t_end,
        "switch_period_s": step,
        "switching_times": len(inputs["mod.command"].breakpoints(0.0, t_end)),
        "segments": int(res.stats["segments"]),
        "wall_s": wall,
        "wall_per_sim_s": wall / t_end,
        "realtime_factor": t_end / wall,
        "rhs_calls": int(res.stats["rhs_calls"]),
        "jacobians": int(res.stats["njev"]),
        "us_per_rhs_call_all_in": wall / res.stats["rhs_calls"] * 1e6,
        "integrator_floor_us_per_call": (integrator_floor_us(len(net.state_names), repeat)
                                         if method == "CVODE" else None),
        "chamber_p_min_kPa": float(np.min(p[late])) / 1e3,
        "chamber_p_max_kPa": float(np.max(p[late])) / 1e3,
        "load_1min": os.getloadavg()[0],
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--step", type=float, default=0.02)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--methods", nargs="+", default=["CVODE", "Rosenbrock23", "NDF"])
    args = ap.parse_args(argv)
    rows = [run(args.t_end, args.step, args.repeat, m) for m in args.methods]
    print(f"ABS cycling benchmark (seed rig, build/hold/exhaust every {args.step * 1e3:g} ms), "
          f"{platform.machine()}, python {platform.python_version()}, median of {args.repeat}")
    print(f"  {'':<30}" + "".join(f"{r['method']:>14}" for r in rows))
    for k in rows[0]:
        if k == "method":
            continue
        print(f"  {k:<30}" + "".join(f"{r[k]:>14.4g}" if r[k] is not None else f"{'-':>14}" for r in rows))
    p_ref = rows[0]["chamber_p_max_kPa"]
    diff = max(abs(r["chamber_p_max_kPa"] - p_ref) for r in rows)
    print(f"  largest difference of the cycle's peak pressure between the methods: {diff * 1e3:.1f} Pa")
    print(json.dumps({"benchmark": "abs_cycling", "rows": rows}))


if __name__ == "__main__":
    main()
