"""Benchmark: sampled controllers in the loop (issue 7).

Prints, as a table and as JSON, on the two-wheel-end stopping rig
(``layouts.stopping.build(rig=True)``, about 20 states), 1.0 s of full
braking from 15 m/s on dry asphalt:

- ``no controller``: the plain run (no samples, ``net.simulate`` without
  controllers);
- ``holding 1 ms``: a 1 ms controller that reads the wheels' slip and
  deceleration and never changes its command (the cost of sampling alone:
  no restarts);
- ``ABS 1 ms``: a ``ThresholdABS`` per modulator (samples and restarts);

with wall time, right-hand-side calls, samples and restarts.

    python benchmarks/controllers.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

from layouts import stopping
from netsim.controllers import Controller
from netsim.signals import Step


class Holding(Controller):
    period = 1e-3
    reads = ("wheel_fl.slip", "wheel_fl.decel", "wheel_rl.slip", "wheel_rl.decel")
    sets = ("mod_fl.hold",)

    def step(self, t, values):
        return {"mod_fl.hold": 0.0}


def case(kind):
    net = stopping.build(rig=True, speed=15.0)
    inputs = {"apply.opening": Step(0.1, 0.0, 1.0)}
    ctrls = {"no controller": None, "holding 1 ms": [Holding()],
             "ABS 1 ms": stopping.controllers(net, abs=True)[:-1]}[kind]
    t = time.perf_counter()
    res = net.simulate(t_end=1.0, inputs=inputs, controllers=ctrls)
    wall = time.perf_counter() - t
    return dict(wall=wall, rhs_calls=res.stats["rhs_calls"], samples=res.stats.get("samples", 0),
                restarts=res.stats.get("restarts", 0), v_end=float(res.final("vehicle.v")))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    case("no controller")  # warm-up (numba caches, imports)
    rows = {}
    for kind in ("no controller", "holding 1 ms", "ABS 1 ms"):
        runs = [case(kind) for _ in range(args.repeat)]
        r = runs[0]
        r["wall"] = statistics.median(x["wall"] for x in runs)
        rows[kind] = r
    print(f"{'case':16s} {'wall [s]':>9s} {'RHS calls':>10s} {'samples':>8s} {'restarts':>9s} {'v(1 s) [m/s]':>13s}")
    for k, r in rows.items():
        print(f"{k:16s} {r['wall']:9.3f} {r['rhs_calls']:10d} {r['samples']:8d} {r['restarts']:9d} {r['v_end']:13.4f}")
    print(json.dumps({"benchmark": "controllers", "repeat": args.repeat, "cases": rows}, indent=1))


if __name__ == "__main__":
    main()
