"""A rigid gas volume (tank, junction, plumbing volume)."""

from __future__ import annotations

from typing import Literal

import numpy as np

from netsim import Component, Parameters, PortSpec, StateSpec, VariableSpec, param
from netsim.gas import R_AIR, isentropic_temperature, volume_pressure_rate

Thermal = Literal["isothermal", "isentropic", "adiabatic"]


class ReservoirParams(Parameters):
    volume: float = param(unit="m^3", doc="Internal volume", gt=0.0)
    pressure: float = param(unit="Pa", doc="Initial absolute pressure (reference P_0 of the isentropic model)", gt=0.0)
    temperature: float = param(293.15, unit="K", doc="Initial temperature (the fixed T of the isothermal model)", gt=0.0)
    thermal: Thermal = param(
        "isentropic", unit="-",
        doc="Thermal model (physics.md sec. 4): 'isothermal', 'isentropic' (the seed's) or 'adiabatic' (energy balance)",
    )


class Reservoir(Component):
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
    thermal : {"isentropic", "isothermal", "adiabatic"}
        Thermal model (physics.md section 4):

        - ``isothermal``: T fixed; state ``p``; ``dP/dt = R T mdot / V``.
        - ``isentropic`` (the seed's, default): state ``p``;
          ``dP/dt = gamma R T mdot / V`` with ``T = T_0 (P/P_0)^((gamma-1)/gamma)``.
        - ``adiabatic``: states ``p`` and ``m``; ``dP/dt = (gamma-1) H / V``,
          ``dm/dt = mdot``, ``T = P V/(m R)``; inflow carries its source's enthalpy.

    Variables: ``p`` [Pa], ``T`` [K], ``m`` [kg], ``mdot`` net inflow [kg/s].
    """

    Params = ReservoirParams
    ports = (PortSpec("port", "volume", "the tank's node; takes any number of connections"),)
    variables = (
        VariableSpec("p", "Pa", "absolute pressure"),
        VariableSpec("T", "K", "gas temperature"),
        VariableSpec("m", "kg", "mass of air"),
        VariableSpec("mdot", "kg/s", "net mass inflow"),
    )

    def __init__(self, name: str, volume: float, pressure: float, temperature: float = 293.15,
                 thermal: Thermal = "isentropic", **kw):
        super().__init__(name, volume=volume, pressure=pressure, temperature=temperature, thermal=thermal, **kw)

    def state_specs(self):
        p = self.params
        s = (StateSpec("p", "Pa", "absolute pressure", scale=1e5),)
        if p.thermal == "adiabatic":
            s += (StateSpec("m", "kg", "mass of air", scale=1e5 * p.volume / (R_AIR * 293.15)),)
        return s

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
    def _T(cls, g, x):
        mode = g.opt.thermal
        if mode == "isothermal":
            return np.broadcast_to(g.p.temperature, x["p"].shape)
        if mode == "isentropic":
            return isentropic_temperature(x["p"], g.p.pressure, g.p.temperature)
        return np.maximum(x["p"], 1.0) * g.p.volume / (np.maximum(x["m"], 1e-300) * R_AIR)

    @classmethod
    def node_state(cls, g, x, u):
        return {"port": x["p"]}, {"port": cls._T(g, x)}

    @classmethod
    def derivatives(cls, g, x, u, P, T, m, H):
        d = {"p": volume_pressure_rate(g.opt.thermal, x["p"], T["port"], g.p.volume, 0.0, m["port"], H["port"])}
        if g.opt.thermal == "adiabatic":
            d["m"] = m["port"]
        return d

    @classmethod
    def outputs(cls, g, x, u, P, T, m, H):
        mass = x["m"] if "m" in x else x["p"] * g.p.volume / (R_AIR * T["port"])
        return {"T": T["port"], "m": mass, "mdot": m["port"]}
