"""Compiled kernels (kinds 6-9 of :mod:`components._compiled`): lumped lines,
check valves, quick-release valves, solenoid modulators.

Same protocol as :mod:`components._compiled`: per kind, ``node`` writes the
pressures and temperatures of the group's volume ports, ``flows`` the mass
and enthalpy flows of its flow ports (positive into the component),
``derivatives`` its state rates, all on ``(rows, n_instances)`` arrays in the
component's port / state / parameter order. The spec functions at the end
return ``(components._compiled, kind, Q)`` for a kernel group, or None when
the group's options are not compiled.

======================  =====  ================================================
component               kind   compiled when
======================  =====  ================================================
``Line``                6      ``model="lumped"`` (any ``ends``, ``thermal``,
                               ``damping``, ``turbulent``)
``CheckValve``          7      always
``QuickReleaseValve``   8      always
``SolenoidModulator``   9      any ``exhaust_without_hold``
======================  =====  ================================================

The equations are the numpy kernels' (the reference), in the same order of
operations, so the two agree to rounding (``tests/test_compiled_flow.py``):
the lumped line's rates are :func:`components._fast.line_rates1`, the body of
the numpy kernel's :func:`components._fast.line_rates`; the seats are
:func:`components._fast._seat_flow` and :func:`netsim._fast.orifice_mass_flow_scalar`.
"""

from __future__ import annotations

import numba
import numpy as np

from netsim._fast import orifice_mass_flow_scalar
from netsim.gas import CP_AIR, R_AIR

from netsim.kernels import Kernel

from . import _compiled_misc
from ._spec import module
from ._spec import same_kernels as _same_kernels
from ._fast import (_clip, _seat_flow, _smooth_opening, cavity_temperature_scalar, line_end_enthalpy,
                    line_rates1, mass_pressure_scalar, solenoid_targets_scalar)

LINE, CHECK_VALVE, QUICK_RELEASE, SOLENOID_MODULATOR = 6, 7, 8, 9
FIRST_KIND = 6

# ----------------------------------------------------------------- Line (kind 6)
# Q rows of a lumped line: scalars (options as floats), then the per-node and
# per-face arrays, N rows of node volumes, nf rows of A/l and of the laminar
# resistances of the state faces f0 .. f1-1 (nf = f1 - f0). States: N node
# pressures (isentropic: N node masses instead), N node masses (adiabatic
# only), nf face flows, 2 nf unsteady-friction states (unsteady_friction only).
(_LN, _LF0, _LF1, _LMODE, _LDAMPED, _LTURB, _LFLOW_A, _LFLOW_B, _LP0, _LT0, _LTAU_D, _LRE,
 _LP_FLOOR, _LBLASIUS, _LAREA, _LKIN, _LUPW, _LUNST, _LMUR2) = range(19)
_LV = 19  # first row of V


@numba.njit(cache=True, error_model="numpy", inline="always")
def _line_ns(Q, i, N):
    """Number of node states: N, or 2N (pressures and masses) when adiabatic."""
    return 2 * N if Q[_LMODE, i] == 2.0 else N


@numba.njit(cache=True, error_model="numpy", inline="always")
def _line_p(X, Q, i, k):
    """Pressure of node k: its state, or (isentropic) from its mass (Line._compute_nodes)."""
    if Q[_LMODE, i] == 1.0:
        return mass_pressure_scalar(1.0, X[k, i], Q[_LV + k, i], Q[_LP0, i], Q[_LT0, i])
    return X[k, i]


@numba.njit(cache=True, error_model="numpy", inline="always")
def _line_T(X, Q, i, N, k):
    """Temperature of node k (components._fast.cavity_temperature_scalar, as the numpy kernel)."""
    m = X[N + k, i] if Q[_LMODE, i] == 2.0 else 0.0
    return cavity_temperature_scalar(Q[_LMODE, i], _line_p(X, Q, i, k), m, Q[_LV + k, i], Q[_LP0, i], Q[_LT0, i])


@numba.njit(cache=True, error_model="numpy", inline="always")
def _line_node(X, Q, P, T):
    for i in range(P.shape[1]):
        N = int(Q[_LN, i])
        j = 0
        if Q[_LFLOW_A, i] == 0.0:
            P[j, i] = _line_p(X, Q, i, 0)
            T[j, i] = _line_T(X, Q, i, N, 0)
            j += 1
        if Q[_LFLOW_B, i] == 0.0:
            P[j, i] = _line_p(X, Q, i, N - 1)
            T[j, i] = _line_T(X, Q, i, N, N - 1)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _line_flows(X, Q, T, M, H):
    """Line.port_flows (lumped): the end faces' flows; stagnation enthalpy in,
    total enthalpy out (components._fast.line_end_enthalpy)."""
    for i in range(M.shape[1]):
        N = int(Q[_LN, i])
        ns = _line_ns(Q, i, N)
        nf = int(Q[_LF1, i]) - int(Q[_LF0, i])
        j = 0
        if Q[_LFLOW_A, i] != 0.0:
            ma = X[ns, i]
            Tc = _line_T(X, Q, i, N, 0)
            M[j, i] = ma
            H[j, i] = line_end_enthalpy(ma, T[0, i], _line_p(X, Q, i, 0), Tc, Q[_LAREA, i], Q[_LP_FLOOR, i])
            j += 1
        if Q[_LFLOW_B, i] != 0.0:
            mb = X[ns + nf - 1, i]
            Tc = _line_T(X, Q, i, N, N - 1)
            M[j, i] = -mb
            H[j, i] = line_end_enthalpy(-mb, T[1, i], _line_p(X, Q, i, N - 1), Tc, Q[_LAREA, i], Q[_LP_FLOOR, i])


@numba.njit(cache=True, error_model="numpy", inline="always")
def _line_derivatives(X, Q, P, T, M, H, D):
    n = X.shape[1]
    if n == 0:
        return
    N = int(Q[_LN, 0])  # one ladder size per group (the states are part of the kernel key)
    F = np.empty(N + 1)
    zero = np.zeros(N)
    pn = np.empty(N)
    work = np.empty(5 * (N + 1))
    for i in range(n):
        f0, f1 = int(Q[_LF0, i]), int(Q[_LF1, i])
        nf = f1 - f0
        ns = _line_ns(Q, i, N)
        for k in range(nf):
            F[f0 + k] = X[ns + k, i]
        Ha = 0.0
        Hb = 0.0
        if Q[_LFLOW_A, i] == 0.0:
            F[0] = M[0, i]   # volume end a: the net inflow from the elements attached
            Ha = H[0, i]
        if Q[_LFLOW_B, i] == 0.0:
            F[N] = -M[1, i]  # volume end b: face N carries the outflow
            Hb = H[1, i]
        if Q[_LMODE, i] == 1.0:  # isentropic: the node masses are the states
            mn = X[:N, i]
        else:
            mn = X[N:2 * N, i] if ns == 2 * N else zero
        for k in range(N):
            pn[k] = _line_p(X, Q, i, k)
        z = X[ns + nf: ns + 3 * nf, i] if Q[_LUNST, i] != 0.0 else zero[:0]
        line_rates1(pn, mn, F, z, P[0, i], P[1, i], T[0, i], T[1, i], Ha, Hb, Q[_LMODE, i],
                    Q[_LV: _LV + N, i], Q[_LTAU_D, i], Q[_LV + N: _LV + N + nf, i],
                    Q[_LV + N + nf: _LV + N + 2 * nf, i], Q[_LRE, i], Q[_LAREA, i], Q[_LKIN, i], Q[_LUPW, i],
                    f0, f1, Q[_LFLOW_A, i] != 0.0, Q[_LFLOW_B, i] != 0.0, Q[_LDAMPED, i] != 0.0,
                    Q[_LTURB, i] != 0.0, Q[_LUNST, i] != 0.0, Q[_LMUR2, i], Q[_LP_FLOOR, i], Q[_LBLASIUS, i],
                    Q[_LP0, i], Q[_LT0, i], work, D[:, i])


# ----------------------------------------------------------------- valves (kinds 7-9)
@numba.njit(cache=True, error_model="numpy", inline="always")
def _check_valve_flows(Q, P, T, M, H):
    """CheckValve.port_flows; Q rows crack_pressure, band, cd, area, b_lam."""
    for i in range(M.shape[1]):
        pi, po = P[0, i], P[1, i]
        s = _smooth_opening(pi - po, Q[0, i], Q[1, i])
        m = orifice_mass_flow_scalar(pi, T[0, i], po, T[1, i], Q[2, i] * Q[3, i] * s, Q[4, i])
        m = 0.0 if m < 0.0 else m
        h = CP_AIR * T[0, i] * m
        M[0, i], M[1, i] = m, -m
        H[0, i], H[1, i] = h, -h


@numba.njit(cache=True, error_model="numpy", inline="always")
def _quick_release_flows(Q, P, T, M, H):
    """QuickReleaseValve.port_flows; Q rows apply_differential, release_differential,
    band, cd, apply_area, exhaust_area, b_lam."""
    for i in range(M.shape[1]):
        pi, pd, pe = P[0, i], P[1, i], P[2, i]
        Ti, Td, Te = T[0, i], T[1, i], T[2, i]
        dp = pi - pd
        s_a = _smooth_opening(dp, Q[0, i], Q[2, i])
        s_e = _smooth_opening(-dp, Q[1, i], Q[2, i])
        m_a = orifice_mass_flow_scalar(pi, Ti, pd, Td, Q[3, i] * Q[4, i] * s_a, Q[6, i])
        m_a = 0.0 if m_a < 0.0 else m_a
        m_e = orifice_mass_flow_scalar(pd, Td, pe, Te, Q[3, i] * Q[5, i] * s_e, Q[6, i])
        h_a = CP_AIR * Ti * m_a
        h_e = CP_AIR * (Td if m_e >= 0.0 else Te) * m_e
        M[0, i], M[1, i], M[2, i] = m_a, m_e - m_a, -m_e
        H[0, i], H[1, i], H[2, i] = h_a, h_e - h_a, -h_e


@numba.njit(cache=True, error_model="numpy", inline="always")
def _solenoid_flows(X, Q, P, T, M, H):
    """SolenoidModulator.port_flows; Q rows supply_area, exhaust_area, cd, b_lam, lag, mode."""
    for i in range(M.shape[1]):
        a_b = Q[2, i] * Q[0, i] * _clip(X[0, i], 0.0, 1.0)
        a_e = Q[2, i] * Q[1, i] * _clip(X[1, i], 0.0, 1.0)
        m1, h1 = _seat_flow(P[0, i], T[0, i], P[1, i], T[1, i], a_b, Q[3, i])
        m2, h2 = _seat_flow(P[1, i], T[1, i], P[2, i], T[2, i], a_e, Q[3, i])
        M[0, i], M[1, i], M[2, i] = m1, m2 - m1, -m2
        H[0, i], H[1, i], H[2, i] = h1, h2 - h1, -h2


@numba.njit(cache=True, error_model="numpy", inline="always")
def _solenoid_derivatives(X, U, Q, D):
    """SolenoidModulator.derivatives: first-order lags towards the solenoid
    targets (components._piston.solenoid_targets; mode 1 = exhaust alone closes
    the supply too)."""
    for i in range(X.shape[1]):
        t_sup, t_exh = solenoid_targets_scalar(U[0, i], U[1, i], Q[5, i])
        D[0, i] = (t_sup - X[0, i]) / Q[4, i]
        D[1, i] = (t_exh - X[1, i]) / Q[4, i]


# ----------------------------------------------------------------- dispatch
@numba.njit(cache=True, error_model="numpy")
def node(kind, X, U, Q, P, T):
    if kind == LINE:
        _line_node(X, Q, P, T)


@numba.njit(cache=True, error_model="numpy")
def flows(kind, X, U, Q, P, T, M, H):
    if kind == LINE:
        _line_flows(X, Q, T, M, H)
    elif kind == CHECK_VALVE:
        _check_valve_flows(Q, P, T, M, H)
    elif kind == QUICK_RELEASE:
        _quick_release_flows(Q, P, T, M, H)
    elif kind == SOLENOID_MODULATOR:
        _solenoid_flows(X, Q, P, T, M, H)


@numba.njit(cache=True, error_model="numpy")
def derivatives(kind, X, U, Q, P, T, M, H, D):
    if kind == LINE:
        _line_derivatives(X, Q, P, T, M, H, D)
    elif kind == SOLENOID_MODULATOR:
        _solenoid_derivatives(X, U, Q, D)


# ----------------------------------------------------------------- per-class specs
def _backend():
    return module(__name__)


_HELPERS = {
    "Line": ("_block", "_nodes", "_compute_nodes", "_face_flows", "_rates", "_lowpass_flow"),
    "CheckValve": ("_flow",),
    "QuickReleaseValve": ("_flows",),
    "SolenoidModulator": ("_targets",),
}
"""Private kernel helpers of each class (besides the engine's kernel methods,
``components._compiled._KERNEL_METHODS``): a subclass redefining one has other
equations and no compiled kernel."""


def same_kernels(cls, base):
    """:func:`components._compiled.same_kernels` with ``base``'s private
    kernel helpers (:data:`_HELPERS`)."""
    return _same_kernels(cls, base)


def _rows(g, names):
    return [np.broadcast_to(np.asarray(g.p[k], dtype=float), (g.n,)) for k in names]


def _spec(kind, rows, n):
    return _backend(), kind, np.array(rows, dtype=float).reshape(len(rows), n)


def line(g):
    """Spec of a :class:`~components.line.Line` group (lowpass: :func:`components._compiled_misc.lowpass_line`)."""
    if g.opt.model != "lumped":
        return _compiled_misc.lowpass_line(g)
    from .line import _BLASIUS_CROSS, _P_FLOOR, MOMENTUM_UPWIND

    q, o, n = g.p, g.opt, g.n
    full = np.ones(n)
    rows = [o.N * full, o.face_slice.start * full, o.face_slice.stop * full, o.mode * full,
            float(bool(o.damped)) * full, float(bool(o.turbulent)) * full,
            float(bool(o.flow_a)) * full, float(bool(o.flow_b)) * full,
            *_rows(g, ("pressure", "temperature", "tau_d", "re_per_mdot")),
            _P_FLOOR * full, _BLASIUS_CROSS * full, *_rows(g, ("A", "entry_loss")), MOMENTUM_UPWIND * full,
            float(bool(o.unsteady_friction)) * full, *_rows(g, ("mu_r2",))]
    assert len(rows) == _LV
    rows += list(np.asarray(q.V, dtype=float).reshape(n, -1).T)
    rows += list(np.asarray(q.A_ell_f, dtype=float).reshape(n, -1).T)
    rows += list(np.asarray(q.r_lam_f, dtype=float).reshape(n, -1).T)
    return _spec(LINE, rows, n)


def check_valve(g):
    """Spec of a :class:`~components.check_valve.CheckValve` group."""
    return _spec(CHECK_VALVE, _rows(g, ("crack_pressure", "band", "cd", "area", "b_lam")), g.n)


def quick_release(g):
    """Spec of a :class:`~components.quick_release.QuickReleaseValve` group."""
    return _spec(QUICK_RELEASE, _rows(g, ("apply_differential", "release_differential", "band", "cd", "apply_area",
                                          "exhaust_area", "b_lam")), g.n)


_EXHAUST_ALONE = {"blow_through": 0.0, "exhaust": 1.0}


def solenoid_modulator(g):
    """Spec of a :class:`~components.solenoid_modulator.SolenoidModulator` group."""
    rows = _rows(g, ("supply_area", "exhaust_area", "cd", "b_lam", "lag"))
    rows.append(np.full(g.n, _EXHAUST_ALONE[g.opt.exhaust_without_hold]))
    return _spec(SOLENOID_MODULATOR, rows, g.n)


KERNELS = {k: Kernel(name, node=node, flows=flows, derivatives=derivatives, kind=k)
           for k, name in ((LINE, "Line"), (CHECK_VALVE, "CheckValve"), (QUICK_RELEASE, "QuickReleaseValve"),
                           (SOLENOID_MODULATOR, "SolenoidModulator"))}
"""The kernels of this module by kind (:mod:`netsim.kernels`)."""
