"""Benchmark: per-call cost of the compiled kernels of kinds 6-9 on the bobtail's groups.

For every bobtail kernel group with a kernel in :mod:`components._compiled_flow`
(lumped lines, check valves, the quick release valve, the solenoid
modulators) it times ``node`` + ``flows`` + ``derivatives`` at the layout's
initial state, called from a compiled loop (so the figure is the kernels'
own cost inside the whole-network rhs, without Python's call overhead), and
compares with the same groups' numpy kernels (``node_state``,
``port_flows``, ``derivatives`` through the assembly's single-point work
arrays, i.e. what ``Assembly._evaluate1`` pays for them). Prints a table and
JSON.

    python benchmarks/compiled_flow.py [--reps 20000]
"""

from __future__ import annotations

import argparse
import json
import time

import numba
import numpy as np

from components import _compiled_flow as cf
from layouts import bobtail


@numba.njit
def _loop(reps, kind, X, U, Q, Pv, Tv, P, T, Mf, Hf, M, H, D):
    for _ in range(reps):
        if Pv.shape[0]:
            cf.node(kind, X, U, Q, Pv, Tv)
        if Mf.shape[0]:
            cf.flows(kind, X, U, Q, P, T, Mf, Hf)
        if D.shape[0]:
            cf.derivatives(kind, X, U, Q, P, T, M, H, D)


def _numpy_us(asm, g, reps):
    """The numpy kernels of group ``g`` on the single-point work arrays [us per call]."""
    one = getattr(asm, "_one", None) or asm._single()
    bx, bu = one[0], one[1]
    bx[:] = asm.x0
    bu[:] = asm.u0
    asm.compiled = False
    asm.evaluate(asm.x0, asm.u0)  # fills the work arrays (node states, flows)
    vol = [v for v in one[11] if v[0] is g]
    flo = [f for f in one[12] if f[0] is g]
    der = [d for d in one[13] if d[0] is g]
    xs = one[10]
    t = time.perf_counter()
    for _ in range(reps):
        for s in xs:
            s._memo.clear()
        for gg, cls, xg, ug, _ in vol:
            cls.node_state(gg, xg, ug)
        for gg, cls, xg, ug, P, T, _ in flo:
            cls.port_flows(gg, xg, ug, P, T)
        for gg, cls, xg, ug, P, T, m, H, *_ in der:
            cls.derivatives(gg, xg, ug, P, T, m, H)
    return (time.perf_counter() - t) / reps * 1e6


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=20000)
    args = ap.parse_args(argv)
    asm = bobtail.build().assemble()
    rng = np.random.default_rng(0)
    rows = []
    for g in asm.groups:
        f = getattr(g.cls, "compiled", None)
        spec = f(g) if f is not None else None
        if spec is None or not cf.FIRST_KIND <= spec[1] < cf.FIRST_KIND + 4:
            continue
        kind, Q, n = spec[1], np.ascontiguousarray(spec[2]), g.n
        ns = len(g.state_names)
        X = np.ascontiguousarray(asm.x0[g.offset: g.offset + ns * n].reshape(ns, n))
        U = np.zeros((len(g.input_index), n))
        npo = len(g.port_specs)
        nvol = sum(p.kind == "volume" for p in g.port_specs)
        P = rng.uniform(2e5, 8e5, (npo, n))
        T = np.full((npo, n), 293.15)
        M = rng.uniform(-1e-3, 1e-3, (npo, n))
        H = 1005.0 * 293.15 * M
        args_ = (kind, X, U, Q, np.empty((nvol, n)), np.empty((nvol, n)), P, T, np.empty((npo - nvol, n)),
                 np.empty((npo - nvol, n)), M, H, np.empty((ns, n)))
        _loop(1, *args_)
        t = time.perf_counter()
        _loop(args.reps, *args_)
        us = (time.perf_counter() - t) / args.reps * 1e6
        rows.append({"group": g.cls.__name__ + (f" {g.opt.ends}" if g.cls.__name__ == "Line" else ""),
                     "instances": n, "states_per_instance": ns, "compiled_us": us,
                     "numpy_us": _numpy_us(asm, g, max(args.reps // 20, 100))})
    total_c = sum(r["compiled_us"] for r in rows)
    total_n = sum(r["numpy_us"] for r in rows)
    print(f"{'group':26s} {'n':>3s} {'states':>6s} {'compiled [us]':>14s} {'numpy [us]':>11s}")
    for r in rows:
        print(f"{r['group']:26s} {r['instances']:3d} {r['states_per_instance']:6d} {r['compiled_us']:14.3f} "
              f"{r['numpy_us']:11.1f}")
    print(f"{'total kinds 6-9':26s} {'':3s} {'':6s} {total_c:14.3f} {total_n:11.1f}")
    print(json.dumps({"benchmark": "compiled_flow", "groups": rows, "compiled_us_total": total_c,
                      "numpy_us_total": total_n}))


if __name__ == "__main__":
    main()
