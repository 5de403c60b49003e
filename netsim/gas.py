"""Ideal-gas and compressible orifice-flow physics as pure SI functions.

Every function works element-wise on numpy arrays (or plain floats) and never
returns NaN or Inf for finite, non-negative pressures and positive
temperatures, including zero flow, equal pressures and zero pressure.

Conventions: absolute pressures [Pa], temperatures [K], mass flow [kg/s],
air as an ideal gas with ``R = 287.05`` J/(kg K) and ``GAMMA = 1.4``.

References
----------
.. [1] Acarman, T., Ozguner, U., Hatipoglu, C., Igusky, A.-M., "Pneumatic
   Brake System Modeling for Systems Analysis", SAE 2000-01-3414, 2000,
   eqs. (1), (2), (8), (10), (11), (13).
.. [2] Jobson, D. A., "On the flow of a compressible fluid through orifices",
   Proc. IMechE 169, 767-772, 1955.
.. [3] ISO 6358-1:2013, Pneumatic fluid power - Determination of flow-rate
   characteristics of components using compressible fluids.
.. [4] Anderson, B. W., The Analysis and Design of Pneumatic Systems, Wiley, 1967.
"""

from __future__ import annotations

import math

import numpy as np

from . import _fast

__all__ = [
    "R_AIR",
    "GAMMA",
    "CP_AIR",
    "R_CRIT",
    "LAMBDA1",
    "LAMBDA2",
    "B_LAM_DEFAULT",
    "flow_function",
    "normalized_flow",
    "jobson_contraction",
    "orifice_mass_flow",
    "orifice_mass_flow_reference",
    "orifice_flow",
    "isentropic_temperature_reference",
    "iso6358_mass_flow",
    "isentropic_temperature",
    "isentropic_pressure",
    "isentropic_pressure_reference",
    "mass_is_state",
    "pressure_of_mass",
    "mass_of_pressure",
    "speed_of_sound",
    "density",
    "THERMAL_MODES",
    "volume_pressure_rate",
]

R_AIR = 287.05
"""Specific gas constant of dry air [J/(kg K)]."""

GAMMA = 1.4
"""Ratio of specific heats of air [-]."""

CP_AIR = GAMMA * R_AIR / (GAMMA - 1.0)
"""Specific heat at constant pressure of air, gamma R / (gamma - 1) [J/(kg K)]."""

R_CRIT = (2.0 / (GAMMA + 1.0)) ** (GAMMA / (GAMMA - 1.0))
"""Critical pressure ratio r_c = (2/(gamma+1))^(gamma/(gamma-1)) = 0.5283 [-]."""

LAMBDA1 = math.sqrt(2.0 * GAMMA / (GAMMA - 1.0))
"""Seed constant lambda1 = sqrt(2 gamma/(gamma-1)) = 2.6458 [-]."""

LAMBDA2 = math.sqrt(GAMMA * (2.0 / (GAMMA + 1.0)) ** ((GAMMA + 1.0) / (GAMMA - 1.0)))
"""Seed constant lambda2 = sqrt(gamma (2/(gamma+1))^((gamma+1)/(gamma-1))) = 0.6847 [-]."""

B_LAM_DEFAULT = 0.999
"""Default pressure ratio above which the orifice flow is taken as laminar (linear in dp)."""

_F_CHOKED = LAMBDA2 / math.sqrt(2.0)  # f(r) on the choked branch, 0.4842


def _f_subsonic(r):
    """Subsonic branch of f(r), valid for r in [r_c, 1]; zero at r = 1."""
    r = np.clip(r, 0.0, 1.0)
    g = GAMMA
    inner = g / (g - 1.0) * (r ** (2.0 / g) - r ** ((g + 1.0) / g))
    return np.sqrt(np.maximum(inner, 0.0))


def flow_function(r, b_lam=None):
    """Compressible orifice flow function f(r) of the seed's eq. (2).

    .. math::
        f(r) = \\sqrt{\\tfrac{\\gamma}{\\gamma-1}(r^{2/\\gamma} - r^{(\\gamma+1)/\\gamma})},
        \\quad r_c \\le r \\le 1 \\qquad
        f(r) = \\sqrt{\\tfrac{\\gamma}{2}\\left(\\tfrac{2}{\\gamma+1}\\right)^{(\\gamma+1)/(\\gamma-1)}},
        \\quad 0 \\le r < r_c

    With ``b_lam`` given (a ratio in (r_c, 1)), the branch above ``b_lam`` is
    replaced by the laminar line ``f(b_lam) (1 - r) / (1 - b_lam)``, matched in
    value at ``b_lam``, so that df/dr stays finite at r = 1 (physics.md sec. 1).

    Parameters
    ----------
    r : float or array
        Pressure ratio downstream / upstream, in [0, 1] [-].
    b_lam : float, optional
        Laminar threshold ratio [-]. None gives the pure isentropic law.

    Returns
    -------
    f : float or array
        Flow function [-]; mdot = Cd a P_u sqrt(2/(R T_u)) f(r).

    Examples
    --------
    Choked value and continuity at the critical ratio (Anderson 1967, ch. 2):

    >>> round(float(flow_function(0.0)), 4), round(float(flow_function(R_CRIT)), 4)
    (0.4842, 0.4842)
    >>> float(flow_function(1.0))
    0.0
    """
    r = np.asarray(r, dtype=float)
    f = np.where(r < R_CRIT, _F_CHOKED, _f_subsonic(r))
    if b_lam is not None:
        b_lam = np.asarray(b_lam, dtype=float)
        f_b = _f_subsonic(b_lam)
        f = np.where(r > b_lam, f_b * (1.0 - np.minimum(r, 1.0)) / (1.0 - b_lam), f)
    return f if f.ndim else float(f)


def normalized_flow(r):
    """Seed's normalized flow fraction F(r) in [0, 1] (eqs. 10-11).

    ``F = (lambda1/lambda2) sqrt(r^(2/gamma) - r^((gamma+1)/gamma))`` subsonic,
    ``F = 1`` choked; equal to ``f(r) / f(0)``.

    Parameters
    ----------
    r : float or array
        Pressure ratio downstream / upstream [-].

    Returns
    -------
    F : float or array
        Fraction of choked flow [-].

    Examples
    --------
    >>> float(normalized_flow(0.2)), float(normalized_flow(1.0))
    (1.0, 0.0)
    """
    f = np.asarray(flow_function(r)) / _F_CHOKED
    return f if f.ndim else float(f)


def _phi2(r):
    """phi(r)^2 = (2 gamma/(gamma-1)) (r^(2/gamma) - r^((gamma+1)/gamma))."""
    g = GAMMA
    return 2.0 * g / (g - 1.0) * (r ** (2.0 / g) - r ** ((g + 1.0) / g))


def jobson_contraction(r, ci=0.611):
    """Jobson's (1955) contraction coefficient Cc(r) of a sharp-edged orifice.

    With the force defect coefficient ``f_d = 1/Ci - 1/(2 Ci^2)``:

    - r > r_c: ``Cc = [1 - sqrt(1 - 4 f_d r^(2/g) (1-r) / phi(r)^2)] / (2 f_d r^(1/g))``
    - r <= r_c: ``b = (r_c - r) r_c^(1/g) / phi_c^2``,
      ``Cc = [1 + b - sqrt((1+b)^2 - 4 f_d r_c^(2/g) (1-r) / phi_c^2)] / (2 f_d r_c^(1/g))``

    with ``phi_c^2 = lambda2^2``. As r -> 1, (1 - r)/phi^2 -> 1/2 and Cc -> Ci;
    that limit is used for r within 1e-6 of 1 (the 0/0 form).

    Parameters
    ----------
    r : float or array
        Pressure ratio downstream / upstream, in [0, 1] [-].
    ci : float
        Contraction coefficient for incompressible flow [-] (0.611 for a
        sharp-edged orifice). Values <= 0.5 give f_d <= 0; above about 0.75
        the constant-f_d formula is no longer monotone in r (Cc dips below Ci
        before returning to it at r = 1), outside the sharp-edged orifices the
        theory is for; :class:`components.Orifice` accepts (0.5, 0.75].

    Returns
    -------
    cc : float or array
        Contraction coefficient [-].

    Examples
    --------
    The published checks for Ci = 0.611 (physics.md sec. 2):

    >>> [round(float(jobson_contraction(x)), 4) for x in (0.0, R_CRIT, 1.0)]
    [0.8724, 0.7414, 0.611]
    """
    from . import _fast

    cc = _fast.jobson_contraction(np.asarray(r, dtype=float), np.asarray(ci, dtype=float))
    return cc if np.ndim(cc) else float(cc)


def orifice_mass_flow(p1, T1, p2, T2, cda, b_lam=B_LAM_DEFAULT):
    """Bidirectional isentropic orifice mass flow from side 1 to side 2 (compiled).

    See :func:`orifice_mass_flow_reference` for the equations; this is the
    same law as a numba ufunc (equal to rounding).

    Examples
    --------
    >>> round(float(orifice_mass_flow(951e3, 298.0, 101325.0, 293.15, 16e-6)), 5)
    0.03562
    """
    m = _fast.orifice_mass_flow(p1, T1, p2, T2, cda, 2.0 if b_lam is None else b_lam)
    return m if np.ndim(m) else float(m)


def orifice_flow(p1, T1, p2, T2, cda, b_lam=B_LAM_DEFAULT):
    """Mass and enthalpy flow from side 1 to side 2 through an orifice, smooth at zero flow.

    The laminar conductance scales with ``1/sqrt(T_u)``, so with different
    temperatures on the two sides the plain law (:func:`orifice_mass_flow`)
    has a slope jump exactly at ``p1 = p2``, where every valve sits in a hold.
    Inside the laminar band ``|p1 - p2| < (1 - b_lam) max(p1, p2)`` this uses
    the upstream temperature ``T_u = w T1 + (1 - w) T2`` with a C1 smoothstep
    weight ``w`` (1 for flow from side 1 beyond the band, 0 from side 2), for
    the flow and its enthalpy ``H = cp T_u mdot``; outside the band it is the
    plain law.

    Parameters
    ----------
    p1, p2 : float or array
        Absolute pressures [Pa].
    T1, T2 : float or array
        Temperatures [K].
    cda : float or array
        Effective area Cd a [m^2].
    b_lam : float or array
        Laminar threshold pressure ratio [-].

    Returns
    -------
    mdot : array
        Mass flow from 1 to 2 [kg/s].
    H : array
        Enthalpy flow from 1 to 2 [W].

    Examples
    --------
    Equal temperatures: the plain law, and H = cp T mdot:

    >>> m, H = orifice_flow(5e5, 300.0, 2e5, 300.0, 1e-5)
    >>> round(float(m), 6), round(float(H / (CP_AIR * 300.0 * m)), 12)
    (0.011667, 1.0)
    """
    b_lam = 2.0 if b_lam is None else b_lam  # None: the pure isentropic law, no laminar band
    Tu = _fast.upstream_temperature(p1, T1, p2, T2, b_lam)
    m = _fast.orifice_mass_flow(p1, Tu, p2, Tu, cda, b_lam)
    return m, CP_AIR * Tu * m


def orifice_mass_flow_reference(p1, T1, p2, T2, cda, b_lam=B_LAM_DEFAULT):
    """Bidirectional isentropic orifice mass flow from side 1 to side 2.

    .. math:: \\dot m = C_d a P_u \\sqrt{2/(R T_u)} f(P_d/P_u)

    The upstream side u is whichever has the higher pressure; the result is
    positive from 1 to 2 and negative for reverse flow. Near equal pressures the
    laminar branch of :func:`flow_function` keeps the flow linear in p1 - p2.
    Zero pressures on both sides give zero flow.

    Parameters
    ----------
    p1, p2 : float or array
        Absolute pressures on side 1 and side 2 [Pa].
    T1, T2 : float or array
        Gas temperatures on side 1 and side 2 [K]; the upstream one is used.
    cda : float or array
        Effective area Cd * a [m^2], >= 0.
    b_lam : float or None
        Laminar threshold pressure ratio [-].

    Returns
    -------
    mdot : float or array
        Mass flow from 1 to 2 [kg/s].

    Examples
    --------
    Choked flow of air at 951 kPa, 298 K through Cd a = 16 mm^2 to atmosphere
    (Anderson 1967, eq. 2.32 form: 0.0404 P_u Cd a / sqrt(T_u)):

    >>> round(float(orifice_mass_flow(951e3, 298.0, 101325.0, 293.15, 16e-6)), 5)
    0.03562
    """
    p1 = np.asarray(p1, dtype=float)
    p2 = np.asarray(p2, dtype=float)
    fwd = p1 >= p2
    pu = np.maximum(np.where(fwd, p1, p2), 0.0)
    pd = np.maximum(np.where(fwd, p2, p1), 0.0)
    Tu = np.where(fwd, T1, T2)
    r = pd / np.where(pu > 0.0, pu, 1.0)
    f = flow_function(r, b_lam)
    m = cda * pu * np.sqrt(2.0 / (R_AIR * Tu)) * f
    m = np.where(fwd, m, -m)
    return m if m.ndim else float(m)


def iso6358_mass_flow(p_u, T_u, p_d, C, b, rho0=1.185, T0=293.15):
    """ISO 6358 mass flow through a component from its sonic conductance.

    ``mdot = C rho0 P_u sqrt(T0/T_u)`` for r <= b, times
    ``sqrt(1 - ((r - b)/(1 - b))^2)`` for r > b (one direction, P_u >= P_d).

    Parameters
    ----------
    p_u, p_d : float or array
        Upstream and downstream absolute pressure [Pa], p_d <= p_u.
    T_u : float or array
        Upstream temperature [K].
    C : float
        Sonic conductance [m^3/(s Pa)].
    b : float
        Critical pressure ratio [-].
    rho0 : float
        Reference density, ANR [kg/m^3].
    T0 : float
        Reference temperature, ANR [K].

    Returns
    -------
    mdot : float or array
        Mass flow [kg/s].

    Examples
    --------
    >>> C = 1e-8   # 1 dm^3/(s bar)
    >>> round(float(iso6358_mass_flow(600e3, 293.15, 100e3, C, 0.3)) * 1e3, 4)
    7.11
    """
    r = np.clip(np.asarray(p_d, float) / np.maximum(np.asarray(p_u, float), 1e-300), 0.0, 1.0)
    choked = C * rho0 * p_u * np.sqrt(T0 / np.asarray(T_u, float))
    x = np.clip((r - b) / (1.0 - b), 0.0, 1.0)
    m = np.where(r <= b, choked, choked * np.sqrt(1.0 - x * x))
    return m if np.ndim(m) else float(m)


def isentropic_temperature(p, p0, T0):
    """Temperature of gas compressed or expanded isentropically (seed eq. 13), compiled.

    See :func:`isentropic_temperature_reference`.

    Examples
    --------
    >>> round(float(isentropic_temperature(951e3, 101325.0, 298.0)), 1)
    565.0
    """
    T = _fast.isentropic_temperature(p, p0, T0)
    return T if np.ndim(T) else float(T)


def isentropic_temperature_reference(p, p0, T0):
    """Temperature of gas compressed or expanded isentropically (seed eq. 13).

    .. math:: T = T_0 (P/P_0)^{(\\gamma-1)/\\gamma}

    Parameters
    ----------
    p : float or array
        Pressure [Pa] (values below 1 Pa, which only solver trial states
        reach, are taken as 1 Pa so that T stays positive).
    p0 : float or array
        Reference (initial) pressure [Pa].
    T0 : float or array
        Reference (initial) temperature [K].

    Returns
    -------
    T : float or array
        Temperature [K].

    Examples
    --------
    Air at 298 K compressed from 101.325 kPa to 951 kPa:

    >>> round(float(isentropic_temperature(951e3, 101325.0, 298.0)), 1)
    565.0
    """
    T = T0 * (np.maximum(p, 1.0) / p0) ** ((GAMMA - 1.0) / GAMMA)
    return T if np.ndim(T) else float(T)


def isentropic_pressure(m, V, p0, T0):
    """Pressure of a mass of air on the isentrope through (p0, T0), compiled.

    See :func:`isentropic_pressure_reference`.

    Examples
    --------
    >>> round(float(isentropic_pressure(2 * 1e-3 * 101325.0 / (R_AIR * 293.15), 1e-3, 101325.0, 293.15)))
    267398
    """
    p = _fast.isentropic_pressure(m, V, p0, T0)
    return p if np.ndim(p) else float(p)


def isentropic_pressure_reference(m, V, p0, T0):
    """Pressure of ``m`` of air in ``V`` on the isentrope through (p0, T0).

    .. math:: P = P_0 (\\rho / \\rho_0)^\\gamma, \\quad \\rho = m / V,
              \\quad \\rho_0 = P_0 / (R T_0)

    the inverse of ``m = V rho_0 (P/P_0)^(1/gamma)``; with it the
    temperature :func:`isentropic_temperature` ``T_0 (P/P_0)^((gamma-1)/gamma)``
    equals ``P V / (m R)``. The isentropic volumes carry ``m`` as their state
    and take their pressure from this (physics.md sec. 4: mass conservation
    by construction).

    Parameters
    ----------
    m : float or array
        Mass of air [kg]. A negative mass (which only solver trial states
        reach) gives the odd extension ``-P_0 (-rho/rho_0)^gamma``: continuous
        and monotonic through 0, never NaN.
    V : float or array
        Volume [m^3], > 0.
    p0, T0 : float or array
        Reference (initial) pressure [Pa] and temperature [K].

    Returns
    -------
    p : float or array
        Absolute pressure [Pa].

    Examples
    --------
    Twice the reference density: 2^1.4 = 2.639 times the reference pressure:

    >>> round(float(isentropic_pressure_reference(2 * 1e-3 * 101325.0 / (R_AIR * 293.15), 1e-3, 101325.0, 293.15)))
    267398
    """
    r = np.asarray(m, float) * (R_AIR * np.asarray(T0, float)) / (np.asarray(V, float) * np.asarray(p0, float))
    p = np.sign(r) * np.asarray(p0, float) * np.abs(r) ** GAMMA
    return p if np.ndim(p) else float(p)


def mass_is_state(mode, variable_volume):
    """True if a volume of thermal model ``mode`` carries its mass ``m`` [kg]
    as its state instead of its pressure (physics.md sec. 4).

    An ``isentropic`` volume, and an ``isothermal`` one whose volume changes
    (a chamber, a piston cavity), have a mass that is a nonlinear function of
    the pressure (``V rho_0 (P/P_0)^(1/gamma)``, ``P V(x) / (R T)``): with ``P``
    as the state the integrator would keep the total mass of a closed network
    only to its tolerance. With ``m`` as the state, ``dm/dt`` is the sum of the
    port flows, linear in them, and the total is kept to round-off; the
    pressure follows from :func:`pressure_of_mass`. ``adiabatic`` volumes carry
    both ``P`` and ``m``; an isothermal volume of fixed size keeps ``P``
    (its mass ``P V / (R T)`` is linear in it).

    Parameters
    ----------
    mode : str
        One of :data:`THERMAL_MODES`.
    variable_volume : bool
        Whether the volume changes (a moving piston).

    Examples
    --------
    >>> mass_is_state("isentropic", False), mass_is_state("isothermal", True), mass_is_state("isothermal", False)
    (True, True, False)
    """
    if mode not in THERMAL_MODES:
        raise ValueError(f"thermal mode must be one of {THERMAL_MODES}, not {mode!r}")
    return mode == "isentropic" or (mode == "isothermal" and bool(variable_volume))


def pressure_of_mass(mode, m, V, p0, T0):
    """Pressure [Pa] of a volume whose state is its mass (:func:`mass_is_state`).

    - ``isentropic``: ``P = P_0 (m / (V rho_0))^gamma``, ``rho_0 = P_0/(R T_0)``
      (:func:`isentropic_pressure`);
    - ``isothermal``: ``P = m R T_0 / V``.

    Parameters
    ----------
    mode : str
        ``"isentropic"`` or ``"isothermal"``.
    m : array
        Mass of air [kg].
    V : array
        Volume [m^3] (its current value for a chamber, ``V_d + A_p x``).
    p0, T0 : array
        Reference pressure [Pa] (the isentrope's) and temperature [K] (the
        isentrope's, or the isothermal model's fixed T).

    Returns
    -------
    p : array
        [Pa]

    Examples
    --------
    >>> round(pressure_of_mass("isothermal", 1.2e-3, 1e-3, 1e5, 293.15))
    100978
    """
    if mode not in ("isentropic", "isothermal"):
        raise ValueError(f"pressure_of_mass: thermal mode must be 'isentropic' or 'isothermal', not {mode!r}")
    p = _fast.mass_pressure(1.0 if mode == "isentropic" else 0.0, m, V, p0, T0)  # the kernels' own rule
    return p if np.ndim(p) else float(p)


def mass_of_pressure(mode, p, V, p0, T0):
    """Mass [kg] of a volume at pressure ``p`` [Pa]: the inverse of :func:`pressure_of_mass`.

    - ``isentropic``: ``m = V rho_0 (P/P_0)^(1/gamma)``, ``rho_0 = P_0/(R T_0)``;
    - ``isothermal`` (and ``adiabatic`` at ``T_0``): ``m = P V / (R T_0)``.

    Parameters
    ----------
    mode : str
        One of :data:`THERMAL_MODES`.
    p : array
        Absolute pressure [Pa], > 0.
    V : array
        Volume [m^3].
    p0, T0 : array
        Reference pressure [Pa] and temperature [K].

    Returns
    -------
    m : array
        [kg]

    Examples
    --------
    >>> m = mass_of_pressure("isentropic", 5e5, 1e-3, 1e5, 293.15)
    >>> round(pressure_of_mass("isentropic", m, 1e-3, 1e5, 293.15))
    500000
    """
    if mode == "isentropic":  # (odd in p: -m(-p) for the negative trial pressures of a root finder)
        r = np.asarray(p, float) / p0
        m = V * (p0 / (R_AIR * T0)) * np.sign(r) * np.abs(r) ** (1.0 / GAMMA)
        return m if np.ndim(m) else float(m)
    if mode in THERMAL_MODES:
        return p * V / (R_AIR * T0)
    raise ValueError(f"thermal mode must be one of {THERMAL_MODES}, not {mode!r}")


def speed_of_sound(T):
    """Speed of sound in air, c = sqrt(gamma R T) [m/s].

    Parameters
    ----------
    T : float or array
        Temperature [K].

    Examples
    --------
    >>> round(speed_of_sound(298.0), 1)
    346.1
    """
    c = np.sqrt(GAMMA * R_AIR * np.asarray(T, float))
    return c if np.ndim(c) else float(c)


def density(p, T):
    """Ideal-gas density rho = P / (R T) [kg/m^3].

    Parameters
    ----------
    p : float or array
        Absolute pressure [Pa].
    T : float or array
        Temperature [K].

    Examples
    --------
    >>> round(density(101325.0, 293.15), 4)
    1.2041
    """
    rho = np.asarray(p, float) / (R_AIR * np.asarray(T, float))
    return rho if np.ndim(rho) else float(rho)


THERMAL_MODES = ("isothermal", "isentropic", "adiabatic")
"""Thermal models of a control volume (physics.md section 4)."""


def volume_pressure_rate(mode, p, T, V, dVdt, mdot_in, H_in):
    """dP/dt of a control volume for the three thermal models.

    - ``isothermal``: ``dP/dt = (R T mdot - P dV/dt) / V``
    - ``isentropic`` (seed eq. 6/9): ``dP/dt = gamma (R T mdot - P dV/dt) / V``
    - ``adiabatic`` (energy balance): ``dP/dt = ((gamma-1) H - gamma P dV/dt) / V``,
      where ``H = cp (sum mdot_in T_source - mdot_out T)`` is the net enthalpy inflow.

    Parameters
    ----------
    mode : str
        One of :data:`THERMAL_MODES`.
    p : array
        Pressure [Pa].
    T : array
        Gas temperature [K].
    V : array
        Volume [m^3].
    dVdt : array
        Rate of change of the volume [m^3/s].
    mdot_in : array
        Net mass inflow [kg/s].
    H_in : array
        Net enthalpy inflow [W] (used by ``adiabatic`` only).

    Returns
    -------
    dpdt : array
        [Pa/s]

    Examples
    --------
    Filling 1 L at 293.15 K with 1 g/s: isothermal 84.1 kPa/s, isentropic 1.4 times that:

    >>> a = volume_pressure_rate("isothermal", 1e5, 293.15, 1e-3, 0.0, 1e-3, 0.0)
    >>> b = volume_pressure_rate("isentropic", 1e5, 293.15, 1e-3, 0.0, 1e-3, 0.0)
    >>> round(a), round(b / a, 6)
    (84149, 1.4)
    """
    if mode == "adiabatic":
        return ((GAMMA - 1.0) * H_in - GAMMA * p * dVdt) / V
    if mode == "isentropic":
        return GAMMA * (R_AIR * T * mdot_in - p * dVdt) / V
    if mode == "isothermal":
        return (R_AIR * T * mdot_in - p * dVdt) / V
    raise ValueError(f"thermal mode must be one of {THERMAL_MODES}, not {mode!r}")
