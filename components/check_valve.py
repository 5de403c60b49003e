"""A one-way (single check) valve with a crack pressure and a smooth opening."""

from __future__ import annotations

import numpy as np

from netsim import Component, Parameters, PortSpec, VariableSpec, param
from netsim.gas import B_LAM_DEFAULT, CP_AIR, R_CRIT, orifice_mass_flow
from netsim.units import PSI

from . import _fast

__all__ = ["CheckValve", "CheckValveParams", "smooth_opening"]


def smooth_opening(dp, crack, band):
    """Opening fraction of a quasi-static seat, a C1 smoothstep in the pressure difference.

    .. math:: s = 3 \\xi^2 - 2 \\xi^3, \\quad \\xi = \\mathrm{clip}((\\Delta p - p_{crack}) / \\Delta p_{band}, 0, 1)

    s = 0 (closed) for dp <= crack, s = 1 (fully open) for dp >= crack + band,
    with ds/d(dp) = 0 at both ends, so flows and their Jacobian are continuous.

    Parameters
    ----------
    dp : float or array
        Pressure difference that opens the seat [Pa].
    crack : float or array
        Pressure difference at which the seat starts to open [Pa].
    band : float or array
        Pressure rise over which it opens fully [Pa], > 0.

    Returns
    -------
    s : float or array
        Opening fraction in [0, 1] [-].

    Examples
    --------
    >>> [float(smooth_opening(dp, 1000.0, 2000.0)) for dp in (0.0, 1000.0, 2000.0, 3000.0, 5000.0)]
    [0.0, 0.0, 0.5, 1.0, 1.0]
    """
    s = _fast.smooth_opening(dp, crack, band)
    return s if np.ndim(s) else float(s)


def smooth_opening_reference(dp, crack, band):
    """numpy reference of the compiled :func:`smooth_opening`."""
    xi = np.clip((np.asarray(dp, dtype=float) - crack) / band, 0.0, 1.0)
    s = xi * xi * (3.0 - 2.0 * xi)
    return s if np.ndim(s) else float(s)


class CheckValveParams(Parameters):
    area: float = param(unit="m^2", gt=0.0, le=1e-2,
                        doc="Flow area a of the fully open seat (an in-line check valve with 3/8 in to 1/2 in pipe "
                            "ports passes of the order of 30-80 mm^2, assumed); no default")
    cd: float = param(0.8, unit="-", gt=0.0, le=1.0,
                      doc="Discharge coefficient Cd of the open seat; 0.8 as the seed's orifices (assumed)")
    crack_pressure: float = param(
        1.0 * PSI, unit="Pa", ge=0.0, le=1e6,
        doc="Inlet-over-outlet pressure difference at which the poppet lifts; 1 psi = 6.9 kPa (assumed: "
            "spring-loaded air brake single check valves crack at a fraction of a psi to a few psi)")
    band: float = param(
        0.5 * PSI, unit="Pa", gt=0.0, le=1e6,
        doc="Further pressure difference over which the poppet opens fully (quasi-static poppet spring); "
            "0.5 psi = 3.4 kPa (assumed: small against working pressures, wide enough for a smooth Jacobian)")
    b_lam: float = param(B_LAM_DEFAULT, unit="-", gt=R_CRIT, lt=1.0,
                         doc="Pressure ratio above which the seat flow is laminar (linear in dp), physics.md sec. 1")


class CheckValve(Component):
    """A single check valve: flow only from ``inlet`` to ``outlet``.

    The poppet is quasi-static (no state): its opening is a smooth function of
    the pressure difference dp = p_in - p_out (see :func:`smooth_opening`),

    .. math::
        s = \\mathrm{smoothstep}\\left(\\frac{dp - p_{crack}}{\\Delta p_{band}}\\right),\\qquad
        \\dot m = C_d\\, s\\, a\\, p_{in} \\sqrt{2/(R T_{in})}\\, f(p_{out}/p_{in}) \\ \\ge 0

    (the orifice law of physics.md sec. 1 with the laminar branch near equal
    pressures). Below the crack pressure, and for any reverse pressure
    difference, the valve is shut and the flow is exactly zero. Because s is a
    continuous (C1) function of the pressures without hysteresis, the valve
    cannot chatter: a downstream volume fed through it approaches
    p_in - crack_pressure smoothly while the poppet closes.

    Parameters
    ----------
    name : str
    area : float
        Flow area of the open seat [m^2].
    cd : float
        Discharge coefficient [-], default 0.8.
    crack_pressure : float
        Opening pressure difference [Pa], default 1 psi (6894.8 Pa).
    band : float
        Opening band [Pa], default 0.5 psi (3447.4 Pa).
    b_lam : float
        Laminar threshold pressure ratio [-], default 0.999.

    Notes
    -----
    Ports ``inlet``, ``outlet`` (flow). No states, no inputs. Variables
    ``mdot`` [kg/s] (inlet -> outlet, never negative) and ``opening`` [-] (s).

    Typical use: the check valves at the inlets of the primary and secondary
    service reservoirs (and of a bobtail's tanks) that keep one circuit's air
    when the supply side or the other circuit loses pressure.
    """

    Params = CheckValveParams
    ports = (PortSpec("inlet", "flow", "upstream side (supply)"),
             PortSpec("outlet", "flow", "downstream side (protected volume)"))
    variables = (VariableSpec("mdot", "kg/s", "mass flow inlet -> outlet (>= 0)"),
                 VariableSpec("opening", "-", "poppet opening fraction s in [0, 1]"))

    def __init__(self, name: str, area: float, cd: float = 0.8, crack_pressure: float = 1.0 * PSI, **kw):
        super().__init__(name, area=area, cd=cd, crack_pressure=crack_pressure, **kw)

    @classmethod
    def compiled(cls, g):
        """The compiled whole-network kernel of this exact class
        (:mod:`components._compiled_flow`), or None."""
        from . import _compiled_flow

        if not _compiled_flow.same_kernels(g.cls, CheckValve):
            return None
        return _compiled_flow.check_valve(g)

    @classmethod
    def _flow(cls, g, P, T):
        q = g.p
        pi, po = P["inlet"], P["outlet"]
        s = smooth_opening(pi - po, q.crack_pressure, q.band)
        m = np.maximum(orifice_mass_flow(pi, T["inlet"], po, T["outlet"], q.cd * q.area * s, q.b_lam), 0.0)
        return m, s

    @classmethod
    def port_flows(cls, g, x, u, P, T):
        m, _ = cls._flow(g, P, T)
        H = CP_AIR * T["inlet"] * m
        return {"inlet": m, "outlet": -m}, {"inlet": H, "outlet": -H}

    @classmethod
    def outputs(cls, g, x, u, P, T, m, H):
        _, s = cls._flow(g, P, T)
        return {"mdot": m["inlet"], "opening": s}
