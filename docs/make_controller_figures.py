"""The figure of docs/tutorials/controller_design.md and the numbers it quotes.

Run from the repository root (about 1 min on 2 cores):

    .venv/bin/python docs/make_controller_figures.py

Writes docs/figures/controller_design.png: (top) the PWM pressure loop's
300 -> 400 kPa g demand step on the reduced and the full bobtail's front-left
wheel end, with the linear design's step; (middle, bottom) front-left slip
and chamber pressure of the 40 km/h snow stop with the PWM slip controller
and the ThresholdABS, on the reduced and the full model. Prints the design
figures and the stops' metrics (the same computations as the page).
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import control as ct  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.optimize import brentq  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from layouts import stopping  # noqa: E402

FIG = ROOT / "docs" / "figures" / "controller_design.png"
P_ATM = 101325.0
T_PWM = 10e-3


def design():
    """Supply pressures, design rates [Pa/s] and the pressure-loop gain K [1/s] (page sections 1-3)."""
    red = stopping.build(reduced=True)
    app = red.simulate(1.0, inputs={"foot_valve.pedal": 1.0}, method="NDF")
    p_supply = {"fl": app.final("front_delivery.p"), "rl": app.final("rear_delivery.p")}
    rates = {}
    for end, p in p_supply.items():
        m = stopping.mode_plants(stopping.wheel_end(red, end, p), P_ATM + 300e3)
        rates[end] = (m["build"].rate, -m["exhaust"].rate)
    lag = red["mod_fl"].params.lag

    def loop(k):
        num, den = ct.pade(T_PWM / 2, 3)
        return ct.tf([k], [lag, 1.0, 0.0]) * ct.tf(num, den)

    K = brentq(lambda k: ct.margin(loop(k))[1] - 60.0, 5.0, 200.0)
    gm, pm, _, wc = ct.margin(loop(K))
    print(f"supply {({k: round((v - P_ATM) / 1e3, 1) for k, v in p_supply.items()})} kPa g; rates "
          f"{({k: (round(v[0] / 1e6, 2), round(v[1] / 1e6, 2)) for k, v in rates.items()})} MPa/s")
    print(f"K = {K:.1f} 1/s, crossover {wc:.1f} rad/s, PM {pm:.1f} deg, GM {20 * np.log10(gm):.1f} dB")
    return red, p_supply, rates, K, ct.feedback(loop(K), 1)


def main():
    red, p_supply, rates, K, closed = design()
    full = stopping.build()
    lo, hi = P_ATM + 300e3, P_ATM + 400e3
    steps = {}
    for label, net in (("reduced", red), ("full", full)):
        we = stopping.wheel_end(net, "fl", p_supply["fl"])
        c = stopping.PWMSlipABS("mod", "chamber", *rates["fl"], K, demand=lambda t: lo if t < 0.5 else hi)
        steps[label] = we.simulate(0.9, output_step=1e-3, controllers=[c])

    def pwm(net, period, **_):
        return stopping.pwm_controllers(net, period=period, rates={"front": rates["fl"], "rear": rates["rl"]},
                                        gain=K)

    stops = {}
    for model in ("reduced", "full"):
        for ctrl, make in (("threshold", None), ("PWM-slip", pwm)):
            rep = stopping.run(surface="snow", speed=40 / 3.6, reduced=(model == "reduced"), make_abs=make)
            stops[(model, ctrl)] = rep
            print(f"snow 40 km/h {model:<8}{ctrl:<10} {rep.distance:7.2f} m {rep.time:6.2f} s peak slip "
                  f"{rep.peak_slip:.3f} mean {rep.mean_slip:.3f} air {1e3 * rep.air:6.1f} g {rep.cycles} cycles")

    fig, ax = plt.subplots(3, 1, figsize=(8, 9.5))
    t_lin, y_lin = ct.step_response(closed, T=np.linspace(0, 0.4, 2001))
    for label, r in steps.items():
        ax[0].plot(1e3 * (r.time - 0.5), (r["chamber.p"] - P_ATM) / 1e3, label=f"{label} wheel end (PWM)")
    p0 = (np.interp(0.5, steps["reduced"].time, steps["reduced"]["chamber.p"]) - P_ATM) / 1e3
    ax[0].plot(1e3 * t_lin, p0 + y_lin * ((hi - P_ATM) / 1e3 - p0), "k--",
               label="linear design (K = %.1f 1/s, PM 60 deg)" % K)
    ax[0].axhline((hi - P_ATM) / 1e3, color="0.6", lw=0.8)
    ax[0].set(xlim=(-50, 300), ylim=(280, 420), xlabel="time after the demand step [ms]", ylabel="chamber_fl pressure [kPa g]",
              title="PWM pressure loop: demand 300 -> 400 kPa g")
    ax[0].legend(fontsize=8)
    styles = {("reduced", "threshold"): ("C0", ":"), ("full", "threshold"): ("C1", ":"),
              ("reduced", "PWM-slip"): ("C0", "-"), ("full", "PWM-slip"): ("C1", "-")}
    for key, rep in stops.items():
        col, ls = styles[key]
        r = rep.result
        ax[1].plot(r.time, r["wheel_fl.slip"], color=col, ls=ls, lw=1, label=f"{key[0]}, {key[1]}")
        ax[2].plot(r.time, (r["chamber_fl.p"] - P_ATM) / 1e3, color=col, ls=ls, lw=1, label=f"{key[0]}, {key[1]}")
    ax[1].axhline(0.12, color="0.6", lw=0.8)
    ax[1].set(ylim=(0, 0.8), ylabel="wheel_fl slip [-]",
              title="snow, 40 km/h, full brake at 0.1 s (ABS hands back to the driver below 1.5 m/s)")
    ax[2].set(xlabel="time [s]", ylabel="chamber_fl pressure [kPa g]")
    ax[1].legend(fontsize=8, ncol=2)
    fig.tight_layout()
    FIG.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIG, dpi=110)
    print("wrote", FIG.relative_to(ROOT))


if __name__ == "__main__":
    main()
