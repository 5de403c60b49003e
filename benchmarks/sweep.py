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

To tell the parallelization's own cost from other jobs on the machine, each
run also records (Linux, from ``/proc/stat``) ``other_cpu_cores``: the CPU
the rest of the machine used during the parallel phase, in cores (total busy
CPU minus this process and its workers), and ``worker_busy_share``: the
fraction of the parallel wall time the workers spent inside their chunks (the
rest is waiting for work: dispatch and the uneven end of the last chunks).
``--repeat`` runs the serial/parallel pair that many times (default 3) and
reports the median efficiency; every run is printed.

``--study`` runs the same sweep through the public API instead,
``netsim.Study(base=seed_rig.build(), variants=[...]).run()`` with
``executor="serial"`` and with the default ``executor="local"`` (its own
process pool, created and closed inside each ``run()``, so the pool start-up
is part of the timed figure), and reports the efficiency of the local
executor against the serial one, ``T_serial / (workers * T_local)``.

    python benchmarks/sweep.py [--variants 1000] [--workers 2] [--chunk 10] [--repeat 3] [--method CVODE|Rosenbrock23] [--study]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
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


def chunk_cpu(job) -> tuple[list[tuple[float, float]], float, float]:
    """:func:`chunk` of ``(batch, method)``, the CPU time [s] and the wall time [s] the worker spent on it."""
    batch, method = job
    c, t = time.process_time(), time.perf_counter()
    out = chunk(batch, method)
    return out, time.process_time() - c, time.perf_counter() - t


def _machine_busy() -> float | None:
    """CPU seconds all processes of the machine have been busy (``/proc/stat``; None elsewhere)."""
    try:
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    busy = sum(v[:8]) - v[3] - v[4]  # user nice system (idle iowait) irq softirq steal
    return busy / os.sysconf("SC_CLK_TCK")


def _t90(res) -> float:
    """90 % rise time [s] of the chamber pressure (the same reduction as :func:`one`)."""
    p = res["chamber.p"]
    p0, p1 = p[0], p[-1]
    return float(res.time[np.argmax(p >= p0 + 0.9 * (p1 - p0))])


def study_main(args) -> None:
    """The sweep as a ``netsim.Study``: serial executor against the local executor."""
    import netsim
    from layouts import seed_rig
    from netsim import metrics

    sc = seed_rig.SCENARIOS["full-apply"]
    names = {"supply_area": "mod.supply_area", "exhaust_area": "mod.exhaust_area",
             "supply_pressure": "supply.pressure"}
    specs = [{names[k]: v for k, v in o.items()} for o in variants(args.variants)]
    study = netsim.Study(base=seed_rig.build(), variants=specs, t_end=sc["t_end"], inputs=sc["inputs"],
                         output_step=1e-3, method=args.method,
                         metrics={"p_end": metrics.final("chamber.p"), "t90": _t90})
    netsim.Study(base=seed_rig.build(), variants=specs[:1], t_end=sc["t_end"], inputs=sc["inputs"],
                 output_step=1e-3, method=args.method, metrics={"t90": _t90}).run(executor="serial", progress=False)
    runs = []
    for _ in range(args.repeat):
        load0 = os.getloadavg()[0]
        m, t = _machine_busy(), time.perf_counter()
        serial = study.run(executor="serial", progress=False)
        t_serial = time.perf_counter() - t
        m_serial = None if m is None else _machine_busy() - m
        m, t, c = _machine_busy(), time.perf_counter(), time.process_time()
        local = study.run(executor="local", workers=args.workers, progress=False)
        t_local, c_main = time.perf_counter() - t, time.process_time() - c
        m_local = None if m is None else _machine_busy() - m
        ok = bool(local.equals(serial)) and not serial["error"].any()
        runs.append({"serial_s": t_serial, "local_s": t_local, "speedup": t_serial / t_local,
                     "efficiency": t_serial / (args.workers * t_local),
                     "ms_per_variant_serial": t_serial / args.variants * 1e3,
                     "machine_cpu_cores_serial": None if m_serial is None else m_serial / t_serial,
                     "machine_cpu_cores_local": None if m_local is None else m_local / t_local,
                     "main_process_cpu_cores_local": c_main / t_local,
                     "identical_results": ok, "load_1min_before": load0})
    print(f"sweep benchmark through netsim.Study: {args.variants} seed-rig full applies, "
          f"executor='local' with {args.workers} workers vs executor='serial', {platform.machine()}, "
          f"python {platform.python_version()}, {args.repeat} runs")
    print(f"  {'run':<26}" + "".join(f"{i + 1:>10d}" for i in range(len(runs))))
    for k in runs[0]:
        print(f"  {k:<26}" + "".join(f"{str(r[k]):>10}" if isinstance(r[k], bool) or r[k] is None
                                     else f"{r[k]:>10.4g}" for r in runs))
    med = statistics.median(r["efficiency"] for r in runs)
    print(f"  median efficiency {med:.4g}")
    print(json.dumps({"benchmark": "sweep_study", "method": args.method, "variants": args.variants,
                      "workers": args.workers, "efficiency_median": med, "runs": runs}))
    if not all(r["identical_results"] for r in runs):
        raise SystemExit("serial and local studies differ (or a variant failed)")


def _warm(method=None):
    one({}, method)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variants", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--chunk", type=int, default=10)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--method", default="CVODE", choices=["CVODE", "Rosenbrock23", "NDF"])
    ap.add_argument("--study", action="store_true", help="run the sweep through netsim.Study (serial vs local)")
    args = ap.parse_args(argv)
    if args.study:
        return study_main(args)
    vs = variants(args.variants)
    batches = [vs[i:i + args.chunk] for i in range(0, len(vs), args.chunk)]

    _warm(args.method)
    t = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.workers, initializer=_warm, initargs=(args.method,)) as pool:
        # start-up: spawn the workers and let each warm up before timing
        list(pool.map(_warm_probe, range(args.workers)))
        t_start = time.perf_counter() - t
        runs = [_one_run(args, batches, pool) for _ in range(args.repeat)]
    for r in runs:
        r["pool_startup_s"] = t_start
    med = sorted(runs, key=lambda r: r["efficiency"])[(len(runs) - 1) // 2]
    row = {"method": args.method, "variants": args.variants, "workers": args.workers,
           "chunk": args.chunk, "repeat": args.repeat, **{k: v for k, v in med.items()},
           "efficiency_median": statistics.median(r["efficiency"] for r in runs),
           "efficiency_runs": [round(r["efficiency"], 4) for r in runs]}
    print(f"sweep benchmark: {args.variants} seed-rig full applies, {args.workers} workers, "
          f"chunks of {args.chunk}, {platform.machine()}, python {platform.python_version()}, "
          f"{args.repeat} runs")
    keys = ["serial_s", "parallel_s", "speedup", "efficiency", "cpu_share_serial", "cpu_share_parallel",
            "cpu_efficiency", "worker_busy_share", "other_cpu_cores_serial", "other_cpu_cores_parallel", "main_cpu_cores_parallel",
            "load_1min_before", "identical_results"]
    print(f"  {'run':<26}" + "".join(f"{i + 1:>10d}" for i in range(len(runs))))
    for k in keys:
        cells = []
        for r in runs:
            v = r[k]
            cells.append(f"{str(v):>10}" if isinstance(v, bool) or v is None else f"{v:>10.4g}")
        print(f"  {k:<26}" + "".join(cells))
    print(f"  {'pool_startup_s':<26}{t_start:>10.4g}")
    print(f"  median efficiency {row['efficiency_median']:.4g} (run {runs.index(med) + 1}: "
          f"{med['variants_per_s_parallel']:.1f} variants/s parallel, "
          f"{med['ms_per_variant_serial']:.2f} ms per variant serial)")
    print(json.dumps({"benchmark": "sweep", **row, "runs": runs}))
    if not all(r["identical_results"] for r in runs):
        raise SystemExit("serial and parallel sweeps differ")


def _one_run(args, batches, pool) -> dict:
    """One serial sweep and one parallel sweep on the warm ``pool``; their figures."""
    load0 = os.getloadavg()[0]
    m, t, c = _machine_busy(), time.perf_counter(), time.process_time()
    serial = [r for b in batches for r in chunk(b, args.method)]
    t_serial, c_serial = time.perf_counter() - t, time.process_time() - c
    m_serial = None if m is None else _machine_busy() - m

    m, t, c = _machine_busy(), time.perf_counter(), time.process_time()
    done = list(pool.map(chunk_cpu, [(b, args.method) for b in batches]))
    t_par, c_main = time.perf_counter() - t, time.process_time() - c
    m_par = None if m is None else _machine_busy() - m
    parallel = [r for rs, _, _ in done for r in rs]
    c_par = sum(c for _, c, _ in done)
    busy = sum(w for _, _, w in done)
    return {
        "serial_s": t_serial,
        "parallel_s": t_par,
        "variants_per_s_parallel": args.variants / t_par,
        "ms_per_variant_serial": t_serial / args.variants * 1e3,
        "speedup": t_serial / t_par,
        "efficiency": t_serial / (args.workers * t_par),
        "serial_cpu_s": c_serial,
        "parallel_cpu_s": c_par,
        "cpu_share_serial": c_serial / t_serial,
        "cpu_share_parallel": c_par / (args.workers * t_par),
        "cpu_efficiency": c_serial / c_par,
        "worker_busy_share": busy / (args.workers * t_par),
        "other_cpu_cores_serial": None if m_serial is None else (m_serial - c_serial) / t_serial,
        "other_cpu_cores_parallel": None if m_par is None else (m_par - c_par - c_main) / t_par,
        "main_cpu_cores_parallel": c_main / t_par,
        "identical_results": serial == parallel,
        "load_1min_before": load0,
    }


def _warm_probe(_):
    time.sleep(0.2)  # long enough that every worker takes one probe
    return os.getpid()


if __name__ == "__main__":
    main()
