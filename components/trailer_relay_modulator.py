"""The trailer ABS relay modulator (Bendix TABS-6 modulator relay valve class)."""

from __future__ import annotations

import numpy as np

from netsim import InputSpec, StateSpec, VariableSpec, param
from netsim.units import PSI

from ._piston import first_order_lag, per_evaluation, seat_flow, solenoid_targets
from .relay_valve import RelayValve, RelayValveParams
from .solenoid_modulator import ExhaustAlone

__all__ = ["TrailerRelayModulator", "TrailerRelayModulatorParams"]


class TrailerRelayModulatorParams(RelayValveParams):
    """Parameters of :class:`TrailerRelayModulator`: those of
    :class:`~components.relay_valve.RelayValveParams` (with larger trailer
    defaults) plus the dome solenoids.

    Sources: Bendix TABS-6 (SD-13-4767): the module acts as a relay valve
    during normal braking; 3/8 in NPT control port, 3/4 in NPT supply port, four
    3/8 in NPT delivery ports; modulator relay valve crack pressure
    4.5 +/- 0.5 psi (earlier models 3.0 psi); normally open hold solenoid and
    normally closed exhaust solenoid. Dimensions and the solenoid lag are
    *assumed*, reasoning per field.
    """

    crack_pressure: float = param(
        4.5 * PSI, unit="Pa", gt=0.0,
        doc="Control gauge pressure at which delivery starts on a slow apply (TABS-6 MRV: 4.5 +/- 0.5 psi)")
    piston_area: float = param(
        5.027e-3, unit="m^2", gt=0.0,
        doc="Effective relay piston area A_p (assumed: 80 mm piston, the larger trailer valve)")
    exhaust_lift: float = param(3.0e-3, unit="m", gt=0.0,
                                doc="Exhaust seat opening at rest = piston travel to close the exhaust (assumed)")
    inlet_seat_diameter: float = param(28e-3, unit="m", gt=0.0, doc="Inlet seat diameter d_i (assumed)")
    inlet_port_area: float = param(
        300e-6, unit="m^2", gt=0.0,
        doc="Cap of the inlet flow area (assumed: ~20 mm bore of the 3/4 in NPT supply passage)")
    exhaust_seat_diameter: float = param(24e-3, unit="m", gt=0.0, doc="Exhaust seat diameter d_e (assumed)")
    exhaust_port_area: float = param(250e-6, unit="m^2", gt=0.0,
                                     doc="Cap of the exhaust flow area (assumed: 18 mm exhaust bore)")
    control_volume: float = param(
        10e-6, unit="m^3", gt=0.0,
        doc="Control inlet cavity between the control port and the hold valve (assumed 10 cm^3: 3/8 in port, filter)")
    dome_volume: float = param(30e-6, unit="m^3", gt=0.0,
                               doc="Dome volume above the piston with the piston up (assumed 30 cm^3)")
    delivery_volume: float = param(
        200e-6, unit="m^3", gt=0.0,
        doc="Delivery cavity volume with the piston up (assumed 200 cm^3: body, four 3/8 in delivery ports)")
    hold_area: float = param(
        12e-6, unit="m^2", gt=0.0,
        doc="Flow area of the hold (normally open) solenoid valve, control cavity -> dome (assumed: 4 mm passage)")
    vent_area: float = param(
        12e-6, unit="m^2", gt=0.0,
        doc="Flow area of the exhaust (normally closed) solenoid valve, dome -> exhaust (assumed: 4 mm passage)")
    lag: float = param(
        5e-3, unit="s", gt=0.0,
        doc="First-order time constant of the two dome solenoid valves (assumed 5 ms: direct-acting pilot "
            "valves on the small dome, no diaphragm stage; between the 3-4 ms of fast valves and the "
            "~30 ms of conventional diaphragm modulators, physics.md sec. 6)")
    exhaust_without_hold: ExhaustAlone = param(
        "blow_through", unit="-",
        doc="Exhaust solenoid energized with the hold solenoid off (never commanded by the ECU): "
            "'blow_through' = the valves act independently, control air blows through the dome to "
            "atmosphere and the dome settles between; 'exhaust' = treat it as an exhaust command")


class TrailerRelayModulator(RelayValve):
    """Trailer relay modulator: a relay valve whose dome the ABS solenoids can
    isolate (hold) or vent (exhaust) (physics.md sec. 6; seed: "the trailer
    modulator operates by an intermediate piston").

    The ``control`` port's air passes a normally open *hold* valve into the dome;
    a normally closed *exhaust* valve vents the dome to the ``exhaust`` port. The
    dome pressure drives the relay piston exactly as in
    :class:`~components.relay_valve.RelayValve` (same kernel code), which fills
    the delivery volume (both sides of the trailer) from the ``supply`` tank or
    empties it to the ``exhaust``:

    .. math::
        \\dot m_{hold} = \\dot m(P_{control} \\to P_{dome};\\; C_d a_h s_h), \\quad
        \\dot m_{vent} = \\dot m(P_{dome} \\to P_{exhaust};\\; C_d a_v s_v)

        \\dot s_h = ((1 - hold) - s_h) / \\tau, \\quad \\dot s_v = (exhaust - s_v) / \\tau

    ========  =========  ==========================================
    hold      exhaust    valve
    ========  =========  ==========================================
    0         0          service relay: dome follows the control line
    1         0          hold: dome isolated, the piston laps and holds the delivery
    1         1          exhaust: dome vented, the piston exhausts the delivery
    0         1          see ``exhaust_without_hold``
    ========  =========  ==========================================

    Parameters
    ----------
    name : str
        Component name.
    piston_area : float
        Effective relay piston area A_p (assumed: 80 mm piston, the larger trailer valve)
        [m^2], default 0.005027.
    crack_pressure : float
        Control gauge pressure at which delivery starts on a slow apply (TABS-6 MRV: 4.5 +/-
        0.5 psi) [Pa], default 3.103e+04.
    exhaust_lift : float
        Exhaust seat opening at rest = piston travel to close the exhaust (assumed) [m],
        default 0.003.
    inlet_seat_diameter : float
        Inlet seat diameter d_i (assumed) [m], default 0.028.
    inlet_port_area : float
        Cap of the inlet flow area (assumed: ~20 mm bore of the 3/4 in NPT supply passage)
        [m^2], default 0.0003.
    exhaust_seat_diameter : float
        Exhaust seat diameter d_e (assumed) [m], default 0.024.
    exhaust_port_area : float
        Cap of the exhaust flow area (assumed: 18 mm exhaust bore) [m^2], default 0.00025.
    control_volume : float
        Control inlet cavity between the control port and the hold valve (assumed 10 cm^3:
        3/8 in port, filter) [m^3], default 1e-05.
    delivery_volume : float
        Delivery cavity volume with the piston up (assumed 200 cm^3: body, four 3/8 in
        delivery ports) [m^3], default 0.0002.
    dome_volume : float
        Dome volume above the piston with the piston up (assumed 30 cm^3) [m^3], default
        3e-05.
    hold_area : float
        Flow area of the hold (normally open) solenoid valve, control cavity -> dome
        (assumed: 4 mm passage) [m^2], default 1.2e-05.
    vent_area : float
        Flow area of the exhaust (normally closed) solenoid valve, dome -> exhaust (assumed:
        4 mm passage) [m^2], default 1.2e-05.
    lag : float
        First-order time constant of the two dome solenoid valves (assumed 5 ms:
        direct-acting pilot valves on the small dome, no diaphragm stage; between the 3-4 ms of
        fast valves and the ~30 ms of conventional diaphragm modulators, physics.md sec. 6)
        [s], default 0.005.
    exhaust_without_hold : str
        Exhaust solenoid energized with the hold solenoid off (never commanded by the ECU):
        'blow_through' = the valves act independently, control air blows through the dome to
        atmosphere and the dome settles between; 'exhaust' = treat it as an exhaust command
        [-], default 'blow_through'.
    **params
        The other :class:`~components.relay_valve.RelayValve` parameters (piston mass, springs,
        friction, stops, thermal model ...), same defaults.

    Notes
    -----
    Ports: ``control`` (volume: the control inlet cavity ahead of the hold
    valve - with the hold valve open it and the dome act as one chamber; the
    port has to own its node, so the dome behind the valve is internal),
    ``supply`` (flow), ``delivery`` (volume), ``exhaust`` (flow: relay exhaust
    plus dome vent). Inputs ``hold``, ``exhaust`` in {0, 1}, default 0.

    States: ``p_control``, ``p_dome``, ``p_delivery`` [Pa] (and ``m_*`` [kg] if
    adiabatic), ``s_hold``, ``s_vent`` [-] (opening fractions, start 1 and 0),
    ``x`` [m], ``v`` [m/s]; a cavity whose state is its mass
    (:meth:`RelayValve.mass_state`: all three if isentropic, dome and delivery
    if isothermal) carries ``m_<cavity>`` instead of ``p_<cavity>``, which is
    then an output variable.

    Variables: those of :class:`RelayValve` (``force`` uses the dome pressure;
    ``mdot_exhaust`` is the relay exhaust only) plus ``mdot_hold`` (control ->
    dome), ``mdot_vent`` (dome -> exhaust) [kg/s], ``T_dome`` [K] and
    ``command`` (+1 service, 0 hold, -1 exhaust).
    """

    Params = TrailerRelayModulatorParams
    inputs = (
        InputSpec("hold", "-", "hold solenoid (normally open valve): 1 energized isolates the dome",
                  default=0.0, values=(0.0, 1.0)),
        InputSpec("exhaust", "-", "exhaust solenoid (normally closed valve): 1 energized vents the dome",
                  default=0.0, values=(0.0, 1.0)),
    )
    variables = RelayValve.variables + (
        VariableSpec("mdot_hold", "kg/s", "mass flow control cavity -> dome through the hold valve"),
        VariableSpec("mdot_vent", "kg/s", "mass flow dome -> exhaust through the exhaust solenoid valve"),
        VariableSpec("T_dome", "K", "dome gas temperature"),
        VariableSpec("command", "-", "equivalent three-state command: +1 service, 0 hold, -1 exhaust"),
    )

    _dome = "dome"

    @classmethod
    def cavities(cls, q):
        return (("control", q.control_volume, 0.0, "control inlet cavity"),
                ("dome", q.dome_volume, 1.0, "dome above the relay piston"),
                ("delivery", q.delivery_volume, -1.0, "delivery cavity"))

    def _extra_states(self):
        return (StateSpec("s_hold", "-", "hold valve opening fraction (1 open)", scale=1.0),
                StateSpec("s_vent", "-", "dome exhaust valve opening fraction (1 open)", scale=1.0))

    def initial_state(self):
        init = super().initial_state()
        init.update(s_hold=1.0, s_vent=0.0)
        return init

    # ------------------------------------------------------------- kernels
    @classmethod
    def compiled(cls, g):
        """The compiled whole-network kernel (:mod:`components._compiled_valves`,
        kind 12, any ``thermal`` and ``exhaust_without_hold``) of this class or a
        subclass with the same equations, or None."""
        from . import _compiled_valves

        return _compiled_valves.trailer_relay_modulator(g)

    @classmethod
    def _dome_flows(cls, g, x, P, T, cs):
        q = g.p
        pc, pdome = cs["control"][3], cs["dome"][3]
        Tc, Tdome = T["control"], cs["dome"][2]
        a_h = q.cd * q.hold_area * np.clip(x["s_hold"], 0.0, 1.0)
        a_v = q.cd * q.vent_area * np.clip(x["s_vent"], 0.0, 1.0)
        m_h, h_h = seat_flow(pc, Tc, pdome, Tdome, a_h, q.b_lam)
        m_v, h_v = seat_flow(pdome, Tdome, P["exhaust"], T["exhaust"], a_v, q.b_lam)
        return m_h, h_h, m_v, h_v

    @classmethod
    def _all_flows(cls, g, x, P, T):
        """Relay (inlet, exhaust) and dome (hold, vent) flows."""
        return (cls._relay_flows(g, x, P, T, cls._seats(g, x))
                + cls._dome_flows(g, x, P, T, cls._cavity_state(g, x)))

    @classmethod
    def port_flows(cls, g, x, u, P, T):
        m_in, h_in, m_ex, h_ex, _, _, m_v, h_v = per_evaluation(x, "flows", cls._all_flows, g, x, P, T)
        return {"supply": m_in, "exhaust": -(m_ex + m_v)}, {"supply": h_in, "exhaust": -(h_ex + h_v)}

    @classmethod
    def _targets(cls, g, u):
        return solenoid_targets(u["hold"], u["exhaust"], g.opt.exhaust_without_hold)

    @classmethod
    def derivatives(cls, g, x, u, P, T, m, H):
        cs = cls._cavity_state(g, x)
        seats = cls._seats(g, x)
        m_in, h_in, m_ex, h_ex, m_h, h_h, m_v, h_v = per_evaluation(x, "flows", cls._all_flows, g, x, P, T)
        d = {}
        cls._write_cavities(g, x, d, cs, {
            "control": (m["control"] - m_h, H["control"] - h_h),
            "dome": (m_h - m_v, h_h - h_v),
            "delivery": (m["delivery"] + m_in - m_ex, H["delivery"] + h_in - h_ex),
        })
        d["x"], d["v"] = cls._piston_rates(g, x, cs["dome"][3], seats)
        t_hold, t_vent = cls._targets(g, u)
        d["s_hold"] = first_order_lag(x["s_hold"], t_hold, g.p.lag)
        d["s_vent"] = first_order_lag(x["s_vent"], t_vent, g.p.lag)
        return d

    @classmethod
    def outputs(cls, g, x, u, P, T, m, H):
        out = super().outputs(g, x, u, P, T, m, H)
        cs = cls._cavity_state(g, x)
        _, _, m_ex, _ = cls._relay_flows(g, x, P, T, cls._seats(g, x))
        m_h, _, m_v, _ = cls._dome_flows(g, x, P, T, cs)
        out.update(mdot_exhaust=m_ex, mdot_hold=m_h, mdot_vent=m_v, T_dome=cs["dome"][2],
                   command=np.where(u["exhaust"] > 0.5, -1.0, np.where(u["hold"] > 0.5, 0.0, 1.0)))
        return out
