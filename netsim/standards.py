"""Brake timing checks: FMVSS 121 (49 CFR 571.121) and ECE R13 Annex III.

The checks run the regulation's apply and release tests on any network that
says what it is and how it is braked, through ``network.meta``::

    net.meta = {
        "vehicle": "truck",                  # "truck", "bus", "tractor" or "trailer"
        "brake_control": {"input": "foot_valve.pedal", "applied": 1.0, "released": 0.0},
    }

The measured locations are the components tagged ``"brake_chamber"`` (their
``p`` signal), plus, for FMVSS 121 tractors, components tagged
``"gladhand_test_reservoir"`` (the 50 in^3 test reservoir at the trailer
gladhand). A combination vehicle gives the class of each unit's chambers in
``meta["chamber_vehicle"] = {"trailer_chamber_l1": "trailer", ...}``; the
others take ``vehicle``. Pressures are gauge against 101325 Pa.

Limits (physics.md section 10):

========================  ===================  ===================
FMVSS 121                 apply: 60 psi         release: 5 psi
========================  ===================  ===================
truck, bus, tractor       0.45 s (S5.3.3)      0.55 s (S5.3.4)
tractor test reservoir    0.35 s               0.75 s
trailer                   0.50 s               1.00 s
========================  ===================  ===================

ECE R13 Annex III: with the control applied in 0.2 s, the least favourable
cylinder reaches 75 % of its asymptotic pressure within 0.6 s.

The apply test starts from the network's own initial state (reservoirs at
their initial pressure, 100 psi in the ready-made layouts; chambers released)
with the control moved at t = 0 (a step, "as fast as possible"). The release
test starts from the state at the end of the apply test (``t_max`` after the
control movement, plus ``settle``: a full application, at least the 95 psi of
S5.3.4 when the reservoirs are at 100 psi) and releases the control at once.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .errors import InputError, NetworkError
from .signals import Ramp, Step
from .units import PSI, P_ATM

__all__ = ["Check", "TimingReport", "fmvss121", "ecer13", "VEHICLES"]

VEHICLES = ("truck", "bus", "tractor", "trailer")

_FMVSS = {
    # vehicle: (apply limit, release limit) for brake chambers [s]
    "truck": (0.45, 0.55),
    "bus": (0.45, 0.55),
    "tractor": (0.45, 0.55),
    "trailer": (0.50, 1.00),
}
_FMVSS_GLADHAND = (0.35, 0.75)


@dataclass
class Check:
    """One timing check: the test, the location, the measured time and its limit."""

    standard: str
    test: str
    location: str
    measured: float
    limit: float
    passed: bool
    detail: str = ""


class TimingReport:
    """The result of a timing check: ``report.checks`` (one :class:`Check` per
    location and test), ``report.passed``, ``report.to_dataframe()``,
    ``report.plot(path)``; ``report.results`` holds the simulations."""

    def __init__(self, standard: str, network: str, vehicle: str, checks, results):
        self.standard = standard
        self.network = network
        self.vehicle = vehicle
        self.checks: list[Check] = list(checks)
        self.results = dict(results)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    @property
    def failures(self) -> list[Check]:
        return [c for c in self.checks if not c.passed]

    def to_dataframe(self):
        import pandas as pd

        return pd.DataFrame([asdict(c) for c in self.checks])

    def __str__(self) -> str:
        head = f"{self.standard} on {self.network!r} ({self.vehicle}): {'PASS' if self.passed else 'FAIL'}"
        lines = [head, f"{'test':<10}{'location':<26}{'measured [s]':>13}{'limit [s]':>11}  verdict"]
        for c in self.checks:
            m = "not reached" if math.isnan(c.measured) else f"{c.measured:.3f}"
            lines.append(f"{c.test:<10}{c.location:<26}{m:>13}{c.limit:>11.2f}  "
                         f"{'pass' if c.passed else 'FAIL'}{'  ' + c.detail if c.detail else ''}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"<TimingReport {self.standard} {self.network!r}: {'pass' if self.passed else 'FAIL'}, {len(self.checks)} checks>"

    def plot(self, path=None):
        """Chamber pressures [psig] in each test, with the thresholds and limits."""
        import matplotlib

        if path is not None:
            matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        tests = list(self.results)
        fig, axes = plt.subplots(1, len(tests), figsize=(6 * len(tests), 4), squeeze=False)
        for ax, test in zip(axes[0], tests):
            res, t_ref = self.results[test]
            for c in self.checks:
                if c.test != test:
                    continue
                y = (res[f"{c.location}.p"] - P_ATM) / PSI
                ax.plot(res.time - t_ref, y, label=f"{c.location} ({'pass' if c.passed else 'FAIL'})")
                if not math.isnan(c.measured):
                    ax.plot([c.measured], [np.interp(c.measured + t_ref, res.time, y)], "k.", ms=6)
            for c in self.checks:
                if c.test == test:
                    ax.axvline(c.limit, color="r", ls="--", lw=0.8)
            thresholds = {"apply": 60.0, "release": 5.0} if self.standard == "FMVSS 121" else {}
            if test in thresholds:
                ax.axhline(thresholds[test], color="gray", ls=":", lw=0.8)
            mine = [c for c in self.checks if c.test == test]
            seen = [c.measured for c in mine if not math.isnan(c.measured)]
            ax.set_xlim(0, max([c.limit * 2.0 for c in mine] + [m * 1.2 for m in seen]))
            ax.set_xlabel("time from control movement [s]")
            ax.set_ylabel("pressure [psig]")
            ax.set_title(f"{self.standard}: {test}")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize="small")
        fig.suptitle(f"{self.network}: {'PASS' if self.passed else 'FAIL'}")
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=120)
        return fig


def _setup(network, vehicle):
    meta = network.meta
    vehicle = vehicle or meta.get("vehicle")
    if vehicle not in VEHICLES:
        raise InputError(
            f"network {network.name!r}: vehicle class {vehicle!r} unknown; give vehicle= one of {VEHICLES} "
            f"(or set network.meta['vehicle'])")
    ctrl = meta.get("brake_control")
    if not ctrl or not {"input", "applied", "released"} <= set(ctrl):
        raise NetworkError(
            f"network {network.name!r}: network.meta['brake_control'] must give the brake control "
            f"{{'input': 'component.input', 'applied': value, 'released': value}}")
    if ctrl["input"] not in network.input_names:
        raise NetworkError(f"network {network.name!r}: brake control input {ctrl['input']!r} is not an input "
                           f"(inputs: {', '.join(network.input_names)})")
    chambers = [c.name for c in network.find(tag="brake_chamber")]
    if not chambers:
        raise NetworkError(f"network {network.name!r} has no brake chambers (components tagged 'brake_chamber')")
    return vehicle, ctrl, chambers


def _time_to(res, name, level, direction, t_ref):
    t = res.crossing(name, level, direction)
    return t - t_ref if not math.isnan(t) else float("nan")


def fmvss121(network, vehicle: str | None = None, t_max: float = 1.5, settle: float = 0.0,
             rtol: float = 1e-6) -> TimingReport:
    """FMVSS 121 S5.3.3 (apply) and S5.3.4 (release) timing on a network.

    Parameters
    ----------
    network : netsim.Network
        With ``meta['brake_control']`` and, unless ``vehicle`` is given, ``meta['vehicle']``.
    vehicle : {"truck", "bus", "tractor", "trailer"}, optional
        Overrides the network's vehicle class.
    t_max : float
        Simulated time after the control movement in each test [s]; the
        release test starts from the state at the end of the apply test.
    settle : float
        Extra time the full application is held before the release test [s].
    rtol : float
        Integrator tolerance.

    Returns
    -------
    TimingReport
    """
    vehicle, ctrl, chambers = _setup(network, vehicle)
    inp, on, off = ctrl["input"], float(ctrl["applied"]), float(ctrl["released"])
    # a combination declares the class of each unit's chambers: meta["chamber_vehicle"] = {name: class}
    per_chamber = network.meta.get("chamber_vehicle", {})
    for name, cls in per_chamber.items():
        if cls not in _FMVSS:
            raise InputError(f"network {network.name!r}: meta['chamber_vehicle'][{name!r}] = {cls!r} is not one of {VEHICLES}")
    locations = [(c, *_FMVSS[per_chamber.get(c, vehicle)]) for c in chambers]
    if vehicle == "tractor":
        locations += [(c.name, *_FMVSS_GLADHAND) for c in network.find(tag="gladhand_test_reservoir")]
    t_max = float(t_max)
    res_a = network.simulate(t_end=t_max, output_step=1e-3, inputs={inp: Step(0.0, off, on)}, rtol=rtol)
    start = res_a.states[-1]
    if settle > 0:
        start = network.simulate(t_end=settle, output_step=settle / 10, inputs={inp: on}, rtol=rtol,
                                 initial=start).states[-1]
    res_r = network.simulate(t_end=t_max, output_step=1e-3, inputs={inp: Step(0.0, on, off)},
                             initial=start, rtol=rtol)
    checks = []
    p60, p5 = P_ATM + 60.0 * PSI, P_ATM + 5.0 * PSI
    for loc, la, lr in locations:
        t = _time_to(res_a, f"{loc}.p", p60, "rising", 0.0)
        checks.append(Check("FMVSS 121", "apply", loc, t, la, bool(t <= la),
                            "" if not math.isnan(t) else f"60 psi not reached in {t_max:g} s"))
    for loc, la, lr in locations:
        p_start = res_r[f"{loc}.p"][0]
        t = _time_to(res_r, f"{loc}.p", p5, "falling", 0.0)
        detail = f"from {(p_start - P_ATM) / PSI:.1f} psi"
        if p_start < P_ATM + 95.0 * PSI:
            detail += " (below the 95 psi of S5.3.4)"
        checks.append(Check("FMVSS 121", "release", loc, t, lr, bool(t <= lr), detail))
    return TimingReport("FMVSS 121", network.name, vehicle, checks,
                        {"apply": (res_a, 0.0), "release": (res_r, 0.0)})


def ecer13(network, vehicle: str | None = None, t_max: float = 3.0, ramp: float = 0.2,
           rtol: float = 1e-6) -> TimingReport:
    """ECE R13 Annex III response time of a motor vehicle.

    The control is moved from released to applied in ``ramp`` = 0.2 s (a step
    for a discrete control); each chamber's asymptotic pressure is its pressure
    at ``t_max``; the check is the time to 75 % of it, limit 0.6 s, for the
    least favourable chamber (every chamber is reported).

    Parameters
    ----------
    network : netsim.Network
    vehicle : {"truck", "bus", "tractor"}, optional
        Trailers are tested under Annex VI, not implemented here.
    t_max : float
        Simulated time [s]; the chambers must have settled by then.
    ramp : float
        Control application time [s].
    rtol : float
        Integrator tolerance.

    Returns
    -------
    TimingReport
    """
    vehicle, ctrl, chambers = _setup(network, vehicle)
    if vehicle == "trailer":
        raise InputError("ecer13: trailers are tested under ECE R13 Annex VI, which netsim does not implement")
    inp, on, off = ctrl["input"], float(ctrl["applied"]), float(ctrl["released"])
    spec = network.assemble().input_specs[network.assemble().input_index[inp]]
    sig = Step(0.0, off, on) if spec.values is not None else Ramp(0.0, ramp, off, on)
    res = network.simulate(t_end=float(t_max), output_step=1e-3, inputs={inp: sig}, rtol=rtol)
    checks = []
    for c in chambers:
        p = res[f"{c}.p"]
        p_inf = p[-1]
        tail = p[res.time >= res.time[-1] - 0.1]
        detail = f"asymptotic {(p_inf - P_ATM) / PSI:.1f} psi"
        if np.ptp(tail) > 1e-3 * max(p_inf - P_ATM, 1.0):
            detail += " (not settled at t_max)"
        level = P_ATM + 0.75 * (p_inf - P_ATM)
        t = _time_to(res, f"{c}.p", level, "rising", 0.0)
        checks.append(Check("ECE R13", "apply", c, t, 0.6, bool(t <= 0.6), detail))
    worst = max(checks, key=lambda k: -1 if math.isnan(k.measured) else k.measured)
    worst.detail += " (least favourable)"
    return TimingReport("ECE R13", network.name, vehicle, checks, {"apply": (res, 0.0)})
