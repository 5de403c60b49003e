"""Ready-made networks. Each layout module defines ``build(**overrides)``
returning a :class:`netsim.Network`, and ``SCENARIOS``: named runs
(``t_end``, ``inputs``, ``description``)."""

__all__ = ["seed_rig", "bobtail", "trailer", "tractor_trailer"]
