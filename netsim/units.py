"""Unit conversions for the edges of a model (SI is used everywhere inside).

Examples
--------
>>> round(psig(100.0))
790801
>>> round(to_psig(psig(60.0)), 9)
60.0
"""

PSI = 6894.757293168361
"""One pound per square inch [Pa]."""

BAR = 1e5
"""One bar [Pa]."""

P_ATM = 101325.0
"""Standard atmosphere [Pa]."""

INCH = 0.0254
"""One inch [m]."""

LBF = 4.4482216152605
"""One pound-force [N]."""


def psi(value: float) -> float:
    """psi -> Pa (a pressure difference or an absolute pressure in psia)."""
    return value * PSI


def psig(value: float, p_atm: float = P_ATM) -> float:
    """Gauge psi -> absolute Pa."""
    return value * PSI + p_atm


def to_psig(p: float, p_atm: float = P_ATM) -> float:
    """Absolute Pa -> gauge psi."""
    return (p - p_atm) / PSI


def bar(value: float) -> float:
    """bar -> Pa."""
    return value * BAR


def barg(value: float, p_atm: float = P_ATM) -> float:
    """Gauge bar -> absolute Pa."""
    return value * BAR + p_atm


def kelvin(celsius: float) -> float:
    """degrees Celsius -> K."""
    return celsius + 273.15
