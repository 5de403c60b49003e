"""Property-based test (hypothesis) over random closed networks.

A closed network (tanks and brake chambers joined by orifices, check valves
and lines, lumped or lowpass, every thermal model; no supply, no exhaust)
exchanges air only between its own volumes, so whatever the parameters:

* the run succeeds and every absolute pressure and mass stays positive and
  finite (the flow out of a volume vanishes with its pressure; a lumped
  line's flow stops as its source empties; a lowpass line never pumps
  against the pressure difference);
* the total mass of air (volumes plus the air inside lumped lines) is
  constant to round-off, relative drift below 1e-9, in every thermal model:
  the mass is a linear function of the states everywhere. An adiabatic
  volume carries its mass as a state; an isothermal tank's is p V / (R T)
  with V and T fixed; an isentropic volume (whose mass V rho0 (p/p0)^(1/gamma)
  is not linear in p) and an isothermal chamber or piston cavity (p V(x) / (R T))
  carry their mass ``m`` as the state instead of p (netsim.gas.mass_is_state).
  dm/dt of every volume is the sum of its port flows and each flow element
  takes from one node what it gives to another, so every linear
  multistep / Runge-Kutta / Rosenbrock step changes sum(m) by a sum of
  terms that cancel: a linear invariant of the right-hand side is kept by
  the integrator to round-off.

Valve networks (:func:`valve_networks`) add the valves that need a supply
and an exhaust: relay valves, quick-release valves, a foot valve driven by
a pedal input, and modulators (two-path, solenoid, averaged) driven by their
commands, fed from a supply tank and exhausting into an atmosphere tank
(large finite reservoirs, so the whole network stays closed and its mass,
now including the relay and foot valves' cavities, is conserved as above,
to round-off),
or into an ``Atmosphere`` boundary (then positivity and finiteness only).
They run on the numpy kernels (``compiled = False``): every random
combination of component types and options would otherwise compile its own
whole-network right-hand side (10-20 s each); the compiled kernels are held
against the numpy ones in tests/test_compiled_*.py.

CI runs a fixed-seed subset (``derandomize``, a few examples); set
``NETSIM_HYPOTHESIS_EXAMPLES=1000`` for the long run (also derandomized: the
same 1000 networks every time; ``NETSIM_HYPOTHESIS_RANDOM=1`` draws new ones).
"""

import os

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import netsim  # noqa: E402
from components import (AveragedModulator, Atmosphere, BrakeChamber, CheckValve, FootValve, Line,  # noqa: E402
                        Modulator, Orifice, QuickReleaseValve, RelayValve, Reservoir, SolenoidModulator)
from netsim.gas import R_AIR  # noqa: E402
from netsim.signals import Ramp, Schedule  # noqa: E402

EXAMPLES = int(os.environ.get("NETSIM_HYPOTHESIS_EXAMPLES", "8"))
THERMAL = ["isothermal", "isentropic", "adiabatic"]


@st.composite
def closed_networks(draw):
    """``(network, thermal models used)``: 2-4 volumes on a random tree of
    flow elements (plus possibly one loop)."""
    n_vol = draw(st.integers(2, 4))
    used = set()
    net = netsim.Network("random")
    vols = []
    for i in range(n_vol):
        thermal = draw(st.sampled_from(THERMAL))
        used.add(thermal)
        p = draw(st.floats(1.05e5, 1.0e6))
        if draw(st.integers(0, 3)) == 0:
            c = net.add(BrakeChamber.type24(f"v{i}", pressure=p, thermal=thermal))
            if thermal == "isothermal":
                used.add("isothermal chamber")
        else:
            V = draw(st.floats(1e-5, 2e-2))
            c = net.add(Reservoir(f"v{i}", volume=V, pressure=p, thermal=thermal))
        vols.append(c.name)
    edges = [(draw(st.integers(0, i - 1)), i) for i in range(1, n_vol)]
    if n_vol > 2 and draw(st.booleans()):
        edges.append((0, n_vol - 1))
    for k, (i, j) in enumerate(edges):
        kind = draw(st.sampled_from(["orifice", "check", "lumped", "lowpass"]))
        name = f"f{k}"
        if kind == "orifice":
            el = Orifice(name, area=draw(st.floats(1e-7, 1e-4)))
            a, b = "a", "b"
        elif kind == "check":
            el = CheckValve(name, area=draw(st.floats(1e-7, 1e-4)))
            a, b = "inlet", "outlet"
        elif kind == "lumped":
            thermal = draw(st.sampled_from(THERMAL))
            used.add(thermal)
            el = Line(name, length=draw(st.floats(0.1, 5.0)), bore=draw(st.floats(4e-3, 16e-3)), thermal=thermal,
                      pressure=draw(st.floats(1.05e5, 1.0e6)))
            a, b = "a", "b"
        else:
            el = Line(name, length=draw(st.floats(0.1, 5.0)), bore=draw(st.floats(4e-3, 16e-3)), model="lowpass",
                      pressure=draw(st.floats(1.05e5, 1.0e6)))
            a, b = "a", "b"
        net.add(el)
        net.connect(f"{vols[i]}.port", f"{name}.{a}")
        net.connect(f"{name}.{b}", f"{vols[j]}.port")
    return net, used


def cavity_mass(c, res):
    """Air in a relay or foot valve's cavities: ``m_<cavity>`` when adiabatic,
    or when the mass is the state (isentropic, an isothermal cavity swept by
    the piston), else p V / (R T) with the relay valve's volumes swept by its piston
    (``V = V0 + sign A_p x``, :meth:`RelayValve.cavities`)."""
    q = c.params
    if isinstance(c, RelayValve):
        cavs = [(n, V0 + sign * q.piston_area * res[f"{c.name}.x"]) for n, V0, sign, _ in c.cavities(q)]
    else:
        cavs = [(n, getattr(q, vol)) for n, vol, _ in c._CAV]
    m = 0.0
    for n, V in cavs:
        if f"{c.name}.m_{n}" in res.names:
            m = m + res[f"{c.name}.m_{n}"]
        else:
            m = m + res[f"{c.name}.p_{n}"] * V / (R_AIR * res[f"{c.name}.T_{n}"])
    return m


def total_mass(net, res):
    """Air in the volumes (their ``m``), inside lumped lines (``mass``) and in
    the valves' cavities (:func:`cavity_mass`)."""
    m = 0.0
    for c in net:
        if isinstance(c, (Reservoir, BrakeChamber)):
            m = m + res[f"{c.name}.m"]
        elif isinstance(c, Line):
            m = m + res[f"{c.name}.mass"]
        elif isinstance(c, (RelayValve, FootValve)):
            m = m + cavity_mass(c, res)
    return m


def _times(draw, k, t_end):
    """``k`` distinct switching times in (0, t_end), 1 ms apart at least, increasing."""
    return [t * 1e-3 for t in sorted(draw(st.lists(st.integers(1, int(t_end * 1e3) - 1), min_size=k, max_size=k, unique=True)))]


@st.composite
def valve_networks(draw, t_end=0.15):
    """``(network, inputs, thermal models used, closed)``: a supply tank (20-60 L,
    6-10 bar) and an atmosphere (a 5 m^3 isothermal tank at 1 atm, or an
    ``Atmosphere`` boundary when not ``closed``), 1-3 valves that need both
    (relay, quick-release, foot valve, modulators), each delivering through
    an orifice or a line (lumped or lowpass) into a brake chamber or a tank,
    their commands random schedules within the run. A relay valve's control
    and a quick-release valve's inlet come from the foot valve's delivery
    when there is one, else from a control tank at a random pressure that
    the supply fills through a small orifice."""
    used = set()
    net = netsim.Network("valves")
    inputs = {}
    th = draw(st.sampled_from(THERMAL))
    used.add(th)
    net.add(Reservoir("sup", volume=draw(st.floats(20e-3, 60e-3)), pressure=draw(st.floats(6e5, 1.0e6)), thermal=th))
    closed = draw(st.booleans())
    if closed:
        net.add(Reservoir("atm", volume=5.0, pressure=101325.0, thermal="isothermal"))
    else:
        net.add(Atmosphere("atm"))
    n = [0]

    def name(prefix):
        n[0] += 1
        return f"{prefix}{n[0]}"

    def load(src):
        """``src`` (a volume port) -> orifice or line -> chamber or tank."""
        el = name("f")
        kind = draw(st.sampled_from(["orifice", "lumped", "lowpass"]))
        if kind == "orifice":
            net.add(Orifice(el, area=draw(st.floats(5e-6, 1e-4))))
        else:
            kw = {}
            if kind == "lumped":
                kw["thermal"] = draw(st.sampled_from(THERMAL))
                used.add(kw["thermal"])
            net.add(Line(el, length=draw(st.floats(0.2, 5.0)), bore=draw(st.floats(6e-3, 16e-3)), model=kind,
                         pressure=101325.0, **kw))
        net.connect(src, f"{el}.a")
        net.connect(f"{el}.b", f"{volume()}.port")

    def volume(pressure=101325.0):
        v, t = name("v"), draw(st.sampled_from(THERMAL))
        used.add(t)
        if draw(st.booleans()):
            net.add(BrakeChamber.type24(v, pressure=pressure, thermal=t))
            if t == "isothermal":
                used.add("isothermal chamber")
        else:
            net.add(Reservoir(v, volume=draw(st.floats(1e-4, 5e-3)), pressure=pressure, thermal=t))
        return v

    kinds = draw(st.lists(st.sampled_from(["relay", "quick", "foot", "modulator", "solenoid", "averaged"]),
                          min_size=1, max_size=3, unique=True))
    control = None  # a volume port that carries a control pressure
    if "foot" in kinds:
        t = draw(st.sampled_from(THERMAL))
        used.add(t)
        net.add(FootValve("fv", thermal=t))
        for circuit in ("primary", "secondary"):
            net.connect("sup.port", f"fv.{circuit}_supply")
        net.connect("fv.exhaust", "atm.port")
        t0 = draw(st.floats(0.0, 0.5 * t_end))
        inputs["fv.pedal"] = Ramp(t0, t0 + draw(st.floats(1e-3, 0.5 * t_end)), 0.0, draw(st.floats(0.0, 1.0)))
        load("fv.secondary_delivery")
        load("fv.primary_delivery")
        control = "fv.primary_delivery"
    if control is None and ("relay" in kinds or "quick" in kinds):
        # a control tank at a random pressure, filled from the supply through a small orifice
        control = f"{volume(draw(st.floats(1.2e5, 9e5)))}.port"
        fill = name("f")
        net.add(Orifice(fill, area=draw(st.floats(1e-7, 5e-6))))
        net.connect("sup.port", f"{fill}.a")
        net.connect(f"{fill}.b", control)
    for kind in kinds:
        if kind == "relay":
            t = draw(st.sampled_from(THERMAL))
            used.add(t)
            rv = name("rv")
            net.add(RelayValve(rv, thermal=t))
            if t == "isothermal":  # swept cavities: their masses are the states, as an isothermal chamber's
                used.add("isothermal chamber")
            pilot = name("f")
            net.add(Orifice(pilot, area=draw(st.floats(2e-6, 2e-5))))
            net.connect(control, f"{pilot}.a")
            net.connect(f"{pilot}.b", f"{rv}.control")
            net.connect("sup.port", f"{rv}.supply")
            net.connect(f"{rv}.exhaust", "atm.port")
            load(f"{rv}.delivery")
        elif kind == "quick":
            q = name("qr")
            net.add(QuickReleaseValve(q))
            net.connect(control, f"{q}.inlet")
            net.connect(f"{q}.delivery", f"{volume()}.port")
            net.connect(f"{q}.exhaust", "atm.port")
        elif kind != "foot":
            m = name("mod")
            areas = dict(supply_area=draw(st.floats(5e-6, 5e-5)), exhaust_area=draw(st.floats(5e-6, 5e-5)))
            times = _times(draw, 3, t_end)
            if kind == "modulator":
                net.add(Modulator(m, **areas))
                inputs[f"{m}.command"] = Schedule(
                    [(t, draw(st.sampled_from([-1.0, 0.0, 1.0]))) for t in [0.0] + times])
            elif kind == "solenoid":
                net.add(SolenoidModulator(m, **areas))
                for coil in ("hold", "exhaust"):
                    inputs[f"{m}.{coil}"] = Schedule(
                        [(t, draw(st.sampled_from([0.0, 1.0]))) for t in [0.0] + times])
            else:
                net.add(AveragedModulator(m, **areas))
                inputs[f"{m}.duty"] = Schedule([(t, draw(st.floats(0.0, 1.0))) for t in [0.0] + times])
            net.connect("sup.port", f"{m}.supply")
            net.connect(f"{m}.delivery", f"{volume()}.port")
            net.connect(f"{m}.exhaust", "atm.port")
    return net, inputs, used, closed


@settings(max_examples=EXAMPLES, deadline=None, derandomize=os.environ.get("NETSIM_HYPOTHESIS_RANDOM") is None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(closed_networks())
def test_random_closed_networks_stay_physical_and_conserve_mass(case):
    """See the module docstring for the properties and their tolerances."""
    net, used = case
    try:
        res = net.simulate(0.1, output_step=0.01)
    except netsim.NetsimError as exc:
        raise AssertionError(f"{exc}\nnetwork: {net.to_dict()}") from None
    states = res.states
    assert np.all(np.isfinite(states))
    for j, (name, unit) in enumerate(zip(net.assemble().state_names, net.assemble().state_units)):
        if unit in ("Pa", "kg"):
            assert states[:, j].min() > 0.0, (name, states[:, j].min())
    m = total_mass(net, res)
    drift = np.max(np.abs(m - m[0])) / m[0]
    assert drift < 1e-9, (drift, used, net.to_dict())


@settings(max_examples=EXAMPLES, deadline=None, derandomize=os.environ.get("NETSIM_HYPOTHESIS_RANDOM") is None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(valve_networks())
def test_random_valve_networks_stay_physical_and_conserve_mass(case):
    """Valves with a supply and an exhaust, commanded at random: the run
    succeeds, every absolute pressure and mass stays positive and finite,
    and with the atmosphere a tank (``closed``) the total mass is conserved
    as in the closed networks (see the module docstring)."""
    net, inputs, used, closed = case
    net.assemble().compiled = False
    try:
        res = net.simulate(0.15, output_step=0.01, inputs=inputs)
    except netsim.NetsimError as exc:
        raise AssertionError(f"{exc}\nnetwork: {net.to_dict()}\ninputs: {inputs}") from None
    states = res.states
    assert np.all(np.isfinite(states))
    for j, (name, unit) in enumerate(zip(net.assemble().state_names, net.assemble().state_units)):
        if unit in ("Pa", "kg"):
            assert states[:, j].min() > 0.0, (name, states[:, j].min(), net.to_dict(), inputs)
    if closed:
        m = total_mass(net, res)
        drift = np.max(np.abs(m - m[0])) / m[0]
        assert drift < 1e-9, (drift, used, net.to_dict(), inputs)


METHODS = ["CVODE", "BDF", "Radau", "LSODA", "NDF", "Rosenbrock23"]


@settings(max_examples=max(6, EXAMPLES // 2), deadline=None,
          derandomize=os.environ.get("NETSIM_HYPOTHESIS_RANDOM") is None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(closed_networks(), st.sampled_from(METHODS), st.integers(5, 3000), st.sampled_from([1e-3, 1e-6, 1e-9]))
def test_any_method_either_succeeds_or_raises_a_netsim_error(case, method, max_steps, rtol):
    """Whatever the network, method, step limit and tolerance, a run returns
    a finite result or raises a ``netsim.errors`` exception (a SolverError
    saying when and where); never another Python error, never more than
    ``max_steps`` steps."""
    net, _ = case
    try:
        res = net.simulate(0.05, output_step=0.01, method=method, max_steps=max_steps, rtol=rtol)
    except netsim.NetsimError as exc:
        assert isinstance(exc, netsim.SolverError) and "t = " in str(exc), exc
        return
    assert np.all(np.isfinite(res.states))


KNOWN_CVODE_FAILURE = {
    "name": "random", "components": [
        {"name": "v0", "type": "BrakeChamber", "params": {
            "area": 0.01548384, "dead_volume": 0.000184257696, "stroke": 0.0635, "spring_rate": 3362.435236732346,
            "spring_preload": 427.02927506500794, "contact_stroke": 0.0127, "load_stiffness": 318086.37339488,
            "pressure": 137621.0, "thermal": "isothermal"}},
        {"name": "v1", "type": "Reservoir", "params": {"volume": 1e-05, "pressure": 654639.0, "thermal": "adiabatic"}},
        {"name": "f0", "type": "Line", "params": {"length": 2.0, "bore": 0.015625, "thermal": "isothermal",
                                                  "pressure": 345309.0}}],
    "connections": [["v0.port", "f0.a"], ["f0.b", "v1.port"]]}


@pytest.mark.xfail(strict=True, raises=netsim.SolverError, reason="known: CVODE at rtol 1e-6 accepts steps that drive the 10 cm^3 tank "
                                       "to a negative pressure (NDF and CVODE at rtol 1e-7 run it)")
def test_known_cvode_failure_found_by_the_property_test():
    """A network the random search found (1 in about 3000): a 10 cm^3 tank
    at the end of 2 m of 16 mm line (each of the line's 14 nodes holds about
    27 cm^3). NDF runs it (tank minimum 196 kPa), CVODE at rtol = 1e-7 too;
    at the default rtol = 1e-6 CVODE's accepted steps drive the tank's
    pressure negative and it fails with a SolverError naming the tank."""
    net = netsim.Network.from_dict(KNOWN_CVODE_FAILURE)
    assert net.simulate(0.1, output_step=0.01, method="NDF")["v1.p"].min() > 1.9e5
    assert net.simulate(0.1, output_step=0.01, rtol=1e-7)["v1.p"].min() > 1.9e5
    net.simulate(0.1, output_step=0.01)  # the known failure (a SolverError); passing would be an XPASS
