"""Compiled (numba) element-wise kernels of the hot gas functions.

Each is a numba ufunc equal, to rounding, to the numpy reference
implementation in :mod:`netsim.gas` (tests check it); they broadcast like any
numpy ufunc and cost a few microseconds per call instead of tens. Compiled
once and cached on disk (``cache=True``). The scalar bodies (``*_scalar``)
are plain ``njit`` functions, for other compiled code (the components'
compiled kernels).
"""

from __future__ import annotations

import math

import numba

class _LazyUfunc:
    """A numba ufunc built (compiled, or loaded from numba's cache) on its
    first call, so that importing the module costs nothing: ``import
    components`` no longer pays about 0.15 s per ufunc it might never use.
    Calls then go straight to the plain numpy ufunc behind numba's DUFunc
    (:func:`_plain`)."""

    def __init__(self, py, sigs):
        self._py, self._sigs, self._u = py, sigs, None
        self.__name__ = py.__name__
        self.__qualname__ = py.__qualname__
        self.__doc__ = py.__doc__
        self.__module__ = py.__module__
        self.__wrapped__ = py

    def _build(self):
        f = numba.vectorize(self._sigs, cache=True)(self._py)
        _DUFUNCS[self.__name__] = f
        self._u = getattr(f, "ufunc", f)
        return self._u

    def __call__(self, *args, **kwargs):
        u = self._u
        if u is None:
            u = self._build()
        return u(*args, **kwargs)

    def __repr__(self):
        return f"<lazy numba ufunc {self.__name__}>"


def lazy_vectorize(sigs):
    """``numba.vectorize(sigs, cache=True)``, built on first call (:class:`_LazyUfunc`)."""
    return lambda py: _LazyUfunc(py, sigs)



_G = 1.4
_R = 287.05
_RC = (2.0 / (_G + 1.0)) ** (_G / (_G - 1.0))
_FC = math.sqrt(_G / 2.0 * (2.0 / (_G + 1.0)) ** ((_G + 1.0) / (_G - 1.0)))
_E1 = 2.0 / _G
_E2 = (_G + 1.0) / _G
_K = _G / (_G - 1.0)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _fsub(r):
    if r <= 0.0:
        return 0.0
    if r >= 1.0:
        return 0.0
    v = _K * (r ** _E1 - r ** _E2)
    return math.sqrt(v) if v > 0.0 else 0.0


@numba.njit(cache=True, error_model="numpy")
def orifice_mass_flow_scalar(p1, T1, p2, T2, cda, b_lam):
    """Bidirectional orifice mass flow from side 1 to side 2 [kg/s]."""
    if p1 >= p2:
        pu, pd, Tu, sgn = p1, p2, T1, 1.0
    else:
        pu, pd, Tu, sgn = p2, p1, T2, -1.0
    if pu <= 0.0:
        return 0.0
    if pd < 0.0:
        pd = 0.0
    if Tu < 1.0:  # a solver trial state below 1 K: keep the flow finite
        Tu = 1.0
    r = pd / pu
    if r < _RC:
        f = _FC
    elif r > b_lam:
        f = _fsub(b_lam) * (1.0 - r) / (1.0 - b_lam)
    else:
        f = _fsub(r)
    return sgn * cda * pu * math.sqrt(2.0 / (_R * Tu)) * f


@lazy_vectorize(["float64(float64, float64, float64, float64, float64, float64)"])
def orifice_mass_flow(p1, T1, p2, T2, cda, b_lam):
    """Bidirectional orifice mass flow from side 1 to side 2 [kg/s]."""
    return orifice_mass_flow_scalar(p1, T1, p2, T2, cda, b_lam)


@numba.njit(cache=True, error_model="numpy")
def isentropic_temperature_scalar(p, p0, T0):
    """T0 (max(p, 1 Pa)/p0)^((gamma-1)/gamma) [K] (the floor keeps T > 0 for trial states)."""
    return T0 * ((p if p > 1.0 else 1.0) / p0) ** ((_G - 1.0) / _G)


@lazy_vectorize(["float64(float64, float64, float64)"])
def isentropic_temperature(p, p0, T0):
    """T0 (max(p, 1 Pa)/p0)^((gamma-1)/gamma) [K] (the floor keeps T > 0 for trial states)."""
    return isentropic_temperature_scalar(p, p0, T0)


@numba.njit(cache=True, error_model="numpy")
def isentropic_pressure_scalar(m, V, p0, T0):
    """p0 (m / (V rho0))^gamma [Pa], rho0 = p0 / (R T0): the pressure of
    ``m`` [kg] of air in ``V`` [m^3] on the isentrope through (p0, T0); for
    m < 0 (a solver trial state only) its odd extension -p0 (-m / (V rho0))^gamma
    (continuous and monotonic through 0, never NaN)."""
    r = m * (_R * T0) / (V * p0)
    if r >= 0.0:
        return p0 * r ** _G
    return -p0 * (-r) ** _G


@lazy_vectorize(["float64(float64, float64, float64, float64)"])
def isentropic_pressure(m, V, p0, T0):
    """Element-wise :func:`isentropic_pressure_scalar` [Pa]."""
    return isentropic_pressure_scalar(m, V, p0, T0)


@numba.njit(cache=True, error_model="numpy", inline="always")
def mass_pressure_scalar(mode, m, V, p0, T0):
    """netsim.gas.pressure_of_mass for one volume whose state is its mass ``m``
    [kg] (mode 1 isentropic: ``p0 (m/(V rho0))^gamma``; mode 0 isothermal:
    ``m R T0 / V``) [Pa]: the one source of the rule, for the compiled
    kernels and (through :func:`mass_pressure`) the numpy ones."""
    if mode == 1.0:
        return isentropic_pressure_scalar(m, V, p0, T0)
    return m * _R * T0 / V


@lazy_vectorize(["float64(float64, float64, float64, float64, float64)"])
def mass_pressure(mode, m, V, p0, T0):
    """Element-wise :func:`mass_pressure_scalar` [Pa] (the numpy kernels' twin
    of the compiled kernels' call, so both agree to the bit)."""
    return mass_pressure_scalar(mode, m, V, p0, T0)


@numba.njit(cache=True, error_model="numpy")
def upstream_temperature_scalar(p1, T1, p2, T2, b_lam):
    """Upstream temperature blended across zero pressure difference: T1 beyond
    the laminar band for flow 1 -> 2, T2 for 2 -> 1, a C1 smoothstep between."""
    hi = p1 if p1 > p2 else p2
    if hi < 1.0:
        hi = 1.0
    band = (1.0 - b_lam) * hi
    if band <= 0.0:
        return T1 if p1 >= p2 else T2
    z = 0.5 + 0.5 * (p1 - p2) / band
    if z <= 0.0:
        return T2
    if z >= 1.0:
        return T1
    w = z * z * (3.0 - 2.0 * z)
    return w * T1 + (1.0 - w) * T2

# numba's DUFunc wrapper costs about 1 us of Python per call on top of the
# plain numpy ufunc it builds for the declared float64 signature; the kernels
# call these tens of times per right-hand side, so export the numpy ufuncs
# (the DUFuncs stay referenced in _DUFUNCS, which keeps their code alive).
_DUFUNCS = {}


@lazy_vectorize(["float64(float64, float64, float64, float64, float64)"])
def upstream_temperature(p1, T1, p2, T2, b_lam):
    """Upstream temperature blended across zero pressure difference: T1 beyond
    the laminar band for flow 1 -> 2, T2 for 2 -> 1, a C1 smoothstep between."""
    return upstream_temperature_scalar(p1, T1, p2, T2, b_lam)


_LAMBDA2_SQ = _G * (2.0 / (_G + 1.0)) ** ((_G + 1.0) / (_G - 1.0))


@numba.njit(cache=True, error_model="numpy")
def jobson_contraction_scalar(r, ci):
    """Jobson's contraction coefficient Cc(r) (:func:`netsim.gas.jobson_contraction`,
    whose docstring has the equations; this is their only source)."""
    g = _G
    r = 0.0 if r < 0.0 else (1.0 if r > 1.0 else r)
    fd = 1.0 / ci - 1.0 / (2.0 * ci * ci)
    if r > _RC:
        if r > 1.0 - 1e-6:  # the exact limit (1-r)/phi^2 -> 1/2 near r = 1
            rs, ratio = 1.0, 0.5
        else:
            rs = r
            phi2 = 2.0 * g / (g - 1.0) * (rs ** (2.0 / g) - rs ** ((g + 1.0) / g))
            ratio = (1.0 - rs) / phi2
        disc = 1.0 - 4.0 * fd * rs ** (2.0 / g) * ratio
        disc = disc if disc > 0.0 else 0.0
        return (1.0 - math.sqrt(disc)) / (2.0 * fd * rs ** (1.0 / g))
    rc = _RC
    b = (rc - r) * rc ** (1.0 / g) / _LAMBDA2_SQ
    disc_c = (1.0 + b) ** 2 - 4.0 * fd * rc ** (2.0 / g) * (1.0 - r) / _LAMBDA2_SQ
    disc_c = disc_c if disc_c > 0.0 else 0.0
    return (1.0 + b - math.sqrt(disc_c)) / (2.0 * fd * rc ** (1.0 / g))


_JOBSON = []


def jobson_contraction(r, ci):
    """Jobson's Cc(r) element-wise (:func:`jobson_contraction_scalar` as a
    numpy ufunc, compiled on first use: only Jobson orifices need it)."""
    if not _JOBSON:
        _JOBSON.append(_LazyUfunc(_jobson_py, ["float64(float64, float64)"]))
    return _JOBSON[0](r, ci)


def _jobson_py(r, ci):
    return jobson_contraction_scalar(r, ci)


def _plain(f):
    if isinstance(f, _LazyUfunc):
        return f
    _DUFUNCS[f.__name__] = f
    return getattr(f, "ufunc", f)


orifice_mass_flow = _plain(orifice_mass_flow)
isentropic_temperature = _plain(isentropic_temperature)
isentropic_pressure = _plain(isentropic_pressure)
mass_pressure = _plain(mass_pressure)
upstream_temperature = _plain(upstream_temperature)
