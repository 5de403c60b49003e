"""The averaged (duty-ratio) model of a pulse-width-modulated modulator."""

from __future__ import annotations

import numpy as np

from netsim import Component, InputSpec, Parameters, PortSpec, VariableSpec, param
from netsim.gas import B_LAM_DEFAULT, R_CRIT, orifice_flow


class AveragedModulatorParams(Parameters):
    supply_area: float = param(unit="m^2", doc="Build aperture a_R (supply -> delivery)", gt=0.0)
    exhaust_area: float = param(unit="m^2", doc="Exhaust aperture a_E (delivery -> exhaust)", gt=0.0)
    cd: float = param(0.8, unit="-", doc="Discharge coefficient of both apertures", gt=0.0, le=1.0)
    b_lam: float = param(B_LAM_DEFAULT, unit="-", doc="Laminar threshold pressure ratio", gt=R_CRIT, lt=1.0)


class AveragedModulator(Component):
    """Cycle-averaged model of a modulator switched between build and exhaust.

    A pressure controller that pulses the seed's three-state modulator between
    build (+1) and exhaust (-1) with duty ratio ``d`` (the fraction of each
    period in build), at a period much shorter than the chamber's time
    constant, is on average an orifice pair of effective areas
    ``d Cd a_R`` (supply -> delivery) and ``(1 - d) Cd a_E`` (delivery ->
    exhaust): state-space averaging, valid when the pressure ripple within a
    period is small. The equilibrium has air flowing through (supply to
    exhaust), so the model is smooth there and linearizes well, unlike the
    three-state valve whose hold has no small-signal gain.

    Parameters
    ----------
    name : str
    supply_area, exhaust_area : float
        Apertures a_R and a_E [m^2].
    cd : float
        Discharge coefficient [-], default 0.8.

    Ports ``supply``, ``delivery``, ``exhaust`` (flow), as :class:`Modulator`.
    Input ``duty`` in [0, 1] (default 1: full build). Variables
    ``mdot_supply``, ``mdot_exhaust`` [kg/s] (cycle averages).
    """

    Params = AveragedModulatorParams
    ports = (
        PortSpec("supply", "flow", "from the reservoir"),
        PortSpec("delivery", "flow", "to the brake chamber"),
        PortSpec("exhaust", "flow", "to atmosphere"),
    )
    inputs = (InputSpec("duty", "-", "fraction of the PWM period in build (the rest in exhaust)",
                        default=1.0, bounds=(0.0, 1.0)),)
    variables = (
        VariableSpec("mdot_supply", "kg/s", "cycle-averaged mass flow supply -> delivery"),
        VariableSpec("mdot_exhaust", "kg/s", "cycle-averaged mass flow delivery -> exhaust"),
    )

    def __init__(self, name: str, supply_area: float, exhaust_area: float, cd: float = 0.8, **kw):
        super().__init__(name, supply_area=supply_area, exhaust_area=exhaust_area, cd=cd, **kw)

    @classmethod
    def port_flows(cls, g, x, u, P, T):
        d = u["duty"]
        q = g.p
        m1, h1 = orifice_flow(P["supply"], T["supply"], P["delivery"], T["delivery"], d * q.cd * q.supply_area, q.b_lam)
        m2, h2 = orifice_flow(P["delivery"], T["delivery"], P["exhaust"], T["exhaust"],
                               (1.0 - d) * q.cd * q.exhaust_area, q.b_lam)
        return ({"supply": m1, "delivery": m2 - m1, "exhaust": -m2},
                {"supply": h1, "delivery": h2 - h1, "exhaust": -h2})

    @classmethod
    def outputs(cls, g, x, u, P, T, m, H):
        return {"mdot_supply": m["supply"], "mdot_exhaust": -m["exhaust"]}
