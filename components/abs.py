"""Brake controllers for ``net.simulate(..., controllers=[...])``: a threshold
ABS per modulator and an EBS-style electronic pressure controller.

They follow the protocol of :mod:`netsim.controllers` (``period``, ``reads``,
``sets``, ``step(t, values)``, ``reset()``) and hold their own logic state,
reset at the start of every run.
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

from netsim.controllers import Controller
from netsim.errors import InputError

__all__ = ["ThresholdABS", "EBSController", "BUILD", "HOLD", "EXHAUST"]

BUILD, HOLD, EXHAUST = 1, 0, -1
"""Modulator phases (the three-state command convention of ``Modulator``)."""

_SOLENOIDS = {BUILD: (0.0, 0.0), HOLD: (1.0, 0.0), EXHAUST: (1.0, 1.0)}  # (hold, exhaust)


class ThresholdABS(Controller):
    """Threshold ABS for one modulator: the build / hold / exhaust cycle.

    The controller watches the wheel(s) behind a modulator (several wheels:
    select-low, the wheel with the largest slip and deceleration decides) and
    drives the modulator's ``hold`` and ``exhaust`` solenoids
    (``SolenoidModulator``, ``TrailerRelayModulator``: build = (0, 0), hold =
    (1, 0), exhaust = (1, 1)). One sample every ``period``:

    1. **build** (pass-through, the driver's pressure): when the slip exceeds
       ``slip_exhaust`` while the wheel still decelerates (a wheel that
       already re-accelerates is recovering), or the wheel's circumferential
       deceleration exceeds
       ``decel_exhaust`` with a slip above ``slip_min`` (a wheel running into
       lock decelerates much faster than any vehicle can), go to **exhaust**;
    2. **exhaust** (pressure falls): when the wheel turns from decelerating
       to re-accelerating (deceleration below 0), go to **hold**;
    3. **hold**: back to **exhaust** if the slip exceeds ``slip_exhaust``
       again; when the slip is below ``slip_reapply`` and the wheel no longer
       accelerates strongly (deceleration above ``-accel_hold``), go to
       **stepped build**: ``build_pulse`` seconds of build, ``hold_pulse`` of
       hold, repeated (the pressure climbs slowly back towards the friction
       peak), until step 1 triggers again.

    Below ``v_min`` (vehicle speed) the controller is inactive (build): ABS
    hands over to the driver at walking speed, where the slip is ill-defined.
    The defaults are assumed, typical of truck ABS logic (Bosch's threshold
    concept with the thresholds set for heavy-vehicle wheel dynamics).

    Parameters
    ----------
    modulator : str
        Modulator component name (its ``hold`` and ``exhaust`` inputs are set).
    wheels : str or sequence of str
        Wheel component name(s) (their ``slip`` and ``decel`` are read).
    vehicle : str
        Vehicle component name (its speed ``v`` is read).
    period : float
        Sample period [s] (1 ms, the seed's ECU loop).
    slip_exhaust, slip_reapply, slip_min : float
        Slip thresholds [-].
    decel_exhaust, accel_hold : float
        Wheel circumferential deceleration / acceleration thresholds [m/s^2].
    build_pulse, hold_pulse : float
        Stepped-build pulse and pause [s].
    v_min : float
        ABS cut-out speed [m/s].

    Attributes
    ----------
    phase : int
        The current phase (``BUILD``, ``HOLD``, ``EXHAUST``).
    cycles : int
        Number of exhaust phases started in the run.

    Examples
    --------
    >>> abs_fl = ThresholdABS("mod_fl", "wheel_fl")
    >>> abs_fl.step(0.0, {"vehicle.v": 20.0, "wheel_fl.slip": 0.02, "wheel_fl.decel": 5.0})
    {'mod_fl.hold': 0.0, 'mod_fl.exhaust': 0.0}
    >>> abs_fl.step(0.001, {"vehicle.v": 20.0, "wheel_fl.slip": 0.3, "wheel_fl.decel": 40.0})
    {'mod_fl.hold': 1.0, 'mod_fl.exhaust': 1.0}
    >>> abs_fl.cycles
    1
    """

    def __init__(self, modulator: str, wheels: str | Sequence[str], vehicle: str = "vehicle",
                 period: float = 1e-3, slip_exhaust: float = 0.2, slip_reapply: float = 0.08,
                 slip_min: float = 0.1, decel_exhaust: float = 30.0, accel_hold: float = 5.0,
                 build_pulse: float = 4e-3, hold_pulse: float = 0.03, v_min: float = 1.5):
        self.modulator = modulator
        self.wheels = (wheels,) if isinstance(wheels, str) else tuple(wheels)
        if not self.wheels:
            raise InputError(f"ThresholdABS {modulator!r}: give at least one wheel")
        for k, v in dict(period=period, slip_exhaust=slip_exhaust, decel_exhaust=decel_exhaust,
                         build_pulse=build_pulse, hold_pulse=hold_pulse).items():
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"ThresholdABS {modulator!r}: {k} must be positive, not {v!r}")
        if not 0 <= slip_reapply < slip_exhaust:
            raise InputError(f"ThresholdABS {modulator!r}: need 0 <= slip_reapply ({slip_reapply}) "
                             f"< slip_exhaust ({slip_exhaust})")
        if not slip_exhaust < 1.0:  # slip is at most 1 (locked wheel): the exhaust trigger could never fire
            raise InputError(f"ThresholdABS {modulator!r}: slip_exhaust must be below 1 (a locked wheel), "
                             f"not {slip_exhaust!r}")
        for k, v in dict(slip_min=slip_min, accel_hold=accel_hold, v_min=v_min).items():
            if not (math.isfinite(v) and v >= 0):
                raise InputError(f"ThresholdABS {modulator!r}: {k} must be a finite number >= 0, not {v!r}")
        self.vehicle = vehicle
        self.period = float(period)
        self.slip_exhaust, self.slip_reapply, self.slip_min = slip_exhaust, slip_reapply, slip_min
        self.decel_exhaust, self.accel_hold = decel_exhaust, accel_hold
        self.build_pulse, self.hold_pulse, self.v_min = build_pulse, hold_pulse, v_min
        self.reads = (f"{vehicle}.v",) + tuple(f"{w}.{q}" for w in self.wheels for q in ("slip", "decel"))
        self.sets = (f"{modulator}.hold", f"{modulator}.exhaust")
        self.reset()

    @property
    def name(self):
        return f"ThresholdABS[{self.modulator}]"

    def reset(self):
        self.phase = BUILD
        self.stepped = False   # in the stepped build after a first cycle
        self.t_phase = -math.inf
        self.cycles = 0

    def _go(self, phase, t):
        if phase == EXHAUST and self.phase != EXHAUST:
            self.cycles += 1
        if phase != self.phase:
            self.t_phase = t
        self.phase = phase

    def step(self, t, values):
        v = values[f"{self.vehicle}.v"]
        slip = max(values[f"{w}.slip"] for w in self.wheels)
        decel = max(values[f"{w}.decel"] for w in self.wheels)
        eps = 1e-9
        if v < self.v_min:
            self._go(BUILD, t)
            self.stepped = False
        elif self.phase == EXHAUST:
            if decel < 0.0:  # the wheel has turned from decelerating to re-accelerating
                self._go(HOLD, t)
        else:
            # a wheel that is already re-accelerating (decel < 0) is recovering: no new exhaust
            lock = (slip > self.slip_exhaust and decel > 0.0) or (decel > self.decel_exhaust and slip > self.slip_min)
            if lock:
                self._go(EXHAUST, t)
                self.stepped = True
            elif self.phase == HOLD and not self.stepped:
                self._go(BUILD, t)
            elif self.phase == HOLD and slip < self.slip_reapply and decel > -self.accel_hold:
                if t - self.t_phase >= self.hold_pulse - eps or self.t_phase < 0:
                    self._go(BUILD, t)
            elif self.phase == BUILD and self.stepped and t - self.t_phase >= self.build_pulse - eps:
                self._go(HOLD, t)
        hold, exhaust = _SOLENOIDS[self.phase]
        return {f"{self.modulator}.hold": hold, f"{self.modulator}.exhaust": exhaust}


class EBSController(Controller):
    """EBS-style electronic brake control: the driver's demand as a signal,
    turned into pressure commands of electro-pneumatic axle valves.

    In an EBS the brake pedal is a sensor: the ECU reads the demand and
    commands each axle's pressure-control valve electrically, so the
    pneumatic control line (foot valve -> relay valve) and its delay are
    gone; the pneumatic circuit stays as a back-up. Every ``period`` the
    controller computes each valve's target

    .. math:: p_{target} = p_{atm} + d(t)\\, k_i\\, (p_{max} - p_{atm})

    (``d`` the demand in [0, 1], ``k_i`` the axle's share: a brake force
    distribution) and, with ``ki > 0`` and a pressure sensor ``sensors[i]``,
    adds an integral correction of the measured error (the ECU's pressure
    loop around the valve), clipped to ``[p_atm, p_max]``.

    Parameters
    ----------
    valves : sequence of str
        Valve component names (their ``command`` input is set, [Pa] absolute:
        ``ProportionalValve``).
    demand : callable
        ``demand(t)`` in [0, 1]: the driver's brake demand (pedal sensor).
    p_max : float
        Pressure at full demand [Pa], absolute.
    shares : sequence of float, optional
        Per-valve factor ``k_i`` (default 1).
    sensors : sequence of str, optional
        Per-valve measured pressure signal (e.g. ``"ebs_rear_tee.p"``).
    ki : float
        Integral gain of the pressure loop [1/s] (0: open loop).
    period : float
        Sample period [s].
    p_atm : float
        Atmospheric pressure [Pa].

    Examples
    --------
    >>> ebs = EBSController(["v1"], demand=lambda t: 0.5, p_max=901325.0)
    >>> ebs.step(0.0, {})
    {'v1.command': 501325.0}
    """

    def __init__(self, valves: Sequence[str], demand: Callable[[float], float], p_max: float,
                 shares: Sequence[float] | None = None, sensors: Sequence[str] | None = None,
                 ki: float = 0.0, period: float = 1e-3, p_atm: float = 101325.0):
        self.valves = (valves,) if isinstance(valves, str) else tuple(valves)
        if not self.valves:
            raise InputError("EBSController: give at least one valve")
        if not callable(demand):
            raise InputError("EBSController: demand must be a callable demand(t) in [0, 1]")
        for k, v in dict(p_max=p_max, p_atm=p_atm, ki=ki, period=period).items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and (v >= 0 if k == "ki" else v > 0)):
                raise InputError(f"EBSController: {k} must be a finite {'non-negative' if k == 'ki' else 'positive'} "
                                 f"number, not {v!r}")
        if not p_max > p_atm:
            raise InputError(f"EBSController: p_max ({p_max} Pa, absolute) must be above p_atm ({p_atm} Pa)")
        if shares is not None and not all(isinstance(k, (int, float)) and math.isfinite(k) and k >= 0
                                          for k in shares):
            raise InputError(f"EBSController: shares must be finite numbers >= 0, not {list(shares)!r}")
        self.demand, self.p_max, self.p_atm = demand, float(p_max), float(p_atm)
        self.shares = tuple(shares) if shares is not None else (1.0,) * len(self.valves)
        self.sensors = tuple(sensors) if sensors is not None else ()
        if len(self.shares) != len(self.valves) or (self.sensors and len(self.sensors) != len(self.valves)):
            raise InputError("EBSController: shares and sensors need one entry per valve")
        if ki > 0 and not self.sensors:
            raise InputError("EBSController: ki > 0 needs pressure sensors")
        self.ki, self.period = float(ki), float(period)
        self.reads = self.sensors
        self.sets = tuple(f"{v}.command" for v in self.valves)
        self.reset()

    def reset(self):
        self.integral = [0.0] * len(self.valves)

    def step(self, t, values):
        d = float(self.demand(t))
        if not (math.isfinite(d) and 0.0 <= d <= 1.0):
            raise InputError(f"EBSController: demand({t:g}) = {d!r} is outside [0, 1]")
        out = {}
        for i, v in enumerate(self.valves):
            target = self.p_atm + d * self.shares[i] * (self.p_max - self.p_atm)
            if self.ki > 0:
                err = target - values[self.sensors[i]]
                self.integral[i] += self.ki * err * self.period if d > 0 else -self.integral[i]
            cmd = min(max(target + self.integral[i], self.p_atm), self.p_max)
            out[f"{v}.command"] = cmd
        return out
