"""The optimized right-hand side (issue 6) against the straightforward one.

``reference_evaluate`` below is the assembly's evaluation as it was before the
performance work (per-port fancy indexing, dicts keyed by group): it reads
only the groups' declarations, so it is independent of the node numbering and
of the precomputed plan of :meth:`netsim.assembly.Assembly.evaluate`. Both
must give the same derivatives and outputs to rounding, at the initial state,
at perturbed states and on a batch (the leading axis the Jacobian and the
stored results use), for every layout.
"""

import numpy as np
import pytest

from layouts import bobtail, seed_rig, tractor_trailer, trailer


def reference_evaluate(asm, x, u, want_outputs=False):
    lead = x.shape[:-1]
    Pn = np.empty(lead + (asm.n_nodes,))
    Tn = np.empty(lead + (asm.n_nodes,))
    xs = {id(g): g.unpack(x) for g in asm.groups}
    us = {id(g): {k: u[..., idx] for k, idx in g.input_index.items()} for g in asm.groups}
    for g in asm.groups:
        if any(s.kind == "volume" for s in g.port_specs):
            P, T = g.cls.node_state(g, xs[id(g)], us[id(g)])
            for port, val in P.items():
                Pn[..., g.port_nodes[port]] = val
                Tn[..., g.port_nodes[port]] = T[port]
    PT = {id(g): ({k: Pn[..., i] for k, i in g.port_nodes.items()},
                  {k: Tn[..., i] for k, i in g.port_nodes.items()}) for g in asm.groups}
    flows = {}
    mn = np.zeros(lead + (asm.n_nodes,))
    hn = np.zeros(lead + (asm.n_nodes,))
    for g in asm.groups:
        kinds = {s.name: s.kind for s in g.port_specs}
        if "flow" not in kinds.values():
            continue
        m, H = g.cls.port_flows(g, xs[id(g)], us[id(g)], *PT[id(g)])
        flows[id(g)] = (m, H)
        for port, kind in kinds.items():
            if kind == "flow":
                for j, node in enumerate(g.port_nodes[port]):
                    mn[..., node] -= np.broadcast_to(m[port], lead + (g.n,))[..., j]
                    hn[..., node] -= np.broadcast_to(H[port], lead + (g.n,))[..., j]
    dx = np.empty(x.shape)
    outs = {}
    for g in asm.groups:
        P, T = PT[id(g)]
        m, H = {}, {}
        for s in g.port_specs:
            if s.kind == "flow":
                m[s.name] = np.broadcast_to(flows[id(g)][0][s.name], lead + (g.n,))
                H[s.name] = np.broadcast_to(flows[id(g)][1][s.name], lead + (g.n,))
            else:
                m[s.name] = mn[..., g.port_nodes[s.name]]
                H[s.name] = hn[..., g.port_nodes[s.name]]
        if g.state_names:
            d = g.cls.derivatives(g, xs[id(g)], us[id(g)], P, T, m, H)
            for k, s in enumerate(g.state_names):
                dx[..., g.offset + k * g.n: g.offset + (k + 1) * g.n] = d[s]
        if want_outputs:
            for v, arr in g.cls.outputs(g, xs[id(g)], us[id(g)], P, T, m, H).items():
                arr = np.broadcast_to(arr, lead + (g.n,))
                for j, c in enumerate(g.components):
                    if f"{c.name}.{v}" not in asm.state_index:
                        outs[f"{c.name}.{v}"] = arr[..., j]
    return dx, outs


@pytest.mark.parametrize("layout", [seed_rig, bobtail, trailer, tractor_trailer])
def test_evaluate_matches_reference(layout):
    """Same derivatives and outputs to 1e-12 relative (summation order of the
    node inflows may differ by rounding) at x0 and on a batch of 5 states
    perturbed by up to 2 % (pressures) with random velocities and flows, with
    the inputs at their defaults and at random points of their ranges."""
    asm = layout.build().assemble()
    rng = np.random.default_rng(6)
    X = asm.x0 * (1.0 + 0.02 * rng.standard_normal((5, asm.n_states)))
    X += 0.01 * asm.state_scale * rng.standard_normal(X.shape)
    U = np.repeat(asm.u0[None, :], 5, axis=0)
    for i, spec in enumerate(asm.input_specs):
        if spec.values is not None:
            U[:, i] = rng.choice(spec.values, 5)
        elif spec.bounds is not None and np.all(np.isfinite(spec.bounds)):
            U[:, i] = rng.uniform(*spec.bounds, 5)
    X = np.vstack([asm.x0, X])
    U = np.vstack([asm.u0, U])
    with np.errstate(all="ignore"):
        dx, outs = asm.evaluate(X, U, want_outputs=True)
        dref, oref = reference_evaluate(asm, X, U, want_outputs=True)
        d1 = np.array([asm.evaluate(X[k], U[k]) for k in range(len(X))])
    scale = np.maximum(np.abs(dref), 1e-6 * np.max(np.abs(dref), axis=0))
    assert np.all(np.abs(dx - dref) <= 1e-12 * scale + 1e-300)
    assert np.all(np.abs(d1 - dref) <= 1e-12 * scale + 1e-300)
    assert set(outs) == set(oref)
    for k in outs:
        np.testing.assert_allclose(outs[k], oref[k], rtol=1e-12, atol=1e-12 * np.max(np.abs(oref[k])) + 1e-300)
