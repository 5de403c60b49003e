"""The seed's brake chamber: a gas volume with a moving, spring-returned piston."""

from __future__ import annotations

from typing import Literal, Optional

import numpy as np
from scipy.optimize import brentq

from netsim import Component, Parameters, PortSpec, StateSpec, VariableSpec, param
from netsim.gas import R_AIR, isentropic_temperature, volume_pressure_rate
from netsim.units import INCH, PSI

from ._fast import chamber_acceleration
from ._piston import cavity_pressure, karnopp_friction_reference, per_evaluation, stop_force_reference
from ._wall_heat import WallHeat, heat_transfer_param, wall_temperature_param

Thermal = Literal["isothermal", "isentropic", "adiabatic"]


class BrakeChamberParams(Parameters):
    area: float = param(unit="m^2", doc="Effective diaphragm (piston) area A_p", gt=0.0)
    dead_volume: float = param(unit="m^3", doc="Volume at zero stroke V_d (plumbing, manifold, diaphragm shape)", gt=0.0)
    stroke: float = param(unit="m", doc="Maximum stroke L (hard stop)", gt=0.0)
    mass: float = param(3.0, unit="kg", doc="Moving mass M (diaphragm, push plate, rod, reflected slack adjuster)", gt=0.0)
    spring_rate: float = param(unit="N/m", doc="Return spring stiffness K_s", ge=0.0)
    spring_preload: float = param(unit="N", doc="Return spring force at zero stroke F_0", ge=0.0)
    viscous: float = param(1500.0, unit="N s/m", doc="Viscous friction coefficient mu_u", ge=0.0)
    coulomb: float = param(50.0, unit="N", doc="Coulomb (dry) friction force mu_c", ge=0.0)
    contact_stroke: float = param(unit="m", doc="Stroke at which the shoes touch the drum (brake load starts)", ge=0.0)
    load_stiffness: float = param(unit="N/m", doc="Stiffness of the brake load beyond contact (shoes, drum, linkage)", ge=0.0)
    stop_stiffness: float = param(1e7, unit="N/m", doc="Penalty stiffness of the hard stops at 0 and L", gt=0.0)
    stick_velocity: float = param(1e-3, unit="m/s", doc="Karnopp stick band half-width", gt=0.0)
    stick_time: float = param(1e-3, unit="s", doc="Time constant with which a sticking piston is brought to rest", gt=0.0)
    p_atm: float = param(101325.0, unit="Pa", doc="Pressure on the vented back of the diaphragm", gt=0.0)
    pressure: float = param(101325.0, unit="Pa", doc="Initial absolute pressure (piston starts at rest where it puts it)", gt=0.0)
    temperature: float = param(293.15, unit="K", doc="Initial gas temperature", gt=0.0)
    thermal: Thermal = param(
        "adiabatic", unit="-",
        doc="Thermal model of the gas volume (physics.md sec. 4): 'adiabatic' (energy balance, default), "
            "'isothermal' or 'isentropic' (the seed's model, for reproducing the paper; not energy-conserving "
            "on fills)")
    heat_transfer: float = heat_transfer_param()
    wall_area: Optional[float] = param(
        None, unit="m^2", gt=0.0,
        doc="Constant wall area A_w of the heat transfer (None: the gas cylinder's, 2 A_p + "
            "2 sqrt(pi A_p) (V_d/A_p + x), growing with the stroke)")
    wall_temperature: Optional[float] = wall_temperature_param()


def _type_data(n_in2: float, stroke_in: float, stroke_100_in: float, contact_in: float = 0.5) -> dict:
    """Default data of a Type-N chamber.

    - area: N in^2 (the type number is the effective area; physics.md sec. 5);
    - stroke: maximum stroke (physics.md sec. 5: Type 20 2.25 in, Type 30 2.5 in;
      Type 24 2.5 in, assumed as Type 30);
    - dead volume: Type 30 full-stroke volume 89 in^3 = 1.46 L (physics.md sec. 10)
      minus A_p L gives 0.230 L, i.e. 11.9 mm of equivalent stroke; other types
      scaled with area (assumed);
    - return spring: push-out at 4 psi gauge (F_0 = 4 psi * A_p) and +50 % force
      at full stroke (assumed; typical of service chambers);
    - brake load: shoes touch at 0.5 in stroke and the stroke at 100 psi gauge is
      ``stroke_100_in`` (assumed: a correctly adjusted brake, below the CVSA
      readjustment limits 1.75 in Type 20, 2.0 in Types 24/30), which fixes
      the load stiffness.
    """
    area = n_in2 * INCH**2
    stroke = stroke_in * INCH
    preload = 4.0 * PSI * area
    k_s = 0.5 * preload / stroke
    x100, xc = stroke_100_in * INCH, contact_in * INCH
    k_load = (100.0 * PSI * area - preload - k_s * x100) / (x100 - xc)
    return dict(area=area, stroke=stroke, dead_volume=area * 0.0119, spring_preload=preload,
                spring_rate=k_s, contact_stroke=xc, load_stiffness=k_load)


class BrakeChamber(WallHeat, Component):
    """The seed's brake chamber with moving piston (physics.md section 5).

    ``V(x) = V_d + A_p x``;
    ``M dv/dt = A_p (P - P_atm) - K_s x - F_0 - K_load max(x - x_c, 0) - mu_u v - F_stop - F_c``,
    with penalty hard stops at 0 and L (stiffness ``stop_stiffness``, critically
    damped, acting only while penetrating and only pushing out of the stop) and
    Karnopp stick-slip friction:
    inside ``|v| < stick_velocity`` the friction cancels the applied force (and
    brings v to rest with time constant ``stick_time``) up to ``coulomb``.
    Gas pressure as in :class:`~components.Reservoir` with ``dV/dt = A_p v``:
    by default ``thermal="adiabatic"`` (states ``p`` and ``m``, the energy
    balance ``dU/dt = H + Q_w - p dV/dt``; ``"isentropic"`` is the seed's
    model, for reproducing the paper, not energy-conserving on fills).
    With ``"isentropic"`` and ``"isothermal"`` the state is the mass ``m``
    (``dm/dt = mdot``), not the pressure, and
    ``P = P_0 (m / (V rho_0))^gamma`` (``rho_0 = P_0 / (R T_0)``) or
    ``P = m R T_0 / V(x)``: the same model as the seed's
    ``dP/dt = k (R T mdot - P dV/dt) / V`` (k = gamma, 1) in exact arithmetic,
    but with a mass linear in the states, so a closed network keeps its total
    mass to round-off (physics.md sec. 4); ``p`` is then an output variable.

    Wall heat ``Q_w = h A_w (T_w - T)`` (``heat_transfer`` h, default 0;
    10-50 W/(m^2 K) for pneumatic chambers, physics.md sec. 12), so that
    ``dP/dt = ((gamma-1) (H + Q_w) - gamma P dV/dt) / V``. The default wall is
    that of the gas volume taken as a cylinder of the diaphragm's area: both
    end faces (diaphragm and housing, ``2 A_p``) plus the side over the
    equivalent height ``V_d/A_p + x``,
    ``A_w(x) = 2 A_p + 2 sqrt(pi A_p) (V_d/A_p + x)`` (0.045 m^2 at rest to
    0.076 m^2 at full stroke for a Type 30); ``wall_area`` replaces it by a
    constant. ``T_w`` (``wall_temperature``) defaults to the initial
    temperature.

    Parameters
    ----------
    name : str
    **params
        See :class:`BrakeChamberParams`; use :meth:`type20`, :meth:`type24`,
        :meth:`type30` for documented default data.

    Port ``port`` (volume). States ``p`` and ``m`` (adiabatic) or ``m``
    (isentropic, isothermal), ``x``, ``v``.
    Variables ``p`` [Pa] (where it is not a state), ``T`` [K], ``m`` [kg], ``V`` [m^3], ``net_force`` [N] the net
    force of gas and return spring on the piston ``F_A = A_p (P - P_atm) - K_s x
    - F_0`` (negative at rest: the spring holds the piston on its stop),
    ``push_rod_force`` [N] the force the push rod delivers, ``max(F_A, 0)``,
    ``force`` [N] the same as ``net_force`` (its former name, kept: links such as
    ``chamber.force -> wheel.push_force`` use it, and the wheel takes only its
    positive part), ``mdot`` [kg/s] net inflow,
    ``q_wall`` [W] heat flow from the wall into the gas.
    """

    Params = BrakeChamberParams
    tags = frozenset({"brake_chamber"})
    ports = (PortSpec("port", "volume", "the chamber's air inlet"),)
    variables = (
        VariableSpec("p", "Pa", "absolute pressure"),
        VariableSpec("T", "K", "gas temperature"),
        VariableSpec("m", "kg", "mass of air"),
        VariableSpec("V", "m^3", "gas volume V_d + A_p x"),
        VariableSpec("force", "N", "net piston force A_p (P - P_atm) - K_s x - F_0 (= net_force; < 0 at rest)"),
        VariableSpec("net_force", "N", "net piston force of gas and return spring A_p (P - P_atm) - K_s x - F_0"),
        VariableSpec("push_rod_force", "N", "force delivered by the push rod, max(net_force, 0)"),
        VariableSpec("mdot", "kg/s", "net mass inflow"),
        VariableSpec("q_wall", "W", "heat flow from the wall into the gas, h A_w (T_w - T)"),
    )

    def check(self):
        p = self.params
        if p.contact_stroke > p.stroke:
            self.fail(f"contact_stroke ({p.contact_stroke} m) exceeds stroke ({p.stroke} m)")
        self.check_wall_heat()

    def wall_area_coefficients(self) -> tuple[float, float]:
        """``(a0, a1)`` of the wall area ``A_w = a0 + a1 x`` [m^2, m]: the gas
        cylinder's ``(2 A_p + 2 sqrt(pi A_p) V_d / A_p, 2 sqrt(pi A_p))``, or
        ``(wall_area, 0)``."""
        p = self.params
        if p.wall_area is not None:
            return p.wall_area, 0.0
        perimeter = 2.0 * np.sqrt(np.pi * p.area)
        return 2.0 * p.area + perimeter * p.dead_volume / p.area, float(perimeter)

    # ------------------------------------------------------------- defaults
    @classmethod
    def type20(cls, name: str, **overrides) -> "BrakeChamber":
        """Type 20 service chamber: 20 in^2, 2.25 in stroke, 1.5 in at 100 psi."""
        return cls(name, **{**_type_data(20.0, 2.25, 1.5), **overrides})

    @classmethod
    def type24(cls, name: str, **overrides) -> "BrakeChamber":
        """Type 24 service chamber: 24 in^2, 2.5 in stroke, 1.75 in at 100 psi."""
        return cls(name, **{**_type_data(24.0, 2.5, 1.75), **overrides})

    @classmethod
    def type30(cls, name: str, **overrides) -> "BrakeChamber":
        """Type 30 service chamber: 30 in^2 (0.01935 m^2, 3000 lbf at 100 psi),
        2.5 in stroke, 1.46 L at full stroke, 1.75 in stroke at 100 psi."""
        return cls(name, **{**_type_data(30.0, 2.5, 1.75), **overrides})

    # ------------------------------------------------------------- states
    def state_specs(self):
        p = self.params
        v_full = p.dead_volume + p.area * p.stroke
        m = StateSpec("m", "kg", "mass of air", scale=1e5 * v_full / (R_AIR * 293.15))
        # isentropic and isothermal: the mass is the state (netsim.gas.mass_is_state: V changes with x)
        s = (StateSpec("p", "Pa", "absolute pressure", scale=1e5), m) if p.thermal == "adiabatic" else (m,)
        return s + (
            StateSpec("x", "m", "push-rod stroke", scale=1e-2),
            StateSpec("v", "m/s", "push-rod velocity", scale=1e-1),
        )

    def equilibrium_stroke(self, pressure: float) -> float:
        """Stroke [m] at which the piston rests at ``pressure`` (no friction)."""
        p = self.params

        def f(x):
            return float(_static_force(p.area * (pressure - p.p_atm), x, p.spring_preload, p.spring_rate,
                                       p.load_stiffness, p.contact_stroke, p.stroke, p.stop_stiffness))

        return brentq(f, -1.0, p.stroke + 1.0, xtol=1e-15, rtol=1e-15)

    def full_stroke_volume(self) -> float:
        """Service gas volume at full push-rod travel [m^3], V_0 + A L (what FMVSS 121 S5.1.2.1
        sizes the reservoirs on)."""
        p = self.params
        return p.dead_volume + p.area * p.stroke

    def static_rod_force(self, pressure: float) -> float:
        """Push-rod force [N] at rest at the service pressure ``pressure`` [Pa, absolute]:
        A (P - P_atm) - k x - F_0 at :meth:`equilibrium_stroke` (no friction)."""
        p = self.params
        x = self.equilibrium_stroke(pressure)
        return p.area * (pressure - p.p_atm) - p.spring_rate * x - p.spring_preload

    def initial_state(self):
        p = self.params
        x = self.equilibrium_stroke(p.pressure)
        V = p.dead_volume + p.area * x
        return {"p": p.pressure, "m": p.pressure * V / (R_AIR * p.temperature), "x": x, "v": 0.0}

    def mass_volume(self, name, states):
        """The isentropic or isothermal chamber's pressure ``"p"`` from its mass
        ``"m"`` at the stroke ``states["x"]`` (:meth:`netsim.Component.mass_volume`)."""
        p = self.params
        if name != "p" or p.thermal == "adiabatic":
            return None
        return "m", p.thermal, p.dead_volume + p.area * states["x"], p.pressure, p.temperature

    # ------------------------------------------------------------- kernels
    @classmethod
    def compiled(cls, g):
        """The compiled kernel (:mod:`components._compiled`); subclasses share it only if they redefine none of the equations (:func:`netsim.kernels.kernel_of` decides)."""
        from . import _compiled

        return _compiled.chamber(g)

    @classmethod
    def prepare(cls, g):
        g.p["stop_damping"] = 2.0 * np.sqrt(g.p.stop_stiffness * g.p.mass)
        a = np.array([c.wall_area_coefficients() for c in g.components], dtype=float).reshape(g.n, 2)
        g.p["hA0"] = g.p.heat_transfer * a[:, 0]
        g.p["hA1"] = g.p.heat_transfer * a[:, 1]
        g.p["T_wall"] = np.array([c.effective_wall_temperature for c in g.components])

    @classmethod
    def _wall_heat(cls, g, pos, T):
        """``h A_w(x) (T_w - T)`` [W]."""
        q = g.p
        return (q.hA0 + q.hA1 * pos) * (q.T_wall - T)

    @classmethod
    def _p(cls, g, x, V):
        """The pressure [Pa]: the state ``p`` (adiabatic), else from the mass
        ``m`` and the volume ``V`` (:func:`components._piston.cavity_pressure`)."""
        if g.opt.thermal == "adiabatic":
            return x["p"]
        return per_evaluation(x, "chamber_p", cavity_pressure, g.opt.thermal, x["m"], V, g.p.pressure,
                              g.p.temperature)

    @classmethod
    def _T(cls, g, x, V, p):
        mode = g.opt.thermal
        if mode == "isothermal":
            return np.broadcast_to(g.p.temperature, p.shape)
        if mode == "isentropic":
            return isentropic_temperature(p, g.p.pressure, g.p.temperature)
        return np.maximum(p, 1.0) * V / (np.maximum(x["m"], 1e-300) * R_AIR)

    @classmethod
    def node_state(cls, g, x, u):
        V = g.p.dead_volume + g.p.area * x["x"]
        p = cls._p(g, x, V)
        return {"port": p}, {"port": cls._T(g, x, V, p)}

    @classmethod
    def derivatives(cls, g, x, u, P, T, m, H):
        q = g.p
        pos, vel, p = x["x"], x["v"], P["port"]
        if g.opt.thermal == "adiabatic":  # wall heat, dU/dt = H + h A_w (T_w - T) - p dV/dt
            V = q.dead_volume + q.area * pos
            h_in = H["port"] + cls._wall_heat(g, pos, T["port"])
            d = {"p": volume_pressure_rate(g.opt.thermal, p, T["port"], V, q.area * vel, m["port"], h_in),
                 "m": m["port"]}
        else:  # the mass is the state
            d = {"m": m["port"]}
        d["x"] = vel
        d["v"] = chamber_acceleration(p, pos, vel, q.area, q.p_atm, q.spring_preload, q.spring_rate,
                                      q.load_stiffness, q.contact_stroke, q.stroke, q.stop_stiffness,
                                      q.stop_damping, q.viscous, q.mass, q.coulomb, q.stick_velocity,
                                      q.stick_time)
        return d

    @classmethod
    def acceleration_reference(cls, g, p, pos, vel):
        """numpy reference of the compiled push-rod acceleration [m/s^2]
        (:func:`components._fast.chamber_acceleration`)."""
        q = g.p
        # gas, springs and brake load (stops excluded), then the stops: a penalty
        # spring with critical damping that can only push the piston out of the
        # stop, never pull it back in (no "sticky" stop on release)
        F = _static_force(q.area * (p - q.p_atm), pos, q.spring_preload, q.spring_rate,
                          q.load_stiffness, q.contact_stroke, q.stroke, 0.0)
        F = F + stop_force_reference(pos, vel, 0.0, q.stroke, q.stop_stiffness, q.stop_damping) - q.viscous * vel
        # Karnopp stick-slip: inside the band friction holds the piston if it can
        fric = karnopp_friction_reference(F, vel, q.mass, q.coulomb, q.stick_velocity, q.stick_time)
        return (F - fric) / q.mass

    @classmethod
    def outputs(cls, g, x, u, P, T, m, H):
        q = g.p
        V = q.dead_volume + q.area * x["x"]
        force = q.area * (P["port"] - q.p_atm) - q.spring_rate * x["x"] - q.spring_preload
        return {"p": P["port"], "T": T["port"], "m": x["m"], "V": V, "force": force, "net_force": force,
                "push_rod_force": np.maximum(force, 0.0), "mdot": m["port"],
                "q_wall": cls._wall_heat(g, x["x"], T["port"])}


def _static_force(f_gas, x, f0, ks, k_load, xc, stroke, k_stop):
    """Net static force on the piston: gas minus spring, brake load and stops [N]."""
    return (f_gas - f0 - ks * x - k_load * np.maximum(x - xc, 0.0)
            - k_stop * (np.minimum(x, 0.0) + np.maximum(x - stroke, 0.0)))
