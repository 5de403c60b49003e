"""Compiled kernels (kinds 10-11 of :mod:`components._compiled`): relay valves
and foot valves.

Same protocol as :mod:`components._compiled`: per kind, ``node`` writes the
pressures and temperatures of the group's volume ports, ``flows`` the mass
and enthalpy flows of its flow ports (positive into the component),
``derivatives`` its state rates, all on ``(rows, n_instances)`` arrays in the
component's port / state / parameter order. The spec functions at the end
return ``(components._compiled, kind, Q)`` for a kernel group, or None when
the group's options are not compiled.

========================  =====  ==============================================
component                 kind   compiled when
========================  =====  ==============================================
``RelayValve``            10     any ``thermal`` (cavities, poppet contact,
                                 seats, stops, viscous and Karnopp friction)
``FootValve``             11     any ``thermal`` (both sections' seat flows,
                                 :func:`components._fast.foot_valve_flows_scalar`)
========================  =====  ==============================================

Only the ``branch=None`` equations (the engine keeps linearization branches
on the numpy kernels), and only for the exact classes or subclasses that
redefine none of the methods and attributes the equations come from
(:func:`components._compiled.same_kernels` with :data:`_RELAY_NAMES`, :data:`_FOOT_NAMES`): e.g. :class:`components.TrailerRelayModulator`
(a third cavity, the dome) keeps the numpy kernels.

The equations are the numpy kernels' (:class:`components.relay_valve.RelayValve`,
:class:`components.foot_valve.FootValve`) in the same order of operations,
so the results agree to rounding (``tests/test_compiled_valves.py``).
"""

from __future__ import annotations

import numba

from ._fast import (FOOT_VALVE_PARAMS, _karnopp, _seat, _seat_flow, _stop, cavity_temperature_scalar,
                    foot_valve_flows_scalar, poppet_contact_scalar)

RELAY_VALVE, FOOT_VALVE = 10, 11
FIRST_KIND = 10

# Q rows of the relay valve kernel (after them the thermal model code)
RELAY_VALVE_PARAMS = ("piston_area", "control_volume", "delivery_volume", "pressure", "temperature",
                      "spring_preload", "spring_rate", "viscous", "stroke", "stop_stiffness", "stop_damping",
                      "piston_mass", "coulomb", "stick_velocity", "stick_time", "exhaust_lift", "seat_stiffness",
                      "valve_preload", "valve_rate", "cd", "inlet_seat_diameter", "inlet_port_area",
                      "exhaust_seat_diameter", "exhaust_port_area", "b_lam")
_RV_MODE = len(RELAY_VALVE_PARAMS)
# Q rows of the foot valve kernel: foot_valve_flows_scalar's 22, then these, then the thermal model code
_FV_EXTRA = ("primary_volume", "secondary_volume", "pressure", "temperature")
_FV_V1 = len(FOOT_VALVE_PARAMS)
_FV_MODE = _FV_V1 + len(_FV_EXTRA)


# ----------------------------------------------------------------- relay valve
@numba.njit(cache=True, error_model="numpy", inline="always")
def _relay_areas(pos, Q, i):
    """Poppet force [N] and effective inlet and exhaust areas [m^2]
    (RelayValve._compute_seats, branch None)."""
    delta = pos - Q[15, i]
    f_pop, lift_in = poppet_contact_scalar(delta, Q[16, i], Q[17, i], Q[18, i])
    lift_ex = 0.0 if -delta < 0.0 else -delta
    a_in = Q[19, i] * _seat(lift_in, Q[20, i], Q[21, i])
    a_ex = Q[19, i] * _seat(lift_ex, Q[22, i], Q[23, i])
    return f_pop, a_in, a_ex


@numba.njit(cache=True, error_model="numpy", inline="always")
def _relay_flows(X, Q, P, T, i, k):
    """Inlet (supply -> delivery) and exhaust (delivery -> exhaust) flows; ``k``
    the offset of x, v behind the cavity masses (2 adiabatic, else 0)."""
    _, a_in, a_ex = _relay_areas(X[2 + k, i], Q, i)
    pd, Td = X[1, i], T[2, i]
    m_in, h_in = _seat_flow(P[1, i], T[1, i], pd, Td, a_in, Q[24, i])
    m_ex, h_ex = _seat_flow(pd, Td, P[3, i], T[3, i], a_ex, Q[24, i])
    return m_in, h_in, m_ex, h_ex


# ----------------------------------------------------------------- kernels by kind
# RelayValve ports: control (volume), supply (flow), delivery (volume), exhaust (flow);
# states p_control, p_delivery, [m_control, m_delivery,] x, v.
# FootValve ports: primary_supply (flow), primary_delivery (volume), secondary_supply (flow),
# secondary_delivery (volume), exhaust (flow); states p_primary, p_secondary, [m_primary, m_secondary].
@numba.njit(cache=True, error_model="numpy")
def node(kind, X, U, Q, P, T):
    n = P.shape[1]
    for i in range(n):
        if kind == RELAY_VALVE:
            mode = Q[_RV_MODE, i]
            k = 2 if mode == 2.0 else 0
            pos = X[2 + k, i]
            area = Q[0, i]
            for c in range(2):  # control: V0 + A x, delivery: V0 - A x
                V = Q[1 + c, i] + (1.0 - 2.0 * c) * area * pos
                m = X[2 + c, i] if k else 0.0
                P[c, i] = X[c, i]
                T[c, i] = cavity_temperature_scalar(mode, X[c, i], m, V, Q[3, i], Q[4, i])
        elif kind == FOOT_VALVE:
            mode = Q[_FV_MODE, i]
            for c in range(2):
                m = X[2 + c, i] if mode == 2.0 else 0.0
                P[c, i] = X[c, i]
                T[c, i] = cavity_temperature_scalar(mode, X[c, i], m, Q[_FV_V1 + c, i], Q[_FV_V1 + 2, i],
                                                    Q[_FV_V1 + 3, i])


@numba.njit(cache=True, error_model="numpy", inline="always")
def _foot_flows(X, U, Q, P, T, i):
    return foot_valve_flows_scalar(X[0, i], X[1, i], U[0, i], P[0, i], T[0, i], P[2, i], T[2, i], P[1, i], T[1, i],
                                   P[3, i], T[3, i], P[4, i], T[4, i], Q, i)


@numba.njit(cache=True, error_model="numpy")
def flows(kind, X, U, Q, P, T, M, H):
    n = P.shape[1]
    for i in range(n):
        if kind == RELAY_VALVE:
            k = 2 if Q[_RV_MODE, i] == 2.0 else 0
            m_in, h_in, m_ex, h_ex = _relay_flows(X, Q, P, T, i, k)
            M[0, i], M[1, i] = m_in, -m_ex
            H[0, i], H[1, i] = h_in, -h_ex
        elif kind == FOOT_VALVE:
            m_in1, h_in1, m_ex1, h_ex1, m_in2, h_in2, m_ex2, h_ex2 = _foot_flows(X, U, Q, P, T, i)
            M[0, i], M[1, i], M[2, i] = m_in1, m_in2, -(m_ex1 + m_ex2)
            H[0, i], H[1, i], H[2, i] = h_in1, h_in2, -(h_ex1 + h_ex2)


@numba.njit(cache=True, error_model="numpy")
def derivatives(kind, X, U, Q, P, T, M, H, D):
    n = X.shape[1]
    for i in range(n):
        if kind == RELAY_VALVE:
            mode = Q[_RV_MODE, i]
            k = 2 if mode == 2.0 else 0
            pos, vel = X[2 + k, i], X[3 + k, i]
            area = Q[0, i]
            # control cavity: net inflow through its port; delivery: its port, the
            # inlet (supply port inflow) and the exhaust (exhaust port inflow, negative)
            mdot_d = M[2, i] + M[1, i] + M[3, i]
            h_d = H[2, i] + H[1, i] + H[3, i]
            D[0, i] = _c._pressure_rate(mode, X[0, i], T[0, i], Q[1, i] + area * pos, area * vel, M[0, i], H[0, i])
            D[1, i] = _c._pressure_rate(mode, X[1, i], T[2, i], Q[2, i] + -area * pos, -area * vel, mdot_d, h_d)
            if k:
                D[2, i] = M[0, i]
                D[3, i] = mdot_d
            f_pop, _, _ = _relay_areas(pos, Q, i)
            # A_p (p_dome - p_d) - F0 - k x - F_pop - mu v + F_stop
            F = (area * (X[0, i] - X[1, i]) - Q[5, i] - Q[6, i] * pos - f_pop - Q[7, i] * vel
                 + _stop(pos, vel, 0.0, Q[8, i], Q[9, i], Q[10, i]))
            D[2 + k, i] = vel
            D[3 + k, i] = (F - _karnopp(F, vel, Q[11, i], Q[12, i], Q[13, i], Q[14, i])) / Q[11, i]
        elif kind == FOOT_VALVE:
            mode = Q[_FV_MODE, i]
            m_in1, h_in1, m_ex1, h_ex1, m_in2, h_in2, m_ex2, h_ex2 = _foot_flows(X, U, Q, P, T, i)
            m1 = M[1, i] + m_in1 - m_ex1
            m2 = M[3, i] + m_in2 - m_ex2
            D[0, i] = _c._pressure_rate(mode, X[0, i], T[1, i], Q[_FV_V1, i], 0.0, m1, H[1, i] + h_in1 - h_ex1)
            D[1, i] = _c._pressure_rate(mode, X[1, i], T[3, i], Q[_FV_V1 + 1, i], 0.0, m2, H[3, i] + h_in2 - h_ex2)
            if mode == 2.0:
                D[2, i] = m1
                D[3, i] = m2


# ----------------------------------------------------------------- per-class specs
_RELAY_NAMES = ("cavities", "_extra_states", "_dome", "_cavity_state", "_compute_cavity_state", "_seats",
                "_compute_seats", "_relay_flows", "_piston_rates", "_write_cavities")
_FOOT_NAMES = ("_CAV", "_PORTS", "_OUT", "_sections", "_flows", "_all_flows", "_flows_compiled")


def _q(g, names, mode):
    return _c._q(g, names, mode)


def relay_valve(g):
    """``(components._compiled, RELAY_VALVE, Q)`` for a RelayValve group, or None."""
    from .relay_valve import RelayValve

    if g.branch or not _c.same_kernels(g.cls, RelayValve, _RELAY_NAMES):
        return None
    return _c, RELAY_VALVE, _q(g, RELAY_VALVE_PARAMS, g.opt.thermal)


def foot_valve(g):
    """``(components._compiled, FOOT_VALVE, Q)`` for a FootValve group, or None."""
    from .foot_valve import FootValve

    if g.branch or not _c.same_kernels(g.cls, FootValve, _FOOT_NAMES):
        return None
    Q = _q(g, FOOT_VALVE_PARAMS + _FV_EXTRA, g.opt.thermal)
    assert Q.shape[0] == _FV_MODE + 1
    return _c, FOOT_VALVE, Q


# the cavity pressure rate is components._compiled._pressure_rate (the Reservoir's and
# BrakeChamber's); that module imports this one first, so it is bound here, at the end,
# as a module the kernels look the function up in when numba compiles them
from . import _compiled as _c  # noqa: E402
