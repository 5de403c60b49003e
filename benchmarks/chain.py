"""Benchmark: tank -> N orifice/volume pairs -> orifice -> Type 30 chamber.

Prints, for each N, the cost of one right-hand-side call and the wall time per
simulated second of a full apply (the chamber filled from atmosphere by a
951 kPa, 20 L tank), with the compiled whole-network right-hand side
(``components._compiled``, the default for this circuit) and with the numpy
kernels, and the fitted exponent of the cost in N for N >= 40, as a table
and as JSON.

    python benchmarks/chain.py [--n 10 40 160] [--t-end 1.0] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import numpy as np

import netsim
from components import BrakeChamber, Orifice, Reservoir


def build_chain(n: int, thermal: str = "isentropic") -> netsim.Network:
    """Tank (20 L, 951 kPa, 298 K) -> n x [orifice 20 mm^2, volume 0.05 L] ->
    orifice -> Type 30 chamber at atmosphere."""
    net = netsim.Network(f"chain{n}")
    net.add(Reservoir("tank", volume=20e-3, pressure=951e3, temperature=298.0, thermal=thermal))
    prev = "tank.port"
    for k in range(n):
        net.add(Orifice(f"o{k}", area=20e-6, cd=0.8))
        net.add(Reservoir(f"v{k}", volume=0.05e-3, pressure=101325.0, temperature=298.0, thermal=thermal))
        net.connect(prev, f"o{k}.a")
        net.connect(f"o{k}.b", f"v{k}.port")
        prev = f"v{k}.port"
    net.add(Orifice("o_out", area=20e-6, cd=0.8))
    net.add(BrakeChamber.type30("chamber", temperature=298.0, thermal=thermal))
    net.connect(prev, "o_out.a")
    net.connect("o_out.b", "chamber.port")
    return net


def rhs_cost(net, calls=2000):
    asm = net.assemble()
    x, u = asm.x0.copy(), asm.u0.copy()
    asm.rhs(0.0, x, u)
    best = []
    for _ in range(5):
        t = time.perf_counter()
        for _ in range(calls // 5):
            asm.rhs(0.0, x, u)
        best.append((time.perf_counter() - t) / (calls // 5))
    return min(best)


def run(n, t_end, repeat, method, kernels="compiled"):
    net = build_chain(n)
    net.assemble().compiled = kernels == "compiled"
    net.simulate(t_end=0.01, output_step=1e-3, method=method)  # warm-up: imports, numba cache
    walls = []
    for _ in range(repeat):
        net.assemble()  # cached: the timing is the integration only
        t = time.perf_counter()
        res = net.simulate(t_end=t_end, output_step=1e-3, method=method)
        walls.append(time.perf_counter() - t)
    wall = statistics.median(walls)
    return {
        "n": n,
        "states": len(net.state_names),
        "method": method,
        "kernels": kernels if net.assemble()._crhs is not None else "numpy",
        "rhs_us": rhs_cost(net) * 1e6,
        "wall_per_sim_s": wall / t_end,
        "nfev": int(res.stats["nfev"]),
        "njev": int(res.stats["njev"]),
        "final_chamber_p": float(res.final("chamber.p")),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[10, 40, 160])
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--methods", nargs="+", default=["CVODE"])
    ap.add_argument("--kernels", nargs="+", default=["compiled", "numpy"], choices=["compiled", "numpy"],
                    help="compiled whole-network rhs (components._compiled) and/or the numpy kernels")
    args = ap.parse_args(argv)
    rows = [run(n, args.t_end, args.repeat, m, k) for k in args.kernels for m in args.methods for n in args.n]
    print(f"chain benchmark, {platform.processor() or platform.machine()}, python {platform.python_version()}, "
          f"median of {args.repeat}")
    print(f"{'N':>5}{'states':>8}{'method':>8}{'kernels':>10}{'rhs [us]':>10}{'wall/sim s [s]':>16}{'nfev':>8}"
          f"{'njev':>6}{'final p [kPa]':>15}")
    for r in rows:
        print(f"{r['n']:>5}{r['states']:>8}{r['method']:>8}{r['kernels']:>10}{r['rhs_us']:>10.1f}"
              f"{r['wall_per_sim_s']:>16.4f}{r['nfev']:>8}{r['njev']:>6}{r['final_chamber_p'] / 1e3:>15.3f}")
    scaling = {}
    for k in args.kernels:
        pts = [(r["n"], r["wall_per_sim_s"]) for r in rows if r["kernels"] == k and r["method"] == args.methods[0]
               and r["n"] >= 40]
        if len(pts) >= 2:
            e = float(np.polyfit(np.log([p[0] for p in pts]), np.log([p[1] for p in pts]), 1)[0])
            scaling[k] = e
            print(f"cost exponent in N (N >= 40, {k} kernels): {e:.2f}")
    print(json.dumps({"benchmark": "chain", "load_1min": os.getloadavg()[0], "rows": rows,
                      "scaling_exponent": scaling}))


if __name__ == "__main__":
    main()
