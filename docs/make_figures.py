"""Figures and measured numbers of docs/layouts/seed_rig.md and docs/physics.md.

Run from the repository root:

    .venv/bin/python docs/make_figures.py

It runs ``layouts.seed_rig.run(name)`` for the four scenarios, saves
``docs/figures/seed_rig_<name>.png`` (chamber pressure [kPa] with a psig scale,
push-rod stroke [mm], modulator command) and ``docs/figures/flow_function.png``,
and prints the numbers quoted in the pages.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from layouts import seed_rig  # noqa: E402
from netsim.gas import R_CRIT, flow_function, jobson_contraction  # noqa: E402
from netsim.units import INCH, PSI  # noqa: E402

FIG = Path(__file__).resolve().parent / "figures"
P_ATM = seed_rig.P_EXHAUST  # the rig's atmosphere, 101 kPa
X_CONTACT = 0.5 * INCH      # BrakeChamber.type30: shoes touch the drum at 0.5 in


def psig_abs(v):
    """Gauge psi -> absolute Pa, relative to the rig's 101 kPa atmosphere."""
    return v * PSI + P_ATM


def kpa_to_psig(p_kpa):
    return (p_kpa * 1e3 - P_ATM) / PSI


def psig_to_kpa(v):
    return psig_abs(v) / 1e3


def plot(name, res, marks=()):
    t = res.time
    fig, (ax_p, ax_x, ax_u) = plt.subplots(3, 1, sharex=True, figsize=(7.5, 6.4),
                                           gridspec_kw=dict(height_ratios=[3, 2, 1]))
    ax_p.plot(t, res["chamber.p"] / 1e3, color="C0", lw=1.6, label="chamber pressure")
    ax_p.axhline(seed_rig.P_SUPPLY / 1e3, color="0.5", ls=":", lw=1)
    ax_p.axhline(P_ATM / 1e3, color="0.5", ls=":", lw=1)
    for level, text in marks:
        ax_p.axhline(level / 1e3, color="C3", ls="--", lw=0.8)
        ax_p.annotate(text, (t[-1], level / 1e3), ha="right", va="bottom", fontsize=8, color="C3")
    ax_p.set_ylabel("pressure [kPa abs]")
    sec = ax_p.secondary_yaxis("right", functions=(kpa_to_psig, psig_to_kpa))
    sec.set_ylabel("[psig]")
    ax_p.grid(alpha=0.3)
    ax_p.set_title(f"seed rig: {name} - {seed_rig.SCENARIOS[name]['description']}", fontsize=9)
    ax_x.plot(t, res["chamber.x"] * 1e3, color="C1", lw=1.6)
    ax_x.axhline(X_CONTACT * 1e3, color="0.5", ls=":", lw=1)
    ax_x.annotate("shoe contact 12.7 mm", (t[-1], X_CONTACT * 1e3), ha="right", va="bottom", fontsize=8, color="0.4")
    ax_x.set_ylabel("push-rod stroke [mm]")
    ax_x.grid(alpha=0.3)
    ax_u.step(t, res["mod.command"], where="post", color="C2", lw=1.2)
    ax_u.set_yticks([-1, 0, 1], ["exhaust", "hold", "build"])
    ax_u.set_ylim(-1.4, 1.4)
    ax_u.set_xlabel("time [s]")
    ax_u.grid(alpha=0.3)
    fig.tight_layout()
    path = FIG / f"seed_rig_{name}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def full_apply(res):
    p, x = res["chamber.p"], res["chamber.x"]
    free = (x > 2e-3) & (x < X_CONTACT)
    t60 = res.crossing("chamber.p", psig_abs(60))
    rise = P_ATM + 0.9 * (seed_rig.P_SUPPLY - P_ATM)
    fine = seed_rig.build().simulate(t_end=0.01, output_step=1e-5)  # push-out at 10 us resolution
    t_out = fine.crossing("chamber.x", 0.0)
    q = seed_rig.build()["chamber"].params
    print(f"  piston leaves its stop (x > 0):        t = {t_out * 1e3:.2f} ms, p = {fine.at('chamber.p', t_out) / 1e3:.1f} kPa "
          f"(static {(P_ATM + (q.spring_preload + q.coulomb) / q.area) / 1e3:.1f} kPa; the stop only pushes)")
    print(f"  free-stroke plateau (2 mm < x < 12.7): p = {p[free].min() / 1e3:.0f}-{p[free].max() / 1e3:.0f} kPa abs "
          f"({kpa_to_psig(p[free].min() / 1e3):.1f}-{kpa_to_psig(p[free].max() / 1e3):.1f} psig), "
          f"v up to {res['chamber.v'][free].max():.2f} m/s")
    print(f"  shoes touch the drum (x = 12.7 mm):    t = {res.crossing('chamber.x', X_CONTACT) * 1e3:.1f} ms")
    print(f"  time to 60 psig:                       {t60 * 1e3:.1f} ms  (FMVSS 121 S5.3.3 limit 450 ms)")
    print(f"  time to 90 % of the rise (866 kPa):    {res.crossing('chamber.p', rise) * 1e3:.1f} ms")
    print(f"  final: p = {res.final('chamber.p') / 1e3:.1f} kPa, x = {res.final('chamber.x') * 1e3:.2f} mm, "
          f"force = {res.final('chamber.force'):.0f} N ({res.final('chamber.force') / 4.4482216:.0f} lbf), "
          f"T = {res.final('chamber.T'):.0f} K")
    print(f"  peak build flow: {res['mod.mdot_supply'].max() * 1e3:.2f} g/s (choked while p < "
          f"{seed_rig.P_SUPPLY * R_CRIT / 1e3:.0f} kPa)")
    return [(psig_abs(60), "60 psig")]


def pulsed_build(res):
    steps = [res.at("chamber.p", 0.05 * k + 0.049) for k in range(20)]
    print("  hold pressure before each next pulse [kPa]: " + ", ".join(f"{s / 1e3:.0f}" for s in steps))
    inc = np.diff([P_ATM] + steps) / 1e3
    print("  increment per pulse [kPa]: " + ", ".join(f"{d:.0f}" for d in inc))
    k60 = next(k for k, s in enumerate(steps) if s >= psig_abs(60))
    print(f"  60 psig first held after pulse {k60 + 1} (t = {res.crossing('chamber.p', psig_abs(60)) * 1e3:.0f} ms)")
    late = (res.time >= 0.92) & (res.time <= 0.949)
    print(f"  drift during a late hold (0.92-0.949 s): {np.ptp(res['chamber.p'][late]):.2f} Pa")
    first = (res.time >= 0.010) & (res.time <= 0.049)
    print(f"  first hold: p falls {res.at('chamber.p', 0.010) / 1e3:.0f} -> {res.at('chamber.p', 0.049) / 1e3:.0f} kPa "
          f"while the rod coasts {res.at('chamber.x', 0.010) * 1e3:.1f} -> {res.at('chamber.x', 0.049) * 1e3:.1f} mm"
          f" (min {res['chamber.p'][first].min() / 1e3:.0f} kPa)")
    print(f"  final (1 s): {res.final('chamber.p') / 1e3:.0f} kPa")
    return [(psig_abs(60), "60 psig")]


def full_exhaust(res):
    t5 = res.crossing("chamber.p", psig_abs(5), "falling")
    tc = res.crossing("chamber.p", P_ATM / R_CRIT, "falling")
    print(f"  choked (p > P_atm / r_c = {P_ATM / R_CRIT / 1e3:.0f} kPa) until t = {tc * 1e3:.0f} ms; "
          f"exhaust flow {res['mod.mdot_exhaust'][0] * 1e3:.1f} g/s at 517 kPa")
    print(f"  time to 5 psig:                        {t5 * 1e3:.1f} ms  (FMVSS 121 S5.3.4 limit 550 ms), "
          f"rod still at {res.at('chamber.x', t5) * 1e3:.1f} mm")
    print(f"  shoes leave the drum (x = 12.7 mm):    t = {res.crossing('chamber.x', X_CONTACT, 'falling') * 1e3:.0f} ms")
    ret = (res.time > 0.24) & (res.time < 0.31)
    print(f"  return-stroke plateau: p = {res['chamber.p'][ret].min() / 1e3:.1f}-{res['chamber.p'][ret].max() / 1e3:.1f} kPa, "
          f"v = {res['chamber.v'][ret].min():.3f} m/s")
    print(f"  rod back on its stop (x < 0.1 mm):     t = {res.crossing('chamber.x', 1e-4, 'falling') * 1e3:.0f} ms")
    print(f"  time to 1 kPa above atmosphere:        {res.crossing('chamber.p', P_ATM + 1e3, 'falling') * 1e3:.0f} ms")
    print(f"  final T = {res.final('chamber.T'):.0f} K (isentropic expansion from 517 kPa, 298 K)")
    return [(psig_abs(5), "5 psig"), (P_ATM / R_CRIT, "choked / subsonic")]


def exhaust_build(res):
    sw = [0.15 * k for k in range(1, 6)] + [0.9]
    print("  pressure at the end of each 150 ms phase [kPa]: "
          + ", ".join(f"{res.at('chamber.p', t - 1e-3) / 1e3:.0f} ({'exh' if k % 2 == 0 else 'build'})"
                      for k, t in enumerate(sw)))
    print(f"  stroke range: {res['chamber.x'].min() * 1e3:.1f}-{res['chamber.x'].max() * 1e3:.1f} mm")
    return []


def thermal_table():
    print("\nthermal model comparison (seed rig, thermal=...):")
    print(f"  {'model':<11}{'t60 apply [ms]':>16}{'T end apply [K]':>17}{'t5 exhaust [ms]':>17}{'T end exh [K]':>15}")
    for mode in ("isentropic", "adiabatic", "isothermal"):
        a = seed_rig.run("full-apply", thermal=mode)
        e = seed_rig.run("full-exhaust", thermal=mode)
        print(f"  {mode:<11}{a.crossing('chamber.p', psig_abs(60)) * 1e3:>16.1f}{a.final('chamber.T'):>17.0f}"
              f"{e.crossing('chamber.p', psig_abs(5), 'falling') * 1e3:>17.1f}{e.final('chamber.T'):>15.0f}")


def flow_figure():
    r = np.linspace(0.0, 1.0, 2001)
    rz = np.linspace(0.99, 1.0, 2001)
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(11, 3.4))
    a.plot(r, flow_function(r), label="isentropic f(r)")
    a.plot(r, flow_function(r, 0.999), "--", label="with laminar branch, b_lam = 0.999")
    a.axvline(R_CRIT, color="0.5", ls=":")
    a.set_xlabel("r = P_d / P_u")
    a.set_ylabel("f(r)")
    a.legend(fontsize=7)
    a.grid(alpha=0.3)
    b.plot(rz, flow_function(rz), label="isentropic")
    b.plot(rz, flow_function(rz, 0.999), "--", label="laminar branch")
    b.axvline(0.999, color="0.5", ls=":")
    b.set_xlabel("r (zoom near 1)")
    b.legend(fontsize=7)
    b.grid(alpha=0.3)
    c.plot(r, jobson_contraction(r, 0.611))
    c.axvline(R_CRIT, color="0.5", ls=":")
    c.set_xlabel("r")
    c.set_ylabel("Cc (Jobson, Ci = 0.611)")
    c.grid(alpha=0.3)
    fig.tight_layout()
    path = FIG / "flow_function.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main():
    FIG.mkdir(exist_ok=True)
    measures = {"full-apply": full_apply, "pulsed-build": pulsed_build,
                "full-exhaust": full_exhaust, "exhaust-build": exhaust_build}
    for name in seed_rig.SCENARIOS:
        res = seed_rig.run(name)
        print(f"{name}: {len(res.time)} samples, {res.stats['segments']} segment(s), "
              f"{res.stats['nfev']} rhs calls, {res.stats['wall_time'] * 1e3:.0f} ms")
        marks = measures[name](res)
        print(f"  wrote {plot(name, res, marks).relative_to(FIG.parent.parent)}")
    thermal_table()
    print(f"wrote {flow_figure().relative_to(FIG.parent.parent)}")


if __name__ == "__main__":
    main()
