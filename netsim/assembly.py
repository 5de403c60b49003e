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

import numpy as np
import scipy.sparse as sp

from .component import Group
from .errors import NetworkError

__all__ = ["Assembly"]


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
        node_of: dict[str, int] = {}
        self.node_names: list[str] = []
        for c in comps:
            for spec in c.port_specs():
                if spec.kind == "volume":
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
        # signal links (netsim.links): resolved here, applied in evaluate()
        from .links import LinkPlan, links_of

        self.links = LinkPlan(self) if links_of(network) else None
        if self.links is not None:
            self.jac_sparsity = self.links.extend_sparsity(self, self.jac_sparsity)
        self.nfev = 0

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

    def _u(self, g: Group, u: np.ndarray) -> dict:
        # each input's slots are contiguous (assigned component by component): views, no copies
        return {name: u[..., sl] for name, sl in g.input_slices.items()}

    def evaluate(self, x: np.ndarray, u: np.ndarray, want_outputs: bool = False):
        """One evaluation of all kernels.

        ``x`` is ``(n_states,)`` or ``(n_times, n_states)``, ``u`` matching.
        Returns ``dx`` and, with ``want_outputs``, a dict of every variable.
        """
        lead = x.shape[:-1]
        Pn = np.empty(lead + (self.n_nodes,))
        Tn = np.empty(lead + (self.n_nodes,))
        xs, us = {}, {}
        for g in self.groups:
            xs[id(g)] = g.unpack(x)
            us[id(g)] = self._u(g, u)
        for g in self._volume_groups:
            P, T = g.cls.node_state(g, xs[id(g)], us[id(g)])
            for port, val in P.items():
                Pn[..., g.port_nodes[port]] = val
                Tn[..., g.port_nodes[port]] = T[port]
        # flows into flow elements
        mflow = np.empty(lead + (self.n_flow_ports,))
        hflow = np.empty(lead + (self.n_flow_ports,))
        port_PT = {}
        for g in self.groups:
            PT = ({k: Pn[..., idx] for k, idx in g.port_nodes.items()},
                  {k: Tn[..., idx] for k, idx in g.port_nodes.items()})
            port_PT[id(g)] = PT
        for g, sl in self._flow_slices:
            P, T = port_PT[id(g)]
            m, H = g.cls.port_flows(g, xs[id(g)], us[id(g)], P, T)
            for port, s in sl:
                mflow[..., s] = m[port]
                hflow[..., s] = H[port]
        # net inflow into each node = minus the flow into the flow elements
        if x.ndim == 1:
            mn = -np.bincount(self._flow_nodes, weights=mflow, minlength=self.n_nodes)
            hn = -np.bincount(self._flow_nodes, weights=hflow, minlength=self.n_nodes)
        else:
            mn = -(self._flow_matrix @ mflow.T).T
            hn = -(self._flow_matrix @ hflow.T).T
        if self.links is not None:  # linked inputs, seen by derivatives and outputs
            self.links.apply(self, x, u, xs, us, port_PT, mflow, hflow, mn, hn)
        dx = np.empty_like(x, dtype=float)
        outputs = {} if want_outputs else None
        flow_pos = self._flow_pos
        for g in self.groups:
            if not g.state_names and not want_outputs:
                continue
            P, T = port_PT[id(g)]
            m, H = {}, {}
            fp = flow_pos.get(id(g), {})
            for spec in g.port_specs:
                if spec.kind == "flow":
                    m[spec.name] = mflow[..., fp[spec.name]]
                    H[spec.name] = hflow[..., fp[spec.name]]
                else:
                    m[spec.name] = mn[..., g.port_nodes[spec.name]]
                    H[spec.name] = hn[..., g.port_nodes[spec.name]]
            if g.state_names:
                d = g.cls.derivatives(g, xs[id(g)], us[id(g)], P, T, m, H)
                n, o = g.n, g.offset
                for k, s in enumerate(g.state_names):
                    dx[..., o + k * n : o + (k + 1) * n] = d[s]
            if want_outputs:
                vals = g.cls.outputs(g, xs[id(g)], us[id(g)], P, T, m, H)
                for vname, arr in vals.items():
                    arr = np.broadcast_to(arr, lead + (g.n,))
                    for i, c in enumerate(g.components):
                        full = f"{c.name}.{vname}"
                        if full not in self.state_index:
                            outputs[full] = np.array(arr[..., i])
        return (dx, outputs) if want_outputs else dx

    def rhs(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """dx/dt at time ``t`` for state ``x`` and input vector ``u``."""
        self.nfev += 1
        return self.evaluate(x, u)

    def initial(self, initial=None) -> np.ndarray:
        """The initial state vector, with optional overrides (dict or array)."""
        x = self.x0.copy()
        if initial is None:
            return x
        if isinstance(initial, dict):
            for k, v in initial.items():
                if k not in self.state_index:
                    from .network import _suggest

                    raise NetworkError(
                        f"initial: {k!r} is not a state of network {self.network.name!r}"
                        + _suggest(k, self.state_index)
                    )
                x[self.state_index[k]] = float(v)
        else:
            arr = np.asarray(initial, dtype=float)
            if arr.shape != x.shape:
                raise NetworkError(f"initial: expected {x.size} states, got shape {arr.shape}")
            x = arr.copy()
        if not np.all(np.isfinite(x)):
            bad = [self.state_names[i] for i in np.flatnonzero(~np.isfinite(x))]
            raise NetworkError(f"initial state is not finite for {', '.join(bad)}")
        return x
