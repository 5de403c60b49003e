"""The component API: ports, states, inputs, variables, parameters and kernels.

A component *declares* what it has; it holds no simulation values. The
assembly (:mod:`netsim.assembly`) copies the parameters of all components of
one kernel type into arrays and calls the type's kernels once per right-hand
side evaluation with those arrays, so the cost of a call grows with the number
of component *types*, not of components.

Port kinds follow Modelica's fluid convention:

- a ``volume`` port belongs to a component that owns a pressure node (a
  volume or a boundary of fixed state). It may take any number of connections.
- a ``flow`` port belongs to a flow element. It connects to exactly one volume
  port, reads that node's pressure and temperature and returns the mass flow
  (and enthalpy flow) *into the component* through the port.

Kernels (class methods, all arguments are arrays over the group's instances,
with an optional leading time axis):

``node_state(g, x, u) -> (P, T)``
    volume ports only: dicts port name -> pressure [Pa], temperature [K].
``port_flows(g, x, u, P, T) -> (m, H)``
    flow ports only: dicts port name -> mass flow [kg/s] and enthalpy flow [W]
    into the component; ``P``, ``T`` hold every port's node state.
``derivatives(g, x, u, P, T, m, H) -> dict state -> dx/dt``
    ``m``/``H`` hold, for volume ports, the net inflow into the node from the
    flow elements connected to it, and for flow ports the values returned by
    ``port_flows``.
``outputs(g, x, u, P, T, m, H) -> dict variable -> value``
    algebraic output variables, evaluated on the stored results only.

``g`` is the :class:`Group`: ``g.p.<name>`` parameter arrays (numeric fields),
``g.opt.<name>`` options shared by the group (non-numeric fields, part of the
kernel key), ``g.n`` the number of instances.
"""

from __future__ import annotations

import functools
import threading
import inspect
import warnings
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import pydantic

from .errors import ParameterError, PlausibilityWarning

__all__ = [
    "PortSpec",
    "StateSpec",
    "InputSpec",
    "VariableSpec",
    "Port",
    "Component",
    "Parameters",
    "Group",
]


@dataclass(frozen=True)
class PortSpec:
    """Declaration of a port: ``kind`` is ``"volume"`` or ``"flow"``.

    ``domain`` labels the physics carried by the port (``"pneumatic"`` by
    default); ports join only within one domain. The engine does not
    interpret it: in every domain a volume port owns a node with two node
    quantities (the ``P`` and ``T`` of the kernels) and a flow port returns
    two through quantities (``m`` and ``H``) that are summed into the node.
    The conventions of the domains in use are in docs/architecture.md
    ("Port domains"); for ``"pneumatic"``: pressure [Pa], temperature [K],
    mass flow [kg/s], enthalpy flow [W].
    """

    name: str
    kind: str
    doc: str = ""
    domain: str = "pneumatic"

    def __post_init__(self):
        if self.kind not in ("volume", "flow"):
            raise ValueError(f"port kind must be 'volume' or 'flow', not {self.kind!r}")
        if not isinstance(self.domain, str) or not self.domain:
            raise ValueError(f"port domain must be a non-empty string, not {self.domain!r}")


@dataclass(frozen=True)
class StateSpec:
    """A continuous state: name, SI unit, doc and nominal magnitude ``scale``
    (absolute tolerance of the state = ``atol * scale``)."""

    name: str
    unit: str
    doc: str = ""
    scale: float = 1.0


@dataclass(frozen=True)
class InputSpec:
    """An input: default value, unit, doc, optional closed ``bounds`` and an
    optional finite set of allowed ``values`` (a discrete command)."""

    name: str
    unit: str
    doc: str = ""
    default: float = 0.0
    bounds: tuple[float, float] | None = None
    values: tuple[float, ...] | None = None


@dataclass(frozen=True)
class VariableSpec:
    """An output variable computed by the ``outputs`` kernel."""

    name: str
    unit: str
    doc: str = ""


class Parameters(pydantic.BaseModel):
    """Base of component parameter models: unknown keywords are errors,
    assignments are validated, values are immutable after construction, and
    float values must be finite (pydantic's default lets +inf through a
    ``gt``/``ge`` bound, e.g. ``area=inf`` or ``.inf`` in a network file)."""

    model_config = pydantic.ConfigDict(extra="forbid", frozen=True, validate_default=True, allow_inf_nan=False)


@dataclass(frozen=True)
class Port:
    """A port of a component instance; ``str(port)`` is ``"component.port"``."""

    component: "Component"
    name: str

    @property
    def spec(self) -> PortSpec:
        return self.component.port_spec(self.name)

    @property
    def kind(self) -> str:
        return self.spec.kind

    @property
    def path(self) -> str:
        return f"{self.component.name}.{self.name}"

    def __str__(self) -> str:
        return self.path

    def __repr__(self) -> str:
        return f"<Port {self.path} ({self.kind})>"


#: Absolute pressures [Pa] below this are warned about (PlausibilityWarning): the
#: atmosphere at 5000 m altitude is 54 kPa, and nothing in an air brake is a vacuum.
P_PLAUSIBLE_MIN = 30e3


def _is_absolute(key: str, f) -> bool:
    """An absolute pressure parameter: ``pressure``/``p_atm``, or documented as absolute."""
    doc = (f.description or "").lower()
    return key in ("pressure", "p_atm") or "absolute" in doc


def _pressure_hints(v: float) -> str:
    from .units import psig

    hints = []
    if v * 1e3 >= P_PLAUSIBLE_MIN:
        hints.append(f"{v:g} kPa = {v * 1e3:.6g} Pa")
    if v * 1e5 >= P_PLAUSIBLE_MIN and v <= 20.0:
        hints.append(f"{v:g} bar = {v * 1e5:.6g} Pa")
    if v <= 200.0:
        hints.append(f"{v:g} psig = netsim.units.psig({v:g}) = {psig(v):.6g} Pa")
    return " or ".join(hints) or "a value in Pa"


def _user_stacklevel() -> int:
    """The stack level of the first frame outside netsim and components (the user's line)."""
    import os
    import sys

    pkgs = tuple(os.path.dirname(os.path.dirname(os.path.abspath(__file__))) + os.sep + d + os.sep
                 for d in ("netsim", "components"))
    level, f = 1, sys._getframe(1)
    while f is not None and os.path.abspath(f.f_code.co_filename).startswith(pkgs):
        f, level = f.f_back, level + 1
    return level


def _binding_message(cls, sig, args, kwargs, exc) -> str:
    """The component, its missing and unknown parameters with close matches."""
    import difflib

    name = args[0] if args else kwargs.get("name", "?")
    declared = [p for p in sig.parameters.values() if p.name not in ("self", "name")
                and p.kind not in (p.VAR_KEYWORD, p.VAR_POSITIONAL)]
    known = list(dict.fromkeys([p.name for p in declared] + list(getattr(cls, "Params").model_fields)))
    given = set(kwargs) | {p.name for p, _ in zip([q for q in sig.parameters.values()
                                                    if q.name != "self"], args)}
    missing = [p.name for p in declared if p.default is p.empty and p.name not in given]
    unknown = [k for k in kwargs if k not in known and k != "name"]
    parts = []
    for k in unknown:
        close = difflib.get_close_matches(k, known, n=3)
        parts.append(f"unknown parameter {k!r}" + (f" (did you mean {', '.join(map(repr, close))}?)" if close else ""))
    for m in missing:
        close = difflib.get_close_matches(m, unknown, n=1)
        parts.append(f"missing required parameter {m!r}" + (f" (given as {close[0]!r}?)" if close else ""))
    if not parts:  # too many positional arguments and the like
        parts.append(str(exc).split(": ", 1)[-1] if ": " in str(exc) else str(exc))
    return (f"{cls.__name__} {name!r}: " + "; ".join(parts) + f" (parameters: {', '.join(known)})")


def _check_name(name: Any, what: str) -> str:
    if not isinstance(name, str) or not name or not name.replace("_", "a").isalnum() or name[0].isdigit():
        raise ParameterError(
            f"{what} name {name!r} is invalid: use letters, digits and '_', not starting with a digit"
        )
    return name


class Component:
    """Base class of every network component.

    Subclasses set the class attributes ``Params`` (a :class:`Parameters`
    model), ``ports``, ``states``, ``inputs`` and ``variables``, and implement
    the kernels listed in the module docstring. Instances are created with a
    name and keyword parameters, validated by ``Params``.
    """

    Params: ClassVar[type[Parameters]] = Parameters
    ports: ClassVar[tuple[PortSpec, ...]] = ()
    states: ClassVar[tuple[StateSpec, ...]] = ()
    inputs: ClassVar[tuple[InputSpec, ...]] = ()
    variables: ClassVar[tuple[VariableSpec, ...]] = ()
    #: Roles that tools look for (``Network.find(tag=...)``), e.g. ``"brake_chamber"``.
    tags: ClassVar[frozenset[str]] = frozenset()
    #: Linearization branches the kernels implement (``{label: what is frozen}``):
    #: with ``network.linearize(..., branch=label)`` every group's ``g.branch``
    #: is ``label`` and the kernels replace their non-smooth terms (seats, dead
    #: bands, stick friction) by the smooth continuation of that branch.
    branches: ClassVar[dict[str, str]] = {}

    def __init__(self, name: str, **params: Any):
        self.name = _check_name(name, type(self).__name__)
        params = self._typed(params)
        try:
            self.params = self.Params(**params)
        except pydantic.ValidationError as exc:
            raise ParameterError(self._format_validation(exc)) from None
        self._check_physical()
        self._check_plausible()
        self.check()

    def __init_subclass__(cls, **kw):
        """A subclass's own ``__init__`` (explicit required parameters, as the
        modulators have) gets its arguments checked first, so a missing or
        mistyped parameter is a :class:`ParameterError` naming the component,
        the parameter and the close matches, not a ``TypeError`` of an
        internal base class."""
        super().__init_subclass__(**kw)
        init = cls.__dict__.get("__init__")
        if init is None or getattr(init, "_netsim_checked", False):
            return
        sig = inspect.signature(init)

        @functools.wraps(init)
        def checked(self, *args, **kwargs):
            try:
                sig.bind(self, *args, **kwargs)
            except TypeError as exc:
                raise ParameterError(_binding_message(type(self), sig, args, kwargs, exc)) from None
            return init(self, *args, **kwargs)

        checked._netsim_checked = True
        cls.__init__ = checked

    def _check_plausible(self) -> None:
        """Warn about absolute pressures no air brake network holds (below
        :data:`P_PLAUSIBLE_MIN`): a value in kPa, bar or psig typed for Pa."""
        fields = self.Params.model_fields
        for key, f in fields.items():
            if _unit_of(f) != " [Pa]" or not _is_absolute(key, f):
                continue
            v = getattr(self.params, key, None)
            if isinstance(v, (int, float)) and 0.0 < v < P_PLAUSIBLE_MIN:
                warnings.warn(PlausibilityWarning(
                    f"{type(self).__name__} {self.name!r}: {key} = {v:g} Pa absolute is below any pressure "
                    f"an air brake network holds (the atmosphere is 101325 Pa; netsim takes absolute "
                    f"pressures in Pa); did you mean {_pressure_hints(v)}?"), stacklevel=_user_stacklevel())

    def _typed(self, params: dict) -> dict:
        """Parameters as the model takes them: a quantity string of a
        dimensioned number (``"20 L"``, ``"8 bar"``) converted to SI as in
        network files (:func:`netsim.serialize.parse_quantity`); a boolean for
        a number refused (pydantic would read ``True`` as 1)."""
        import typing

        fields = self.Params.model_fields
        out = dict(params)
        for k, v in params.items():
            f = fields.get(k)
            if f is None:
                continue
            types = typing.get_args(f.annotation) or (f.annotation,)
            numeric = float in types and bool not in types
            unit = (f.json_schema_extra or {}).get("unit", "-") if isinstance(f.json_schema_extra, dict) else "-"
            if isinstance(v, (bool, np.bool_)) and numeric:
                self.fail(f"parameter {k!r} [{unit}] takes a number, not the boolean {v!r}")
            if isinstance(v, str) and numeric and unit != "-":
                from .serialize import FileFormatError, _QUANTITY, parse_quantity

                if _QUANTITY.match(v):
                    try:
                        out[k] = parse_quantity(v, unit, f"parameter {k!r}")
                    except FileFormatError as exc:
                        self.fail(str(exc))
        return out

    def _check_physical(self) -> None:
        """Numbers no air brake system has: an absolute pressure (or a
        pressure difference) above ``P_MAX``, a temperature outside
        [``T_MIN``, ``T_MAX``] (:mod:`netsim.limits`)."""
        from .limits import P_MAX, T_MAX, T_MIN

        for k, f in self.Params.model_fields.items():
            unit = (f.json_schema_extra or {}).get("unit") if isinstance(f.json_schema_extra, dict) else None
            v = getattr(self.params, k)
            if not isinstance(v, (int, float)) or isinstance(v, bool):
                continue
            if unit == "Pa" and abs(v) > P_MAX:
                self.fail(f"parameter {k!r} = {v!r} [Pa] is beyond any air brake system (|p| <= {P_MAX:g} Pa)")
            if unit == "K" and not T_MIN <= v <= T_MAX:
                self.fail(f"parameter {k!r} = {v!r} [K] is not a gas temperature of an air brake system "
                          f"({T_MIN:g} K to {T_MAX:g} K)")

    # ----------------------------------------------------------- declarations
    def _format_validation(self, exc: pydantic.ValidationError) -> str:
        lines = []
        fields = self.Params.model_fields
        for err in exc.errors():
            loc = ".".join(str(p) for p in err["loc"]) or "?"
            if err["type"] == "extra_forbidden":
                import difflib

                known = ", ".join(fields)
                close = difflib.get_close_matches(loc, list(fields), n=3)
                hint = f"did you mean {', '.join(map(repr, close))}? " if close else ""
                lines.append(f"unknown parameter {loc!r} ({hint}known: {known})")
            elif err["type"] == "missing":
                lines.append(f"missing required parameter {loc!r}")
            else:
                unit = _unit_of(fields.get(loc))
                lines.append(f"parameter {loc!r} = {err.get('input')!r}{unit}: {err['msg']}")
        return f"{type(self).__name__} {self.name!r}: " + "; ".join(lines)

    def check(self) -> None:
        """Cross-parameter checks; raise :class:`ParameterError` via :meth:`fail`."""

    def fail(self, message: str):
        """Raise a :class:`ParameterError` naming this component."""
        raise ParameterError(f"{type(self).__name__} {self.name!r}: {message}")

    def state_specs(self) -> tuple[StateSpec, ...]:
        """The states of this instance (may depend on options such as ``thermal``)."""
        return self.states

    def variable_specs(self) -> tuple[VariableSpec, ...]:
        return self.variables

    def kernel_key(self) -> tuple:
        """Instances with equal keys share one kernel call; it must include every
        option that changes the states or the equations."""
        opts = tuple(sorted(self.options().items()))
        return (type(self), opts, tuple(s.name for s in self.state_specs()),
                tuple((p.name, p.kind) for p in self.port_specs()))

    def options(self) -> dict[str, Any]:
        """Non-numeric parameters (strings, booleans): equal across a group."""
        return {
            k: v
            for k, v in self.params.model_dump().items()
            if not isinstance(v, (int, float)) or isinstance(v, bool)
        }

    def numeric_params(self) -> dict[str, float]:
        return {
            k: float(v)
            for k, v in self.params.model_dump().items()
            if isinstance(v, (int, float)) and not isinstance(v, bool)
        }

    # ---------------------------------------------------- Jacobian structure
    def internal_sparsity(self):
        """Which own states each own state's derivative depends on: a boolean
        ``(n_states, n_states)`` array in ``state_specs()`` order, or None (dense)."""
        return None

    def port_states(self, port: str):
        """Indices (in ``state_specs()`` order) of the states that touch ``port``,
        or None for all (see :meth:`netsim.assembly.Assembly._sparsity`)."""
        return None

    def feedthrough(self, port: str) -> tuple[str, ...]:
        """For a flow port: the other ports whose node states its flow depends on
        directly (default: all other ports, as for an orifice)."""
        return tuple(p.name for p in self.port_specs() if p.name != port)

    def input_default(self, name: str) -> float:
        """Value of input ``name`` when no signal is given (the spec's default;
        components override this to default to a parameter, e.g. a supply's
        ``pressure``)."""
        for s in self.inputs:
            if s.name == name:
                return s.default
        raise KeyError(name)

    def initial_state(self) -> dict[str, float]:
        """Initial values of the states, by name."""
        return {}

    def mass_volume(self, name: str, states: dict) -> tuple[str, str, float, float, float] | None:
        """Where the pressure ``name`` (``"p"``, ``"p_delivery"``, ``"p3"``) of a
        volume whose state is its mass comes from (:func:`netsim.gas.mass_is_state`):
        ``(mass state name, thermal mode, volume [m^3] at the component's states
        ``states`` (by name), reference pressure [Pa], reference temperature
        [K])`` of :func:`netsim.gas.pressure_of_mass`; None if ``name`` is no
        such pressure. A component with such volumes defines this one method;
        :meth:`mass_for_pressure` and :meth:`pressure_of_mass_state` follow."""
        return None

    def mass_for_pressure(self, name: str, pressure: float, states: dict) -> tuple[str, float] | None:
        """For a volume whose state is its mass but whose pressure ``name`` is
        what the user set (an initial override ``{"tank.p": ...}``): ``(mass
        state name, mass [kg])`` that gives it the absolute pressure
        ``pressure`` [Pa] at the component's other states ``states`` (by name);
        None if ``name`` is no such pressure (:meth:`mass_volume`)."""
        hit = self.mass_volume(name, states)
        if hit is None:
            return None
        from .gas import mass_of_pressure

        mname, mode, V, p0, T0 = hit
        return mname, float(mass_of_pressure(mode, pressure, V, p0, T0))

    def pressure_of_mass_state(self, name: str, states: dict) -> float | None:
        """The inverse of :meth:`mass_for_pressure`: the absolute pressure [Pa]
        ``name`` of a volume whose state is its mass, at the component's states
        ``states`` (by name); None if ``name`` is no such pressure."""
        hit = self.mass_volume(name, states)
        if hit is None:
            return None
        from .gas import pressure_of_mass

        mname, mode, V, p0, T0 = hit
        return float(pressure_of_mass(mode, states[mname], V, p0, T0))

    def port_specs(self) -> tuple[PortSpec, ...]:
        """The ports of this instance (may depend on options, e.g. a line's end kinds)."""
        return self.ports

    def port_spec(self, name: str) -> PortSpec:
        for p in self.port_specs():
            if p.name == name:
                return p
        known = ", ".join(p.name for p in self.port_specs()) or "none"
        from .errors import NetworkError

        raise NetworkError(f"{type(self).__name__} {self.name!r} has no port {name!r} (ports: {known})")

    def get_port(self, name: str) -> Port:
        self.port_spec(name)
        return Port(self, name)

    def __getattr__(self, item: str) -> Port:
        # ports are attributes: tank.port, hole.a
        if item.startswith("_") or item in ("params", "name"):
            raise AttributeError(item)
        if "params" in self.__dict__:
            for p in self.port_specs():
                if p.name == item:
                    return Port(self, item)
        raise AttributeError(f"{type(self).__name__} {self.__dict__.get('name')!r} has no attribute or port {item!r}")

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.params.model_dump().items())
        return f"{type(self).__name__}({self.name!r}, {args})"

    def __eq__(self, other) -> bool:
        return type(self) is type(other) and self.name == other.name and self.params == other.params

    def __hash__(self) -> int:
        return hash((type(self), self.name))

    # ---------------------------------------------------------------- kernels
    @classmethod
    def prepare(cls, g: "Group") -> None:
        """Assembly-time hook: add derived parameter arrays to ``g.p``."""

    @classmethod
    def node_state(cls, g, x, u):
        return {}, {}

    @classmethod
    def port_flows(cls, g, x, u, P, T):
        return {}, {}

    @classmethod
    def derivatives(cls, g, x, u, P, T, m, H):
        return {}

    @classmethod
    def outputs(cls, g, x, u, P, T, m, H):
        return {}


def _unit_of(field_info) -> str:
    if field_info is None or not field_info.json_schema_extra:
        return ""
    unit = field_info.json_schema_extra.get("unit")  # type: ignore[union-attr]
    return f" [{unit}]" if unit else ""


def param(default: Any = ..., *, unit: str, doc: str, **bounds: Any):
    """A pydantic field with a unit and a doc string: ``param(0.8, unit="-", doc="...", gt=0, le=1)``."""
    return pydantic.Field(default, description=doc, json_schema_extra={"unit": unit}, **bounds)


class _Namespace:
    """Attribute access to a dict of arrays: ``g.p.area``."""

    def __init__(self, data: dict[str, Any]):
        self.__dict__.update(data)

    def __setitem__(self, key, value):
        self.__dict__[key] = value

    def __getitem__(self, key):
        return self.__dict__[key]

    def keys(self):
        return self.__dict__.keys()


@dataclass
class Group:
    """All instances of one kernel type in an assembled network."""

    cls: type
    key: tuple
    components: list
    state_names: tuple[str, ...]
    offset: int = 0
    p: _Namespace = field(default=None)  # type: ignore[assignment]
    opt: _Namespace = field(default=None)  # type: ignore[assignment]
    # filled by the assembly
    port_nodes: dict[str, np.ndarray] = field(default_factory=dict)
    input_index: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self):
        comps = self.components
        self.port_specs = comps[0].port_specs()
        names = list(comps[0].numeric_params())
        self.p = _Namespace({k: np.array([c.numeric_params()[k] for c in comps]) for k in names})
        self.opt = _Namespace(dict(comps[0].options()))
        self._tls = threading.local()  # per thread: the linearization branch in force
        self.cls.prepare(self)

    @property
    def branch(self) -> str | None:
        """The linearization branch in force in this thread (None: the full
        non-smooth model); set by :meth:`netsim.assembly.Assembly.branch`.
        Thread-local: other threads evaluating the same assembly keep theirs."""
        return getattr(self._tls, "branch", None)

    @branch.setter
    def branch(self, label: str | None) -> None:
        self._tls.branch = label

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k != "_tls"}

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._tls = threading.local()

    @property
    def n(self) -> int:
        return len(self.components)

    @property
    def size(self) -> int:
        return self.n * len(self.state_names)

    def unpack(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """Views of the group's states in the flat vector ``x`` (state-major)."""
        n, o = self.n, self.offset
        return {s: x[..., o + k * n : o + (k + 1) * n] for k, s in enumerate(self.state_names)}
