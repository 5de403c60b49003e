"""Helpers shared by the layouts."""

from __future__ import annotations

import netsim


def merged(where: str, defaults: dict, overrides: dict) -> dict:
    """``defaults`` updated by ``overrides``; an unknown key is a ParameterError naming ``where``."""
    unknown = set(overrides) - set(defaults)
    if unknown:
        raise netsim.ParameterError(f"{where}: unknown override(s) {sorted(unknown)}; known: {sorted(defaults)}")
    return {**defaults, **overrides}
