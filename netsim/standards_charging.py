"""Air-supply checks of FMVSS 121 (49 CFR 571.121) and the duty cycle
(issue 16 part B); re-exported by :mod:`netsim.standards`.

A network with a charging system says so in ``network.meta["charging"]``::

    {"compressor": "compressor", "governor": "governor", "dryer": "air_dryer",
     "reservoirs": ["wet_tank", "primary_tank", "secondary_tank"],   # supply and service reservoirs
     "max_engine_speed": 219.9,                                    # [rad/s], S5.1.1's test speed
     "warning_switches": {"primary_tank": "low_pressure_primary_tank", ...}}

(``layouts.bobtail.build()`` writes it; ``charging=False`` builds none). The checks:

- :func:`compressor_build_up`, **S5.1.1**: "an air compressor of sufficient
  capacity to increase air pressure in the supply and service reservoirs
  from 85 p.s.i. to 100 p.s.i. when the engine is operating at the vehicle
  manufacturer's maximum recommended r.p.m. within a time, in seconds,
  determined by the quotient (actual reservoir capacity x 25) / required
  reservoir capacity"; the required capacity is S5.1.2.1's: 12 times the
  combined volume of the service brake chambers at maximum travel. Also
  **S5.1.1.1**: governor cut-in at or above 100 psi (trucks, tractors) or
  85 psi (buses), from the governor's setting.
- :func:`low_pressure_warning`, **S5.1.5**: a continuous warning whenever
  the air pressure in any service reservoir system is below 60 psi. Each
  service reservoir is drained in turn (engine stopped, a leak on it) and
  the pressure at which its warning comes on must be at least 60 psi, and
  the warning must stay on below it.
- :func:`trailer_control_differential`, **S5.3.5**: the pressure
  differential between a trailer's control line input and its control
  signal must not exceed 1 psi at inputs of 5-20 psi, 2 psi at 20-40 psi and
  5 % of the input above 40 psi, with air applied and released at the input
  through S5.3.5(b)(3)'s 0.0180 in orifice.
- :func:`duty_cycle`: repeated full applications with the compressor and
  governor running: reservoir pressures over time, compressor duty (loaded
  fraction) and the air each application uses.
"""

from __future__ import annotations

import copy
import math

import numpy as np

from .errors import InputError, NetworkError
from .signals import Schedule
from .standards import Check, TimingReport
from .units import INCH, P_ATM, PSI

__all__ = ["AirSupplyReport", "compressor_build_up", "low_pressure_warning", "trailer_control_differential",
           "DutyCycleReport", "duty_cycle", "S535_ORIFICE_DIAMETER"]

S535_ORIFICE_DIAMETER = 0.0180 * INCH
"""S5.3.5(b)(3): a 0.0180 in (no. 77 drill) hole in a 0.032 in disc in the control line [m]."""
_S511_START, _S511_END, _S511_SECONDS = 85.0, 100.0, 25.0  # S5.1.1 [psig, psig, s]
_S512_FACTOR = 12.0    # S5.1.2.1: reservoirs >= 12 x chamber volume (trucks, buses, tractors)
_S5111_CUT_IN = {"truck": 100.0, "tractor": 100.0, "bus": 85.0}  # S5.1.1.1 [psig]
_S515_LEVEL = 60.0     # S5.1.5 [psig]
_MAX_STEP = 0.05       # longest integrator step in the charging runs [s] (a shut valve's rate is 0 until it opens)


class AirSupplyReport(TimingReport):
    """A pass/fail table of air-supply checks (:class:`TimingReport`'s
    ``checks``, ``passed``, ``to_dataframe()``), each row in its own unit
    (``report.units[test]``) with its clause in ``test``; ``report.start``
    says how each run began."""

    def __init__(self, standard, network, vehicle, checks, results, units, start=None):
        super().__init__(standard, network, vehicle, checks, results)
        self.units = dict(units)
        self.start = start or {}

    def __str__(self) -> str:
        lines = [self._head(), f"{'clause':<22}{'location':<30}{'measured':>10}{'limit':>10}  {'unit':<5} verdict"]
        for c in self.checks:
            m = "-" if math.isnan(c.measured) else f"{c.measured:.2f}"
            lines.append(f"{c.test:<22}{c.location:<30}{m:>10}{c.limit:>10.2f}  {self.units[c.test]:<5} "
                         f"{'pass' if c.passed else 'FAIL'}{'  ' + c.detail if c.detail else ''}")
        for k, v in self.start.items():
            lines.append(f"{k}: {v}")
        return "\n".join(lines)

    def plot(self, path=None):
        """The runs' pressures [psig] against time."""
        import matplotlib

        if path is not None:
            matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, len(self.results), figsize=(6 * len(self.results), 4), squeeze=False)
        for ax, (name, (res, signals)) in zip(axes[0], self.results.items()):
            for s in signals:
                ax.plot(res.time, (res[s] - P_ATM) / PSI, label=s)
            ax.set_xlabel("time [s]")
            ax.set_ylabel("pressure [psig]")
            ax.set_title(name)
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize="small")
        fig.suptitle(f"{self.network}: {'PASS' if self.passed else 'FAIL'}")
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=120)
        return fig


def _charging(network) -> dict:
    ch = network.meta.get("charging")
    if not ch:
        raise NetworkError(f"network {network.name!r} has no charging system (network.meta['charging']); "
                           f"the ready-made layouts carry one unless built with charging=False")
    for key in ("compressor", "governor", "reservoirs", "max_engine_speed"):
        if key not in ch:
            raise NetworkError(f"network {network.name!r}: meta['charging'] lacks {key!r}")
    for n in [ch["compressor"], ch["governor"], *ch["reservoirs"]]:
        if n not in network:
            raise NetworkError(f"network {network.name!r}: meta['charging'] names {n!r}, which is not a component")
    return ch


def _chamber_volume_at_max_travel(c) -> float:
    """S5.1.2.1: a chamber's service volume at maximum travel [m^3] (its ``full_stroke_volume()``)."""
    try:
        return c.full_stroke_volume()
    except AttributeError:
        raise NetworkError(f"brake chamber {c.name!r} ({type(c).__name__}) has no full_stroke_volume() to give "
                           f"its volume at maximum travel (FMVSS 121 S5.1.2.1)") from None


def compressor_build_up(network, engine_speed: float | None = None, vehicle: str | None = None,
                        rtol: float = 1e-6) -> AirSupplyReport:
    """FMVSS 121 S5.1.1 (build-up from 85 to 100 psi) and S5.1.1.1 (cut-in).

    Every component whose ``pressure`` parameter equals the first charging
    reservoir's (the tanks, the lines and dryer volumes charged with them)
    starts at 85 psig; the compressor runs at ``engine_speed`` (default
    ``meta['charging']['max_engine_speed']``, the maximum recommended speed)
    and the measured time is when the last supply or service reservoir
    reaches 100 psig. Limit: 25 s x actual / required reservoir capacity
    (S5.1.2.1: 12 x the service chambers at maximum travel).

    Parameters
    ----------
    network : netsim.Network
        With ``meta['charging']`` (module docstring).
    engine_speed : float, optional
        Engine speed [rad/s].
    vehicle : {"truck", "bus", "tractor"}, optional
        For S5.1.1.1's cut-in limit; default ``meta['vehicle']``.
    rtol : float
        Integrator tolerance.

    Returns
    -------
    AirSupplyReport
    """
    from .serialize import component_types

    (Reservoir,) = component_types("Reservoir")

    ch = _charging(network)
    vehicle = vehicle or network.meta.get("vehicle", "truck")
    if vehicle not in _S5111_CUT_IN:
        raise InputError(f"compressor_build_up: S5.1.1 applies to trucks, buses and tractors, not {vehicle!r}")
    speed = float(ch["max_engine_speed"] if engine_speed is None else engine_speed)
    if not speed > 0:
        raise InputError(f"compressor_build_up: engine_speed must be > 0 rad/s, not {speed!r}")
    tanks = ch["reservoirs"]
    for n in tanks:
        if not isinstance(network[n], Reservoir):
            raise NetworkError(f"network {network.name!r}: charging reservoir {n!r} is not a Reservoir")
    chambers = network.find(tag="brake_chamber")
    if not chambers:
        raise NetworkError(f"network {network.name!r} has no brake chambers to size S5.1.1's limit")
    actual = sum(network[n].params.volume for n in tanks)
    required = _S512_FACTOR * sum(_chamber_volume_at_max_travel(c) for c in chambers)
    limit = _S511_SECONDS * actual / required
    p_ref = network[tanks[0]].params.pressure
    p85 = P_ATM + _S511_START * PSI
    start = network.with_params({f"{c.name}.pressure": p85 for c in network
                                 if abs(getattr(c.params, "pressure", -1.0) - p_ref) < 1.0})
    inp = f"{ch['compressor']}.speed"
    t_end = 3.0 * limit + 10.0
    res = start.simulate(t_end=t_end, output_step=0.05, inputs={inp: speed}, rtol=rtol, max_step=_MAX_STEP)
    p100 = P_ATM + _S511_END * PSI
    times = {n: res.crossing(f"{n}.p", p100, "rising") for n in tanks}
    t = max(times.values()) if not any(math.isnan(v) for v in times.values()) else float("nan")
    slowest = max(times, key=lambda n: -1.0 if math.isnan(times[n]) else times[n])
    checks = [Check("FMVSS 121", "S5.1.1 build-up", ", ".join(tanks), t, limit, bool(t <= limit),
                    f"85 -> 100 psi at {speed * 60 / (2 * math.pi):.0f} rpm; last: {slowest}; limit 25 s x "
                    f"{actual * 1e3:.1f} L / {required * 1e3:.1f} L")]
    gov = network[ch["governor"]]
    cut_in = gov.params.cut_in / PSI
    lim_ci = _S5111_CUT_IN[vehicle]
    checks.append(Check("FMVSS 121", "S5.1.1.1 cut-in", gov.name, cut_in, lim_ci, bool(cut_in >= lim_ci),
                        "governor setting, limit is a minimum"))
    info = {"start (S5.1.1)": ", ".join(f"{n} {(res[f'{n}.p'][0] - P_ATM) / PSI:.2f}" for n in tanks) + " psig",
            "reached 100 psig at": ", ".join(f"{n} {v:.2f} s" for n, v in times.items())}
    return AirSupplyReport("FMVSS 121", network.name, vehicle, checks,
                           {"S5.1.1 build-up": (res, [f"{n}.p" for n in tanks])},
                           {"S5.1.1 build-up": "s", "S5.1.1.1 cut-in": "psig"}, info)


def low_pressure_warning(network, leak_area: float = 5e-6, t_end: float = 40.0, rtol: float = 1e-6) -> AirSupplyReport:
    """FMVSS 121 S5.1.5: the warning is on whenever a service reservoir is below 60 psi.

    For each service reservoir with a warning switch
    (``meta['charging']['warning_switches']``, ``{reservoir: switch}``), the
    engine is stopped (compressor speed 0) and a leak of ``leak_area`` on that
    reservoir drains it; the measured value is the reservoir's pressure when
    the warning comes on (>= 60 psig passes), and the warning must then stay
    on at every sample below 60 psig.

    Parameters
    ----------
    network : netsim.Network
    leak_area : float
        Area of the draining leak [m^2] (5 mm^2: ~100 -> 50 psi in 15-20 s on a 21 L tank).
    t_end : float
        Duration of each drain [s].
    rtol : float
        Integrator tolerance.

    Returns
    -------
    AirSupplyReport
    """
    from .serialize import component_types

    (Leak,) = component_types("Leak")

    ch = _charging(network)
    switches = ch.get("warning_switches") or {}
    if not switches:
        raise NetworkError(f"network {network.name!r}: meta['charging']['warning_switches'] names no warning "
                           f"switch (FMVSS 121 S5.1.5)")
    if not leak_area > 0:
        raise InputError(f"low_pressure_warning: leak_area must be > 0 m^2, not {leak_area!r}")
    checks, results = [], {}
    level = P_ATM + _S515_LEVEL * PSI
    for tank, sw in switches.items():
        if sw not in network or tank not in network:
            raise NetworkError(f"network {network.name!r}: warning switch {sw!r} or reservoir {tank!r} is not a component")
        net = copy.deepcopy(network)
        net.add(Leak("s515_drain", area=leak_area))
        net.connect(f"{tank}.port", "s515_drain.port")
        res = net.simulate(t_end=t_end, output_step=0.02, inputs={f"{ch['compressor']}.speed": 0.0}, rtol=rtol,
                           max_step=_MAX_STEP)
        w = res[f"{sw}.warning"]
        p = res[f"{tank}.p"]
        on = np.flatnonzero(w > 0.5)
        if on.size == 0:
            measured, detail = float("nan"), f"no warning down to {(p.min() - P_ATM) / PSI:.1f} psig"
            ok = False
        else:
            measured = (p[on[0]] - P_ATM) / PSI
            below = p < level
            continuous = bool(np.all(w[below] > 0.5))
            ok = bool(measured >= _S515_LEVEL and continuous)
            detail = f"drained from {(p[0] - P_ATM) / PSI:.1f} psig, engine stopped; " + (
                "on at every sample below 60 psig" if continuous else "went off below 60 psig")
        checks.append(Check("FMVSS 121", "S5.1.5 warning", f"{tank} ({sw})", measured, _S515_LEVEL, ok, detail))
        results[f"S5.1.5 {tank}"] = (res, [f"{tank}.p"])
    return AirSupplyReport("FMVSS 121", network.name, network.meta.get("vehicle", "truck"), checks, results,
                           {"S5.1.5 warning": "psig"})


def _s535_limit(p_in_psig: float) -> float:
    """S5.3.5(a): the largest allowed differential at an input pressure [psi]."""
    if p_in_psig < 20.0:
        return 1.0
    if p_in_psig < 40.0:
        return 2.0
    return 0.05 * p_in_psig


def trailer_control_differential(network, levels=(5.0, 10.0, 15.0, 20.0, 30.0, 40.0, 60.0, 80.0),
                                 t_apply: float = 60.0, t_release: float = 90.0,
                                 rtol: float = 1e-6) -> AirSupplyReport:
    """FMVSS 121 S5.3.5 on a tractor-trailer: the trailer's control signal
    against the control line input coupling, applied and released through
    the 0.0180 in orifice of S5.3.5(b)(3).

    ``network.meta['trailer_control']`` names ``"input"`` (the control line
    input coupling, a volume: the tractor's control gladhand), ``"output"``
    (the trailer control signal: a pressure signal, e.g. the end of the
    trailer's control line) and ``"feed"`` (the flow port that feeds the
    input coupling from the tractor). The orifice is put into that feed
    (S5.3.5(b)(3)); the brake control is applied at t = 0 and released at
    ``t_apply``; at each of ``levels`` [psig] of the input, rising and
    falling, the differential input - output is compared with S5.3.5(a)'s
    limit (1 psi at 5-20 psi, 2 psi at 20-40 psi, 5 % of the input above).

    Returns
    -------
    AirSupplyReport
    """
    from .serialize import component_types

    Orifice, Reservoir = component_types("Orifice", "Reservoir")

    tc = network.meta.get("trailer_control")
    if not tc or not {"input", "output", "feed"} <= set(tc):
        raise NetworkError(f"network {network.name!r}: network.meta['trailer_control'] must name 'input', "
                           f"'output' and 'feed' (FMVSS 121 S5.3.5); the tractor_trailer layout does")
    ctrl = network.meta.get("brake_control")
    if not ctrl:
        raise NetworkError(f"network {network.name!r}: network.meta['brake_control'] is missing")
    net = copy.deepcopy(network)
    inp = tc["input"]
    net.disconnect(tc["feed"], f"{inp}.port")
    area = math.pi / 4.0 * S535_ORIFICE_DIAMETER ** 2
    T = net[inp].params.temperature
    net.add(Reservoir("s535_rig_fitting", volume=5e-6, pressure=P_ATM, temperature=T))
    net.add(Orifice("s535_orifice", area=area))
    net.connect(tc["feed"], "s535_rig_fitting.port")
    net.connect("s535_rig_fitting.port", "s535_orifice.a")
    net.connect("s535_orifice.b", f"{inp}.port")
    on, off = float(ctrl["applied"]), float(ctrl["released"])
    sig = Schedule([(0.0, on), (t_apply, off)])
    res = net.simulate(t_end=t_apply + t_release, output_step=0.01, inputs={ctrl["input"]: sig}, rtol=rtol,
                       breakpoints=[t_apply])
    p_in = res[f"{inp}.p"]
    p_out = res[tc["output"]]
    checks = []
    for phase, direction, mask in (("apply", "rising", res.time < t_apply), ("release", "falling", res.time >= t_apply)):
        for lv in levels:
            level = P_ATM + lv * PSI
            t = _crossing(res.time, p_in, level, direction, mask)
            lim = _s535_limit(lv)
            if math.isnan(t):
                checks.append(Check("FMVSS 121", "S5.3.5 differential", f"{phase} at {lv:g} psig", float("nan"),
                                    lim, False, "input never reached this level"))
                continue
            d = (np.interp(t, res.time, p_in) - np.interp(t, res.time, p_out)) / PSI
            checks.append(Check("FMVSS 121", "S5.3.5 differential", f"{phase} at {lv:g} psig", abs(d), lim,
                                bool(abs(d) <= lim), f"input - signal = {d:+.2f} psi at t = {t:.2f} s"))
    return AirSupplyReport("FMVSS 121", network.name, network.meta.get("vehicle", "tractor"), checks,
                           {"S5.3.5": (res, [f"{inp}.p", tc["output"]])}, {"S5.3.5 differential": "psi"},
                           {"orifice (S5.3.5(b)(3))": f"{S535_ORIFICE_DIAMETER / INCH:.4f} in in the feed {tc['feed']}"})


def _crossing(time, y, level, direction, mask):
    """First time in ``mask`` where ``y`` crosses ``level`` in ``direction`` (linear interpolation)."""
    idx = np.flatnonzero(mask)
    t, v = time[idx], y[idx]
    s = v - level
    hit = np.flatnonzero((s[:-1] < 0) & (s[1:] >= 0)) if direction == "rising" else \
        np.flatnonzero((s[:-1] > 0) & (s[1:] <= 0))
    if hit.size == 0:
        return float("nan")
    k = hit[0]
    return float(t[k] + (t[k + 1] - t[k]) * (level - v[k]) / (v[k + 1] - v[k]))


class DutyCycleReport:
    """Result of :func:`duty_cycle`: ``result`` (the simulation), ``duty``
    (the compressor's loaded fraction over the cycle [-]), ``air_per_application``
    (kg drawn from the reservoirs by each application), ``pressures``
    (``{reservoir: (min, max) psig}`` over the cycle after the first
    application), ``summary()`` and ``plot(path)``."""

    def __init__(self, network, result, reservoirs, compressor, applications, duty, air, t_apply, period):
        self.network = network
        self.result = result
        self.reservoirs = list(reservoirs)
        self.compressor = compressor
        self.applications = applications
        self.duty = duty
        self.air_per_application = np.asarray(air)
        self.t_apply = t_apply
        self.period = period
        tail = result.time >= period
        self.pressures = {n: (float((result[f"{n}.p"][tail].min() - P_ATM) / PSI),
                              float((result[f"{n}.p"][tail].max() - P_ATM) / PSI)) for n in reservoirs}

    def summary(self) -> str:
        a = self.air_per_application * 1e3
        lines = [f"duty cycle on {self.network!r}: {self.applications} full applications every {self.period:g} s "
                 f"(held {self.t_apply:g} s)",
                 f"compressor duty (loaded fraction): {self.duty * 100:.1f} %",
                 f"air per application: {a.mean():.2f} g (min {a.min():.2f}, max {a.max():.2f})"]
        for n, (lo, hi) in self.pressures.items():
            lines.append(f"{n:<20} {lo:7.1f} .. {hi:6.1f} psig")
        return "\n".join(lines)

    __str__ = summary

    def plot(self, path=None):
        import matplotlib

        if path is not None:
            matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        r = self.result
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
        for n in self.reservoirs:
            a1.plot(r.time, (r[f"{n}.p"] - P_ATM) / PSI, label=n)
        a1.set_ylabel("pressure [psig]")
        a1.grid(True, alpha=0.3)
        a1.legend(fontsize="small")
        a1.set_title(f"{self.network}: duty cycle, compressor duty {self.duty * 100:.0f} %")
        a2.plot(r.time, r[f"{self.compressor}.loaded"], "k", lw=0.8)
        a2.set_ylabel("loaded [-]")
        a2.set_xlabel("time [s]")
        a2.grid(True, alpha=0.3)
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=120)
        return fig


def duty_cycle(network, applications: int = 10, period: float = 20.0, t_apply: float = 3.0,
               engine_speed: float | None = None, pedal: float | None = None, output_step: float = 0.05,
               rtol: float = 1e-6) -> DutyCycleReport:
    """Repeated brake applications with the compressor and governor running.

    The brake control is applied (``pedal``, default ``meta['brake_control']['applied']``)
    for ``t_apply`` seconds at the start of each of ``applications`` periods
    of ``period`` seconds, the engine at ``engine_speed`` (default: the
    compressor's input default, idle). Reports the reservoir pressures over
    time, the compressor's duty (the time average of its loaded fraction)
    and the air each application draws from the reservoirs: the fall of
    their total air mass over the period plus what the dryer delivered into
    them meanwhile.

    Returns
    -------
    DutyCycleReport
    """
    ch = _charging(network)
    ctrl = network.meta.get("brake_control")
    if not ctrl:
        raise NetworkError(f"network {network.name!r}: network.meta['brake_control'] is missing")
    if int(applications) < 1 or not period > t_apply > 0:
        raise InputError(f"duty_cycle: need applications >= 1 and period > t_apply > 0 s, not "
                         f"{applications!r}, {period!r}, {t_apply!r}")
    applications = int(applications)
    on = float(ctrl["applied"] if pedal is None else pedal)
    off = float(ctrl["released"])
    pts = []
    for k in range(applications):
        pts += [(k * period, on), (k * period + t_apply, off)]
    inputs = {ctrl["input"]: Schedule(pts)}
    comp = ch["compressor"]
    if engine_speed is not None:
        inputs[f"{comp}.speed"] = float(engine_speed)
    t_end = applications * period
    res = network.simulate(t_end=t_end, output_step=output_step, inputs=inputs, rtol=rtol, max_step=_MAX_STEP,
                           breakpoints=[p[0] for p in pts])
    tanks = ch["reservoirs"]
    mass = sum(res[f"{n}.m"] for n in tanks)
    dryer = ch.get("dryer")
    delivered = np.zeros_like(res.time)
    if dryer:
        md = res[f"{dryer}.mdot_delivery"]
        delivered = np.concatenate([[0.0], np.cumsum(0.5 * (md[1:] + md[:-1]) * np.diff(res.time))])
    air = []
    for k in range(applications):
        i0 = np.searchsorted(res.time, k * period - 1e-9)
        i1 = min(np.searchsorted(res.time, (k + 1) * period - 1e-9), len(res.time) - 1)
        air.append(float(mass[i0] - mass[i1] + delivered[i1] - delivered[i0]))
    loaded = res[f"{comp}.loaded"]
    duty = float(np.trapezoid(loaded, res.time) / (res.time[-1] - res.time[0]))
    return DutyCycleReport(network.name, res, tanks, comp, applications, duty, air, t_apply, period)
