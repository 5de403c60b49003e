"""Time integration of an assembled network.

The run is split into segments at every breakpoint of every input signal;
each segment is one stiff integration: SUNDIALS CVODE (BDF, through
scikit-sundae) by default, on the states reordered by reverse Cuthill-McKee,
with a banded direct solver fed by a colored finite-difference Jacobian that
costs one batched kernel evaluation (sparse or dense solvers otherwise), or
scipy's ``solve_ivp`` (BDF/Radau with the sparsity pattern, LSODA).
Piecewise-constant inputs are evaluated once per segment; ramps and callables
at every call.
"""

from __future__ import annotations

import math
import os
import time as _time

import numpy as np
from scipy.integrate import BDF, LSODA, Radau

from .errors import InputError, NetsimError, SolverError
from .results import Result
from .signals import as_signal

__all__ = ["simulate"]

_METHODS = ("CVODE", "BDF", "Radau", "LSODA", "Rosenbrock23", "NDF")
_COMPILED_METHODS = ("Rosenbrock23", "NDF")
"""Methods that integrate each segment in compiled code (components._compiled)."""


def _positive(value, what, allow_zero=False):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a number, not {value!r}") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise InputError(f"{what} must be a finite {'non-negative' if allow_zero else 'positive'} number, not {value!r}")
    return v


def _unit(spec):
    return "" if spec.unit in ("-", "") else " " + spec.unit


def _check_levels(asm, name, sig):
    spec = asm.input_specs[asm.input_index[name]]
    levels = sig.levels()
    if levels is None:
        return
    for v in levels:
        if spec.values is not None and not any(abs(v - a) < 1e-12 for a in spec.values):
            raise InputError(f"input {name!r}: value {v:g} is not one of {list(spec.values)}")
        if spec.bounds is not None and not (spec.bounds[0] <= v <= spec.bounds[1]):
            raise InputError(f"input {name!r}: value {v:g}{_unit(spec)} is outside {list(spec.bounds)}")


def _checked_rhs(asm, t, y, u, where):
    """``asm.rhs`` recording the time in ``where[0]``. A non-finite
    derivative raises a SolverError with its diagnosis, unless ``where`` has
    a counter (``[t, n, t_first]``, :func:`simulate`): then the integrator
    gets it (a trial state of a step or a Newton iteration, which it rejects
    with a smaller step) and the counter records it for the failure message
    should the integrator give up."""
    dx = asm.rhs(t, y, u)
    where[0] = t
    if not math.isfinite(dx.sum()) and not np.isfinite(dx).all():  # a finite sum: all finite (cheaper)
        if len(where) > 1:
            if where[1] == 0:
                where[2] = t
                where[4] = [asm.state_names[i] for i in np.flatnonzero(~np.isfinite(dx))[:6]]
            where[1] += 1
            calls = asm.nfev - where[3]
            if where[1] >= NONFINITE_TRIALS and 2 * where[1] > calls:
                raise SolverError(
                    f"network {asm.network.name!r}: integration stopped at t = {t:.6g} s: {where[1]} of the "
                    f"segment's {calls} right-hand-side evaluations gave non-finite derivatives (the first at "
                    f"t = {where[2]:.6g} s), so the integrator cannot step past this state - the model is not "
                    f"defined there; at the last trial state: {_diagnose(asm, t, y, u)}")
            return dx
        raise SolverError(
            f"network {asm.network.name!r}: non-finite derivative at t = {t:.6g} s; {_diagnose(asm, t, y, u)}")
    return dx


def _check_values(asm, u, idx, t):
    """Check callable inputs against their declared levels or bounds at run time."""
    for i in idx:
        spec, v = asm.input_specs[i], u[i]
        if spec.values is not None and not any(abs(v - a) < 1e-12 for a in spec.values):
            raise InputError(f"input {asm.input_names[i]!r}: value {v:g} at t = {t:.6g} s is not one of {list(spec.values)}")
        if spec.bounds is not None and not (spec.bounds[0] <= v <= spec.bounds[1]):
            raise InputError(f"input {asm.input_names[i]!r}: value {v:g}{_unit(spec)} at t = {t:.6g} s "
                             f"is outside {list(spec.bounds)}")


def _signals(asm, inputs):
    if inputs is None:
        return {}
    if not isinstance(inputs, dict):
        raise InputError(f"inputs must be a dict {{'component.input': signal}}, not {type(inputs).__name__}")
    out = {}
    for name, value in inputs.items():
        if name not in asm.input_index:
            from .network import _suggest

            known = ", ".join(asm.input_names) or "none"
            raise InputError(
                f"inputs: {name!r} is not an input of network {asm.network.name!r} (inputs: {known})"
                + _suggest(str(name), asm.input_names)
            )
        sig = as_signal(value, name=f"input {name!r}")
        _check_levels(asm, name, sig)
        out[name] = sig
    return out


def _diagnose(asm, t, x, u, hint=" - likely a parameter making the model too stiff or unstable"):
    """Say which states are non-finite or changing fastest at the failure."""
    try:
        with np.errstate(all="ignore"):
            dx = asm.evaluate(x, u)
    except Exception as exc:  # pragma: no cover - diagnosis must not mask the failure
        return f"the right-hand side raised {exc!r}"
    bad = [asm.state_names[i] for i in np.flatnonzero(~np.isfinite(x) | ~np.isfinite(dx))]
    if bad:
        return "non-finite state or derivative in " + ", ".join(bad[:6])
    rate = np.abs(dx) / asm.state_scale
    order = np.argsort(rate)[::-1][:3]
    parts = [f"{asm.state_names[i]} = {x[i]:.6g} {asm.state_units[i]} (rate {dx[i]:.3g}/s)" for i in order]
    return "fastest states: " + "; ".join(parts) + hint


def _segment_fun(asm, u, var_idx, checked, where):
    """``fun(t, y)`` of one segment with the input vector ``u``: the continuous
    inputs ``var_idx`` (``(index, signal)``) are evaluated and checked at every
    call, the others stay as they are in ``u``; ``fun.inputs(t)`` gives the
    input vector at ``t``."""
    if var_idx:
        def inputs_at(t, u=u):
            for i, s in var_idx:
                v = s(t)
                if not math.isfinite(v):
                    raise InputError(f"input {asm.input_names[i]!r} is {v} at t = {t:.6g} s")
                u[i] = v
            if checked:
                _check_values(asm, u, checked, t)
            return u

        def fun(t, y, inputs_at=inputs_at):
            return _checked_rhs(asm, t, y, inputs_at(t), where)
    else:
        def inputs_at(t, u=u):
            return u

        def fun(t, y, u=u):
            return _checked_rhs(asm, t, y, u, where)
    fun.inputs = inputs_at
    fun.where = where
    return fun


class _Segment:
    """What an integrator returns for one segment: ``t``, ``y`` (n_states, n_t);
    on a failure ``t_fail``/``x_fail``, where the integrator stopped if it
    says (else None: between the last output and the next)."""

    def __init__(self, t, y, success, message, nfev, njev=0, nlu=0, t_fail=None, x_fail=None):
        self.t, self.y, self.success, self.message = t, y, success, message
        self.nfev, self.njev, self.nlu = nfev, njev, nlu
        self.t_fail, self.x_fail = t_fail, x_fail


MAX_STEPS = 200000
"""Default step limit of every integrator (``simulate(max_steps=...)``)."""

NONFINITE_TRIALS = 1000
"""A segment stops with a :class:`SolverError` once this many right-hand-side
evaluations at the integrator's trial states have given non-finite
derivatives and they are more than half of the segment's evaluations: the
integrator is then creeping towards a state where the model is undefined
(each step's trial crosses it and is rejected, the next is shorter), and
would otherwise spend its whole step limit there (a one-state model:
200 000 steps, about a million evaluations, a minute). An occasional
rejected trial (a valve's table end, a Newton iterate through zero) is far
below both."""

RHS_CALLS_PER_STEP = 20
"""CVODE counts its steps per output interval (SUNDIALS' ``mxstep``); the
segment's limit is also enforced as ``RHS_CALLS_PER_STEP * max_steps``
right-hand-side calls (a BDF step costs one to a few, a Jacobian of a small
dense system n + 1)."""


CVODE_RESTARTS = 3
"""How often a CVODE segment that failed its error or convergence tests is
restarted from its last accepted state (order 1, a fresh step size) before
the failure is reported; a run that succeeds the first time is unchanged."""


CVODE_STEPWISE_OUTPUTS = 10000
"""A CVODE segment with more output samples than this is stepped one internal
step at a time (:func:`_cvode_stepwise`): the samples inside a step come
from CVODE's own dense output, read at six points per step and evaluated
for all samples at once, so the cost grows with the steps, not with the
samples. Below it scikit-sundae's per-output loop (about 3-4 us a sample)
is cheaper; both give the same answer (to rounding, see tests/test_dense_output.py)."""

CVODE_MAX_ORDER = 5
"""The largest BDF order CVODE uses (its default ``max_order``): within one
internal step its dense output is a polynomial of at most this degree."""

_LOBATTO = 0.5 * (1.0 - np.cos(np.pi * np.arange(CVODE_MAX_ORDER + 1) / CVODE_MAX_ORDER))
"""Chebyshev-Lobatto points on [0, 1] at which a step's dense output is read."""


class _StepLimit(Exception):
    """Raised inside a right-hand-side callback when its segment's budget is spent."""


def _cached(asm, key, make):
    """``make(asm)``, computed once per assembly (it depends only on its structure)."""
    cache = asm.__dict__.setdefault("_solver_cache", {})
    if key not in cache:
        cache[key] = make(asm)
    return cache[key]


_CVODE_DENSE_MAX = 64
"""CVODE takes the dense direct solver up to this many states when the band is too wide for the banded one."""


def _band_order(asm):
    """Reverse Cuthill-McKee ordering of the states and the resulting bandwidth."""
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    S = asm.jac_sparsity.tocsr()
    perm = np.asarray(reverse_cuthill_mckee((S + S.T).tocsr(), symmetric_mode=True), dtype=np.intp)
    P = S[perm][:, perm].tocoo()
    bw = int(np.max(np.abs(P.row - P.col))) if P.nnz else 0
    return perm, bw


def color_columns(S):
    """Greedy column coloring of a sparsity pattern ``S`` (scipy sparse): no
    two columns of one color share a row, so one perturbed evaluation per
    color gives all of their finite differences. Returns ``(color, n_colors)``."""
    S = S.tocsc()
    n = S.shape[1]
    color = np.full(n, -1, dtype=np.intp)
    used_rows: list[np.ndarray] = []
    for j in range(n):
        rows = S.indices[S.indptr[j]:S.indptr[j + 1]]
        for c, mask in enumerate(used_rows):
            if not mask[rows].any():
                color[j] = c
                mask[rows] = True
                break
        else:
            mask = np.zeros(S.shape[0], dtype=bool)
            mask[rows] = True
            used_rows.append(mask)
            color[j] = len(used_rows) - 1
    return color, len(used_rows)


def jacobian_structure(asm):
    """What a compiled integrator needs of the Jacobian's structure:
    ``(indptr, indices)`` of the sparsity pattern (CSC, diagonal included),
    the column coloring ``(color_ptr, color_cols)`` (columns of color c are
    ``color_cols[color_ptr[c]:color_ptr[c+1]]``), the reverse Cuthill-McKee
    order ``perm`` and its bandwidth."""
    import scipy.sparse as sp

    n = asm.n_states
    S = (asm.jac_sparsity.tocsc() + sp.identity(n, format="csc", dtype=bool)).tocsc()
    S.sort_indices()
    color, k = color_columns(S)
    order = np.argsort(color, kind="stable")
    color_ptr = np.searchsorted(color[order], np.arange(k + 1))
    perm, bw = _cached(asm, "band_order", _band_order) if n else (np.arange(n), 0)
    i64 = np.int64
    return (S.indptr.astype(i64), S.indices.astype(i64), color_ptr.astype(i64), order.astype(i64),
            np.asarray(perm, dtype=i64), int(bw))


class _ColoredJacobian:
    """Finite-difference Jacobian from the sparsity pattern: the columns are
    grouped so that no two in a group share a row (greedy coloring), and all
    groups are perturbed in ONE batched evaluation of the kernels (they take
    a leading axis), so a Jacobian costs about one right-hand-side call.
    One per run (its compiled evaluator has work arrays); the coloring is
    computed once per assembly."""

    def __init__(self, asm):
        S = asm.jac_sparsity.tocsc()
        n = S.shape[0]
        self.asm = asm
        self.color, self.n_colors = _cached(asm, "coloring", lambda a: color_columns(a.jac_sparsity.tocsc()))
        # same differences, one compiled rhs call per color; its work arrays belong to this run
        self.compiled = asm.compiled_jacobian()
        coo = S.tocoo()
        self.rows, self.cols = coo.row.astype(np.intp), coo.col.astype(np.intp)
        self.n = n

    def __call__(self, x, f0, u):
        asm, n, k = self.asm, self.n, self.n_colors
        if self.compiled is not None and asm.compiled:
            asm.nfev += k
            return self.compiled(x, f0, u, asm.state_scale)
        h = 1.4901161193847656e-08 * np.maximum(np.abs(x), asm.state_scale)
        X = np.repeat(x[None, :], k, axis=0)
        X[self.color, np.arange(n)] += h
        h = X[self.color, np.arange(n)] - x  # exactly representable steps
        U = np.repeat(u[None, :], k, axis=0)
        with np.errstate(all="ignore"):
            F = asm.evaluate(X, U)
        asm.nfev += 1
        J = np.zeros((n, n))
        J[self.rows, self.cols] = (F[self.color[self.cols], self.rows] - f0[self.rows]) / h[self.cols]
        return J


COMPILED_STATUS = {-1: "too many steps", -2: "step size underflow (non-finite or too stiff derivative)"}
"""What the compiled integrators' failure statuses mean."""


def _compiled_integrator(asm, method):
    """``asm.compiled_integrator(method)``, or an InputError saying why the
    network cannot use it."""
    integ = asm.compiled_integrator(method)
    if integ is None:
        why = (" (or it has signal links, net.link, from outputs the compiled kernels do not evaluate)"
               if asm.links is not None else "")
        raise InputError(f"method={method!r} needs a network whose components all have compiled kernels "
                         f"(components._compiled) and only signal links they evaluate; {asm.network.name!r} "
                         f"has not{why}")
    return integ


def _compiled_segment_integrator(asm, method, rtol, atol_vec, max_step, max_steps=MAX_STEPS):
    """``method="Rosenbrock23"`` or ``"NDF"``: each segment integrated in
    compiled code (:meth:`~netsim.assembly.Assembly.compiled_integrator`), for
    networks with a compiled right-hand side and piecewise-constant inputs."""
    integ = _compiled_integrator(asm, method)

    def integrate(fun, a, b, x0, t_eval):
        Y, status, nf, nj, _, done = integ(x0, fun.inputs(a), a, t_eval, rtol, atol_vec, asm.state_scale,
                                           max_step, min(1e-6, (b - a) / 10.0), max_steps=int(max_steps))
        asm.nfev += nf
        ok = status == 0 and np.all(np.isfinite(Y[:done]))
        msg = "ok"
        if not ok:
            msg = COMPILED_STATUS.get(status, "non-finite state")
            if status == -1:
                msg += f" ({max_steps} in the segment)"
        return _Segment(np.asarray(t_eval)[:done], Y[:done].T, ok, msg, nf, nj)

    return integrate


def _cvode_rhsfn(asm, perm, inv, box, budget=None):
    """CVODE's callback ``rhsfn(t, y, yp)`` on the states in the order
    ``perm``, for the segment function ``box["fun"]`` (:func:`_segment_fun`):
    on a compiled network one compiled call reorders, evaluates and checks
    (falling back to the checked rhs, which raises with its diagnosis, on a
    non-finite derivative)."""
    fast = asm.compiled_rhs_permuted(perm)
    if budget is not None:  # box["calls"] counts the segment's calls against box["budget"]
        inner = _cvode_rhsfn(asm, perm, inv, box)

        def counted(t, y, yp):
            box["calls"] += 1
            if box["calls"] > box["budget"]:
                raise _StepLimit(t)
            inner(t, y, yp)

        return counted
    if fast is not None:
        def rhsfn(t, y, yp):
            fun = box["fun"]
            asm.nfev += 1
            fun.where[0] = t
            if not fast(y, fun.inputs(t), yp):
                yp[:] = fun(t, y[inv])[perm]
    elif np.array_equal(perm, np.arange(perm.size)):  # no reordering: no copies
        def rhsfn(t, y, yp):
            yp[:] = box["fun"](t, y)
    else:
        def rhsfn(t, y, yp):
            yp[:] = box["fun"](t, y[inv])[perm]
    return rhsfn


def _cvode_jacfn(colored, perm, inv, box):
    """CVODE's ``jacfn`` from a :class:`_ColoredJacobian`, in the order ``perm``."""
    def jacfn(t, y, yp, JJ):
        J = colored(y[inv], yp[inv], box["fun"].inputs(t))
        JJ[:, :] = J[np.ix_(perm, perm)]

    return jacfn


def _make_integrator(asm, method, rtol, atol_vec, max_step, max_steps=MAX_STEPS):
    """A function ``(fun, a, b, x0, t_eval) -> _Segment`` for ``method``.

    ``CVODE`` (SUNDIALS through scikit-sundae, the default) uses a banded
    direct solver on the states reordered by reverse Cuthill-McKee when the
    band is narrow, a dense one for small systems (16 states or fewer, or up
    to ``_CVODE_DENSE_MAX`` when the band is wide), SuperLU on the graph's
    sparsity pattern otherwise. The scipy methods get the sparsity pattern for
    their finite-difference Jacobian.
    """
    n = asm.n_states
    if method in _COMPILED_METHODS:
        return _compiled_segment_integrator(asm, method, rtol, atol_vec, max_step, max_steps)
    if method == "CVODE":
        try:
            import sksundae
        except ImportError:  # pragma: no cover - a declared dependency
            raise InputError("method='CVODE' needs scikit-sundae (pip install scikit-sundae)") from None
        perm, bw = _cached(asm, "band_order", _band_order) if n else (np.arange(n), 0)
        inv = np.empty_like(perm)
        inv[perm] = np.arange(n)
        opts = dict(rtol=rtol, atol=atol_vec[perm], max_num_steps=int(max_steps),
                    max_step=0.0 if not np.isfinite(max_step) else max_step)
        if n <= 16:
            opts["linsolver"] = "dense"
        elif bw <= max(4, n // 3):
            opts.update(linsolver="band", lband=bw, uband=bw)
        elif n <= _CVODE_DENSE_MAX:
            # a small network with a wide band (an arrow: a junction node feeding many wheel ends):
            # dense LU of n <= 64 costs microseconds, SUNDIALS' sparse SuperLU_MT about 1 ms per
            # factorization (the 36-state reduced bobtail: 3.7 s sparse, see benchmarks/RESULTS.md)
            opts["linsolver"] = "dense"
        else:
            S = asm.jac_sparsity.tocsr()[perm][:, perm]
            opts.update(linsolver="sparse", sparsity=S)
        box = {"calls": 0, "budget": RHS_CALLS_PER_STEP * int(max_steps)}
        rhsfn = _cvode_rhsfn(asm, perm, inv, box, budget=True)
        if n > 16 and opts["linsolver"] == "band":
            opts["jacfn"] = _cvode_jacfn(_ColoredJacobian(asm), perm, inv, box)
        solver = sksundae.cvode.CVODE(rhsfn, **opts)

        def integrate(fun, a, b, x0, t_eval):
            box["fun"] = fun
            n0 = asm.nfev
            box["calls"] = 0
            if t_eval.size > CVODE_STEPWISE_OUTPUTS:
                return _cvode_stepwise(solver, a, b, x0, t_eval, perm, inv, max_steps, box,
                                       lambda: asm.nfev - n0)
            ts, ys, njev = [], [], 0
            start, x_start, rest = a, x0, t_eval
            for attempt in range(CVODE_RESTARTS + 1):
                own = rest.size > 0 and rest[0] == start  # the start is an output
                tspan = rest if own else np.concatenate(([start], rest))
                try:
                    sol = solver.solve(tspan, x_start[perm])
                except _StepLimit as lim:
                    t = np.concatenate(ts) if ts else t_eval[:0]
                    y = np.concatenate(ys, axis=1) if ys else np.zeros((n, 0))
                    return _Segment(t, y, False, f"too many steps ({box['budget']} right-hand-side calls in the "
                                    f"segment, {RHS_CALLS_PER_STEP} x max_steps)", asm.nfev - n0,
                                    t_fail=float(lim.args[0]))
                y = np.asarray(sol.y)[:, inv].T
                t = np.asarray(sol.t)
                njev += int(getattr(sol, "njev", 0) or 0)
                if not own:
                    t, y = t[1:], y[:, 1:]
                status = int(getattr(sol, "status", 0))
                # error or convergence test failures (a kink of the right-hand side: a seat, a flow
                # reversal): restart from the last accepted state with a fresh history and step
                if (sol.success or status not in (-3, -4) or attempt == CVODE_RESTARTS or not t.size
                        or not t[-1] > start or not np.all(np.isfinite(y[:, -1]))):
                    break
                ts.append(t[:-1])
                ys.append(y[:, :-1])
                start, x_start = float(t[-1]), np.array(y[:, -1])
                rest = t_eval[t_eval > start]
            ts.append(t)
            ys.append(y)
            t, y = np.concatenate(ts), np.concatenate(ys, axis=1)
            msg = str(sol.message)
            if not sol.success and status == -1:  # CV_TOO_MUCH_WORK
                msg = f"too many steps ({max_steps} per output interval: {msg})"
            elif not sol.success and attempt:
                msg += f" (after {attempt} restarts)"
            return _Segment(t, y, bool(sol.success), msg, asm.nfev - n0, njev)

        return integrate

    kw = dict(rtol=rtol, atol=atol_vec, max_step=max_step)
    if method in ("BDF", "Radau") and n:
        kw["jac_sparsity"] = asm.jac_sparsity
    cls = {"BDF": BDF, "Radau": Radau, "LSODA": LSODA}[method]

    def integrate(fun, a, b, x0, t_eval):
        return _scipy_segment(cls, fun, a, b, x0, t_eval, kw, max_steps)

    return integrate


def _cvode_stepwise(solver, a, b, x0, t_eval, perm, inv, max_steps, box, nfev):
    """One CVODE segment from ``a`` to ``b`` (``t_eval[-1] == b``) stepped
    one internal step at a time (``CV_ONE_STEP``, stop time ``b``), the same
    steps scikit-sundae's ``solve(t_eval)`` takes (the first output time sets
    the initial step in both). The samples inside a step come from CVODE's
    dense output (``CV_NORMAL`` calls inside the step interpolate, they do
    not step): up to six read one by one, more from the step's interpolating
    polynomial, of degree at most :data:`CVODE_MAX_ORDER`, read at six
    Chebyshev-Lobatto points of the step and evaluated for all its samples
    in one vectorized Newton-form evaluation (exact for that polynomial up
    to rounding). Restarts after error or convergence test failures, the step
    limit per output interval and the right-hand-side budget as the
    per-output path."""
    n, m = x0.size, t_eval.size
    out = np.empty((n, m))
    k, njev, start, x_start = 0, 0, a, x0
    fail_t = fail_x = None
    msg, ok = "ok", True
    for attempt in range(CVODE_RESTARTS + 1):
        if t_eval[k] == start:  # the start is an output
            out[:, k] = x_start
            k += 1
        if k == m:
            break
        solver.init_step(start, x_start[perm])
        tout, t_prev, steps = t_eval[k], start, 0
        try:
            while k < m:
                r = solver.step(tout, "onestep", b)
                tout = b  # only the first call's output time matters (the initial step)
                if not r.success:
                    break
                t_n = float(r.t)
                if not t_n > t_prev:  # the last step returned again after reads inside it
                    continue
                steps += 1
                j = int(np.searchsorted(t_eval, t_n, side="right"))
                if j > k:
                    if j - k <= CVODE_MAX_ORDER + 1:
                        for i in range(k, j):
                            out[:, i] = (r.y if t_eval[i] == t_n else solver.step(t_eval[i], "normal").y)[inv]
                    else:
                        tau = t_prev + (t_n - t_prev) * _LOBATTO
                        tau[-1] = t_n
                        ys = [solver.step(x, "normal").y for x in tau[:-1]] + [r.y]
                        out[:, k:j] = _newton_eval(tau, ys, t_eval[k:j])[inv]
                    k, steps = j, 0
                elif steps >= max_steps:
                    break
                t_prev = t_n
        except _StepLimit as lim:
            ok, fail_t = False, float(lim.args[0])
            msg = (f"too many steps ({box['budget']} right-hand-side calls in the segment, "
                   f"{RHS_CALLS_PER_STEP} x max_steps)")
            break
        njev += int(getattr(r, "njev", 0) or 0)
        if k == m:
            break
        ok = False
        status = int(r.status) if not r.success else -1
        t_last, y_last = float(r.t), np.asarray(r.y)[inv]
        if r.success:  # steps >= max_steps without reaching the next output
            msg = f"too many steps ({max_steps} per output interval)"
        else:
            msg = str(r.message)
        fail_t, fail_x = t_last, y_last
        if (status not in (-3, -4) or attempt == CVODE_RESTARTS or not t_last > start
                or not np.all(np.isfinite(y_last))):
            if attempt and status in (-3, -4):
                msg += f" (after {attempt} restarts)"
            break
        # an error or convergence test failure: restart from the last accepted step
        start, x_start, ok, msg = t_last, y_last, True, "ok"
        k = int(np.searchsorted(t_eval, start, side="right"))
    return _Segment(t_eval[:k], out[:, :k], ok, msg, nfev(), njev, t_fail=None if ok else fail_t,
                    x_fail=None if ok else fail_x)


def _newton_eval(tau, values, t):
    """The polynomial through ``values`` (``(q + 1, n)``) at the distinct times
    ``tau`` (``(q + 1,)``), at the times ``t``: ``(n, t.size)``, from its
    divided differences in nested (Horner) form."""
    c = np.array(values, dtype=float)
    q1 = tau.size
    for order in range(1, q1):
        c[order:] = (c[order:] - c[order - 1:-1]) / (tau[order:] - tau[:q1 - order])[:, None]
    acc = np.repeat(c[-1][:, None], t.size, axis=1)
    for i in range(q1 - 2, -1, -1):
        acc *= t - tau[i]
        acc += c[i][:, None]
    return acc


def _scipy_segment(cls, fun, a, b, x0, t_eval, kw, max_steps):
    """One segment of a scipy ``OdeSolver`` stepped as ``solve_ivp`` does
    (the same outputs from its dense output), with a step limit and, on a
    failure, the time and state where the integrator stopped."""
    s = cls(fun, a, x0, b, **kw)
    ts, ys = [], []
    k, steps, msg = 0, 0, None
    while s.status == "running":
        if steps >= max_steps:
            msg = f"too many steps ({max_steps} in the segment)"
            break
        msg = s.step()
        steps += 1
        if s.status == "failed":
            break
        j = int(np.searchsorted(t_eval, s.t, side="right"))
        if j > k:
            dense = s.dense_output()
            ts.append(t_eval[k:j])
            ys.append(np.asarray(dense(t_eval[k:j])).reshape(x0.size, -1))
            k = j
    ok = s.status == "finished" and k == len(t_eval)
    t = np.concatenate(ts) if ts else np.zeros(0)
    y = np.concatenate(ys, axis=1) if ys else np.zeros((x0.size, 0))
    nlu = getattr(s, "nlu", 0)
    return _Segment(t, y, ok, "ok" if ok else str(msg or "the integrator stopped"), s.nfev, s.njev, nlu,
                    t_fail=None if ok else float(s.t), x_fail=None if ok else np.array(s.y, dtype=float))


MAX_RESULT_BYTES = None
"""Largest result a run may build [bytes]; None: half the physical memory,
at most 8 GiB. Checked before anything runs (:func:`check_result_size`)."""


def _result_limit() -> float:
    if MAX_RESULT_BYTES is not None:
        return float(MAX_RESULT_BYTES)
    try:
        phys = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):  # pragma: no cover - not POSIX
        phys = 16 * 2**30
    return min(0.5 * phys, 8 * 2**30)


def check_result_size(asm, t0, t1, dt) -> int:
    """The number of output samples of a run, after checking that its result
    (states, inputs and every output variable at each sample, plus the
    copies made while assembling it) fits in :data:`MAX_RESULT_BYTES`;
    otherwise an InputError saying how large it would be and which
    ``output_step`` would fit."""
    n_out = int(math.floor((t1 - t0) / dt + 1e-9)) + 2
    per_sample = 8 * (2 * asm.n_states + len(asm.variable_names) + 2 * asm.u0.size + 2)
    need, limit = float(n_out) * per_sample, _result_limit()
    if need > limit:
        fit = (t1 - t0) * per_sample / limit
        raise InputError(
            f"network {asm.network.name!r}: the result of this run would need about {need / 2**30:.3g} GiB "
            f"({n_out} samples of {per_sample // 8} values at output_step = {dt:g} s), more than the limit of "
            f"{limit / 2**30:.3g} GiB (netsim.solver.MAX_RESULT_BYTES); use output_step >= {fit:.3g} s "
            f"or a shorter run")
    return n_out


SEGMENT_MIN = 1e-12
"""A segment shorter than ``SEGMENT_MIN * max(1 s, |t|)`` (two breakpoints, or
a breakpoint and the run's start or end, that close) is not integrated: no
integrator can take a step that short (CVODE refused a breakpoint at
2.7e-272 s with 'tstop is behind current t'), so the state is held across it,
a change of at most that time times the state's rate (1e-4 Pa at 1e8 Pa/s)."""


def _grid_and_breakpoints(sigs, t0, t1, dt, breakpoints):
    """The output grid (``dt`` apart, plus ``t1``) and the sorted breakpoints
    strictly inside (t0, t1): the signals' and the ones given to simulate."""
    n_out = int(math.floor((t1 - t0) / dt + 1e-9)) + 1
    grid = t0 + dt * np.arange(n_out)
    if grid[-1] < t1 - 1e-12 * max(1.0, t1):
        grid = np.append(grid, t1)
    bps = set()
    for s in sigs.values():
        bps.update(s.breakpoints(t0, t1))
    for b in breakpoints:
        b = float(b)
        if t0 < b < t1:
            bps.add(b)
    return grid, sorted(bps)


def _run_arguments(t_start, t_end, output_step, rtol, atol, method, max_step):
    """The checked run arguments of a simulation: ``(t0, t1, dt, rtol, atol, max_step)``."""
    t0 = float(t_start)
    if not math.isfinite(t0):
        raise InputError(f"t_start must be finite, not {t_start!r}")
    t1 = _positive(t_end, "t_end")
    if not t1 > t0:
        raise InputError(f"t_end ({t_end}) must be greater than t_start ({t_start})")
    dt = _positive(output_step, "output_step")
    if dt > t1 - t0:
        raise InputError(f"output_step ({output_step}) is longer than the run ({t1 - t0} s)")
    rtol = _positive(rtol, "rtol")
    atol = _positive(atol, "atol")
    if method not in _METHODS:
        raise InputError(f"method must be one of {_METHODS}, not {method!r}")
    max_step = np.inf if max_step is None else _positive(max_step, "max_step")
    return t0, t1, dt, rtol, atol, max_step


def _max_steps(max_steps):
    if isinstance(max_steps, bool) or not isinstance(max_steps, (int, np.integer)) or max_steps < 1:
        raise InputError(f"max_steps must be a positive integer, not {max_steps!r}")
    return int(max_steps)


def simulate(asm, t_end, output_step=1e-3, inputs=None, rtol=1e-6, atol=1e-6, method="CVODE",
             initial=None, t_start=0.0, max_step=None, breakpoints=(), controllers=None, max_steps=MAX_STEPS):
    """Integrate ``asm`` (an :class:`~netsim.assembly.Assembly`); see
    :meth:`netsim.Network.simulate` for the parameters."""
    max_steps = _max_steps(max_steps)
    if controllers:  # sampled controllers in the loop: netsim.controllers
        from .controllers import simulate as _controlled

        return _controlled(asm, controllers, t_end, output_step=output_step, inputs=inputs, rtol=rtol,
                           atol=atol, method=method, initial=initial, t_start=t_start, max_step=max_step,
                           breakpoints=breakpoints, max_steps=max_steps)
    t0, t1, dt, rtol, atol, max_step = _run_arguments(t_start, t_end, output_step, rtol, atol, method, max_step)
    from .signals import check_breakpoints

    breakpoints = check_breakpoints(breakpoints)
    sigs = _signals(asm, inputs)
    x = asm.initial(initial)
    check_result_size(asm, t0, t1, dt)

    # output grid and segment boundaries
    grid, bps = _grid_and_breakpoints(sigs, t0, t1, dt, breakpoints)
    edges = [t0] + bps + [t1]
    # samples within rounding of a breakpoint are taken exactly at it (right-continuous)
    for e in edges:
        grid[np.abs(grid - e) <= 1e-9 * max(1.0, abs(e))] = e

    u_base = asm.u0.copy()
    const_idx = [(asm.input_index[n], s) for n, s in sigs.items() if s.piecewise_constant]
    var_idx = [(asm.input_index[n], s) for n, s in sigs.items() if not s.piecewise_constant]
    checked = [i for i, _ in var_idx if asm.input_specs[i].values is not None or asm.input_specs[i].bounds is not None]
    if method in _COMPILED_METHODS and var_idx:
        raise InputError(f"method={method!r} takes piecewise-constant inputs only (Constant, Step, Schedule, "
                         f"Pulses), not {', '.join(asm.input_names[i] for i, _ in var_idx)}")
    try:
        integrator = _make_integrator(asm, method, rtol, atol * asm.state_scale, max_step, max_steps)
    except NetsimError:
        raise
    except Exception as exc:
        raise SolverError(f"network {asm.network.name!r}: could not set up integrator {method}: {exc!r}") from exc

    ys, ts = [], []
    stats = {"nfev": 0, "njev": 0, "nlu": 0, "segments": len(edges) - 1}
    wall = _time.perf_counter()
    nfev0 = asm.nfev
    # last rhs time; non-finite derivatives at trial states: count, first time; rhs calls before the segment
    # and the states whose derivatives were the first non-finite ones
    where = [t0, 0, None, 0, None]
    for a, b in zip(edges[:-1], edges[1:]):
        u = u_base.copy()
        for i, s in const_idx:
            u[i] = s(a)
        fun = _segment_fun(asm, u, var_idx, checked, where)
        last = b == t1
        mask = (grid >= a) & ((grid <= b) if last else (grid < b))
        t_eval = grid[mask]
        if not t_eval.size or t_eval[-1] < b:
            t_eval_run = np.append(t_eval, b)
        else:
            t_eval_run = t_eval
        if asm.n_states == 0 or b - a <= SEGMENT_MIN * max(1.0, abs(a), abs(b)):  # nothing to integrate
            ts.append(t_eval)
            ys.append(np.repeat(x[None, :], t_eval.size, axis=0))
            continue
        with np.errstate(all="ignore"):
            dx0 = asm.evaluate(x, fun.inputs(a))
        if not np.all(np.isfinite(dx0)):  # at an accepted state: no step can start from it
            raise SolverError(f"network {asm.network.name!r}: non-finite derivative at t = {a:.6g} s (start of "
                              f"the segment [{a:.6g}, {b:.6g}] s); {_diagnose(asm, a, x, u)}")
        where[1], where[3] = 0, asm.nfev
        with np.errstate(all="ignore"):
            try:
                sol = integrator(fun, a, b, x, t_eval_run)
            except NetsimError:
                raise
            except Exception as exc:
                raise SolverError(
                    f"network {asm.network.name!r}: integration failed near t = {where[0]:.6g} s "
                    f"(segment [{a:.6g}, {b:.6g}] s): {exc}{_trials(where)}"
                ) from exc
        if not sol.success or not np.all(np.isfinite(sol.y)):
            raise SolverError(_failure(asm, method, sol, a, b, x, u, t_eval_run, where))
        stats["nfev"] += sol.nfev
        stats["njev"] += sol.njev
        stats["nlu"] += sol.nlu
        x = sol.y[:, -1].copy()
        keep = slice(None) if t_eval_run is t_eval else slice(0, -1)
        ts.append(sol.t[keep])
        ys.append(sol.y[:, keep].T)
    stats["wall_time"] = _time.perf_counter() - wall
    stats["rhs_calls"] = asm.nfev - nfev0

    time = np.concatenate(ts)
    X = np.concatenate(ys, axis=0)
    U = np.repeat(u_base[None, :], time.size, axis=0)
    for n, s in sigs.items():
        U[:, asm.input_index[n]] = s.evaluate(time)
    return _result(asm, time, X, U, stats)


def _failure(asm, method, sol, a, b, x, u, t_eval, where=None):
    """The message of a failed segment: when (the time the integrator
    stopped, or between its last output and the next), where (the states
    changing fastest, or the non-finite ones) and why (the integrator's
    reason)."""
    t = np.asarray(sol.t)
    y = np.asarray(sol.y)
    good = np.flatnonzero(np.all(np.isfinite(y), axis=0)) if y.size else np.zeros(0, dtype=int)
    n_good = int(good[-1]) + 1 if good.size and good[-1] == good.size - 1 else 0
    t_last = float(t[n_good - 1]) if n_good else a
    x_last = y[:, n_good - 1] if n_good else x
    if sol.t_fail is not None:
        when = f"at t = {sol.t_fail:.6g} s"
        if sol.x_fail is not None and np.all(np.isfinite(sol.x_fail)):
            x_last = sol.x_fail
            t_last = sol.t_fail
    else:
        nxt = t_eval[t_eval > t_last]
        when = (f"after t = {t_last:.6g} s, before t = {float(nxt[0]):.6g} s" if nxt.size
                else f"at t = {t_last:.6g} s")
    why = sol.message if sol.success is False else "non-finite state"
    hint = (" - raise max_steps if the run is merely long, else a parameter makes the model too stiff"
            if "too many steps" in why else " - likely a parameter making the model too stiff or unstable")
    trial = _trials(where) if where is not None else ""
    return (f"network {asm.network.name!r}: integrator {method} failed {when} (segment [{a:.6g}, {b:.6g}] s): "
            f"{why}{trial}; state at t = {t_last:.6g} s: {_diagnose(asm, t_last, x_last, u, hint)}")


def _trials(where):
    """What a failure message says of the trial states with non-finite derivatives (``where``, :func:`simulate`)."""
    if not where[1]:
        return ""
    return (f" ({where[1]} right-hand-side evaluations at the integrator's trial states gave non-finite "
            f"derivatives, the first at t = {where[2]:.6g} s, in {', '.join(where[4])})")


def _result(asm, time, X, U, stats):
    """The :class:`Result` of a run: states ``X`` and inputs ``U`` at ``time``,
    every output evaluated once on the whole trajectory, all checked finite."""
    with np.errstate(all="ignore"):
        _, outs = asm.evaluate(X, U, want_outputs=True, derivatives=False)
    data = {name: X[:, i] for i, name in enumerate(asm.state_names)}
    data.update(outs)
    for i, name in enumerate(asm.input_names):
        data[name] = U[:, i]
    bad = [k for k, v in data.items() if not np.all(np.isfinite(v))]
    if bad:
        raise SolverError(f"network {asm.network.name!r}: non-finite values in {', '.join(bad[:8])}")
    # the components that ran on their numpy kernels (netsim.kernels), with the reason
    stats["python_kernels"] = {n: why for names, why in asm.python_kernels for n in names}
    units = dict(zip(asm.state_names, asm.state_units))
    units.update(zip(asm.variable_names, asm.variable_units))
    units.update((n, s.unit) for n, s in zip(asm.input_names, asm.input_specs))
    return Result(time=time, data=data, units=units, network=asm.network.name, stats=stats,
                  states=X, state_names=asm.state_names)
