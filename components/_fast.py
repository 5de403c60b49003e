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
import numpy as np

from netsim._fast import (_plain, isentropic_temperature_scalar, lazy_vectorize, mass_pressure,  # noqa: F401
                          mass_pressure_scalar, orifice_mass_flow_scalar, upstream_temperature_scalar)
from netsim.gas import CP_AIR as _CP
from netsim.gas import GAMMA, R_CRIT
from netsim.gas import R_AIR as _R

# ----------------------------------------------------------------- volumes (the compiled kernels' gas balance)
@numba.njit(cache=True, error_model="numpy", inline="always")
def _pressure_rate(mode, p, T, V, dVdt, mdot, H):
    """netsim.gas.volume_pressure_rate (mode 0 isothermal, 1 isentropic, 2 adiabatic)."""
    if mode == 2.0:
        return ((GAMMA - 1.0) * H - GAMMA * p * dVdt) / V
    if mode == 1.0:
        return GAMMA * (_R * T * mdot - p * dVdt) / V
    return (_R * T * mdot - p * dVdt) / V


@numba.njit(cache=True, error_model="numpy", inline="always")
def _temperature(mode, p, m, V, p0, T0):
    """Reservoir._T / BrakeChamber._T."""
    if mode == 0.0:
        return T0
    if mode == 1.0:
        return isentropic_temperature_scalar(p, p0, T0)
    return (p if p > 1.0 else 1.0) * V / ((m if m > 1e-300 else 1e-300) * _R)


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


@lazy_vectorize(_sig(6))
def karnopp_friction(F, v, mass, coulomb, stick_velocity, stick_time):
    """Karnopp stick-slip friction force [N] (see :func:`components._piston.karnopp_friction`)."""
    return _karnopp(F, v, mass, coulomb, stick_velocity, stick_time)


@lazy_vectorize(_sig(6))
def stop_force(x, v, lo, hi, stiffness, damping):
    """Penalty force of the hard stops [N] (see :func:`components._piston.stop_force`)."""
    return _stop(x, v, lo, hi, stiffness, damping)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _seat(lift, diameter, cap):
    if lift != lift:
        return math.nan
    a = math.pi * diameter * (lift if lift > 0.0 else 0.0)
    return a if a < cap else cap


@lazy_vectorize(_sig(3))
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


@lazy_vectorize(_sig(3))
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


@lazy_vectorize(_sig(17))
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


_GAM = GAMMA
_EXP = GAMMA / (GAMMA - 1.0)        # gamma/(gamma-1) = 3.5
_GM = (GAMMA - 1.0) / GAMMA         # (gamma-1)/gamma


UNSTEADY_M = (20.93, 4.001)
UNSTEADY_N = (719.6, 24.21)
"""Coefficients m_k, n_k [-] of the line's unsteady (frequency-dependent) wall
friction, a weighting W(tau) = sum m_k exp(-n_k tau), tau = nu t / R^2, in
Zielke's form: the friction pressure gradient is 8 mu u / R^2 (steady laminar)
plus (4 mu / R^2) int W(t - t') du/dt' dt'. Fitted (least squares, relative,
60 log-spaced points) to the equivalent series friction of the exact laminar
small-amplitude solution of a tube with viscous and thermal boundary layers
(Zwikker and Kosten 1949; Tijdeman 1975, "low reduced frequency" model: the
propagation constant Gamma = (omega/c) sqrt(gamma J0(k)/(n J2(k))),
k = i^(3/2) R sqrt(omega/nu), n = 1/(1 + (gamma-1)/gamma J2(k sqrt(Pr))/J0(k sqrt(Pr))),
mapped onto a series impedance with adiabatic compliance), over
10 <= omega R^2/nu <= 3000: 2-300 Hz in 6-13 mm lines at 1-9 bar. Its real
(dissipative) part is within 17 % of the exact one there (tests/test_line_gasdynamics.py);
the thermal layer's small change of wave speed is not represented. Two terms,
so two extra states per face; Trikha's (1975) classic three-term fit to the
viscous part alone (m = 40, 8.1, 1; n = 8000, 200, 26.4) is 18 % high at
omega R^2/nu = 447 and leaves out the thermal loss (a third of the total)."""


@numba.njit(cache=True, error_model="numpy", inline="always")
def stagnation_pressure(p, T, u):
    """Isentropic stagnation pressure p (1 + (gamma-1)/2 M^2)^(gamma/(gamma-1)) [Pa]
    of gas at static pressure ``p`` [Pa], temperature ``T`` [K] and speed ``u`` [m/s]."""
    M2 = u * u / (_GAM * _R * T)
    return p * (1.0 + 0.5 * (_GAM - 1.0) * M2) ** _EXP


@numba.njit(cache=True, error_model="numpy", inline="always")
def line_entry_drive(P_vol, T_vol, q, u, rho, entry_loss, p_floor):
    """Net driving pressure [Pa] of gas entering a tube from a volume at rest
    (``P_vol`` [Pa], ``T_vol`` [K]) into a tube cell at pressure ``q`` [Pa], at
    speed ``u`` [m/s] and density ``rho`` [kg/m^3] in the bore.

    The entry is an isentropic acceleration from the volume's stagnation state
    to the static pressure of the entry plane, ``p_e = max(q, p* )`` with
    ``p* = R_CRIT P_vol`` (a constant-area entry chokes at M = 1), plus a loss
    ``entry_loss * rho u^2 / 2``: drive = P_vol - p_e (1 + (gamma-1)/2 M_e^2)^(gamma/(gamma-1))
    - K rho u^2/2, with T_e = T_vol (p_e/P_vol)^((gamma-1)/gamma). Zero in steady flow.
    """
    Pv = P_vol if P_vol > p_floor else p_floor
    ps = R_CRIT * Pv
    pe = q if q > ps else ps
    Te = T_vol * (pe / Pv) ** _GM
    return Pv - stagnation_pressure(pe, Te, u) - entry_loss * 0.5 * rho * u * u


@numba.njit(cache=True, error_model="numpy", inline="always")
def line_exit_pressure(P_vol, p, T, u):
    """Static pressure [Pa] at the exit plane of a tube discharging from a cell
    (``p`` [Pa], ``T`` [K], speed ``u`` [m/s]) into a volume at ``P_vol`` [Pa]:
    the volume's pressure (a free jet whose kinetic energy is lost) while the
    exit is subsonic, else the critical pressure R_CRIT p0 of the cell's
    stagnation state (a choked exit)."""
    ps = R_CRIT * stagnation_pressure(p, T, u)
    return P_vol if P_vol > ps else ps


@numba.njit(cache=True, error_model="numpy", inline="always")
def line_end_enthalpy(mdot_in, T_ext, p_cell, T_cell, area, p_floor):
    """Enthalpy flow [W] into a tube end carrying ``mdot_in`` [kg/s] (positive
    into the tube): the stagnation enthalpy cp T_ext of the volume's gas at rest
    flowing in, or the total enthalpy cp T_cell + u^2/2 of the tube's moving gas
    flowing out (its kinetic energy is dissipated in the receiving volume), with
    u = |mdot| R T_cell / (max(p_cell, p_floor) area) in the bore of ``area``
    [m^2] beside the end node (``p_cell`` [Pa], ``T_cell`` [K]). The line's end
    node and the volume it feeds both take this one value, so their energies
    balance to the bit."""
    if mdot_in >= 0.0:
        return _CP * T_ext * mdot_in
    u = mdot_in * _R * T_cell / ((p_cell if p_cell > p_floor else p_floor) * area)
    return (_CP * T_cell + 0.5 * u * u) * mdot_in


@lazy_vectorize(_sig(6))
def line_end_enthalpy_v(mdot_in, T_ext, p_cell, T_cell, area, p_floor):
    """Element-wise :func:`line_end_enthalpy` [W]."""
    return line_end_enthalpy(mdot_in, T_ext, p_cell, T_cell, area, p_floor)


@numba.njit(cache=True, error_model="numpy")
def line_rates1(p, m, F, z, Pa, Pb, Ta, Tb, Ha, Hb, mode, V, tau_d, A_ell, r_lam, re_per_mdot, area, entry_loss,
                upwind, f0, f1, flow_a, flow_b, damped, turbulent, unsteady, mu_r2, p_floor, blasius_cross, P0, T0,
                work, out):
    """Derivatives of ONE lumped line (:meth:`components.line.Line.derivatives`):
    the single source of the line's equations, called by the numpy kernel
    (through :func:`line_rates`) and by the compiled whole-network kernel
    (:mod:`components._compiled_flow`).

    ``p`` (N,) node pressures [Pa]; ``m`` (N,) node masses [kg] (read for
    ``mode`` 2 only; mode 1's states, from which the caller computed ``p``); ``F`` (N+1,) face mass flows [kg/s] (the state faces
    ``f0 .. f1-1``; a volume end's face carries the net inflow of the elements
    attached there); ``Pa``, ``Pb``, ``Ta``, ``Tb`` the nodes beyond the ends;
    ``Ha``, ``Hb`` the enthalpy inflows at volume ends [W]; ``mode`` 0
    isothermal, 1 isentropic, 2 adiabatic (energy balance); ``V`` (N,);
    ``A_ell``, ``r_lam`` (nf,) for the state faces; ``z`` (2 nf,) the
    unsteady-friction states of the state faces (read when ``unsteady``);
    ``mu_r2`` viscosity over bore radius squared [1/(m s) Pa]; ``work`` a
    scratch array of at least 5 (N + 1) floats (allocated once by the caller,
    not per call). Writes ``out``:
    dp/dt of the nodes (isentropic, mode 1: dm/dt, the nodes' states; the
    damping then uses dp/dt = gamma R T dm/dt / V, kept in ``work``), then
    (adiabatic) dm/dt of the nodes, then dmdot/dt of the state faces, then
    (unsteady) dz/dt. The equations are in the Notes of
    :class:`components.line.Line`.
    """
    N = p.shape[0]
    adiabatic = mode == 2.0
    off = 2 * N if adiabatic else N
    T = work[0:N]
    rho = work[N + 1:2 * N + 1]
    for i in range(N):
        T[i] = cavity_temperature_scalar(mode, p[i], m[i], V[i], P0, T0)
        pc = p[i] if p[i] > p_floor else p_floor
        rho[i] = pc / (_R * T[i])
    uf = work[2 * (N + 1):3 * (N + 1)]
    rf = work[3 * (N + 1):4 * (N + 1)]
    for j in range(N + 1):
        if j == 0:
            r = rho[0]
        elif j == N:
            r = rho[N - 1]
        else:
            r = 0.5 * (rho[j - 1] + rho[j])
        rf[j] = r
        uf[j] = F[j] / (r * area)
    # continuity and energy of the nodes
    dpdt = out  # the nodes' dp/dt, read by the damped pressures below: out's first N rows but isentropic's
    if adiabatic:
        Hf = work[4 * (N + 1):5 * (N + 1)]  # enthalpy flow through each face towards b [W]
        for j in range(N + 1):
            Fj = F[j]
            if j == 0:
                Hf[j] = line_end_enthalpy(Fj, Ta, p[0], T[0], area, p_floor) if flow_a else Ha
            elif j == N:
                Hf[j] = -line_end_enthalpy(-Fj, Tb, p[N - 1], T[N - 1], area, p_floor) if flow_b else -Hb
            else:
                Hf[j] = (_CP * (T[j - 1] if Fj >= 0.0 else T[j]) + 0.5 * uf[j] * uf[j]) * Fj
        for i in range(N):
            out[i] = (_GAM - 1.0) * (Hf[i] - Hf[i + 1]) / V[i]
            out[N + i] = F[i] - F[i + 1]
    elif mode == 1.0:  # isentropic: the masses are the states (dm/dt); dp/dt for the damping
        dpdt = work[4 * (N + 1):5 * (N + 1)]
        for i in range(N):
            dF = F[i] - F[i + 1]
            out[i] = dF
            dpdt[i] = _GAM * _R * T[i] * dF / V[i]
    else:
        for i in range(N):
            out[i] = _R * T[i] * (F[i] - F[i + 1]) / V[i]
    # momentum of the state faces
    nf = f1 - f0
    for jj in range(f0, f1):
        k = jj - f0
        Fj = F[jj]
        fr = r_lam[k] * Fj / rf[jj]
        if turbulent:
            re = abs(Fj) * re_per_mdot
            sr = math.sqrt(re)
            r34 = sr * math.sqrt(sr)  # re ** 0.75 (two square roots cost less than a pow)
            fr = fr * math.sqrt(1.0 + (r34 / blasius_cross) ** 2)
        if jj > 0:
            ql = p[jj - 1] + tau_d * dpdt[jj - 1] if damped else p[jj - 1]
        if jj < N:
            qr = p[jj] + tau_d * dpdt[jj] if damped else p[jj]
        if jj == 0:      # flow end a: entry from / exit into the volume at a
            if Fj >= 0.0:
                drive = line_entry_drive(Pa, Ta, qr, uf[0], rho[0], entry_loss, p_floor)
            else:
                drive = line_exit_pressure(Pa, p[0], T[0], uf[0]) - qr
        elif jj == N:    # flow end b
            if Fj >= 0.0:
                drive = ql - line_exit_pressure(Pb, p[N - 1], T[N - 1], uf[N])
            else:
                drive = -line_entry_drive(Pb, Tb, ql, uf[N], rho[N - 1], entry_loss, p_floor)
        else:            # interior face: pressure and convective momentum flux of the nodes beside it
            il = jj - 1
            ir = jj
            # node mass flux Fc = (F_i + F_(i+1))/2 times its mean velocity (central) or the donor
            # face's velocity (upwind): both vanish with Fc, so the flux is continuous at reversal
            Fcl = 0.5 * (F[il] + F[il + 1])
            Icl = Fcl * Fcl / (rho[il] * area)
            Iul = Fcl * (uf[il] if Fcl >= 0.0 else uf[il + 1])
            Fcr = 0.5 * (F[ir] + F[ir + 1])
            Icr = Fcr * Fcr / (rho[ir] * area)
            Iur = Fcr * (uf[ir] if Fcr >= 0.0 else uf[ir + 1])
            Il = (1.0 - upwind) * Icl + upwind * Iul
            Ir = (1.0 - upwind) * Icr + upwind * Iur
            drive = ql - qr + (Il - Ir) / area
        if unsteady:
            # Zielke-form weighting (UNSTEADY_M, UNSTEADY_N): dp_u = (4 mu l/R^2) (z1 + z2)/(rho A)
            #                                                      = r_lam (z1 + z2) / (2 rho)
            fr += 0.5 * r_lam[k] * (z[k] + z[nf + k]) / rf[jj]
        out[off + k] = A_ell[k] * (drive - fr)
    if unsteady:
        for jj in range(f0, f1):
            k = jj - f0
            a = mu_r2 / rf[jj]  # nu / R^2 [1/s]
            dF = out[off + k]
            out[off + nf + k] = UNSTEADY_M[0] * dF - UNSTEADY_N[0] * a * z[k]
            out[off + 2 * nf + k] = UNSTEADY_M[1] * dF - UNSTEADY_N[1] * a * z[nf + k]


@numba.njit(cache=True, error_model="numpy")
def line_rates(p, m, F, z, Pa, Pb, Ta, Tb, Ha, Hb, mode, V, tau_d, A_ell, r_lam, re_per_mdot, area, entry_loss,
               upwind, f0, f1, flow_a, flow_b, damped, turbulent, unsteady, mu_r2, p_floor, blasius_cross, P0, T0,
               out):
    """:func:`line_rates1` over a batch: ``p``, ``m`` (B, n, N); ``F`` (B, n, N+1);
    ``z`` (B, n, 2 nf); ``Pa`` .. ``Hb`` (B, n); per-instance parameters (n, ...);
    ``out`` (B, n, n_states)."""
    B, n, N = p.shape
    work = np.empty(5 * (N + 1))
    for b in range(B):
        for i in range(n):
            line_rates1(p[b, i], m[b, i], F[b, i], z[b, i], Pa[b, i], Pb[b, i], Ta[b, i], Tb[b, i], Ha[b, i],
                        Hb[b, i], mode, V[i], tau_d[i], A_ell[i], r_lam[i], re_per_mdot[i], area[i], entry_loss[i],
                        upwind, f0, f1, flow_a, flow_b, damped, turbulent, unsteady, mu_r2[i], p_floor,
                        blasius_cross, P0[i], T0[i], work, out[b, i])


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
