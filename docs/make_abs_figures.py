"""Stops with ABS in the loop: the numbers and figures of docs/tutorials/abs.md
and docs/abs_modulator_comparison.md.

Run from the repository root (each part caches its runs under out/abs/ and
writes docs/abs_results.json; figures go to docs/figures/abs_*.png):

    .venv/bin/python docs/make_abs_figures.py              # everything (about 3 min on 2 cores)
    .venv/bin/python docs/make_abs_figures.py bobtail      # one part: bobtail, trailer, wet, ice, modulators
    .venv/bin/python docs/make_abs_figures.py figures      # figures and table from the cache only

Every run is ``layouts.stopping.run(...)``: full brake application at
t = 0.1 s from 80 km/h (unless said otherwise), ABS controllers at 1 ms,
the run ends when the vehicle speed falls below 0.1 m/s.
"""

from __future__ import annotations

import json
import pickle
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from layouts import stopping  # noqa: E402

CACHE = ROOT / "out" / "abs"
FIG = ROOT / "docs" / "figures"
JSON = ROOT / "docs" / "abs_results.json"

V80 = 80.0 / 3.6
RUNS = {
    # part, kwargs of stopping.run
    "bobtail": {
        "bobtail_dry_abs": dict(surface="dry", abs=True, t_end=8.0),
        "bobtail_dry_no_abs": dict(surface="dry", abs=False, t_end=8.0),
        "bobtail_split_abs": dict(surface="dry", surface_right="ice", abs=True, t_end=20.0),
        "bobtail_split_no_abs": dict(surface="dry", surface_right="ice", abs=False, t_end=20.0),
        "bobtail_ebs_dry_abs": dict(control="ebs", surface="dry", abs=True, t_end=8.0),
    },
    "trailer": {
        "trailer_dry_abs": dict(trailer=True, surface="dry", abs=True, t_end=10.0),
        "trailer_dry_no_abs": dict(trailer=True, surface="dry", abs=False, t_end=10.0),
    },
    "wet": {
        # a loaded combination's brakes do not lock on dry asphalt (mu 1.17 > the sizing mu 0.9)
        "trailer_wet_abs": dict(trailer=True, surface="wet", abs=True, t_end=10.0),
        "trailer_wet_no_abs": dict(trailer=True, surface="wet", abs=False, t_end=10.0),
        "bobtail_wet_abs": dict(surface="wet", abs=True, t_end=10.0),
        "bobtail_wet_no_abs": dict(surface="wet", abs=False, t_end=10.0),
    },
    "ice": {
        # a full 80 km/h stop on ice lasts 45 s: on the two-wheel-end rig, and (since the compiled
        # kernels: about 35 s of wall time) on the whole bobtail
        "rig_ice_abs": dict(rig=True, surface="ice", abs=True, t_end=60.0),
        "rig_ice_no_abs": dict(rig=True, surface="ice", abs=False, t_end=60.0),
        "bobtail_ice_abs": dict(surface="ice", abs=True, t_end=60.0),
        "bobtail_ice_no_abs": dict(surface="ice", abs=False, t_end=60.0),
    },
    "modulators": {
        "bobtail_dry_abs_lag3": dict(surface="dry", abs=True, t_end=8.0, modulator_lag=3e-3),
        "bobtail_dry_abs_lag10": dict(surface="dry", abs=True, t_end=8.0, modulator_lag=10e-3),
        "rig_dry_abs_lag3": dict(rig=True, surface="dry", abs=True, t_end=6.0, modulator_lag=3e-3),
        "rig_dry_abs_lag10": dict(rig=True, surface="dry", abs=True, t_end=6.0, modulator_lag=10e-3),
    },
    "modulators_tuned": {
        # the fast valve with its stepped-build pulse halved (4 ms -> 2 ms): the ABS retuned to the valve
        "bobtail_dry_abs_lag3_pulse2": dict(surface="dry", abs=True, t_end=8.0, modulator_lag=3e-3,
                                            abs_params=dict(build_pulse=2e-3)),
        "rig_dry_abs_lag3_pulse2": dict(rig=True, surface="dry", abs=True, t_end=6.0, modulator_lag=3e-3,
                                        abs_params=dict(build_pulse=2e-3)),
        "rig_ice40_abs_lag3_pulse2": dict(rig=True, surface="ice", speed=40 / 3.6, abs=True, t_end=30.0,
                                          modulator_lag=3e-3, abs_params=dict(build_pulse=2e-3)),
    },
    "modulators_ice": {
        "rig_ice40_abs_lag3": dict(rig=True, surface="ice", speed=40 / 3.6, abs=True, t_end=30.0, modulator_lag=3e-3),
        "rig_ice40_abs_lag10": dict(rig=True, surface="ice", speed=40 / 3.6, abs=True, t_end=30.0, modulator_lag=10e-3),
    },
}


def _keep(rep, net_wheels):
    """The signals the figures need (a run's Result is large)."""
    r = rep.result
    names = ["vehicle.v", "vehicle.s", "vehicle.decel"]
    for w in net_wheels:
        names += [f"{w}.speed", f"{w}.slip"]
    for n in r.names:
        if n.endswith(".p") and "chamber" in n:
            names.append(n)
    return {"time": r.time, **{n: r[n] for n in names}, "commands": getattr(r, "commands", {})}


def run_part(part):
    CACHE.mkdir(parents=True, exist_ok=True)
    for name, kw in RUNS[part].items():
        t = time.perf_counter()
        rep = stopping.run(**kw)
        wall = time.perf_counter() - t
        wheels = [n[: -len(".slip")] for n in rep.result.names if n.endswith(".slip")]
        row = rep.row()
        row.update(wall_time=wall, rhs_calls=rep.result.stats["rhs_calls"], restarts=rep.result.stats["restarts"],
                   samples=rep.result.stats["samples"], kwargs={k: v for k, v in kw.items()})
        with open(CACHE / f"{name}.pkl", "wb") as fh:
            pickle.dump({"row": row, "signals": _keep(rep, wheels)}, fh)
        print(f"{name}: {row['distance']:.2f} m, {row['time']:.2f} s, air {row['air'] * 1e3:.1f} g, "
              f"{row['cycles']} cycles, peak slip {row['peak_slip']:.2f}, lock-ups {row['lockups']} "
              f"(wall {wall:.0f} s)", flush=True)


def load():
    out = {}
    for f in sorted(CACHE.glob("*.pkl")):
        with open(f, "rb") as fh:
            out[f.stem] = pickle.load(fh)
    return out


def plot_stop(d, path, title):
    s = d["signals"]
    t = s["time"]
    wheels = sorted({n.split(".")[0] for n in s if n.endswith(".slip")})
    fig, ax = plt.subplots(4, 1, sharex=True, figsize=(9, 10))
    ax[0].plot(t, s["vehicle.v"] * 3.6, "k", lw=2, label="vehicle")
    for w in wheels:
        ax[0].plot(t, s[f"{w}.speed"] * 3.6, lw=0.8, label=w)
    ax[0].set_ylabel("speed [km/h]")
    for n in sorted(k for k in s if k.endswith(".p")):
        ax[1].plot(t, (s[n] - 101325.0) / 1e3, lw=0.8, label=n)
    ax[1].set_ylabel("chamber [kPa gauge]")
    cmds = s["commands"]
    mods = sorted({n.rsplit(".", 1)[0] for n in cmds})
    for k, m in enumerate(mods):
        if f"{m}.hold" not in cmds:
            continue
        th, vh = cmds[f"{m}.hold"]
        te, ve = cmds[f"{m}.exhaust"]
        grid = t
        h = vh[np.clip(np.searchsorted(th, grid, side="right") - 1, 0, None)]
        e = ve[np.clip(np.searchsorted(te, grid, side="right") - 1, 0, None)]
        cmd = np.where(e > 0.5, -1.0, np.where(h > 0.5, 0.0, 1.0))  # +1 build, 0 hold, -1 exhaust
        ax[2].step(grid, cmd + 3.0 * k, where="post", lw=0.8, label=m)
    ax[2].set_ylabel("command (+1 build, 0 hold,\n-1 exhaust; offset per modulator)")
    for w in wheels:
        ax[3].plot(t, s[f"{w}.slip"], lw=0.8, label=w)
    ax[3].set_ylabel("slip [-]")
    ax[3].set_ylim(-0.05, 1.05)
    ax[3].set_xlabel("time [s]")
    for a in ax:
        a.grid(True, alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize="x-small", loc="upper right", ncol=2)
    r = d["row"]
    fig.suptitle(f"{title}: {r['distance']:.1f} m, {r['time']:.2f} s, air {r['air'] * 1e3:.0f} g, "
                 f"{r['cycles']} modulator cycles")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def figures():
    runs = load()
    titles = {
        "bobtail_dry_abs": "bobtail, dry asphalt, ABS", "bobtail_dry_no_abs": "bobtail, dry asphalt, no ABS",
        "bobtail_split_abs": "bobtail, split friction (left dry, right ice), ABS",
        "bobtail_split_no_abs": "bobtail, split friction, no ABS",
        "bobtail_ebs_dry_abs": "bobtail with EBS axle valves, dry, ABS",
        "trailer_dry_abs": "tractor + loaded trailer, dry, ABS", "trailer_dry_no_abs": "tractor + loaded trailer, dry, no ABS",
        "rig_ice_abs": "two-wheel-end rig, ice, ABS", "rig_ice_no_abs": "two-wheel-end rig, ice, no ABS",
        "bobtail_ice_abs": "bobtail, ice, ABS", "bobtail_ice_no_abs": "bobtail, ice, no ABS",
        "trailer_wet_abs": "tractor + loaded trailer, wet asphalt, ABS",
        "trailer_wet_no_abs": "tractor + loaded trailer, wet asphalt, no ABS",
        "bobtail_wet_abs": "bobtail, wet asphalt, ABS", "bobtail_wet_no_abs": "bobtail, wet asphalt, no ABS",
    }
    FIG.mkdir(parents=True, exist_ok=True)
    for name, title in titles.items():
        if name in runs:
            plot_stop(runs[name], FIG / f"abs_{name}.png", title)
    table = {k: v["row"] for k, v in runs.items()}
    for r in table.values():  # the friction-limited stop, by the current definition
        kw = r["kwargs"]
        r["ideal_distance"] = stopping.ideal_for(kw.get("speed", V80), kw.get("surface", "dry"), kw.get("surface_right"))
    JSON.write_text(json.dumps(table, indent=1, default=float) + "\n")
    print("| run | stopped | distance [m] | time [s] | peak slip | mean slip | lock-ups | air [g] | cycles | ideal [m] | wall [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for k, r in table.items():
        ideal = f"{r['ideal_distance']:.1f}"
        print(f"| `{k}` | {'yes' if r['stopped'] else 'no'} | {r['distance']:.2f} | {r['time']:.2f} | {r['peak_slip']:.2f} | {r['mean_slip']:.3f} | "
              f"{r['lockups']} | {r['air'] * 1e3:.1f} | {r['cycles']} | {ideal} | {r['wall_time']:.0f} |")


if __name__ == "__main__":
    parts = sys.argv[1:] or list(RUNS) + ["figures"]
    for p in parts:
        if p == "figures":
            figures()
        elif p in RUNS:
            run_part(p)
        else:
            raise SystemExit(f"unknown part {p!r}: {', '.join(list(RUNS) + ['figures'])}")
