"""Tyre-road friction: the Burckhardt law with named surfaces, as pure SI functions.

Burckhardt's static tyre friction curve (Burckhardt 1993, *Fahrwerktechnik:
Radschlupf-Regelsysteme*, Vogel; coefficients as tabulated in Kiencke &
Nielsen, *Automotive Control Systems*, 2nd ed., Springer 2005):

.. math::
    \\mu(\\lambda) = c_1 \\left(1 - e^{-c_2 \\lambda}\\right) - c_3 \\lambda,
    \\quad 0 \\le \\lambda \\le 1

for the longitudinal slip ``lambda``, extended as an odd function to driving
slip (``lambda < 0``). Burckhardt's velocity factor ``exp(-c_4 v)`` is not
used (``c_4 = 0``: the curve is taken as speed independent).
"""

from __future__ import annotations

import numpy as np

__all__ = ["SURFACES", "surface", "burckhardt_mu", "peak_friction", "longitudinal_slip"]

SURFACES: dict[str, tuple[float, float, float]] = {
    "dry_asphalt": (1.2801, 23.99, 0.52),
    "wet_asphalt": (0.857, 33.822, 0.347),
    "dry_concrete": (1.1973, 25.168, 0.5373),
    "dry_cobblestone": (1.3713, 6.4565, 0.6691),
    "wet_cobblestone": (0.4004, 33.708, 0.1204),
    "snow": (0.1946, 94.129, 0.0646),
    "ice": (0.05, 306.39, 0.0),
}
"""Burckhardt coefficients ``(c1, c2, c3)`` by surface (Burckhardt 1993 via
Kiencke & Nielsen 2005)."""

_ALIASES = {"dry": "dry_asphalt", "wet": "wet_asphalt"}


def surface(name: str) -> tuple[float, float, float]:
    """The Burckhardt coefficients of a named surface (``"dry"`` and ``"wet"``
    are asphalt).

    >>> surface("ice")
    (0.05, 306.39, 0.0)
    """
    key = _ALIASES.get(name, name)
    if key not in SURFACES:
        known = ", ".join(list(SURFACES) + list(_ALIASES))
        raise ValueError(f"unknown surface {name!r} (known: {known})")
    return SURFACES[key]


def burckhardt_mu(slip, c1, c2, c3):
    """Friction coefficient for longitudinal slip, Burckhardt's law.

    Parameters
    ----------
    slip : float or array
        Longitudinal slip lambda [-] (> 0 braking, < 0 driving).
    c1, c2, c3 : float or array
        Burckhardt coefficients [-], see :data:`SURFACES`.

    Returns
    -------
    mu : float or array
        Friction coefficient [-], with the sign of ``slip``.

    Examples
    --------
    >>> c = surface("dry")
    >>> round(float(burckhardt_mu(0.17, *c)), 3)   # near the peak
    1.17
    >>> round(float(burckhardt_mu(1.0, *c)), 3)    # locked wheel
    0.76
    >>> float(burckhardt_mu(-0.17, *c)) == -float(burckhardt_mu(0.17, *c))
    True
    """
    a = np.abs(slip)
    return np.sign(slip) * (c1 * (1.0 - np.exp(-c2 * a)) - c3 * a)


def peak_friction(c1, c2, c3):
    """Slip and friction coefficient at the peak of the Burckhardt curve.

    ``d mu / d lambda = c1 c2 exp(-c2 lambda) - c3 = 0`` gives
    ``lambda* = ln(c1 c2 / c3) / c2``; for ``c3 = 0`` (ice) or a peak beyond
    full slip the maximum on ``[0, 1]`` is at ``lambda = 1``.

    Parameters
    ----------
    c1, c2, c3 : float
        Burckhardt coefficients [-].

    Returns
    -------
    (slip, mu) : tuple of float
        Peak slip [-] and peak friction coefficient [-].

    Examples
    --------
    >>> s, mu = peak_friction(*surface("dry"))
    >>> round(s, 3), round(mu, 3)
    (0.17, 1.17)
    >>> s, mu = peak_friction(*surface("ice"))
    >>> s, round(mu, 4)
    (1.0, 0.05)
    """
    if c3 > 0 and c1 * c2 > c3:
        s = min(float(np.log(c1 * c2 / c3) / c2), 1.0)
    else:
        s = 1.0
    return s, float(burckhardt_mu(s, c1, c2, c3))


def longitudinal_slip(v, omega, radius, v_eps):
    """Braking slip ``lambda = (v - omega r) / sqrt(v^2 + v_eps^2)``, regularized.

    The textbook slip ``(v - omega r) / v`` is singular at ``v = 0``. The
    denominator ``sqrt(v^2 + v_eps^2)`` equals ``v`` to a relative
    ``v_eps^2 / (2 v^2)`` above a few ``v_eps`` and keeps the slip finite and
    smooth through the stop: a locked wheel at ``v << v_eps`` has slip
    ``v / v_eps`` so the tyre force fades linearly to zero with the speed and
    the vehicle comes to rest without reversing.

    Parameters
    ----------
    v : float or array
        Vehicle (wheel centre) speed [m/s].
    omega : float or array
        Wheel angular speed [rad/s].
    radius : float or array
        Rolling radius [m].
    v_eps : float or array
        Regularization speed [m/s], > 0.

    Returns
    -------
    slip : float or array
        [-]

    Examples
    --------
    >>> round(float(longitudinal_slip(20.0, 36.0, 0.5, 0.3)), 4)
    0.1
    >>> float(longitudinal_slip(0.0, 0.0, 0.5, 0.3))
    0.0
    """
    return (v - omega * radius) / np.sqrt(v * v + v_eps * v_eps)
