"""Compiled kernels of kinds 6-9 (components._compiled_flow) against the numpy kernels.

The numpy kernels are the reference: the compiled whole-network right-hand
side (components._compiled.rhs) evaluates the same equations per instance in
the same order of operations, so the two must agree to rounding (1e-12
relative here; the node inflows are summed in the same order, so in practice
they agree to the last bit or two). Each network holds every option the
compiled kernels claim: lumped lines with all four ``ends``, both ``thermal``
laws and the adiabatic (energy) nodes, ``turbulent`` on and off, ``damping`` zero for a whole group (no
damper) and mixed zero / non-zero within a group, check valves, quick
release valves and solenoid modulators in both ``exhaust_without_hold``
modes, with two instances of every group (different lengths, bores,
pressures and areas, so a per-instance parameter read from the wrong row
shows).
"""

import sys
from pathlib import Path

import numpy as np
import pytest

import netsim
from components import Atmosphere, BrakeChamber, Orifice, Reservoir
from components._compiled_flow import LINE
from components.check_valve import CheckValve
from components.line import Line
from components.quick_release import QuickReleaseValve
from components.solenoid_modulator import SolenoidModulator

sys.path.insert(0, str(Path(__file__).parent))
from conftest import mass_pressure_states, pressure_at, set_pressure  # noqa: E402

CASES = [(thermal, turbulent, damping) for thermal in ("adiabatic", "isentropic", "isothermal") for turbulent in (True, False)
         for damping in ("mixed", "zero")]


def _network(thermal, turbulent, damping, exhaust_alone="blow_through"):
    """Two copies (k = 0, 1) of: tank A -> flow-flow line -> tank B; tank A
    -> orifice -> volume-flow line -> tank B; tank A -> flow-volume line ->
    check valve -> tank B; tank A -> solenoid modulator -> volume-volume line
    -> quick release valve -> chamber, exhausts to the atmosphere."""
    net = netsim.Network(f"flow_{thermal}_{turbulent}_{damping}_{exhaust_alone}")
    net.add(Atmosphere("atm"))
    common = dict(thermal=thermal, turbulent=turbulent)
    for k in range(2):
        damp = 0.0 if damping == "zero" else (0.5, 0.0)[k]
        ln = dict(common, damping=damp)
        # the tanks and chambers on the lines' thermal law (an isentropic line between adiabatic tanks is
        # not energy-consistent and, here, ill-posed: BDF at rtol 1e-11 fails at 34 ms)
        net.add(Reservoir(f"tank_a{k}", volume=(2e-3, 3e-3)[k], pressure=(700e3, 600e3)[k], thermal=thermal))
        net.add(Reservoir(f"tank_b{k}", volume=(1e-3, 1.5e-3)[k], pressure=(300e3, 250e3)[k], thermal=thermal))
        net.add(Line(f"ff{k}", length=(3.0, 5.0)[k], bore=(9.5e-3, 6.4e-3)[k], ends="flow-flow", segments=4,
                     pressure=(500e3, 400e3)[k], **ln))
        net.connect(f"tank_a{k}.port", f"ff{k}.a")
        net.connect(f"ff{k}.b", f"tank_b{k}.port")
        net.add(Orifice(f"o{k}", area=(20e-6, 30e-6)[k]))
        net.add(Line(f"vf{k}", length=(1.2, 2.0)[k], bore=(9.5e-3, 12.7e-3)[k], ends="volume-flow", segments=3,
                     pressure=(450e3, 350e3)[k], **ln))
        net.connect(f"tank_a{k}.port", f"o{k}.a")
        net.connect(f"o{k}.b", f"vf{k}.a")
        net.connect(f"vf{k}.b", f"tank_b{k}.port")
        net.add(Line(f"fv{k}", length=(1.0, 4.0)[k], bore=(9.5e-3, 6.4e-3)[k], ends="flow-volume", segments=3,
                     pressure=(320e3, 260e3)[k], **ln))
        net.add(CheckValve(f"check{k}", area=(50e-6, 40e-6)[k], crack_pressure=(6.9e3, 3e3)[k]))
        net.connect(f"tank_a{k}.port", f"fv{k}.a")
        net.connect(f"fv{k}.b", f"check{k}.inlet")
        net.connect(f"check{k}.outlet", f"tank_b{k}.port")
        net.add(SolenoidModulator(f"mod{k}", supply_area=(50e-6, 40e-6)[k], exhaust_area=(60e-6, 70e-6)[k],
                                  lag=(8e-3, 12e-3)[k], exhaust_without_hold=exhaust_alone))
        net.add(Line(f"vv{k}", length=(1.5, 2.5)[k], bore=(9.5e-3, 6.4e-3)[k], ends="volume-volume", segments=3,
                     pressure=(300e3, 200e3)[k], **ln))
        net.add(QuickReleaseValve(f"qr{k}", apply_area=(50e-6, 40e-6)[k], release_differential=(6.9e3, 4e3)[k]))
        net.add((BrakeChamber.type24, BrakeChamber.type30)[k](f"ch{k}", pressure=(250e3, 150e3)[k], thermal=thermal))
        net.connect(f"tank_a{k}.port", f"mod{k}.supply")
        net.connect(f"mod{k}.exhaust", "atm.port")
        net.connect(f"mod{k}.delivery", f"vv{k}.a")
        net.connect(f"vv{k}.b", f"qr{k}.inlet")
        net.connect(f"qr{k}.delivery", f"ch{k}.port")
        net.connect(f"qr{k}.exhaust", "atm.port")
    return net


def _random_point(asm, rng, sample):
    """Pressures +-20 %, flows up to +-40 % of the lines' choked flow at 1 bar
    (Reynolds numbers from 0 to ~5e4, both Blasius regimes), chamber strokes
    across both stops and velocities in and beyond the stick band, diaphragm
    openings across 0 and 1 (the clip), every solenoid input pair; every
    second sample puts the check and quick-release valves' pressure
    differences inside or next to their opening bands (crack / differential
    - 0.5 band .. + 1.5 band, either direction for the quick release)."""
    a = rng.standard_normal(asm.n_states)
    x = asm.x0 * (1.0 + 0.2 * a)
    b = rng.standard_normal(asm.n_states)
    x += 0.2 * asm.state_scale * b
    idx = asm.state_index
    # a volume whose state is its mass (netsim.gas.mass_is_state) gets the mass of a pressure drawn
    # as the pressure states' (initial +-20 %, +-0.2 bar), a chamber's at its drawn stroke
    masses = mass_pressure_states(asm)

    def draw_pressure(j):
        set_pressure(asm, x, masses[j], pressure_at(asm, asm.x0, masses[j]) * (1.0 + 0.2 * a[j]) + 0.2e5 * b[j])

    for j in masses:
        if not asm.state_names[j].startswith("ch"):
            draw_pressure(j)
    for k in range(2):
        for s in ("s_supply", "s_exhaust"):
            x[idx[f"mod{k}.{s}"]] = rng.uniform(-0.2, 1.2)
        x[idx[f"ch{k}.x"]] = rng.uniform(-0.005, 0.08)
        x[idx[f"ch{k}.v"]] = rng.choice((1e-4, 0.05)) * rng.standard_normal()
        if f"ch{k}.m" in idx and idx[f"ch{k}.m"] in masses:
            draw_pressure(idx[f"ch{k}.m"])
        if sample % 2:
            cv = asm.network.components[f"check{k}"].params
            # (the pressures of isentropic tanks and lines and of isothermal or isentropic chambers are
            # outputs: their states are masses, netsim.gas.mass_is_state)
            set_pressure(asm, x, f"fv{k}.p2", pressure_at(asm, x, f"tank_b{k}.p")
                         + cv.crack_pressure + cv.band * rng.uniform(-0.5, 1.5))
            qr = asm.network.components[f"qr{k}"].params
            dp = (qr.apply_differential if rng.uniform() < 0.5 else -qr.release_differential)
            set_pressure(asm, x, f"vv{k}.p2", pressure_at(asm, x, f"ch{k}.p")
                         + np.sign(dp) * (abs(dp) + qr.band * rng.uniform(-0.5, 1.5)))
    u = asm.u0.copy()
    for i, spec in enumerate(asm.input_specs):
        if spec.values is not None:
            u[i] = rng.choice(spec.values)
    return x, u


def assert_compiled_equals_numpy(asm, x, u, rtol=1e-12):
    """The compiled rhs at ``(x, u)`` equals the numpy kernels' to ``rtol``
    relative (and the reference is finite); names the states that differ."""
    asm.compiled = False
    ref = asm.evaluate(x, u)
    asm.compiled = True
    d = asm.evaluate(x, u)
    assert np.all(np.isfinite(ref))
    bad = np.abs(d - ref) > rtol * np.abs(ref) + 1e-300
    assert not np.any(bad), [(asm.state_names[i], d[i], ref[i]) for i in np.flatnonzero(bad)]


def _compare(asm, n_points, seed):
    assert asm._compiled_rhs() is not None
    rng = np.random.default_rng(seed)
    for sample in range(n_points):
        assert_compiled_equals_numpy(asm, *_random_point(asm, rng, sample))


@pytest.mark.parametrize("thermal,turbulent,damping", CASES)
def test_compiled_flow_matches_numpy_kernels(thermal, turbulent, damping):
    """Compiled rhs == numpy kernels to 1e-12 relative at 30 random states
    (see :func:`_random_point`) for every line option combination, with all
    four ``ends`` in one network (two instances per group)."""
    asm = _network(thermal, turbulent, damping).assemble()
    kinds = {g.cls.__name__: g for g in asm.groups}
    assert {"Line", "CheckValve", "QuickReleaseValve", "SolenoidModulator"} <= set(kinds)
    ends = {g.opt.ends for g in asm.groups if g.cls is Line}
    assert ends == {"flow-flow", "volume-flow", "flow-volume", "volume-volume"}
    assert all(g.n == 2 for g in asm.groups if g.cls is Line)
    assert all(g.opt.damped == (damping == "mixed") for g in asm.groups if g.cls is Line)
    _compare(asm, 30, seed=CASES.index((thermal, turbulent, damping)))


def test_compiled_solenoid_exhaust_alone():
    """``exhaust_without_hold="exhaust"`` (exhaust alone closes the supply
    diaphragm too): compiled == numpy at 30 random points, every input pair."""
    asm = _network("isentropic", True, "mixed", exhaust_alone="exhaust").assemble()
    _compare(asm, 30, seed=7)


def test_line_rates_one_line_equals_batch():
    """components._fast.line_rates (the numpy kernel's batched call) is
    line_rates1 per line: the lumped line's derivatives on a batch of 3
    points equal those at each point alone, to the last bit (same code)."""
    asm = _network("adiabatic", True, "mixed").assemble()
    rng = np.random.default_rng(3)
    asm.compiled = False
    X = np.array([_random_point(asm, rng, s)[0] for s in range(3)])
    u = asm.u0
    batch = asm.evaluate(X, np.broadcast_to(u, (3, u.size)))
    for k in range(3):
        np.testing.assert_array_equal(batch[k], asm.evaluate(X[k], u))


def test_uncompiled_options_return_none():
    """A lowpass line is not kind 6 (its kernel is components._compiled_misc's,
    tests/test_compiled_misc.py), and subclasses that redefine an equation do
    not inherit their parent's compiled kernel; a subclass adding only tags does."""
    net = netsim.Network("lowpass")
    net.add(Reservoir("a", volume=1e-3, pressure=5e5))
    net.add(Reservoir("b", volume=1e-3, pressure=1e5))
    net.add(Line("l", length=3.0, bore=9.5e-3, model="lowpass"))
    net.connect("a.port", "l.a")
    net.connect("l.b", "b.port")
    asm = net.assemble()
    (g,) = [g for g in asm.groups if g.cls is Line]
    assert Line.compiled(g)[1] != LINE

    class SlowLine(Line):
        @classmethod
        def derivatives(cls, g, x, u, P, T, m, H):
            return 0.5 * super().derivatives(g, x, u, P, T, m, H)

    class RoughLine(Line):  # only a private helper redefined: still other equations
        @classmethod
        def _face_flows(cls, g, x, m):
            return 2.0 * super()._face_flows(g, x, m)

    class LeakyCheck(CheckValve):
        @classmethod
        def port_flows(cls, g, x, u, P, T):
            return super().port_flows(g, x, u, P, T)

    class TaggedModulator(SolenoidModulator):
        tags = frozenset({"abs"})

    net = netsim.Network("subclasses")
    net.add(Atmosphere("atm"))
    net.add(Reservoir("a", volume=1e-3, pressure=5e5))
    net.add(Reservoir("b", volume=1e-3, pressure=1e5))
    net.add(SlowLine("l", length=3.0, bore=9.5e-3, segments=3))
    net.add(RoughLine("r", length=2.0, bore=9.5e-3, segments=2))
    net.add(LeakyCheck("c", area=30e-6))
    net.add(QuickReleaseValve("q"))
    net.add(TaggedModulator("m", supply_area=30e-6, exhaust_area=30e-6))
    net.connect("a.port", "l.a")
    net.connect("l.b", "b.port")
    net.connect("a.port", "r.a")
    net.connect("r.b", "b.port")
    net.connect("a.port", "c.inlet")
    net.connect("c.outlet", "b.port")
    net.connect("a.port", "m.supply")
    net.connect("m.delivery", "b.port")
    net.connect("m.exhaust", "atm.port")
    net.connect("b.port", "q.inlet")
    net.connect("q.delivery", "a.port")
    net.connect("q.exhaust", "atm.port")
    asm = net.assemble()
    spec = {g.cls: g.cls.compiled(g) for g in asm.groups}
    assert spec[SlowLine] is None and spec[RoughLine] is None and spec[LeakyCheck] is None
    assert spec[TaggedModulator] is not None and spec[QuickReleaseValve] is not None
    with pytest.warns(netsim.KernelWarning):  # the others stay compiled; these run their numpy kernels in it
        f = asm._compiled_rhs()
    assert f is not None and {n for names, _ in asm.python_kernels for n in names} == {'c', 'l', 'r'}
    asm.compiled = False  # the python kernels' own equations, inside the compiled rhs
    ref = asm.evaluate(asm.x0, asm.u0)
    asm.compiled = True
    np.testing.assert_allclose(f(asm.x0, asm.u0), ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref)))


def test_rosenbrock23_runs_lines_and_valves():
    """``method="Rosenbrock23"`` (the compiled integrator) runs a network of
    lines and valves: 50 ms of the isentropic network from its initial state
    (waves in the lines, modulators and check valves filling) at rtol = atol
    = 1e-8 (per state scale), on the same trajectory as scipy's BDF on the
    same rhs: every state within 2e-4 of its scale or value (measured 7e-5,
    the worst on a ringing line face; 1.5e-3 at rtol 1e-6, so the difference
    is integration error and shrinks with the tolerance), while the states
    move by up to 100 % of their scale over the run. The lines' unsteady-
    friction states (``z1_*``, ``z2_*``: the network's fastest modes, decaying
    at 200 nu/R^2) carry the largest global error of the second-order
    Rosenbrock pair: 4.0e-4 of their scale against BDF at rtol 1e-10, 8.7e-5
    at rtol 1e-9 (integration error, shrinking with the tolerance); they are
    held to 1e-3, every other state to 2e-4."""
    net = _network("isentropic", True, "mixed")
    ref = net.simulate(t_end=0.05, output_step=5e-3, method="BDF", rtol=1e-8, atol=1e-8)
    res = net.simulate(t_end=0.05, output_step=5e-3, method="Rosenbrock23", rtol=1e-8, atol=1e-8)
    scale = np.maximum(np.abs(ref.states), net.assemble().state_scale)
    z = np.array([n.split(".")[1].startswith(("z1_", "z2_")) for n in net.state_names])
    err = np.abs(res.states - ref.states) / scale
    assert np.all(err[:, ~z] <= 2e-4) and np.all(err[:, z] <= 1e-3)
    assert np.max(np.abs(ref.states[-1] - ref.states[0]) / scale[-1]) > 0.5


def test_bobtail_flow_groups_compiled():
    """Every bobtail group of kinds 6-9 (four Line groups: flow-volume x 3,
    flow-flow, flow-volume with another N, volume-flow x 4; the check valves,
    the quick release valve, the four modulators) has a compiled kernel."""
    from layouts import bobtail

    asm = bobtail.build(parking=False, charging=False).assemble()  # the service brakes: the groups above
    kinds = {}
    for g in asm.groups:
        if g.cls in (Line, CheckValve, QuickReleaseValve, SolenoidModulator):
            spec = g.cls.compiled(g)
            assert spec is not None, g.cls.__name__
            kinds.setdefault(g.cls.__name__, []).append(spec[1])
    assert kinds == {"Line": [6, 6, 6, 6], "CheckValve": [7], "QuickReleaseValve": [8], "SolenoidModulator": [9]}


def test_bobtail_flow_kernels_match_numpy():
    """On the bobtail itself (its real line sizes: N = 2 to 9 nodes, 4 to 19
    states per line), each kind 6-9 group's compiled ``node``, ``flows`` and
    ``derivatives``, fed the port states and node inflows of the numpy
    evaluation, give that evaluation's node states, port flows and state
    rates to 1e-12 relative, at 20 random states (pressures +-20 %, flows
    +-20 % of their scale, every solenoid input pair, random pedal). The
    relay and foot valves stay on numpy here (kinds 10-11 are compiled
    elsewhere), so the whole-network rhs is compared per group."""
    from components import _compiled_flow as cf
    from layouts import bobtail

    asm = bobtail.build(parking=False, charging=False).assemble()  # service brakes: numpy kernels throughout
    rng = np.random.default_rng(11)

    def close(a, b):
        assert np.all(np.abs(a - b) <= 1e-12 * np.abs(b) + 1e-300), (a, b)

    checked = set()
    for _ in range(20):
        x = asm.x0 * (1.0 + 0.2 * rng.standard_normal(asm.n_states))
        x += 0.2 * asm.state_scale * rng.standard_normal(asm.n_states)
        u = asm.u0.copy()
        for i, spec in enumerate(asm.input_specs):
            u[i] = rng.choice(spec.values) if spec.values is not None else rng.uniform(0.0, 1.0)
        asm.compiled = False
        dx = asm.evaluate(x, u)  # one point: the numpy kernels on the work arrays asm._one
        _, _, Pn, Tn, Pg, Tg, mf, hf, mn, hn = asm._one[:10]
        for g, cls, _, inputs, ports, vol, flows, net, (o, ns, n) in asm._plan:
            spec = cls.compiled(g) if hasattr(cls, "compiled") else None
            if spec is None or not cf.FIRST_KIND <= spec[1] < cf.FIRST_KIND + 4:
                continue
            checked.update(c.name for c in g.components)
            kind, Q = spec[1], np.ascontiguousarray(spec[2])
            X = np.ascontiguousarray(x[o: o + ns * n].reshape(ns, n))
            U = np.array([u[sl] for _, sl in inputs]).reshape(len(inputs), n)
            P = np.array([Pg[sl] for _, sl in ports])
            T = np.array([Tg[sl] for _, sl in ports])
            Pv, Tv = np.empty((len(vol), n)), np.empty((len(vol), n))
            cf.node(kind, X, U, Q, Pv, Tv)
            for j, (_, sl) in enumerate(vol):
                close(Pv[j], Pn[sl])
                close(Tv[j], Tn[sl])
            Mf, Hf = np.empty((len(flows), n)), np.empty((len(flows), n))
            cf.flows(kind, X, U, Q, P, T, Mf, Hf)
            for j, (_, sl) in enumerate(flows):
                close(Mf[j], mf[sl])
                close(Hf[j], hf[sl])
            M = np.array([(mf if is_flow else mn)[sl] for _, sl, is_flow in net])
            H = np.array([(hf if is_flow else hn)[sl] for _, sl, is_flow in net])
            D = np.empty((ns, n))
            cf.derivatives(kind, X, U, Q, P, T, M, H, D)
            close(D.ravel(), dx[o: o + ns * n])
    names = {"check_primary", "check_secondary", "quick_release", "line_fv_primary", "line_fv_secondary",
             "line_front_control", "line_rear_control", "line_relay_supply"}
    assert checked == names | {f"{kind}_{w}" for kind in ("mod", "hose") for w in bobtail.WHEEL_ENDS}
