"""Compiled kernels (kinds 10-11 of :mod:`components._compiled`): relay valves
and foot valves.

Same protocol as :mod:`components._compiled`: per kind, ``node`` writes the
pressures and temperatures of the group's volume ports, ``flows`` the mass
and enthalpy flows of its flow ports (positive into the component),
``derivatives`` its state rates, all on ``(rows, n_instances)`` arrays in the
component's port / state / parameter order. The spec functions at the end
return ``(components._compiled, kind, Q)`` for a kernel group, or None when
the group's options are not compiled.
"""

from __future__ import annotations

import numba

RELAY_VALVE, FOOT_VALVE = 10, 11
FIRST_KIND = 10


@numba.njit(cache=True)
def node(kind, X, U, Q, P, T):
    return


@numba.njit(cache=True)
def flows(kind, X, U, Q, P, T, M, H):
    return


@numba.njit(cache=True)
def derivatives(kind, X, U, Q, P, T, M, H, D):
    return
