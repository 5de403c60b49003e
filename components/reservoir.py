"""A rigid gas volume (tank, junction, plumbing volume)."""

from __future__ import annotations

import math
from typing import Literal, Optional

import numpy as np

from netsim import Component, Parameters, PortSpec, StateSpec, VariableSpec, param
from netsim.gas import GAMMA, R_AIR, isentropic_temperature, volume_pressure_rate

from ._piston import cavity_pressure, per_evaluation

from ._wall_heat import WallHeat, heat_transfer_param, wall_temperature_param

Thermal = Literal["isothermal", "isentropic", "adiabatic"]

TANK_ASPECT = 3.0
"""Length / diameter of the cylinder that gives a reservoir's default wall area [-]."""


def cylinder_wall_area(volume, aspect=TANK_ASPECT):
    """Wall area [m^2] of a closed cylinder of ``volume`` [m^3] and length /
    diameter ``aspect`` (flat ends): ``D = (4 V / (pi aspect))^(1/3)``,
    ``A = pi D^2 (aspect + 1/2)``.

    Examples
    --------
    A 20 L tank (D = 20.4 cm, L = 61.2 cm), 28 % more area than a sphere's 0.356 m^2:

    >>> round(cylinder_wall_area(0.02), 4)
    0.4575
    """
    d = (4.0 * volume / (math.pi * aspect)) ** (1.0 / 3.0)
    return math.pi * d * d * (aspect + 0.5)


class ReservoirParams(Parameters):
    volume: float = param(unit="m^3", doc="Internal volume", gt=0.0)
    pressure: float = param(unit="Pa", doc="Initial absolute pressure (reference P_0 of the isentropic model)", gt=0.0)
    temperature: float = param(293.15, unit="K", doc="Initial temperature (the fixed T of the isothermal model)", gt=0.0)
    thermal: Thermal = param(
        "adiabatic", unit="-",
        doc="Thermal model (physics.md sec. 4): 'adiabatic' (energy balance, default), 'isothermal' or "
            "'isentropic' (the seed's model, for reproducing the paper; not energy-conserving on fills)",
    )
    heat_transfer: float = heat_transfer_param()
    wall_area: Optional[float] = param(
        None, unit="m^2", gt=0.0,
        doc="Wall area A_w of the heat transfer (None: a closed cylinder of length 3 diameters, "
            "cylinder_wall_area)")
    wall_temperature: Optional[float] = wall_temperature_param()


class Reservoir(WallHeat, Component):
    """A rigid volume with one port that takes any number of connections.

    Parameters
    ----------
    name : str
    volume : float
        Internal volume [m^3].
    pressure : float
        Initial absolute pressure [Pa].
    temperature : float
        Initial temperature [K], default 293.15.
    thermal : {"adiabatic", "isothermal", "isentropic"}
        Thermal model (physics.md section 4):

        - ``adiabatic`` (default): states ``p`` and ``m``;
          ``dP/dt = (gamma-1) (H + Q_w) / V``, ``dm/dt = mdot``, ``T = P V/(m R)``;
          inflow carries its source's enthalpy ``H``, ``Q_w`` is the wall heat
          flow below. Energy-conserving: a fill from a source at ``T_0``
          stays below ``gamma T_0``.
        - ``isothermal``: T fixed; state ``p``; ``dP/dt = R T mdot / V``.
        - ``isentropic``: the seed's model, for reproducing the paper; not
          energy-conserving on fills (the inflow is given the volume's own
          temperature); state ``m`` (the mass, not the pressure: ``dm/dt = mdot``
          is linear in the flows, so a closed network keeps its total mass
          to round-off), ``P = P_0 (m / (V rho_0))^gamma`` with
          ``rho_0 = P_0 / (R T_0)`` and ``T = T_0 (P/P_0)^((gamma-1)/gamma)``
          (the seed's ``dP/dt = gamma R T mdot / V`` in exact arithmetic);
          ``p`` is an output variable.
    heat_transfer : float
        Wall heat transfer coefficient h [W/(m^2 K)], default 0 (adiabatic
        walls); physics.md sec. 12 gives 10-50 for pneumatic chambers.
        ``Q_w = h A_w (T_w - T)`` enters the energy balance,
        ``dU/dt = H + Q_w``, i.e. ``dP/dt`` gains ``(gamma-1) h A_w (T_w - T) / V``.
        Needs ``thermal="adiabatic"``.
    wall_area : float, optional
        A_w [m^2]; default a closed cylinder of length 3 diameters
        (:func:`cylinder_wall_area`: brake air tanks are cylinders with an
        aspect ratio of about 2.5-4; 28 % more area than a sphere of the same volume).
    wall_temperature : float, optional
        T_w [K]; default the initial ``temperature``.

    Variables: ``p`` [Pa], ``T`` [K], ``m`` [kg], ``mdot`` net inflow [kg/s],
    ``q_wall`` heat flow from the wall into the gas [W].

    Examples
    --------
    A 1 L tank at 600 K with h = 20 W/(m^2 K) on its 0.062 m^2 loses
    h A_w (T - T_w) = 381 W to a 293 K wall; its time constant m cv / (h A_w):

    >>> tank = Reservoir("t", volume=1e-3, pressure=1e6, temperature=600.0, heat_transfer=20.0,
    ...                  wall_temperature=293.15)
    >>> round(tank.effective_wall_area, 4), round(tank.heat_time_constant, 3)
    (0.0621, 3.355)
    """

    Params = ReservoirParams
    ports = (PortSpec("port", "volume", "the tank's node; takes any number of connections"),)
    variables = (
        VariableSpec("p", "Pa", "absolute pressure"),
        VariableSpec("T", "K", "gas temperature"),
        VariableSpec("m", "kg", "mass of air"),
        VariableSpec("mdot", "kg/s", "net mass inflow"),
        VariableSpec("q_wall", "W", "heat flow from the wall into the gas, h A_w (T_w - T)"),
    )

    def __init__(self, name: str, volume: float, pressure: float, temperature: float = 293.15,
                 thermal: Thermal = "adiabatic", **kw):
        super().__init__(name, volume=volume, pressure=pressure, temperature=temperature, thermal=thermal, **kw)

    def check(self):
        p = self.params
        self.check_wall_heat()

    @property
    def effective_wall_area(self) -> float:
        """Wall area A_w of the heat transfer [m^2] (``wall_area`` or the default cylinder's)."""
        p = self.params
        return p.wall_area if p.wall_area is not None else cylinder_wall_area(p.volume)

    @property
    def heat_time_constant(self) -> float:
        """m cv / (h A_w) at the initial state [s]: the time constant with which
        the gas temperature of the closed tank relaxes to the wall's (inf for h = 0)."""
        p = self.params
        if p.heat_transfer == 0.0:
            return math.inf
        m = p.pressure * p.volume / (R_AIR * p.temperature)
        return m * R_AIR / (GAMMA - 1.0) / (p.heat_transfer * self.effective_wall_area)

    def state_specs(self):
        p = self.params
        m = StateSpec("m", "kg", "mass of air", scale=1e5 * p.volume / (R_AIR * 293.15))
        if p.thermal == "isentropic":  # the mass is the state (netsim.gas.mass_is_state)
            return (m,)
        s = (StateSpec("p", "Pa", "absolute pressure", scale=1e5),)
        if p.thermal == "adiabatic":
            s += (m,)
        return s

    def mass_volume(self, name, states):
        """The isentropic tank's pressure ``"p"`` from its mass ``"m"`` (:meth:`netsim.Component.mass_volume`)."""
        p = self.params
        if name != "p" or p.thermal != "isentropic":
            return None
        return "m", "isentropic", p.volume, p.pressure, p.temperature

    def initial_state(self):
        p = self.params
        return {"p": p.pressure, "m": p.pressure * p.volume / (R_AIR * p.temperature)}

    @classmethod
    def compiled(cls, g):
        """The compiled whole-network kernel of this exact class (:mod:`components._compiled`), or None."""
        from . import _compiled

        if not _compiled.same_kernels(g.cls, Reservoir):
            return None
        return _compiled.reservoir(g)

    @classmethod
    def prepare(cls, g):
        g.p["hA"] = g.p.heat_transfer * np.array([c.effective_wall_area for c in g.components])
        g.p["T_wall"] = np.array([c.effective_wall_temperature for c in g.components])

    @classmethod
    def _p(cls, g, x):
        """The pressure [Pa]: the state ``p``, or from the mass (isentropic)."""
        if g.opt.thermal == "isentropic":
            return per_evaluation(x, "tank_p", cavity_pressure, "isentropic", x["m"], g.p.volume, g.p.pressure,
                                  g.p.temperature)
        return x["p"]

    @classmethod
    def _T(cls, g, x, p=None):
        mode = g.opt.thermal
        p = cls._p(g, x) if p is None else p
        if mode == "isothermal":
            return np.broadcast_to(g.p.temperature, p.shape)
        if mode == "isentropic":
            return isentropic_temperature(p, g.p.pressure, g.p.temperature)
        return np.maximum(p, 1.0) * g.p.volume / (np.maximum(x["m"], 1e-300) * R_AIR)

    @classmethod
    def node_state(cls, g, x, u):
        p = cls._p(g, x)
        return {"port": p}, {"port": cls._T(g, x, p)}

    @classmethod
    def derivatives(cls, g, x, u, P, T, m, H):
        if g.opt.thermal == "isentropic":  # the mass is the state
            return {"m": m["port"]}
        h_in = H["port"]
        if g.opt.thermal == "adiabatic":  # wall heat, dU/dt = H + h A_w (T_w - T)
            h_in = h_in + g.p.hA * (g.p.T_wall - T["port"])
        d = {"p": volume_pressure_rate(g.opt.thermal, x["p"], T["port"], g.p.volume, 0.0, m["port"], h_in)}
        if g.opt.thermal == "adiabatic":
            d["m"] = m["port"]
        return d

    @classmethod
    def outputs(cls, g, x, u, P, T, m, H):
        mass = x["m"] if "m" in x else x["p"] * g.p.volume / (R_AIR * T["port"])
        return {"p": P["port"], "T": T["port"], "m": mass, "mdot": m["port"], "q_wall": g.p.hA * (g.p.T_wall - T["port"])}
