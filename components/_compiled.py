"""Compiled whole-network right-hand side, Jacobian and integrators.

When every kernel group of a network is one of the component types below
(with the options listed), :class:`netsim.assembly.Assembly` evaluates the
single-point right-hand side (the one the integrator calls) with ONE call of
the numba function :func:`rhs` instead of the numpy kernels: the component
equations are the same, written per instance as scalar code (the gas
functions are the scalar bodies of :mod:`netsim._fast`, the components'
helpers those of :mod:`components._fast`), in the same order of
operations, so the result equals the numpy kernels' to rounding
(``tests/test_fast_path.py``, ``tests/test_compiled_flow.py``,
``tests/test_compiled_valves.py``). Stored outputs and linearizations stay
on the numpy kernels.

========================  =====  ==============================================
component                 kind   compiled when
========================  =====  ==============================================
``Atmosphere``            0      always
``Supply``                1      always
``Reservoir``             2      any ``thermal``, any ``heat_transfer``
``Orifice``               3      ``discharge="constant"``
``Modulator``             4      always (three-state)
``BrakeChamber``          5      any ``thermal``, any ``heat_transfer``
``Line``                  6      ``model="lumped"`` (:mod:`._compiled_flow`)
``CheckValve``            7      always (:mod:`._compiled_flow`)
``QuickReleaseValve``     8      always (:mod:`._compiled_flow`)
``SolenoidModulator``     9      always (:mod:`._compiled_flow`)
``RelayValve``            10     any ``thermal`` (:mod:`._compiled_valves`)
``FootValve``             11     any ``thermal`` (:mod:`._compiled_valves`)
``TrailerRelayModulator`` 12     any ``thermal`` (:mod:`._compiled_valves`)
``Wheel``                 20     always (:mod:`._compiled_mech`)
``Vehicle``               21     any ``trailer`` (:mod:`._compiled_mech`)
``ProportionalValve``     30     always (:mod:`._compiled_misc`)
``Leak``                  31     always (:mod:`._compiled_misc`)
``Line``                  32     ``model="lowpass"`` (:mod:`._compiled_misc`)
``AveragedModulator``     33     always (:mod:`._compiled_misc`)
========================  =====  ==============================================

Subclasses use their base's kernel only if they redefine none of the
methods its equations come from (:func:`same_kernels`); groups on a
linearization branch (``g.branch``) run on the numpy kernels. So do
networks with an ``Orifice`` of another ``discharge`` law.

Signal links (:mod:`netsim.links`) are evaluated by :func:`rhs` from a
links table (``Assembly._compiled_rhs``: target slot, source state or
source group, instance and output id), after the flows and before the
derivatives as the numpy path, into a copy of the inputs (the caller's
``u`` is not written; :func:`linked_inputs` returns that copy). A link's
source is a state or one of the outputs in :data:`OUTPUTS`
(``BrakeChamber.force``, every ``Wheel`` output, the ``Vehicle``'s loads:
outputs of states, inputs, parameters and port node states); a link from
any other output keeps the network on the numpy kernels. The same outputs
are what :func:`variables` evaluates for sampled controllers
(``Assembly.compiled_variables``).

The protocol (``netsim.assembly``): a component class's ``compiled(g)``
returns ``(backend, kind, Q)`` with this module as ``backend``, the kind
number and the group's parameters as a ``(n_params, n)`` array in the order
the kernel reads them, or ``None`` when the group's options are not
compiled; the engine then calls :func:`make_rhs` with the layout table.
:func:`rhs` is compiled once and cached on disk (``cache=True``); it does
not depend on the network, which is data (the table), so a new circuit or a
new parameter variant costs no compilation (the first compilation, with an
empty cache, takes about 30 s). Numba's cache does not see edits in the
other modules a cached function calls: after editing
:mod:`._compiled_flow`, :mod:`._compiled_valves` or :mod:`._fast`, delete
the ``*.nbi`` / ``*.nbc`` files in ``components/__pycache__`` and
``netsim/__pycache__`` (``make clean-cache``).

On the same layout the module also provides the colored finite-difference
Jacobian (:func:`colored_jacobian`, :func:`make_jacobian`), the CVODE
callback (:func:`rhs_permuted`) and two integrators that run whole segments
without Python: :func:`rosenbrock23` and :func:`ndf`.
"""

from __future__ import annotations

import math
import sys

import numba
import numpy as np

from netsim import integrators as _integrators
from netsim._fast import jobson_contraction_scalar
from netsim.integrators import (H_KEEP, JAC_REUSE, NDF_LU_RATIO, NDF_MAX_ORDER, NDF_NEWTON_TOL,  # noqa: F401
                                _band_lu, _band_solve)
from netsim.kernels import Kernel

from . import _compiled_flow as _cf
from . import _compiled_mech as _cm
from . import _compiled_misc as _cx
from . import _compiled_valves as _cv
from ._fast import _pressure_rate, _temperature  # noqa: F401  (the volumes' gas balance)
from ._fast import mass_pressure_scalar
from ._fast import _seat_flow as _orifice_flow  # netsim.gas.orifice_flow for one orifice: (mdot, H)
from ._fast import chamber_acceleration_scalar
from ._spec import MODES as _MODES  # noqa: F401
from ._spec import q_rows as _q
from ._spec import same_kernels  # noqa: F401

ATMOSPHERE, SUPPLY, RESERVOIR, ORIFICE, MODULATOR, CHAMBER = range(6)
FIRST_FLOW_KIND = _cf.FIRST_KIND
FIRST_VALVE_KIND = _cv.FIRST_KIND
FIRST_MECH_KIND = _cm.FIRST_KIND
FIRST_MISC_KIND = _cx.FIRST_KIND

_JIT = dict(cache=True, error_model="numpy", inline="always")


# ----------------------------------------------------------------- kernels of kinds 0-5
# X (n_states, n), U (n_inputs, n), Q (n_params, n); P, T, M, H (n_ports, n) in
# the component's port order (for node: its volume ports only; for flows'
# outputs: its flow ports only); D (n_states, n). Inlined into the generated
# dispatchers (netsim.kernels).
@numba.njit(**_JIT)
def atmosphere_node(X, U, Q, P, T):
    for i in range(P.shape[1]):
        P[0, i] = Q[0, i]
        T[0, i] = Q[1, i]


@numba.njit(**_JIT)
def supply_node(X, U, Q, P, T):
    for i in range(P.shape[1]):
        P[0, i] = U[0, i]
        T[0, i] = Q[0, i]


@numba.njit(**_JIT)
def reservoir_node(X, U, Q, P, T):
    for i in range(P.shape[1]):
        mode = Q[3, i]
        m = X[1, i] if mode == 2.0 else 0.0
        # isentropic: the state is the mass (Reservoir._p)
        p = mass_pressure_scalar(1.0, X[0, i], Q[0, i], Q[1, i], Q[2, i]) if mode == 1.0 else X[0, i]
        P[0, i] = p
        T[0, i] = _temperature(mode, p, m, Q[0, i], Q[1, i], Q[2, i])


@numba.njit(**_JIT)
def reservoir_derivatives(X, U, Q, P, T, M, H, D):
    for i in range(X.shape[1]):
        mode = Q[3, i]
        if mode == 1.0:  # isentropic: dm/dt
            D[0, i] = M[0, i]
            continue
        h = H[0, i]
        if mode == 2.0:  # wall heat h A_w (T_w - T) (Reservoir.derivatives)
            h = h + Q[4, i] * (Q[5, i] - T[0, i])
        D[0, i] = _pressure_rate(mode, X[0, i], T[0, i], Q[0, i], 0.0, M[0, i], h)
        if mode == 2.0:
            D[1, i] = M[0, i]


@numba.njit(**_JIT)
def orifice_flows(X, U, Q, P, T, M, H):
    for i in range(P.shape[1]):
        cda = Q[1, i] * (Q[0, i] * U[0, i])
        m, h = _orifice_flow(P[0, i], T[0, i], P[1, i], T[1, i], cda, Q[2, i])
        M[0, i], M[1, i] = m, -m
        H[0, i], H[1, i] = h, -h


@numba.njit(**_JIT)
def jobson_orifice_flows(X, U, Q, P, T, M, H):
    """Orifice(discharge="jobson"): Cd = cv Cc(r) from the pressure ratio
    across the orifice (:func:`netsim._fast.jobson_contraction_scalar`);
    rows area, b_lam, cv, ci (as ``components.orifice.discharge_area``)."""
    for i in range(P.shape[1]):
        pa, pb = P[0, i], P[1, i]
        hi = pa if pa > pb else pb
        r = (pa if pa < pb else pb) / (hi if hi > 0.0 else 1.0)
        cda = Q[2, i] * jobson_contraction_scalar(r, Q[3, i]) * (Q[0, i] * U[0, i])
        m, h = _orifice_flow(pa, T[0, i], pb, T[1, i], cda, Q[1, i])
        M[0, i], M[1, i] = m, -m
        H[0, i], H[1, i] = h, -h


@numba.njit(**_JIT)
def modulator_flows(X, U, Q, P, T, M, H):
    for i in range(P.shape[1]):
        cmd = U[0, i]
        a_b = Q[2, i] * Q[0, i] if cmd > 0.5 else 0.0
        a_e = Q[2, i] * Q[1, i] if cmd < -0.5 else 0.0
        m1, h1 = _orifice_flow(P[0, i], T[0, i], P[1, i], T[1, i], a_b, Q[3, i])
        m2, h2 = _orifice_flow(P[1, i], T[1, i], P[2, i], T[2, i], a_e, Q[3, i])
        M[0, i], M[1, i], M[2, i] = m1, m2 - m1, -m2
        H[0, i], H[1, i], H[2, i] = h1, h2 - h1, -h2


@numba.njit(**_JIT)
def chamber_node(X, U, Q, P, T):
    for i in range(P.shape[1]):
        mode = Q[17, i]
        k = 1 if mode == 2.0 else 0
        m = X[1, i] if mode == 2.0 else 0.0
        V = Q[1, i] + Q[0, i] * X[1 + k, i]
        # isentropic and isothermal: the state is the mass (BrakeChamber._p)
        p = X[0, i] if k else mass_pressure_scalar(mode, X[0, i], V, Q[15, i], Q[16, i])
        P[0, i] = p
        T[0, i] = _temperature(mode, p, m, V, Q[15, i], Q[16, i])


@numba.njit(**_JIT)
def chamber_derivatives(X, U, Q, P, T, M, H, D):
    for i in range(X.shape[1]):
        mode = Q[17, i]
        k = 1 if mode == 2.0 else 0
        p, pos, vel = P[0, i], X[1 + k, i], X[2 + k, i]
        area = Q[0, i]
        if k:
            V = Q[1, i] + area * pos
            # wall heat h (A_w0 + A_w1 x) (T_w - T) (BrakeChamber._wall_heat)
            h = H[0, i] + (Q[18, i] + Q[19, i] * pos) * (Q[20, i] - T[0, i])
            D[0, i] = _pressure_rate(mode, p, T[0, i], V, area * vel, M[0, i], h)
            D[1, i] = M[0, i]
        else:  # the mass is the state
            D[0, i] = M[0, i]
        D[1 + k, i] = vel
        # area, p_atm, f0, ks, k_load, xc, stroke, k_stop, c_stop, viscous, mass, coulomb, v_s, tau_s
        D[2 + k, i] = chamber_acceleration_scalar(
            p, pos, vel, area, Q[14, i], Q[5, i], Q[4, i], Q[9, i], Q[8, i], Q[2, i], Q[10, i], Q[11, i],
            Q[6, i], Q[3, i], Q[7, i], Q[12, i], Q[13, i])


@numba.njit(cache=True, error_model="numpy")
def chamber_output(out_id, X, U, Q, P, T, i):
    """BrakeChamber.outputs' force (out_id 0) and pressure (out_id 1)."""
    if out_id == 0:
        k = 1 if Q[17, i] == 2.0 else 0
        return Q[0, i] * (P[0, i] - Q[14, i]) - Q[4, i] * X[1 + k, i] - Q[5, i]
    if out_id == 1:
        return P[0, i]
    return math.nan


# outputs the compiled kernels evaluate as link sources (netsim.links), by kind: name -> output id
CHAMBER_OUTPUTS = {"force": 0, "p": 1}
OUTPUTS = {CHAMBER: CHAMBER_OUTPUTS, _cm.WHEEL: _cm.WHEEL_OUTPUTS, _cm.VEHICLE: _cm.VEHICLE_OUTPUTS}

JOBSON_ORIFICE = 34

KERNELS = {
    ATMOSPHERE: Kernel("Atmosphere", node=atmosphere_node),
    SUPPLY: Kernel("Supply", node=supply_node),
    RESERVOIR: Kernel("Reservoir", node=reservoir_node, derivatives=reservoir_derivatives),
    ORIFICE: Kernel("Orifice", flows=orifice_flows),
    MODULATOR: Kernel("Modulator", flows=modulator_flows),
    CHAMBER: Kernel("BrakeChamber", node=chamber_node, derivatives=chamber_derivatives, output=chamber_output,
                    outputs=CHAMBER_OUTPUTS),
    JOBSON_ORIFICE: Kernel("Orifice(jobson)", flows=jobson_orifice_flows),
}
"""Every kernel of the package by its kind number (the old protocol's
``(backend, kind, Q)``; :mod:`netsim.kernels` resolves through this)."""
for _mod in (_cf, _cv, _cm, _cx):
    KERNELS.update(_mod.KERNELS)


def output_id(kind, name):
    """The id of output ``name`` of a kernel ``kind``, or -1 if the compiled
    kernels do not evaluate it (the engine then keeps the numpy kernels for
    a network linking it)."""
    return KERNELS[kind].output_id(name) if kind in KERNELS else -1


# ----------------------------------------------------------------- per-class specs
def _me():
    return sys.modules[__name__]


def atmosphere(g):
    return _me(), ATMOSPHERE, _q(g, ("pressure", "temperature"))


def supply(g):
    return _me(), SUPPLY, _q(g, ("temperature",))


def reservoir(g):
    # rows: volume, pressure, temperature, the thermal model code, h A_w, T_w
    return _me(), RESERVOIR, np.vstack([_q(g, ("volume", "pressure", "temperature"), g.opt.thermal),
                                        _q(g, ("hA", "T_wall"))])


def orifice(g):
    if g.opt.discharge == "jobson":
        return _me(), JOBSON_ORIFICE, _q(g, ("area", "b_lam", "cv", "ci"))
    if g.opt.discharge != "constant":
        return None
    return _me(), ORIFICE, _q(g, ("area", "cd", "b_lam"))


def modulator(g):
    return _me(), MODULATOR, _q(g, ("supply_area", "exhaust_area", "cd", "b_lam"))


def chamber(g):
    Q = _q(g, ("area", "dead_volume", "stroke", "mass", "spring_rate", "spring_preload", "viscous", "coulomb",
               "contact_stroke", "load_stiffness", "stop_stiffness", "stop_damping", "stick_velocity",
               "stick_time", "p_atm", "pressure", "temperature"), g.opt.thermal)
    # rows 0-16 the parameters, 17 the thermal model code, 18-20 h A_w0, h A_w1, T_w
    return _me(), CHAMBER, np.vstack([Q, _q(g, ("hA0", "hA1", "T_wall"))])


def __getattr__(name):
    """The engine's numerics moved to :mod:`netsim.integrators`; the old
    names (``rosenbrock23``, ``ndf``, ``colored_jacobian``, ...) still resolve,
    to its reference module (the network without compiled kernels)."""
    try:
        return getattr(_integrators, name)
    except AttributeError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
