"""The averaged (duty-ratio) model of a pulse-width-modulated modulator."""

from __future__ import annotations

from netsim import InputSpec

from .modulator import TwoPathModulator


class AveragedModulator(TwoPathModulator):
    """Cycle-averaged model of a modulator switched between build and exhaust.

    A pressure controller that pulses the seed's three-state modulator between
    build (+1) and exhaust (-1) with duty ratio ``d`` (the fraction of each
    period in build), at a period much shorter than the chamber's time
    constant, is on average an orifice pair of effective areas
    ``d Cd a_R`` (supply -> delivery) and ``(1 - d) Cd a_E`` (delivery ->
    exhaust): state-space averaging, valid when the pressure ripple within a
    period is small. The equilibrium has air flowing through (supply to
    exhaust), so the model is smooth there and linearizes well, unlike the
    three-state valve whose hold has no small-signal gain.

    Parameters
    ----------
    name : str
    supply_area, exhaust_area : float
        Apertures a_R and a_E [m^2].
    cd : float
        Discharge coefficient [-], default 0.8.

    Ports ``supply``, ``delivery``, ``exhaust`` (flow), as :class:`Modulator`.
    Input ``duty`` in [0, 1] (default 1: full build). Variables
    ``mdot_supply``, ``mdot_exhaust`` [kg/s] (cycle averages).
    """

    inputs = (InputSpec("duty", "-", "fraction of the PWM period in build (the rest in exhaust)",
                        default=1.0, bounds=(0.0, 1.0)),)

    @classmethod
    def compiled(cls, g):
        """The compiled whole-network kernel of this class (:mod:`components._compiled_misc`), or None."""
        from . import _compiled_misc

        if not _compiled_misc.same_kernels(g.cls, AveragedModulator):
            return None
        return _compiled_misc.averaged_modulator(g)

    @classmethod
    def areas(cls, g, u, P):
        d, q = u["duty"], g.p
        return d * q.cd * q.supply_area, (1.0 - d) * q.cd * q.exhaust_area
