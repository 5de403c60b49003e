"""An electro-pneumatic proportional pressure-control valve (EBS-style)."""

from __future__ import annotations

import numpy as np

from netsim import InputSpec, param

from .modulator import ModulatorParams, TwoPathModulator


class ProportionalValveParams(ModulatorParams):
    band: float = param(
        30e3, unit="Pa", gt=0.0,
        doc="Pressure error that opens a seat fully (proportional band); assumed: 30 kPa, a few "
            "percent of the working range, typical of EBS axle modulator pressure loops")
    underlap: float = param(
        0.02, unit="-", ge=0.0, lt=0.5,
        doc="Opening of both seats at zero error (an underlapped spool): a small through-flow that "
            "makes the valve smooth at balance; 0 gives a zero-lap valve (kinked at balance); assumed 2 %")


class ProportionalValve(TwoPathModulator):
    """Proportional pressure-control valve: delivery pressure follows a pressure command.

    The electronic pressure loop of an EBS axle modulator (or a proportional
    relay valve) is taken as quasi-static: with the error
    ``e = P_cmd - P_delivery``, the build and exhaust seats open by

    .. math::
        s_b = \\mathrm{clip}(u_0 + e/B, 0, 1), \\qquad s_e = \\mathrm{clip}(u_0 - e/B, 0, 1)

    (``B`` the proportional band, ``u_0`` the underlap), with effective areas
    ``Cd a_R s_b`` (supply -> delivery) and ``Cd a_E s_e`` (delivery ->
    exhaust). At balance both seats are open by ``u_0``: a small steady
    through-flow, as an underlapped servo valve, so the valve is smooth there
    and has a small-signal gain (a lapped pneumatic valve has none). The steady
    offset from the command is the ``e`` at which the two flows balance, a
    fraction of ``u_0 B``.

    Parameters
    ----------
    name : str
    supply_area, exhaust_area : float
        Seat areas fully open [m^2].
    cd : float
        Discharge coefficient [-], default 0.8.
    band : float
        Proportional band B [Pa], default 30 kPa.
    underlap : float
        u_0 [-], default 0.02.

    Ports ``supply``, ``delivery``, ``exhaust`` (flow). Input ``command``: the
    demanded absolute delivery pressure [Pa] (default 101325: released).
    Variables ``mdot_supply``, ``mdot_exhaust`` [kg/s].
    """

    Params = ProportionalValveParams
    inputs = (InputSpec("command", "Pa", "demanded absolute delivery pressure", default=101325.0,
                        bounds=(0.0, 5e6)),)

    def __init__(self, name: str, supply_area: float, exhaust_area: float, cd: float = 0.8, **kw):
        super().__init__(name, supply_area=supply_area, exhaust_area=exhaust_area, cd=cd, **kw)

    @classmethod
    def compiled(cls, g):
        """The compiled whole-network kernel of this class (:mod:`components._compiled_misc`), or None."""
        from . import _compiled_misc

        if not _compiled_misc.same_kernels(g.cls, ProportionalValve):
            return None
        return _compiled_misc.proportional_valve(g)

    @classmethod
    def areas(cls, g, u, P):
        q = g.p
        e = (u["command"] - P["delivery"]) / q.band
        s_b = np.clip(q.underlap + e, 0.0, 1.0)
        s_e = np.clip(q.underlap - e, 0.0, 1.0)
        return q.cd * q.supply_area * s_b, q.cd * q.exhaust_area * s_e
