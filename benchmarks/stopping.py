"""Benchmark: ABS stops on the compiled whole-network kernels (wheels, vehicle, links).

``layouts.stopping``: the bobtail with four wheels, the vehicle body and four
chamber.force -> wheel.push_force links (123 states), a ThresholdABS per
modulator sampled every 1 ms and a stop detector. Prints, as a table and as
JSON:

- the cost of one right-hand-side call, numpy kernels (with the links of
  ``netsim.links``) vs the compiled whole-network rhs (with its links table),
  for the stopping bobtail and the two-wheel-end rig;
- the wall time of a stretch of the ``dry-abs`` scenario (80 km/h, dry,
  full brake at 0.1 s, ``--t-end`` s simulated) with CVODE on the numpy
  kernels, CVODE with the compiled callback and Jacobian, and the compiled
  NDF (and Rosenbrock23), with the distance travelled after the application,
  the ABS cycles and the rhs calls (a check that the runs are the same stop);
- with ``--ice``, the same for the whole 80 km/h ``ice-abs`` stop (45 s
  simulated; compiled methods only unless ``--ice-numpy``, which takes tens of
  minutes).

    python benchmarks/stopping.py [--t-end 2.6] [--repeat 3] [--ice] [--ice-numpy]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import netsim
from layouts import stopping

RUNS = (("CVODE", False), ("CVODE", True), ("NDF", True), ("Rosenbrock23", True))


def rhs_cost(net, n=2000):
    """Microseconds per single-point rhs call, numpy kernels and compiled."""
    asm = net.assemble()
    out = {}
    for compiled in (False, True):
        asm.compiled = compiled
        asm.rhs(0.0, asm.x0, asm.u0)
        t = time.perf_counter()
        for _ in range(n):
            asm.rhs(0.0, asm.x0, asm.u0)
        out["compiled" if compiled else "numpy"] = (time.perf_counter() - t) / n * 1e6
    asm.compiled = True
    return out


def stop(method, compiled, t_end, **overrides):
    """One run of the stop: wall time [s] and its metrics."""
    net = stopping.build(**overrides)
    net.assemble().compiled = compiled
    inputs = {"foot_valve.pedal": netsim.signals.Step(0.1, 0.0, 1.0)}
    ctrls = stopping.controllers(net)
    t = time.perf_counter()
    res = net.simulate(t_end=t_end, output_step=1e-3, inputs=inputs, controllers=ctrls, method=method)
    wall = time.perf_counter() - t
    rep = stopping.metrics(net, res, 0.1)
    return wall, {"distance_m": rep.distance, "stop_time_s": rep.time, "stopped": rep.stopped,
                  "abs_cycles": rep.cycles, "rhs_calls": int(res.stats["rhs_calls"]),
                  "segments": int(res.stats.get("segments", 0))}


def table(title, rows):
    print(title)
    cols = [k for k in rows[0] if k not in ("method", "rhs")]
    print(f"  {'method':<14}{'rhs':>10}" + "".join(f"{k[:14]:>16}" for k in cols))
    for r in rows:
        print(f"  {r['method']:<14}{r['rhs']:>10}" + "".join(
            f"{r[k]:>16.6g}" if isinstance(r[k], float) else f"{str(r[k]):>16}" for k in cols))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=2.6, help="simulated time of the dry-abs stretch [s]")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--ice", action="store_true", help="also the whole 80 km/h ice-abs stop (compiled methods)")
    ap.add_argument("--ice-numpy", action="store_true", help="the ice-abs stop also on numpy kernels (slow)")
    args = ap.parse_args()
    out = {"machine": platform.machine(), "python": platform.python_version(), "load": os.getloadavg()[0]}
    out["rhs_us"] = {"bobtail": rhs_cost(stopping.build()), "rig": rhs_cost(stopping.build(rig=True))}
    print(f"stopping benchmark, load {out['load']:.2f}")
    print(f"  rhs call [us]: {'':<10}{'numpy':>10}{'compiled':>10}")
    for k, v in out["rhs_us"].items():
        print(f"  {k:<25}{v['numpy']:>10.1f}{v['compiled']:>10.2f}")
    stop("NDF", True, 0.12)  # warm-up (numba cache, CVODE import)
    rows = []
    for method, compiled in RUNS:
        walls = []
        for _ in range(args.repeat):
            w, m = stop(method, compiled, args.t_end)
            walls.append(w)
        rows.append({"method": method, "rhs": "compiled" if compiled else "numpy",
                     "wall_s": statistics.median(walls), **m})
    out["dry_abs"] = {"t_end": args.t_end, "runs": rows}
    table(f"  dry-abs, {args.t_end:g} s simulated (median of {args.repeat}):", rows)
    if args.ice:
        rows = []
        for method, compiled in RUNS:
            if not compiled and not args.ice_numpy:
                continue
            w, m = stop(method, compiled, 60.0, surface="ice")
            rows.append({"method": method, "rhs": "compiled" if compiled else "numpy", "wall_s": w, **m})
        out["ice_abs"] = {"t_end": 60.0, "runs": rows}
        table("  ice-abs, whole stop (one run each):", rows)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
