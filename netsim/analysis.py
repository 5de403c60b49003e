"""Controller-analysis helpers on linearized networks, thin wrappers of python-control.

``bode`` and ``margins`` return python-control's own data and draw its plots
with matplotlib; ``reduce`` truncates a model to its dominant part by
balanced truncation (python-control ``balred``, SLICOT) or modal truncation,
and reports what it dropped.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import math

import numpy as np

__all__ = ["bode", "meaningful_band", "margins", "reduce", "Reduction", "dominant_poles", "bandwidth", "dc_gain", "scaled"]


def _save(fig, path):
    if path is not None:
        fig.savefig(path, dpi=120)


def scaled(lin):
    """The same input-output model on states divided by their nominal scale.

    ``z_j = x_j / s_j`` with ``s = lin.state_scale`` (1e5 Pa for a pressure,
    1e-2 m for a stroke): ``A_z = S^-1 A S``, ``B_z = S^-1 B``, ``C_z = C S``.
    The transfer function is unchanged, but the numbers are: python-control
    evaluates ``C (sI - A)^-1 B`` by a linear solve, which on a model with
    pressures in Pa beside strokes in m and a few poles at the origin (closed
    volumes, pistons held by friction) loses every digit at low frequency.
    :func:`bode`, :func:`bandwidth` and :func:`margins` use it; call it before
    python-control's own frequency tools on a netsim model. A model without
    ``state_scale`` is returned as it is.

    Examples
    --------
    >>> import control as ct, numpy as np
    >>> sys = ct.ss([[-1.0, 1e5], [0.0, -2.0]], [[0.0], [1e-5]], [[1.0, 0.0]], [[0.0]])
    >>> sys.state_scale = np.array([1e5, 1.0])
    >>> z = scaled(sys)
    >>> float(np.real(z(0.0))), float(np.real(sys(0.0)))
    (0.5, 0.5)
    """
    import control

    S = getattr(lin, "state_scale", None)
    if S is None or not isinstance(lin, control.StateSpace) or np.size(S) != lin.nstates:
        return lin
    S = np.asarray(S, dtype=float)
    out = control.ss(lin.A * S[None, :] / S[:, None], lin.B / S[:, None], lin.C * S[None, :], lin.D,
                     states=list(lin.state_labels), inputs=list(lin.input_labels),
                     outputs=list(lin.output_labels), name=lin.name)
    out.state_scale = np.ones_like(S)
    for attr in ("operating_point", "netsim_warnings", "branch", "frozen"):
        if hasattr(lin, attr):
            setattr(out, attr, getattr(lin, attr))
    return out


def meaningful_band(lin, floor: float = 1e-4, n: int = 600) -> tuple[float, float]:
    """Frequencies [rad/s] worth plotting for a netsim linearization: from 1 %
    of the slowest nonzero pole to where the gain has fallen ``floor`` below
    its low-frequency value (80 dB by default), at most 1e6 rad/s.

    The matrices come from finite differences with steps of 1e-6 of each
    state's scale, so a response more than about 1e-4 below the DC gain is
    round-off of those differences, not the model (on the seed rig it is noise
    above about 5e3 rad/s).

    >>> import control as ct
    >>> lo, hi = meaningful_band(ct.ss([[-10.0]], [[10.0]], [[1.0]], [[0.0]]))
    >>> round(lo, 3), round(hi / 1e5, 1)
    (0.1, 1.0)
    """
    import control

    p = np.abs(np.asarray(lin.poles()))
    p = p[p > 1e-6 * max(1.0, float(p.max()) if p.size else 1.0)]
    lo = 0.01 * float(p.min()) if p.size else 1e-2
    w = np.logspace(np.log10(lo), 6, n)
    mag = np.abs(np.asarray(control.frequency_response(scaled(lin), w).complex)).reshape(-1, n).max(axis=0)
    ref = float(mag[0])
    if not np.isfinite(ref) or ref == 0.0:
        return lo, 1e6
    below = np.nonzero(mag < floor * ref)[0]
    return lo, float(w[below[0]]) if below.size else 1e6


def bode(lin, omega=None, path=None, title=None, units=None, **plot_kw):
    """Frequency response and Bode plot of a linear model.

    Parameters
    ----------
    lin : control.StateSpace or control.TransferFunction
    omega : array, optional
        Frequencies [rad/s]; by default 500 points over :func:`meaningful_band`
        for a state-space model (python-control's choice for others).
    path : str or Path, optional
        Save the figure there.
    title : str, optional
        Figure title.
    units : (str, str), optional
        The input's and the output's unit, e.g. ``("-", "Pa")``: the magnitude
        axis is then labelled ``|G| [Pa per -]`` (python-control's own label
        has no unit).
    **plot_kw
        Passed to ``control.bode_plot``.

    Returns
    -------
    control.FrequencyResponseData
        python-control's frequency response (``.magnitude``, ``.phase``, ``.omega``).
    """
    import control
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    if omega is None and isinstance(lin, control.StateSpace) and lin.nstates:
        lo, hi = meaningful_band(lin)
        omega = np.logspace(np.log10(lo), np.log10(hi), 500)
    resp = control.frequency_response(scaled(lin), omega)
    cplt = control.bode_plot(resp, title=title, **plot_kw)
    fig = cplt.figure if hasattr(cplt, "figure") else None
    axes = getattr(cplt, "axes", None)
    if units is not None and axes is not None:
        u_in, u_out = units
        axes[0, 0].set_ylabel(f"|G| [{u_out} per {'unit' if u_in in ('-', '') else u_in}]")
        axes[-1, 0].set_xlabel("frequency [rad/s]")
    if fig is not None:
        _save(fig, path)
    return resp


_TF_MAX_STATES = 6  # margins: transfer-function path up to this order, frequency response beyond


def margins(loop, path=None, title=None):
    """Gain and phase margins of an open loop ``L(s)``, with the Bode plot.

    Parameters
    ----------
    loop : control.LTI
        The loop transfer function (plant times controller), SISO.
    path : str or Path, optional
        Save the Bode plot with the margins marked there.
    title : str, optional

    Returns
    -------
    dict
        ``gain_margin`` [-] (absolute, inf if none), ``phase_margin`` [deg],
        ``gain_crossover`` [rad/s] (where |L| = 1), ``phase_crossover`` [rad/s]
        (where the phase is -180 deg), ``stability_margin`` (the smallest
        distance of the Nyquist curve to -1), from ``control.stability_margins``.
    """
    import control
    import matplotlib

    loop = scaled(loop)
    if isinstance(loop, control.StateSpace) and loop.ninputs == 1 and loop.noutputs == 1:
        # python-control's state-space path can report a spurious phase crossover
        # at 0 rad/s from round-off; its transfer-function path does not, but its
        # polynomials are ill conditioned beyond a few states (issue 14: a 19-state
        # hosed rig gave a phase margin of 59.8 deg by ss2tf, 46.6 deg from its
        # frequency response), so above 6 states use the response on a fine grid
        loop = control.ss2tf(loop) if loop.nstates <= _TF_MAX_STATES else \
            control.frd(loop, np.logspace(-4, 6, 20000), name=loop.name or "loop")
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(loop)
    if np.isfinite(wpc) and wpc <= 0.0:
        # a phase crossover at exactly 0 rad/s is round-off (the phase of a real loop at 0 is a
        # multiple of 90 deg; with an integrator |L(0)| is infinite): the gain margin of the
        # crossovers above 0, or none
        gms, _, _, wpcs, _, _ = control.stability_margins(loop, returnall=True)
        keep = [(float(g), float(w)) for g, w in zip(np.atleast_1d(gms), np.atleast_1d(wpcs)) if w > 0.0]
        gm, wpc = min(keep, key=lambda gw: abs(math.log(gw[0]))) if keep else (math.inf, math.nan)
    out = {"gain_margin": float(gm), "phase_margin": float(pm), "stability_margin": float(sm),
           "phase_crossover": float(wpc), "gain_crossover": float(wgc)}
    if path is not None:
        matplotlib.use("Agg", force=False)
    cplt = control.bode_plot(loop, display_margins=True, title=title)
    if hasattr(cplt, "figure"):
        _save(cplt.figure, path)
    return out


def dominant_poles(lin, n=None):
    """Poles sorted by decreasing dominance (slowest first: smallest |Re|) [rad/s]."""
    p = np.asarray(lin.poles())
    order = np.argsort(np.abs(p.real) + 1e-12 * np.abs(p.imag))
    p = p[order]
    return p if n is None else p[:n]


def dc_gain(lin, tol: float = 1e-9) -> np.ndarray:
    """Steady-state gain ``dy/du`` of a linear model, shape ``(outputs, inputs)``.

    Unlike ``control.dcgain`` (``D - C A^-1 B``), this also works when ``A``
    is singular because of modes the inputs cannot excite: a piston held by
    static friction can rest anywhere, so its position is an integrator with
    no input (``dx/dt = v``, ``dv/dt = -v/tau``). The steady state solves
    ``A dx = -B du`` in the least-squares sense on states scaled by
    ``lin.state_scale``; the answer is unique if the outputs do not see the
    null space of ``A``. Without ``state_scale`` (a sub-system ``lin[i, j]``,
    a model from elsewhere) the states are scaled by balancing ``A``
    (``scipy.linalg.matrix_balance``).

    Returns
    -------
    numpy.ndarray
        The gains; ``inf`` (with a ``RuntimeWarning``) where an input drives an
        integrator or an output sees a free steady-state direction.

    Examples
    --------
    >>> import control as ct
    >>> sys = ct.ss([[0.0, 0.0], [0.0, -2.0]], [[0.0], [1.0]], [[0.0, 3.0]], [[0.0]])
    >>> dc_gain(sys)            # control.dcgain(sys) would be nan or inf
    array([[1.5]])
    """
    import warnings

    if not all(hasattr(lin, k) for k in ("A", "B", "C", "D")):
        raise TypeError(f"dc_gain: expected a state-space model (control.StateSpace), not {type(lin).__name__}")
    A, B, C, D = (np.asarray(m, dtype=float) for m in (lin.A, lin.B, lin.C, lin.D))
    n = A.shape[0]
    S = getattr(lin, "state_scale", None)
    if S is None or np.size(S) != n:  # no nominal magnitudes (a sub-system, a foreign model): balance A
        from scipy.linalg import matrix_balance

        S = np.diag(matrix_balance(A, permute=False, separate=False)[1]) if n else np.ones(0)
    S = np.asarray(S, dtype=float)
    Az, Bz, Cz = A * S[None, :] / S[:, None], B / S[:, None], C * S[None, :]
    U, sv, Vt = np.linalg.svd(Az)
    big = sv > tol * (sv[0] if sv.size else 0.0)
    null = Vt[~big].T                                     # free steady-state directions
    z = -(Vt[big].T @ ((U[:, big].T @ Bz) / sv[big, None]))
    out = Cz @ z + D
    resid = np.linalg.norm(Az @ z + Bz, axis=0) / np.maximum(np.linalg.norm(Bz, axis=0), 1e-300)
    seen = np.linalg.norm(Cz @ null, axis=1) if null.size else np.zeros(C.shape[0])
    bad_in = resid > 1e-6
    bad_out = seen > 1e-6 * np.maximum(np.linalg.norm(Cz, axis=1), 1e-300)
    if bad_in.any() or bad_out.any():
        warnings.warn("dc_gain: an input drives an integrator or an output sees a free steady state; "
                      "those gains are inf", RuntimeWarning, stacklevel=2)
        out[:, bad_in] = np.inf
        out[bad_out, :] = np.inf
    return out


def bandwidth(lin, drop_db=-3.0):
    """Frequency [rad/s] where the gain of a SISO model first falls ``drop_db``
    below its DC value; inf if it never does within 1e6 rad/s.

    ``lin`` is a ``control.StateSpace`` (DC gain by :func:`dc_gain`, which
    copes with unexcited integrators) or a ``control.TransferFunction``
    (``control.dcgain``).

    >>> import control as ct
    >>> round(bandwidth(ct.tf([10.0], [1.0, 10.0])), 3)      # pole at 10 rad/s: -3 dB (not -3.01 dB) just below
    9.976
    """
    import control

    if all(hasattr(lin, k) for k in ("A", "B", "C", "D")):
        g0 = abs(float(dc_gain(lin)[0, 0]))
    else:  # a transfer function (e.g. a closed loop from control.feedback of TFs): no hidden states
        g0 = abs(float(np.real(np.asarray(control.dcgain(lin))).reshape(-1)[0]))
    if not np.isfinite(g0) or g0 == 0.0:
        raise ValueError("no bandwidth: the DC gain is zero or infinite")
    target = g0 * 10.0 ** (drop_db / 20.0)
    w = np.logspace(-3, 6, 2000)
    lin = scaled(lin)
    mag = np.abs(np.asarray(control.frequency_response(lin, w).complex).reshape(-1))
    below = np.nonzero(mag < target)[0]
    if below.size == 0:
        return float("inf")
    k = int(below[0])
    if k == 0:
        return float(w[0])
    lo, hi = np.log(w[k - 1]), np.log(w[k])
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if abs(complex(lin(1j * np.exp(mid)))) < target:
            hi = mid
        else:
            lo = mid
    return float(np.exp(0.5 * (lo + hi)))


@dataclass
class Reduction:
    """A reduced model and what it left out.

    ``model`` is the reduced ``control.StateSpace``; ``method`` is
    ``"balanced"`` or ``"modal"``; for balanced truncation ``hankel`` holds the
    Hankel singular values and ``error_bound`` the H-infinity bound
    ``2 * sum(dropped Hankel values)``; for modal truncation ``dropped_poles``
    lists the discarded modes and ``error_bound`` is the measured peak error
    of the frequency response on a log grid (no a-priori bound exists).
    """

    model: object
    method: str
    order: int
    error_bound: float
    kept_poles: np.ndarray
    dropped_poles: np.ndarray = field(default_factory=lambda: np.zeros(0))
    hankel: np.ndarray = field(default_factory=lambda: np.zeros(0))


def reduce(lin, order: int, method: str = "balanced") -> Reduction:
    """Reduce a linear model to ``order`` states.

    Parameters
    ----------
    lin : control.StateSpace
        The full model; ``"balanced"`` needs it stable, without poles at the
        origin (a ``ValueError`` says how many there are and what to do).
    order : int
        States to keep, 1 <= order <= lin.nstates.
    method : {"balanced", "modal"}
        Balanced truncation (``control.balred``, an a-priori error bound) or
        modal truncation (keep the ``order`` slowest modes, DC gain matched by
        a static correction of the dropped fast modes).

    Returns
    -------
    Reduction
    """
    import control

    n = lin.nstates
    if not (1 <= int(order) <= n):
        raise ValueError(f"reduce: order must be in [1, {n}], not {order}")
    order = int(order)
    scale = getattr(lin, "state_scale", None)
    if scale is not None and len(scale) == n:
        # states in Pa beside states in m: work on x / scale (a similarity
        # transform, same transfer function) so the Gramians are well conditioned
        s = np.asarray(scale, dtype=float)
        lin = control.ss(lin.A * s[None, :] / s[:, None], lin.B / s[:, None], lin.C * s[None, :], lin.D,
                         inputs=lin.input_labels, outputs=lin.output_labels, name=lin.name)
    if method == "balanced":
        p = np.asarray(lin.poles())
        tol = 1e-9 * max(1.0, float(np.max(np.abs(p))) if p.size else 1.0)
        n_origin, n_unstable = int(np.sum(np.abs(p) < tol)), int(np.sum((np.abs(p) >= tol) & (p.real > tol)))
        hint = ("; remove modes the input does not excite first, e.g. control.minreal(analysis.scaled(lin)), "
                "or use method='modal' (at a dead end with no through-flow, the adiabatic temperatures of "
                "closed volumes and line nodes are such modes)")
        if n_origin or n_unstable:
            raise ValueError(f"reduce: balanced truncation needs a stable model; this one has {n_origin} "
                             f"poles at the origin and {n_unstable} with Re > 0" + hint)
        with np.errstate(invalid="ignore"):
            hsv = np.real(np.asarray(control.hsvd(lin)))
        if not np.all(np.isfinite(hsv)):
            raise ValueError("reduce: the Hankel singular values are not finite (ill-conditioned Gramians)" + hint)
        red = control.balred(lin, order, method="truncate")
        bound = float(2.0 * np.sum(hsv[order:]))
        red = control.ss(red.A, red.B, red.C, red.D, inputs=lin.input_labels, outputs=lin.output_labels,
                         name=f"{lin.name}_r{order}")
        return Reduction(red, "balanced", order, bound, dominant_poles(red), hankel=hsv)
    if method == "modal":
        w, V = np.linalg.eig(lin.A)
        idx = np.argsort(np.abs(w.real))
        keep, drop = idx[:order], idx[order:]
        # keep complex-conjugate pairs together
        keep = list(keep)
        for k in list(keep):
            if abs(w[k].imag) > 0:
                conj = np.argmin(np.abs(w - np.conj(w[k])))
                if conj not in keep:
                    raise ValueError(f"reduce: order {order} splits a complex pole pair; use {order + 1}")
        Vi = np.linalg.inv(V)
        Ak = np.diag(w[keep])
        Bk = Vi[keep] @ lin.B
        Ck = lin.C @ V[:, keep]
        # static correction: the dropped stable modes contribute -C V A^-1 V^-1 B at DC
        Dk = lin.D.astype(complex)
        if len(drop):
            wd = w[drop]
            if np.any(np.abs(wd) < 1e-12):
                raise ValueError("reduce: a dropped mode is an integrator; increase the order")
            Dk = Dk - lin.C @ V[:, drop] @ np.diag(1.0 / wd) @ Vi[drop] @ lin.B
        # to a real realization
        T = _real_basis(w[keep])
        Ti = np.linalg.inv(T)
        Ar, Br, Cr = (Ti @ Ak @ T).real, (Ti @ Bk).real, (Ck @ T).real
        red = control.ss(Ar, Br, Cr, Dk.real, inputs=lin.input_labels, outputs=lin.output_labels,
                         name=f"{lin.name}_m{order}")
        om = np.logspace(-2, 5, 400)
        err = np.max(np.abs(control.frequency_response(lin, om).complex - control.frequency_response(red, om).complex))
        return Reduction(red, "modal", order, float(err), w[keep], dropped_poles=w[drop])
    raise ValueError(f"reduce: method must be 'balanced' or 'modal', not {method!r}")


def _real_basis(w):
    """Columns turning diag(w) (conjugate pairs adjacent or not) into a real block form."""
    n = len(w)
    T = np.zeros((n, n), dtype=complex)
    used = set()
    col = 0
    for i in range(n):
        if i in used:
            continue
        if abs(w[i].imag) < 1e-12 * max(1.0, abs(w[i])):
            T[i, col] = 1.0
            used.add(i)
            col += 1
        else:
            j = next(k for k in range(n) if k not in used and k != i and abs(w[k] - np.conj(w[i])) < 1e-9 * max(1.0, abs(w[i])))
            T[i, col], T[j, col] = 1.0, 1.0
            T[i, col + 1], T[j, col + 1] = 1j, -1j
            used.update((i, j))
            col += 2
    return T
