"""Compiled kernels (kinds 30 and up of :mod:`components._compiled`).

The protocol (``node``, ``flows``, ``derivatives`` per kind, the spec
functions) is that of :mod:`components._compiled_flow`.
"""

from __future__ import annotations

import numba

FIRST_KIND = 30


@numba.njit(cache=True, error_model="numpy")
def node(kind, X, U, Q, P, T):
    return


@numba.njit(cache=True, error_model="numpy")
def flows(kind, X, U, Q, P, T, M, H):
    return


@numba.njit(cache=True, error_model="numpy")
def derivatives(kind, X, U, Q, P, T, M, H, D):
    return
