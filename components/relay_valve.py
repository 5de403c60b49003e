"""A service relay valve (Bendix R-12 class): dome, piston, inlet/exhaust poppet."""

from __future__ import annotations

import numpy as np

from netsim import Component, Parameters, PortSpec, StateSpec, VariableSpec, param
from netsim.gas import B_LAM_DEFAULT, R_AIR, R_CRIT, mass_is_state
from netsim.units import PSI

from ._piston import (Thermal, branch_friction, cavity_pressure, cavity_rates, cavity_state_specs, cavity_temperature,
                      karnopp_friction, per_evaluation, poppet_contact, seat_area, seat_flow, seat_mode,
                      stop_force)

__all__ = ["RelayValve", "RelayValveParams"]


class RelayValveParams(Parameters):
    """Parameters of :class:`RelayValve`.

    Default data: a Bendix R-12 class service relay valve. Sources: crack
    pressure 4 psi (physics.md sec. 7; Bendix R-12DC data: 4 psi without
    differential spring; Bendix SD-03-1061A: "a standard relay valve typically
    has a 4 psi crack pressure and similar differential between control and
    delivery"); ports 1/2 in NPT supply, 3/8 in NPT delivery (Bendix SD-03-1063,
    R-12P, same lower body as the R-12). Dimensions, mass, springs and friction
    are *assumed* (no published data); the reasoning is given per field.
    """

    piston_area: float = param(
        3.848e-3, unit="m^2", gt=0.0,
        doc="Effective relay piston area A_p (assumed: 70 mm piston of a ~4.5 in R-12 body)")
    piston_mass: float = param(
        0.06, unit="kg", gt=0.0,
        doc="Moving mass M of piston and O-rings (assumed: die-cast aluminium piston, 60 g)")
    crack_pressure: float = param(
        4.0 * PSI, unit="Pa", gt=0.0,
        doc="Control gauge pressure at which delivery starts on a slow apply, with delivery at "
            "atmosphere (Bendix R-12/R-12DC: 4 psi = 27.6 kPa); fixes the return spring preload")
    spring_rate: float = param(
        1.0e4, unit="N/m", ge=0.0,
        doc="Piston return spring rate k (assumed: light coil spring, 25 N over the exhaust gap)")
    valve_preload: float = param(
        20.0, unit="N", ge=0.0,
        doc="Inlet/exhaust poppet spring preload F_v0 holding the poppet on the inlet seat "
            "(assumed); sets the lap (hold) band width F_v0 / A_p")
    valve_rate: float = param(5.0e3, unit="N/m", ge=0.0, doc="Poppet spring rate k_v (assumed)")
    seat_stiffness: float = param(
        1.0e6, unit="N/m", gt=0.0,
        doc="Contact stiffness k_c of the rubber poppet face on its seats (assumed: ~1 mm rubber insert)")
    exhaust_lift: float = param(
        2.5e-3, unit="m", gt=0.0,
        doc="Exhaust seat opening at rest = piston travel to close the exhaust (assumed)")
    inlet_lift_max: float = param(
        3.0e-3, unit="m", gt=0.0,
        doc="Maximum inlet lift (piston travel from exhaust closure to its bottom stop; assumed)")
    inlet_seat_diameter: float = param(
        22e-3, unit="m", gt=0.0, doc="Inlet seat diameter d_i (assumed), curtain area pi d_i lift")
    inlet_port_area: float = param(
        180e-6, unit="m^2", gt=0.0,
        doc="Cap of the inlet flow area (assumed: 15 mm bore of the 1/2 in NPT supply passage)")
    exhaust_seat_diameter: float = param(
        18e-3, unit="m", gt=0.0, doc="Exhaust seat diameter d_e on the piston (assumed)")
    exhaust_port_area: float = param(
        150e-6, unit="m^2", gt=0.0, doc="Cap of the exhaust flow area (assumed: 14 mm exhaust bore)")
    cd: float = param(0.8, unit="-", gt=0.0, le=1.0, doc="Discharge coefficient of both seats (assumed, as Orifice)")
    b_lam: float = param(B_LAM_DEFAULT, unit="-", gt=R_CRIT, lt=1.0,
                         doc="Laminar threshold pressure ratio of the seat flows (physics.md sec. 1)")
    viscous: float = param(
        500.0, unit="N s/m", ge=0.0,
        doc="Viscous friction mu_u of the piston (O-rings, air cushion); assumed: damps the piston's "
            "ringing after a full control step within ~10 ms without slowing its quasi-static tracking "
            "(at 0 the regulation rings; at 1500 the piston lags a filling chamber and the delivery overshoots)")
    coulomb: float = param(
        8.0, unit="N", ge=0.0,
        doc="Coulomb friction mu_c of the piston O-rings (assumed); with valve_preload it sets the "
            "hysteresis band (F_v0 + 2 mu_c) / A_p")
    stop_stiffness: float = param(1e7, unit="N/m", gt=0.0, doc="Penalty stiffness of the piston's hard stops")
    stick_velocity: float = param(1e-3, unit="m/s", gt=0.0, doc="Karnopp stick band half-width")
    stick_time: float = param(1e-3, unit="s", gt=0.0, doc="Time constant with which a sticking piston is brought to rest")
    control_volume: float = param(
        30e-6, unit="m^3", gt=0.0, doc="Dome (control chamber) volume with the piston up (assumed 30 cm^3)")
    delivery_volume: float = param(
        150e-6, unit="m^3", gt=0.0,
        doc="Delivery cavity volume with the piston up (assumed 150 cm^3: body below the piston, 4 ports)")
    pressure: float = param(101325.0, unit="Pa", gt=0.0,
                            doc="Initial absolute pressure of dome and delivery (piston at rest on its top stop)")
    temperature: float = param(293.15, unit="K", gt=0.0, doc="Initial gas temperature")
    thermal: Thermal = param("adiabatic", unit="-",
                             doc="Thermal model of the cavities (physics.md sec. 4): 'adiabatic' (energy balance, "
                                 "default), 'isothermal' or 'isentropic' (the seed's model, for reproducing the "
                                 "paper; not energy-conserving on fills)")


def derived_preload(p) -> float:
    """Return-spring preload F_0 [N] that gives the crack pressure:
    ``A_p P_crack = F_0 + k x_e + F_v0 + mu_c`` (``p`` a params object or ``g.p``)."""
    return p.piston_area * p.crack_pressure - p.spring_rate * p.exhaust_lift - p.valve_preload - p.coulomb


class RelayValve(Component):
    """Service relay valve: dome, piston and inlet/exhaust poppet (physics.md sec. 7).

    Geometry (piston coordinate ``x`` downward, 0 on the top stop): the
    exhaust seat on the piston's underside is open by ``x_e - x``
    (``x_e = exhaust_lift``); at ``x = x_e`` it meets the poppet, which a spring
    (preload ``F_v0``) holds on the inlet seat; further travel lifts the poppet
    off the inlet seat (``y`` from :func:`~components._piston.poppet_contact`).
    Bottom stop at ``x_e + inlet_lift_max``.

    .. math::
        M \\dot v = A_p (P_c - P_d) - F_0 - k x - F_{pop}(x - x_e) - \\mu_u v
                    + F_{stop} - F_{Karnopp}

        a_{in} = C_d \\min(\\pi d_i y, a_{i,port}), \\quad
        a_{ex} = C_d \\min(\\pi d_e \\max(x_e - x, 0), a_{e,port})

    ``F_0`` follows from the crack pressure: ``A_p P_crack = F_0 + k x_e + F_v0 + mu_c``.
    Quasi-static consequences (friction-free poppet, small lifts):

    - apply: delivery follows ``P_d = P_c - P_crack`` (piston sliding down; a
      piston stuck by friction with the inlet open holds any
      ``P_c - P_d`` down to ``P_crack - 2 mu_c/A_p``, where it recloses);
    - lapped (``mode`` 0, both seats closed) while
      ``P_crack - (F_v0 + 2 mu_c)/A_p <= P_c - P_d <= P_crack``;
    - release: the exhaust opens at ``P_d = P_c - P_crack + (F_v0 + 2 mu_c)/A_p``
      (recloses at ``P_c - P_d = P_crack - F_v0/A_p``); the hysteresis band
      between a slow apply and a slow release is ``(F_v0 + 2 mu_c) / A_p``
      (9.4 kPa = 1.4 psi with the defaults).

    Cavities: dome ``V_c = V_c0 + A_p x``, delivery ``V_d = V_d0 - A_p x``,
    each with the thermal model ``thermal``; the delivery cavity receives the
    inlet flow, loses the exhaust flow and exchanges with whatever is connected
    to the ``delivery`` port. Karnopp stick-slip and penalty stops as in
    :class:`~components.chamber.BrakeChamber`.

    Parameters
    ----------
    name : str
        Component name.
    piston_area : float
        Effective relay piston area A_p (assumed: 70 mm piston of a ~4.5 in R-12 body)
        [m^2], default 0.003848.
    piston_mass : float
        Moving mass M of piston and O-rings (assumed: die-cast aluminium piston, 60 g) [kg],
        default 0.06.
    crack_pressure : float
        Control gauge pressure at which delivery starts on a slow apply, with delivery at
        atmosphere (Bendix R-12/R-12DC: 4 psi = 27.6 kPa); fixes the return spring preload
        [Pa], default 2.758e+04.
    spring_rate : float
        Piston return spring rate k (assumed: light coil spring, 25 N over the exhaust gap)
        [N/m], default 1e+04.
    valve_preload : float
        Inlet/exhaust poppet spring preload F_v0 holding the poppet on the inlet seat
        (assumed); sets the lap (hold) band width F_v0 / A_p [N], default 20.
    valve_rate : float
        Poppet spring rate k_v (assumed) [N/m], default 5000.
    seat_stiffness : float
        Contact stiffness k_c of the rubber poppet face on its seats (assumed: ~1 mm rubber
        insert) [N/m], default 1e+06.
    exhaust_lift : float
        Exhaust seat opening at rest = piston travel to close the exhaust (assumed) [m],
        default 0.0025.
    inlet_lift_max : float
        Maximum inlet lift (piston travel from exhaust closure to its bottom stop; assumed)
        [m], default 0.003.
    inlet_seat_diameter : float
        Inlet seat diameter d_i (assumed), curtain area pi d_i lift [m], default 0.022.
    inlet_port_area : float
        Cap of the inlet flow area (assumed: 15 mm bore of the 1/2 in NPT supply passage)
        [m^2], default 0.00018.
    exhaust_seat_diameter : float
        Exhaust seat diameter d_e on the piston (assumed) [m], default 0.018.
    exhaust_port_area : float
        Cap of the exhaust flow area (assumed: 14 mm exhaust bore) [m^2], default 0.00015.
    cd : float
        Discharge coefficient of both seats (assumed, as Orifice) [-], default 0.8.
    b_lam : float
        Laminar threshold pressure ratio of the seat flows (physics.md sec. 1) [-], default
        0.999.
    viscous : float
        Viscous friction mu_u of the piston (O-rings, air cushion); assumed: damps the
        piston's ringing after a full control step within ~10 ms without slowing its
        quasi-static tracking (at 0 the regulation rings; at 1500 the piston lags a filling
        chamber and the delivery overshoots) [N s/m], default 500.
    coulomb : float
        Coulomb friction mu_c of the piston O-rings (assumed); with valve_preload it sets
        the hysteresis band (F_v0 + 2 mu_c) / A_p [N], default 8.
    stop_stiffness : float
        Penalty stiffness of the piston's hard stops [N/m], default 1e+07.
    stick_velocity : float
        Karnopp stick band half-width [m/s], default 0.001.
    stick_time : float
        Time constant with which a sticking piston is brought to rest [s], default 0.001.
    control_volume : float
        Dome (control chamber) volume with the piston up (assumed 30 cm^3) [m^3], default
        3e-05.
    delivery_volume : float
        Delivery cavity volume with the piston up (assumed 150 cm^3: body below the piston,
        4 ports) [m^3], default 0.00015.
    pressure : float
        Initial absolute pressure of dome and delivery (piston at rest on its top stop)
        [Pa], default 1.013e+05.
    temperature : float
        Initial gas temperature [K], default 293.1.
    thermal : str
        Thermal model of the cavities (physics.md sec. 4): 'adiabatic' (energy balance,
        default), 'isothermal' or 'isentropic' (the seed's model, for reproducing the
        paper; not energy-conserving on fills) [-], default 'adiabatic'.

    Notes
    -----
    Ports: ``control`` (volume: the dome, fed by a foot valve or a line through
    a flow element), ``supply`` (flow, from the tank), ``delivery`` (volume: the
    delivery cavity), ``exhaust`` (flow, to atmosphere).

    States: ``p_control``, ``p_delivery`` [Pa] (and ``m_control``,
    ``m_delivery`` [kg] if adiabatic), ``x`` [m], ``v`` [m/s]. With
    ``thermal="isentropic"`` or ``"isothermal"`` the cavities (swept by the
    piston) carry their masses ``m_control``, ``m_delivery`` [kg] instead of
    the pressures (:func:`netsim.gas.mass_is_state`: mass conservation by
    construction), and ``p_control``, ``p_delivery`` are output variables.

    Variables: ``mode`` (+1 apply: inlet open, 0 lapped, -1 exhaust open; a
    seat counts as open above 1 um lift, as a closing seat is approached
    asymptotically),
    ``lift_inlet``, ``lift_exhaust`` [m], ``area_inlet``, ``area_exhaust`` [m^2]
    (effective, Cd included), ``mdot_supply`` (supply -> delivery),
    ``mdot_exhaust`` (delivery -> exhaust) [kg/s], ``force`` [N] net pressure
    force ``A_p (P_c - P_d)``, ``T_control``, ``T_delivery`` [K].

    Neglected: the pressure imbalance on the poppet (taken as balanced) and the
    atmospheric pressure inside the closed exhaust seat (the source of a
    real valve's small extra differential).

    With only the valve's own 150 cm^3 delivery cavity downstream, a slow
    control ramp makes the piston stick-slip (a 2 mu_c / A_p = 4.2 kPa
    sawtooth at some 35 Hz): the cavity fills faster than the stuck piston can
    reclose. That is the friction physics, not numerical chatter; with a
    chamber or line downstream the apply is smooth.
    """

    Params = RelayValveParams
    ports = (
        PortSpec("control", "volume", "dome (control) chamber, fed by the foot valve or a line"),
        PortSpec("supply", "flow", "from the supply tank"),
        PortSpec("delivery", "volume", "delivery cavity: modulators, lines and chambers connect here"),
        PortSpec("exhaust", "flow", "to atmosphere"),
    )
    variables = (
        VariableSpec("mode", "-", "+1 apply (inlet open), 0 lapped (both closed), -1 exhaust open"),
        VariableSpec("lift_inlet", "m", "inlet seat lift"),
        VariableSpec("lift_exhaust", "m", "exhaust seat opening"),
        VariableSpec("area_inlet", "m^2", "effective inlet flow area Cd a"),
        VariableSpec("area_exhaust", "m^2", "effective exhaust flow area Cd a"),
        VariableSpec("mdot_supply", "kg/s", "mass flow supply -> delivery"),
        VariableSpec("mdot_exhaust", "kg/s", "mass flow delivery -> exhaust"),
        VariableSpec("force", "N", "net pressure force on the piston A_p (P_dome - P_delivery)"),
        VariableSpec("T_control", "K", "dome gas temperature"),
        VariableSpec("T_delivery", "K", "delivery cavity gas temperature"),
    )

    branches = {
        "apply": "inlet metering through the crack point (poppet contact and inlet lift continued linearly, "
                 "exhaust shut), piston sliding (Coulomb friction constant)",
        "release": "exhaust metering through closure (exhaust lift continued linearly, inlet shut), piston sliding",
    }
    # name of the state holding the pressure above the piston
    _dome = "control"

    def check(self):
        p = self.params
        f0 = derived_preload(p)
        if f0 < 0.0:
            self.fail(
                f"crack_pressure = {p.crack_pressure:g} Pa is too low: A_p * crack_pressure = "
                f"{p.piston_area * p.crack_pressure:.4g} N must be at least spring_rate * exhaust_lift "
                f"+ valve_preload + coulomb = {p.spring_rate * p.exhaust_lift + p.valve_preload + p.coulomb:.4g} N "
                f"(the return spring preload would be negative)")
        stroke = p.exhaust_lift + p.inlet_lift_max
        if p.delivery_volume <= p.piston_area * stroke:
            self.fail(f"delivery_volume = {p.delivery_volume:g} m^3 must exceed piston_area * (exhaust_lift + "
                      f"inlet_lift_max) = {p.piston_area * stroke:g} m^3 (the piston sweeps it)")

    # ------------------------------------------------------------ cavities
    @classmethod
    def cavities(cls, q):
        """``(name, V0, sign, doc)`` of each gas cavity: ``V = V0 + sign A_p x``."""
        return (("control", q.control_volume, 1.0, "dome (control chamber)"),
                ("delivery", q.delivery_volume, -1.0, "delivery cavity"))

    def variable_specs(self):
        """The class's variables, plus ``p_<cavity>`` of every cavity whose
        state is its mass (:meth:`mass_state`)."""
        p = self.params
        return type(self).variables + tuple(
            VariableSpec(f"p_{n}", "Pa", f"absolute pressure of the {doc}")
            for n, _, sign, doc in self.cavities(p) if self.mass_state(p.thermal, sign))

    @staticmethod
    def mass_state(thermal, sign):
        """True if a cavity of volume ``V0 + sign A_p x`` carries its mass as
        its state under ``thermal`` (:func:`netsim.gas.mass_is_state`)."""
        return mass_is_state(thermal, sign != 0.0)

    def mass_volume(self, name, states):
        """A cavity's pressure ``"p_<cavity>"`` from its mass ``"m_<cavity>"`` at the
        piston travel ``states["x"]``, for a cavity whose state is its mass
        (:meth:`netsim.Component.mass_volume`)."""
        p = self.params
        for n, V0, sign, _ in self.cavities(p):
            if name == f"p_{n}" and self.mass_state(p.thermal, sign):
                return f"m_{n}", p.thermal, V0 + sign * p.piston_area * states["x"], p.pressure, p.temperature
        return None

    def state_specs(self):
        p = self.params
        cav = [(n, V, doc, sign != 0.0) for n, V, sign, doc in self.cavities(p)]
        return cavity_state_specs(cav, p.thermal) + self._extra_states() + (
            StateSpec("x", "m", "piston travel from its top stop (down = toward inlet opening)", scale=1e-3),
            StateSpec("v", "m/s", "piston velocity", scale=1e-1),
        )

    def _extra_states(self):
        return ()

    def initial_state(self):
        p = self.params
        init = {}
        for n, V, _, _ in self.cavities(p):
            init[f"p_{n}"] = p.pressure
            init[f"m_{n}"] = p.pressure * V / (R_AIR * p.temperature)
        # at rest on the top stop: spring preload balanced by the stop penalty
        init["x"] = -derived_preload(p) / (p.stop_stiffness + p.spring_rate)
        init["v"] = 0.0
        return init

    # ------------------------------------------------------------- kernels
    @classmethod
    def compiled(cls, g):
        """The compiled whole-network kernel (:mod:`components._compiled_valves`, any
        ``thermal``) of this class or a subclass with the same equations, or None."""
        from . import _compiled_valves

        return _compiled_valves.relay_valve(g)

    @classmethod
    def prepare(cls, g):
        q = g.p
        q["spring_preload"] = derived_preload(q)
        q["stop_damping"] = 2.0 * np.sqrt(q.stop_stiffness * q.piston_mass)
        q["stroke"] = q.exhaust_lift + q.inlet_lift_max

    @classmethod
    def _cavity_state(cls, g, x):
        """Volumes, their rates, temperatures and pressures of every cavity, by name (once per evaluation)."""
        return per_evaluation(x, "cavities", cls._compute_cavity_state, g, x)

    @classmethod
    def _compute_cavity_state(cls, g, x):
        q, mode = g.p, g.opt.thermal
        out = {}
        for n, V0, sign, _ in cls.cavities(q):
            V = V0 + sign * q.piston_area * x["x"]
            dV = sign * q.piston_area * x["v"]
            if cls.mass_state(mode, sign):  # the mass is the state
                p = cavity_pressure(mode, x[f"m_{n}"], V, q.pressure, q.temperature)
            else:
                p = x[f"p_{n}"]
            T = cavity_temperature(mode, p, x.get(f"m_{n}"), V, q.pressure, q.temperature)
            out[n] = (V, dV, T, p)
        return out

    @classmethod
    def _seats(cls, g, x):
        """Poppet force, lifts and effective areas from the piston position (once per evaluation)."""
        return per_evaluation(x, "seats", cls._compute_seats, g, x)

    @classmethod
    def _compute_seats(cls, g, x):
        q = g.p
        delta = x["x"] - q.exhaust_lift
        if g.branch == "apply":
            # poppet on the exhaust seat and metering: the contact and the inlet
            # lift continue linearly through the crack point, exhaust frozen shut
            lift_in = (q.seat_stiffness * delta - q.valve_preload) / (q.seat_stiffness + q.valve_rate)
            f_pop = q.seat_stiffness * (delta - lift_in)
            lift_ex = 0.0 * delta
            a_in = q.cd * np.pi * q.inlet_seat_diameter * lift_in
            return f_pop, lift_in, lift_ex, a_in, 0.0 * delta
        if g.branch == "release":
            # poppet off the piston, exhaust metering (linear through closure), inlet frozen shut
            lift_ex = -delta
            a_ex = q.cd * np.pi * q.exhaust_seat_diameter * lift_ex
            return 0.0 * delta, 0.0 * delta, lift_ex, 0.0 * delta, a_ex
        f_pop, lift_in = poppet_contact(delta, q.seat_stiffness, q.valve_preload, q.valve_rate)
        lift_ex = np.maximum(-delta, 0.0)
        a_in = q.cd * seat_area(lift_in, q.inlet_seat_diameter, q.inlet_port_area)
        a_ex = q.cd * seat_area(lift_ex, q.exhaust_seat_diameter, q.exhaust_port_area)
        return f_pop, lift_in, lift_ex, a_in, a_ex

    @classmethod
    def _relay_flows(cls, g, x, P, T, seats):
        """Inlet (supply -> delivery) and exhaust (delivery -> exhaust) mass and enthalpy flows."""
        q = g.p
        _, _, _, a_in, a_ex = seats
        pd, Td = cls._cavity_state(g, x)["delivery"][3], T["delivery"]
        m_in, h_in = seat_flow(P["supply"], T["supply"], pd, Td, a_in, q.b_lam)
        m_ex, h_ex = seat_flow(pd, Td, P["exhaust"], T["exhaust"], a_ex, q.b_lam)
        return m_in, h_in, m_ex, h_ex

    @classmethod
    def _piston_rates(cls, g, x, p_dome, seats):
        """dx/dt and dv/dt of the piston."""
        q = g.p
        pos, vel = x["x"], x["v"]
        f_pop = seats[0]
        F = (q.piston_area * (p_dome - cls._cavity_state(g, x)["delivery"][3]) - q.spring_preload - q.spring_rate * pos - f_pop
             - q.viscous * vel + stop_force(pos, vel, 0.0, q.stroke, q.stop_stiffness, q.stop_damping))
        if g.branch:  # sliding: the Coulomb force is constant, so it drops out of the Jacobian
            fric = branch_friction(g.branch, q.coulomb)
        else:
            fric = karnopp_friction(F, vel, q.piston_mass, q.coulomb, q.stick_velocity, q.stick_time)
        return vel, (F - fric) / q.piston_mass

    @classmethod
    def node_state(cls, g, x, u):
        cs = cls._cavity_state(g, x)
        return ({"control": cs["control"][3], "delivery": cs["delivery"][3]},
                {"control": cs["control"][2], "delivery": cs["delivery"][2]})

    @classmethod
    def port_flows(cls, g, x, u, P, T):
        m_in, h_in, m_ex, h_ex = cls._relay_flows(g, x, P, T, cls._seats(g, x))
        return {"supply": m_in, "exhaust": -m_ex}, {"supply": h_in, "exhaust": -h_ex}

    @classmethod
    def _write_cavities(cls, g, x, d, cs, inflow):
        """Pressure (and mass) rates of each cavity from its net (m, H) inflow."""
        signs = {n: sign for n, _, sign, _ in cls.cavities(g.p)}
        for n, (mdot, H) in inflow.items():
            V, dV, Tn, pn = cs[n]
            mass = cls.mass_state(g.opt.thermal, signs[n])
            dp, dm = cavity_rates(g.opt.thermal, pn, Tn, V, dV, mdot, H, mass_state=mass)
            if mass:
                d[f"m_{n}"] = dm
                continue
            d[f"p_{n}"] = dp
            if g.opt.thermal == "adiabatic":
                d[f"m_{n}"] = dm

    @classmethod
    def derivatives(cls, g, x, u, P, T, m, H):
        cs = cls._cavity_state(g, x)
        seats = cls._seats(g, x)
        d = {}
        cls._write_cavities(g, x, d, cs, {
            "control": (m["control"], H["control"]),
            # inflow through the supply port enters, flow into the exhaust port leaves
            "delivery": (m["delivery"] + m["supply"] + m["exhaust"], H["delivery"] + H["supply"] + H["exhaust"]),
        })
        d["x"], d["v"] = cls._piston_rates(g, x, cs[cls._dome][3], seats)
        return d

    @classmethod
    def _mode(cls, seats):
        _, lift_in, lift_ex, _, _ = seats
        return seat_mode(lift_in, lift_ex)

    @classmethod
    def outputs(cls, g, x, u, P, T, m, H):
        q = g.p
        seats = cls._seats(g, x)
        cs = cls._cavity_state(g, x)
        _, lift_in, lift_ex, a_in, a_ex = seats
        return {f"p_{n}": cs[n][3] for n, _, sign, _ in cls.cavities(q) if cls.mass_state(g.opt.thermal, sign)} | {
            "mode": cls._mode(seats),
            "lift_inlet": lift_in, "lift_exhaust": lift_ex,
            "area_inlet": a_in, "area_exhaust": a_ex,
            "mdot_supply": m["supply"], "mdot_exhaust": -m["exhaust"],
            "force": q.piston_area * (cs[cls._dome][3] - cs["delivery"][3]),
            "T_control": T["control"], "T_delivery": T["delivery"],
        }
