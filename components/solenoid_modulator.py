"""The tractor ABS modulator (Bendix M-32 family) driven by its two solenoids."""

from __future__ import annotations

from typing import Literal

import numpy as np

from netsim import Component, InputSpec, Parameters, PortSpec, StateSpec, VariableSpec, param
from netsim.gas import B_LAM_DEFAULT, R_CRIT

from ._piston import first_order_lag, seat_flow, solenoid_targets

__all__ = ["SolenoidModulator", "SolenoidModulatorParams"]

ExhaustAlone = Literal["blow_through", "exhaust"]


class SolenoidModulatorParams(Parameters):
    """Parameters of :class:`SolenoidModulator`.

    Sources: solenoid logic from Bendix SD-13-4870 (M-32/M-32QR: one normally
    open and one normally closed solenoid, an inlet and an exhaust diaphragm
    valve; both de-energized = apply/reapply, supply (hold) solenoid energized =
    hold, both energized = exhaust); switching speed from physics.md sec. 6.
    """

    supply_area: float = param(unit="m^2", gt=0.0, doc="Supply (inlet) diaphragm flow area, fully open")
    exhaust_area: float = param(unit="m^2", gt=0.0, doc="Exhaust diaphragm flow area, fully open")
    cd: float = param(0.8, unit="-", gt=0.0, le=1.0, doc="Discharge coefficient of both passages (as Modulator)")
    lag: float = param(
        10e-3, unit="s", gt=0.0,
        doc="Time constant of the diaphragms' first-order opening/closing lag. Assumed 10 ms: "
            "physics.md sec. 6 gives 3-4 ms switching for fast chamber-mounted valves and about ten "
            "times slower for conventional ABS solenoids (30-40 ms); a first-order lag is 95 % "
            "complete after 3 tau, so tau = 10 ms switches in 30 ms")
    b_lam: float = param(B_LAM_DEFAULT, unit="-", gt=R_CRIT, lt=1.0, doc="Laminar threshold pressure ratio")
    exhaust_without_hold: ExhaustAlone = param(
        "blow_through", unit="-",
        doc="Exhaust solenoid energized with the hold solenoid off (never commanded by an ABS ECU): "
            "'blow_through' = the two diaphragms act independently, supply stays open and the exhaust "
            "opens (what the M-32 pilot circuit does); 'exhaust' = treat it as an exhaust command")


class SolenoidModulator(Component):
    """Two-solenoid ABS modulator with lagged diaphragms (physics.md sec. 6).

    Inputs ``hold`` and ``exhaust`` in {0, 1} (solenoid energized = 1):

    ========  =========  ==========================================
    hold      exhaust    valve
    ========  =========  ==========================================
    0         0          build: supply open, exhaust closed (pass-through)
    1         0          hold: both closed
    1         1          exhaust: supply closed, exhaust open
    0         1          see ``exhaust_without_hold``
    ========  =========  ==========================================

    Each diaphragm's opening fraction ``s`` follows its target with a
    first-order lag, ``ds/dt = (s_target - s) / lag``, and scales its area:

    .. math::
        \\dot m_{build} = \\dot m(P_{supply} \\to P_{delivery};\\; C_d a_R s_R), \\quad
        \\dot m_{exh} = \\dot m(P_{delivery} \\to P_{exhaust};\\; C_d a_E s_E)

    (bidirectional orifice flows with the laminar regularization, so a released
    foot valve also drains the delivery back through the open supply side, as
    the M-32's "normal exhaust"). Compared with the ideal three-state
    :class:`~components.modulator.Modulator`, a choked fill or blow-down lags by
    ``lag`` once the diaphragm is open (the delivered mass is
    ``q (t - lag (1 - exp(-t/lag)))`` instead of ``q t``).

    Parameters
    ----------
    name : str
    supply_area, exhaust_area : float
        Full diaphragm flow areas [m^2].
    cd : float
        Discharge coefficient [-], default 0.8.
    lag : float
        Diaphragm time constant [s], default 10 ms (assumed; see the field doc).
    **kw
        ``b_lam``, ``exhaust_without_hold`` (see :class:`SolenoidModulatorParams`).

    Notes
    -----
    Ports ``supply``, ``delivery``, ``exhaust`` (flow), like
    :class:`~components.modulator.Modulator`. States ``s_supply``,
    ``s_exhaust`` [-] (opening fractions; start at build: 1 and 0). Variables
    ``mdot_supply`` (supply -> delivery), ``mdot_exhaust`` (delivery ->
    exhaust) [kg/s], ``command`` [-] the equivalent three-state command of the
    solenoids (+1 build, 0 hold, -1 exhaust; exhaust alone counts as -1).
    Not modelled: the M-32QR bias (quick release) valve and the pressure
    pilots that let the diaphragms crack at about 0.5 psi.
    """

    Params = SolenoidModulatorParams
    ports = (
        PortSpec("supply", "flow", "from the foot valve / relay valve / reservoir"),
        PortSpec("delivery", "flow", "to the brake chamber"),
        PortSpec("exhaust", "flow", "to atmosphere"),
    )
    inputs = (
        InputSpec("hold", "-", "hold (supply) solenoid: 1 energized closes the supply diaphragm",
                  default=0.0, values=(0.0, 1.0)),
        InputSpec("exhaust", "-", "exhaust solenoid: 1 energized opens the exhaust diaphragm",
                  default=0.0, values=(0.0, 1.0)),
    )
    states = (
        StateSpec("s_supply", "-", "supply diaphragm opening fraction", scale=1.0),
        StateSpec("s_exhaust", "-", "exhaust diaphragm opening fraction", scale=1.0),
    )
    variables = (
        VariableSpec("mdot_supply", "kg/s", "mass flow supply -> delivery"),
        VariableSpec("mdot_exhaust", "kg/s", "mass flow delivery -> exhaust"),
        VariableSpec("command", "-", "equivalent three-state command: +1 build, 0 hold, -1 exhaust"),
    )

    def __init__(self, name: str, supply_area: float, exhaust_area: float, cd: float = 0.8,
                 lag: float = 10e-3, **kw):
        super().__init__(name, supply_area=supply_area, exhaust_area=exhaust_area, cd=cd, lag=lag, **kw)

    def initial_state(self):
        return {"s_supply": 1.0, "s_exhaust": 0.0}

    @classmethod
    def compiled(cls, g):
        """The compiled whole-network kernel of this exact class
        (:mod:`components._compiled_flow`), or None."""
        from . import _compiled_flow

        if not _compiled_flow.same_kernels(g.cls, SolenoidModulator):
            return None
        return _compiled_flow.solenoid_modulator(g)

    @classmethod
    def _targets(cls, g, u):
        return solenoid_targets(u["hold"], u["exhaust"], g.opt.exhaust_without_hold)

    @classmethod
    def port_flows(cls, g, x, u, P, T):
        q = g.p
        a_b = q.cd * q.supply_area * np.clip(x["s_supply"], 0.0, 1.0)
        a_e = q.cd * q.exhaust_area * np.clip(x["s_exhaust"], 0.0, 1.0)
        m1, h1 = seat_flow(P["supply"], T["supply"], P["delivery"], T["delivery"], a_b, q.b_lam)
        m2, h2 = seat_flow(P["delivery"], T["delivery"], P["exhaust"], T["exhaust"], a_e, q.b_lam)
        return ({"supply": m1, "delivery": m2 - m1, "exhaust": -m2},
                {"supply": h1, "delivery": h2 - h1, "exhaust": -h2})

    @classmethod
    def derivatives(cls, g, x, u, P, T, m, H):
        t_sup, t_exh = cls._targets(g, u)
        return {"s_supply": first_order_lag(x["s_supply"], t_sup, g.p.lag),
                "s_exhaust": first_order_lag(x["s_exhaust"], t_exh, g.p.lag)}

    @classmethod
    def outputs(cls, g, x, u, P, T, m, H):
        cmd = np.where(u["exhaust"] > 0.5, -1.0, np.where(u["hold"] > 0.5, 0.0, 1.0))
        return {"mdot_supply": m["supply"], "mdot_exhaust": -m["exhaust"], "command": cmd}
