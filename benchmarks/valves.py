"""Benchmark: compiled relay and foot valve kernels (issue 6, target 3).

A service circuit of the bobtail's valves made only of compiled component
types: a tank (Supply) feeding a FootValve, whose primary delivery pilots
the rear RelayValve (two Type 30 chambers) and whose secondary delivery
pilots the front one (two Type 24 chambers), through 10 mm^2 pilot and
80 mm^2 delivery orifices. Prints, as a table and as JSON: the cost of one
right-hand-side call on the numpy kernels and on the compiled whole-network
rhs (:mod:`components._compiled`, kinds 10-11 from
:mod:`components._compiled_valves`), their largest relative difference, and
the wall time of a 1 s full application (pedal step 0 -> 1 at 0.1 s) with
CVODE on the numpy kernels, CVODE on the compiled rhs and
``method="Rosenbrock23"`` (the whole segment in compiled code).

    python benchmarks/valves.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

import netsim
from components import Atmosphere, BrakeChamber, FootValve, Orifice, RelayValve, Supply


def build():
    """The foot-valve / relay-valve service circuit (see the module docstring)."""
    net = netsim.Network("valves")
    net.add(Supply("tank", pressure=951e3))
    net.add(Atmosphere("atm"))
    net.add(FootValve("fv"))
    net.connect("tank.port", "fv.primary_supply")
    net.connect("tank.port", "fv.secondary_supply")
    net.connect("fv.exhaust", "atm.port")
    for axle, circuit, make in (("rear", "primary", BrakeChamber.type30), ("front", "secondary", BrakeChamber.type24)):
        rv = f"rv_{axle}"
        net.add(RelayValve(rv))
        net.add(Orifice(f"pilot_{axle}", area=10e-6))
        net.connect(f"fv.{circuit}_delivery", f"pilot_{axle}.a")
        net.connect(f"pilot_{axle}.b", f"{rv}.control")
        net.connect("tank.port", f"{rv}.supply")
        net.connect(f"{rv}.exhaust", "atm.port")
        for side in ("l", "r"):
            net.add(Orifice(f"line_{axle}_{side}", area=80e-6))
            net.add(make(f"ch_{axle}_{side}"))
            net.connect(f"{rv}.delivery", f"line_{axle}_{side}.a")
            net.connect(f"line_{axle}_{side}.b", f"ch_{axle}_{side}.port")
    return net


def _rhs_us(asm, x, u, n=2000):
    asm.evaluate(x, u)
    t = time.perf_counter()
    for _ in range(n):
        asm.evaluate(x, u)
    return (time.perf_counter() - t) / n * 1e6


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    net = build()
    asm = net.assemble()
    assert asm._compiled_rhs() is not None
    rng = np.random.default_rng(1)
    x = asm.x0 * (1.0 + 0.1 * rng.standard_normal(asm.n_states))
    u = asm.u0.copy()
    u[asm.input_index["fv.pedal"]] = 0.5
    asm.compiled = False
    ref = asm.evaluate(x, u)
    numpy_us = _rhs_us(asm, x, u)
    asm.compiled = True
    d = asm.evaluate(x, u)
    compiled_us = _rhs_us(asm, x, u)
    rel = float(np.max(np.abs(d - ref) / np.maximum(np.abs(ref), 1e-300)))
    inputs = {"fv.pedal": netsim.signals.Step(0.1, 0.0, 1.0)}
    walls = {}
    finals = {}
    for label, method, compiled in (("CVODE, numpy kernels", "CVODE", False), ("CVODE, compiled rhs", "CVODE", True),
                                    ("Rosenbrock23", "Rosenbrock23", True)):
        ts = []
        for _ in range(args.repeat):
            net = build()
            net.assemble().compiled = compiled  # the cached assembly simulate uses (as chain.py)
            t = time.perf_counter()
            res = net.simulate(t_end=1.0, inputs=inputs, method=method)
            ts.append(time.perf_counter() - t)
        walls[label] = statistics.median(ts)
        finals[label] = float(res["ch_rear_l.p"][-1])
    rows = [("states", asm.n_states, ""), ("rhs call, numpy kernels", f"{numpy_us:.1f}", "us"),
            ("rhs call, compiled", f"{compiled_us:.2f}", "us"),
            ("speed-up of one rhs call", f"{numpy_us / compiled_us:.0f}", "x"),
            ("max relative difference compiled / numpy", f"{rel:.1e}", "")]
    rows += [(f"1 s full application, {k}", f"{v:.3f}", f"s (rear chamber {finals[k] / 1e3:.1f} kPa)")
             for k, v in walls.items()]
    w = max(len(r[0]) for r in rows)
    for name, val, unit in rows:
        print(f"{name:<{w}}  {val:>10} {unit}")
    print(json.dumps({"n_states": asm.n_states, "rhs_us_numpy": numpy_us, "rhs_us_compiled": compiled_us,
                      "max_rel_diff": rel, "full_application_wall_s": walls, "rear_chamber_final_Pa": finals}))


if __name__ == "__main__":
    main()
