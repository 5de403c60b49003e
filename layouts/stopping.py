"""Straight-line stops: the bobtail tractor (or tractor-semitrailer) on the road,
with wheel and vehicle dynamics and ABS in the loop.

The pneumatic network is :mod:`layouts.bobtail` (or
:mod:`layouts.tractor_trailer`, unchanged; with ``reduced=True`` the identified
reduced bobtail :mod:`layouts.bobtail_reduced`); this module adds

- a :class:`~components.vehicle.Vehicle` body ``vehicle`` (speed, distance,
  axle loads with pitch transfer) whose axle nodes carry the wheels,
- a :class:`~components.wheel.Wheel` per chamber (``wheel_fl`` ...,
  ``trailer_wheel_l1`` ...) on the road surface of its side, its brake
  driven by the chamber's push-rod force through a signal link
  (``net.link("chamber_fl.force", "wheel_fl.push_force")``),
- with ``control="ebs"``, an electronic brake control instead of the foot
  valve's pneumatic control lines: the same tanks, modulators and chambers
  with a :class:`~components.ProportionalValve` per axle commanded by
  :class:`components.abs.EBSController` (no foot valve, relay or quick
  release valve; the pneumatic back-up circuit is not modelled),

and :func:`controllers` (a :class:`components.abs.ThresholdABS` per modulator,
select-low on the trailer's single relay modulator, and a stop detector),
:func:`run` and :func:`metrics`.

Vehicle data (assumed unless noted; ``docs/tutorials/abs.md``):

- bobtail 4x2 tractor: 8 t, 60 % on the steer axle, CG 1.0 m high, wheelbase
  3.9 m;
- tractor and loaded tandem semitrailer: the US federal axle limits (23 U.S.C.
  127: 20,000 lb single axle, 34,000 lb tandem) with a 12,000 lb steer axle:
  12,000 + 20,000 + 34,000 lb = 29.9 t; CG 1.8 m high; the pitch transfer of
  the combination taken over the 12.5 m from the steer axle to the trailer
  tandem (one rigid body; assumed);
- brakes: Type 24 front, Type 30 rear and trailer (the layouts'), 5.5 in
  slack adjusters, brake gains sized so that 100 psi locks each wheel end at
  its *legal maximum* load at mu = 0.9 (assumed sizing rule; a bobtail's
  light rear axle is therefore strongly over-braked, as in service);
- wheels: 0.5 m rolling radius, 10 kg m^2 single (steer), 20 kg m^2 dual
  (drive, trailer).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

import netsim
from components import Atmosphere, ProportionalValve, Reservoir
from components.abs import EBSController, ThresholdABS
from components.vehicle import G, Vehicle
from components.wheel import Wheel
from layouts import bobtail, trailer as trailer_layout, tractor_trailer
from layouts._common import merged
from netsim.controllers import Controller, StopWhen
from netsim.units import LBF, psig

__all__ = ["DEFAULTS", "SCENARIOS", "build", "controllers", "run", "metrics", "StopReport", "ideal_stop",
           "ideal_for", "MODES", "wheel_end", "ModePlant", "mode_plants", "PWMSlipABS", "pwm_controllers"]

LB = LBF / G  # one pound mass [kg]

DEFAULTS = dict(
    speed=80.0 / 3.6,              # initial speed [m/s]
    surface="dry",                 # left side (and right, unless surface_right)
    surface_right=None,            # split friction: the right wheels' surface
    trailer=False,                 # tractor_trailer instead of bobtail
    control="pneumatic",           # or "ebs"
    reduced=False,                 # pneumatic bobtail: the identified reduced model (layouts.bobtail_reduced)
    modulator_lag=8e-3,            # ABS modulator diaphragm lag [s] (bobtail default)
    parking=False,                 # True: the layouts' spring brakes (held off through a stop: they add states,
                                   # not force; False is the service brakes only, as the ABS tables were run)
    charging=False,                # True: the bobtail's compressor and governor (a few grams of air over a stop)
    mass=8000.0,                   # bobtail tractor [kg] (assumed)
    front_fraction=0.6,
    cg_height=1.0,
    wheelbase=3.9,
    trailer_mass=(12000 + 20000 + 34000) * LB,   # combination, at the legal axle limits
    trailer_front_fraction=12000 / 66000,
    trailer_fraction=34000 / 66000,
    trailer_cg_height=1.8,
    trailer_wheelbase=12.5,
    front_wheel_load=12000 / 2 * LB,    # legal maximum per wheel end, for the brake sizing [kg]
    rear_wheel_load=20000 / 2 * LB,
    trailer_wheel_load=34000 / 4 * LB,
    lock_mu=0.9,                        # friction at which 100 psi locks the legal load (sizing rule)
    radius=0.5,
    front_inertia=10.0,
    rear_inertia=20.0,
    ebs_area=80e-6,                     # EBS axle valve seat areas [m^2] (assumed)
    rig=False,                          # the two-wheel-end rig instead of the full tractor
    rig_apply_area=60e-6,               # the rig's brake valve area [m^2] (assumed)
)

FRONT, REAR = ("fl", "fr"), ("rl", "rr")


def _gain(chamber, wheel_load, radius, mu, slack=Wheel.Params.model_fields["slack_length"].default):
    """Brake gain that makes 100 psi lock ``wheel_load`` [kg] at ``mu`` (the sizing rule)."""
    force = chamber.static_rod_force(psig(100.0))
    return mu * wheel_load * G * radius / (force * slack)


def _ebs_tractor(c) -> netsim.Network:
    """The bobtail's air system with electronic control: the foot valve, its
    control lines, the relay valve and the quick release valve are replaced by
    one electro-pneumatic axle valve per axle (a :class:`ProportionalValve`,
    command from :class:`EBSController`) mounted near the axle and fed from
    its circuit tank; tanks, lines, modulators, hoses and chambers as
    :mod:`layouts.bobtail` (its defaults)."""
    from components import BrakeChamber, CheckValve, Line, SolenoidModulator

    b = bobtail.DEFAULTS
    T = b["temperature"]
    net = netsim.Network("bobtail_ebs", meta={"vehicle": "tractor"})
    chambers = {w: getattr(BrakeChamber, b["front_chamber"] if w in FRONT else b["rear_chamber"])(
        f"chamber_{w}", temperature=T) for w in FRONT + REAR}
    v_ch = sum(ch.full_stroke_volume() for ch in chambers.values())
    p0 = b["tank_pressure"]
    for name in ("wet_tank", "primary_tank", "secondary_tank"):
        net.add(Reservoir(name, volume=b["reservoir_factor"] * v_ch / 3.0, pressure=p0, temperature=T))
    net.add(Atmosphere("atm", temperature=T))
    for circuit in ("primary", "secondary"):
        net.add(CheckValve(f"check_{circuit}", area=50e-6))
        net.connect("wet_tank.port", f"check_{circuit}.inlet")
        net.connect(f"check_{circuit}.outlet", f"{circuit}_tank.port")

    def line(name, length, bore, ends, pressure=101325.0):
        return net.add(Line(name, length=length, bore=bore, ends=ends, pressure=pressure, temperature=T,
                            f_max=b["f_max"]))

    for axle, tank, wheels, length in (("front", "secondary_tank", FRONT, b["front_control_length"]),
                                        ("rear", "primary_tank", REAR, b["relay_supply_length"])):
        line(f"line_ebs_{axle}", length, b["supply_bore"], "flow-volume", p0)
        net.connect(f"{tank}.port", f"line_ebs_{axle}.a")
        net.add(ProportionalValve(f"ebs_{axle}", supply_area=c["ebs_area"], exhaust_area=c["ebs_area"],
                                  underlap=0.005))
        net.connect(f"line_ebs_{axle}.b", f"ebs_{axle}.supply")
        net.connect(f"ebs_{axle}.exhaust", "atm.port")
        net.add(Reservoir(f"{axle}_tee", volume=0.05e-3, pressure=101325.0, temperature=T))
        net.connect(f"ebs_{axle}.delivery", f"{axle}_tee.port")
        for w in wheels:
            net.add(SolenoidModulator(f"mod_{w}", supply_area=b["modulator_supply_area"],
                                      exhaust_area=b["modulator_exhaust_area"], lag=c["modulator_lag"]))
            net.connect(f"{axle}_tee.port", f"mod_{w}.supply")
            net.connect(f"mod_{w}.exhaust", "atm.port")
            line(f"hose_{w}", b["chamber_hose_length"], b["hose_bore"], "volume-flow")
            net.connect(f"mod_{w}.delivery", f"hose_{w}.a")
            net.add(chambers[w])
            net.connect(f"hose_{w}.b", f"chamber_{w}.port")
    return net


def _rig(c) -> netsim.Network:
    """A two-wheel-end rig (one front, one rear wheel end of a half vehicle):
    tank -> apply orifice (input ``apply.opening``, the brake valve) -> tee ->
    two ABS modulators -> Type 24 / Type 30 chambers, no lines. Fast (about
    20 states): for tests and parameter sweeps."""
    from components import BrakeChamber, Orifice, SolenoidModulator

    b = bobtail.DEFAULTS
    net = netsim.Network("rig", meta={"vehicle": "tractor"})
    chambers = {"fl": BrakeChamber.type24("chamber_fl"), "rl": BrakeChamber.type30("chamber_rl")}
    v_ch = sum(ch.full_stroke_volume() for ch in chambers.values())
    net.add(Reservoir("tank", volume=b["reservoir_factor"] * v_ch, pressure=b["tank_pressure"]))
    net.add(Atmosphere("atm"))
    net.add(Orifice("apply", area=c["rig_apply_area"]))
    net.add(Reservoir("tee", volume=0.1e-3, pressure=101325.0))
    net.connect("tank.port", "apply.a")
    net.connect("apply.b", "tee.port")
    for w, ch in chambers.items():
        net.add(SolenoidModulator(f"mod_{w}", supply_area=b["modulator_supply_area"],
                                  exhaust_area=b["modulator_exhaust_area"], lag=c["modulator_lag"]))
        net.connect("tee.port", f"mod_{w}.supply")
        net.connect(f"mod_{w}.exhaust", "atm.port")
        net.add(ch)
        net.connect(f"mod_{w}.delivery", f"chamber_{w}.port")
    return net


def build(**overrides) -> netsim.Network:
    """The tractor (or tractor-trailer) with vehicle, wheels and links; keyword
    overrides of :data:`DEFAULTS`."""
    c = merged("stopping.build", DEFAULTS, overrides)
    if c["control"] not in ("pneumatic", "ebs"):
        raise netsim.ParameterError(f"stopping.build: control must be 'pneumatic' or 'ebs', not {c['control']!r}")
    if c["speed"] <= 0:
        raise netsim.ParameterError(f"stopping.build: speed must be positive, not {c['speed']}")
    if c["reduced"] and (c["trailer"] or c["rig"] or c["control"] != "pneumatic"):
        raise netsim.ParameterError("stopping.build: reduced=True is built for the pneumatic bobtail only")
    if c["trailer"] and c["control"] == "ebs":
        raise netsim.ParameterError("stopping.build: control='ebs' is built for the bobtail only (trailer=False)")
    ends = FRONT + REAR
    if c["rig"]:
        net = _rig(c)
        ends = ("fl", "rl")
        vehicle = Vehicle("vehicle", mass=c["mass"] / 2, front_fraction=c["front_fraction"],
                          cg_height=c["cg_height"], wheelbase=c["wheelbase"], speed=c["speed"],
                          front_wheels=1, rear_wheels=1)
    elif c["trailer"]:
        net = tractor_trailer.build(modulator_lag=c["modulator_lag"], parking=c["parking"], charging=c["charging"])
        vehicle = Vehicle("vehicle", mass=c["trailer_mass"], front_fraction=c["trailer_front_fraction"],
                          trailer_fraction=c["trailer_fraction"], cg_height=c["trailer_cg_height"],
                          wheelbase=c["trailer_wheelbase"], trailer=True, speed=c["speed"],
                          trailer_wheels=len(trailer_layout.CHAMBERS))
    else:
        if c["reduced"]:
            from layouts import bobtail_reduced

            net = bobtail_reduced.build(modulator_lag=c["modulator_lag"])
        else:
            net = _ebs_tractor(c) if c["control"] == "ebs" else bobtail.build(
                modulator_lag=c["modulator_lag"], parking=c["parking"], charging=c["charging"])
        vehicle = Vehicle("vehicle", mass=c["mass"], front_fraction=c["front_fraction"],
                          cg_height=c["cg_height"], wheelbase=c["wheelbase"], speed=c["speed"])
    if c["rig"] and c["control"] == "ebs":
        raise netsim.ParameterError("stopping.build: control='ebs' is built for the bobtail only (rig=False)")
    net.name = "stopping_" + ("rig" if c["rig"] else "tractor_trailer" if c["trailer"] else
                              "bobtail_reduced" if c["reduced"] else "bobtail")
    if c["control"] == "ebs":
        net.name += "_ebs"
    net.add(vehicle)
    right = c["surface_right"] or c["surface"]
    wheels = {}
    for w in ends:
        ch = net[f"chamber_{w}"]
        front = w in FRONT
        load = c["front_wheel_load"] if front else c["rear_wheel_load"]
        wheels[f"wheel_{w}"] = (ch, "front" if front else "rear", load,
                                c["front_inertia"] if front else c["rear_inertia"], w.endswith("r"))
    if c["trailer"]:
        for w in trailer_layout.CHAMBERS:
            ch = net[f"trailer_chamber_{w}"]
            wheels[f"trailer_wheel_{w}"] = (ch, "trailer", c["trailer_wheel_load"], c["rear_inertia"],
                                            w.startswith("r"))
    for name, (ch, port, load, inertia, is_right) in wheels.items():
        net.add(Wheel(name, surface=right if is_right else c["surface"], speed=c["speed"], radius=c["radius"],
                      inertia=inertia, brake_gain=_gain(ch, load, c["radius"], c["lock_mu"])))
        net.connect(f"{name}.road", f"vehicle.{port}")
        net.link(f"{ch.name}.force", f"{name}.push_force")
    modulators = {f"mod_{w}": [f"wheel_{w}"] for w in ends}
    if c["trailer"]:
        modulators["trailer_relay_modulator"] = [f"trailer_wheel_{w}" for w in trailer_layout.CHAMBERS]
    tanks = [n for n in ("tank", "wet_tank", "primary_tank", "secondary_tank", "trailer_tank") if n in net]
    net.meta["stopping"] = {"ends": list(ends), "modulators": modulators, "wheels": list(wheels), "tanks": tanks,
                            "control": c["control"], "surface": c["surface"], "surface_right": right,
                            "speed": c["speed"], "trailer": c["trailer"]}
    return net


def controllers(net, abs: bool = True, period: float = 1e-3, v_stop: float = 0.1, make_abs=None, **abs_params):
    """The controllers of a stop: a :class:`ThresholdABS` per modulator (if
    ``abs``; select-low over the trailer's wheels) and a
    :class:`~netsim.controllers.StopWhen` ending the run when the vehicle
    speed falls below ``v_stop`` [m/s].

    ``make_abs(net, period=..., **abs_params)``, if given, returns the ABS
    controllers instead of the ThresholdABS ones (for example
    :func:`pwm_controllers`)."""
    out = []
    if abs and make_abs is not None:
        out.extend(make_abs(net, period=period, **abs_params))
    elif abs:
        for mod, wheels in net.meta["stopping"]["modulators"].items():
            out.append(ThresholdABS(mod, wheels, period=period, **abs_params))
    out.append(StopWhen("vehicle.v", below=v_stop, period=period))
    return out


@dataclass
class StopReport:
    """Metrics of a stop (:func:`metrics`) and the run behind it."""

    distance: float          #: stopping distance from the brake application [m]
    time: float              #: stopping time from the brake application [s]
    peak_slip: float         #: largest wheel slip above the ABS cut-out speed [-]
    mean_slip: float         #: time and wheel average of the slip while braking above the cut-out speed [-]
    lockups: int             #: wheel lock-up events above the cut-out speed (slip rising through 0.9)
    air: float               #: air drawn from the tanks [kg]
    cycles: int              #: modulator exhaust cycles (all modulators)
    stopped: bool            #: the vehicle came to rest within t_end
    mean_decel: float        #: v0 / time [m/s^2]
    ideal_distance: float    #: friction-limited stop v0^2 / (2 mu_peak g) (split: mean of the sides' peaks) [m]
    result: netsim.Result = field(repr=False)
    t_apply: float = 0.0     #: brake application time the distance and time are counted from [s]

    #: units of :meth:`row`'s values ("-": dimensionless, "" for counts and flags)
    UNITS = {"distance": "m", "time": "s", "peak_slip": "-", "mean_slip": "-", "lockups": "", "air": "kg",
             "cycles": "", "stopped": "", "mean_decel": "m/s^2", "ideal_distance": "m"}

    def summary(self) -> str:
        """The metrics with their units: SI, with feet, g and litres of free air
        (at 1.204 kg/m^3, 20 degC) beside.

        >>> import numpy as np
        >>> r = StopReport(34.98, 3.012, 0.21, 0.12, 0, 0.0286, 12, True, 7.38, 21.5,
        ...                result=None, t_apply=0.1)
        >>> print(r.summary())
        stop from the brake application at t = 0.1 s: distance 34.98 m (114.8 ft), time 3.012 s, mean deceleration 7.38 m/s^2 (0.75 g)
        ideal (friction-limited) distance 21.5 m; peak slip 0.210, mean slip 0.120, 0 lock-ups, 12 modulator cycles
        air drawn from the tanks 28.6 g (23.8 L of free air at 1.204 kg/m^3); stopped: yes
        """
        return (f"stop from the brake application at t = {self.t_apply:g} s: distance {self.distance:.2f} m "
                f"({self.distance / 0.3048:.1f} ft), time {self.time:.3f} s, mean deceleration "
                f"{self.mean_decel:.2f} m/s^2 ({self.mean_decel / G:.2f} g)\n"
                f"ideal (friction-limited) distance {self.ideal_distance:.1f} m; peak slip {self.peak_slip:.3f}, "
                f"mean slip {self.mean_slip:.3f}, {self.lockups} lock-ups, {self.cycles} modulator cycles\n"
                f"air drawn from the tanks {self.air * 1e3:.1f} g ({self.air / 1.204 * 1e3:.1f} L of free air "
                f"at 1.204 kg/m^3); stopped: {'yes' if self.stopped else 'no'}")

    def row(self) -> dict:
        """The metrics as a dict (no result)."""
        return {k: getattr(self, k) for k in ("distance", "time", "peak_slip", "mean_slip", "lockups", "air",
                                               "cycles", "stopped", "mean_decel", "ideal_distance")}


def ideal_stop(speed: float, mu: float) -> float:
    """Friction-limited stopping distance ``v^2 / (2 mu g)`` [m].

    >>> round(ideal_stop(80 / 3.6, 1.17), 1)
    21.5
    """
    return speed ** 2 / (2.0 * mu * G)


def ideal_for(speed: float, surface: str, surface_right: str | None = None) -> float:
    """Friction-limited stop [m] on a surface, or on split friction with each
    side at its own peak friction carrying half the weight:
    ``v^2 / (2 g (mu_left + mu_right) / 2)``.

    >>> round(ideal_for(80 / 3.6, "dry", "ice"), 1)
    41.3
    """
    from components.tyre import peak_friction, surface as coeffs

    mu = 0.5 * (peak_friction(*coeffs(surface))[1] + peak_friction(*coeffs(surface_right or surface))[1])
    return ideal_stop(speed, mu)


def metrics(net, res: netsim.Result, t_apply: float, v_cut: float = 1.5) -> StopReport:
    """Stopping distance and time, slip, lock-ups, air and modulator cycles of a stop.

    Parameters
    ----------
    net : netsim.Network
        A :func:`build` network.
    res : netsim.Result
        Its run (from :func:`run` or ``net.simulate``).
    t_apply : float
        Time of the brake application [s].
    v_cut : float
        Slip statistics only above this vehicle speed [m/s] (the ABS cut-out).
    """
    info = net.meta["stopping"]
    t, v = res.time, res["vehicle.v"]
    after = t >= t_apply
    stopped = res.stats.get("stopped_at") is not None
    t_stop = float(t[-1])
    s_apply = float(np.interp(t_apply, t, res["vehicle.s"]))
    active = after & (v > v_cut)
    slips = np.array([res[f"{w}.slip"] for w in info["wheels"]])
    peak = float(slips[:, active].max()) if active.any() else 0.0
    mean = float(slips[:, active].mean()) if active.any() else 0.0
    lock = 0
    for s in slips:
        hi = (s > 0.9) & active
        lock += int(np.count_nonzero(hi[1:] & ~hi[:-1]) + (1 if hi[0] else 0))
    air = 0.0
    for tank in info["tanks"]:
        m = res[f"{tank}.m"]
        air += float(m[0] - m[-1])
    cycles = 0
    for name, (times, values) in getattr(res, "commands", {}).items():
        if name.endswith(".exhaust"):
            cycles += int(np.count_nonzero((values[1:] > 0.5) & (values[:-1] < 0.5)))
    v0 = float(np.interp(t_apply, t, v))
    return StopReport(distance=float(res["vehicle.s"][-1]) - s_apply, time=t_stop - t_apply, peak_slip=peak,
                      mean_slip=mean, lockups=lock, air=air, cycles=cycles, stopped=stopped,
                      mean_decel=v0 / (t_stop - t_apply) if t_stop > t_apply else 0.0,
                      ideal_distance=ideal_for(v0, info["surface"], info["surface_right"]), result=res,
                      t_apply=float(t_apply))


def run(abs: bool = True, t_end: float = 12.0, t_apply: float = 0.1, output_step: float = 1e-3,
        period: float = 1e-3, abs_params: dict | None = None, rtol: float = 1e-6, make_abs=None,
        **overrides) -> StopReport:
    """Build, brake fully at ``t_apply`` and stop; returns the :class:`StopReport`.

    With ``control="pneumatic"`` the foot valve's pedal steps to full travel;
    with ``control="ebs"`` an :class:`EBSController` commands full pressure
    (the tank pressure) on both axle valves instead. ``make_abs``: see
    :func:`controllers` (default: a :class:`ThresholdABS` per modulator).
    """
    net = build(**overrides)
    ctrls = controllers(net, abs=abs, period=period, make_abs=make_abs, **(abs_params or {}))
    inputs = {}
    if "apply" in net:
        inputs["apply.opening"] = netsim.signals.Step(t_apply, 0.0, 1.0)
    elif net.meta["stopping"]["control"] == "ebs":
        p_max = net["primary_tank"].params.pressure
        ctrls.append(EBSController(["ebs_front", "ebs_rear"], demand=lambda t: 1.0 if t >= t_apply else 0.0,
                                   p_max=p_max, period=period))
    else:
        inputs["foot_valve.pedal"] = netsim.signals.Step(t_apply, 0.0, 1.0)
    res = net.simulate(t_end=t_end, output_step=output_step, inputs=inputs, controllers=ctrls, rtol=rtol)
    return metrics(net, res, t_apply)


SCENARIOS = {
    "dry-abs": dict(description="80 km/h, dry asphalt, full brake, ABS", run=dict(surface="dry", abs=True)),
    "dry-no-abs": dict(description="80 km/h, dry asphalt, full brake, no ABS", run=dict(surface="dry", abs=False)),
    "ice-abs": dict(description="80 km/h, ice, full brake, ABS", run=dict(surface="ice", abs=True, t_end=60.0)),
    "ice-no-abs": dict(description="80 km/h, ice, full brake, no ABS", run=dict(surface="ice", abs=False, t_end=60.0)),
    "split-abs": dict(description="80 km/h, dry left / ice right, ABS",
                      run=dict(surface="dry", surface_right="ice", abs=True, t_end=30.0)),
    "split-no-abs": dict(description="80 km/h, dry left / ice right, no ABS",
                         run=dict(surface="dry", surface_right="ice", abs=False, t_end=30.0)),
    "trailer-dry-abs": dict(description="tractor + loaded trailer, 80 km/h, dry, ABS",
                            run=dict(trailer=True, surface="dry", abs=True)),
    "trailer-dry-no-abs": dict(description="tractor + loaded trailer, 80 km/h, dry, no ABS",
                               run=dict(trailer=True, surface="dry", abs=False)),
    "ebs-dry-abs": dict(description="80 km/h, dry, EBS axle valves instead of the pneumatic control, ABS",
                        run=dict(control="ebs", surface="dry", abs=True)),
    "trailer-wet-abs": dict(description="tractor + loaded trailer, 80 km/h, wet asphalt, ABS",
                            run=dict(trailer=True, surface="wet", abs=True)),
    "trailer-wet-no-abs": dict(description="tractor + loaded trailer, 80 km/h, wet asphalt, no ABS",
                               run=dict(trailer=True, surface="wet", abs=False)),
    "rig-ice-abs": dict(description="two-wheel-end rig, 80 km/h, ice, ABS",
                        run=dict(rig=True, surface="ice", abs=True, t_end=60.0)),
    "rig-ice-no-abs": dict(description="two-wheel-end rig, 80 km/h, ice, no ABS",
                           run=dict(rig=True, surface="ice", abs=False, t_end=60.0)),
}
"""Named stops: ``run(**SCENARIOS[name]["run"])``. An 80 km/h stop on ice
lasts about 45 s of simulated time: minutes of wall time on the two-wheel-end
rig, much longer on the bobtail (the ``ice-*`` and ``split-*`` entries)."""


# --------------------------------------------------------------------------- a wheel-end pressure loop
MODES = {"build": (0.0, 0.0), "hold": (1.0, 0.0), "exhaust": (1.0, 1.0)}
"""The ABS modulator's modes as its solenoid inputs ``(hold, exhaust)``
(:class:`~components.SolenoidModulator`)."""


def wheel_end(net, end: str, supply_pressure: float) -> netsim.Network:
    """One wheel end of a :func:`build` network on its own: a
    :class:`~components.Supply` ``delivery`` at ``supply_pressure`` [Pa,
    absolute] (the foot / relay valve's delivery during a full application;
    an input, ``delivery.pressure``) feeding copies of the network's modulator
    ``mod_<end>``, its hose ``hose_<end>`` if it has one (the full bobtail; the
    reduced one has none) and chamber ``chamber_<end>`` (same parameters,
    renamed ``mod``, ``hose``, ``chamber``); exhaust to ``atm``.

    The chamber's push-rod force drives the wheel only through a one-way
    signal link in the stopping network, so the pneumatic wheel end on its
    own has the same equations as inside it, with the upstream pressure
    frozen.

    >>> net = build(reduced=True)
    >>> we = wheel_end(net, "fl", 700e3)
    >>> we.state_names
    ('mod.s_supply', 'mod.s_exhaust', 'chamber.p', 'chamber.m', 'chamber.x', 'chamber.v')
    """
    from components import BrakeChamber, Line, SolenoidModulator, Supply

    if f"mod_{end}" not in net or f"chamber_{end}" not in net:
        raise netsim.ParameterError(f"wheel_end: network {net.name!r} has no mod_{end} / chamber_{end}")
    if not (math.isfinite(supply_pressure) and supply_pressure > 101325.0):
        raise netsim.ParameterError(f"wheel_end: supply_pressure must be an absolute pressure above atmospheric "
                                    f"[Pa], not {supply_pressure!r}")
    ch = net[f"chamber_{end}"]
    we = netsim.Network(f"wheel_end_{end}")
    we.add(Supply("delivery", pressure=float(supply_pressure), temperature=ch.params.temperature))
    we.add(SolenoidModulator("mod", **net[f"mod_{end}"].params.model_dump()))
    we.add(BrakeChamber("chamber", **ch.params.model_dump()))
    we.add(Atmosphere("atm", temperature=ch.params.temperature))
    we.connect("delivery.port", "mod.supply")
    we.connect("mod.exhaust", "atm.port")
    if f"hose_{end}" in net:
        hose = net[f"hose_{end}"].params.model_dump(exclude_unset=True)
        we.add(Line("hose", **hose))
        we.connect("mod.delivery", "hose.a")
        we.connect("hose.b", "chamber.port")
    else:
        we.connect("mod.delivery", "chamber.port")
    return we


@dataclass
class ModePlant:
    """One mode of a wheel end linearized at a chamber pressure (:func:`mode_plants`)."""

    mode: str                   #: "build", "hold" or "exhaust"
    pressure: float             #: chamber pressure of the point [Pa, absolute]
    rate: float                 #: chamber pressure rate dp/dt at the point with the mode's valves open [Pa/s]
    pressure_pole: float        #: d(dp/dt)/dp of the linearization [1/s] (0: the pressure integrates)
    system: object = field(repr=False)   #: the control.StateSpace from netsim's linearize (input delivery.pressure)
    warnings: list = field(default_factory=list, repr=False)  #: its linearization warnings

    @property
    def time_constant(self) -> float:
        """``-1 / pressure_pole`` [s] (inf for an integrating pressure)."""
        return -1.0 / self.pressure_pole if self.pressure_pole < 0 else math.inf


def mode_plants(we: netsim.Network, pressure: float, settle: float = 1.0) -> dict[str, ModePlant]:
    """The wheel end :func:`wheel_end` linearized in each of its :data:`MODES`
    with the chamber at rest at ``pressure`` [Pa, absolute].

    The point: the chamber is filled from a supply *at* ``pressure`` for
    ``settle`` seconds (the pressure equalizes and the piston comes to rest on
    the brake; the chamber gas keeps the temperature of its adiabatic fill),
    then the supply is set back to the wheel end's ``delivery`` pressure and
    the diaphragms to the mode's targets (fully open or closed; the
    solenoids' lag is a state of the linear model). In hold this point is an
    equilibrium; in build and exhaust it is a point of a trajectory (the
    linearization warns so), and ``rate`` is the mode's pressure rate there.

    Because the modulator's orifice flows are linear in the diaphragm opening,
    ``rate`` is also the exact one-sided gain from the opening (0 -> 1) to
    dp/dt; the linearization's own entry for it is the mean of the slopes
    on either side of the diaphragm's stop (it warns of a kink), half of it.

    On a wheel end with a hose (the full bobtail's) the chamber's rate at the
    instant the diaphragm opens is about zero: the air has to cross the hose
    first. The reduced wheel end has no hose (its fitted modulator areas
    carry the hose's restriction), so its rates are the design's.

    Returns
    -------
    dict
        ``{mode: ModePlant}``.
    """
    import warnings

    from netsim.linearize import OperatingPoint

    p_s = we["delivery"].params.pressure
    if not (math.isfinite(pressure) and 101325.0 < pressure < p_s):
        raise netsim.ParameterError(f"mode_plants: pressure must lie between atmospheric and the delivery pressure "
                                    f"({p_s:.0f} Pa), not {pressure!r}")
    asm = we.assemble()
    fill = we.simulate(settle, output_step=settle / 100, inputs={"delivery.pressure": float(pressure)})
    x_rest = fill.states[-1].copy()
    ip = asm.state_index["chamber.p"]
    out = {}
    for mode, (hold, exhaust) in MODES.items():
        x = x_rest.copy()
        x[asm.state_index["mod.s_supply"]] = 1.0 - hold
        x[asm.state_index["mod.s_exhaust"]] = exhaust
        u = asm.u0.copy()
        u[asm.input_index["mod.hold"]], u[asm.input_index["mod.exhaust"]] = hold, exhaust
        at = OperatingPoint(we, x, u, message="given, not solved")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            sys = we.linearize(["delivery.pressure"], ["chamber.p"], at=at, name=f"{we.name}_{mode}")
        out[mode] = ModePlant(mode=mode, pressure=float(x[ip]), rate=float(at.derivative[ip]),
                              pressure_pole=float(sys.A[ip, ip]), system=sys,
                              warnings=[str(w.message) for w in caught])
    return out


class PWMSlipABS(Controller):
    """Wheel-slip ABS with an inner chamber-pressure loop, realised by pulse-width
    modulation of one :class:`~components.SolenoidModulator`'s solenoids
    (``docs/tutorials/controller_design.md`` designs it).

    **Inner loop (pressure).** Every ``pwm_period`` the controller reads the
    chamber pressure ``p`` and asks for the pressure rate
    ``r = gain * (p_demand - p)`` [Pa/s]. The modulator in hold keeps the
    chamber pressure (it integrates: dp/dt = 0), and a fraction ``d`` of a
    PWM period in build (exhaust) changes it on average by ``d`` times the
    build (exhaust) rate, so the duty is ``d = r / build_rate`` for ``r > 0``
    and ``r / exhaust_rate`` for ``r < 0`` (``build_rate``, ``exhaust_rate``
    the magnitudes of the mode rates at the design point, from
    :func:`mode_plants`), clipped to [-1, 1] and rounded to whole samples:
    the first ``n = round(|d| N)`` of the period's ``N = pwm_period /
    period`` samples in build (or exhaust), the rest in hold. The linearized
    loop is then ``gain / (s (lag s + 1))`` times the PWM's delay (about half
    a period): crossover about ``gain`` [rad/s]. The pressure settles to
    within the duty's resolution, a pressure error of about
    ``rate / (2 N gain)`` (a pulse of one sample).

    **Outer loop (slip).** Without ``demand``, the controller passes the
    driver's pressure through (build) until a wheel's slip exceeds
    ``slip_on``; from then on (until the vehicle is below ``v_min``) the
    pressure demand is a PI on the slip error ``e = slip_target - slip``
    (select-low: the largest slip of ``wheels``)::

        p_demand = p_i + kp * (v / v_ref) * e,   dp_i/dt = ki * (v / v_ref) * e

    with the integral started at the measured pressure (bumpless) and held
    within ``[p_atm, p + windup]`` (anti-windup: the demand cannot run away
    above a pressure the modulator is not reaching). The slip plant's gain
    from chamber pressure to slip rate falls as 1/v (``dslip/dt = r dT/dp /
    (J v) dp``), so the gains are scheduled with v to keep the crossover.

    With ``demand`` (a callable ``demand(t)`` [Pa, absolute]) the controller is
    a pure pressure controller (an EBS wheel-end loop) and reads no wheel.

    Parameters
    ----------
    modulator : str
        The SolenoidModulator (its ``hold`` and ``exhaust`` inputs are set).
    chamber : str
        The chamber whose pressure ``<chamber>.p`` is read [Pa].
    build_rate, exhaust_rate : float
        Magnitudes of the chamber pressure rate in build and in exhaust at
        the design point [Pa/s] (> 0).
    gain : float
        Pressure-loop gain [1/s] (> 0): requested rate per pressure error.
    wheels : str or sequence of str, optional
        Wheel(s) whose ``slip`` is read (the slip loop). Not with ``demand``.
    demand : callable, optional
        Pressure demand ``demand(t)`` [Pa, absolute] (the pressure loop alone).
    vehicle : str
        Vehicle component (its speed ``v`` is read) [default "vehicle"].
    period : float
        Sample period [s] (the ECU loop; default 1 ms).
    pwm_period : float
        PWM period [s], a whole number of sample periods (default 10 ms).
    slip_target, slip_on : float
        Slip set-point and the slip that starts the slip loop [-];
        ``0 < slip_target <= slip_on < 1``.
    kp, ki : float
        Slip-loop gains at ``v_ref``: [Pa] per unit slip and [Pa/s] per unit slip (>= 0, kp + ki > 0);
        the defaults are the design of ``docs/tutorials/controller_design.md``.
    v_ref : float
        Speed at which ``kp`` and ``ki`` hold [m/s].
    v_min : float
        Cut-out speed [m/s]: below it the driver's pressure passes (build).
    windup : float
        Anti-windup margin of the slip integral above the measured pressure [Pa].
    p_atm : float
        Atmospheric pressure [Pa].

    Attributes
    ----------
    cycles : int
        Exhaust pulses started in the run (as ``ThresholdABS.cycles``).
    active : bool
        The slip loop is engaged.

    Examples
    --------
    A pressure demand of 400 kPa (absolute) with the chamber at 300 kPa asks
    for 40 1/s x 100 kPa = 4 MPa/s, half the 8 MPa/s build rate: 5 of the 10
    samples of the PWM period in build, the other 5 in hold.

    >>> c = PWMSlipABS("mod_fl", "chamber_fl", build_rate=8e6, exhaust_rate=9e6, gain=40.0,
    ...                demand=lambda t: 400e3)
    >>> [c.step(k * 1e-3, {"chamber_fl.p": 300e3})["mod_fl.hold"] for k in range(10)]
    [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    """

    def __init__(self, modulator: str, chamber: str, build_rate: float, exhaust_rate: float, gain: float,
                 wheels=None, demand=None, vehicle: str = "vehicle", period: float = 1e-3,
                 pwm_period: float = 10e-3, slip_target: float = 0.12, slip_on: float = 0.12,
                 kp: float = 8e5, ki: float = 4e6, v_ref: float = 20.0, v_min: float = 1.5,
                 windup: float = 30e3, p_atm: float = 101325.0):
        from netsim.errors import InputError

        who = f"PWMSlipABS {modulator!r}"
        for k, v in dict(build_rate=build_rate, exhaust_rate=exhaust_rate, gain=gain, period=period,
                         pwm_period=pwm_period, v_ref=v_ref, p_atm=p_atm).items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"{who}: {k} must be a finite positive number, not {v!r}")
        for k, v in dict(kp=kp, ki=ki, v_min=v_min, windup=windup).items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise InputError(f"{who}: {k} must be a finite number >= 0, not {v!r}")
        n = pwm_period / period
        if abs(n - round(n)) > 1e-9 * n or round(n) < 1:
            raise InputError(f"{who}: pwm_period ({pwm_period} s) must be a whole number of sample periods "
                             f"({period} s)")
        if (wheels is None) == (demand is None):
            raise InputError(f"{who}: give exactly one of wheels= (slip control) or demand= (pressure control)")
        if demand is not None and not callable(demand):
            raise InputError(f"{who}: demand must be a callable demand(t) [Pa, absolute]")
        if wheels is not None:
            wheels = (wheels,) if isinstance(wheels, str) else tuple(wheels)
            if not wheels:
                raise InputError(f"{who}: give at least one wheel")
            if not 0.0 < slip_target <= slip_on < 1.0:
                raise InputError(f"{who}: need 0 < slip_target ({slip_target}) <= slip_on ({slip_on}) < 1")
            if kp + ki <= 0:
                raise InputError(f"{who}: the slip loop needs kp > 0 or ki > 0")
        self.modulator, self.chamber, self.vehicle = modulator, chamber, vehicle
        self.wheels, self.demand = wheels, demand
        self.build_rate, self.exhaust_rate, self.gain = float(build_rate), float(exhaust_rate), float(gain)
        self.period, self.pwm_period, self.n_pwm = float(period), float(pwm_period), int(round(n))
        self.slip_target, self.slip_on, self.kp, self.ki = slip_target, slip_on, kp, ki
        self.v_ref, self.v_min, self.windup, self.p_atm = v_ref, v_min, windup, p_atm
        reads = [f"{chamber}.p"]
        if wheels is not None:
            reads += [f"{vehicle}.v"] + [f"{w}.slip" for w in wheels]
        self.reads = tuple(reads)
        self.sets = (f"{modulator}.hold", f"{modulator}.exhaust")
        self.reset()

    @property
    def name(self):
        return f"PWMSlipABS[{self.modulator}]"

    def reset(self):
        self.k = 0               # sample index in the PWM period
        self.pulse = 0           # samples of the period in the pulse's mode
        self.pulse_mode = "hold"
        self.active = False      # slip loop engaged
        self.p_i = self.p_atm    # slip-loop integral (a pressure)
        self.cycles = 0
        self.mode = "build"
        self.p_demand = math.nan

    def _pressure_demand(self, t, values, p):
        """The pressure demand [Pa] of this PWM period, or None for pass-through (build)."""
        if self.demand is not None:
            return float(self.demand(t))
        v = values[f"{self.vehicle}.v"]
        slip = max(values[f"{w}.slip"] for w in self.wheels)
        if v < self.v_min:
            self.active = False
            return None
        if not self.active:
            if slip <= self.slip_on:
                return None
            self.active, self.p_i = True, p          # bumpless: the integral starts at the pressure
        scale = max(v, self.v_min) / self.v_ref
        e = self.slip_target - slip
        self.p_i = min(max(self.p_i + self.ki * scale * e * self.pwm_period, self.p_atm), p + self.windup)
        return max(self.p_i + self.kp * scale * e, self.p_atm)

    def step(self, t, values):
        p = values[f"{self.chamber}.p"]
        if self.k == 0:
            dem = self._pressure_demand(t, values, p)
            self.p_demand = math.nan if dem is None else dem
            if dem is None:
                self.pulse_mode, self.pulse = "build", self.n_pwm
            else:
                r = self.gain * (dem - p)
                d = r / self.build_rate if r > 0 else r / self.exhaust_rate
                self.pulse = min(int(round(abs(d) * self.n_pwm)), self.n_pwm)
                self.pulse_mode = "build" if d > 0 else "exhaust"
        mode = self.pulse_mode if self.k < self.pulse else "hold"
        if mode == "exhaust" and self.mode != "exhaust":
            self.cycles += 1
        self.mode = mode
        self.k = (self.k + 1) % self.n_pwm
        hold, exhaust = MODES[mode]
        return {f"{self.modulator}.hold": hold, f"{self.modulator}.exhaust": exhaust}


def pwm_controllers(net, period: float = 1e-3, rates: dict | None = None, gain: float = 40.0, **params):
    """A :class:`PWMSlipABS` per wheel end of a bobtail :func:`build` network
    (``make_abs=`` of :func:`controllers` and :func:`run`).

    ``rates`` maps each end (``"fl"``, ...) or axle (``"front"``, ``"rear"``)
    to its ``(build_rate, exhaust_rate)`` [Pa/s]; ``params`` are passed to
    every controller (``pwm_period``, ``slip_target``, ``kp``, ...).
    """
    from netsim.errors import InputError

    if net.meta["stopping"]["trailer"]:
        raise InputError("pwm_controllers: built for the bobtail's four wheel ends (trailer=False)")
    if not rates:
        raise InputError("pwm_controllers: give rates={end or axle: (build_rate, exhaust_rate)} [Pa/s]")
    out = []
    for end in net.meta["stopping"]["ends"]:
        axle = "front" if end in FRONT else "rear"
        r = rates.get(end, rates.get(axle))
        if r is None:
            raise InputError(f"pwm_controllers: no rates for {end!r} (nor its axle {axle!r})")
        out.append(PWMSlipABS(f"mod_{end}", f"chamber_{end}", r[0], r[1], gain, wheels=f"wheel_{end}",
                              period=period, **params))
    return out
