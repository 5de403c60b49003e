"""Longitudinal vehicle body: mass, speed, distance and axle loads with
static and dynamic (pitch) load transfer; the node owner of the ``tyre`` domain."""

from __future__ import annotations

import numpy as np

from netsim import Component, Parameters, PortSpec, StateSpec, VariableSpec, param

from .wheel import TYRE_DOMAIN

__all__ = ["Vehicle", "VehicleParams", "G"]

G = 9.80665
"""Standard gravity [m/s^2]."""


class VehicleParams(Parameters):
    """Parameters of :class:`Vehicle`. The defaults are a bobtail 4x2 tractor (assumed)."""

    mass: float = param(8000.0, unit="kg", gt=0.0,
                        doc="Total mass (with the wheels' translating mass). Assumed 8 t: a 4x2 road tractor "
                            "without trailer (curb weights of 4x2 highway tractors are 7-9 t)")
    wheelbase: float = param(3.9, unit="m", gt=0.0, doc="Front axle to rear axle (group centre) [assumed 3.9 m]")
    cg_height: float = param(1.0, unit="m", ge=0.0, doc="Height of the centre of gravity (assumed 1.0 m for a bobtail tractor)")
    front_fraction: float = param(0.6, unit="-", gt=0.0, lt=1.0,
                                  doc="Static fraction of the weight on the front axle (assumed 0.6 for a bobtail tractor: "
                                      "4.8 t steer, 3.2 t drive)")
    trailer_fraction: float = param(0.0, unit="-", ge=0.0, lt=1.0,
                                    doc="Static fraction of the weight on the trailer axles (with trailer=True)")
    front_wheels: int = param(2, unit="-", ge=1, doc="Wheel components on the front port (they share the axle load)")
    rear_wheels: int = param(2, unit="-", ge=1, doc="Wheel components on the rear port")
    trailer_wheels: int = param(4, unit="-", ge=1, doc="Wheel components on the trailer port")
    pitch_lag: float = param(0.1, unit="s", gt=0.0,
                             doc="Time constant of the dynamic load transfer (suspension pitch; assumed 0.1 s). "
                                 "It also breaks the algebraic loop load -> tyre force -> deceleration -> load")
    speed: float = param(0.0, unit="m/s", ge=0.0, doc="Initial speed")
    trailer: bool = param(False, unit="-", doc="Add a third axle group 'trailer' (tractor-semitrailer as one rigid body)")


class Vehicle(Component):
    """A rigid vehicle body in straight-line motion carrying its wheels.

    Ports ``front``, ``rear`` (and ``trailer`` with ``trailer=True``): volume
    ports of the ``tyre`` domain, each the node of one axle group: the node
    quantities are the body speed ``v`` [m/s] and the normal load per wheel
    [N]; the wheels' tyre forces are summed into it like mass flows.

    .. math::
        M \\dot v = -\\sum F_{x,i}, \\qquad \\dot s = v, \\qquad
        \\tau_p \\dot a_f = \\dot v - a_f

    Axle loads (``W = M g``, ``phi`` the static front fraction, ``h`` the
    centre of gravity height, ``L`` the wheelbase):

    .. math::
        F_{z,front} = \\phi W - M a_f h / L, \\qquad
        F_{z,rear} = (1 - \\phi) W + M a_f h / L

    (``a_f < 0`` braking moves load to the front). The transfer uses the
    lagged acceleration ``a_f`` (suspension pitch, ``pitch_lag``), which also
    breaks the algebraic loop load -> friction -> deceleration -> load. With
    ``trailer=True`` the combination is taken as one rigid body (assumed:
    the fifth wheel and trailer pitch are not modelled): the trailer axles
    carry ``trailer_fraction`` of the weight and give up their share of the
    transfer with the drive axle, in proportion to the static loads. Loads
    are clipped at zero (wheel lift is not modelled). Aerodynamic drag and
    rolling resistance are neglected (they would shorten a stop slightly).

    Parameters
    ----------
    name : str
    **params
        See :class:`VehicleParams`.

    Notes
    -----
    States ``v`` [m/s], ``s`` (distance) [m], ``a_f`` [m/s^2]. Variables
    ``accel``, ``decel`` [m/s^2], ``force`` (sum of tyre forces on the body)
    [N], ``load_front``, ``load_rear`` (``load_trailer``) per wheel [N],
    ``kinetic_energy`` [J].
    """

    Params = VehicleParams
    states = (
        StateSpec("v", "m/s", "speed", scale=10.0),
        StateSpec("s", "m", "distance travelled", scale=10.0),
        StateSpec("a_f", "m/s^2", "lagged acceleration for the load transfer", scale=1.0),
    )

    def port_specs(self):
        ports = (PortSpec("front", "volume", "front axle wheels", domain=TYRE_DOMAIN),
                 PortSpec("rear", "volume", "rear axle (group) wheels", domain=TYRE_DOMAIN))
        if self.params.trailer:
            ports += (PortSpec("trailer", "volume", "trailer axle wheels", domain=TYRE_DOMAIN),)
        return ports

    def variable_specs(self):
        v = (VariableSpec("accel", "m/s^2", "acceleration"),
             VariableSpec("decel", "m/s^2", "deceleration -dv/dt"),
             VariableSpec("force", "N", "sum of the longitudinal forces on the body"),
             VariableSpec("load_front", "N", "normal load per front wheel"),
             VariableSpec("load_rear", "N", "normal load per rear wheel"),
             VariableSpec("kinetic_energy", "J", "M v^2 / 2 (translation)"))
        if self.params.trailer:
            v += (VariableSpec("load_trailer", "N", "normal load per trailer wheel"),)
        return v

    def check(self):
        p = self.params
        if p.front_fraction + p.trailer_fraction >= 1.0:
            self.fail(f"front_fraction + trailer_fraction = {p.front_fraction + p.trailer_fraction:g} "
                      f"leaves no load on the rear axle")
        if p.trailer_fraction > 0 and not p.trailer:
            self.fail("trailer_fraction > 0 needs trailer=True")

    def initial_state(self):
        return {"v": self.params.speed, "s": 0.0, "a_f": 0.0}

    @classmethod
    def compiled(cls, g):
        """The compiled whole-network kernel (:mod:`components._compiled_mech`),
        or None for a subclass with other equations."""
        from . import _compiled, _compiled_mech

        if not _compiled.same_kernels(g.cls, Vehicle, ("_loads", "_force")):
            return None
        return _compiled_mech.vehicle(g)

    @classmethod
    def _loads(cls, g, x):
        q = g.p
        W = q.mass * G
        dF = -q.mass * x["a_f"] * q.cg_height / q.wheelbase
        rear0 = 1.0 - q.front_fraction - q.trailer_fraction
        share = rear0 / (1.0 - q.front_fraction)
        loads = {"front": np.maximum(q.front_fraction * W + dF, 0.0) / q.front_wheels,
                 "rear": np.maximum(rear0 * W - share * dF, 0.0) / q.rear_wheels}
        if g.opt.trailer:
            loads["trailer"] = np.maximum(q.trailer_fraction * W - (1.0 - share) * dF, 0.0) / q.trailer_wheels
        return loads

    @classmethod
    def node_state(cls, g, x, u):
        loads = cls._loads(g, x)
        return {k: x["v"] for k in loads}, loads

    @classmethod
    def _force(cls, g, m):
        f = m["front"] + m["rear"]
        if g.opt.trailer:
            f = f + m["trailer"]
        return f

    @classmethod
    def derivatives(cls, g, x, u, P, T, m, H):
        a = cls._force(g, m) / g.p.mass
        return {"v": a, "s": x["v"], "a_f": (a - x["a_f"]) / g.p.pitch_lag}

    @classmethod
    def outputs(cls, g, x, u, P, T, m, H):
        f = cls._force(g, m)
        a = f / g.p.mass
        loads = cls._loads(g, x)
        out = {"accel": a, "decel": -a, "force": f, "load_front": loads["front"], "load_rear": loads["rear"],
               "kinetic_energy": 0.5 * g.p.mass * x["v"] ** 2}
        if g.opt.trailer:
            out["load_trailer"] = loads["trailer"]
        return out
