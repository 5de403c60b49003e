"""Compiled kernels (kinds 10-12 of :mod:`components._compiled`): relay valves,
foot valves and the trailer relay modulator.

The protocol (``node``, ``flows``, ``derivatives`` per kind, the spec
functions at the end) is that of :mod:`components._compiled_flow`.

========================  =====  ==============================================
component                 kind   compiled when
========================  =====  ==============================================
``RelayValve``            10     any ``thermal`` (cavities, poppet contact,
                                 seats, stops, viscous and Karnopp friction)
``FootValve``             11     any ``thermal`` (both sections' seat flows,
                                 :func:`components._fast.foot_valve_flows_scalar`)
``TrailerRelayModulator`` 12     any ``thermal``, any ``exhaust_without_hold``
                                 (the relay valve's seats and piston, plus the
                                 dome cavity and its hold / vent solenoid valves)
========================  =====  ==============================================

Only the ``branch=None`` equations (the engine keeps linearization branches
on the numpy kernels), and only for the exact classes or subclasses that
redefine none of the methods and attributes the equations come from
(:func:`components._compiled.same_kernels` with :data:`_RELAY_NAMES`, :data:`_FOOT_NAMES`,
:data:`_TRM_NAMES`): e.g. :class:`components.TrailerRelayModulator` (a third
cavity, the dome) does not use the relay valve's kind 10 but its own kind 12.

The equations are the numpy kernels' (:class:`components.relay_valve.RelayValve`,
:class:`components.foot_valve.FootValve`,
:class:`components.trailer_relay_modulator.TrailerRelayModulator`) in the same
order of operations, so the results agree to rounding
(``tests/test_compiled_valves.py``, ``tests/test_compiled_trailer_relay_modulator.py``).
"""

from __future__ import annotations

import numba
import numpy as np

from netsim.kernels import Kernel

from ._fast import _pressure_rate
from ._spec import module, q_rows, same_kernels
from ._fast import (FOOT_VALVE_PARAMS, _clip, _karnopp, _seat, _seat_flow, _stop, cavity_temperature_scalar,
                    foot_valve_flows_scalar, mass_pressure_scalar, poppet_contact_scalar, solenoid_targets_scalar)

RELAY_VALVE, FOOT_VALVE, TRAILER_RELAY_MODULATOR = 10, 11, 12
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
# Q rows of the trailer relay modulator kernel: the relay valve's 25 (control_volume is
# the control inlet cavity's), these, the thermal model code, the exhaust_without_hold code
_TRM_EXTRA = ("dome_volume", "hold_area", "vent_area", "lag")
_TRM_DOME = len(RELAY_VALVE_PARAMS)
_TRM_MODE = _TRM_DOME + len(_TRM_EXTRA)
_TRM_ALONE = _TRM_MODE + 1
_EXHAUST_ALONE = {"blow_through": 0.0, "exhaust": 1.0}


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
def _relay_seat_flows(pos, pd, Td, Q, P, T, i):
    """Inlet (supply -> delivery) and exhaust (delivery -> exhaust) flows of a
    relay piston at ``pos`` with the delivery cavity at ``pd``, ``Td``
    (RelayValve._relay_flows; ports supply 1, exhaust 3)."""
    _, a_in, a_ex = _relay_areas(pos, Q, i)
    m_in, h_in = _seat_flow(P[1, i], T[1, i], pd, Td, a_in, Q[24, i])
    m_ex, h_ex = _seat_flow(pd, Td, P[3, i], T[3, i], a_ex, Q[24, i])
    return m_in, h_in, m_ex, h_ex


@numba.njit(cache=True, error_model="numpy", inline="always")
def _relay_flows(X, Q, P, T, i, k):
    """The relay valve's seat flows; ``k`` the offset of x, v behind the cavity
    masses (2 adiabatic, else 0); the delivery cavity's state is its port's node (P[2])."""
    return _relay_seat_flows(X[2 + k, i], P[2, i], T[2, i], Q, P, T, i)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _relay_acceleration(pos, vel, p_dome, p_d, Q, i):
    """dv/dt of the relay piston (RelayValve._piston_rates, branch None)."""
    f_pop, _, _ = _relay_areas(pos, Q, i)
    # A_p (p_dome - p_d) - F0 - k x - F_pop - mu v + F_stop
    F = (Q[0, i] * (p_dome - p_d) - Q[5, i] - Q[6, i] * pos - f_pop - Q[7, i] * vel
         + _stop(pos, vel, 0.0, Q[8, i], Q[9, i], Q[10, i]))
    return (F - _karnopp(F, vel, Q[11, i], Q[12, i], Q[13, i], Q[14, i])) / Q[11, i]


@numba.njit(cache=True, error_model="numpy", inline="always")
def _mass_state(mode, sign):
    """The cavity's state is its mass (netsim.gas.mass_is_state; RelayValve.mass_state):
    isentropic, or isothermal and swept by the piston (``sign`` != 0)."""
    return mode == 1.0 or (mode == 0.0 and sign != 0.0)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _cavity_p(mode, sign, xc, V, p0, T0):
    """Pressure of a cavity of volume ``V`` from its state ``xc``: the state
    itself, or the pressure of the mass ``xc`` (components._piston.cavity_pressure)."""
    if _mass_state(mode, sign):
        return mass_pressure_scalar(mode, xc, V, p0, T0)
    return xc


@numba.njit(cache=True, error_model="numpy", inline="always")
def _cavity_rate(mode, p, Tc, V0, sign, area, pos, vel, mdot, h):
    """Rate of a cavity of volume ``V0 + sign A_p x`` (RelayValve._write_cavities):
    dm/dt = mdot when the mass is the state, else dP/dt."""
    if _mass_state(mode, sign):
        return mdot
    return _pressure_rate(mode, p, Tc, V0 + sign * area * pos, sign * area * vel, mdot, h)


# ----------------------------------------------------------------- trailer relay modulator
# TrailerRelayModulator states: p_control, p_dome, p_delivery, [m_control, m_dome, m_delivery,]
# s_hold, s_vent, x, v (k = 3 adiabatic, else 0); ports as RelayValve's; inputs hold, exhaust
@numba.njit(cache=True, error_model="numpy", inline="always")
def _trm_dome(mode, X, Q, i, k):
    """Dome pressure [Pa] and gas temperature [K] (V = dome_volume + A_p x)."""
    m = X[4, i] if k else 0.0
    V = Q[_TRM_DOME, i] + 1.0 * Q[0, i] * X[5 + k, i]
    p = _cavity_p(mode, 1.0, X[1, i], V, Q[3, i], Q[4, i])
    return p, cavity_temperature_scalar(mode, p, m, V, Q[3, i], Q[4, i])


@numba.njit(cache=True, error_model="numpy", inline="always")
def _trm_flows(mode, X, Q, P, T, i, k):
    """Relay seat flows (inlet, exhaust) and dome flows (hold: control -> dome,
    vent: dome -> exhaust), and the dome temperature
    (TrailerRelayModulator._all_flows)."""
    # the control and delivery cavities' pressures are their ports' nodes (P[0], P[2])
    m_in, h_in, m_ex, h_ex = _relay_seat_flows(X[5 + k, i], P[2, i], T[2, i], Q, P, T, i)
    pdome, Tdome = _trm_dome(mode, X, Q, i, k)
    a_h = Q[19, i] * Q[_TRM_DOME + 1, i] * _clip(X[3 + k, i], 0.0, 1.0)
    a_v = Q[19, i] * Q[_TRM_DOME + 2, i] * _clip(X[4 + k, i], 0.0, 1.0)
    m_h, h_h = _seat_flow(P[0, i], T[0, i], pdome, Tdome, a_h, Q[24, i])
    m_v, h_v = _seat_flow(pdome, Tdome, P[3, i], T[3, i], a_v, Q[24, i])
    return m_in, h_in, m_ex, h_ex, m_h, h_h, m_v, h_v, Tdome, pdome


@numba.njit(cache=True, error_model="numpy", inline="always")
def _trm_derivatives(X, U, Q, P, T, M, H, D, i):
    mode = Q[_TRM_MODE, i]
    k = 3 if mode == 2.0 else 0
    pos, vel = X[5 + k, i], X[6 + k, i]
    area = Q[0, i]
    m_in, h_in, m_ex, h_ex, m_h, h_h, m_v, h_v, Tdome, pdome = _trm_flows(mode, X, Q, P, T, i, k)
    mdot_c, h_c = M[0, i] - m_h, H[0, i] - h_h
    mdot_o, h_o = m_h - m_v, h_h - h_v
    mdot_d, h_d = M[2, i] + m_in - m_ex, H[2, i] + h_in - h_ex
    D[0, i] = _cavity_rate(mode, P[0, i], T[0, i], Q[1, i], 0.0, area, pos, vel, mdot_c, h_c)
    D[1, i] = _cavity_rate(mode, pdome, Tdome, Q[_TRM_DOME, i], 1.0, area, pos, vel, mdot_o, h_o)
    D[2, i] = _cavity_rate(mode, P[2, i], T[2, i], Q[2, i], -1.0, area, pos, vel, mdot_d, h_d)
    if k:
        D[3, i], D[4, i], D[5, i] = mdot_c, mdot_o, mdot_d
    t_hold, t_vent = solenoid_targets_scalar(U[0, i], U[1, i], Q[_TRM_ALONE, i])
    D[3 + k, i] = (t_hold - X[3 + k, i]) / Q[_TRM_DOME + 3, i]
    D[4 + k, i] = (t_vent - X[4 + k, i]) / Q[_TRM_DOME + 3, i]
    D[5 + k, i] = vel
    D[6 + k, i] = _relay_acceleration(pos, vel, pdome, P[2, i], Q, i)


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
                sign = 1.0 - 2.0 * c
                V = Q[1 + c, i] + sign * area * pos
                m = X[2 + c, i] if k else 0.0
                p = _cavity_p(mode, sign, X[c, i], V, Q[3, i], Q[4, i])
                P[c, i] = p
                T[c, i] = cavity_temperature_scalar(mode, p, m, V, Q[3, i], Q[4, i])
        elif kind == FOOT_VALVE:
            mode = Q[_FV_MODE, i]
            for c in range(2):  # fixed volumes: the mass is the state if isentropic
                m = X[2 + c, i] if mode == 2.0 else 0.0
                p = _cavity_p(mode, 0.0, X[c, i], Q[_FV_V1 + c, i], Q[_FV_V1 + 2, i], Q[_FV_V1 + 3, i])
                P[c, i] = p
                T[c, i] = cavity_temperature_scalar(mode, p, m, Q[_FV_V1 + c, i], Q[_FV_V1 + 2, i],
                                                    Q[_FV_V1 + 3, i])
        elif kind == TRAILER_RELAY_MODULATOR:
            # volume ports control (the control inlet cavity, V = control_volume + 0 A x) and delivery
            mode = Q[_TRM_MODE, i]
            k = 3 if mode == 2.0 else 0
            pos = X[5 + k, i]
            area = Q[0, i]
            for c in range(2):
                s = 2 * c  # states 0 (control), 2 (delivery)
                sign = -1.0 * c
                V = Q[1 + c, i] + sign * area * pos
                m = X[3 + s, i] if k else 0.0
                p = _cavity_p(mode, sign, X[s, i], V, Q[3, i], Q[4, i])
                P[c, i] = p
                T[c, i] = cavity_temperature_scalar(mode, p, m, V, Q[3, i], Q[4, i])


@numba.njit(cache=True, error_model="numpy", inline="always")
def _foot_flows(X, U, Q, P, T, i):
    # the cavity pressures are the delivery ports' nodes (P[1], P[3])
    return foot_valve_flows_scalar(P[1, i], P[3, i], U[0, i], P[0, i], T[0, i], P[2, i], T[2, i], P[1, i], T[1, i],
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
        elif kind == TRAILER_RELAY_MODULATOR:
            mode = Q[_TRM_MODE, i]
            m_in, h_in, m_ex, h_ex, _, _, m_v, h_v, _, _ = _trm_flows(mode, X, Q, P, T, i, 3 if mode == 2.0 else 0)
            M[0, i], M[1, i] = m_in, -(m_ex + m_v)
            H[0, i], H[1, i] = h_in, -(h_ex + h_v)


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
            D[0, i] = _cavity_rate(mode, P[0, i], T[0, i], Q[1, i], 1.0, area, pos, vel, M[0, i], H[0, i])
            D[1, i] = _cavity_rate(mode, P[2, i], T[2, i], Q[2, i], -1.0, area, pos, vel, mdot_d, h_d)
            if k:
                D[2, i] = M[0, i]
                D[3, i] = mdot_d
            D[2 + k, i] = vel
            D[3 + k, i] = _relay_acceleration(pos, vel, P[0, i], P[2, i], Q, i)
        elif kind == FOOT_VALVE:
            mode = Q[_FV_MODE, i]
            m_in1, h_in1, m_ex1, h_ex1, m_in2, h_in2, m_ex2, h_ex2 = _foot_flows(X, U, Q, P, T, i)
            m1 = M[1, i] + m_in1 - m_ex1
            m2 = M[3, i] + m_in2 - m_ex2
            if mode == 1.0:  # isentropic: the masses are the states
                D[0, i] = m1
                D[1, i] = m2
                continue
            D[0, i] = _pressure_rate(mode, P[1, i], T[1, i], Q[_FV_V1, i], 0.0, m1, H[1, i] + h_in1 - h_ex1)
            D[1, i] = _pressure_rate(mode, P[3, i], T[3, i], Q[_FV_V1 + 1, i], 0.0, m2, H[3, i] + h_in2 - h_ex2)
            if mode == 2.0:
                D[2, i] = m1
                D[3, i] = m2
        elif kind == TRAILER_RELAY_MODULATOR:
            _trm_derivatives(X, U, Q, P, T, M, H, D, i)


# ----------------------------------------------------------------- per-class specs
_RELAY_NAMES = ("cavities", "_extra_states", "_dome", "_cavity_state", "_compute_cavity_state", "_seats",
                "_compute_seats", "_relay_flows", "_piston_rates", "_write_cavities")
_TRM_NAMES = ("_dome_flows", "_all_flows", "_targets")
_FOOT_NAMES = ("_CAV", "_PORTS", "_OUT", "_sections", "_flows", "_all_flows", "_flows_compiled")


def _q(g, names, mode):
    return q_rows(g, names, mode)


def relay_valve(g):
    """``(components._compiled_valves, RELAY_VALVE, Q)`` for a RelayValve group, or None."""
    from .relay_valve import RelayValve

    if g.branch or not same_kernels(g.cls, RelayValve, _RELAY_NAMES):
        return None
    return module(__name__), RELAY_VALVE, _q(g, RELAY_VALVE_PARAMS, g.opt.thermal)


def foot_valve(g):
    """``(components._compiled_valves, FOOT_VALVE, Q)`` for a FootValve group, or None."""
    from .foot_valve import FootValve

    if g.branch or not same_kernels(g.cls, FootValve, _FOOT_NAMES):
        return None
    Q = _q(g, FOOT_VALVE_PARAMS + _FV_EXTRA, g.opt.thermal)
    assert Q.shape[0] == _FV_MODE + 1
    return module(__name__), FOOT_VALVE, Q


def trailer_relay_modulator(g):
    """``(components._compiled_valves, TRAILER_RELAY_MODULATOR, Q)`` for a
    TrailerRelayModulator group, or None."""
    from .trailer_relay_modulator import TrailerRelayModulator

    if g.branch or not same_kernels(g.cls, TrailerRelayModulator, _RELAY_NAMES + _TRM_NAMES):
        return None
    Q = _q(g, RELAY_VALVE_PARAMS + _TRM_EXTRA, g.opt.thermal)
    assert Q.shape[0] == _TRM_MODE + 1
    return module(__name__), TRAILER_RELAY_MODULATOR, np.vstack([Q, np.full((1, g.n), _EXHAUST_ALONE[g.opt.exhaust_without_hold])])


KERNELS = {k: Kernel(name, node=node, flows=flows, derivatives=derivatives, kind=k)
           for k, name in ((RELAY_VALVE, "RelayValve"), (FOOT_VALVE, "FootValve"),
                           (TRAILER_RELAY_MODULATOR, "TrailerRelayModulator"))}
"""The kernels of this module by kind (:mod:`netsim.kernels`)."""
