"""Benchmark: the trailer layouts on the compiled whole-network kernels
(issue 6, target 3: the TrailerRelayModulator's kind 12 in
:mod:`components._compiled_valves`, the last component of ``layouts.trailer``
and ``layouts.tractor_trailer`` without one).

For each layout: the cost of one right-hand-side call on the numpy kernels
and on the compiled rhs, their largest relative difference at a perturbed
state, and the wall time of its 1 s ``full-application`` scenario with CVODE
on the numpy kernels (``asm.compiled = False``), CVODE on the compiled rhs,
and ``method="NDF"`` (the whole segment in compiled code), medians of
``--repeat`` runs after a warm-up (numba compilation excluded), with the
number of rhs calls and the final pressure of the first trailer chamber.
Prints a table and one JSON line.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from layouts import tractor_trailer, trailer

from valves import _rhs_us  # noqa: E402  (same directory)


def _bench(layout, chamber, repeat):
    asm = layout.build().assemble()
    assert asm._compiled_rhs() is not None
    rng = np.random.default_rng(1)
    x = asm.x0 * (1.0 + 0.02 * rng.standard_normal(asm.n_states)) + 0.01 * asm.state_scale * rng.standard_normal(
        asm.n_states)
    u = asm.u0.copy()
    asm.compiled = False
    ref = asm.evaluate(x, u)
    numpy_us = _rhs_us(asm, x, u, 500)
    asm.compiled = True
    d = asm.evaluate(x, u)
    compiled_us = _rhs_us(asm, x, u)
    rel = float(np.max(np.abs(d - ref) / np.maximum(np.abs(ref), 1e-300)))
    sc = layout.SCENARIOS["full-application"]
    runs = {}
    for label, method, compiled in (("CVODE, numpy kernels", "CVODE", False), ("CVODE, compiled rhs", "CVODE", True),
                                    ("NDF", "NDF", True)):
        ts = []
        for k in range(repeat + 1):  # the first run warms up (compilation, caches)
            net = layout.build(**sc["build"])
            net.assemble().compiled = compiled  # the cached assembly simulate uses (as chain.py)
            t = time.perf_counter()
            res = net.simulate(t_end=sc["t_end"], inputs=sc["inputs"], method=method)
            if k:
                ts.append(time.perf_counter() - t)
        runs[label] = {"wall_s": statistics.median(ts), "rhs_calls": int(res.stats["rhs_calls"]),
                       "final_Pa": float(res[chamber][-1])}
    return {"n_states": asm.n_states, "rhs_us_numpy": numpy_us, "rhs_us_compiled": compiled_us,
            "max_rel_diff": rel, "full_application": runs}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    out = {}
    for name, layout, chamber in (("trailer", trailer, "chamber_l1.p"),
                                  ("tractor_trailer", tractor_trailer, "trailer_chamber_l1.p")):
        r = out[name] = _bench(layout, chamber, args.repeat)
        rows = [("states", r["n_states"], ""), ("rhs call, numpy kernels", f"{r['rhs_us_numpy']:.1f}", "us"),
                ("rhs call, compiled", f"{r['rhs_us_compiled']:.2f}", "us"),
                ("speed-up of one rhs call", f"{r['rhs_us_numpy'] / r['rhs_us_compiled']:.0f}", "x"),
                ("max relative difference compiled / numpy", f"{r['max_rel_diff']:.1e}", "")]
        rows += [(f"1 s full application, {k}", f"{v['wall_s']:.3f}",
                  f"s ({v['rhs_calls']} rhs calls, {chamber} {v['final_Pa'] / 1e3:.2f} kPa)")
                 for k, v in r["full_application"].items()]
        w = max(len(row[0]) for row in rows)
        print(f"== {name}")
        for label, val, unit in rows:
            print(f"{label:<{w}}  {val:>10} {unit}")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
