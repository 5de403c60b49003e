"""Compiled (numba) element-wise kernels of the components' hot helpers.

Each is a numba ufunc equal, to rounding, to the numpy reference in
:mod:`components._piston`, :mod:`components.check_valve` or
:mod:`components.chamber` (``*_reference``; ``tests/test_fast_path.py``
checks them against each other on random arguments, including the branch
edges). They broadcast like any numpy ufunc (over a kernel group's instances
and an optional leading axis) and cost one call instead of the five to
fifteen numpy operations, each with its own temporary array, of the
reference. Compiled once and cached on disk (``cache=True``), like
:mod:`netsim._fast`.

NaN arguments (which only a failing integration produces, and which the
solver reports) give NaN, as in the references.
"""

from __future__ import annotations

import math

import numba

from netsim._fast import _plain, isentropic_temperature_scalar, orifice_mass_flow_scalar, upstream_temperature_scalar
from netsim.gas import CP_AIR as _CP
from netsim.gas import R_AIR as _R

_F8 = "float64("


def _sig(n):
    return [_F8 + ", ".join(["float64"] * n) + ")"]


@numba.njit(cache=True, error_model="numpy", inline="always")
def _karnopp(F, v, mass, coulomb, stick_velocity, stick_time):
    if v != v or F != F:
        return math.nan
    if abs(v) < stick_velocity:
        need = F + mass * v / stick_time
        if need < -coulomb:
            return -coulomb
        if need > coulomb:
            return coulomb
        return need
    if v > 0.0:
        return coulomb
    if v < 0.0:
        return -coulomb
    return 0.0 * coulomb


@numba.njit(cache=True, error_model="numpy", inline="always")
def _stop(x, v, lo, hi, stiffness, damping):
    if x != x or v != v:
        return math.nan
    f = 0.0
    below = lo - x
    if below > 0.0:
        f_lo = stiffness * below - damping * v
        if f_lo > 0.0:
            f = f_lo
    above = x - hi
    if above > 0.0:
        f_hi = stiffness * above + damping * v
        if f_hi > 0.0:
            f = f - f_hi
    return f


@numba.vectorize(_sig(6), cache=True)
def karnopp_friction(F, v, mass, coulomb, stick_velocity, stick_time):
    """Karnopp stick-slip friction force [N] (see :func:`components._piston.karnopp_friction`)."""
    return _karnopp(F, v, mass, coulomb, stick_velocity, stick_time)


@numba.vectorize(_sig(6), cache=True)
def stop_force(x, v, lo, hi, stiffness, damping):
    """Penalty force of the hard stops [N] (see :func:`components._piston.stop_force`)."""
    return _stop(x, v, lo, hi, stiffness, damping)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _seat(lift, diameter, cap):
    if lift != lift:
        return math.nan
    a = math.pi * diameter * (lift if lift > 0.0 else 0.0)
    return a if a < cap else cap


@numba.vectorize(_sig(3), cache=True)
def seat_area(lift, diameter, cap):
    """Curtain area min(pi d max(h, 0), cap) [m^2] (see :func:`components._piston.seat_area`)."""
    return _seat(lift, diameter, cap)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _smooth_opening(dp, crack, band):
    xi = (dp - crack) / band
    if xi != xi:
        return math.nan
    if xi < 0.0:
        xi = 0.0
    elif xi > 1.0:
        xi = 1.0
    return xi * xi * (3.0 - 2.0 * xi)


@numba.vectorize(_sig(3), cache=True)
def smooth_opening(dp, crack, band):
    """C1 smoothstep opening fraction [-] (see :func:`components.check_valve.smooth_opening`)."""
    return _smooth_opening(dp, crack, band)


@numba.njit(cache=True, error_model="numpy")
def chamber_acceleration_scalar(p, x, v, area, p_atm, f0, ks, k_load, xc, stroke, k_stop, c_stop, viscous,
                                mass, coulomb, stick_velocity, stick_time):
    """Scalar body of :func:`chamber_acceleration` (for compiled kernels)."""
    xl = x - xc
    F = area * (p - p_atm) - f0 - ks * x - k_load * (xl if xl > 0.0 else 0.0)
    F = F + _stop(x, v, 0.0, stroke, k_stop, c_stop) - viscous * v
    return (F - _karnopp(F, v, mass, coulomb, stick_velocity, stick_time)) / mass


@numba.vectorize(_sig(17), cache=True)
def chamber_acceleration(p, x, v, area, p_atm, f0, ks, k_load, xc, stroke, k_stop, c_stop, viscous,
                         mass, coulomb, stick_velocity, stick_time):
    """dv/dt [m/s^2] of the brake chamber's push rod: gas, spring and brake
    load, the hard stops, viscous and Karnopp friction, in the order of
    :meth:`components.chamber.BrakeChamber.derivatives`."""
    return chamber_acceleration_scalar(p, x, v, area, p_atm, f0, ks, k_load, xc, stroke, k_stop, c_stop,
                                       viscous, mass, coulomb, stick_velocity, stick_time)


# export the plain numpy ufuncs behind numba's DUFuncs (netsim._fast._plain says why)
karnopp_friction = _plain(karnopp_friction)
stop_force = _plain(stop_force)
seat_area = _plain(seat_area)
smooth_opening = _plain(smooth_opening)
chamber_acceleration = _plain(chamber_acceleration)


@numba.njit(cache=True, error_model="numpy")
def line_rates1(p, T, F, Pa, Pb, Ta, Tb, kR, V, tau_d, A_ell, r_lam, re_per_mdot, f0, f1, damped, turbulent,
                p_floor, blasius_cross, out):
    """Derivatives of ONE lumped line (:meth:`components.line.Line.derivatives`),
    in the numpy kernel's order of operations: the body of :func:`line_rates`,
    also called by the compiled whole-network kernel
    (:mod:`components._compiled_flow`).

    ``p``, ``T`` (N,) node pressures and temperatures; ``F`` (N+1,) face mass
    flows; ``Pa``, ``Pb``, ``Ta``, ``Tb`` the end nodes; ``V`` (N,);
    ``A_ell``, ``r_lam`` (nf,) for the state faces ``f0 .. f1-1``. Writes
    ``out`` (N + nf,): dp/dt of the nodes, then dmdot/dt of the state faces.
    """
    N = p.shape[0]
    for j in range(N):
        out[j] = kR * T[j] * (F[j] - F[j + 1]) / V[j]
    for jj in range(f0, f1):
        # extended nodes: 0 = end a, 1..N = p0..p{N-1}, N+1 = end b
        if jj == 0:
            pl, Tl = Pa, Ta
            ql = pl
        else:
            pl, Tl = p[jj - 1], T[jj - 1]
            ql = pl + tau_d * out[jj - 1] if damped else pl
        if jj == N:
            pr, Tr = Pb, Tb
            qr = pr
        else:
            pr, Tr = p[jj], T[jj]
            qr = pr + tau_d * out[jj] if damped else pr
        rho = (0.5 / 287.05) * ((pl if pl > p_floor else p_floor) / Tl
                                + (pr if pr > p_floor else p_floor) / Tr)
        k = jj - f0
        mdot = F[jj]
        fr = r_lam[k] * mdot / rho
        if turbulent:
            re = abs(mdot) * re_per_mdot
            sr = math.sqrt(re)
            r34 = sr * math.sqrt(sr)  # re ** 0.75 (two square roots cost less than a pow)
            fr = fr * math.sqrt(1.0 + (r34 / blasius_cross) ** 2)
        out[N + k] = A_ell[k] * (ql - qr - fr)


@numba.njit(cache=True, error_model="numpy")
def line_rates(p, T, F, Pa, Pb, Ta, Tb, kR, V, tau_d, A_ell, r_lam, re_per_mdot, f0, f1, damped, turbulent,
               p_floor, blasius_cross, out):
    """Derivatives of the lumped line ladder (:meth:`components.line.Line.derivatives`),
    in the numpy kernel's order of operations (:func:`line_rates1` per line).

    ``p``, ``T`` (B, n, N) node pressures and temperatures; ``F`` (B, n, N+1)
    face mass flows; ``Pa``, ``Pb``, ``Ta``, ``Tb`` (B, n) the end nodes;
    ``V`` (n, N); ``tau_d``, ``re_per_mdot`` (n,); ``A_ell``, ``r_lam`` (n, nf)
    for the state faces ``f0 .. f1-1``. Writes ``out`` (B, n, N + nf): dp/dt of
    the nodes, then dmdot/dt of the state faces.
    """
    B, n, N = p.shape
    for b in range(B):
        for i in range(n):
            line_rates1(p[b, i], T[b, i], F[b, i], Pa[b, i], Pb[b, i], Ta[b, i], Tb[b, i], kR, V[i], tau_d[i],
                        A_ell[i], r_lam[i], re_per_mdot[i], f0, f1, damped, turbulent, p_floor, blasius_cross,
                        out[b, i])


@numba.njit(cache=True, error_model="numpy", inline="always")
def _seat_flow(p1, T1, p2, T2, cda, b_lam):
    """netsim.gas.orifice_flow for one seat: (mdot, H) from 1 to 2."""
    Tu = upstream_temperature_scalar(p1, T1, p2, T2, b_lam)
    m = orifice_mass_flow_scalar(p1, Tu, p2, Tu, cda, b_lam)
    return m, _CP * Tu * m


@numba.njit(cache=True, error_model="numpy", inline="always")
def _clip(v, lo, hi):
    return lo if v < lo else (hi if v > hi else v)


@numba.njit(cache=True, error_model="numpy", inline="always")
def solenoid_targets_scalar(hold, exhaust, exhaust_alone):
    """Scalar body of :func:`components._piston.solenoid_targets`: target
    openings (hold / supply path, exhaust / vent path) [-] from the solenoid
    inputs; ``exhaust_alone`` 0.0 for ``"blow_through"``, else ``"exhaust"``
    (exhaust alone closes the hold valve too)."""
    h = hold > 0.5
    e = exhaust > 0.5
    closed = (h or e) if exhaust_alone != 0.0 else h
    return (0.0 if closed else 1.0), (1.0 if e else 0.0)


@numba.njit(cache=True, error_model="numpy", inline="always")
def poppet_contact_scalar(delta, seat_stiffness, preload, rate):
    """Scalar body of :func:`components._piston.poppet_contact`: (force [N], inlet lift [m])
    of a seated poppet pushed by a piston ``delta`` [m] beyond first contact."""
    d = 0.0 if delta < 0.0 else delta  # (NaN passes through, as np.maximum)
    lift = (seat_stiffness * d - preload) / (seat_stiffness + rate)
    lift = 0.0 if lift < 0.0 else lift
    return seat_stiffness * (d - lift), lift


@numba.njit(cache=True, error_model="numpy", inline="always")
def cavity_temperature_scalar(mode, p, m, V, p0, T0):
    """Scalar body of :func:`components._piston.cavity_temperature` [K], with the
    thermal model as a number: 0 isothermal, 1 isentropic, 2 adiabatic
    (``m`` [kg] read only then)."""
    if mode == 0.0:
        return T0
    if mode == 1.0:
        return isentropic_temperature_scalar(p, p0, T0)
    return _clip(p * V / ((1e-300 if m < 1e-300 else m) * _R), 1.0, 1e4)


@numba.njit(cache=True, error_model="numpy", inline="always")
def foot_valve_flows_scalar(pp, ps, pedal, p_s1, T_s1, p_s2, T_s2, p_d1, T_d1, p_d2, T_d2, p_ex, T_ex, Q, i):
    """Seat flows of one :class:`components.foot_valve.FootValve` instance
    (``_sections`` then ``_flows``, in their order of operations): ``pp``,
    ``ps`` primary and secondary cavity pressures [Pa], ``pedal`` [-], the
    pressures [Pa] and temperatures [K] of the ports primary_supply,
    secondary_supply, primary_delivery, secondary_delivery and exhaust, and
    ``Q[:, i]`` whose first 22 rows are the parameters in
    :data:`FOOT_VALVE_PARAMS` order. Returns (m_in1, h_in1, m_ex1, h_ex1,
    m_in2, h_in2, m_ex2, h_ex2) [kg/s, W], inlets supply -> delivery,
    exhausts delivery -> exhaust. Shared by :func:`foot_valve_flows` and the
    compiled whole-network kernel (:mod:`components._compiled_valves`)."""
    p_atm, stroke, k_grad, free, lift_ex, f0p = Q[0, i], Q[1, i], Q[2, i], Q[3, i], Q[4, i], Q[5, i]
    kp, a_p, k1, fv0, kv, gap = Q[6, i], Q[7, i], Q[8, i], Q[9, i], Q[10, i], Q[11, i]
    a_relay, a_sec, f0s, ks, cd = Q[12, i], Q[13, i], Q[14, i], Q[15, i], Q[16, i]
    d_in, a_inp, d_ex, a_exp, b = Q[17, i], Q[18, i], Q[19, i], Q[20, i], Q[21, i]
    g1 = pp - p_atm
    g2 = ps - p_atm
    f1 = k_grad * (pedal * stroke - free - lift_ex) - f0p - kp * lift_ex - a_p * g1
    h1 = _clip(-f1 / k1, 0.0, lift_ex)
    y1_free = (f1 - fv0) / (k1 + kv)
    y1_free = y1_free if y1_free > 0.0 else 0.0
    y1 = y1_free if y1_free < gap else gap
    push = (k1 + kv) * (y1_free - y1)
    f2 = a_relay * g1 + push - a_sec * g2 - f0s - ks * lift_ex
    h2 = _clip(-f2 / ks, 0.0, lift_ex)
    y2 = (f2 - fv0) / (ks + kv)
    y2 = y2 if y2 > 0.0 else 0.0
    m_in1, h_in1 = _seat_flow(p_s1, T_s1, p_d1, T_d1, cd * _seat(y1, d_in, a_inp), b)
    m_ex1, h_ex1 = _seat_flow(p_d1, T_d1, p_ex, T_ex, cd * _seat(h1, d_ex, a_exp), b)
    m_in2, h_in2 = _seat_flow(p_s2, T_s2, p_d2, T_d2, cd * _seat(y2, d_in, a_inp), b)
    m_ex2, h_ex2 = _seat_flow(p_d2, T_d2, p_ex, T_ex, cd * _seat(h2, d_ex, a_exp), b)
    return m_in1, h_in1, m_ex1, h_ex1, m_in2, h_in2, m_ex2, h_ex2


@numba.njit(cache=True, error_model="numpy")
def foot_valve_flows(pp, ps, pedal, P, T, Q, out):
    """Seat flows of :class:`components.foot_valve.FootValve`
    (:func:`foot_valve_flows_scalar` per instance) of flattened arrays:
    ``pp``, ``ps``, ``pedal`` (k,) primary and secondary cavity pressures and
    pedal; ``P``, ``T`` (5, k) at the ports primary_supply, secondary_supply,
    primary_delivery, secondary_delivery, exhaust; ``Q`` (22, k) the
    parameters in :data:`FOOT_VALVE_PARAMS` order.
    Writes ``out`` (8, k): m_in1, h_in1, m_ex1, h_ex1, m_in2, h_in2, m_ex2, h_ex2."""
    for i in range(pp.size):
        r = foot_valve_flows_scalar(pp[i], ps[i], pedal[i], P[0, i], T[0, i], P[1, i], T[1, i], P[2, i], T[2, i],
                                    P[3, i], T[3, i], P[4, i], T[4, i], Q, i)
        for k in range(8):
            out[k, i] = r[k]


FOOT_VALVE_PARAMS = ("p_atm", "plunger_stroke", "graduating_rate", "free_travel", "exhaust_lift",
                     "primary_spring_preload", "primary_spring_rate", "primary_area", "k1", "valve_preload",
                     "valve_rate", "piston_gap", "relay_area", "secondary_area", "secondary_preload",
                     "secondary_spring_rate", "cd", "inlet_seat_diameter", "inlet_port_area",
                     "exhaust_seat_diameter", "exhaust_port_area", "b_lam")
"""Parameter rows of :func:`foot_valve_flows`."""
