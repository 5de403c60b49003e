"""Operating points, linearization and python-control systems of a network.

python-control forbids ``.`` in signal names, so in its objects a netsim name
``"component.variable"`` becomes ``"component_variable"``
(:func:`control_name`); the mapping is checked to be one-to-one.

Linearization is by finite differences *scaled per state*: the step of state
j is ``rel_step * max(|x_j|, scale_j)`` (1e5 Pa for a pressure, 1e-2 m for a
stroke), not python-control's absolute 1e-6 which is meaningless for states in
Pa beside states in m. All perturbed points are evaluated in one batched call
of the assembled kernels. Central differences are used; where the forward and
backward slopes differ (a kink: a valve seat closing, the laminar/turbulent
switch of an orifice, a piston at a stop or sticking by friction) the result
is their mean and a :class:`LinearizationWarning` names the variable, and
inputs with no small-signal effect at the operating point (for example a
lapped valve inside its dead band) are reported too: the linear model is then
meaningless for that input.
"""

from __future__ import annotations

import math
import warnings
from typing import Iterable

import numpy as np

from .errors import InputError, NetworkError, SolverError
from .signals import Signal

__all__ = ["OperatingPoint", "LinearizationWarning", "control_name", "operating_point", "linearize", "to_control"]


_FROM_AT = object()  # linearize(branch=...) default: the operating point's branch


class LinearizationWarning(UserWarning):
    """A linear model that may not mean what it seems."""


def control_name(name: str) -> str:
    """The python-control signal name of a netsim signal: ``"tank.p" -> "tank_p"``."""
    return name.replace(".", "_")


def _control_names(names: Iterable[str], what: str) -> list[str]:
    out = [control_name(n) for n in names]
    if len(set(out)) != len(out):
        dup = sorted({o for o in out if out.count(o) > 1})
        raise NetworkError(f"{what}: names {dup} collide once '.' becomes '_' for python-control")
    return out


class OperatingPoint:
    """A state and input vector of a network, with its residual.

    ``op["tank.p"]`` gives a state, input or output variable at the point;
    ``op.residual`` is ``max_i |dx_i/dt| / scale_i`` [1/s], zero at an exact
    equilibrium; ``op.converged`` says whether the solver met its tolerance;
    ``op.worst`` names the state with the largest scaled rate.
    """

    def __init__(self, network, x, u, converged=True, message="", branch=None):
        self.network = network
        asm = network.assemble()
        self.x = np.array(x, dtype=float)
        self.u = np.array(u, dtype=float)
        dx, outs = asm.evaluate(self.x, self.u, want_outputs=True)
        self.derivative = dx
        scaled = np.abs(dx) / asm.state_scale if dx.size else np.zeros(0)
        self.residual = float(scaled.max()) if scaled.size else 0.0
        self.worst = asm.state_names[int(np.argmax(scaled))] if scaled.size else None
        self.converged = bool(converged)
        self.message = message
        self.branch = branch  # the linearization branch it was solved on (operating_point(branch=...))
        self._values = {n: float(v) for n, v in zip(asm.state_names, self.x)}
        self._values.update({n: float(v) for n, v in zip(asm.input_names, self.u)})
        self._values.update({n: float(v) for n, v in outs.items()})
        self.state_names = asm.state_names
        self.input_names = asm.input_names

    def __getitem__(self, name: str) -> float:
        try:
            return self._values[name]
        except KeyError:
            from .network import _suggest

            raise NetworkError(f"operating point has no signal {name!r}" + _suggest(name, self._values)) from None

    @property
    def names(self) -> list[str]:
        return list(self._values)

    def is_equilibrium(self, tol: float = 1e-6) -> bool:
        """True if every state's scaled rate is below ``tol`` [1/s]."""
        return self.residual <= tol

    def __repr__(self) -> str:
        state = ("given, not solved" if self.message.startswith("given") else
                 "converged" if self.converged else "NOT converged")
        return (f"<OperatingPoint of {self.network.name!r}: residual {self.residual:.3g} 1/s"
                f"{' at ' + self.worst if self.worst and self.residual > 0 else ''}, {state}>")


def _unit(spec):
    return "" if spec.unit in ("-", "") else " " + spec.unit


def _input_vector(asm, inputs, t):
    u = asm.u0.copy()
    for name, value in (inputs or {}).items():
        if name not in asm.input_index:
            from .network import _suggest

            raise InputError(f"inputs: {name!r} is not an input of network {asm.network.name!r}"
                             + _suggest(str(name), asm.input_names))
        v = value(t) if isinstance(value, Signal) or callable(value) else float(value)
        if not math.isfinite(v):
            raise InputError(f"input {name!r} is not finite ({v})")
        spec = asm.input_specs[asm.input_index[name]]
        if spec.bounds is not None and not (spec.bounds[0] <= v <= spec.bounds[1]):
            raise InputError(f"input {name!r}: value {v:g}{_unit(spec)} is outside {list(spec.bounds)}")
        if spec.values is not None and not any(abs(v - a) < 1e-12 for a in spec.values):
            raise InputError(f"input {name!r}: value {v:g} is not one of {list(spec.values)}")
        u[asm.input_index[name]] = v
    return u


def _initial_vector(asm, initial):
    from .results import Result

    if isinstance(initial, OperatingPoint):
        return initial.x.copy()
    if isinstance(initial, Result):
        return initial.states[-1].copy()
    if isinstance(initial, tuple) and len(initial) == 2 and isinstance(initial[0], Result):
        return initial[0].state_at(float(initial[1]))
    return asm.initial(initial)


def operating_point(network, inputs=None, initial=None, t: float = 0.0, solve: bool = True,
                    tol: float = 1e-10, max_time: float = 1e4, branch: str | None = None) -> OperatingPoint:
    """The steady state of ``network`` for constant inputs, or the residual of a given state.

    Parameters
    ----------
    network : netsim.Network
    inputs : dict, optional
        ``{"component.input": value}``; signals are evaluated at ``t``.
    initial : dict, array, OperatingPoint, Result or (Result, t), optional
        The initial guess (``solve=True``) or the point itself (``solve=False``).
    t : float
        Time at which signal inputs are evaluated [s].
    solve : bool
        Solve ``f(x, u) = 0`` (True) or just report the residual of ``initial``.
    tol : float
        Tolerance on the scaled residual ``max |dx/dt| / scale`` [1/s].
    max_time : float
        Longest pseudo-time of the continuation [s].
    branch : str, optional
        Solve the equilibrium of a linearization branch's smooth model (see
        :func:`linearize`) instead of the full model's. On the brake valves'
        ``"apply"`` branch that is the point a slow application ends at:
        every valve exactly at its crack point, every piston at the sliding
        balance (the edge of its stick band). The reported residual is the
        full model's, so ``op.is_equilibrium()`` says whether the point is an
        equilibrium of the real model too; ``op.branch`` remembers the branch
        and :func:`linearize` uses it by default.

    Returns
    -------
    OperatingPoint

    Notes
    -----
    The steady state is *solved*: Powell's hybrid method (MINPACK ``hybr``),
    then Levenberg-Marquardt, on the scaled residual from the guess; when that
    does not converge, a pseudo-transient continuation (the stiff integrator
    run over growing pseudo-times 1e-2, 1e-1, ... s towards the attractor)
    provides new guesses, from each of which the same is tried and, failing
    that, a minimum-norm Gauss-Newton iteration (colored finite-difference
    Jacobian, ``lstsq`` steps).
    Where the equilibria form a continuum (a closed adiabatic volume rests at
    any temperature, a piston held by static friction at any position) the
    minimum-norm steps cross it instead of wandering along it. A candidate
    that moves a definitely positive state of its guess (a pressure or mass
    above its nominal scale) by more than a factor of 10, or through zero, is
    refused. The result carries its residual, so a point that is not an
    equilibrium is never mistaken for one.
    """
    network._check_not_linked(list(inputs or {}), "operating_point inputs")
    asm = network.assemble()
    u = _input_vector(asm, inputs, t)
    x0 = _initial_vector(asm, initial)
    if branch is not None:
        _branch_components(network, branch)
    if not solve or asm.n_states == 0:
        return OperatingPoint(network, x0, u, converged=True, message="given, not solved" if not solve else "",
                              branch=branch)
    with asm.branch(branch):
        # on a branch, only a short continuation first: far from the branch's edge its
        # smooth model is far from the truth (a valve at rest would "meter" backwards)
        x, r, msg = _solve(network, asm, inputs, u, x0, tol, max_time if branch is None else min(max_time, 1.0))
    if branch is not None and r > tol:
        # start again from the full model's equilibrium (solved with continuation)
        xf = _solve(network, asm, inputs, u, x0, tol, max_time)[0]
        with asm.branch(branch):
            x, r, msg = _solve(network, asm, inputs, u, xf, tol, max_time)
    converged = r <= tol
    return OperatingPoint(network, x, u, converged=converged, branch=branch,
                          message=str(msg) if converged else f"not converged (residual {r:.3g} 1/s): {msg}")


def _branch_components(network, branch):
    """``{component: what it freezes}`` on ``branch``; an error if no component has it."""
    frozen, known = {}, set()
    for c in network.components.values():
        known |= set(type(c).branches)
        if branch in type(c).branches:
            frozen[c.name] = type(c).branches[branch]
    if not frozen:
        raise InputError(f"no component of network {network.name!r} has the linearization branch {branch!r}"
                         + (f"; branches: {sorted(known)}" if known else " (none declares branches)"))
    return frozen


def _solve(network, asm, inputs, u, x0, tol, max_time):
    """Newton (MINPACK hybr, then LM) on the scaled residual, with pseudo-transient
    continuation and minimum-norm Gauss-Newton from the continued states."""
    from scipy.optimize import root

    scale = asm.state_scale
    to_y, to_x, yscale, rates_y = _pressure_coordinates(asm)

    def resid(z):  # z: the scaled solver coordinates (pressures in place of the masses that stand for them)
        with np.errstate(all="ignore"):
            x = to_x(z * yscale)
            r = rates_y(x, asm.evaluate(x, u)) / yscale
        return np.where(np.isfinite(r), r, 1e12)

    def rx(x):
        """The largest scaled residual at the state ``x``."""
        return float(np.max(np.abs(resid(to_y(x) / yscale))))

    pattern = asm.jac_sparsity  # the structural pattern, links included

    def admissible(x, ref):
        """A solution keeps every definitely positive state of the guess (|x| above its nominal
        scale: pressures, masses, volumes) within a factor of 10 of it; a Newton step that empties
        a tank or heats an adiabatic cavity to 1e300 K reaches an 'equilibrium' that is not one."""
        pos = ref > scale
        return bool(np.all((x[pos] > 0.1 * ref[pos]) & (x[pos] < 10.0 * ref[pos])))

    def newton(x):
        # minimum-norm Gauss-Newton: on a continuum of equilibria (every closed adiabatic volume
        # rests at any temperature, a piston held by static friction at any position) it steps
        # across the continuum, not along it, from a guess near the continuum; Powell's dogleg
        # and Levenberg-Marquardt wander along it (the bobtail on the apply branch: a cavity's
        # mass moved 300-fold, another's went negative). Candidates that leave the guess's
        # physical range are refused.
        zg, rg = _min_norm_newton(resid, to_y(x) / yscale, pattern, tol)
        xg = to_x(zg * yscale)
        if admissible(xg, x):
            return xg, rg, "converged (minimum-norm Gauss-Newton)"
        return x, rx(x), "no admissible Newton solution from this guess"

    def polish(x, r, msg):
        """Powell's hybrid method, then Levenberg-Marquardt, from the best point so far."""
        sol = root(resid, to_y(x) / yscale, method="hybr", options={"xtol": 1e-13, "maxfev": 200 * (asm.n_states + 1)})
        r_h = float(np.max(np.abs(resid(sol.x))))
        xh = to_x(sol.x * yscale)
        if r_h < r and admissible(xh, x):
            x, r, msg = xh, r_h, sol.message
        if r > tol:
            lm = root(resid, to_y(x) / yscale, method="lm",
                      options={"xtol": 1e-14, "ftol": 1e-14, "maxiter": 100 * (asm.n_states + 1)})
            r_lm = float(np.max(np.abs(resid(lm.x))))
            xl = to_x(lm.x * yscale)
            if r_lm < r and admissible(xl, x):
                x, r, msg = xl, r_lm, lm.message
        return x, r, msg

    x, r, msg = polish(x0, rx(x0), "no admissible Newton solution from the guess")
    if r > tol:
        # pseudo-transient continuation from the guess, Gauss-Newton from each continued state
        xt = x0.copy()
        horizon = 1e-2
        while horizon <= max_time and r > tol:
            try:
                res = network.simulate(t_end=horizon, output_step=horizon, inputs={k: u[asm.input_index[k]]
                                                                                    for k in (inputs or {})},
                                       initial=xt, rtol=1e-8, atol=1e-10)
                xt = res.states[-1]
            except SolverError:
                break
            xn, rn, mn = polish(xt, rx(xt), "no admissible Newton solution from this guess")
            if rn > tol:
                xg, rg, mg = newton(xt)
                if rg < rn:
                    xn, rn, mn = xg, rg, mg
            if rn < r:
                x, r, msg = xn, rn, mn
            horizon *= 10.0
    if r > tol:
        x, r, msg = polish(x, r, msg)
    if r <= tol and str(msg).startswith("no admissible"):
        msg = "converged"
    return x, r, msg


def _pressure_coordinates(asm):
    """``(to_y, to_x, yscale, rates_y)``: the coordinates the operating-point solver
    works in. A volume whose state is its mass (an isentropic volume, an
    isothermal chamber or piston cavity: :func:`netsim.gas.mass_is_state`)
    is solved for in its pressure (scale 1e5 Pa) instead, so that the Newton
    steps are those of the pressure formulation: on a continuum of
    equilibria (a piston held by static friction anywhere in its band) a
    step at fixed mass moves the pressure with the stroke and lands at
    another point of the continuum than the same step at fixed pressure
    does, which a linearization at a friction kink is sensitive to. The
    root (the equilibrium) is the same in both coordinates. Identity when
    the network has no such volume. ``rates_y(x, dx)`` turns the rates
    ``dx`` at ``x`` into the solver's residual rows: dp/dt = sum_k dp/ds_k
    ds_k/dt over the component's states s_k the pressure depends on (central
    differences of the pressure function), so the residual is the pressure
    formulation's too (the same roots: a nonsingular combination of the
    rates)."""
    items = asm.mass_state_pressures()
    scale = asm.state_scale
    if not items:
        return (lambda x: x), (lambda y: y), scale, (lambda x, dx: dx)
    yscale = scale.copy()
    idx = asm.state_index
    owned = []
    x0 = asm.x0
    for j, c, pname in items:
        yscale[j] = 1e5
        own = [(s.name, idx[f"{c.name}.{s.name}"]) for s in c.state_specs()]
        base = {s: x0[k] for s, k in own}
        p0 = c.pressure_of_mass_state(pname, base)
        deps = []
        for s, k in own:  # the states the pressure depends on (the mass; a stroke)
            h = 1e-6 * max(abs(x0[k]), scale[k])
            if c.pressure_of_mass_state(pname, {**base, s: x0[k] + h}) != p0:
                deps.append((s, k))
        owned.append((j, c, pname, own, deps))

    def to_y(x):
        y = np.array(x, dtype=float)
        for j, c, pname, own, _ in owned:
            y[j] = c.pressure_of_mass_state(pname, {s: x[k] for s, k in own})
        return y

    def to_x(y):
        x = np.array(y, dtype=float)
        for j, c, pname, own, _ in owned:
            with np.errstate(all="ignore"):
                x[j] = c.mass_for_pressure(pname, y[j], {s: x[k] for s, k in own})[1]
        return x

    def rates_y(x, dx):
        out = np.array(dx, dtype=float)
        for j, c, pname, own, deps in owned:
            st = {s: x[k] for s, k in own}
            rate = 0.0
            for s, k in deps:
                h = 1e-6 * max(abs(x[k]), scale[k])
                dp = (c.pressure_of_mass_state(pname, {**st, s: x[k] + h})
                      - c.pressure_of_mass_state(pname, {**st, s: x[k] - h})) / (2.0 * h)
                rate += dp * dx[k]
            out[j] = rate
        return out

    return to_y, to_x, yscale, rates_y


def _norm(r):
    with np.errstate(over="ignore", invalid="ignore"):
        n = float(np.linalg.norm(r))
    return n if np.isfinite(n) else np.inf


def _min_norm_newton(fun, z0, pattern, tol, max_iter: int = 40):
    """Damped Gauss-Newton with minimum-norm steps (``lstsq``) for ``fun(z) = 0``.

    The Jacobian comes from forward differences over the column groups of the
    structural ``pattern``. Where the Jacobian is singular (a continuum of
    solutions) the minimum-norm step moves only across the continuum, so the
    iteration ends on the solution nearest the start. Returns ``(z, max|fun(z)|)``.
    """
    from .solver import color_columns

    pattern = pattern.tocsc()
    color, n_colors = color_columns(pattern)
    groups = [np.flatnonzero(color == c) for c in range(n_colors)]
    rows_of = [pattern.indices[pattern.indptr[j]:pattern.indptr[j + 1]] for j in range(pattern.shape[1])]
    z = np.array(z0, dtype=float)
    r = fun(z)
    best = float(np.max(np.abs(r)))
    for _ in range(max_iter):
        if best <= tol:
            break
        h = 1e-7 * np.maximum(1.0, np.abs(z))
        jac = np.zeros((r.size, z.size))
        for cols in groups:
            dz = np.zeros_like(z)
            dz[cols] = h[cols]
            dr = fun(z + dz) - r
            for c in cols:
                jac[rows_of[c], c] = dr[rows_of[c]] / h[c]
        step = np.linalg.lstsq(jac, -r, rcond=1e-12)[0]
        if not np.all(np.isfinite(step)):
            break
        lam, norm0, accepted = 1.0, _norm(r), False
        while lam > 1e-4:
            zn = z + lam * step
            rn = fun(zn)
            if _norm(rn) < norm0:
                accepted = True
                break
            lam *= 0.25
        if not accepted:
            break
        z, r = zn, rn
        best = float(np.max(np.abs(r)))
    return z, best


def _names_check(asm, names, what, allowed):
    for n in names:
        if n not in allowed:
            from .network import _suggest

            raise NetworkError(f"{what}: {n!r} is not a signal of network {asm.network.name!r}" + _suggest(n, allowed))


def linearize(network, inputs, outputs, at=None, rel_step: float = 1e-6, kink_tol: float = 1e-2,
              name: str | None = None, branch=_FROM_AT):
    """Linear state-space model ``dx = A dx + B du``, ``dy = C dx + D du`` around ``at``.

    Parameters
    ----------
    network : netsim.Network
    inputs : list of str
        Continuous inputs, ``"component.input"``.
    outputs : list of str
        Signals (states, variables or inputs), ``"component.variable"``.
    at : OperatingPoint, optional
        The point; by default the steady state with default inputs.
    rel_step : float
        Relative finite-difference step (times ``max(|x_j|, scale_j)``).
    kink_tol : float
        Relative difference of the one-sided slopes above which a column is
        reported as crossing a non-smooth point.
    name : str, optional
        Name of the returned system (default: the network's).
    branch : str or None, optional
        Linearize one branch of the non-smooth model instead of the model
        itself (default: the branch ``at`` was solved on, if any; ``None``:
        the full model): every component that declares ``branch`` in its
        ``branches`` replaces its non-smooth terms by their smooth
        continuation on that side (for the brake valves: ``"apply"``, the
        inlets metering and the pistons sliding; ``"release"``, the exhausts
        metering). Use it at a point that lies on the branch's edge, for
        example the end of a slow application: there the one-sided model is
        exact to first order for motions along the branch, while the full
        model has no small-signal gain inside its dead bands.

    Returns
    -------
    control.StateSpace
        With states, inputs and outputs named as in :func:`control_name`;
        ``sys.operating_point`` is ``at``, ``sys.netsim_warnings`` lists the
        warnings issued and ``sys.frozen`` maps each component on the
        ``branch`` to what its branch freezes.

    Notes
    -----
    Non-smooth terms are handled as follows. Without ``branch``, central
    differences average the two one-sided slopes at a kink and a
    :class:`LinearizationWarning` names the state; inputs with no effect (a
    lapped valve inside its dead band, a piston held by static friction) are
    reported as meaningless. With ``branch``, the components listed in
    ``sys.frozen`` are linearized on that branch; components without it (for
    example a check valve) keep their full model.
    """
    import control

    asm = network.assemble()
    inputs, outputs = list(inputs), list(outputs)
    network._check_not_linked(inputs, "linearize inputs")
    _names_check(asm, inputs, "linearize inputs", asm.input_index)
    for n in inputs:
        spec = asm.input_specs[asm.input_index[n]]
        if spec.values is not None:
            raise InputError(f"linearize: input {n!r} is discrete ({list(spec.values)}); linearize a continuous "
                             f"input (a valve opening, a pedal travel, a duty ratio)")
    if at is None:
        at = operating_point(network)
    if not isinstance(at, OperatingPoint):
        raise InputError(f"linearize: at= must be an OperatingPoint (network.operating_point(...)), not {type(at).__name__}")
    if at.network is not network:
        raise InputError("linearize: the operating point belongs to another network")
    if branch is _FROM_AT:
        branch = at.branch
    frozen = _branch_components(network, branch) if branch is not None else {}
    x, u = at.x, at.u
    n, m = asm.n_states, len(inputs)
    hx = rel_step * np.maximum(np.abs(x), asm.state_scale)
    uidx = [asm.input_index[k] for k in inputs]
    hu = np.array([rel_step * max(abs(u[i]), 1.0) for i in uidx])
    # one-sided stencils that respect input bounds
    fwd_u = np.ones(m)
    bwd_u = np.ones(m)
    for k, i in enumerate(uidx):
        b = asm.input_specs[i].bounds
        if b is not None:
            if u[i] + hu[k] > b[1]:
                fwd_u[k] = 0.0
            if u[i] - hu[k] < b[0]:
                bwd_u[k] = 0.0
    # batch: base, +x_j, -x_j, +u_k, -u_k
    N = 1 + 2 * n + 2 * m
    X = np.repeat(x[None, :], N, axis=0)
    U = np.repeat(u[None, :], N, axis=0)
    for j in range(n):
        X[1 + j, j] += hx[j]
        X[1 + n + j, j] -= hx[j]
    for k, i in enumerate(uidx):
        U[1 + 2 * n + k, i] += hu[k] * fwd_u[k]
        U[1 + 2 * n + m + k, i] -= hu[k] * bwd_u[k]
    with np.errstate(all="ignore"), asm.branch(branch):
        F, outs = asm.evaluate(X, U, want_outputs=True)
    state_pos = asm.state_index
    Y = np.empty((N, len(outputs)))
    for c, name_ in enumerate(outputs):
        if name_ in state_pos:
            Y[:, c] = X[:, state_pos[name_]]
        elif name_ in asm.input_index:
            Y[:, c] = U[:, asm.input_index[name_]]
        elif name_ in outs:
            Y[:, c] = outs[name_]
        else:
            _names_check(asm, [name_], "linearize outputs", set(state_pos) | set(asm.input_index) | set(outs))
    G = np.hstack([F, Y])  # rows: points; columns: f then y
    base = G[0]
    msgs = []

    def slopes(p, q, h, wf, wb):
        up, dn = G[p] - base, base - G[q]
        denom = h * (wf + wb)
        central = (G[p] - G[q]) / denom
        return central, (up / (h * wf) if wf else None), (dn / (h * wb) if wb else None)

    J = np.zeros((n + len(outputs), n + m))
    for j in range(n):
        c, sf, sb = slopes(1 + j, 1 + n + j, hx[j], 1.0, 1.0)
        J[:, j] = c
        if _kink(sf, sb, kink_tol):
            msgs.append(f"state {asm.state_names[j]}: one-sided slopes differ (a non-smooth point: "
                        f"valve seat, stop, friction or flow-regime switch); the mean slope is used")
    for k in range(m):
        c, sf, sb = slopes(1 + 2 * n + k, 1 + 2 * n + m + k, hu[k], fwd_u[k], bwd_u[k])
        J[:, n + k] = c
        if _kink(sf, sb, kink_tol):
            msgs.append(f"input {inputs[k]}: one-sided slopes differ (a non-smooth point); the mean slope is used")
    A, B = J[:n, :n], J[:n, n:]
    C, D = J[n:, :n], J[n:, n:]
    for k in range(m):
        if not np.any(np.abs(B[:, k]) * hu[k] > 1e-12 * asm.state_scale) and not np.any(D[:, k]):
            msgs.append(f"input {inputs[k]} has no small-signal effect at this operating point (a closed or "
                        f"lapped valve, a saturated input): the linear model is meaningless for it")
    if not at.is_equilibrium(1e-6):
        msgs.append(f"the operating point is not an equilibrium (residual {at.residual:.3g} 1/s at {at.worst}): "
                    f"the model is a linearization along a trajectory")
    for msg in msgs:
        warnings.warn(f"{network.name}: {msg}", LinearizationWarning, stacklevel=2)
    sys = control.ss(A, B, C, D,
                     states=_control_names(asm.state_names, "states"),
                     inputs=_control_names(inputs, "inputs"),
                     outputs=_control_names(outputs, "outputs"),
                     name=name or network.name)
    sys.operating_point = at
    sys.netsim_warnings = msgs
    sys.branch = branch
    sys.frozen = frozen
    sys.state_scale = asm.state_scale.copy()  # nominal magnitudes, used by analysis.reduce to scale
    return sys


def _kink(sf, sb, tol):
    if sf is None or sb is None:
        return False
    scale = np.maximum(np.abs(sf), np.abs(sb))
    big = scale > 1e-9 * (np.max(scale) if scale.size else 0.0) + 1e-300
    return bool(np.any(np.abs(sf - sb)[big] > tol * scale[big]))


def to_control(network, inputs, outputs, name: str | None = None):
    """The network as a python-control nonlinear I/O system (``control.nlsys``).

    Parameters
    ----------
    network : netsim.Network
    inputs : list of str
        Inputs exposed to python-control (the others keep their defaults).
    outputs : list of str
        Signals exposed as outputs (states, variables or inputs).
    name : str, optional
        System name (default: the network's).

    Returns
    -------
    control.NonlinearIOSystem
        States, inputs and outputs named with :func:`control_name`; usable with
        ``control.input_output_response`` (pass ``solve_ivp_method="BDF"``:
        the model is stiff), ``control.find_operating_point`` and
        ``control.interconnect``.
    """
    import control

    asm = network.assemble()
    inputs, outputs = list(inputs), list(outputs)
    network._check_not_linked(inputs, "to_control inputs")
    _names_check(asm, inputs, "to_control inputs", asm.input_index)
    allowed = set(asm.state_index) | set(asm.input_index) | set(asm.variable_names)
    _names_check(asm, outputs, "to_control outputs", allowed)
    uidx = np.array([asm.input_index[k] for k in inputs], dtype=np.intp)
    u0 = asm.u0.copy()

    def full_u(u):
        uf = u0.copy()
        uf[uidx] = np.asarray(u, dtype=float).reshape(-1)[: len(uidx)]
        return uf

    def updfcn(t, x, u, params):
        return asm.rhs(t, np.asarray(x, dtype=float), full_u(u))

    state_out = [asm.state_index.get(o) for o in outputs]

    def outfcn(t, x, u, params):
        x = np.asarray(x, dtype=float)
        uf = full_u(u)
        y = np.empty(len(outputs))
        need = [i for i, s in enumerate(state_out) if s is None]
        outs = asm.evaluate(x, uf, want_outputs=True)[1] if need else {}
        for i, o in enumerate(outputs):
            if state_out[i] is not None:
                y[i] = x[state_out[i]]
            elif o in asm.input_index:
                y[i] = uf[asm.input_index[o]]
            else:
                y[i] = outs[o]
        return y

    return control.nlsys(updfcn, outfcn,
                         states=_control_names(asm.state_names, "states"),
                         inputs=_control_names(inputs, "inputs"),
                         outputs=_control_names(outputs, "outputs"),
                         name=name or network.name)
