"""Signal links: a state or output variable of one component fed into an input
of another, inside every right-hand-side evaluation.

A link is a one-way *signal* connection (no back-effect on the source), for
physics that is already modelled on the source side: a brake chamber computes
its push-rod force with its own stroke and load, and a wheel turns that force
into brake torque (``net.link("chamber_fl.force", "wheel_fl.push_force")``).
Power-exchanging couplings (mass flows into a pressure node, tyre forces into a
vehicle body) are ports, summed into nodes by the assembly; links are for
signals only.

Evaluation order inside one right-hand-side call (:meth:`Assembly.evaluate`):

1. ``node_state`` of all volume groups, 2. ``port_flows`` of all flow groups
   and the node sums, 3. the links: for each link, in dependency order, the
   source's value (a state, or its group's ``outputs`` kernel evaluated on the
   same ``x, u, P, T, m, H``) is written into the target's input slot,
4. ``derivatives`` (and, for stored results, ``outputs``) of all groups.

The values are written into the input array passed to ``evaluate`` (its
linked slots; every caller passes a working copy or the segment's own
array). So a linked input is seen by the target's ``derivatives`` and ``outputs``
kernels, not by its ``node_state`` or ``port_flows``: a component meant to be
a link target must use such an input only in those two kernels and say so
in its class attribute ``link_inputs`` (``Wheel.link_inputs = ("push_force",)``);
:func:`link` refuses other targets, and a source whose unit differs from the
target's (a link has no gain). A linked input
cannot also be driven by ``inputs=`` or a controller, links may chain
(a target's output feeding a further link) but not form a cycle.

The compiled whole-network rhs (``components._compiled``) evaluates the
same links at the same point of the evaluation from a table built by
``Assembly._compiled_rhs`` (sources: states and the outputs its backend
lists), into a copy of the inputs; this module's :meth:`LinkPlan.apply` is
the reference (``tests/test_compiled_mech.py``). A link from an output the
backend does not evaluate keeps the network on the numpy kernels.

The Jacobian pattern gets, for each link, the dependence of the target's
states on the source's states and on everything the source's own
derivatives depend on (a stateless source makes the target's rows dense).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .errors import InputError, NetworkError

__all__ = ["link", "links_of", "LinkPlan"]


def links_of(net) -> list[tuple[str, str]]:
    """The ``(source, target)`` links of a network, in the order they were made."""
    return net.__dict__.setdefault("_links", [])


def _split(net, ref, what):
    if not isinstance(ref, str) or ref.count(".") != 1:
        raise NetworkError(f"network {net.name!r}: a link {what} is 'component.name', not {ref!r}")
    cname, vname = ref.split(".")
    return net[cname], vname


def link(net, source: str, target: str) -> None:
    """Feed ``source`` (a state or output variable) into the input ``target``.

    Parameters
    ----------
    net : netsim.Network
    source : str
        ``"component.state"`` or ``"component.variable"``.
    target : str
        ``"component.input"`` of another component.

    Raises
    ------
    NetworkError
        Unknown names, a target already linked, a link to the same component,
        a target input its class does not declare in ``link_inputs`` (an input
        used only by its ``derivatives`` and ``outputs`` kernels), source and
        target units that differ, or a cycle of links.
    """
    src, sname = _split(net, source, "source")
    tgt, tname = _split(net, target, "target")
    known = [s.name for s in src.state_specs()] + [v.name for v in src.variable_specs()]
    if sname not in known:
        raise NetworkError(
            f"network {net.name!r}: link source {source!r}: {type(src).__name__} {src.name!r} has no state "
            f"or variable {sname!r} (has: {', '.join(known) or 'none'})")
    inputs = [s.name for s in type(tgt).inputs]
    if tname not in inputs:
        raise NetworkError(
            f"network {net.name!r}: link target {target!r}: {type(tgt).__name__} {tgt.name!r} has no input "
            f"{tname!r} (inputs: {', '.join(inputs) or 'none'})")
    if src is tgt:
        raise NetworkError(f"network {net.name!r}: cannot link {source!r} to an input of the same component")
    safe = tuple(getattr(type(tgt), "link_inputs", ()))
    if tname not in safe:
        # the link is written after node_state and port_flows (module docstring): an input those kernels
        # read would see the value of an earlier evaluation (or the default), not this one's
        raise NetworkError(
            f"network {net.name!r}: link target {target!r}: {type(tgt).__name__} does not declare {tname!r} "
            f"as a link input (its node_state/port_flows may read it before links are evaluated; "
            f"link inputs of {type(tgt).__name__}: {', '.join(safe) or 'none'}; drive it with inputs= "
            f"or a controller instead)")
    units = {sp.name: sp.unit for sp in (*src.state_specs(), *src.variable_specs())}
    tunit = next(sp.unit for sp in type(tgt).inputs if sp.name == tname)
    if units[sname] != tunit:
        raise NetworkError(f"network {net.name!r}: link {source!r} [{units[sname]}] -> {target!r} [{tunit}]: "
                           f"a link carries the value unchanged, so the units must match")
    links = links_of(net)
    for s, t in links:
        if t == target:
            raise NetworkError(f"network {net.name!r}: input {target!r} is already linked to {s!r}")
    links.append((source, target))
    try:
        _order(net, links)
    except NetworkError:
        links.pop()
        raise


def _order(net, links):
    """Links sorted so that a link whose source is itself a link target comes after it."""
    pending = list(links)
    done: list[tuple[str, str]] = []
    targets_of = {}
    for s, t in links:
        targets_of.setdefault(t.split(".")[0], []).append((s, t))
    while pending:
        progressed = False
        for s, t in list(pending):
            feeders = targets_of.get(s.split(".")[0], [])
            if all(f in done for f in feeders):
                done.append((s, t))
                pending.remove((s, t))
                progressed = True
        if not progressed:
            raise NetworkError(f"network {net.name!r}: the links form a cycle: "
                               + ", ".join(f"{s} -> {t}" for s, t in pending))
    return done


def check_inputs(net, names, what="inputs") -> None:
    """Raise :class:`InputError` if any of ``names`` is a linked input."""
    linked = {t: s for s, t in links_of(net)}
    for n in names:
        if n in linked:
            raise InputError(f"{what}: {n!r} is linked to {linked[n]!r} (net.link) and cannot also be given here")


class LinkPlan:
    """The links of an assembly, resolved to groups and vector slots."""

    def __init__(self, asm):
        net = asm.network
        # (source group, index in group, state global index or None, variable name, target slot, source,
        #  target, target group, the source group's flow-port positions): group objects, not their id()s,
        # so that an unpickled assembly (new objects, new ids) evaluates its links the same
        self.items = []
        where = {}
        for g in asm.groups:
            for i, c in enumerate(g.components):
                where[c.name] = (g, i)
        for s, t in _order(net, links_of(net)):
            cname, vname = s.split(".")
            g, i = where[cname]
            xi = asm.state_index.get(s)
            tg = where[t.split(".")[0]][0]
            fp = dict(asm._flow_pos.get(id(g), {}))
            self.items.append((g, i, xi, vname, asm.input_index[t], s, t, tg, fp))

    def apply(self, asm, x, u, xs, us, port_PT, mflow, hflow, mn, hn) -> None:
        """Write every link's source value into its target's input slot (in place)."""
        cache = {}
        for g, i, xi, vname, slot, _, _, tgroup, fp in self.items:
            tg = id(tgroup)
            if xi is not None:
                u[..., slot] = x[..., xi]
                cache.pop(tg, None)
                continue
            key = id(g)
            if key not in cache:
                P, T = port_PT[key]
                m, H = {}, {}
                for spec in g.port_specs:
                    if spec.kind == "flow":
                        m[spec.name] = mflow[..., fp[spec.name]]
                        H[spec.name] = hflow[..., fp[spec.name]]
                    else:
                        m[spec.name] = mn[..., g.port_nodes[spec.name]]
                        H[spec.name] = hn[..., g.port_nodes[spec.name]]
                cache[key] = g.cls.outputs(g, xs[key], us[key], P, T, m, H)
            val = np.broadcast_to(cache[key][vname], x.shape[:-1] + (g.n,))
            u[..., slot] = val[..., i]
            cache.pop(tg, None)  # the target group's outputs change with its input

    def extend_sparsity(self, asm, S) -> sp.csc_matrix:
        """``S`` with the target states' dependence on each link's source."""
        S = sp.lil_matrix(S)
        first = {}
        for g in asm.groups:
            for i, c in enumerate(g.components):
                first[c.name] = [g.offset + k * g.n + i for k in range(len(g.state_names))]
        for g, i, xi, vname, slot, s, t, _, _ in self.items:
            rows = first[t.split(".")[0]]
            src = first[s.split(".")[0]]
            if not rows:
                continue
            if xi is not None:
                cols = {xi}
            elif src:
                cols = set(src)
                for r in src:
                    cols.update(S.rows[r])
            else:
                cols = set(range(asm.n_states))
            for r in rows:
                for c in cols:
                    S[r, c] = 1.0
        return sp.csc_matrix(S)

