"""Compiled whole-network kernel of the trailer relay modulator
(:class:`components.TrailerRelayModulator`, kind 12 of
:mod:`components._compiled_valves`) against the numpy kernels, which are the
reference; and the trailer layouts on the compiled rhs and integrators.

The compiled kernel is the numpy kernel's equations written per instance in
the same order of operations (the relay valve's seats and piston are the
kind-10 scalar helpers), so the two right-hand sides must agree to rounding:
1e-12 relative on every state rate, at random states that cross every branch
of the piecewise equations:

- relay piston position ``x`` across both hard stops (below 0 and beyond
  ``exhaust_lift + inlet_lift_max``), around the exhaust/poppet contact
  ``x = exhaust_lift``, inside the lapped band ``0 < k_c (x - x_e) < F_v0``
  (contact, inlet still shut: ``F_v0 / k_c`` = 20 um with the defaults) and
  with the inlet lifted past its port-area cap;
- piston velocity inside the Karnopp stick band ``|v| < v_s``, at its edge
  and beyond it;
- solenoid valve openings ``s_hold``, ``s_vent`` from -0.2 to 1.2 (both
  clip limits of the flow areas) and every combination of the inputs
  ``hold``, ``exhaust`` in {0, 1}, for both ``exhaust_without_hold`` options
  (they differ only at hold = 0, exhaust = 1);
- the three cavities' pressures +-20 % about random levels between
  atmosphere and the tank, so flows go both ways through all four seats
  (inlet, exhaust, hold, vent), subsonic (laminar band included) and choked.
"""

import itertools
import sys
from pathlib import Path

import numpy as np
import pytest

import netsim
from components import Atmosphere, BrakeChamber, Orifice, Reservoir, Supply, TrailerRelayModulator
from components._compiled_valves import TRAILER_RELAY_MODULATOR
from layouts import tractor_trailer, trailer

sys.path.insert(0, str(Path(__file__).parent))
from conftest import mass_pressure_states, set_pressure  # noqa: E402
from test_compiled_valves import relay_piston_state  # noqa: E402

P_ATM = 101325.0
P_TANK = 951e3
THERMALS = ("isothermal", "isentropic", "adiabatic")
ALONE = ("blow_through", "exhaust")
R_AIR = 287.05


def _network():
    """Per (thermal, exhaust_without_hold) option pair two modulators (the
    defaults; a different crack pressure, piston, friction, solenoid lag and
    areas), each fed through a control orifice from its own pilot supply, its
    delivery through an orifice to a Type 30 chamber or a reservoir."""
    net = netsim.Network("trm")
    net.add(Supply("tank", pressure=P_TANK))
    net.add(Atmosphere("atm"))
    for th, alone in itertools.product(THERMALS, ALONE):
        tag = f"{th}_{alone}"
        mods = [TrailerRelayModulator(f"trm_{tag}_0", thermal=th, exhaust_without_hold=alone),
                TrailerRelayModulator(f"trm_{tag}_1", thermal=th, exhaust_without_hold=alone, crack_pressure=6e4,
                                      piston_area=4e-3, coulomb=20.0, lag=8e-3, hold_area=8e-6, vent_area=20e-6,
                                      pressure=3e5)]
        loads = [BrakeChamber.type30(f"ch_{tag}_0", thermal=th),
                 Reservoir(f"ch_{tag}_1", volume=1e-3, pressure=P_ATM, thermal=th)]
        for k, (m, load) in enumerate(zip(mods, loads)):
            net.add(m)
            net.add(Supply(f"pilot_{tag}_{k}", pressure=5e5))
            net.add(Orifice(f"ctl_{tag}_{k}", area=10e-6))
            net.add(Orifice(f"del_{tag}_{k}", area=80e-6))
            net.add(load)
            net.connect(f"pilot_{tag}_{k}.port", f"ctl_{tag}_{k}.a")
            net.connect(f"ctl_{tag}_{k}.b", f"{m.name}.control")
            net.connect("tank.port", f"{m.name}.supply")
            net.connect(f"{m.name}.exhaust", "atm.port")
            net.connect(f"{m.name}.delivery", f"del_{tag}_{k}.a")
            net.connect(f"del_{tag}_{k}.b", f"{load.name}.port")
    return net


@pytest.fixture(scope="module")
def asm():
    return _network().assemble()


def _volume(c, cav, pos):
    p = c.params
    if isinstance(c, TrailerRelayModulator):
        sign = {"control": 0.0, "dome": 1.0, "delivery": -1.0}[cav]
        return getattr(p, f"{cav}_volume") + sign * p.piston_area * pos
    if isinstance(c, BrakeChamber):
        return p.dead_volume + p.area * pos
    return p.volume


def _random_state(asm, rng):
    """A random state and input of :func:`_network`'s assembly (module docstring)."""
    x = asm.x0.copy()
    comps = {c.name: c for g in asm.groups for c in g.components}
    masses = mass_pressure_states(asm)
    pending = {}  # the random pressures of the volumes whose state is the mass, set once the pistons are
    for i, name in enumerate(asm.state_names):
        comp, s = name.split(".")
        c = comps[comp]
        if s.startswith("p") or i in masses:
            pending[i] = rng.uniform(P_ATM, P_TANK) * (1.0 + 0.2 * rng.uniform(-1.0, 1.0))
            if i not in masses:
                x[i] = pending.pop(i)
        elif isinstance(c, TrailerRelayModulator):
            if s in ("x", "v"):
                x[i] = relay_piston_state(rng, c.params, s)
            elif s in ("s_hold", "s_vent"):
                x[i] = rng.choice([0.0, 1.0, rng.uniform(-0.2, 1.2), rng.uniform(0.0, 1.0)])
    for i, name in enumerate(asm.state_names):  # adiabatic masses: temperatures 250 .. 400 K
        comp, s = name.split(".")
        if (s == "m" or s.startswith("m_")) and i not in masses:
            cav = s[2:]
            pn = asm.state_index[f"{comp}.p_{cav}" if cav else f"{comp}.p"]
            V = _volume(comps[comp], cav, x[asm.state_index[f"{comp}.x"]] if f"{comp}.x" in asm.state_index else 0.0)
            x[i] = x[pn] * V / (R_AIR * rng.uniform(250.0, 400.0))
    for i, value in pending.items():  # a mass that is the state (isentropic, isothermal swept): from its pressure
        set_pressure(asm, x, masses[i], value)
    u = asm.u0.copy()
    for i, name in enumerate(asm.input_names):
        if name.endswith(".hold") or name.endswith(".exhaust"):
            u[i] = rng.choice([0.0, 1.0])
        elif name.endswith(".pressure"):
            u[i] *= rng.uniform(0.8, 1.1)
    return x, u


def _reference(asm, x, u):
    asm.compiled = False
    try:
        return asm.evaluate(x, u)
    finally:
        asm.compiled = True


def test_groups_are_compiled(asm):
    """Each (thermal, exhaust_without_hold) pair is its own kernel group of two
    modulators, each group compiles to kind 12, and so the whole network runs
    the compiled rhs."""
    sizes = [g.n for g in asm.groups if g.cls is TrailerRelayModulator
             if g.cls.compiled(g)[1] == TRAILER_RELAY_MODULATOR]
    assert sizes == [2] * 6
    assert asm._compiled_rhs() is not None


def test_compiled_matches_numpy_kernels(asm):
    """Compiled rhs == numpy kernels to 1e-12 relative at 40 random states
    (module docstring), and the draws reached the stops, the lapped band,
    both clip limits of the solenoid openings and every input combination."""
    rng = np.random.default_rng(612)
    ix = [asm.state_index[n] for n in asm.state_names if n.startswith("trm_") and n.endswith(".x")]
    isv = [asm.state_index[n] for n in asm.state_names if n.endswith(".s_hold") or n.endswith(".s_vent")]
    names = sorted({n.split(".")[0] for n in asm.state_names if n.startswith("trm_")})
    iu = [(asm.input_index[f"{n}.hold"], asm.input_index[f"{n}.exhaust"]) for n in names]
    seen, combos = set(), set()
    for _ in range(40):
        x, u = _random_state(asm, rng)
        seen |= {"below" if v < 0 else "lap" if 2.5e-3 <= v <= 2.5e-3 + 2e-5 else "above" if v > 5.5e-3 else ""
                 for v in x[ix]}
        seen |= {"s<0" if s < 0 else "s>1" if s > 1 else "" for s in x[isv]}
        combos |= {(u[a], u[b]) for a, b in iu}
        ref = _reference(asm, x, u)
        d = asm.evaluate(x, u)
        assert np.all(np.isfinite(ref))
        bad = np.abs(d - ref) > 1e-12 * np.abs(ref) + 1e-300
        assert not bad.any(), [(asm.state_names[i], d[i], ref[i]) for i in np.flatnonzero(bad)]
    assert {"below", "lap", "above", "s<0", "s>1"} <= seen
    assert combos == set(itertools.product((0.0, 1.0), repeat=2))


def test_exhaust_alone_option_matters(asm):
    """The option really reaches the compiled kernel: with the hold solenoid
    off and the exhaust on, the hold valve's target is open (blow_through:
    ds_hold/dt = (1 - s_hold) / lag > 0 from s_hold = 0.5) or shut (exhaust:
    (0 - 0.5) / lag < 0), on both kernels alike."""
    x, u = asm.x0.copy(), asm.u0.copy()
    for n in asm.state_names:
        if n.endswith(".s_hold"):
            x[asm.state_index[n]] = 0.5
    for n in asm.input_names:
        if n.endswith(".exhaust"):
            u[asm.input_index[n]] = 1.0
    d, ref = asm.evaluate(x, u), _reference(asm, x, u)
    np.testing.assert_allclose(d, ref, rtol=1e-12, atol=1e-300)
    for n in asm.state_names:
        if n.endswith(".s_hold"):
            lag = 8e-3 if n.split(".")[0].endswith("_1") else 5e-3
            expect = (0.0 - 0.5) / lag if "_exhaust_" in n else (1.0 - 0.5) / lag
            assert d[asm.state_index[n]] == pytest.approx(expect, rel=1e-12), n


def test_not_compiled_returns_none(asm):
    """A linearization branch and a subclass that redefines the dome flows
    keep the numpy kernels; a subclass that only tags keeps the kernel."""

    class Dome(TrailerRelayModulator):
        @classmethod
        def _dome_flows(cls, g, x, P, T, cs):
            return super()._dome_flows(g, x, P, T, cs)

    class Tagged(TrailerRelayModulator):
        """Only a docstring: the same equations."""

    net = netsim.Network("sub")
    net.add(Supply("tank", pressure=P_TANK))
    net.add(Atmosphere("atm"))
    for k, cls in enumerate((Dome, Tagged)):
        net.add(cls(f"m{k}"))
        net.add(Orifice(f"o{k}", area=1e-6))
        net.connect("tank.port", f"o{k}.a")
        net.connect(f"o{k}.b", f"m{k}.control")
        net.connect("tank.port", f"m{k}.supply")
        net.connect(f"m{k}.exhaust", "atm.port")
        net.add(Orifice(f"l{k}", area=1e-6))
        net.connect(f"m{k}.delivery", f"l{k}.a")
        net.connect(f"l{k}.b", "atm.port")
    sub = net.assemble()
    specs = {g.cls: g.cls.compiled(g) for g in sub.groups if issubclass(g.cls, TrailerRelayModulator)}
    assert specs[Dome] is None and specs[Tagged][1] == TRAILER_RELAY_MODULATOR
    with pytest.warns(netsim.KernelWarning):  # the others stay compiled; these run their numpy kernels in it
        f = sub._compiled_rhs()
    assert f is not None and {n for names, _ in sub.python_kernels for n in names} == {'m0'}
    sub.compiled = False  # the python kernels' own equations, inside the compiled rhs
    ref = sub.evaluate(sub.x0, sub.u0)
    sub.compiled = True
    np.testing.assert_allclose(f(sub.x0, sub.u0), ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref)))
    g = next(g for g in asm.groups if g.cls is TrailerRelayModulator)
    g.branch = "apply"
    try:
        assert TrailerRelayModulator.compiled(g) is None
    finally:
        g.branch = None


@pytest.mark.parametrize("layout", [trailer, tractor_trailer])
def test_layouts_are_compiled(layout):
    """The trailer layouts (their TrailerRelayModulator was the last component
    without a compiled kernel) now run the compiled rhs, equal to the numpy
    kernels to 1e-12 relative at 5 states perturbed about x0, the solenoid
    inputs in all four combinations."""
    asm = layout.build().assemble()
    assert asm._compiled_rhs() is not None and asm.compiled_integrator("NDF") is not None
    rng = np.random.default_rng(613)
    ih = [asm.input_index[n] for n in asm.input_names if n.endswith("relay_modulator.hold")]
    ie = [asm.input_index[n] for n in asm.input_names if n.endswith("relay_modulator.exhaust")]
    assert ih and ie
    for hold, exhaust in itertools.product((0.0, 1.0), repeat=2):
        x = asm.x0 * (1.0 + 0.02 * rng.standard_normal(asm.n_states))
        x += 0.01 * asm.state_scale * rng.standard_normal(asm.n_states)
        u = asm.u0.copy()
        u[ih], u[ie] = hold, exhaust
        np.testing.assert_allclose(asm.evaluate(x, u), _reference(asm, x, u), rtol=1e-12, atol=1e-300)


@pytest.mark.parametrize("scenario", ["full-application", "abs-cycling"])
def test_trailer_scenarios_ndf_match_cvode(scenario):
    """The trailer's full application (1 s) and ABS cycling (hold / exhaust /
    build every 20 ms from 0.6 s, 12 segments) by the compiled NDF equal
    CVODE's (default tolerances rtol = atol = 1e-6) within 25 Pa on every
    chamber at every sample.

    The bound: both integrators control the local error per step to about
    rtol p + atol 1e5 Pa = 0.76 + 0.1 Pa at the 760 kPa lap; the global
    error is that times the error accumulated over the steps of the
    lightly damped lapped phase (the relay piston's stick-slip and the hoses'
    ringing about the lap). Measured against a rtol = atol = 1e-9 CVODE run
    of the full application: CVODE 15 Pa (~18 local tolerances, the largest
    at t = 0.91 s, long after the 10 MPa/s rise), NDF 3 Pa; 25 Pa (~30 local
    tolerances, 3e-5 of the lap pressure) covers their sum with margin, and is
    far below the physics' scale (the 4.5 psi = 31 kPa crack pressure).
    The chambers must also reach the lap (above 700 kPa), so that the
    comparison is of an application, and NDF must sample the same times.
    """
    sc = trailer.SCENARIOS[scenario]
    net = trailer.build(**sc["build"])
    ref = net.simulate(t_end=sc["t_end"], inputs=sc["inputs"])
    ndf = net.simulate(t_end=sc["t_end"], inputs=sc["inputs"], method="NDF")
    assert ndf.stats["segments"] == ref.stats["segments"] and ndf.stats["njev"] > 0
    np.testing.assert_array_equal(ndf.time, ref.time)
    for w in trailer.CHAMBERS:
        c = f"chamber_{w}.p"
        assert np.max(ref[c]) > 700e3
        assert np.max(np.abs(ndf[c] - ref[c])) < 25.0, (c, np.max(np.abs(ndf[c] - ref[c])))


def test_tractor_trailer_rosenbrock_runs():
    """``method="Rosenbrock23"`` runs the tractor-trailer (refused before: the
    trailer's modulator had no compiled kernel): 0.3 s of a full application,
    every chamber (tractor and trailer) within 25 Pa of CVODE's at every
    sample, the bound derived as in :func:`test_trailer_scenarios_ndf_match_cvode`
    (~30 local tolerances of rtol p + atol 1e5 Pa; measured 3 Pa), and the
    trailer chambers really applying (above 200 kPa by 0.3 s)."""
    sc = tractor_trailer.SCENARIOS["full-application"]
    net = tractor_trailer.build(**sc["build"])
    ref = net.simulate(t_end=0.3, inputs=sc["inputs"])
    ros = net.simulate(t_end=0.3, inputs=sc["inputs"], method="Rosenbrock23")
    np.testing.assert_array_equal(ros.time, ref.time)
    cols = [n for n in ref.names if "chamber" in n and n.endswith(".p")]
    assert len(cols) == 8
    for c in cols:
        if c.startswith("trailer"):
            assert np.max(ref[c]) > 200e3
        assert np.max(np.abs(ros[c] - ref[c])) < 25.0, (c, np.max(np.abs(ros[c] - ref[c])))
