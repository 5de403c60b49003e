"""Where the engine finds component types and layouts: Python entry points.

The engine imports no component or layout package by name. A package
declares its own in its ``pyproject.toml``, as netsim declares ``components``
and ``layouts`` in its own::

    [project.entry-points."netsim.components"]
    my_valves = "my_valves"          # a module whose __all__ names Component classes

    [project.entry-points."netsim.layouts"]
    my_truck = "my_valves.truck"     # a module with build() and SCENARIOS

Once the package is installed, its component classes load from network
files (:func:`netsim.serialize.registered`, under their class names) and
its layouts run from the command line (``netsim run my_truck``) and from
study files. A class not in a package can still be registered by hand,
:func:`netsim.serialize.register`.
"""

from __future__ import annotations

import types

from .errors import NetsimError

COMPONENTS_GROUP = "netsim.components"
"""Entry-point group of modules of component classes."""

LAYOUTS_GROUP = "netsim.layouts"
"""Entry-point group of layout modules, by layout name."""


def _entry_points(group: str) -> list:
    from importlib.metadata import entry_points

    return sorted(entry_points(group=group), key=lambda e: e.name)


def _load(ep) -> types.ModuleType:
    try:
        obj = ep.load()
    except Exception as exc:
        dist = getattr(getattr(ep, "dist", None), "name", None)
        raise NetsimError(f"entry point {ep.name!r} = {ep.value!r} of group {ep.group!r}"
                          + (f" (package {dist!r})" if dist else "") + f" failed to load: {exc!r}") from exc
    if not isinstance(obj, types.ModuleType):
        raise NetsimError(f"entry point {ep.name!r} of group {ep.group!r} names {ep.value!r}, which is not a module")
    return obj


def component_modules() -> list[types.ModuleType]:
    """The modules of the :data:`COMPONENTS_GROUP` entry points, imported (sorted by entry-point name)."""
    return [_load(ep) for ep in _entry_points(COMPONENTS_GROUP)]


def layout_names() -> list[str]:
    """The names of the installed layouts (the :data:`LAYOUTS_GROUP` entry points), sorted."""
    return [ep.name for ep in _entry_points(LAYOUTS_GROUP)]


def layout_module(name: str) -> types.ModuleType | None:
    """The layout module installed as ``name``, imported; None if there is none.

    >>> layout_module("seed_rig").__name__
    'layouts.seed_rig'
    """
    for ep in _entry_points(LAYOUTS_GROUP):
        if ep.name == name:
            return _load(ep)
    return None


def layout_modules() -> list[types.ModuleType]:
    """Every installed layout module, imported (sorted by layout name)."""
    return [_load(ep) for ep in _entry_points(LAYOUTS_GROUP)]


__all__ = ["COMPONENTS_GROUP", "LAYOUTS_GROUP", "component_modules", "layout_names", "layout_module",
           "layout_modules"]
