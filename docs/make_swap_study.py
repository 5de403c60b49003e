"""The tutorial docs/tutorials/swap_study.md: swap the bobtail's rear relay valve and compare timing.

Run from the repository root: ``.venv/bin/python docs/make_swap_study.py``. It
prints the table (markdown) used in the tutorial and writes
``docs/figures/swap_study_timing.png``, ``docs/figures/swap_study_traces.png``
and ``docs/figures/swap_study.csv``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import netsim
from components import RelayValve
from layouts import bobtail
from netsim import metrics
from netsim.units import PSI, psig

FIG = Path(__file__).resolve().parent / "figures"


def relay_variants() -> dict:
    """Four rear relay valves (every value not set is the R-12 class default of RelayValve)."""
    stock = dict(viscous=1500.0)   # as in layouts/bobtail.py
    return {
        "R-12 (stock)": {},
        "R-12, 8 psi crack": {"relay": RelayValve("relay", crack_pressure=8.0 * PSI, **stock)},
        "high capacity": {"relay": RelayValve(
            "relay", inlet_seat_diameter=28e-3, inlet_port_area=285e-6,   # 19 mm bore, 3/4 in NPT supply (assumed)
            exhaust_seat_diameter=24e-3, exhaust_port_area=250e-6, **stock)},
        "light damping": {"relay": RelayValve("relay", viscous=500.0)},   # the component's default damping
        "undersized ports": {"relay": RelayValve(
            "relay", inlet_port_area=50e-6, exhaust_port_area=50e-6, **stock)},   # 8 mm bores (assumed)
    }


def build_study() -> netsim.Study:
    net = bobtail.build()
    scenario = bobtail.SCENARIOS["release"]   # full pedal at 0.05 s, released at 1.0 s, 2 s
    return netsim.Study(
        base=net, variants=relay_variants(), t_end=scenario["t_end"], inputs=scenario["inputs"],
        metrics={
            "t60_rear [s]": metrics.time_to("chamber_rl.p", psig(60.0), start=0.05),
            "t60_front [s]": metrics.time_to("chamber_fl.p", psig(60.0), start=0.05),
            "release_rear [s]": metrics.release_time("chamber_rl.p", psig(5.0), start=1.0),
            "peak_rear [psig]": lambda r: (max(r["chamber_rl.p"]) - 101325.0) / PSI,   # a plain callable
            "overshoot_rear [-]": metrics.overshoot("chamber_rl.p", until=0.95),
            "force_rear [N]": metrics.push_rod_force("chamber_rl", at=0.95),
            "air [g]": lambda r: 1e3 * metrics.air_consumed(["wet_tank", "primary_tank", "secondary_tank"])(r),
            "FMVSS 121": metrics.timing("fmvss121"),
            "fmvss_apply_rear [s]": metrics.timing("fmvss121", test="apply", location="chamber_rl"),
        })


def markdown(df) -> str:
    cols = [c for c in df.columns if c != "relay"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, row in df.iterrows():
        cells = []
        for c in cols:
            v = row[c]
            if isinstance(v, bool) or c == "FMVSS 121":
                cells.append("pass" if v else "FAIL")
            elif isinstance(v, float):
                cells.append(f"{v:.4f}" if abs(v) < 1 else f"{v:.1f}" if abs(v) < 100 else f"{v:.0f}")
            else:
                cells.append(str(v) if v != "" else "-")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> int:
    study = build_study()
    t0 = time.perf_counter()
    df = study.run()   # local process pool over all cores
    wall = time.perf_counter() - t0
    print(markdown(df))
    print(f"\n{len(df)} variants in {wall:.1f} s on {df.attrs['executor']} executor")
    df.to_csv(FIG / "swap_study.csv", index=False)
    study.plot("t60_rear [s]", "variant", path=FIG / "swap_study_timing.png",
               title="bobtail: rear chamber time to 60 psi by relay valve")
    study.plot_traces(["chamber_rl.p"], path=FIG / "swap_study_traces.png",
                      title="bobtail, release scenario: rear left chamber pressure by relay valve")
    print(json.dumps({"variants": len(df), "wall_time_s": round(wall, 2),
                      "t60_rear_s": dict(zip(df["variant"], df["t60_rear [s]"].round(4)))}))
    return 0


if __name__ == "__main__":   # the guard matters: process pools and dask start fresh interpreters
    sys.exit(main())
