"""A braked wheel end: rotational inertia, S-cam/disc brake torque from the
chamber's push-rod force, Burckhardt tyre-road friction."""

from __future__ import annotations

from typing import Any

import numpy as np

from netsim import Component, InputSpec, Parameters, PortSpec, StateSpec, VariableSpec, param
from netsim.units import INCH

from ._piston import karnopp_friction
from .tyre import burckhardt_mu, longitudinal_slip, surface

__all__ = ["Wheel", "WheelParams", "TYRE_DOMAIN"]

TYRE_DOMAIN = "tyre"
"""Port domain of the wheel-body contact (docs/architecture.md, "Port domains"):
node quantities speed [m/s] (``P``) and normal load per wheel [N] (``T``);
through quantity the longitudinal tyre force into the wheel [N] (``m``), ``H``
unused (0)."""

# default brake gain: sized so that a Type 30 chamber at 100 psi gauge
# (A_p * 100 psi - F_0 - K_s x = 12.6 kN at the push rod, BrakeChamber.type30
# at its 1.75 in stroke) with a 5.5 in slack adjuster gives 20 kN m, the torque
# that locks a 20,000 lb axle's wheel end (4536 kg, 44.5 kN) at mu = 0.9 with a
# 0.5 m tyre (assumed: brakes of a loaded axle are sized to lock near the best
# road friction at full pressure); layouts.stopping applies the same rule per axle
_SLACK = 5.5 * INCH
_GAIN = 0.9 * 4535.9 * 9.80665 * 0.5 / (12624.0 * _SLACK)


class WheelParams(Parameters):
    """Parameters of :class:`Wheel`; sources and assumptions in each field."""

    inertia: float = param(
        10.0, unit="kg m^2", gt=0.0,
        doc="Rotational inertia of the wheel end (tyre, rim, hub, drum) about its axle. Assumed 10 kg m^2: "
            "one 11R22.5 tyre on a steel rim with hub and 16.5 in drum, about 150 kg at a radius of "
            "gyration of 0.26 m; use 20 for a dual-tyre wheel end")
    radius: float = param(
        0.5, unit="m", gt=0.0,
        doc="Rolling radius. 0.5 m: about 512 revolutions per mile, typical of 11R22.5 and "
            "295/75R22.5 truck tyre data sheets (1609.3 m / (512 * 2 pi) = 0.500 m)")
    slack_length: float = param(
        _SLACK, unit="m", gt=0.0,
        doc="Slack adjuster arm length (push rod to cam axis). Default 5.5 in (0.1397 m), a common "
            "S-cam slack adjuster size (5, 5.5, 6, 6.5 in)")
    brake_gain: float = param(
        _GAIN, unit="-", gt=0.0,
        doc="Brake gain G: brake torque = G * push-rod force * slack_length (for an S-cam drum brake "
            "G = C* r_drum / (2 r_cam), C* the shoe factor; for a disc brake the caliper ratio times "
            "2 mu_pad r_eff / lever). Assumed 11.35: a Type 30 at 100 psi (12.6 kN) with a 5.5 in slack "
            "gives 20 kN m, the torque that locks a 20,000 lb axle's wheel end at mu = 0.9 on a 0.5 m tyre")
    c1: float = param(1.2801, unit="-", ge=0.0, doc="Burckhardt c1 (default dry asphalt, Burckhardt 1993)")
    c2: float = param(23.99, unit="-", gt=0.0, doc="Burckhardt c2")
    c3: float = param(0.52, unit="-", ge=0.0, doc="Burckhardt c3")
    v_eps: float = param(
        0.3, unit="m/s", gt=0.0,
        doc="Slip regularization speed: slip = (v - omega r) / sqrt(v^2 + v_eps^2) (assumed; changes "
            "the slip by less than 0.1 % above 7 m/s and makes the tyre force fade to zero at the stop)")
    stick_velocity: float = param(
        0.1, unit="rad/s", gt=0.0,
        doc="Half-width of the brake's static-friction band (Karnopp): inside it the brake holds the "
            "wheel at rest if its capacity can (assumed; 0.05 m/s at the tyre)")
    stick_time: float = param(5e-3, unit="s", gt=0.0, doc="Time constant with which a held wheel is brought to rest (assumed)")
    speed: float = param(0.0, unit="m/s", ge=0.0, doc="Initial rolling speed omega r (free rolling at the vehicle speed)")


class Wheel(Component):
    """A braked wheel end on the road (a flow element of the ``tyre`` domain).

    .. math::
        J \\dot\\omega = r F_x - T_f, \\qquad
        F_x = \\mu(\\lambda) F_z, \\qquad
        \\lambda = \\frac{v - \\omega r}{\\sqrt{v^2 + v_\\varepsilon^2}}

    with the Burckhardt friction ``mu`` (:func:`components.tyre.burckhardt_mu`),
    the body speed ``v`` and normal load per wheel ``F_z`` read from the
    ``road`` port's node (a :class:`~components.vehicle.Vehicle` axle), and
    the brake friction torque ``T_f``: a Coulomb friction of capacity

    .. math:: T_{cap} = G \\, l_s \\max(F_{rod}, 0)

    (``F_rod`` the input ``push_force``, normally linked from a chamber's
    ``force``: ``net.link("chamber_fl.force", "wheel_fl.push_force")``).
    While the wheel turns, ``T_f = T_cap sign(omega)``: it opposes the
    rotation. At rest (``|omega| < stick_velocity``) it is a static friction
    (Karnopp 1985, :func:`components._piston.karnopp_friction`): it cancels the
    tyre torque up to ``T_cap`` and brings the wheel to rest, so a braked
    wheel locks but never turns backwards.

    The tyre force enters the port as the flow into the wheel: the body
    receives ``-F_x`` (a retarding force when braking).

    Energy: ``d/dt (J omega^2 / 2) = r F_x omega - T_f omega`` and the body
    loses ``F_x v``; the states ``e_brake`` (``int T_f omega dt``, the heat in
    the brake) and ``e_tyre`` (``int F_x (v - omega r) dt``, the slip work in
    the contact patch) close the balance: the kinetic energy lost equals
    ``sum(e_brake + e_tyre)``.

    Parameters
    ----------
    name : str
    surface : str, optional
        Named road surface for the friction law (:data:`components.tyre.SURFACES`:
        ``"dry"``, ``"wet"``, ``"snow"``, ``"ice"``, ...); sets ``c1, c2, c3``.
    **params
        See :class:`WheelParams`.

    Notes
    -----
    Port ``road`` (flow, domain ``tyre``). States ``omega`` [rad/s],
    ``e_brake``, ``e_tyre`` [J]. Input ``push_force`` [N] (used only in the
    derivatives and outputs, so it may be a link target). Variables ``slip``,
    ``mu``, ``tyre_force`` [N], ``brake_torque`` [N m], ``brake_capacity``
    [N m], ``speed`` (omega r) [m/s], ``decel`` (circumferential
    deceleration ``-r domega/dt``) [m/s^2], ``normal_load`` [N].
    """

    Params = WheelParams
    ports = (PortSpec("road", "flow", "tyre contact: the vehicle body's axle node", domain=TYRE_DOMAIN),)
    states = (
        StateSpec("omega", "rad/s", "wheel angular speed", scale=10.0),
        StateSpec("e_brake", "J", "work done by the brake (heat)", scale=1e5),
        StateSpec("e_tyre", "J", "slip work of the tyre force", scale=1e5),
    )
    inputs = (InputSpec("push_force", "N", "push-rod force on the slack adjuster (negative = none)", default=0.0),)
    link_inputs = ("push_force",)  # read only by derivatives and outputs: safe as a link target (netsim.links)
    variables = (
        VariableSpec("slip", "-", "longitudinal slip (regularized)"),
        VariableSpec("mu", "-", "tyre-road friction coefficient used"),
        VariableSpec("tyre_force", "N", "longitudinal tyre force, braking positive"),
        VariableSpec("brake_torque", "N m", "brake friction torque on the wheel"),
        VariableSpec("brake_capacity", "N m", "brake torque capacity G l_s max(F_rod, 0)"),
        VariableSpec("speed", "m/s", "circumferential speed omega r"),
        VariableSpec("decel", "m/s^2", "circumferential deceleration -r domega/dt"),
        VariableSpec("normal_load", "N", "normal load on the tyre"),
    )

    def __init__(self, name: str, surface: str | None = None, **params: Any):
        if surface is not None:
            try:
                c1, c2, c3 = _surface(surface)
            except ValueError as exc:
                from netsim import ParameterError

                raise ParameterError(f"Wheel {name!r}: {exc}") from None
            params = {"c1": c1, "c2": c2, "c3": c3, **params}
        super().__init__(name, **params)

    def initial_state(self):
        p = self.params
        return {"omega": p.speed / p.radius, "e_brake": 0.0, "e_tyre": 0.0}

    @classmethod
    def compiled(cls, g):
        """The compiled whole-network kernel (:mod:`components._compiled_mech`),
        or None for a subclass with other equations."""
        from . import _compiled, _compiled_mech

        if not _compiled.same_kernels(g.cls, Wheel, ("_tyre", "_brake")):
            return None
        return _compiled_mech.wheel(g)

    @classmethod
    def _tyre(cls, g, x, P, T):
        q = g.p
        v, fz = P["road"], T["road"]
        slip = longitudinal_slip(v, x["omega"], q.radius, q.v_eps)
        mu = burckhardt_mu(slip, q.c1, q.c2, q.c3)
        return slip, mu, mu * fz

    @classmethod
    def port_flows(cls, g, x, u, P, T):
        _, _, fx = cls._tyre(g, x, P, T)
        return {"road": fx}, {"road": np.zeros_like(fx)}

    @classmethod
    def _brake(cls, g, x, u, fx):
        q = g.p
        cap = q.brake_gain * q.slack_length * np.maximum(u["push_force"], 0.0)
        tf = karnopp_friction(q.radius * fx, x["omega"], q.inertia, cap, q.stick_velocity, q.stick_time)
        return cap, tf

    @classmethod
    def derivatives(cls, g, x, u, P, T, m, H):
        q = g.p
        fx = m["road"]
        _, tf = cls._brake(g, x, u, fx)
        w = x["omega"]
        return {"omega": (q.radius * fx - tf) / q.inertia,
                "e_brake": tf * w,
                "e_tyre": fx * (P["road"] - w * q.radius)}

    @classmethod
    def outputs(cls, g, x, u, P, T, m, H):
        q = g.p
        slip, mu, fx = cls._tyre(g, x, P, T)
        cap, tf = cls._brake(g, x, u, fx)
        return {"slip": slip, "mu": mu, "tyre_force": fx, "brake_torque": tf, "brake_capacity": cap,
                "speed": x["omega"] * q.radius, "decel": -(q.radius * fx - tf) / q.inertia * q.radius,
                "normal_load": T["road"]}


_surface = surface
