"""Benchmark: a parameter sweep of the seed rig's full apply on all cores (issue 6, target 5).

``--variants`` variants (default 1000) of the seed rig (``layouts/seed_rig.py``)
with supply area, exhaust area and supply pressure drawn from a fixed grid
(+-30 % area, 700-1000 kPa supply), each a 0.6 s full apply at 1 ms output, each reduced
to its chamber's final pressure and 90 % rise time. Runs them once serially
(one process) and once with ``concurrent.futures.ProcessPoolExecutor`` on
``--workers`` processes (default: all cores), each worker taking chunks of
variants; prints wall times, throughput and the parallel efficiency

    efficiency = T_serial / (workers * T_parallel)

as a table and JSON, and checks that both runs give identical results. On a
shared machine the wall-clock efficiency also measures the other jobs, so the
script records the CPU time of the serial run and of the workers as well:
``cpu_share_*`` is the fraction of a core each process actually got, and
``cpu_efficiency`` = serial CPU / total worker CPU is the efficiency of the
parallel work itself (1.0: no overhead from the parallelization). The
serial and parallel timings both exclude process start-up and the first
(compiling/caching) call: each worker warms up in its initializer, the serial
run after one warm-up variant, so the figure is the steady-state efficiency a
long sweep sees; the start-up cost of the pool is printed separately.

    python benchmarks/sweep.py [--variants 1000] [--workers 2] [--chunk 25] [--method CVODE|Rosenbrock23]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np


def variants(n: int) -> list[dict]:
    """``n`` seed-rig overrides on a deterministic grid (reproducible sweep)."""
    rng = np.random.default_rng(1000)
    out = []
    for _ in range(n):
        out.append(dict(supply_area=float(20e-6 * rng.uniform(0.7, 1.3)),
                        exhaust_area=float(30e-6 * rng.uniform(0.7, 1.3)),
                        supply_pressure=float(rng.uniform(700e3, 1000e3))))
    return out


METHOD = "CVODE"


def one(overrides: dict, method: str | None = None) -> tuple[float, float]:
    """Full apply of one variant: final chamber pressure [Pa] and 90 % rise time [s]."""
    from layouts import seed_rig

    sc = seed_rig.SCENARIOS["full-apply"]
    net = seed_rig.build(**overrides)
    res = net.simulate(t_end=sc["t_end"], output_step=1e-3, inputs=sc["inputs"], method=method or METHOD)
    p = res["chamber.p"]
    p0, p1 = p[0], p[-1]
    t90 = float(res.time[np.argmax(p >= p0 + 0.9 * (p1 - p0))])
    return float(p1), t90


def chunk(batch: list[dict], method: str | None = None) -> list[tuple[float, float]]:
    return [one(o, method) for o in batch]


def chunk_cpu(job) -> tuple[list[tuple[float, float]], float]:
    """:func:`chunk` of ``(batch, method)`` and the CPU time [s] the worker spent on it."""
    batch, method = job
    c = time.process_time()
    out = chunk(batch, method)
    return out, time.process_time() - c


def _warm(method=None):
    one({}, method)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variants", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--chunk", type=int, default=25)
    ap.add_argument("--method", default="CVODE", choices=["CVODE", "Rosenbrock23"])
    args = ap.parse_args(argv)
    vs = variants(args.variants)
    batches = [vs[i:i + args.chunk] for i in range(0, len(vs), args.chunk)]

    _warm(args.method)
    load0 = os.getloadavg()[0]
    t, c = time.perf_counter(), time.process_time()
    serial = [r for b in batches for r in chunk(b, args.method)]
    t_serial, c_serial = time.perf_counter() - t, time.process_time() - c

    t = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.workers, initializer=_warm, initargs=(args.method,)) as pool:
        # start-up: spawn the workers and let each warm up before timing
        list(pool.map(_warm_probe, range(args.workers)))
        t_start = time.perf_counter() - t
        t = time.perf_counter()
        done = list(pool.map(chunk_cpu, [(b, args.method) for b in batches]))
        t_par = time.perf_counter() - t
    parallel = [r for rs, _ in done for r in rs]
    c_par = sum(c for _, c in done)
    load1 = os.getloadavg()[0]
    same = serial == parallel
    row = {
        "method": args.method,
        "variants": args.variants,
        "workers": args.workers,
        "serial_s": t_serial,
        "parallel_s": t_par,
        "pool_startup_s": t_start,
        "variants_per_s_parallel": args.variants / t_par,
        "ms_per_variant_serial": t_serial / args.variants * 1e3,
        "speedup": t_serial / t_par,
        "efficiency": t_serial / (args.workers * t_par),
        "serial_cpu_s": c_serial,
        "parallel_cpu_s": c_par,
        "cpu_share_serial": c_serial / t_serial,
        "cpu_share_parallel": c_par / (args.workers * t_par),
        "cpu_efficiency": c_serial / c_par,
        "identical_results": same,
        "load_1min_before": load0,
        "load_1min_after": load1,
    }
    print(f"sweep benchmark: {args.variants} seed-rig full applies, {args.workers} workers, "
          f"{platform.machine()}, python {platform.python_version()}")
    for k, v in row.items():
        print(f"  {k:<26}{v:>14.4g}" if not isinstance(v, (bool, str)) else f"  {k:<26}{str(v):>14}")
    print(json.dumps({"benchmark": "sweep", **row}))
    if not same:
        raise SystemExit("serial and parallel sweeps differ")


def _warm_probe(_):
    time.sleep(0.2)  # long enough that every worker takes one probe
    return os.getpid()


if __name__ == "__main__":
    main()
