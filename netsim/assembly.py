"""Assembly: components grouped by kernel type into one flat ODE.

The state vector is the concatenation of the groups' blocks; inside a block
the layout is state-major (all instances' first state, then the second ...),
so a kernel sees each state as one contiguous array over its instances.

One right-hand-side call runs, for every group, three array kernels:

1. ``node_state``: volume-owning groups write pressure and temperature of their
   nodes into the node arrays;
2. ``port_flows``: flow groups read their ports' node states and return the
   mass and enthalpy flow into themselves through each port; all flows are
   summed into the nodes with one ``bincount``;
3. ``derivatives``: every group computes its state derivatives.

The Jacobian sparsity follows from the graph and the components' declarations
(:meth:`Assembly._sparsity`): by default a component's derivatives depend on
its own states, on its neighbours' and, through a flow element, on the
volumes two connections away; spatially resolved components (lines) declare
banded patterns.
"""

from __future__ import annotations

import threading
from contextlib import contextmanager

import numpy as np
import scipy.sparse as sp

from .component import Group
from .errors import InputError, NetworkError

__all__ = ["Assembly", "StateDict"]


class StateDict(dict):
    """The ``x`` a kernel receives: the group's states by name (views of the
    flat state vector), plus :meth:`block` for kernels whose states form
    arrays of their own (a line's node pressures)."""

    __slots__ = ("_flat", "_lo", "_n", "_memo")

    def memo(self, key, fn, *args):
        """``fn(*args)``, computed once per evaluation: the kernels of one
        evaluation share their group's ``x``, and between them ``x``, ``u`` and
        the port states are fixed, so a value that depends only on those (a
        valve's seat areas, needed by ``port_flows`` and ``derivatives``) can
        be reused."""
        m = self._memo
        if key not in m:
            m[key] = fn(*args)
        return m[key]

    def block(self, start: int, stop: int) -> np.ndarray:
        """States ``start .. stop-1`` (positions in the group's
        ``state_names``) as one ``(..., n_instances, stop - start)`` view."""
        n = self._n
        b = self._flat[..., self._lo + start * n: self._lo + stop * n]
        return b.reshape(b.shape[:-1] + (stop - start, n)).swapaxes(-1, -2)


def _states(x, names, lo, n):
    d = StateDict(names)
    d._flat, d._lo, d._n, d._memo = x, lo, n, {}
    return d


class Assembly:
    """The flat model of a validated :class:`~netsim.Network`.

    Attributes
    ----------
    state_names, state_units : tuple of str
        ``"component.state"`` names and SI units, in vector order.
    state_scale : ndarray
        Nominal magnitude of each state (for tolerances and scaling).
    x0 : ndarray
        Initial state from the components' parameters.
    input_names : tuple of str
        ``"component.input"`` of every declared input, in vector order.
    u0 : ndarray
        Default input values.
    """

    def __init__(self, network):
        self.network = network
        comps = list(network._components.values())
        # --- groups by kernel key, in order of first appearance
        by_key: dict = {}
        for c in comps:
            by_key.setdefault(c.kernel_key(), []).append(c)
        self.groups: list[Group] = []
        offset = 0
        for key, members in by_key.items():
            g = Group(cls=type(members[0]), key=key, components=members,
                      state_names=tuple(s.name for s in members[0].state_specs()))
            g.offset = offset
            offset += g.size
            self.groups.append(g)
        self.n_states = offset

        # --- state names, units, scales, initial values (vector order)
        names, units, scales = [None] * offset, [None] * offset, np.ones(offset)
        x0 = np.zeros(offset)
        self._state_owner = [None] * offset
        for g in self.groups:
            for i, c in enumerate(g.components):
                for k, s in enumerate(c.state_specs()):
                    j = g.offset + k * g.n + i
                    names[j] = f"{c.name}.{s.name}"
                    units[j] = s.unit
                    scales[j] = s.scale
                    self._state_owner[j] = c.name
            for i, c in enumerate(g.components):
                init = c.initial_state()
                for k, s in enumerate(c.state_specs()):
                    x0[g.offset + k * g.n + i] = init[s.name]
        self.state_names = tuple(names)
        self.state_units = tuple(units)
        self.state_scale = scales
        self.x0 = x0
        self.state_index = {n: i for i, n in enumerate(names)}

        # --- pressure nodes: one per volume port
        # numbered group by group, port by port: a group's nodes at one port are
        # a contiguous slice of the node arrays (views, no fancy indexing)
        node_of: dict[str, int] = {}
        self.node_names: list[str] = []
        for g in self.groups:
            for spec in g.port_specs:
                if spec.kind == "volume":
                    for c in g.components:
                        node_of[f"{c.name}.{spec.name}"] = len(self.node_names)
                        self.node_names.append(f"{c.name}.{spec.name}")
        for c in comps:
            for spec in c.port_specs():
                if spec.kind == "flow":
                    (other,) = network.connections(c.get_port(spec.name))
                    node_of[f"{c.name}.{spec.name}"] = node_of[other.path]
        self.n_nodes = len(self.node_names)

        # flow ports, in the order their flows are stacked for the bincount
        flow_nodes = []
        self._flow_slices: list[tuple[Group, list[tuple[str, slice]]]] = []
        pos = 0
        for g in self.groups:
            sl = []
            for spec in g.port_specs:
                idx = np.array([node_of[f"{c.name}.{spec.name}"] for c in g.components], dtype=np.intp)
                g.port_nodes[spec.name] = idx
                if spec.kind == "flow":
                    sl.append((spec.name, slice(pos, pos + g.n)))
                    flow_nodes.append(idx)
                    pos += g.n
            if sl:
                self._flow_slices.append((g, sl))
        self.n_flow_ports = pos
        self._flow_nodes = np.concatenate(flow_nodes) if flow_nodes else np.zeros(0, dtype=np.intp)
        self._flow_matrix = sp.csr_matrix(
            (np.ones(pos), (self._flow_nodes, np.arange(pos))), shape=(self.n_nodes, pos)
        )
        self._volume_groups = [g for g in self.groups if any(s.kind == "volume" for s in g.port_specs)]
        self._state_groups = [g for g in self.groups if g.state_names]

        # --- inputs
        in_names, u0, specs = [], [], []
        for g in self.groups:
            for spec in g.cls.inputs:
                idx = []
                for c in g.components:
                    idx.append(len(in_names))
                    in_names.append(f"{c.name}.{spec.name}")
                    u0.append(float(c.input_default(spec.name)))
                    specs.append(spec)
                g.input_index[spec.name] = np.array(idx, dtype=np.intp)
        self.input_names = tuple(in_names)
        self.input_specs = tuple(specs)
        self.u0 = np.array(u0, dtype=float)
        self.input_index = {n: i for i, n in enumerate(in_names)}
        for g in self.groups:
            g.input_slices = {name: slice(int(idx[0]), int(idx[-1]) + 1) for name, idx in g.input_index.items()}
            assert all(np.array_equal(idx, np.arange(idx[0], idx[-1] + 1)) for idx in g.input_index.values())
        self._flow_pos = {id(g): dict(sl) for g, sl in self._flow_slices}

        # --- variables (outputs)
        self.variable_names, self.variable_units = [], []
        for g in self.groups:
            for c in g.components:
                for v in c.variable_specs():
                    if f"{c.name}.{v.name}" in self.state_index:
                        continue  # a state already stored under this name
                    self.variable_names.append(f"{c.name}.{v.name}")
                    self.variable_units.append(v.unit)

        self.jac_sparsity = self._sparsity()
        self._plan = self._make_plan()
        # signal links (netsim.links): resolved here, applied in evaluate()
        from .links import LinkPlan, links_of

        self.links = LinkPlan(self) if links_of(network) else None
        if self.links is not None:
            self.jac_sparsity = self.links.extend_sparsity(self, self.jac_sparsity)
        self._crhs = False  # the compiled rhs: False = not tried yet, None = not available
        self._tls = threading.local()

    # runtime caches, rebuilt on demand: not pickled (the compiled rhs is a closure)
    _RUNTIME = ("_crhs", "_tls", "_one", "_compiled_layout", "_compiled_kinds", "_compiled_kernels", "_solver_cache",
                "_plan_of", "_all_python")

    def __getstate__(self):
        state = {k: v for k, v in self.__dict__.items() if k not in self._RUNTIME}
        state["_crhs"] = False
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._tls = threading.local()

    # Re-entrancy: everything a run writes to lives in its thread. The
    # right-hand-side counter and the numpy single-point work arrays are
    # thread-local, so simulations of one network in several threads (or
    # interleaved callers) each get the serial answer and their own counts.
    @property
    def nfev(self) -> int:
        """Right-hand-side evaluations made by this thread on this assembly."""
        return getattr(self._tls, "nfev", 0)

    @nfev.setter
    def nfev(self, value: int) -> None:
        self._tls.nfev = value

    @property
    def _one(self):
        """This thread's single-point work arrays (:meth:`_single`), or None."""
        return getattr(self._tls, "one", None)

    def _make_plan(self):
        """Everything :meth:`evaluate` needs per group, as slices and index
        arrays computed once: the right-hand side then creates no index
        objects, and every gather except one per node quantity is a view."""
        gather, pos = [], 0
        plan = []
        flow_pos = self._flow_pos
        for g in self.groups:
            n, o = g.n, g.offset
            states = tuple((s, slice(o + k * n, o + (k + 1) * n)) for k, s in enumerate(g.state_names))
            inputs = tuple(g.input_slices.items())
            ports, vol, flows, net = [], [], [], []
            fp = flow_pos.get(id(g), {})
            for spec in g.port_specs:
                idx = g.port_nodes[spec.name]
                ports.append((spec.name, slice(pos, pos + n)))
                gather.append(idx)
                pos += n
                if spec.kind == "volume":
                    lo = int(idx[0])
                    assert np.array_equal(idx, np.arange(lo, lo + n))
                    vol.append((spec.name, slice(lo, lo + n)))
                    net.append((spec.name, slice(lo, lo + n), False))
                else:
                    flows.append((spec.name, fp[spec.name]))
                    net.append((spec.name, fp[spec.name], True))
            plan.append((g, g.cls, states, inputs, tuple(ports), tuple(vol), tuple(flows), tuple(net),
                         (o, len(g.state_names), n)))
        self._gather = np.concatenate(gather) if gather else np.zeros(0, dtype=np.intp)
        return plan

    # ------------------------------------------------------------------
    def _sparsity(self) -> sp.csc_matrix:
        """Structural Jacobian pattern from the graph and the components' declarations.

        Each component declares, in its own state order, its internal pattern
        (:meth:`~netsim.Component.internal_sparsity`, dense by default), the
        states that touch each port (:meth:`~netsim.Component.port_states`: for
        a volume port those that set the node's P and T and take its net
        inflow, for a flow port those whose equations involve the port's flow;
        all by default) and, for a flow port, the other ports whose node
        states the flow depends on directly (:meth:`~netsim.Component.feedthrough`;
        all by default). With the defaults this is the distance-2 rule of the
        component graph; lines and other spatially resolved components declare
        banded patterns so that the solver's band stays narrow.
        """
        network = self.network
        first = {}  # component name -> global index of each own state
        for g in self.groups:
            for i, c in enumerate(g.components):
                first[c.name] = np.array([g.offset + k * g.n + i for k in range(len(g.state_names))], dtype=np.intp)
        comps = network._components
        rows, cols = [], []

        def add(r, c_):
            r, c_ = np.asarray(r, dtype=np.intp), np.asarray(c_, dtype=np.intp)
            if r.size and c_.size:
                rr, cc = np.meshgrid(r, c_, indexing="ij")
                rows.append(rr.ravel())
                cols.append(cc.ravel())

        def pstates(c, port):
            idx = c.port_states(port)
            own = first[c.name]
            return own if idx is None else own[np.asarray(idx, dtype=np.intp)]

        # the node behind every port: its owner's port states
        node_owner = {}
        for c in comps.values():
            for spec in c.port_specs():
                if spec.kind == "volume":
                    node_owner[f"{c.name}.{spec.name}"] = (c, spec.name)
        for c in comps.values():
            for spec in c.port_specs():
                if spec.kind == "flow":
                    (other,) = network.connections(c.get_port(spec.name))
                    node_owner[f"{c.name}.{spec.name}"] = node_owner[other.path]

        def node_states(c, port):
            owner, vp = node_owner[f"{c.name}.{port}"]
            return pstates(owner, vp)

        def flow_deps(f, fp):
            """States the flow through flow port fp of f depends on."""
            parts = [pstates(f, fp), node_states(f, fp)]
            for q in f.feedthrough(fp):
                parts.append(node_states(f, q))
            return np.concatenate(parts)

        for c in comps.values():
            own = first[c.name]
            if own.size:
                pat = c.internal_sparsity()
                if pat is None:
                    add(own, own)
                else:
                    pat = np.asarray(pat, dtype=bool)
                    r, k = np.nonzero(pat)
                    rows.append(own[r])
                    cols.append(own[k])
                    rows.append(own)
                    cols.append(own)  # the diagonal always
            for spec in c.port_specs():
                r = pstates(c, spec.name)
                if not r.size:
                    continue
                if spec.kind == "flow":
                    add(r, flow_deps(c, spec.name))
                else:
                    for other in network.connections(c.get_port(spec.name)):
                        add(r, flow_deps(other.component, other.name))
        n = self.n_states
        if not rows:
            return sp.csc_matrix((n, n))
        r = np.concatenate(rows)
        k = np.concatenate(cols)
        S = sp.csc_matrix((np.ones(r.size), (r, k)), shape=(n, n))
        S.data[:] = 1.0
        return S

    @contextmanager
    def branch(self, label: str | None):
        """Evaluate the kernels on a linearization branch inside the block, in
        this thread only: ``g.branch = label`` for every group whose component
        type declares it in its ``branches`` (None for the others), and
        :attr:`compiled` is False while any does. Both are thread-local
        (``g._tls``, ``self._tls``): other threads evaluating the same assembly
        at the same time keep their own branch (or the full model)."""
        old = getattr(self._tls, "branch", None), [g.branch for g in self.groups]
        for g in self.groups:
            g.branch = label if label in g.cls.branches else None
        self._tls.branch = label if any(g.branch for g in self.groups) else None
        try:
            yield self
        finally:
            self._tls.branch = old[0]
            for g, b in zip(self.groups, old[1]):
                g.branch = b

    def _u(self, g: Group, u: np.ndarray) -> dict:
        # each input's slots are contiguous (assigned component by component): views, no copies
        return {name: u[..., sl] for name, sl in g.input_slices.items()}

    def evaluate(self, x: np.ndarray, u: np.ndarray, want_outputs: bool = False, derivatives: bool = True):
        """One evaluation of all kernels.

        ``x`` is ``(n_states,)`` or ``(n_times, n_states)``, ``u`` matching.
        Returns ``dx`` and, with ``want_outputs``, a dict of every variable;
        with ``derivatives=False`` (outputs only) ``dx`` is None and the
        ``derivatives`` kernels are not run.
        """
        if x.ndim == 1 and not want_outputs and (self.links is None or self._has_crhs()):
            return self._evaluate1(x, u)
        if x.ndim == 2 and not want_outputs and self.compiled and x.shape[0] <= 64:
            c = self._crhs
            if c is False:
                c = self._crhs = self._compiled_rhs()
            if c is not None:  # a few points (a colored Jacobian's columns): the compiled rhs point by point
                u = np.broadcast_to(u, x.shape[:-1] + u.shape[-1:])
                return np.array([c(x[k], u[k]) for k in range(x.shape[0])]).reshape(x.shape)
        lead = x.shape[:-1]
        Pn = np.empty(lead + (self.n_nodes,))
        Tn = np.empty(lead + (self.n_nodes,))
        plan = self._plan
        xs = [_states(x, {s: x[..., sl] for s, sl in rec[2]}, rec[8][0], rec[8][2]) for rec in plan]
        us = [{s: u[..., sl] for s, sl in rec[3]} for rec in plan]
        for i, (g, cls, _, _, _, vol, _, _, _) in enumerate(plan):
            if vol:
                P, T = cls.node_state(g, xs[i], us[i])
                for port, sl in vol:
                    Pn[..., sl] = P[port]
                    Tn[..., sl] = T[port]
        # every port's node state in one gather; per group and port a view
        Pg = Pn[..., self._gather]
        Tg = Tn[..., self._gather]
        PT = [({k: Pg[..., sl] for k, sl in rec[4]}, {k: Tg[..., sl] for k, sl in rec[4]}) for rec in plan]
        # flows into flow elements
        mflow = np.empty(lead + (self.n_flow_ports,))
        hflow = np.empty(lead + (self.n_flow_ports,))
        for i, (g, cls, _, _, _, _, flows, _, _) in enumerate(plan):
            if flows:
                P, T = PT[i]
                m, H = cls.port_flows(g, xs[i], us[i], P, T)
                for port, sl in flows:
                    mflow[..., sl] = m[port]
                    hflow[..., sl] = H[port]
        # net inflow into each node = minus the flow into the flow elements
        if x.ndim == 1:
            mn = -np.bincount(self._flow_nodes, weights=mflow, minlength=self.n_nodes)
            hn = -np.bincount(self._flow_nodes, weights=hflow, minlength=self.n_nodes)
        else:
            mn = -(self._flow_matrix @ mflow.T).T
            hn = -(self._flow_matrix @ hflow.T).T
        if self.links is not None:  # linked inputs, seen by derivatives and outputs
            self.links.apply(self, x, u, {id(r[0]): xs[i] for i, r in enumerate(plan)},
                             {id(r[0]): us[i] for i, r in enumerate(plan)},
                             {id(r[0]): PT[i] for i, r in enumerate(plan)}, mflow, hflow, mn, hn)
        dx = np.empty(x.shape)
        outputs = {} if want_outputs else None
        for i, (g, cls, states, _, _, _, _, net, (o, ns, n)) in enumerate(plan):
            if not (states and derivatives) and not want_outputs:
                continue
            P, T = PT[i]
            m = {k: (mflow if is_flow else mn)[..., sl] for k, sl, is_flow in net}
            H = {k: (hflow if is_flow else hn)[..., sl] for k, sl, is_flow in net}
            if states and derivatives:
                d = cls.derivatives(g, xs[i], us[i], P, T, m, H)
                if isinstance(d, np.ndarray):  # one (..., n_states, n) block (state-major)
                    dx[..., o: o + ns * n].reshape(lead + (ns, n))[...] = d
                else:
                    for s, sl in states:
                        dx[..., sl] = d[s]
            if want_outputs:
                vals = cls.outputs(g, xs[i], us[i], P, T, m, H)
                for vname, arr in vals.items():
                    # one copy, instance axis first: each component's values are a contiguous row
                    rows = np.ascontiguousarray(np.moveaxis(np.broadcast_to(arr, lead + (g.n,)), -1, 0), dtype=float)
                    for j, c in enumerate(g.components):
                        full = f"{c.name}.{vname}"
                        if full not in self.state_index:
                            outputs[full] = rows[j]
        if not derivatives:
            dx = None
        return (dx, outputs) if want_outputs else dx

    def _has_crhs(self):
        """True if single-point evaluations run on the compiled rhs (which
        evaluates the links itself; the numpy single-point path does not)."""
        if not self.compiled:
            return False
        if self._crhs is False:
            self._crhs = self._compiled_rhs()
        return self._crhs is not None

    def _single(self):
        """Work arrays of a single-point evaluation and, built once, every
        kernel argument as a view of them: a right-hand-side call copies x and
        u in, runs the kernels and fills the arrays in place, creating no dicts
        or views. One set per thread (``self._tls``): evaluations in
        different threads never share them."""
        n_in = self.u0.size
        bx, bu = np.empty(self.n_states), np.empty(n_in)
        Pn, Tn = np.empty(self.n_nodes), np.empty(self.n_nodes)
        Pg, Tg = np.empty(self._gather.size), np.empty(self._gather.size)
        mf, hf = np.empty(self.n_flow_ports), np.empty(self.n_flow_ports)
        mn, hn = np.empty(self.n_nodes), np.empty(self.n_nodes)
        xs, vol, flo, der = [], [], [], []
        for g, cls, states, inputs, ports, v, flows, net, (o, ns, n) in self._plan:
            x = _states(bx, {s: bx[sl] for s, sl in states}, o, n)
            u = {s: bu[sl] for s, sl in inputs}
            P = {k: Pg[sl] for k, sl in ports}
            T = {k: Tg[sl] for k, sl in ports}
            xs.append(x)
            if v:
                vol.append((g, cls, x, u, tuple((port, Pn[sl], Tn[sl]) for port, sl in v)))
            if flows:
                flo.append((g, cls, x, u, P, T, tuple((port, mf[sl], hf[sl]) for port, sl in flows)))
            if states:
                m = {k: (mf if f else mn)[sl] for k, sl, f in net}
                H = {k: (hf if f else hn)[sl] for k, sl, f in net}
                der.append((g, cls, x, u, P, T, m, H, states, o, ns, n))
        one = (bx, bu, Pn, Tn, Pg, Tg, mf, hf, mn, hn, tuple(xs), tuple(vol), tuple(flo), tuple(der))
        self._tls.one = one
        return one

    @property
    def compiled(self) -> bool:
        """Use a compiled whole-network right-hand side for single-point
        evaluations when every group provides one (set False to force the numpy
        kernels, e.g. to compare). False in a thread while it evaluates on a
        linearization branch (:meth:`branch`): the compiled kernels implement
        the full model only."""
        return self.__dict__.get("_compiled_on", True) and getattr(self._tls, "branch", None) is None

    @compiled.setter
    def compiled(self, value: bool) -> None:
        self.__dict__["_compiled_on"] = bool(value)

    def _compiled_rhs(self, force=False):
        """``f(x, u) -> dx`` from the components' compiled kernels, or None.

        Every group's kernel comes from :func:`netsim.kernels.kernel_of`: the
        class's ``compiled(g)`` (``(kernel, Q)``, or the package's
        ``(backend, kind, Q)``), used by a subclass only if it redefines none
        of its parent's equations (decided by code). A group without one
        runs its numpy kernels from inside the compiled code (a *python
        kernel*); :attr:`python_kernels` lists them with the reason, and a
        :class:`netsim.kernels.KernelWarning` says so once per assembly.
        :func:`netsim.kernels.backend` generates (and caches on disk) the
        module for exactly the kernels used, which gets the layout as a table
        with one row per group: kernel number, state offset, number of
        states, instances, input offset, inputs, first node of its volume
        ports, volume ports, first slot in the gathered port states, ports,
        first flow slot, flow ports, offset in ``port_is_flow``, offset in
        the flat parameters, parameter rows (all slices state-/port-major,
        instance fastest); and the signal links (:mod:`netsim.links`) as a
        table with one row per link, in evaluation order: target input slot,
        source state index (-1 for an output variable), source group row,
        instance and the kernel's output id. Returns None (numpy kernels for
        the whole network) if no group has a compiled kernel, or if a link
        reads an output the compiled kernels do not evaluate. With ``force``
        a network without any compiled kernel gets a compiled rhs too (all
        python kernels: for the compiled integrators).
        """
        from . import kernels as K

        found, python = [], []
        for g in self.groups:
            kern, Q, why = K.kernel_of(g)
            if kern is None:
                python.append((tuple(c.name for c in g.components), why))
            found.append((kern, Q))
        self.python_kernels = python
        if all(k is None for k, _ in found) and not force:
            self._all_python = True
            self._warn_python(python, "no component has a compiled kernel")
            return None
        specs = []
        for g, (kern, Q) in zip(self.groups, found):
            if kern is None:
                kern, Q = K.PYTHON, np.full((1, g.n), float(K.register_python(self, g)))
            specs.append((kern, Q))
        kernels, all_links = K.compiled_set([kern for kern, _ in specs])  # a canonical superset, shared
        index = {id(k): j for j, k in enumerate(kernels)}
        kinds = {id(kern): (index[id(kern)], kern) for kern, _ in specs}
        links = self._compiled_links(specs)
        if links is None:
            why = "a signal link reads an output the compiled kernels do not evaluate"
            self.python_kernels = python + [(tuple(self.network._components), why)]
            self._warn_python(python, why)
            return None
        rows, port_is_flow, qs = [], [], []
        qo = pko = 0
        for (g, _, _, inputs, ports, vol, flows, net, (o, ns, n)), (kern, Q) in zip(self._plan, specs):
            kind = kinds[id(kern)][0]
            first = [seq[0][1].start if seq else 0 for seq in (inputs, vol, ports, flows)]
            for seq, lo in zip((inputs, vol, ports, flows), first):
                assert all(sl.start == lo + j * n and sl.stop == lo + (j + 1) * n for j, (_, sl, *_) in enumerate(seq))
            Q = np.asarray(Q, dtype=float)
            rows.append([kind, o, ns, n, first[0], len(inputs), first[1], len(vol), first[2], len(ports),
                         first[3], len(flows), pko, qo, Q.shape[0]])
            port_is_flow += [1 if is_flow else 0 for _, _, is_flow in net]
            qs.append(Q.ravel())
            qo += Q.size
            pko += len(ports)
        self._warn_python(python, None)
        backend = K.backend(kernels, self._what(), links=all_links or len(links) > 0)
        layout = (np.array(rows), np.array(port_is_flow + [0]), np.concatenate(qs + [np.zeros(1)]),
                  self._gather, self._flow_nodes, links, self.n_nodes, self.n_states)
        self._compiled_layout = (backend, layout)
        self._compiled_kernels = [kern for kern, _ in specs]
        self._compiled_kinds = [kinds[id(kern)][0] for kern, _ in specs]
        return backend.make_rhs(*layout)

    python_kernels: list = []
    """``[(component names, reason)]``: the groups that run their numpy
    kernels inside the compiled right-hand side (set when it is built)."""

    def _what(self):
        names = sorted({type(c).__name__ for c in self.network._components.values()})
        return f"network {self.network.name!r} ({', '.join(names)})"

    def _warn_python(self, items, whole):
        from . import kernels as K

        K.warn_python_kernels(self.network.name, items, whole)

    def _python_phase(self, g, phase, X, U, P, T, M, H, D):
        """One phase of a python kernel's group, called from the compiled
        code (:func:`netsim.kernels._pycall`) with the group's arrays: 0
        ``node_state`` into ``P``, ``T`` (its volume ports), 1 ``port_flows``
        into ``M``, ``H`` (its flow ports), 2 ``derivatives`` into ``D``."""
        po = self.__dict__.get("_plan_of")
        if po is None:
            po = self._plan_of = {id(rec[0]): rec for rec in self._plan}
        rec = po[id(g)]
        _, cls, states, inputs, ports, vol, flows, net, (o, ns, n) = rec
        x = _states(X.reshape(-1), {s: X[k] for k, (s, _) in enumerate(states)}, 0, n)
        u = {s: U[k] for k, (s, _) in enumerate(inputs)}
        if phase == 0:
            Pd, Td = cls.node_state(g, x, u)
            for j, (port, _) in enumerate(vol):
                P[j] = Pd[port]
                T[j] = Td[port]
            return
        Pd = {k: P[j] for j, (k, _) in enumerate(ports)}
        Td = {k: T[j] for j, (k, _) in enumerate(ports)}
        if phase == 1:
            m, h = cls.port_flows(g, x, u, Pd, Td)
            for j, (port, _) in enumerate(flows):
                M[j] = m[port]
                H[j] = h[port]
            return
        m = {k: M[j] for j, (k, _, _) in enumerate(net)}
        h = {k: H[j] for j, (k, _, _) in enumerate(net)}
        d = cls.derivatives(g, x, u, Pd, Td, m, h)
        if isinstance(d, np.ndarray):
            D[...] = d.reshape(ns, n)
        else:
            for k, (s, _) in enumerate(states):
                D[k] = d[s]

    def _compiled_links(self, specs):
        """The links table of :meth:`_compiled_rhs` (``(n_links, 5)`` int), or
        None if a link's source is an output the compiled kernels do not
        evaluate."""
        plan = getattr(self, "links", None)
        if plan is None:
            return np.zeros((0, 5), dtype=np.int64)
        row = {id(g): k for k, g in enumerate(self.groups)}
        out = []
        for g, i, xi, vname, slot, *_ in plan.items:
            k = row[id(g)]
            kern = specs[k][0]
            oid = -1 if xi is not None else kern.output_id(vname)
            if xi is None and oid < 0:
                return None
            out.append([slot, -1 if xi is None else xi, k, i, oid])
        return np.array(out, dtype=np.int64).reshape(-1, 5)

    def _compiled_maker(self, name):
        """The compiled backend's ``name`` function (``make_...``) and the
        layout, or None without a compiled rhs or such a function."""
        if self._crhs is False:
            self._crhs = self._compiled_rhs()
        if self._crhs is None:
            if not (self.__dict__.get("_all_python") and name in ("make_integrator", "make_ndf")):
                return None
            if "_compiled_layout" not in self.__dict__ and self._compiled_rhs(force=True) is None:
                return None  # (a link the compiled code cannot evaluate)
        backend, layout = self._compiled_layout
        make = getattr(backend, name, None)
        return None if make is None else (make, layout)



    def _structure(self):
        """:func:`netsim.solver.jacobian_structure`, computed once per assembly."""
        from .solver import _cached, jacobian_structure

        return _cached(self, "jacobian_structure", jacobian_structure)

    def compiled_integrator(self, method: str = "Rosenbrock23"):
        """The compiled backend's segment integrator on this network (the
        whole segment in compiled code: ``make_integrator`` of
        :mod:`components._compiled` for ``"Rosenbrock23"``, ``make_ndf`` for
        ``"NDF"``), or None if the network has no compiled rhs or the backend
        has no such integrator. Used by ``simulate(method="Rosenbrock23")``
        and ``simulate(method="NDF")``."""
        m = self._compiled_maker({"Rosenbrock23": "make_integrator", "NDF": "make_ndf"}[method])
        if m is None:
            return None
        return m[0](*m[1], structure=self._structure())

    def compiled_rhs_permuted(self, perm):
        """``f(y, u, yp) -> finite``: the compiled whole-network rhs on states
        in the order ``perm`` (``make_rhs_permuted`` of the backend), writing
        ``yp``; None without a compiled rhs (or with ``compiled = False``).
        Used by the CVODE path's callback."""
        m = self._compiled_maker("make_rhs_permuted") if self.compiled else None
        return None if m is None else m[0](*m[1], perm=perm)

    def compiled_jacobian(self):
        """``jac(x, f0, u, scale) -> J``: the colored finite-difference Jacobian
        evaluated by the compiled backend's rhs, one call per column color
        (``make_jacobian`` of :mod:`components._compiled`), or None without a
        compiled rhs (or with ``compiled = False``). Used by the CVODE path's
        Jacobian."""
        m = self._compiled_maker("make_jacobian") if self.compiled else None
        return None if m is None else m[0](*m[1], structure=self._structure())

    def compiled_variables(self, names):
        """``f(x, u) -> values``: the output variables ``names`` (as in
        :meth:`evaluate`'s outputs, links applied) at one point, evaluated by
        the compiled backend (``make_variables``), or None if any of them is
        an output it does not evaluate (or without a compiled rhs, or with
        ``compiled = False``). Used by sampled controllers' reads."""
        m = self._compiled_maker("make_variables") if self.compiled else None
        if m is None:
            return None
        where = {c.name: (k, i) for k, g in enumerate(self.groups) for i, c in enumerate(g.components)}
        req = []
        for name in names:
            cname, vname = name.split(".")
            k, i = where[cname]
            oid = self._compiled_kernels[k].output_id(vname)
            if oid < 0:
                return None
            req.append((k, i, oid))
        return m[0](*m[1], req=np.array(req, dtype=np.int64).reshape(-1, 3))

    def _evaluate1(self, x, u):
        """:meth:`evaluate` at one point, on the work arrays of :meth:`_single`
        (or by the compiled whole-network kernel, :meth:`_compiled_rhs`)."""
        if self.compiled:
            c = self._crhs
            if c is False:
                c = self._crhs = self._compiled_rhs()
            if c is not None:
                return c(x, u)
        one = self._one or self._single()
        bx, bu, Pn, Tn, Pg, Tg, mf, hf, mn, hn, xs, vol, flo, der = one
        bx[:] = x
        bu[:] = u
        for s in xs:
            s._memo.clear()
        for g, cls, xg, ug, ports in vol:
            P, T = cls.node_state(g, xg, ug)
            for port, p_out, t_out in ports:
                p_out[:] = P[port]
                t_out[:] = T[port]
        np.take(Pn, self._gather, out=Pg)
        np.take(Tn, self._gather, out=Tg)
        for g, cls, xg, ug, P, T, ports in flo:
            m, H = cls.port_flows(g, xg, ug, P, T)
            for port, m_out, h_out in ports:
                m_out[:] = m[port]
                h_out[:] = H[port]
        np.negative(np.bincount(self._flow_nodes, weights=mf, minlength=self.n_nodes), out=mn)
        np.negative(np.bincount(self._flow_nodes, weights=hf, minlength=self.n_nodes), out=hn)
        dx = np.empty(self.n_states)
        for g, cls, xg, ug, P, T, m, H, states, o, ns, n in der:
            d = cls.derivatives(g, xg, ug, P, T, m, H)
            if isinstance(d, np.ndarray):
                dx[o: o + ns * n] = d.reshape(ns * n)
            else:
                for s, sl in states:
                    dx[sl] = d[s]
        return dx

    def rhs(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """dx/dt at time ``t`` for state ``x`` and input vector ``u``."""
        self.nfev += 1
        c = self._crhs
        if c is not None and c is not False and self.compiled and x.ndim == 1:
            return c(x, u)  # the compiled whole-network kernel, without the dispatch of evaluate
        return self.evaluate(x, u)

    def initial(self, initial=None) -> np.ndarray:
        """The initial state vector, with optional overrides (dict or array),
        checked like parameters (:meth:`check_state`).

        A dict overriding only the pressure ``p`` (``p_x``, ``p3``) of a
        volume that also carries its mass ``m`` (an adiabatic volume) gets the
        mass that keeps the component's own initial temperature, and only
        ``m`` the pressure that keeps it; give both to set the temperature
        (T = p V / (m R)), which must then be physical.

        The pressure of a volume whose state is its mass (an isentropic
        volume, an isothermal chamber: :func:`netsim.gas.mass_is_state`) can
        be given too (``{"chamber.p": 5e5}``): it sets the mass that gives that
        pressure (:meth:`~netsim.Component.mass_for_pressure`, at the
        component's other initial states, overrides included).
        """
        x = self.x0.copy()
        if initial is None:
            return x
        if isinstance(initial, dict):
            given = set()
            pressures = []  # (key, value) of pressures of volumes whose state is the mass
            for k, v in initial.items():
                if k not in self.state_index:
                    comp, _, sname = str(k).partition(".")
                    c = self.network._components.get(comp)
                    if c is not None and c.mass_volume(sname, dict(c.initial_state())) is not None:
                        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                            raise InputError(f"initial: {k!r} must be a number [Pa], not {v!r}")
                        pressures.append((k, float(v)))
                        continue
                    from .network import _suggest

                    raise InputError(
                        f"initial: {k!r} is not a state of network {self.network.name!r}"
                        + _suggest(str(k), self.state_index)
                    )
                j = self.state_index[k]
                if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                    raise InputError(f"initial: {k!r} must be a number [{self.state_units[j]}], not {v!r}")
                x[j] = float(v)
                given.add(j)
            for k, v in pressures:
                self._mass_from_pressure(x, given, k, v)
            self._consistent_masses(x, given)
        else:
            try:
                arr = np.asarray(initial, dtype=float)
            except (TypeError, ValueError):
                raise InputError(
                    f"initial must be a dict {{'component.state': value}}, an array of {x.size} states, an "
                    f"OperatingPoint, a Result or (Result, t), not {initial!r}") from None
            if arr.shape != x.shape:
                raise InputError(f"initial: expected {x.size} states, got shape {arr.shape}")
            x = arr.copy()
        self.check_state(x, "initial")
        return x

    def _mass_from_pressure(self, x, given, key, value):
        """Set the mass state of the volume whose pressure ``key`` was given
        (:meth:`initial`) from the absolute pressure ``value`` [Pa]."""
        from .limits import P_MAX

        comp, _, sname = key.partition(".")
        c = self.network._components[comp]
        if not (np.isfinite(value) and 0.0 < value <= P_MAX):
            raise InputError(f"initial: {key} = {value:g} Pa is not a physical absolute pressure "
                             f"(0 < p <= {P_MAX:g} Pa)")
        own = {s.name: x[self.state_index[f"{comp}.{s.name}"]] for s in c.state_specs()}
        mname, mass = c.mass_for_pressure(sname, value, own)
        j = self.state_index[f"{comp}.{mname}"]
        if j in given:
            raise InputError(f"initial: give {key!r} or '{comp}.{mname}', not both: the state of "
                             f"{type(c).__name__} {comp!r} is its mass {mname!r} [kg], its pressure follows from it")
        x[j] = mass
        given.add(j)

    def mass_state_pressures(self):
        """``[(j, component, pressure name)]`` of every state that is the mass
        of a volume standing for its pressure (an isentropic volume, an
        isothermal chamber or piston cavity: :func:`netsim.gas.mass_is_state`;
        :meth:`~netsim.Component.mass_volume`)."""
        out = []
        for g in self.groups:
            for i, c in enumerate(g.components):
                own = dict(c.initial_state())
                for k, s in enumerate(c.state_specs()):
                    if s.unit != "kg" or not s.name.startswith("m"):
                        continue
                    pname = "p" + s.name[1:]
                    if f"{c.name}.{pname}" in self.state_index:
                        continue  # an adiabatic volume: p and m both states
                    hit = c.mass_volume(pname, own)
                    if hit is not None and hit[0] == s.name:
                        out.append((g.offset + k * g.n + i, c, pname))
        return out

    def _mass_pairs(self):
        """``(component, j_p, j_m)`` for every pressure state with a mass state
        of the same volume in the same component (``p``/``m``, ``p_x``/``m_x``,
        ``p3``/``m3``)."""
        pairs = []
        for j, name in enumerate(self.state_names):
            comp, s = name.split(".", 1)
            if s.startswith("p") and self.state_units[j] == "Pa":
                jm = self.state_index.get(f"{comp}.m{s[1:]}")
                if jm is not None and self.state_units[jm] == "kg":
                    pairs.append((comp, j, jm))
        return pairs

    def _node_temperatures(self, x):
        """``{"component.port": T}`` of every volume port at the state ``x``
        (the components' ``node_state`` kernels, default inputs)."""
        out = {}
        with np.errstate(all="ignore"):
            for g, cls, states, inputs, _, vol, _, _, (o, _, n) in self._plan:
                if not vol:
                    continue
                xs = _states(x, {s: x[sl] for s, sl in states}, o, n)
                us = {s: self.u0[sl] for s, sl in inputs}
                _, T = cls.node_state(g, xs, us)
                for port, sl in vol:
                    for i, c in enumerate(g.components):
                        out[f"{c.name}.{port}"] = float(np.broadcast_to(T[port], (n,))[i])
        return out

    def _consistent_masses(self, x, given):
        """Complete the overrides of :meth:`initial`: a pressure given without
        its mass gets the mass, a mass without its pressure the pressure, that
        keeps the volume at the temperature of the components' own initial
        state; for a component with one such pair and a volume port, its
        node's temperature is restored exactly (a chamber whose stroke was
        also given)."""
        pairs = self._mass_pairs()
        fix = [(c, jp, jm) for c, jp, jm in pairs if (jp in given) != (jm in given)]
        if not fix:
            return
        x0 = self.x0
        for _, jp, jm in fix:
            if jp in given and x0[jp] > 0 and x[jp] > 0:
                x[jm] = x0[jm] * x[jp] / x0[jp]
            elif jm in given and x0[jm] > 0 and x[jm] > 0:
                x[jp] = x0[jp] * x[jm] / x0[jm]
        count = {}
        for c, _, _ in pairs:
            count[c] = count.get(c, 0) + 1
        single = [(c, jp, jm) for c, jp, jm in fix if count[c] == 1 and jm not in given]
        if single:
            T0, T1 = self._node_temperatures(x0), self._node_temperatures(x)
            for c, jp, jm in single:
                port = next((k for k in T0 if k.split(".")[0] == c), None)
                if port is not None and np.isfinite(T1[port]) and T1[port] > 0 and T0[port] > 0:
                    x[jm] *= T1[port] / T0[port]

    def check_state(self, x, what: str = "state") -> None:
        """Raise an :class:`~netsim.errors.InputError` naming the first state
        of ``x`` outside its physical range: not finite, an absolute pressure
        not in (0, ``P_MAX``], a mass not positive, or a volume whose gas
        temperature (from its ``node_state``, or p/m against the initial
        state's for an inner node) is outside [``T_MIN``, ``T_MAX``]
        (:mod:`netsim.limits`)."""
        from .limits import P_MAX, T_MAX, T_MIN

        names, units = self.state_names, self.state_units
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            raise InputError(f"{what}: state is not finite for {', '.join(names[i] for i in bad[:8])}")
        for j, u in enumerate(units):
            v = x[j]
            if u == "Pa" and not 0.0 < v <= P_MAX:
                raise InputError(f"{what}: {names[j]} = {v:g} Pa is not a physical absolute pressure "
                                 f"(0 < p <= {P_MAX:g} Pa)")
            if u == "kg" and not v > 0.0:
                raise InputError(f"{what}: {names[j]} = {v:g} kg is not a physical mass of air (m > 0)")
        pairs = self._mass_pairs()
        if not pairs:
            return
        T = self._node_temperatures(x)
        for k, t in T.items():
            comp = k.split(".")[0]
            if any(c == comp for c, _, _ in pairs) and not T_MIN <= t <= T_MAX:
                p_m = ", ".join(f"{names[jp]} = {x[jp]:g} Pa, {names[jm]} = {x[jm]:g} kg"
                                for c, jp, jm in pairs if c == comp)
                raise InputError(f"{what}: {p_m} give {k} a gas temperature of {t:.4g} K, outside "
                                 f"[{T_MIN:g}, {T_MAX:g}] K (T = p V / (m R)); give consistent p and m")
        T0 = self._node_temperatures(self.x0)
        count = {}
        for c, _, _ in pairs:
            count[c] = count.get(c, 0) + 1
        for c, jp, jm in pairs:  # the inner volumes (a line's nodes): fixed, T scales with p/m
            ports = [t for k, t in T0.items() if k.split(".")[0] == c]
            if ports and count[c] <= len(ports):
                continue  # every volume of c is a port (a spring brake's two): checked above from its node_state
            if not ports:
                ports = [getattr(self.network[c].params, "temperature", np.nan)]
            if count[c] == 1 or not np.isfinite(ports[0]) or not self.x0[jm] > 0:
                continue
            t = np.mean(ports) * (x[jp] / x[jm]) / (self.x0[jp] / self.x0[jm])
            if not T_MIN <= t <= T_MAX:
                raise InputError(f"{what}: {names[jp]} = {x[jp]:g} Pa and {names[jm]} = {x[jm]:g} kg give a gas "
                                 f"temperature of about {t:.4g} K, outside [{T_MIN:g}, {T_MAX:g}] K "
                                 f"(T = p V / (m R)); give consistent p and m")
