"""A leak: a fixed orifice from any node to the atmosphere, for fault studies."""

from __future__ import annotations


from netsim import Component, Parameters, PortSpec, VariableSpec, param
from netsim.gas import B_LAM_DEFAULT, R_CRIT, orifice_flow

__all__ = ["Leak", "LeakParams"]


class LeakParams(Parameters):
    area: float = param(
        unit="m^2", gt=0.0, le=1e-2,
        doc="Geometric area a of the leak (hole, cracked fitting, chafed hose); for scale: ~1 mm^2 a leaking "
            "fitting, ~70 mm^2 a severed 3/8 in hose (its bore); no default")
    cd: float = param(
        0.8, unit="-", gt=0.0, le=1.0,
        doc="Discharge coefficient Cd; 0.8 as the seed's orifices (assumed: between 0.61 sharp-edged "
            "and ~0.9 rounded, physics.md sec. 2)")
    p_atm: float = param(101325.0, unit="Pa", gt=0.0, le=2e5, doc="Absolute pressure of the atmosphere the leak vents to (ISA sea level)")
    T_atm: float = param(293.15, unit="K", gt=0.0, le=400.0, doc="Temperature of air drawn in from the atmosphere when the node is below p_atm")
    b_lam: float = param(B_LAM_DEFAULT, unit="-", gt=R_CRIT, lt=1.0,
                         doc="Pressure ratio above which the flow is laminar (linear in dp), physics.md sec. 1")


class Leak(Component):
    """An orifice from a node straight to the atmosphere (no Atmosphere component needed).

    The mass flow out of the node is the seed's orifice law (physics.md sec. 1)
    with the atmosphere as the other side:

    .. math::
        \\dot m = C_d a P_u \\sqrt{2/(R T_u)}\\, f(P_d/P_u),

    upstream u the node (``P > p_atm``) or the atmosphere (``P < p_atm``, air
    drawn in at ``T_atm``), with the laminar branch of :func:`netsim.gas.flow_function`
    near equal pressures. The enthalpy flow is ``cp T_u mdot``.

    Parameters
    ----------
    name : str
    area : float
        Leak area a [m^2].
    cd : float
        Discharge coefficient [-], default 0.8.
    p_atm : float
        Atmospheric pressure [Pa], default 101325.0.
    T_atm : float
        Atmospheric temperature [K], default 293.15.
    b_lam : float
        Laminar threshold pressure ratio [-], default 0.999.

    Notes
    -----
    Port ``port`` (flow): joins the volume port of the leaking node.
    No states. Variable ``mdot`` [kg/s]: mass flow out of the node (negative
    if the node is below atmospheric pressure).

    Examples
    --------
    >>> import netsim
    >>> from components.reservoir import Reservoir
    >>> net = netsim.Network("leaky")
    >>> _ = net.add(Reservoir("tank", volume=20e-3, pressure=800e3))
    >>> _ = net.add(Leak("hole", area=1e-6))
    >>> net.connect("tank.port", "hole.port")
    >>> res = net.simulate(t_end=1.0, output_step=0.5)
    >>> bool(res.final("tank.p") < 800e3)
    True
    """

    Params = LeakParams
    ports = (PortSpec("port", "flow", "the leaking node"),)
    variables = (VariableSpec("mdot", "kg/s", "mass flow out of the node to the atmosphere"),)

    def __init__(self, name: str, area: float, cd: float = 0.8, p_atm: float = 101325.0,
                 T_atm: float = 293.15, **kw):
        super().__init__(name, area=area, cd=cd, p_atm=p_atm, T_atm=T_atm, **kw)

    @classmethod
    def compiled(cls, g):
        """The compiled whole-network kernel of this class (:mod:`components._compiled_misc`), or None."""
        from . import _compiled_misc

        if not _compiled_misc.same_kernels(g.cls, Leak):
            return None
        return _compiled_misc.leak(g)

    @classmethod
    def port_flows(cls, g, x, u, P, T):
        q = g.p
        p, t = P["port"], T["port"]
        m, H = orifice_flow(p, t, q.p_atm, q.T_atm, q.cd * q.area, q.b_lam)
        return {"port": m}, {"port": H}

    @classmethod
    def outputs(cls, g, x, u, P, T, m, H):
        return {"mdot": m["port"]}
