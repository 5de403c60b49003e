"""Sampled (discrete-time) controllers in the loop.

``net.simulate(..., controllers=[...])`` runs controllers that, every
``period`` seconds, read named signals of the network and set some of its
inputs, held constant until their next sample (zero-order hold), like an ECU
with a fixed task rate (an ABS ECU's 1 ms loop, for example).

The protocol
------------
A controller is any object with

``period`` : float
    Sample period [s] (> 0). Samples are at ``t_start + offset + k period``.
``reads`` : sequence of str
    Signals it reads: states (``"chamber.p"``), output variables
    (``"wheel_fl.slip"``) or inputs (``"mod_fl.hold"``) of the network.
``sets`` : sequence of str
    Inputs it drives (``"mod_fl.hold"``). An input is driven by at most one
    controller and cannot also be given in ``inputs=`` or be linked.
``step(t, values) -> dict or None``
    Called at each sample with the time [s] and ``{name: value}`` for its
    ``reads``, in SI units; returns ``{input: value}`` for the inputs it sets
    now (any subset of ``sets``; the others keep their value), or None.

and optionally ``offset`` [s] (first sample; default 0), ``name`` (for
messages and the log; default the class name) and ``reset()`` (called at the
start of every run, so one controller object can be reused). A plain
function ``f(t, values)`` becomes a controller with :func:`sampled`. Raising
:class:`StopSimulation` from ``step`` ends the run at that sample (for
example when the vehicle has stopped: :class:`StopWhen`).

Before the first sample every driven input has its default value (the
component's ``input_default``); a controller sampling at ``t_start`` sets it
before the integration starts. Returned values are checked like every input
(discrete levels, bounds, finiteness) and a bad one raises
:class:`~netsim.InputError` naming the controller, the input and the time.

Restarts
--------
The integrator restarts only where something changes discontinuously: at
the breakpoints of the ``inputs=`` signals and at those samples where a
controller changed the value of an input. At the other samples it is only
asked for the state at the sample time (CVODE interpolates inside its
current step, which the sample does not end), so a 1 ms controller that
holds its commands costs no restarts and no extra steps. Where an input
changes, the state at the sample is that of the integration with the old
input up to the sample, and the new input holds from the sample on
(right-continuous, as a signal breakpoint).

Result
------
``res.commands`` holds, for every driven input, the times [s] and values of
its command history (the value at ``t_start`` first, then every change):
``times, values = res.commands["mod_fl.hold"]``; the input's column
``res["mod_fl.hold"]`` is the held value on the output grid. ``res.stats``
adds ``samples`` (controller calls), ``restarts`` (integrator restarts due
to changed commands), ``segments`` (all integrator starts) and
``stopped_at`` (the time a controller stopped the run, or None).

Examples
--------
A bang-bang pressure controller on a tank filled through an orifice:

>>> import netsim
>>> from components import Supply, Orifice, Reservoir
>>> net = netsim.Network("fill")
>>> _ = net.add(Supply("s", pressure=800e3)); _ = net.add(Orifice("o", area=3e-6))
>>> _ = net.add(Reservoir("tank", volume=1e-3, pressure=101325.0, thermal="isothermal"))
>>> net.connect("s.port", "o.a"); net.connect("o.b", "tank.port")
>>> @sampled(period=1e-3, reads=["tank.p"], sets=["o.opening"])
... def bang_bang(t, v):
...     return {"o.opening": 1.0 if v["tank.p"] < 300e3 else 0.0}
>>> res = net.simulate(t_end=1.0, output_step=1e-2, controllers=[bang_bang])
>>> bool(300e3 <= res.final("tank.p") < 310e3), res.stats["restarts"]
(True, 1)
"""

from __future__ import annotations

import math
import time as _time
from typing import Callable, Iterable

import numpy as np

from .errors import InputError, NetsimError, SolverError

__all__ = ["StopSimulation", "Controller", "sampled", "StopWhen", "simulate"]


class StopSimulation(Exception):
    """Raised by a controller's ``step`` to end the run at the current sample."""


class Controller:
    """Optional base class of sampled controllers (see the module docstring).

    Subclasses set ``period``, ``reads``, ``sets`` (attributes or properties)
    and implement :meth:`step`.
    """

    period: float = 1e-3
    reads: tuple[str, ...] = ()
    sets: tuple[str, ...] = ()
    offset: float = 0.0

    @property
    def name(self) -> str:
        return type(self).__name__

    def reset(self) -> None:
        """Called at the start of every run."""

    def step(self, t: float, values: dict[str, float]) -> dict[str, float] | None:
        raise NotImplementedError


class _FunctionController(Controller):
    def __init__(self, fn, period, reads, sets, offset, name):
        self.fn, self.period, self.reads, self.sets, self.offset = fn, period, tuple(reads), tuple(sets), offset
        self._name = name or getattr(fn, "__name__", "controller")

    @property
    def name(self):
        return self._name

    def step(self, t, values):
        return self.fn(t, values)

    def __call__(self, t, values):
        return self.fn(t, values)


def sampled(period: float, reads: Iterable[str] = (), sets: Iterable[str] = (), offset: float = 0.0,
            name: str | None = None) -> Callable[[Callable], Controller]:
    """Decorator making a function ``f(t, values) -> dict | None`` a controller.

    Parameters
    ----------
    period : float
        Sample period [s].
    reads, sets : iterable of str
        Signals read and inputs driven (see the module docstring).
    offset : float
        Time of the first sample after ``t_start`` [s].
    name : str, optional
        Name in messages (default: the function's name).

    Examples
    --------
    >>> @sampled(1e-3, reads=["tank.p"], sets=["valve.opening"])
    ... def keep(t, v):
    ...     return None
    >>> keep.period, keep.sets, keep.name
    (0.001, ('valve.opening',), 'keep')
    """

    def wrap(fn):
        return _FunctionController(fn, period, reads, sets, offset, name)

    return wrap


class StopWhen(Controller):
    """Stop the run when a signal falls below (or rises above) a level.

    Parameters
    ----------
    signal : str
        The signal watched, e.g. ``"vehicle.v"``.
    below, above : float, optional
        Stop at the first sample where ``value < below`` (or ``> above``).
    period : float
        Sample period [s].
    after : float
        Ignore samples before this time [s].

    Examples
    --------
    >>> c = StopWhen("vehicle.v", below=0.1)
    >>> c.step(0.5, {"vehicle.v": 3.0}) is None
    True
    >>> c.step(0.6, {"vehicle.v": 0.05})
    Traceback (most recent call last):
    ...
    netsim.controllers.StopSimulation: vehicle.v = 0.05 < 0.1 at t = 0.6 s
    """

    def __init__(self, signal: str, below: float | None = None, above: float | None = None,
                 period: float = 1e-3, after: float = 0.0):
        if (below is None) == (above is None):
            raise InputError("StopWhen: give exactly one of below= or above=")
        self.signal, self.below, self.above, self.after = signal, below, above, float(after)
        self.period, self.reads, self.sets = float(period), (signal,), ()

    def step(self, t, values):
        v = values[self.signal]
        if t >= self.after:
            if self.below is not None and v < self.below:
                raise StopSimulation(f"{self.signal} = {v:g} < {self.below:g} at t = {t:g} s")
            if self.above is not None and v > self.above:
                raise StopSimulation(f"{self.signal} = {v:g} > {self.above:g} at t = {t:g} s")
        return None


# --------------------------------------------------------------------------- internals
def _cname(c) -> str:
    n = getattr(c, "name", None)
    if isinstance(n, str) and n:
        return n
    return getattr(c, "__name__", type(c).__name__)


class _Bound:
    """A controller resolved against an assembly."""

    def __init__(self, asm, c, taken, sigs):
        from .links import links_of

        self.c = c
        self.name = _cname(c)
        who = f"controller {self.name!r}"
        fn = getattr(c, "step", None)
        if not callable(fn):
            if callable(c):
                fn = c
            else:
                raise InputError(f"{who}: a controller needs a step(t, values) method (or is a function)")
        self.fn = fn
        try:
            self.period = float(getattr(c, "period"))
        except (AttributeError, TypeError, ValueError):
            raise InputError(f"{who}: needs a numeric 'period' [s] (use netsim.controllers.sampled "
                             f"for a function)") from None
        if not (math.isfinite(self.period) and self.period > 0):
            raise InputError(f"{who}: period must be a finite positive number of seconds, not {self.period!r}")
        self.offset = float(getattr(c, "offset", 0.0) or 0.0)
        if not (math.isfinite(self.offset) and self.offset >= 0):
            raise InputError(f"{who}: offset must be a finite non-negative number, not {self.offset!r}")
        reads = getattr(c, "reads", ())
        sets = getattr(c, "sets", ())
        if isinstance(reads, str) or isinstance(sets, str):
            raise InputError(f"{who}: reads and sets are sequences of names, not a single string")
        self.reads, self.sets = tuple(reads), tuple(sets)
        from .network import _suggest

        readable = set(asm.state_index) | set(asm.variable_names) | set(asm.input_index)
        for r in self.reads:
            if r not in readable:
                raise InputError(f"{who}: reads {r!r}, which is not a state, variable or input of network "
                                 f"{asm.network.name!r}" + _suggest(str(r), readable))
        linked = {t for _, t in links_of(asm.network)}
        for s in self.sets:
            if s not in asm.input_index:
                raise InputError(f"{who}: sets {s!r}, which is not an input of network {asm.network.name!r}"
                                 + _suggest(str(s), asm.input_names))
            if s in sigs:
                raise InputError(f"{who}: sets {s!r}, which is also given in inputs=")
            if s in linked:
                raise InputError(f"{who}: sets {s!r}, which is a linked input (net.link)")
            if s in taken:
                raise InputError(f"{who}: sets {s!r}, which controller {taken[s]!r} already sets")
            taken[s] = self.name
        self.read_state = [(r, asm.state_index[r]) for r in self.reads if r in asm.state_index]
        self.read_input = [(r, asm.input_index[r]) for r in self.reads
                           if r in asm.input_index and r not in asm.state_index]
        self.read_var = [r for r in self.reads if r not in asm.state_index and r not in asm.input_index]
        self.set_idx = {s: asm.input_index[s] for s in self.sets}

    def check(self, asm, out, t):
        who = f"controller {self.name!r}"
        if out is None:
            return {}
        if not isinstance(out, dict):
            raise InputError(f"{who}: step() must return a dict {{input: value}} or None, not "
                             f"{type(out).__name__} (t = {t:.6g} s)")
        res = {}
        for k, v in out.items():
            if k not in self.set_idx:
                raise InputError(f"{who}: returned {k!r} at t = {t:.6g} s, which is not in its sets "
                                 f"({', '.join(self.sets) or 'none'})")
            try:
                v = float(v)
            except (TypeError, ValueError):
                raise InputError(f"{who}: value {v!r} for {k!r} at t = {t:.6g} s is not a number") from None
            i = self.set_idx[k]
            spec = asm.input_specs[i]
            if not math.isfinite(v):
                raise InputError(f"{who}: value {v} for {k!r} at t = {t:.6g} s is not finite")
            if spec.values is not None and not any(abs(v - a) < 1e-12 for a in spec.values):
                raise InputError(f"{who}: value {v:g} for {k!r} at t = {t:.6g} s is not one of {list(spec.values)}")
            if spec.bounds is not None and not (spec.bounds[0] <= v <= spec.bounds[1]):
                raise InputError(f"{who}: value {v:g} for {k!r} at t = {t:.6g} s is outside {list(spec.bounds)}")
            res[i] = v
        return res


_DENSE_MAX = 40
"""Largest system solved with the dense linear solver (CVODE's own difference
quotients): a vehicle body couples every wheel end, so the band of a small
braked rig is nearly full and the sparse solver costs more than dense LU."""


class _CvodeStepper:
    """CVODE (scikit-sundae) advanced sample by sample with ``step``; restarted
    (``init_step``) only on demand. Same linear-solver choice as
    :func:`netsim.solver._make_integrator`."""

    def __init__(self, asm, rtol, atol_vec, max_step, max_steps=200000):
        import sksundae

        from .solver import _CVODE_DENSE_MAX, _band_order, _cached, _ColoredJacobian, _cvode_jacfn, _cvode_rhsfn

        n = asm.n_states
        perm, bw = _cached(asm, "band_order", _band_order) if n else (np.arange(n), 0)
        inv = np.empty_like(perm)
        inv[perm] = np.arange(n)
        self.perm, self.inv = perm, inv
        opts = dict(rtol=rtol, atol=atol_vec[perm], max_num_steps=int(max_steps),
                    max_step=0.0 if not np.isfinite(max_step) else max_step)
        if n <= _DENSE_MAX:
            opts["linsolver"] = "dense"
        elif bw <= max(4, n // 3):
            opts.update(linsolver="band", lband=bw, uband=bw)
        elif n <= _CVODE_DENSE_MAX:
            # a wide band on a small network (the reduced bobtail with wheels, 51 states, band 41):
            # dense LU as in netsim.solver; SUNDIALS' sparse SuperLU_MT costs about 1 ms per factorization
            opts["linsolver"] = "dense"
        else:
            opts.update(linsolver="sparse", sparsity=asm.jac_sparsity.tocsr()[perm][:, perm])
        box = self.box = {}
        rhsfn = _cvode_rhsfn(asm, perm, inv, box)
        if n and opts["linsolver"] in ("band", "dense"):
            # the colored Jacobian also for dense systems: a restart needs a
            # fresh Jacobian, and CVODE's own difference quotients cost one
            # right-hand side per state
            opts["jacfn"] = _cvode_jacfn(_ColoredJacobian(asm), perm, inv, box)
        self.solver = sksundae.cvode.CVODE(rhsfn, **opts)

    def restart(self, t, x, fun, t_bound):
        self.box["fun"] = fun
        self.t_bound = t_bound
        sol = self.solver.init_step(t, x[self.perm])
        if not sol.success:
            raise SolverError(f"CVODE could not start at t = {t:.6g} s: {sol.message}")

    def advance(self, t):
        sol = self.solver.step(t, tstop=self.t_bound)
        if not sol.success:
            raise SolverError(f"CVODE failed before t = {t:.6g} s: {sol.message}")
        return np.asarray(sol.y, dtype=float).ravel()[self.inv]


class _ScipyStepper:
    """scipy's BDF / Radau / LSODA stepped with dense output between samples."""

    def __init__(self, asm, method, rtol, atol_vec, max_step, max_steps=200000):
        import scipy.integrate as si

        self.max_steps = int(max_steps)
        self.cls = {"BDF": si.BDF, "Radau": si.Radau, "LSODA": si.LSODA}[method]
        self.kw = dict(rtol=rtol, atol=atol_vec, max_step=max_step)
        if method in ("BDF", "Radau") and asm.n_states:
            self.kw["jac_sparsity"] = asm.jac_sparsity

    def restart(self, t, x, fun, t_bound):
        self.s = self.cls(fun, t, x, t_bound, **self.kw)
        self.dense = None

    def advance(self, t):
        s = self.s
        steps = 0
        while s.t < t:
            steps += 1
            if steps > self.max_steps:
                raise SolverError(f"{self.cls.__name__} failed at t = {s.t:.6g} s, before t = {t:.6g} s: "
                                  f"too many steps ({self.max_steps} between samples)")
            msg = s.step()
            if s.status == "failed":
                raise SolverError(f"{self.cls.__name__} failed before t = {t:.6g} s: {msg}")
            self.dense = None
        if s.t == t:
            return s.y.copy()
        if self.dense is None:
            self.dense = s.dense_output()
        return np.asarray(self.dense(t), dtype=float)


class _CompiledStepper:
    """``method="Rosenbrock23"`` or ``"NDF"``: the compiled segment integrator
    (:meth:`~netsim.assembly.Assembly.compiled_integrator`, whose last output
    time is hit exactly) advanced sample by sample from the last state, the
    step size carried over (NDF: its whole history, order, Jacobian and
    factorization, ``resume``); a restart only takes the new inputs and
    starts again from a small step."""

    def __init__(self, asm, method, rtol, atol_vec, max_step, max_steps=200000):
        from .solver import _compiled_integrator

        self.max_steps = int(max_steps)
        self.integ = _compiled_integrator(asm, method)
        self.method = method
        self.asm, self.rtol, self.atol, self.max_step = asm, rtol, atol_vec, max_step

    def restart(self, t, x, fun, t_bound):
        self.t, self.x = t, np.array(x, dtype=float)
        self.u = np.array(fun.inputs(t), dtype=float)
        self.h = min(1e-6, (t_bound - t) / 10.0)
        self.resume = False  # NDF: a new start; later samples continue its history
        self.t_bound = t_bound  # NDF steps may pass the samples up to here (the next input change)

    def advance(self, t):
        if t <= self.t:
            return self.x.copy()
        asm = self.asm
        kw = {"resume": self.resume, "t_stop": self.t_bound} if self.method == "NDF" else {}
        Y, status, nf, _, h, done = self.integ(self.x, self.u, self.t, np.array([t]), self.rtol, self.atol,
                                               asm.state_scale, self.max_step, self.h, max_steps=self.max_steps,
                                               **kw)
        asm.nfev += nf
        if status != 0 or done < 1 or not np.all(np.isfinite(Y[0])):
            from .solver import COMPILED_STATUS

            raise SolverError(f"{self.method} failed between t = {self.t:.6g} s and {t:.6g} s: "
                              f"{COMPILED_STATUS.get(status, 'non-finite state')}")
        self.t, self.x = t, Y[0].copy()
        self.resume = True
        if h > 0 and math.isfinite(h):
            self.h = h
        return self.x.copy()


def make_stepper(asm, method, rtol, atol, max_step, max_steps=200000):
    """The integrator of a run advanced sample by sample: an object with
    ``restart(t, x, fun, t_bound)`` (a new segment from state ``x`` at ``t``
    with the segment function ``fun``, :func:`netsim.solver._segment_fun`,
    integrating at most to ``t_bound``) and ``advance(t) -> x`` (the state at
    ``t``, without restarting). ``atol`` is relative to each state's scale (as
    in ``simulate``). Used by the controlled runs and the FMU's ``doStep``
    (:mod:`netsim.fmu`)."""
    from .solver import _COMPILED_METHODS

    atol_vec = atol * asm.state_scale
    if method == "CVODE":
        return _CvodeStepper(asm, rtol, atol_vec, max_step, max_steps)
    if method in _COMPILED_METHODS:
        return _CompiledStepper(asm, method, rtol, atol_vec, max_step, max_steps)
    return _ScipyStepper(asm, method, rtol, atol_vec, max_step, max_steps)


def variable_reader(asm, names):
    """``f(x, u) -> list``: the output variables ``names`` of ``asm`` at one
    state ``x`` and input vector ``u``, from the compiled backend if it
    evaluates them all (a few us), else from the numpy output kernels."""
    names = list(names)
    fast = asm.compiled_variables(names) if names else None

    def read(x, u):
        if not names:
            return []
        with np.errstate(all="ignore"):
            if fast is not None:
                return fast(x, u).tolist()
            _, outs = asm.evaluate(x[None, :], u[None, :].copy(), want_outputs=True)
        return [float(outs[r][0]) for r in names]

    return read


def simulate(asm, controllers, t_end, output_step=1e-3, inputs=None, rtol=1e-6, atol=1e-6, method="CVODE",
             initial=None, t_start=0.0, max_step=None, breakpoints=(), max_steps=200000):
    """The controlled run behind ``Network.simulate(..., controllers=[...])``
    (same parameters as :func:`netsim.solver.simulate`)."""
    from .solver import (_COMPILED_METHODS, _grid_and_breakpoints, _result, _run_arguments, _segment_fun, _signals,
                         check_result_size)

    t0, t1, dt, rtol, atol, max_step = _run_arguments(t_start, t_end, output_step, rtol, atol, method, max_step)
    from .signals import check_breakpoints

    breakpoints = check_breakpoints(breakpoints)
    if isinstance(controllers, (str, bytes)) or not isinstance(controllers, Iterable):
        raise InputError("controllers must be a list of controllers")
    sigs = _signals(asm, inputs)
    taken: dict[str, str] = {}
    bound = [_Bound(asm, c, taken, sigs) for c in controllers]
    x = asm.initial(initial)
    check_result_size(asm, t0, t1, dt)
    for b in bound:
        reset = getattr(b.c, "reset", None)
        if callable(reset):
            reset()

    # ---- events: output grid, signal breakpoints, samples
    tol = 1e-9 * max(1.0, abs(t1))
    grid, bps = _grid_and_breakpoints(sigs, t0, t1, dt, breakpoints)
    raw = [(float(t), 0, None) for t in bps]                          # 0: signal edge
    raw += [(float(t), 1, None) for t in grid]                        # 1: output sample
    for k, b in enumerate(bound):
        n = int(math.floor((t1 - t0 - b.offset) / b.period + 1e-9)) + 1
        raw += [(t0 + b.offset + j * b.period, 2, k) for j in range(max(n, 0))]  # 2: controller k
    raw.sort(key=lambda e: (e[0], e[1]))
    events = []  # [t, is_edge, is_output, [controllers]]
    for t, kind, k in raw:
        if t > t1 + tol:
            continue
        if events and t - events[-1][0] <= tol:
            ev = events[-1]
            if kind == 0:
                ev[0] = t  # a signal edge is exact
        else:
            ev = [min(t, t1), False, False, []]
            events.append(ev)
        if kind == 0:
            ev[1] = True
        elif kind == 1:
            ev[2] = True
        else:
            ev[3].append(k)
    edges = sorted(e[0] for e in events if e[1]) + [t1]

    # ---- inputs
    u = asm.u0.copy()
    const_idx = [(asm.input_index[n], s) for n, s in sigs.items() if s.piecewise_constant]
    var_idx = [(asm.input_index[n], s) for n, s in sigs.items() if not s.piecewise_constant]
    checked = [i for i, _ in var_idx
               if asm.input_specs[i].values is not None or asm.input_specs[i].bounds is not None]
    where = [t0]
    history: dict[int, list[tuple[float, float]]] = {}
    for b in bound:
        for s, i in b.set_idx.items():
            history[i] = [(t0, float(u[i]))]

    def make_fun(u):
        return _segment_fun(asm, u, var_idx, checked, where)

    def set_signals(t):
        for i, s in const_idx:
            u[i] = s(t)
        for i, s in var_idx:
            u[i] = s(t)

    if method in _COMPILED_METHODS and var_idx:
        raise InputError(f"method={method!r} takes piecewise-constant inputs only (Constant, Step, Schedule, "
                         f"Pulses), not {', '.join(asm.input_names[i] for i, _ in var_idx)}")
    stepper = make_stepper(asm, method, rtol, atol, max_step, max_steps)

    # the variables the controllers read, from the compiled backend if it evaluates them all
    read_vars = sorted({r for b in bound for r in b.read_var})
    read_values = variable_reader(asm, read_vars)

    def read(b, t, x, u, cache):
        vals = {r: float(x[i]) for r, i in b.read_state}
        vals.update((r, float(u[i])) for r, i in b.read_input)
        if b.read_var:
            if "outs" not in cache:
                cache["outs"] = dict(zip(read_vars, read_values(x, u)))
            for r in b.read_var:
                vals[r] = float(cache["outs"][r])
        return vals

    ts, xs = [], []
    stats = {"nfev": 0, "njev": 0, "nlu": 0, "segments": 0, "samples": 0, "restarts": 0, "stopped_at": None}
    wall = _time.perf_counter()
    nfev0 = asm.nfev
    set_signals(t0)
    t_cur = t0
    started = False
    edge_pos = 0
    n_states = asm.n_states
    stop_reason = None
    try:
        for te, is_edge, is_out, ctrl in events:
            if started and te > t_cur and n_states:
                try:
                    with np.errstate(all="ignore"):
                        x = stepper.advance(te)
                except NetsimError:
                    raise
                except Exception as exc:
                    raise SolverError(f"network {asm.network.name!r}: integration failed near t = "
                                      f"{where[0]:.6g} s: {exc}") from exc
                if not np.all(np.isfinite(x)):
                    raise SolverError(f"network {asm.network.name!r}: non-finite state at t = {te:.6g} s")
                t_cur = te
            changed = not started
            if is_edge and te < t1:
                set_signals(te)
                changed = True
            if ctrl:
                cache: dict = {}
                new = {}
                try:
                    for k in ctrl:
                        b = bound[k]
                        stats["samples"] += 1
                        out = b.fn(te, read(b, te, x, u, cache))
                        new.update(b.check(asm, out, te))
                except StopSimulation as exc:
                    stop_reason = str(exc) or "stopped"
                    stats["stopped_at"] = te
                    if not (is_out and ts and ts[-1] == te):
                        ts.append(te)
                        xs.append(x.copy())
                    raise
                diff = {i: v for i, v in new.items() if v != u[i]}
                if diff:
                    u = u.copy()
                    for i, v in diff.items():
                        u[i] = v
                        history[i].append((te, v))
                    if started:
                        stats["restarts"] += 1
                    changed = True
            if is_out:
                ts.append(te)
                xs.append(x.copy())
            if changed and te < t1 and n_states:
                while edge_pos < len(edges) and edges[edge_pos] <= te + tol:
                    edge_pos += 1
                bound_t = edges[edge_pos] if edge_pos < len(edges) else t1
                stepper.restart(te, x, make_fun(u), bound_t)
                stats["segments"] += 1
                started = True
            elif not n_states:
                started = True
    except StopSimulation:
        pass
    stats["wall_time"] = _time.perf_counter() - wall
    stats["rhs_calls"] = asm.nfev - nfev0
    stats["nfev"] = stats["rhs_calls"]
    stats["stop_reason"] = stop_reason

    time = np.asarray(ts, dtype=float)
    X = np.array(xs, dtype=float).reshape(len(ts), n_states)
    U = np.repeat(asm.u0[None, :], time.size, axis=0)
    for n, s in sigs.items():
        U[:, asm.input_index[n]] = s.evaluate(time)
    commands = {}
    for i, h in history.items():
        ht = np.array([p[0] for p in h])
        hv = np.array([p[1] for p in h])
        pos = np.searchsorted(ht, time + tol, side="right") - 1
        U[:, i] = hv[np.clip(pos, 0, None)]
        commands[asm.input_names[i]] = (ht, hv)
    res = _result(asm, time, X, U, stats)
    res.commands = commands
    return res
