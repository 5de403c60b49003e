"""Networks as data: ``net.to_dict()``, ``Network.from_dict(d)``, YAML and JSON files.

A network file is plain data, never code::

    netsim: 1                        # format version
    name: rig
    meta: {vehicle: truck}           # free-form facts (numbers, strings, lists, mappings)
    components:
      - name: tank
        type: Reservoir              # a registered component class, by name
        params: {volume: 0.02, pressure: 951000.0, temperature: 298.0, thermal: isentropic}
      - name: hole
        type: Orifice
        params: {area: 20 mm^2, cd: 0.8}      # a number is SI; "20 mm^2" is converted (unit checked)
      - {name: atm, type: Atmosphere}
    connections:
      - [tank.port, hole.a]
      - [hole.b, atm.port]
    links:                           # optional: signal links (net.link), [source, target]
      - [chamber.force, wheel.push_force]

Safety: YAML is read with a ``yaml.SafeLoader`` subclass (no Python tags, no
object construction, no aliases, bounded nesting); component types are looked
up in a registry of known classes (:func:`register`; by default every class of
the ``components`` package and the classes the ``layouts`` package registers),
never imported from a module path written in the file. Every parameter is
validated by the component's pydantic model; unknown keys, non-finite numbers,
nested junk, oversized files and wrong units are errors that name the file,
component and parameter.

Round trip: :func:`to_dict` writes the parameters each component was built
with (options included; the others take the class's documented defaults, as
in the constructor call) as SI numbers or strings, the components and the
connections and the signal links (:mod:`netsim.links`; written only when the
network has any) in their order, and ``meta``; :func:`from_dict` rebuilds the same
network, which simulates to the same result bit for bit. A component's ``tags`` are a property of its class;
they are written for the reader's benefit and checked on loading.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

from .component import Component
from .errors import NetworkError, ParameterError

__all__ = ["register", "registered", "to_dict", "from_dict", "save", "load", "loads", "dumps", "FORMAT_VERSION"]

FORMAT_VERSION = 1
MAX_BYTES = 5_000_000
"""Largest network file read [bytes] (a tractor-trailer is about 30 kB)."""
MAX_DEPTH = 32
"""Deepest nesting of mappings and lists accepted in a file."""
MAX_COMPONENTS = 10_000
MAX_CONNECTIONS = 100_000
MAX_META_ITEMS = 10_000

_REGISTRY: dict[str, type] = {}
_DEFAULTS_LOADED = False


class FileFormatError(NetworkError):
    """A network file or dict that is not a valid netsim network description."""


# ------------------------------------------------------------------ registry
def register(cls: type, name: str | None = None) -> type:
    """Make a component class loadable from files under ``name`` (its class name by default).

    Only registered classes can be named in a file's ``type``; returns ``cls``
    so it can be used as a decorator.

    >>> from components import Orifice
    >>> register(Orifice) is Orifice
    True
    """
    if not (isinstance(cls, type) and issubclass(cls, Component)):
        raise NetworkError(f"register() takes a Component subclass, not {cls!r}")
    key = name or cls.__name__
    old = _REGISTRY.get(key)
    if old is not None and old is not cls:
        raise NetworkError(
            f"component type name {key!r} is already registered for {old.__module__}.{old.__qualname__}; "
            f"register {cls.__module__}.{cls.__qualname__} under another name (register(cls, name=...))")
    _REGISTRY[key] = cls
    return cls


def _load_defaults() -> None:
    """Register the component classes of the installed packages (:mod:`netsim.registry`:
    the ``netsim.components`` entry points; the layouts, ``netsim.layouts``, register
    their own classes, e.g. the FMVSS 121 test reservoir, when imported)."""
    global _DEFAULTS_LOADED
    if _DEFAULTS_LOADED:
        return
    _DEFAULTS_LOADED = True
    from . import registry

    for mod in registry.component_modules():
        for nm in getattr(mod, "__all__", ()):
            obj = getattr(mod, nm)
            if isinstance(obj, type) and issubclass(obj, Component):
                register(obj)
    registry.layout_modules()


def registered() -> dict[str, type]:
    """The registered component classes by file name (a copy)."""
    _load_defaults()
    return dict(_REGISTRY)


def component_types(*names: str) -> tuple[type, ...]:
    """The registered component classes of the type ``names``, in order: how
    the engine's own helpers (the FMVSS 121 test rigs of :mod:`netsim.standards`)
    use a component type without importing the package that defines it.

    >>> component_types("Reservoir", "Orifice")[1].__name__
    'Orifice'
    """
    reg = registered()
    missing = [n for n in names if n not in reg]
    if missing:
        raise NetworkError(f"component type(s) {', '.join(map(repr, missing))} are not registered (no installed "
                           "'netsim.components' entry point provides them, netsim.registry; known: "
                           f"{', '.join(sorted(reg)) or 'none'})")
    return tuple(reg[n] for n in names)


def _type_name(comp: Component) -> str:
    _load_defaults()
    cls = type(comp)
    for k, v in _REGISTRY.items():
        if v is cls:
            return k
    raise NetworkError(
        f"{cls.__name__} {comp.name!r}: class {cls.__module__}.{cls.__qualname__} is not registered for "
        f"files; call netsim.serialize.register({cls.__name__}) first")


# ------------------------------------------------------------------- units
_P, _L = 6894.757293168361, 0.0254
# unit written in a file -> (SI unit of the field, factor, divisor, offset): SI value = x * factor / divisor + offset
# (decimal sub-units divide, so that "20 mm^2" is exactly 2e-05)
_UNITS: dict[str, tuple[str, float, float, float]] = {
    "Pa": ("Pa", 1.0, 1.0, 0.0), "kPa": ("Pa", 1e3, 1.0, 0.0), "MPa": ("Pa", 1e6, 1.0, 0.0),
    "bar": ("Pa", 1e5, 1.0, 0.0), "psi": ("Pa", _P, 1.0, 0.0), "psia": ("Pa", _P, 1.0, 0.0),
    "psig": ("Pa", _P, 1.0, 101325.0), "barg": ("Pa", 1e5, 1.0, 101325.0),
    "m": ("m", 1.0, 1.0, 0.0), "cm": ("m", 1.0, 1e2, 0.0), "mm": ("m", 1.0, 1e3, 0.0), "in": ("m", _L, 1.0, 0.0),
    "ft": ("m", 0.3048, 1.0, 0.0),
    "m^2": ("m^2", 1.0, 1.0, 0.0), "cm^2": ("m^2", 1.0, 1e4, 0.0), "mm^2": ("m^2", 1.0, 1e6, 0.0),
    "in^2": ("m^2", _L**2, 1.0, 0.0),
    "m^3": ("m^3", 1.0, 1.0, 0.0), "L": ("m^3", 1.0, 1e3, 0.0), "cm^3": ("m^3", 1.0, 1e6, 0.0),
    "in^3": ("m^3", _L**3, 1.0, 0.0),
    "s": ("s", 1.0, 1.0, 0.0), "ms": ("s", 1.0, 1e3, 0.0),
    "K": ("K", 1.0, 1.0, 0.0), "degC": ("K", 1.0, 1.0, 273.15),
    "N": ("N", 1.0, 1.0, 0.0), "kN": ("N", 1e3, 1.0, 0.0), "lbf": ("N", 4.4482216152605, 1.0, 0.0),
    "kg": ("kg", 1.0, 1.0, 0.0), "g": ("kg", 1.0, 1e3, 0.0),
    "Hz": ("Hz", 1.0, 1.0, 0.0),
}
_KIND = {"Pa": "a pressure", "m": "a length", "m^2": "an area", "m^3": "a volume", "s": "a time",
         "K": "a temperature", "N": "a force", "kg": "a mass", "Hz": "a frequency"}
_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-z][A-Za-z0-9^/ ]*?)\s*$")


def parse_quantity(text: str, unit: str, where: str) -> float:
    """A string ``"<number> <unit>"`` as an SI value in ``unit``; the unit must measure the same quantity.

    ``psig`` and ``barg`` are gauge pressures (101325 Pa added): absolute pressures only.

    >>> parse_quantity("20 mm^2", "m^2", "hole.area")
    2e-05
    >>> round(parse_quantity("100 psig", "Pa", "tank.pressure"))
    790801
    >>> parse_quantity("3 psi", "m", "line.length")
    Traceback (most recent call last):
    ...
    netsim.serialize.FileFormatError: line.length [m]: '3 psi' has unit psi (a pressure), not a length in m
    """
    m = _QUANTITY.match(text)
    if not m:
        raise FileFormatError(f"{where} [{unit}]: {text!r} is not a number, nor '<number> <unit>'")
    value, u = float(m.group(1)), m.group(2).strip()
    if u == unit:
        return value
    if u not in _UNITS:
        known = ", ".join(k for k, v in _UNITS.items() if v[0] == unit) or unit
        raise FileFormatError(f"{where} [{unit}]: unknown unit {u!r} in {text!r} (use {known})")
    si, f, div, off = _UNITS[u]
    if si != unit:
        raise FileFormatError(
            f"{where} [{unit}]: {text!r} has unit {u} ({_KIND.get(si, si)}), not {_KIND.get(unit, 'a value')} in {unit}")
    return value * f / div + off


# ----------------------------------------------------------- to / from dict
def _plain(value: Any, where: str, depth: int = 0) -> Any:
    """meta as plain data (dict, list, str, finite number, bool, None); tuples become lists."""
    if depth > MAX_DEPTH:
        raise FileFormatError(f"{where}: nested deeper than {MAX_DEPTH} levels")
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, float)):
        if isinstance(value, float) and not math.isfinite(value):
            raise FileFormatError(f"{where}: {value!r} is not a finite number")
        return value
    if hasattr(value, "item") and getattr(value, "ndim", 1) == 0:  # numpy scalar
        return _plain(value.item(), where, depth)
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise FileFormatError(f"{where}: keys must be strings, not {k!r}")
            out[k] = _plain(v, f"{where}.{k}", depth + 1)
        return out
    if isinstance(value, (list, tuple)):
        return [_plain(v, f"{where}[{i}]", depth + 1) for i, v in enumerate(value)]
    raise FileFormatError(f"{where}: {type(value).__name__} {value!r} cannot be written to a file "
                          f"(numbers, strings, booleans, None, lists and dicts only)")


def to_dict(net) -> dict:
    """The network as plain data (see the module docstring); :func:`from_dict` inverts it."""
    comps = []
    for c in net:
        entry: dict[str, Any] = {"name": c.name, "type": _type_name(c), "params": {}}
        given = c.params.model_fields_set
        for k, v in c.params.model_dump().items():
            if k not in given:  # defaults are the class's (see the module docstring)
                continue
            if isinstance(v, float) and not math.isfinite(v):
                raise FileFormatError(f"{type(c).__name__} {c.name!r}: parameter {k!r} = {v} is not finite")
            entry["params"][k] = _plain(v, f"{c.name}.{k}")
        if type(c).tags:
            entry["tags"] = sorted(type(c).tags)
        comps.append(entry)
    conns = [list(data["ends"]) for _, _, data in net.graph.edges(data=True)]
    out = {"netsim": FORMAT_VERSION, "name": net.name, "meta": _plain(net.meta, "meta"),
           "components": comps, "connections": conns}
    from .links import links_of

    links = [[s, t] for s, t in links_of(net)]
    if links:  # only then: files of networks without links stay as they were
        out["links"] = links
    return out


def _check_tree(obj: Any, where: str) -> None:
    """Bounded depth and size, finite numbers, string keys (iteratively: no recursion limit to hit)."""
    stack = [(obj, 0, where)]
    count = 0
    while stack:
        o, d, w = stack.pop()
        count += 1
        if count > MAX_ITEMS:
            raise FileFormatError(f"{where}: more than {MAX_ITEMS} items")
        if d > MAX_DEPTH:
            raise FileFormatError(f"{w}: nested deeper than {MAX_DEPTH} levels")
        if isinstance(o, dict):
            for k, v in o.items():
                if not isinstance(k, str):
                    raise FileFormatError(f"{w}: keys must be strings, not {k!r}")
                stack.append((v, d + 1, f"{w}.{k}"))
        elif isinstance(o, (list, tuple)):
            stack.extend((v, d + 1, f"{w}[{i}]") for i, v in enumerate(o))
        elif isinstance(o, float) and not math.isfinite(o):
            raise FileFormatError(f"{w}: {o!r} is not a finite number")
        elif not (o is None or isinstance(o, (bool, int, float, str))):
            raise FileFormatError(f"{w}: unexpected {type(o).__name__} value")


def _keys(d: Any, allowed: set, required: set, where: str) -> None:
    if not isinstance(d, dict):
        raise FileFormatError(f"{where}: expected a mapping, not {type(d).__name__}")
    unknown = set(d) - allowed
    if unknown:
        raise FileFormatError(f"{where}: unknown key(s) {sorted(unknown)} (allowed: {sorted(allowed)})")
    missing = required - set(d)
    if missing:
        raise FileFormatError(f"{where}: missing key(s) {sorted(missing)}")


def _param_value(cls, cname: str, key: str, value: Any, where: str):
    field = cls.Params.model_fields.get(key)
    if field is None:  # the component's own error lists the known parameters
        return value
    extra = field.json_schema_extra or {}
    unit = extra.get("unit", "-") if isinstance(extra, dict) else "-"
    if isinstance(value, (dict, list)):
        raise FileFormatError(f"{where}: component {cname!r} ({cls.__name__}) parameter {key!r} [{unit}] must be "
                              f"a number, a string or a boolean, not a {type(value).__name__}")
    if isinstance(value, str) and _QUANTITY.match(value):
        w = f"{where}: component {cname!r} ({cls.__name__}) parameter {key!r}"
        if unit == "-":
            import typing

            choices = [a for a in typing.get_args(field.annotation) if isinstance(a, str)]
            for a in typing.get_args(field.annotation):  # Optional[Literal[...]]
                choices += [c for c in typing.get_args(a) if isinstance(c, str)]
            if choices:
                raise FileFormatError(f"{w} takes one of {', '.join(repr(c) for c in choices)}, not {value!r}")
            raise FileFormatError(f"{w} is dimensionless: write a number, not {value!r}")
        return parse_quantity(value, unit, w)
    return value


def from_dict(d: dict, where: str = "network dict"):
    """Build and validate a network from :func:`to_dict`'s data.

    Raises :class:`FileFormatError` (a :class:`netsim.NetworkError`) or
    :class:`netsim.ParameterError` naming the component and parameter; nothing
    is half-built.
    """
    from .network import Network

    _check_tree(d, where)
    _keys(d, {"netsim", "name", "meta", "components", "connections", "links"}, {"components"}, where)
    version = d.get("netsim", FORMAT_VERSION)
    if version != FORMAT_VERSION:
        raise FileFormatError(f"{where}: format version {version!r} is not supported (this netsim reads {FORMAT_VERSION})")
    name = d.get("name", "network")
    if not isinstance(name, str):
        raise FileFormatError(f"{where}: name must be a string, not {name!r}")
    meta = d.get("meta") or {}
    if not isinstance(meta, dict):
        raise FileFormatError(f"{where}: meta must be a mapping, not {type(meta).__name__}")
    comps, conns = d.get("components"), d.get("connections") or []
    if not isinstance(comps, list) or not comps:
        raise FileFormatError(f"{where}: components must be a non-empty list")
    if len(comps) > MAX_COMPONENTS:
        raise FileFormatError(f"{where}: {len(comps)} components (at most {MAX_COMPONENTS})")
    if not isinstance(conns, list) or len(conns) > MAX_CONNECTIONS:
        raise FileFormatError(f"{where}: connections must be a list of at most {MAX_CONNECTIONS} pairs")
    links = d.get("links") or []
    if not isinstance(links, list) or len(links) > MAX_CONNECTIONS:
        raise FileFormatError(f"{where}: links must be a list of at most {MAX_CONNECTIONS} [source, target] pairs")
    reg = registered()
    net = Network(name, meta=meta)
    for i, e in enumerate(comps):
        w = f"{where}: components[{i}]"
        _keys(e, {"name", "type", "params", "tags"}, {"name", "type"}, w)
        cname, tname = e["name"], e["type"]
        if not isinstance(cname, str) or not isinstance(tname, str):
            raise FileFormatError(f"{w}: name and type must be strings")
        if tname not in reg:
            import difflib

            close = difflib.get_close_matches(tname, list(reg), n=3)
            raise FileFormatError(
                f"{where}: component {cname!r} has unknown type {tname!r}" +
                (f"; did you mean {', '.join(repr(c) for c in close)}?" if close else "") +
                (f" (known types: {', '.join(sorted(reg))}; others must be registered with netsim.serialize.register "
                 "or come from an installed package's 'netsim.components' entry point, netsim.registry)" if reg else
                 " (no component types are registered: no installed package declares a 'netsim.components' entry "
                 "point - install netsim with pip install -e . - and none was registered with "
                 "netsim.serialize.register)"))
        cls = reg[tname]
        params = e.get("params") or {}
        if not isinstance(params, dict):
            raise FileFormatError(f"{w} ({cname!r}): params must be a mapping, not {type(params).__name__}")
        params = {k: _param_value(cls, cname, k, v, where) for k, v in params.items()}
        if "tags" in e:
            tags = e["tags"]
            if not isinstance(tags, list) or set(tags) != set(cls.tags):
                raise FileFormatError(
                    f"{where}: component {cname!r}: tags {tags!r} differ from those of type {tname} "
                    f"({sorted(cls.tags)}); tags belong to the class: register a subclass carrying them")
        try:
            comp = cls(cname, **params)
        except TypeError as exc:  # an explicit __init__ signature: missing required argument
            raise ParameterError(f"{where}: component {cname!r} ({tname}): {exc}") from None
        except ParameterError as exc:
            raise ParameterError(f"{where}: {exc}") from None
        try:
            net.add(comp)
        except NetworkError as exc:  # a duplicate name
            raise type(exc)(f"{where}: {exc}") from None
    for i, pair in enumerate(conns):
        if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(p, str) for p in pair)):
            raise FileFormatError(f"{where}: connections[{i}] must be a pair of 'component.port' strings, not {pair!r}")
        try:
            net.connect(pair[0], pair[1])
        except NetworkError as exc:
            raise type(exc)(f"{where}: connections[{i}]: {exc}") from None
    for i, pair in enumerate(links):
        if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(p, str) for p in pair)):
            raise FileFormatError(f"{where}: links[{i}] must be a pair of 'component.name' strings "
                                  f"[source, target], not {pair!r}")
        try:
            net.link(pair[0], pair[1])
        except NetworkError as exc:
            raise type(exc)(f"{where}: links[{i}]: {exc}") from None
    try:
        net.validate()
    except NetworkError as exc:
        raise type(exc)(f"{where}: {exc}") from None
    return net


# -------------------------------------------------------------------- files
def _yaml_loader():
    import yaml

    class SafeNetsimLoader(yaml.SafeLoader):
        """SafeLoader with YAML 1.2 floats (``40e3``), no aliases and bounded nesting."""

        _depth = 0

        def compose_node(self, parent, index):
            if self.check_event(yaml.AliasEvent):
                ev = self.peek_event()
                raise FileFormatError(f"line {ev.start_mark.line + 1}: YAML aliases (*{ev.anchor}) are not "
                                      f"allowed in network files")
            self._depth += 1
            if self._depth > MAX_DEPTH:
                ev = self.peek_event()
                raise FileFormatError(f"line {ev.start_mark.line + 1}: nested deeper than {MAX_DEPTH} levels")
            try:
                return super().compose_node(parent, index)
            finally:
                self._depth -= 1

        def construct_mapping(self, node, deep=False):
            seen = set()
            for key_node, _ in node.value:
                key = key_node.value
                if key in seen:
                    raise FileFormatError(f"line {key_node.start_mark.line + 1}: duplicate key {key!r}")
                seen.add(key)
            return super().construct_mapping(node, deep=deep)

    SafeNetsimLoader.yaml_implicit_resolvers = {k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
    # YAML 1.2 core-schema numbers only: no 1.1 forms (0x10, 0o17 / 017, 1_0, 1:30 sexagesimal), which
    # stay strings and are then refused as "not a number" where a number is expected
    for first, resolvers in SafeNetsimLoader.yaml_implicit_resolvers.items():
        resolvers[:] = [(tag, rx) for tag, rx in resolvers
                        if tag not in ("tag:yaml.org,2002:int", "tag:yaml.org,2002:float")]
    SafeNetsimLoader.add_implicit_resolver(
        "tag:yaml.org,2002:int", re.compile(r"^[-+]?(?:0|[1-9][0-9]*)$"), list("-+0123456789"))
    SafeNetsimLoader.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"^(?:[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"),
        list("-+0123456789."))
    return SafeNetsimLoader


MAX_ITEMS = MAX_COMPONENTS * 100
"""Most items (mapping keys and values, list elements) a file may hold."""


def _yaml_item_guard(text: str, where: str) -> None:
    """Refuse a YAML text with more than :data:`MAX_ITEMS` items before it is
    composed: every item is separated from the next by a comma, a colon or a
    line break, so their count bounds the items from above at C speed; only
    a text above the limit by that bound is counted exactly, event by event
    (libyaml's parser when available), stopping at the limit."""
    bound = text.count(",") + text.count(":") + text.count("\n") + 1
    if bound <= MAX_ITEMS:
        return
    import yaml

    loader = getattr(yaml, "CSafeLoader", None) if getattr(yaml, "__with_libyaml__", False) else None
    count = 0
    for ev in yaml.parse(text, Loader=loader or yaml.SafeLoader):
        if isinstance(ev, (yaml.ScalarEvent, yaml.MappingStartEvent, yaml.SequenceStartEvent, yaml.AliasEvent)):
            count += 1
            if count > 2 * MAX_ITEMS:  # a mapping's keys are scalars too: 2 events an entry
                raise FileFormatError(f"{where}: more than {MAX_ITEMS} items (refused before parsing it "
                                      f"further, line {ev.start_mark.line + 1})")


def parse_text(text: str, fmt: str, where: str) -> Any:
    """Parse YAML (safely) or JSON text into plain data, with clear errors."""
    if len(text) > MAX_BYTES:
        raise FileFormatError(f"{where}: {len(text)} characters, larger than the {MAX_BYTES} accepted")
    try:
        if fmt == "json":
            def _no_constant(c):
                raise FileFormatError(f"{where}: {c} is not a finite number")
            def _pairs(pairs):
                seen = set()
                for k, _ in pairs:
                    if k in seen:
                        raise FileFormatError(f"{where}: duplicate key {k!r}")
                    seen.add(k)
                return dict(pairs)
            return json.loads(text, parse_constant=_no_constant, object_pairs_hook=_pairs)
        import yaml

        _yaml_item_guard(text, where)
        return yaml.load(text, Loader=_yaml_loader())  # noqa: S506 - a SafeLoader subclass
    except FileFormatError as exc:
        raise FileFormatError(f"{where}: {exc}" if not str(exc).startswith(where) else str(exc)) from None
    except RecursionError:
        raise FileFormatError(f"{where}: nested too deeply") from None
    except (ValueError, TypeError) as exc:  # json.JSONDecodeError is a ValueError
        raise FileFormatError(f"{where}: not valid {fmt.upper()}: {exc}") from None
    except Exception as exc:  # yaml.YAMLError and its subclasses (unknown tags such as !!python/object)
        import yaml

        if isinstance(exc, yaml.YAMLError):
            raise FileFormatError(f"{where}: not a safe, valid YAML network file: {exc}") from None
        raise


def _fmt(path: Path, fmt: str | None) -> str:
    if fmt is not None:
        if fmt not in ("yaml", "json"):
            raise NetworkError(f"format must be 'yaml' or 'json', not {fmt!r}")
        return fmt
    suffix = path.suffix.lower()
    if suffix in (".yaml", ".yml"):
        return "yaml"
    if suffix == ".json":
        return "json"
    raise NetworkError(f"{path}: unknown file type {suffix!r}; use .yaml, .yml or .json (or format=)")


def read_data(path, fmt: str | None = None) -> Any:
    """A YAML or JSON file as plain data (size-checked, safely parsed)."""
    path = Path(path)
    f = _fmt(path, fmt)
    if not path.exists():
        raise NetworkError(f"{path}: no such file")
    if not path.is_file():
        raise NetworkError(f"{path}: not a regular file (a directory, a device or a pipe)")
    size = path.stat().st_size
    if size > MAX_BYTES:
        raise FileFormatError(f"{path}: {size} bytes, larger than the {MAX_BYTES} accepted")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise FileFormatError(f"{path}: not UTF-8 text ({exc})") from None
    return parse_text(text, f, str(path))


def dumps(net, fmt: str = "yaml") -> str:
    """The network as YAML or JSON text."""
    d = to_dict(net)
    if fmt == "json":
        return json.dumps(d, indent=1, allow_nan=False) + "\n"
    if fmt != "yaml":
        raise NetworkError(f"format must be 'yaml' or 'json', not {fmt!r}")
    import yaml

    return yaml.safe_dump(d, sort_keys=False, default_flow_style=None, width=120)


def loads(text: str, fmt: str = "yaml", where: str = "<string>"):
    """A network from YAML or JSON text."""
    return from_dict(parse_text(text, fmt, where), where)


def save(net, path, format: str | None = None) -> Path:
    """Write the network to ``path`` (YAML for .yaml/.yml, JSON for .json); returns the path."""
    path = Path(path)
    text = dumps(net, _fmt(path, format))
    path.write_text(text, encoding="utf-8")
    return path


def load(path, format: str | None = None):
    """Read a network file written by :func:`save` (or by hand); see the module docstring."""
    path = Path(path)
    data = read_data(path, format)
    if not isinstance(data, dict):
        raise FileFormatError(f"{path}: expected a mapping at the top level, not {type(data).__name__}")
    return from_dict(data, str(path))
