"""Shared helpers of the valve components: piston mechanics, seats and cavities.

These are plain vectorized numpy functions (arrays over a kernel group's
instances, optionally with a leading time axis); the valve components
(:mod:`components.relay_valve`, :mod:`components.foot_valve`,
:mod:`components.solenoid_modulator`, :mod:`components.trailer_relay_modulator`)
call them from their kernels. They follow the approach of
:class:`components.chamber.BrakeChamber`: penalty hard stops and Karnopp
stick-slip friction (physics.md section 5).

Conventions: SI units, forces positive in the direction of increasing piston
coordinate ``x``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from netsim import StateSpec
from netsim.gas import R_AIR, isentropic_temperature, mass_is_state, orifice_flow, pressure_of_mass, volume_pressure_rate

from . import _fast

__all__ = [
    "Thermal",
    "per_evaluation",
    "karnopp_friction",
    "karnopp_friction_reference",
    "stop_force",
    "stop_force_reference",
    "seat_area",
    "seat_area_reference",
    "poppet_contact",
    "cavity_state_specs",
    "cavity_pressure",
    "cavity_temperature",
    "cavity_rates",
    "first_order_lag",
    "solenoid_targets",
    "seat_mode",
    "MODE_LIFT",
    "seat_flow",
]

Thermal = Literal["isothermal", "isentropic", "adiabatic"]
"""Thermal models of a gas cavity (physics.md section 4)."""


def per_evaluation(x, key, fn, *args):
    """``fn(*args)`` computed once per evaluation of the network
    (:meth:`netsim.assembly.StateDict.memo`) when the kernel's ``x`` comes from
    an assembled evaluation, every time for a plain dict. Only for values that
    depend on nothing but the evaluation's ``x``, ``u`` and port states."""
    memo = getattr(x, "memo", None)
    return fn(*args) if memo is None else memo(key, fn, *args)


def karnopp_friction_reference(F, v, mass, coulomb, stick_velocity, stick_time):
    """Karnopp (1985) stick-slip Coulomb friction force [N].

    Outside the stick band (``|v| >= stick_velocity``) the friction is the
    kinetic force ``coulomb * sign(v)``. Inside it the friction cancels the
    applied force and brings the velocity to rest with time constant
    ``stick_time``, as long as that takes no more than the static limit:

    .. math::
        F_f = \\mathrm{clip}(F + M v / \\tau_s, -F_c, F_c), \\quad |v| < v_s

    so that ``M dv/dt = F - F_f = -M v / tau_s`` while sticking.

    Parameters
    ----------
    F : array
        Applied force, all forces but friction (including viscous) [N].
    v : array
        Velocity [m/s].
    mass : array
        Moving mass M [kg].
    coulomb : array
        Coulomb (static = kinetic) friction force F_c [N], >= 0.
    stick_velocity : array
        Half-width v_s of the stick band [m/s].
    stick_time : array
        Time constant tau_s with which a sticking body is brought to rest [s].

    Returns
    -------
    F_f : array
        Friction force [N], to be subtracted from ``F``.
    """
    need = F + mass * v / stick_time
    f_stick = np.clip(need, -coulomb, coulomb)
    f_slip = coulomb * np.sign(v)
    return np.where(np.abs(v) < stick_velocity, f_stick, f_slip)


def branch_friction(branch, coulomb):
    """Coulomb friction [N] of a piston sliding on a linearization branch.

    On the ``"apply"`` branch the piston slides in ``+x`` (towards a larger
    delivery), on ``"release"`` in ``-x``; the kinetic friction is then the
    constant ``+coulomb`` or ``-coulomb`` (subtracted from the applied force as
    :func:`karnopp_friction`'s result). Being constant it adds nothing to the
    Jacobian, but it puts the branch's equilibrium on the sliding balance (the
    edge of the stick band), which is where a slow application leaves the piston.

    >>> branch_friction("apply", 8.0), branch_friction("release", 8.0)
    (8.0, -8.0)
    """
    return coulomb if branch == "apply" else -coulomb


def karnopp_friction(F, v, mass, coulomb, stick_velocity, stick_time):
    """Compiled :func:`karnopp_friction_reference` (a numba ufunc, equal to rounding)."""
    return _fast.karnopp_friction(F, v, mass, coulomb, stick_velocity, stick_time)


def stop_force_reference(x, v, lo, hi, stiffness, damping):
    """Penalty force of the hard stops at ``lo`` and ``hi`` [N].

    A penetrating body feels a spring-damper that only pushes (never pulls):

    .. math::
        F = \\max(k (lo - x) - c v, 0) \\; (x < lo), \\qquad
        F = -\\max(k (x - hi) + c v, 0) \\; (x > hi)

    Parameters
    ----------
    x, v : array
        Position [m] and velocity [m/s].
    lo, hi : array
        Stop positions [m], ``lo < hi``.
    stiffness : array
        Penalty stiffness k [N/m].
    damping : array
        Penalty damping c [N s/m] (critical: ``2 sqrt(k M)``).

    Returns
    -------
    F : array
        Stop force [N].
    """
    below = np.maximum(lo - x, 0.0)
    above = np.maximum(x - hi, 0.0)
    f_lo = np.where(below > 0.0, np.maximum(stiffness * below - damping * v, 0.0), 0.0)
    f_hi = np.where(above > 0.0, np.maximum(stiffness * above + damping * v, 0.0), 0.0)
    return f_lo - f_hi


def stop_force(x, v, lo, hi, stiffness, damping):
    """Compiled :func:`stop_force_reference` (a numba ufunc, equal to rounding)."""
    return _fast.stop_force(x, v, lo, hi, stiffness, damping)


def seat_area_reference(lift, diameter, cap):
    """Curtain flow area of a poppet seat, capped at the port area [m^2].

    .. math:: a = \\min(\\pi d_{seat} \\max(h, 0), a_{port})

    Parameters
    ----------
    lift : array
        Seat lift h [m] (negative values mean closed).
    diameter : array
        Seat diameter d_seat [m].
    cap : array
        Port (passage) area a_port [m^2].

    Returns
    -------
    a : array
        Geometric flow area [m^2].
    """
    return np.minimum(np.pi * diameter * np.maximum(lift, 0.0), cap)


def seat_area(lift, diameter, cap):
    """Compiled :func:`seat_area_reference` (a numba ufunc, equal to rounding)."""
    return _fast.seat_area(lift, diameter, cap)


def poppet_contact(delta, seat_stiffness, preload, rate):
    """Force of a seated inlet poppet pushed by a piston, and its lift.

    The inlet/exhaust poppet is massless, held on its inlet seat by a spring of
    ``preload`` F_v0 and ``rate`` k_v; its rubber face is compliant with
    stiffness k_c. With ``delta`` the piston travel beyond first contact
    (``delta <= 0``: no contact, the exhaust seat between piston and poppet
    is open by ``-delta``):

    - ``k_c delta <= F_v0``: the poppet stays seated (lift 0), force ``k_c delta``
      (the *lapped* band: both seats closed);
    - else it lifts by ``y = (k_c delta - F_v0) / (k_c + k_v)`` and pushes back with
      ``F = F_v0 + k_v y``.

    The force is continuous and piecewise linear in ``delta``.

    Parameters
    ----------
    delta : array
        Piston travel beyond contact with the poppet [m].
    seat_stiffness : array
        Contact stiffness k_c of the poppet face [N/m].
    preload : array
        Poppet spring preload F_v0 [N], >= 0.
    rate : array
        Poppet spring rate k_v [N/m], >= 0.

    Returns
    -------
    F : array
        Force of the poppet on the piston (opposing ``delta``) [N], >= 0.
    lift : array
        Inlet lift y [m], >= 0.
    """
    d = np.maximum(delta, 0.0)
    lift = np.maximum((seat_stiffness * d - preload) / (seat_stiffness + rate), 0.0)
    return seat_stiffness * (d - lift), lift


MODE_LIFT = 1e-6
"""Seat lift [m] above which :func:`seat_mode` counts a seat as open."""


def seat_mode(lift_inlet, lift_exhaust):
    """Valve mode from its seat lifts [m]: +1 inlet open (apply), -1 exhaust
    open, 0 lapped (both shut). A seat counts as open above ``MODE_LIFT`` = 1 um,
    since a regulating valve approaches its closing edge asymptotically."""
    return np.where(lift_inlet > MODE_LIFT, 1.0, np.where(lift_exhaust > MODE_LIFT, -1.0, 0.0))


def solenoid_targets(hold, exhaust, exhaust_without_hold):
    """Target openings (supply or hold path, exhaust or vent path) of a
    normally open hold valve and a normally closed exhaust valve, from the
    solenoid inputs in {0, 1}; ``exhaust_without_hold`` is ``"blow_through"``
    (the valves act independently) or ``"exhaust"`` (exhaust alone closes the
    hold valve too)."""
    h = hold > 0.5
    e = exhaust > 0.5
    closed = h | e if exhaust_without_hold == "exhaust" else h
    return np.where(closed, 0.0, 1.0), np.where(e, 1.0, 0.0)


def first_order_lag(state, target, tau):
    """Rate of a first-order lag ``ds/dt = (target - s) / tau`` [1/s]."""
    return (target - state) / tau


# ----------------------------------------------------------------- cavities
def cavity_state_specs(cavities, thermal: str) -> tuple[StateSpec, ...]:
    """State declarations of a set of gas cavities.

    One state per cavity, in the order given: its pressure ``p_<name>`` [Pa],
    or its mass ``m_<name>`` [kg] when the mass is the state
    (:func:`netsim.gas.mass_is_state`: an isentropic cavity, an isothermal one
    swept by a piston), then, adiabatic, the masses ``m_<name>`` of all.

    Parameters
    ----------
    cavities : sequence of (name, volume, doc) or (name, volume, doc, variable)
        Cavity suffix, a nominal volume [m^3] for the mass scale, a doc
        string and whether a piston changes the volume (default False).
    thermal : str
        Thermal model: ``isothermal``, ``isentropic`` or ``adiabatic``.
    """
    specs = ()
    for n, V, doc, *var in cavities:
        if mass_is_state(thermal, bool(var and var[0])):
            specs += (StateSpec(f"m_{n}", "kg", f"mass of air in the {doc}", scale=1e5 * V / (R_AIR * 293.15)),)
        else:
            specs += (StateSpec(f"p_{n}", "Pa", f"absolute pressure of the {doc}", scale=1e5),)
    if thermal == "adiabatic":
        specs += tuple(StateSpec(f"m_{n}", "kg", f"mass of air in the {doc}",
                                 scale=1e5 * V / (R_AIR * 293.15)) for n, V, doc, *_ in cavities)
    return specs


def cavity_pressure(mode, m, V, p0, T0):
    """Pressure [Pa] of a cavity whose state is its mass ``m`` [kg]
    (:func:`netsim.gas.pressure_of_mass`: isentropic ``p0 (m / (V rho0))^gamma``,
    ``rho0 = p0 / (R T0)``; isothermal ``m R T0 / V``), which evaluates the
    compiled kernels' own scalar function (:func:`netsim._fast.mass_pressure_scalar`),
    so the numpy and compiled kernels agree to the bit.

    Parameters
    ----------
    mode : str
        ``"isentropic"`` or ``"isothermal"``.
    m : array
        Mass [kg].
    V : array
        Volume [m^3].
    p0, T0 : array
        Reference pressure [Pa] and temperature [K].
    """
    if mode not in ("isentropic", "isothermal"):
        raise ValueError(f"cavity_pressure: the {mode!r} model carries the pressure as a state")
    return pressure_of_mass(mode, m, V, p0, T0)


_P_FLOOR = 1.0
_T_FLOOR = 1.0
_T_CEIL = 1e4


def cavity_temperature(mode, p, m, V, p0, T0):
    """Gas temperature of a cavity [K] for the three thermal models.

    ``isothermal``: ``T0``; ``isentropic``: ``T0 (p/p0)^((gamma-1)/gamma)``
    (seed eq. 13); ``adiabatic``: ``p V / (m R)``. The pressure is floored at
    1 Pa (isentropic) and the temperature clipped to [1, 1e4] K (adiabatic), so
    that non-physical trial states of the integrator give finite flows.

    Parameters
    ----------
    mode : str
        Thermal model.
    p : array
        Pressure [Pa].
    m : array or None
        Mass [kg] (adiabatic only).
    V : array
        Volume [m^3].
    p0, T0 : array
        Initial (reference) pressure [Pa] and temperature [K].
    """
    if mode == "isothermal":
        return T0 * np.ones_like(p)
    # floors keep T > 0 (finite orifice flows) for the non-physical trial states
    # (p <= 0) a stiff integrator may probe
    if mode == "isentropic":
        return isentropic_temperature(np.maximum(p, _P_FLOOR), p0, T0)
    return np.clip(p * V / (np.maximum(m, 1e-300) * R_AIR), _T_FLOOR, _T_CEIL)


def cavity_rates(mode, p, T, V, dVdt, mdot, H, mass_state=False):
    """dP/dt [Pa/s] and dm/dt [kg/s] of a cavity (physics.md section 4).

    Parameters
    ----------
    mode : str
        Thermal model.
    p, T, V, dVdt : array
        Pressure [Pa], temperature [K], volume [m^3], its rate [m^3/s].
    mdot, H : array
        Net mass inflow [kg/s] and net enthalpy inflow [W].
    mass_state : bool
        The cavity's state is its mass (:func:`netsim.gas.mass_is_state`):
        dP/dt is not needed and returned as None (dm/dt = mdot).
    """
    if mass_state:
        return None, mdot
    return volume_pressure_rate(mode, p, T, V, dVdt, mdot, H), mdot


def seat_flow(p1, T1, p2, T2, cda, b_lam):
    """Mass and enthalpy flow [kg/s, W] from side 1 to side 2 through a seat of
    effective area ``cda`` (:func:`netsim.gas.orifice_mass_flow`), with the
    upstream temperature blended smoothly across zero pressure difference.

    The laminar conductance of an orifice scales with ``1/sqrt(T_upstream)``,
    so when the two sides have different temperatures (an isentropic cavity
    resting against a cooler tank) the flow has a slope discontinuity exactly
    at ``p1 = p2``, where a valve sits in every hold. Inside the laminar band
    ``|p1 - p2| < (1 - b_lam) max(p1, p2)`` both the flow and its enthalpy use
    ``T_u = w T1 + (1 - w) T2`` with a C1 smoothstep weight ``w`` (1 for flow
    from side 1 beyond the band, 0 for flow from side 2), which removes the
    kink and leaves the flow outside the band unchanged.

    Parameters
    ----------
    p1, p2 : array
        Absolute pressures [Pa].
    T1, T2 : array
        Temperatures [K].
    cda : array
        Effective area Cd a [m^2].
    b_lam : array
        Laminar threshold pressure ratio [-].

    Returns
    -------
    mdot, H : array
        Mass flow [kg/s] and enthalpy flow cp T_u mdot [W], positive 1 -> 2.
    """
    return orifice_flow(p1, T1, p2, T2, cda, b_lam)
