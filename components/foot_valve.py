"""The dual-circuit foot (treadle) brake valve (Bendix E-6 / E-8P class)."""

from __future__ import annotations

import numpy as np

from netsim import Component, InputSpec, Parameters, PortSpec, VariableSpec, param
from netsim.gas import B_LAM_DEFAULT, R_AIR, R_CRIT
from netsim.units import PSI

from ._fast import FOOT_VALVE_PARAMS, foot_valve_flows
from ._piston import (Thermal, cavity_pressure, cavity_rates, cavity_state_specs, cavity_temperature, per_evaluation,
                      seat_area,
                      seat_flow, seat_mode)

__all__ = ["FootValve", "FootValveParams"]


class FootValveParams(Parameters):
    """Parameters of :class:`FootValve`.

    Sources: Bendix SD-03-830 (E-8P/E-10P): graduated delivery "equally and
    proportionately with the movement of the brake pedal", full reservoir
    pressure with the treadle fully depressed, primary delivery "about 2 psi
    greater" than secondary with equal supplies, common exhaust for both
    circuits; with the primary circuit empty the primary piston pushes the
    relay piston mechanically (SD-03-830, E-12 service data). Dimensions and
    springs are *assumed* (no published data), chosen so that: delivery starts
    at 14 % travel, rises 12.2 kPa per % travel, and the balance at full
    travel is 1.05 MPa gauge (152 psi, above the 150 psi safety-valve setting,
    so a full application always opens the inlets wide whatever the tank
    pressure); with the primary empty the secondary still reaches 900 kPa
    gauge at full travel.
    """

    primary_area: float = param(1.9635e-3, unit="m^2", gt=0.0,
                                doc="Primary piston area A_1 (assumed: 50 mm piston)")
    graduating_rate: float = param(
        1.2e5, unit="N/m", gt=0.0,
        doc="Graduating (rubber) spring rate k_g between plunger and primary piston (assumed, linearized)")
    plunger_stroke: float = param(20e-3, unit="m", gt=0.0,
                                  doc="Plunger travel s_max at full pedal travel (pedal = 1; assumed)")
    free_travel: float = param(0.5e-3, unit="m", ge=0.0,
                               doc="Plunger travel before the graduating spring is loaded (treadle slack; assumed)")
    primary_spring_preload: float = param(20.0, unit="N", ge=0.0,
                                          doc="Primary piston return spring preload F_r1 (assumed)")
    primary_spring_rate: float = param(5e3, unit="N/m", ge=0.0, doc="Primary piston return spring rate k_r1 (assumed)")
    secondary_area: float = param(1.9635e-3, unit="m^2", gt=0.0,
                                  doc="Relay (secondary) piston area under secondary delivery A_2 (assumed: 50 mm)")
    relay_area: float = param(1.9635e-3, unit="m^2", gt=0.0,
                              doc="Relay piston area under primary delivery A_2t (assumed equal to A_2)")
    secondary_differential: float = param(
        2.0 * PSI, unit="Pa", ge=0.0,
        doc="Primary minus secondary delivery on apply with equal supplies (Bendix SD-03-830: about 2 psi); "
            "fixes the relay piston return spring preload")
    secondary_spring_rate: float = param(3e3, unit="N/m", gt=0.0,
                                         doc="Relay piston return spring rate k_r2 (assumed)")
    piston_gap: float = param(
        2e-3, unit="m", gt=0.0,
        doc="Primary inlet lift at which the primary piston meets the relay piston and pushes it "
            "mechanically (assumed)")
    valve_preload: float = param(15.0, unit="N", ge=0.0,
                                 doc="Inlet/exhaust poppet spring preload F_v of each section (assumed); "
                                     "lap band F_v / A")
    valve_rate: float = param(5e3, unit="N/m", ge=0.0, doc="Poppet spring rate k_v (assumed)")
    exhaust_lift: float = param(2e-3, unit="m", gt=0.0,
                                doc="Exhaust seat opening at rest of each section (assumed)")
    inlet_seat_diameter: float = param(20e-3, unit="m", gt=0.0, doc="Inlet seat diameter (assumed)")
    inlet_port_area: float = param(100e-6, unit="m^2", gt=0.0,
                                   doc="Cap of each inlet flow area (assumed: ~11 mm internal passage)")
    exhaust_seat_diameter: float = param(14e-3, unit="m", gt=0.0, doc="Exhaust seat diameter (assumed)")
    exhaust_port_area: float = param(100e-6, unit="m^2", gt=0.0, doc="Cap of each exhaust flow area (assumed)")
    cd: float = param(0.8, unit="-", gt=0.0, le=1.0, doc="Discharge coefficient of all seats (assumed, as Orifice)")
    b_lam: float = param(B_LAM_DEFAULT, unit="-", gt=R_CRIT, lt=1.0, doc="Laminar threshold pressure ratio")
    primary_volume: float = param(20e-6, unit="m^3", gt=0.0, doc="Primary delivery cavity volume (assumed 20 cm^3)")
    secondary_volume: float = param(20e-6, unit="m^3", gt=0.0,
                                    doc="Secondary delivery cavity volume (assumed 20 cm^3)")
    p_atm: float = param(101325.0, unit="Pa", gt=0.0,
                         doc="Pressure in the vented spring cavity above the primary piston")
    pressure: float = param(101325.0, unit="Pa", gt=0.0, doc="Initial absolute pressure of both delivery cavities")
    temperature: float = param(293.15, unit="K", gt=0.0, doc="Initial gas temperature")
    thermal: Thermal = param("adiabatic", unit="-",
                             doc="Thermal model of the delivery cavities (physics.md sec. 4): 'adiabatic' (energy "
                                 "balance, default), 'isothermal' or 'isentropic' (the seed's model, for reproducing "
                                 "the paper; not energy-conserving on fills)")


def _secondary_preload(p):
    """Relay piston return spring preload F_r2 [N] from the secondary differential:
    ``A_2 dP = F_r2 + k_r2 x_e + F_v``."""
    return p.secondary_area * p.secondary_differential - p.secondary_spring_rate * p.exhaust_lift - p.valve_preload


class FootValve(Component):
    """Dual-circuit treadle valve with quasi-static pistons (physics.md sec. 8).

    **Modelling choice.** The pistons are light and stiffly sprung compared with
    the air volumes they fill, so they are taken as massless and frictionless,
    in static equilibrium at every instant: each seat opening is an explicit,
    continuous, piecewise-linear function of the force imbalance on its piston.
    There are no mechanical states, no contact events and hence nothing that
    can chatter; the only states are the two delivery cavity pressures.

    Primary section. The plunger travel is ``s = pedal * s_max``. With the
    piston where its exhaust seat just touches the poppet, the force
    imbalance is

    .. math::
        F_1 = k_g (s - s_f - x_e) - F_{r1} - k_{r1} x_e - A_1 (P_1 - P_{atm})

    - ``F_1 < 0``: the piston backs off by ``-F_1 / (k_g + k_r1)``, the exhaust
      opens by that (at most ``x_e``);
    - ``0 <= F_1 <= F_v``: lapped (the poppet preload holds the inlet shut);
    - ``F_1 > F_v``: the inlet lifts by ``y_1 = (F_1 - F_v)/(k_g + k_r1 + k_v)``, at
      most the ``piston_gap`` to the relay piston; the rest of the force,
      ``F_m = max(F_1 - F_v - (k_g + k_r1 + k_v) g, 0)``, pushes the relay piston.

    So the primary delivery regulates to
    ``P_1 - P_atm = (k_g (s - s_f - x_e) - F_r1 - k_r1 x_e - F_v) / A_1`` on apply,
    proportional to travel beyond the crack travel, up to supply pressure.

    Secondary (relay) section, driven by the primary delivery and the push:

    .. math::
        F_2 = A_{2t} (P_1 - P_{atm}) + F_m - A_2 (P_2 - P_{atm}) - F_{r2} - k_{r2} x_e

    with the same seat logic (stiffness ``k_r2``, lift ``(F_2 - F_v)/(k_r2 + k_v)``),
    so ``P_2 = P_1 - secondary_differential`` on apply. With the primary empty,
    ``F_m`` alone drives it: the secondary still works, graduated, needing the
    extra travel ``piston_gap``.

    Seat areas ``C_d min(pi d lift, a_port)``; orifice flows as
    :func:`netsim.gas.orifice_mass_flow` (laminar near equal pressures).

    Parameters
    ----------
    name : str
        Component name.
    primary_area : float
        Primary piston area A_1 (assumed: 50 mm piston) [m^2], default 0.001963.
    graduating_rate : float
        Graduating (rubber) spring rate k_g between plunger and primary piston (assumed,
        linearized) [N/m], default 1.2e+05.
    plunger_stroke : float
        Plunger travel s_max at full pedal travel (pedal = 1; assumed) [m], default 0.02.
    free_travel : float
        Plunger travel before the graduating spring is loaded (treadle slack; assumed) [m],
        default 0.0005.
    primary_spring_preload : float
        Primary piston return spring preload F_r1 (assumed) [N], default 20.
    primary_spring_rate : float
        Primary piston return spring rate k_r1 (assumed) [N/m], default 5000.
    secondary_area : float
        Relay (secondary) piston area under secondary delivery A_2 (assumed: 50 mm) [m^2],
        default 0.001963.
    relay_area : float
        Relay piston area under primary delivery A_2t (assumed equal to A_2) [m^2], default
        0.001963.
    secondary_differential : float
        Primary minus secondary delivery on apply with equal supplies (Bendix SD-03-830:
        about 2 psi); fixes the relay piston return spring preload [Pa], default 1.379e+04.
    secondary_spring_rate : float
        Relay piston return spring rate k_r2 (assumed) [N/m], default 3000.
    piston_gap : float
        Primary inlet lift at which the primary piston meets the relay piston and pushes it
        mechanically (assumed) [m], default 0.002.
    valve_preload : float
        Inlet/exhaust poppet spring preload F_v of each section (assumed); lap band F_v / A
        [N], default 15.
    valve_rate : float
        Poppet spring rate k_v (assumed) [N/m], default 5000.
    exhaust_lift : float
        Exhaust seat opening at rest of each section (assumed) [m], default 0.002.
    inlet_seat_diameter : float
        Inlet seat diameter (assumed) [m], default 0.02.
    inlet_port_area : float
        Cap of each inlet flow area (assumed: ~11 mm internal passage) [m^2], default
        0.0001.
    exhaust_seat_diameter : float
        Exhaust seat diameter (assumed) [m], default 0.014.
    exhaust_port_area : float
        Cap of each exhaust flow area (assumed) [m^2], default 0.0001.
    cd : float
        Discharge coefficient of all seats (assumed, as Orifice) [-], default 0.8.
    b_lam : float
        Laminar threshold pressure ratio [-], default 0.999.
    primary_volume : float
        Primary delivery cavity volume (assumed 20 cm^3) [m^3], default 2e-05.
    secondary_volume : float
        Secondary delivery cavity volume (assumed 20 cm^3) [m^3], default 2e-05.
    p_atm : float
        Pressure in the vented spring cavity above the primary piston [Pa], default
        1.013e+05.
    pressure : float
        Initial absolute pressure of both delivery cavities [Pa], default 1.013e+05.
    temperature : float
        Initial gas temperature [K], default 293.1.
    thermal : str
        Thermal model of the delivery cavities (physics.md sec. 4): 'adiabatic'
        (energy balance, default), 'isothermal' or 'isentropic' (the seed's model,
        for reproducing the paper; not energy-conserving on fills) [-], default
        'adiabatic'.

    Notes
    -----
    Ports: ``primary_supply`` (flow), ``primary_delivery`` (volume),
    ``secondary_supply`` (flow), ``secondary_delivery`` (volume), ``exhaust``
    (flow, common to both sections). Input ``pedal`` (travel fraction, [0, 1]).
    States ``p_primary``, ``p_secondary`` [Pa] (and ``m_*`` [kg] if adiabatic);
    isentropic: ``m_primary``, ``m_secondary`` [kg] instead (the mass is the
    state, :func:`netsim.gas.mass_is_state`: mass conservation by
    construction), with ``p_primary``, ``p_secondary`` as output variables.
    Variables: ``mode_primary``, ``mode_secondary`` (+1 inlet open, 0 lapped,
    -1 exhaust open; open means a lift above 1 um), ``area_inlet_primary``, ``area_exhaust_primary``,
    ``area_inlet_secondary``, ``area_exhaust_secondary`` [m^2] (Cd included),
    ``mdot_primary``, ``mdot_secondary`` (supply -> delivery) [kg/s],
    ``mdot_exhaust`` (total to the exhaust) [kg/s], ``push_force`` F_m [N],
    ``balance_primary`` [Pa] the gauge primary pressure the spring balances on
    apply at the current travel (may be negative), ``T_primary``,
    ``T_secondary`` [K]. Neglected: piston friction and hysteresis (the driver
    closes the loop), the progressive rate of the rubber spring, and the
    displacement of the relay piston when pushed.
    """

    Params = FootValveParams
    branches = {
        "apply": "both inlets metering through the crack point (inlet lifts continued linearly), exhausts shut",
        "release": "both exhausts metering through closure (exhaust lifts continued linearly), inlets shut",
    }
    ports = (
        PortSpec("primary_supply", "flow", "from the primary (rear circuit) tank"),
        PortSpec("primary_delivery", "volume", "primary delivery cavity (rear circuit)"),
        PortSpec("secondary_supply", "flow", "from the secondary (front circuit) tank"),
        PortSpec("secondary_delivery", "volume", "secondary delivery cavity (front circuit)"),
        PortSpec("exhaust", "flow", "common exhaust to atmosphere"),
    )
    inputs = (InputSpec("pedal", "-", "pedal (treadle) travel fraction, 0 released .. 1 fully applied",
                        default=0.0, bounds=(0.0, 1.0)),)
    variables = (
        VariableSpec("mode_primary", "-", "+1 inlet open, 0 lapped, -1 exhaust open"),
        VariableSpec("mode_secondary", "-", "+1 inlet open, 0 lapped, -1 exhaust open"),
        VariableSpec("area_inlet_primary", "m^2", "effective primary inlet area"),
        VariableSpec("area_exhaust_primary", "m^2", "effective primary exhaust area"),
        VariableSpec("area_inlet_secondary", "m^2", "effective secondary inlet area"),
        VariableSpec("area_exhaust_secondary", "m^2", "effective secondary exhaust area"),
        VariableSpec("mdot_primary", "kg/s", "mass flow primary supply -> primary delivery"),
        VariableSpec("mdot_secondary", "kg/s", "mass flow secondary supply -> secondary delivery"),
        VariableSpec("mdot_exhaust", "kg/s", "total mass flow to the exhaust"),
        VariableSpec("push_force", "N", "mechanical force of the primary piston on the relay piston"),
        VariableSpec("balance_primary", "Pa", "gauge primary delivery the graduating spring balances on apply"),
        VariableSpec("T_primary", "K", "primary delivery gas temperature"),
        VariableSpec("T_secondary", "K", "secondary delivery gas temperature"),
    )

    _CAV = (("primary", "primary_volume", "primary delivery cavity"),
            ("secondary", "secondary_volume", "secondary delivery cavity"))

    def check(self):
        p = self.params
        f2 = _secondary_preload(p)
        if f2 < 0.0:
            self.fail(
                f"secondary_differential = {p.secondary_differential:g} Pa is too low: secondary_area * "
                f"secondary_differential = {p.secondary_area * p.secondary_differential:.4g} N must be at least "
                f"secondary_spring_rate * exhaust_lift + valve_preload = "
                f"{p.secondary_spring_rate * p.exhaust_lift + p.valve_preload:.4g} N")
        if p.free_travel + p.exhaust_lift >= p.plunger_stroke:
            self.fail(f"free_travel + exhaust_lift = {p.free_travel + p.exhaust_lift:g} m must be less than "
                      f"plunger_stroke = {p.plunger_stroke:g} m (the valve could never apply)")
        full = self.balance_pressure(1.0)
        if full <= 0.0:
            self.fail(f"graduating_rate = {p.graduating_rate:g} N/m gives no delivery at full travel "
                      f"(balance {full:.4g} Pa gauge); increase graduating_rate or plunger_stroke")

    def state_specs(self):
        p = self.params
        return cavity_state_specs([(n, getattr(p, v), doc) for n, v, doc in self._CAV], p.thermal)

    def variable_specs(self):
        """The class's variables, plus the cavity pressures ``p_<cavity>`` where the masses are the states."""
        v = type(self).variables
        if self.params.thermal == "isentropic":
            v += tuple(VariableSpec(f"p_{n}", "Pa", f"absolute pressure of the {doc}") for n, _, doc in self._CAV)
        return v

    def mass_volume(self, name, states):
        """An isentropic cavity's pressure ``"p_<cavity>"`` from its mass ``"m_<cavity>"``
        (:meth:`netsim.Component.mass_volume`)."""
        p = self.params
        for n, v, _ in self._CAV:
            if name == f"p_{n}" and p.thermal == "isentropic":
                return f"m_{n}", "isentropic", getattr(p, v), p.pressure, p.temperature
        return None

    @classmethod
    def _pressures(cls, g, x):
        """``(p_primary, p_secondary)`` [Pa]: the states, or (isentropic) from the masses (once per evaluation)."""
        if g.opt.thermal != "isentropic":
            return x["p_primary"], x["p_secondary"]
        q = g.p
        return per_evaluation(x, "cavity_p", lambda: tuple(
            cavity_pressure("isentropic", x[f"m_{n}"], q[v], q.pressure, q.temperature) for n, v, _ in cls._CAV))

    def initial_state(self):
        p = self.params
        init = {}
        for n, v, _ in self._CAV:
            init[f"p_{n}"] = p.pressure
            init[f"m_{n}"] = p.pressure * getattr(p, v) / (R_AIR * p.temperature)
        return init

    def balance_pressure(self, pedal: float, which: str = "primary") -> float:
        """Static gauge delivery pressure [Pa] on apply at travel ``pedal``
        (inlet closing edge, unlimited supply): ``"primary"``, ``"secondary"``
        (driven by the primary), or ``"secondary_alone"`` (primary empty)."""
        p = self.params
        f1 = _primary_free(p, pedal * p.plunger_stroke, 0.0)
        g1 = (f1 - p.valve_preload) / p.primary_area
        if which == "primary":
            return float(g1)
        if which == "secondary":
            return float((p.relay_area * g1 - _secondary_preload(p) - p.secondary_spring_rate * p.exhaust_lift
                          - p.valve_preload) / p.secondary_area)
        if which == "secondary_alone":
            k1 = p.graduating_rate + p.primary_spring_rate + p.valve_rate
            push = max(f1 - p.valve_preload - k1 * p.piston_gap, 0.0)
            return float((push - _secondary_preload(p) - p.secondary_spring_rate * p.exhaust_lift
                          - p.valve_preload) / p.secondary_area)
        raise ValueError(f"which must be 'primary', 'secondary' or 'secondary_alone', not {which!r}")

    # ------------------------------------------------------------- kernels
    @classmethod
    def compiled(cls, g):
        """The compiled whole-network kernel (:mod:`components._compiled_valves`, any
        ``thermal``) of this class or a subclass with the same equations, or None."""
        from . import _compiled_valves

        return _compiled_valves.foot_valve(g)

    @classmethod
    def prepare(cls, g):
        q = g.p
        q["secondary_preload"] = _secondary_preload(q)
        q["k1"] = q.graduating_rate + q.primary_spring_rate
        g.opt["compiled_flows"] = True  # False: the numpy _sections/_flows (kept as the reference)
        q["flows_q"] = np.array([np.broadcast_to(q[k], (g.n,)) for k in FOOT_VALVE_PARAMS], dtype=float)

    @classmethod
    def _sections(cls, g, x, u):
        """Seat lifts/areas and push force of both sections (quasi-static pistons)."""
        q = g.p
        pp, ps = cls._pressures(g, x)
        g1 = pp - q.p_atm
        g2 = ps - q.p_atm
        f1 = _primary_free(q, u["pedal"] * q.plunger_stroke, g1)
        h1, y1_free = _seat_lifts(g.branch, f1, q.k1, q)
        y1 = y1_free if g.branch else np.minimum(y1_free, q.piston_gap)
        push = (q.k1 + q.valve_rate) * (y1_free - y1)
        f2 = (q.relay_area * g1 + push - q.secondary_area * g2 - q.secondary_preload
              - q.secondary_spring_rate * q.exhaust_lift)
        h2, y2 = _seat_lifts(g.branch, f2, q.secondary_spring_rate, q)
        cd = q.cd
        if g.branch:  # seat areas continue linearly through closure
            area = lambda lift, d: cd * np.pi * d * lift  # noqa: E731
            return {
                "f1": f1, "push": push, "y1": y1, "h1": h1, "y2": y2, "h2": h2,
                "a_in1": area(y1, q.inlet_seat_diameter), "a_ex1": area(h1, q.exhaust_seat_diameter),
                "a_in2": area(y2, q.inlet_seat_diameter), "a_ex2": area(h2, q.exhaust_seat_diameter),
            }
        return {
            "f1": f1, "push": push, "y1": y1, "h1": h1, "y2": y2, "h2": h2,
            "a_in1": cd * seat_area(y1, q.inlet_seat_diameter, q.inlet_port_area),
            "a_ex1": cd * seat_area(h1, q.exhaust_seat_diameter, q.exhaust_port_area),
            "a_in2": cd * seat_area(y2, q.inlet_seat_diameter, q.inlet_port_area),
            "a_ex2": cd * seat_area(h2, q.exhaust_seat_diameter, q.exhaust_port_area),
        }

    @classmethod
    def _flows(cls, g, x, P, T, s):
        b = g.p.b_lam
        out = {}
        for k, sup, dl in (("1", "primary_supply", "primary_delivery"), ("2", "secondary_supply", "secondary_delivery")):
            pd, Td = P[dl], T[dl]
            out["m_in" + k], out["h_in" + k] = seat_flow(P[sup], T[sup], pd, Td, s["a_in" + k], b)
            out["m_ex" + k], out["h_ex" + k] = seat_flow(pd, Td, P["exhaust"], T["exhaust"], s["a_ex" + k], b)
        return out

    @classmethod
    def node_state(cls, g, x, u):
        q, mode = g.p, g.opt.thermal
        T = {}
        pr = dict(zip(("primary", "secondary"), cls._pressures(g, x)))
        for n, v, _ in cls._CAV:
            T[f"{n}_delivery"] = cavity_temperature(mode, pr[n], x.get(f"m_{n}"), q[v], q.pressure,
                                                    q.temperature)
        return {"primary_delivery": pr["primary"], "secondary_delivery": pr["secondary"]}, T

    @classmethod
    def _all_flows(cls, g, x, u, P, T):
        if g.opt.compiled_flows and not g.branch:  # linearization branches live in the numpy reference
            return cls._flows_compiled(g, x, u, P, T)
        return cls._flows(g, x, P, T, cls._sections(g, x, u))

    _PORTS = ("primary_supply", "secondary_supply", "primary_delivery", "secondary_delivery", "exhaust")
    _OUT = ("m_in1", "h_in1", "m_ex1", "h_ex1", "m_in2", "h_in2", "m_ex2", "h_ex2")

    @classmethod
    def _flows_compiled(cls, g, x, u, P, T):
        """:meth:`_sections` and :meth:`_flows` as one compiled call
        (:func:`components._fast.foot_valve_flows`; equal to rounding,
        ``tests/test_fast_path.py``)."""
        pp, ps = cls._pressures(g, x)
        if pp.ndim == 1:  # a single point (the integrator's rhs): no broadcasting needed
            c = np.ascontiguousarray
            out = np.empty((8, pp.size))
            foot_valve_flows(c(pp), c(ps), c(u["pedal"]), np.array([P[k] for k in cls._PORTS]),
                             np.array([T[k] for k in cls._PORTS]), g.p.flows_q, out)
            return dict(zip(cls._OUT, out))
        shape = np.broadcast_shapes(pp.shape, *(np.shape(P[k]) for k in cls._PORTS))

        def flat(a):
            return np.ascontiguousarray(np.broadcast_to(a, shape), dtype=float).reshape(-1)

        Pm = np.array([flat(P[k]) for k in cls._PORTS])
        Tm = np.array([flat(T[k]) for k in cls._PORTS])
        out = np.empty((8, Pm.shape[1]))
        foot_valve_flows(flat(pp), flat(ps), flat(u["pedal"]), Pm, Tm,
                         np.array([flat(g.p[k]) for k in FOOT_VALVE_PARAMS]), out)
        return {k: out[j].reshape(shape) for j, k in enumerate(cls._OUT)}

    @classmethod
    def port_flows(cls, g, x, u, P, T):
        f = per_evaluation(x, "flows", cls._all_flows, g, x, u, P, T)
        return ({"primary_supply": f["m_in1"], "secondary_supply": f["m_in2"],
                 "exhaust": -(f["m_ex1"] + f["m_ex2"])},
                {"primary_supply": f["h_in1"], "secondary_supply": f["h_in2"],
                 "exhaust": -(f["h_ex1"] + f["h_ex2"])})

    @classmethod
    def derivatives(cls, g, x, u, P, T, m, H):
        f = per_evaluation(x, "flows", cls._all_flows, g, x, u, P, T)
        d = {}
        mass = g.opt.thermal == "isentropic"  # the masses are the states
        for (n, v, _), k in zip(cls._CAV, "12"):
            port = f"{n}_delivery"
            dp, dm = cavity_rates(g.opt.thermal, P[port], T[port], g.p[v], 0.0,
                                  m[port] + f["m_in" + k] - f["m_ex" + k], H[port] + f["h_in" + k] - f["h_ex" + k],
                                  mass_state=mass)
            if mass:
                d[f"m_{n}"] = dm
                continue
            d[f"p_{n}"] = dp
            if g.opt.thermal == "adiabatic":
                d[f"m_{n}"] = dm
        return d

    @classmethod
    def outputs(cls, g, x, u, P, T, m, H):
        q = g.p
        s = cls._sections(g, x, u)
        f = cls._flows(g, x, P, T, s)

        extra = {}
        if g.opt.thermal == "isentropic":
            extra = {"p_primary": P["primary_delivery"], "p_secondary": P["secondary_delivery"]}
        return extra | {
            "mode_primary": seat_mode(s["y1"], s["h1"]), "mode_secondary": seat_mode(s["y2"], s["h2"]),
            "area_inlet_primary": s["a_in1"], "area_exhaust_primary": s["a_ex1"],
            "area_inlet_secondary": s["a_in2"], "area_exhaust_secondary": s["a_ex2"],
            "mdot_primary": f["m_in1"], "mdot_secondary": f["m_in2"], "mdot_exhaust": f["m_ex1"] + f["m_ex2"],
            "push_force": s["push"],
            "balance_primary": (_primary_free(q, u["pedal"] * q.plunger_stroke, 0.0) - q.valve_preload) / q.primary_area,
            "T_primary": T["primary_delivery"], "T_secondary": T["secondary_delivery"],
        }


def _seat_lifts(branch, f, k, q):
    """Exhaust opening and inlet lift [m] of a section whose piston feels the
    force imbalance ``f`` [N] at exhaust contact against a spring ``k`` [N/m]:
    ``h = clip(-f/k, 0, x_e)``, ``y = max((f - F_v0)/(k + k_v), 0)``; on a
    linearization branch the metering seat continues linearly and the other is shut."""
    y_lin = (f - q.valve_preload) / (k + q.valve_rate)
    if branch == "apply":
        return 0.0 * f, y_lin
    if branch == "release":
        return -f / k, 0.0 * f
    return np.clip(-f / k, 0.0, q.exhaust_lift), np.maximum(y_lin, 0.0)


def _primary_free(q, s, g1):
    """Force imbalance F_1 [N] on the primary piston at exhaust contact, for plunger
    travel ``s`` [m] and primary gauge delivery ``g1`` [Pa]."""
    return (q.graduating_rate * (s - q.free_travel - q.exhaust_lift) - q.primary_spring_preload
            - q.primary_spring_rate * q.exhaust_lift - q.primary_area * g1)
