"""Benchmark: the reduced bobtail (layouts.bobtail_reduced, issue 15) against the full one.

For a 1 s full application (pedal step at t = 0, samples every 1 ms) of each
model: the median wall time of ``--repeat`` runs after a warm-up (numba
compilation excluded), the real-time factor (simulated / wall), the number of
rhs calls and the settled rear chamber pressure. For the reduced model with
``method="NDF"``, where the time of one ``simulate`` call goes: the compiled
integration itself (``res.stats["wall_time"]``), one compiled rhs call, and
the rest (input checks, assembly lookup, building the Result: its outputs are
evaluated on the stored trajectory), from ``cProfile``. Prints a table and one
JSON line.

With ``--ice`` it runs instead the whole 80 km/h ABS stop on ice
(``layouts.stopping`` scenario ``ice-abs``: full brake at 0.1 s, a
``ThresholdABS`` per modulator every 1 ms, CVODE at rtol 1e-6, about 47 s
simulated) on the full bobtail (``stopping.build()``) and on the reduced one
(``stopping.build(reduced=True)``), one after the other (never at once), and
prints the stopping distance, time, air drawn from the tanks, modulator
cycles, wall and CPU time of each and the relative distance difference
(issue 15's done-when: within 2 %). Each model is warmed up on a 0.12 s run
first, so numba compilation is not in the times. Many minutes of CPU on the
full model.

    python benchmarks/reduced.py [--repeat 5]
    python benchmarks/reduced.py --ice [--scenario ice-abs]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import statistics
import time

import numpy as np

from layouts import bobtail, bobtail_reduced
from netsim.signals import Step

INPUTS = {"foot_valve.pedal": Step(0.0, 0.0, 1.0)}


def _time(net, repeat, **kw):
    ts, res = [], None
    for k in range(repeat + 1):
        t = time.perf_counter()
        res = net.simulate(1.0, inputs=INPUTS, **kw)
        if k:
            ts.append(time.perf_counter() - t)
    return statistics.median(ts), res


def _rhs_us(asm, n=2000):
    x, u = asm.x0.copy(), asm.u0.copy()
    asm.rhs(0.0, x, u)
    t = time.perf_counter()
    for _ in range(n):
        asm.rhs(0.0, x, u)
    return (time.perf_counter() - t) / n * 1e6


def stops(scenario="ice-abs"):
    """The ``layouts.stopping`` scenario on the full and on the reduced
    bobtail, same controllers (ThresholdABS): one row per model with its
    :class:`~layouts.stopping.StopReport` figures, wall and CPU time."""
    from layouts import stopping

    kw = dict(stopping.SCENARIOS[scenario]["run"])
    rows = []
    for reduced in (False, True):
        stopping.run(reduced=reduced, **{**kw, "t_end": 0.12})   # warm-up: compilation, caches
        load = os.getloadavg()[0]
        w, c = time.perf_counter(), time.process_time()
        rep = stopping.run(reduced=reduced, **kw)
        wall, cpu = time.perf_counter() - w, time.process_time() - c
        rows.append({"model": "reduced" if reduced else "full", "states": len(rep.result.state_names), "distance_m": rep.distance,
                     "time_s": rep.time, "stopped": rep.stopped, "air_g": 1e3 * rep.air, "cycles": rep.cycles,
                     "peak_slip": rep.peak_slip, "mean_slip": rep.mean_slip, "lockups": rep.lockups,
                     "rhs_calls": int(rep.result.stats["rhs_calls"]), "wall_s": wall, "cpu_s": cpu,
                     "load_before": load})
        print(f"  {rows[-1]['model']}: {rep.distance:.2f} m in {rep.time:.2f} s, {1e3 * rep.air:.1f} g of air, "
              f"{rep.cycles} cycles, wall {wall:.1f} s, CPU {cpu:.1f} s (load {load:.2f})", flush=True)
    full, red = rows
    rel = (red["distance_m"] - full["distance_m"]) / full["distance_m"]
    print(f"\n{scenario}: {stopping.SCENARIOS[scenario]['description']}")
    print(f"{'model':<9}{'distance [m]':>14}{'time [s]':>10}{'air [g]':>9}{'cycles':>8}{'peak slip [-]':>15}"
          f"{'mean slip [-]':>15}{'rhs calls':>11}{'wall [s]':>10}{'CPU [s]':>9}")
    for r in rows:
        print(f"{r['model']:<9}{r['distance_m']:>14.2f}{r['time_s']:>10.2f}{r['air_g']:>9.1f}{r['cycles']:>8d}"
              f"{r['peak_slip']:>15.3f}{r['mean_slip']:>15.3f}{r['rhs_calls']:>11d}{r['wall_s']:>10.1f}"
              f"{r['cpu_s']:>9.1f}")
    print(f"reduced - full distance: {red['distance_m'] - full['distance_m']:+.2f} m ({100 * rel:+.2f} %); "
          f"CPU full / reduced {full['cpu_s'] / red['cpu_s']:.1f}x")
    print(json.dumps({"scenario": scenario, "rows": rows, "relative_distance": rel}))
    return rows, rel


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--ice", action="store_true",
                    help="instead of the timings, the whole ABS stop (--scenario) on the full and reduced bobtail")
    ap.add_argument("--scenario", default="ice-abs", help="layouts.stopping scenario of --ice (default ice-abs)")
    a = ap.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.2f}")
    if a.ice:
        stops(a.scenario)
        return
    rows = []
    cases = [("full", bobtail.build, "CVODE", 1e-6), ("full", bobtail.build, "NDF", 1e-4),
             ("reduced", bobtail_reduced.build, "CVODE", 1e-6), ("reduced", bobtail_reduced.build, "NDF", 1e-5),
             ("reduced", bobtail_reduced.build, "NDF", 1e-4), ("reduced", bobtail_reduced.build, "Rosenbrock23", 1e-4)]
    for model, build, method, tol in cases:
        net = build()
        wall, res = _time(net, a.repeat if model == "reduced" else max(1, a.repeat // 2), method=method,
                          rtol=tol, atol=tol)
        rows.append({"model": model, "states": len(net.state_names), "method": method, "rtol": tol,
                     "wall_s": wall, "x_real_time": 1.0 / wall, "rhs_calls": int(res.stats["rhs_calls"]),
                     "rear_kPa_gauge": (res.final("chamber_rl.p") - 101325.0) / 1e3})
    print(f"{'model':<9}{'states':>7}  {'method':<13}{'rtol':>6}{'wall [ms]':>11}{'x real time':>13}"
          f"{'rhs calls':>11}{'p_rl(1 s) [kPa g]':>19}")
    for r in rows:
        print(f"{r['model']:<9}{r['states']:>7}  {r['method']:<13}{r['rtol']:>6.0e}{1e3 * r['wall_s']:>11.2f}"
              f"{r['x_real_time']:>13.1f}{r['rhs_calls']:>11d}{r['rear_kPa_gauge']:>19.1f}")

    # where the reduced model's time goes (NDF, rtol 1e-4)
    net = bobtail_reduced.build()
    asm = net.assemble()
    rhs_us = _rhs_us(asm)
    wall, res = _time(net, a.repeat, method="NDF", rtol=1e-4, atol=1e-4)
    integ = float(res.stats["wall_time"])
    wall_coarse, _ = _time(net, a.repeat, method="NDF", rtol=1e-4, atol=1e-4, output_step=0.1)
    prof = cProfile.Profile()
    prof.enable()
    net.simulate(1.0, inputs=INPUTS, method="NDF", rtol=1e-4, atol=1e-4)
    prof.disable()
    s = io.StringIO()
    pstats.Stats(prof, stream=s).sort_stats("cumulative").print_stats(12)
    split = {"wall_ms": 1e3 * wall, "integration_ms": 1e3 * integ, "rest_ms": 1e3 * (wall - integ),
             "rhs_us": rhs_us, "rhs_calls": int(res.stats["rhs_calls"]),
             "rhs_total_ms": 1e-3 * rhs_us * res.stats["rhs_calls"], "wall_ms_100ms_samples": 1e3 * wall_coarse}
    print("\nreduced bobtail, NDF rtol 1e-4, one 1 s full application:")
    print(f"  simulate() wall            {split['wall_ms']:8.2f} ms  ({1.0 / wall:.0f}x real time)")
    print(f"  compiled integration       {split['integration_ms']:8.2f} ms  (res.stats['wall_time'])")
    print(f"  of which rhs evaluations   {split['rhs_total_ms']:8.2f} ms  ({split['rhs_calls']} calls x "
          f"{rhs_us:.2f} us, timed from Python)")
    print(f"  everything else            {split['rest_ms']:8.2f} ms  (checks, setup, Result and its outputs)")
    print(f"  same run, samples every 100 ms: {split['wall_ms_100ms_samples']:.2f} ms")
    print("\n" + "\n".join(s.getvalue().splitlines()[:30]))
    print(json.dumps({"rows": rows, "reduced_split": split}))


if __name__ == "__main__":
    main()
