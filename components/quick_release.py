"""The front-axle quick release valve (Bendix QR-1 / QR-N type)."""

from __future__ import annotations

import numpy as np

from netsim import Component, Parameters, PortSpec, VariableSpec, param
from netsim.gas import B_LAM_DEFAULT, CP_AIR, R_CRIT, orifice_mass_flow
from netsim.units import PSI

from .check_valve import smooth_opening

__all__ = ["QuickReleaseValve", "QuickReleaseValveParams"]


class QuickReleaseValveParams(Parameters):
    apply_area: float = param(
        50e-6, unit="m^2", gt=0.0, le=1e-2,
        doc="Flow area past the deflected diaphragm edge, inlet -> delivery, fully open; 50 mm^2 (assumed: "
            "of the order of the 3/8 in pipe ports' ~70 mm^2 bore, less the seat restriction)")
    exhaust_area: float = param(
        80e-6, unit="m^2", gt=0.0, le=1e-2,
        doc="Flow area of the open exhaust seat, delivery -> exhaust; 80 mm^2 (assumed: the exhaust port is "
            "larger than the supply port, so that release is fast)")
    cd: float = param(0.8, unit="-", gt=0.0, le=1.0,
                      doc="Discharge coefficient of both paths; 0.8 as the seed's orifices (assumed)")
    apply_differential: float = param(
        1.0 * PSI, unit="Pa", ge=0.0, le=1e6,
        doc="Inlet-over-delivery difference below which the diaphragm edge reseats (the valve delivers within "
            "this of control pressure); 1 psi = 6.9 kPa (Bendix SD-03-901 QR-1: 'within 1 psi of control "
            "pressure'; SD-03-905 QR-N: '1 psi maximum differential')")
    release_differential: float = param(
        1.0 * PSI, unit="Pa", ge=0.0, le=1e6,
        doc="Delivery-over-inlet difference at which the diaphragm lifts off the exhaust seat; 1 psi = 6.9 kPa "
            "(assumed, the same diaphragm balance as on apply)")
    band: float = param(
        0.5 * PSI, unit="Pa", gt=0.0, le=1e6,
        doc="Pressure difference beyond either differential over which a seat opens fully (quasi-static "
            "diaphragm stiffness); 0.5 psi = 3.4 kPa (assumed: small, but a finite slope keeps the Jacobian finite)")
    b_lam: float = param(B_LAM_DEFAULT, unit="-", gt=R_CRIT, lt=1.0,
                         doc="Laminar threshold pressure ratio of both paths, physics.md sec. 1")


class QuickReleaseValve(Component):
    """A quick release valve: applies through, releases to atmosphere next to the chambers.

    A diaphragm separates the control side (``inlet``, from the foot valve)
    from the delivery side (``delivery``, to the brake chambers). On apply the
    inlet pressure holds the diaphragm centre on the exhaust seat and deflects
    its edge, so air passes inlet -> delivery; when delivery has risen to
    within ``apply_differential`` of the inlet the edge reseats (lap, hold).
    On release the inlet pressure falls back through the foot valve; once the
    delivery exceeds the inlet by ``release_differential`` the diaphragm lifts
    off the exhaust seat and the chambers exhaust directly through
    ``exhaust``, instead of back through the whole line and the foot valve
    (Bendix SD-03-901). The delivery air never flows back through the inlet
    (the edge seals it), so after a full release the chambers keep about
    ``release_differential`` above the inlet, well below a chamber's
    push-out pressure (about 4 psi).

    The diaphragm is quasi-static (no state): with dp = p_in - p_del,

    .. math::
        s_{apply} = \\mathrm{smoothstep}\\left(\\frac{dp - \\Delta p_{apply}}{\\Delta p_{band}}\\right), \\qquad
        s_{exh} = \\mathrm{smoothstep}\\left(\\frac{-dp - \\Delta p_{release}}{\\Delta p_{band}}\\right)

    (:func:`components.check_valve.smooth_opening`), and the two paths are
    orifices (physics.md sec. 1, laminar near equal pressures) of effective
    area cd s a:

    .. math::
        \\dot m_{apply} = \\dot m(p_{in} \\to p_{del};\\ c_d s_{apply} a_{apply}) \\ge 0, \\qquad
        \\dot m_{exh} = \\dot m(p_{del} \\to p_{exh};\\ c_d s_{exh} a_{exh})

    At most one path is open at a time (their dp ranges are disjoint), and
    inside -release_differential < dp < apply_differential both are shut:
    the hold band. Openings are C1 functions of the pressures without
    hysteresis, so the valve cannot chatter.

    Parameters
    ----------
    name : str
    apply_area : float
        Inlet -> delivery flow area [m^2], default 50e-6.
    exhaust_area : float
        Delivery -> exhaust flow area [m^2], default 80e-6.
    cd : float
        Discharge coefficient [-], default 0.8.
    apply_differential : float
        Apply (lap) differential [Pa], default 1 psi.
    release_differential : float
        Release differential [Pa], default 1 psi.
    band : float
        Opening band of both seats [Pa], default 0.5 psi.
    b_lam : float
        Laminar threshold pressure ratio [-], default 0.999.

    Notes
    -----
    Ports ``inlet`` (control from the foot valve), ``delivery`` (to the
    chambers; a junction volume if it serves two), ``exhaust`` (to the
    atmosphere), all flow. No states, no inputs. Variables ``mdot_apply``
    (inlet -> delivery) and ``mdot_exhaust`` (delivery -> exhaust) [kg/s],
    ``opening_apply``, ``opening_exhaust`` [-].
    """

    Params = QuickReleaseValveParams
    ports = (PortSpec("inlet", "flow", "control air from the foot (brake) valve"),
             PortSpec("delivery", "flow", "to the brake chambers"),
             PortSpec("exhaust", "flow", "to atmosphere"))
    variables = (VariableSpec("mdot_apply", "kg/s", "mass flow inlet -> delivery (>= 0)"),
                 VariableSpec("mdot_exhaust", "kg/s", "mass flow delivery -> exhaust"),
                 VariableSpec("opening_apply", "-", "opening fraction of the apply path"),
                 VariableSpec("opening_exhaust", "-", "opening fraction of the exhaust seat"))

    def __init__(self, name: str, **kw):
        super().__init__(name, **kw)

    @classmethod
    def compiled(cls, g):
        """The compiled whole-network kernel of this exact class
        (:mod:`components._compiled_flow`), or None."""
        from . import _compiled_flow

        if not _compiled_flow.same_kernels(g.cls, QuickReleaseValve):
            return None
        return _compiled_flow.quick_release(g)

    @classmethod
    def _flows(cls, g, P, T):
        q = g.p
        pi, pd, pe = P["inlet"], P["delivery"], P["exhaust"]
        Ti, Td, Te = T["inlet"], T["delivery"], T["exhaust"]
        dp = pi - pd
        s_a = smooth_opening(dp, q.apply_differential, q.band)
        s_e = smooth_opening(-dp, q.release_differential, q.band)
        m_a = np.maximum(orifice_mass_flow(pi, Ti, pd, Td, q.cd * q.apply_area * s_a, q.b_lam), 0.0)
        m_e = orifice_mass_flow(pd, Td, pe, Te, q.cd * q.exhaust_area * s_e, q.b_lam)
        h_a = CP_AIR * Ti * m_a
        h_e = CP_AIR * np.where(m_e >= 0.0, Td, Te) * m_e
        return m_a, m_e, h_a, h_e, s_a, s_e

    @classmethod
    def port_flows(cls, g, x, u, P, T):
        m_a, m_e, h_a, h_e, _, _ = cls._flows(g, P, T)
        return ({"inlet": m_a, "delivery": m_e - m_a, "exhaust": -m_e},
                {"inlet": h_a, "delivery": h_e - h_a, "exhaust": -h_e})

    @classmethod
    def outputs(cls, g, x, u, P, T, m, H):
        m_a, m_e, _, _, s_a, s_e = cls._flows(g, P, T)
        return {"mdot_apply": m_a, "mdot_exhaust": m_e, "opening_apply": s_a, "opening_exhaust": s_e}
