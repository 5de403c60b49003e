"""Work-precision figures of docs/tutorials/integrators.md: error against
wall time of each integrator on two networks.

- the bobtail's 1 s full application (108 states, compiled kernels): error =
  the largest chamber-pressure difference [kPa] from a CVODE run at
  rtol = atol = 1e-10, over all four chambers and every 1 ms sample;
- the seed rig's ABS cycling (3 states, build/hold/exhaust every 20 ms for
  2 s, 100 restarts): error against the same kind of reference.

Run from the repository root:

    .venv/bin/python docs/make_integrator_figures.py

Writes ``docs/figures/integrators_work_precision.png`` and prints the table
the page quotes (wall time = best of 3, on this project's 2-core machine).
Runtime: about a minute.
"""

from __future__ import annotations

import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from layouts import bobtail, seed_rig  # noqa: E402
from netsim.signals import Schedule  # noqa: E402

OUT = Path(__file__).resolve().parent / "figures"
METHODS = ("CVODE", "NDF", "Rosenbrock23")
RTOLS = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7)
STYLE = {"CVODE": ("C0", "o"), "NDF": ("C1", "s"), "Rosenbrock23": ("C2", "^")}


def _cases():
    sc = bobtail.SCENARIOS["full-application"]
    cmd = Schedule([(i * 0.02, (1.0, 0.0, -1.0)[i % 3]) for i in range(100)])
    return (
        ("bobtail, 1 s full application (108 states)", bobtail.build(), 1.0, sc["inputs"],
         [f"chamber_{w}.p" for w in bobtail.WHEEL_ENDS]),
        ("seed rig, 2 s of ABS cycling (100 restarts)", seed_rig.build(), 2.0, {"mod.command": cmd}, ["chamber.p"]),
    )


def _run(net, t_end, inputs, method, rtol, repeat=3):
    net.simulate(t_end=min(t_end, 0.05), inputs=inputs, method=method, rtol=rtol, atol=rtol)  # warm-up
    best, res = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        res = net.simulate(t_end=t_end, inputs=inputs, method=method, rtol=rtol, atol=rtol)
        best = min(best, time.perf_counter() - t)
    return best, res


def main():
    OUT.mkdir(exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    rows = []
    for ax, (title, net, t_end, inputs, signals) in zip(axes, _cases()):
        ref = net.simulate(t_end=t_end, inputs=inputs, rtol=1e-10, atol=1e-10)
        for method in METHODS:
            pts = []
            for rtol in RTOLS:
                wall, res = _run(net, t_end, inputs, method, rtol)
                err = max(float(np.max(np.abs(res[s] - ref[s]))) for s in signals) / 1e3
                pts.append((wall / t_end, err))
                rows.append((title.split(",")[0], method, rtol, wall / t_end, t_end / wall, err,
                             int(res.stats["rhs_calls"])))
            col, mk = STYLE[method]
            w, e = zip(*pts)
            ax.loglog(w, e, marker=mk, color=col, label=method)
            for (wi, ei), r in zip(pts, RTOLS):
                ax.annotate(f"{r:.0e}", (wi, ei), textcoords="offset points", xytext=(4, 3), fontsize=7,
                            color=col)
        ax.axvline(1.0, color="0.6", lw=0.8, ls="--")
        ax.text(1.0, ax.get_ylim()[0], " real time", rotation=90, va="bottom", fontsize=7, color="0.4")
        ax.set_xlabel("wall time per simulated second [s]")
        ax.set_ylabel("largest chamber-pressure error [kPa]")
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Work-precision: error vs cost, labels = rtol (= atol, relative to each state's scale)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(OUT / "integrators_work_precision.png", dpi=130)
    print(f"{'case':<10}{'method':<14}{'rtol':>8}{'wall/sim s':>12}{'x real time':>12}{'error kPa':>12}"
          f"{'rhs calls':>11}")
    for case, method, rtol, w, rt, err, nf in rows:
        print(f"{case:<10}{method:<14}{rtol:>8.0e}{w:>12.4f}{rt:>12.1f}{err:>12.4g}{nf:>11}")


if __name__ == "__main__":
    main()
