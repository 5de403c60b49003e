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

The apply test (S5.3.3) starts from the network's own initial state
(reservoirs at their initial pressure, 100 psi in the ready-made layouts;
chambers released) with the control moved at t = 0 (a step, "as fast as
possible").

The release test (S5.3.4) starts "from an initial brake chamber air pressure
of 95 psi". It starts from a settled application, every chamber at 95 psi
(within 0.5 psi), reached physically and recorded in ``report.release_start``:

- the service reservoirs (the components named in
  ``meta["service_reservoirs"]``; without it every ``Supply`` and every
  untagged ``Reservoir``) are *held* (replaced by supplies of fixed pressure,
  as a compressor and governor or a test rig's regulator hold them) and the
  control is applied from the released state until the chambers settle;
- each held reservoir's pressure is found (a least-squares Newton iteration on
  the settled chamber pressures, one application per evaluation, a 1 psi
  difference for the sensitivities) so that the chambers settle at 95 psi;
  a reservoir that feeds no chamber stays at ``supply_pressure`` (100 psi);
- the release then runs on the held network from that settled state.

Why this procedure: when the release started from the end of the apply run,
the chambers held 88-92 psi because the finite tanks had given up air to
them. Held at 100 psi, the chambers settle above 95 psi, each below its
circuit's reservoir by its valves' differentials (bobtail: 99.3 psi front,
quick release valve; 96.7 psi rear, relay valve crack), so one 1-D root find
on a common supply pressure, or a partial application of the one control,
cannot put both axles at 95 psi; one pressure per circuit can (bobtail:
primary 98.2, secondary 95.7 psig), and the start is a true equilibrium of
the network (setting the chamber pressures alone to 95 psi leaves the hoses
and valves at the applied pressure, which refilled the bobtail's front
chambers to 97 psi within 20 ms). The price is that a circuit's reservoir
sits up to 5 psi below S5.3.4's 100 psi, which the report prints. Where two
chambers on one circuit settle apart (the tractor-trailer's rear and trailer
chambers, both on the primary circuit), the least-squares solution shares
the difference. A network whose chambers cannot all be brought within 0.5 psi
of 95 psi with reservoirs held at up to 150 psi (the reservoir safety valve's
setting) raises a ``NetworkError`` naming the chambers and their pressures:
never a silent lower start.

The release control movement is at t = 0 of the release run.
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
_P_RELEASE_START = 95.0  # S5.3.4: initial brake chamber pressure [psig]
_P_SERVICE = 100.0       # S5.3.3/S5.3.4: service reservoir pressure [psig]
_SETTLE_TOL = 0.01       # a chamber has settled when it moves less than this over the last 0.1 s [psi]
_SETTLE_MAX = 10.0       # longest hold of the application before the release [s]
_START_TOL = 0.5         # every chamber within this of 95 psig at the release start [psi]
_ROOT_TOL = 0.05         # the reservoir pressures' root find stops within this [psi]
_ROOT_ITER = 6           # ... or after this many steps
_ROOT_STEP = 10.0        # largest change of a reservoir pressure per step [psi]
_P_SUPPLY_MAX = 150.0    # highest held reservoir pressure [psig]: the reservoir safety valve's setting


def _moving(res, names):
    """The signals among ``names`` that moved more than _SETTLE_TOL psi in the last 0.1 s of ``res``."""
    tail = res.time >= res.time[-1] - 0.1
    return [n for n in names if np.ptp(res[n][tail]) > _SETTLE_TOL * PSI]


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
    ``report.plot(path)``; ``report.results`` holds the simulations.

    For FMVSS 121, ``report.release_start`` says how the release test's start
    state was reached (None for ECE R13): a dict with ``"service_reservoirs"``
    (their names), ``"supply_pressure"`` (``{reservoir: psig}``, the pressure
    each was held at), ``"settled_at_100"`` (``{chamber: psig}``, where the
    chambers settle with every reservoir held at ``supply_pressure``, 100 psig
    by default), ``"settle_time"`` (how long the application lasted [s]) and
    ``"start"`` (``{location: psig}``, each measured location's pressure at
    the start of the release: 95 +- 0.5 for every brake chamber)."""

    def __init__(self, standard: str, network: str, vehicle: str, checks, results, release_start=None):
        self.standard = standard
        self.network = network
        self.vehicle = vehicle
        self.checks: list[Check] = list(checks)
        self.results = dict(results)
        self.release_start: dict | None = release_start

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    @property
    def failures(self) -> list[Check]:
        return [c for c in self.checks if not c.passed]

    def to_dataframe(self):
        import pandas as pd

        return pd.DataFrame([asdict(c) for c in self.checks])

    def _head(self) -> str:
        """The report's first line: standard, network, vehicle class, verdict."""
        return f"{self.standard} on {self.network!r} ({self.vehicle}): {'PASS' if self.passed else 'FAIL'}"

    def __str__(self) -> str:
        lines = [self._head(), f"{'test':<10}{'location':<26}{'measured [s]':>13}{'limit [s]':>11}  verdict"]
        for c in self.checks:
            m = "not reached" if math.isnan(c.measured) else f"{c.measured:.3f}"
            lines.append(f"{c.test:<10}{c.location:<26}{m:>13}{c.limit:>11.2f}  "
                         f"{'pass' if c.passed else 'FAIL'}{'  ' + c.detail if c.detail else ''}")
        rs = self.release_start
        if rs is not None:
            held = ", ".join(f"{n} {q:.1f}" for n, q in rs["supply_pressure"].items())
            lines.append(f"release start (S5.3.4): control applied for {rs['settle_time']:g} s with the service "
                         f"reservoirs held at {held} psig, the pressures that settle the chambers at "
                         f"{_P_RELEASE_START:g} psig")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return (f"<{type(self).__name__} {self.standard} {self.network!r}: {'pass' if self.passed else 'FAIL'}, "
                f"{len(self.checks)} checks>")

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


def _service_reservoirs(network) -> list[str]:
    """The service reservoirs the release test holds: ``meta["service_reservoirs"]``,
    else every Supply and every untagged Reservoir."""
    from .serialize import component_types

    Reservoir, Supply = component_types("Reservoir", "Supply")

    names = network.meta.get("service_reservoirs")
    if names is None:
        names = [c.name for c in network if isinstance(c, Supply)
                 or (isinstance(c, Reservoir) and not type(c).tags)]
    names = list(names)
    for n in names:
        if n not in network:
            raise NetworkError(f"network {network.name!r}: meta['service_reservoirs'] names {n!r}, "
                               f"which is not a component")
        if not isinstance(network[n], (Reservoir, Supply)):
            raise NetworkError(f"network {network.name!r}: meta['service_reservoirs'] names {n!r}, a "
                               f"{type(network[n]).__name__}, not a Reservoir or Supply")
    if not names:
        raise NetworkError(f"network {network.name!r} has no service reservoirs (meta['service_reservoirs'], "
                           f"or Supply / Reservoir components) to hold for the FMVSS 121 release test")
    return names


def _release_start(network, inp, on, off, chambers, locations, p_supply, settle, rtol):
    """The S5.3.4 start state (module docstring): the service reservoirs held,
    each at the pressure at which the chambers it feeds settle at 95 psig with
    the control applied. Returns (held network, its settled Result, the
    release run's supply inputs, info)."""
    from .serialize import component_types
    from .variants import _rebuild

    (Supply,) = component_types("Supply")

    tanks = _service_reservoirs(network)
    held = _rebuild(network, [Supply(c.name, pressure=p_supply, temperature=c.params.temperature)
                              if c.name in tanks else c for c in network], "held service reservoirs")
    names = [f"{c}.p" for c in chambers]
    dt = min(1e-2, settle / 10)

    def apply(p_psig):
        """Apply from the released state with the reservoirs held at p_psig; run until settled."""
        held_in = {f"{n}.pressure": P_ATM + q * PSI for n, q in zip(tanks, p_psig)}
        res = held.simulate(t_end=settle, output_step=dt, rtol=rtol, inputs={inp: Step(0.0, off, on), **held_in})
        t = settle
        while _moving(res, names) and t < _SETTLE_MAX - 1e-9:
            res = held.simulate(t_end=settle, output_step=dt, rtol=rtol, inputs={inp: on, **held_in}, initial=res)
            t += settle
        return res, t, np.array([(res[n][-1] - P_ATM) / PSI for n in names]), held_in

    p = np.full(len(tanks), (p_supply - P_ATM) / PSI)
    res, t_held, pc, held_in = apply(p)
    at_100 = dict(zip(chambers, pc))
    for _ in range(_ROOT_ITER):
        err = pc - _P_RELEASE_START
        if np.max(np.abs(err)) < _ROOT_TOL:
            break
        jac = np.empty((len(chambers), len(tanks)))
        for j in range(len(tanks)):  # each reservoir's effect on each chamber, by a 1 psi difference
            q = p.copy()
            q[j] -= 1.0
            jac[:, j] = pc - apply(q)[2]
        # a reservoir feeds a chamber (sensitivity about 1) or not (0 but for the settling noise, which
        # a least-squares step would amplify into a large move of a reservoir that feeds nothing)
        jac[np.abs(jac) < 0.05] = 0.0
        step = np.linalg.lstsq(jac, -err, rcond=0.05)[0]
        step = np.clip(step, -_ROOT_STEP, _ROOT_STEP)
        p = np.clip(p + step, 0.0, _P_SUPPLY_MAX)
        res, t_held, pc, held_in = apply(p)
        if np.max(np.abs(step)) < 1e-3:
            break
    info = {"supply_pressure": dict(zip(tanks, (float(q) for q in p))), "service_reservoirs": tanks,
            "settle_time": t_held, "settled_at_100": {c: float(v) for c, v in at_100.items()}}
    off_by = {c: float(v) for c, v in zip(chambers, pc) if abs(v - _P_RELEASE_START) > _START_TOL}
    if off_by:
        still = set(_moving(res, names))
        what = ", ".join(f"{c} at {v:.1f} psig{' (still rising)' if f'{c}.p' in still else ''}"
                         for c, v in off_by.items())
        held_at = ", ".join(f"{n} {q:.1f}" for n, q in zip(tanks, p))
        raise NetworkError(
            f"network {network.name!r}: FMVSS 121 S5.3.4 releases from {_P_RELEASE_START:g} psi in every brake "
            f"chamber, which this network does not reach within {_START_TOL:g} psi: with the brake control applied "
            f"and the service reservoirs held at any pressure up to {_P_SUPPLY_MAX:g} psig (found: {held_at} psig), "
            f"{what}")
    return held, res, held_in, info


def fmvss121(network, vehicle: str | None = None, t_max: float = 1.5, settle: float = 1.0,
             rtol: float = 1e-6, supply_pressure: float = P_ATM + _P_SERVICE * PSI) -> TimingReport:
    """FMVSS 121 S5.3.3 (apply) and S5.3.4 (release) timing on a network.

    The apply test runs from the network's initial state; the release test from
    S5.3.4's: service reservoirs at 100 psi, every brake chamber at 95 psi,
    reached as the module docstring describes (applied with the service
    reservoirs held, settled, each chamber set to 95 psi) and recorded in
    ``report.release_start`` and in each release check's ``detail``.

    Parameters
    ----------
    network : netsim.Network
        With ``meta['brake_control']`` and, unless ``vehicle`` is given,
        ``meta['vehicle']``; optionally ``meta['service_reservoirs']``, the
        names of the Reservoir / Supply components held for the release test.
    vehicle : {"truck", "bus", "tractor", "trailer"}, optional
        Overrides the network's vehicle class.
    t_max : float
        Simulated time after the control movement in each test [s].
    settle : float
        How long the application with the reservoirs held lasts before the
        release [s]; repeated while a chamber still moves (more than 0.01 psi
        in its last 0.1 s), up to 10 s.
    rtol : float
        Integrator tolerance.
    supply_pressure : float
        Absolute pressure the service reservoirs are held at for the release
        test [Pa]; S5.3.4's 100 psig unless given.

    Returns
    -------
    TimingReport

    Raises
    ------
    NetworkError
        If a brake chamber settles below 95 psig with the reservoirs held at
        ``supply_pressure`` (the release test cannot start as S5.3.4 says).
    """
    vehicle, ctrl, chambers = _setup(network, vehicle)
    inp, on, off = ctrl["input"], float(ctrl["applied"]), float(ctrl["released"])
    if not settle > 0:
        raise InputError(f"fmvss121: settle must be > 0 s, not {settle!r}")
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
    held, settled, held_in, info = _release_start(network, inp, on, off, chambers, locations,
                                                  float(supply_pressure), float(settle), rtol)
    res_r = held.simulate(t_end=t_max, output_step=1e-3, inputs={inp: Step(0.0, on, off), **held_in},
                          initial=settled, rtol=rtol)
    checks = []
    p60, p5 = P_ATM + 60.0 * PSI, P_ATM + 5.0 * PSI
    for loc, la, lr in locations:
        t = _time_to(res_a, f"{loc}.p", p60, "rising", 0.0)
        checks.append(Check("FMVSS 121", "apply", loc, t, la, bool(t <= la),
                            "" if not math.isnan(t) else f"60 psi not reached in {t_max:g} s"))
    info["start"] = {}
    for loc, la, lr in locations:
        p_start = (res_r[f"{loc}.p"][0] - P_ATM) / PSI
        info["start"][loc] = p_start
        t = _time_to(res_r, f"{loc}.p", p5, "falling", 0.0)
        detail = f"from {p_start:.1f} psi (applied, reservoirs held)"
        checks.append(Check("FMVSS 121", "release", loc, t, lr, bool(t <= lr), detail))
    return TimingReport("FMVSS 121", network.name, vehicle, checks,
                        {"apply": (res_a, 0.0), "release": (res_r, 0.0)}, release_start=info)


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


# --- issue 16 part A (branch park): parking brakes (S5.6) and trailer breakaway (S5.8) ---
from .standards_parking import ParkingReport, Requirement, breakaway, parking_brake  # noqa: E402

__all__ = [*globals().get("__all__", []), "ParkingReport", "Requirement", "parking_brake", "breakaway"]
# ============================================================================ air supply (issue 16 part B)
# FMVSS 121 S5.1.1 / S5.1.1.1 build-up and cut-in, S5.1.5 low-pressure warning, S5.3.5 trailer control
# differential, and the duty cycle: netsim/standards_charging.py, re-exported here on first access (PEP 562),
# because that module builds on this one's Check and TimingReport: an import here would make
# ``import netsim.standards_charging`` on its own fail on the partly initialized module.
_CHARGING = ("AirSupplyReport", "DutyCycleReport", "compressor_build_up", "low_pressure_warning",
             "trailer_control_differential", "duty_cycle")
__all__ += list(_CHARGING)


def __getattr__(name):
    if name in _CHARGING:
        from . import standards_charging

        return getattr(standards_charging, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
