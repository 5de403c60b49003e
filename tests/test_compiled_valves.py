"""Compiled whole-network kernels of the relay and foot valves
(:mod:`components._compiled_valves`, kinds 10-11 of :mod:`components._compiled`)
against the numpy kernels, which are the reference.

The compiled kernels are the numpy kernels' equations written per instance in
the same order of operations, so the two right-hand sides must agree to
rounding: 1e-12 relative on every state rate (a few ulp of the largest term,
as the rates are sums of terms of similar size), at random states that cross
every branch of the piecewise equations:

- relay piston position ``x`` across both hard stops (below 0 and beyond
  ``exhaust_lift + inlet_lift_max``), around the exhaust/poppet contact
  ``x = exhaust_lift``, inside the lapped band ``0 < k_c (x - x_e) < F_v0``
  (contact but the inlet still shut: at most ``F_v0 / k_c`` = 20 um with the
  defaults) and with the inlet lifted past its port-area cap;
- piston velocity inside the Karnopp stick band ``|v| < v_s`` (static friction
  cancels the applied force), at its edge and beyond it (kinetic friction);
- foot-valve pedal from 0 (released: exhausts open) through the crack travel
  and the lapped band to 1 (inlets wide open, primary piston pushing the relay
  piston mechanically);
- cavity pressures +-20 % about random levels between atmosphere and the tank,
  so flows go both ways through every seat, subsonic (laminar band included)
  and choked.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

import netsim
from components import Atmosphere, BrakeChamber, FootValve, Orifice, Reservoir, Supply
from components._compiled import same_kernels
from components._compiled_valves import _FOOT_NAMES, _RELAY_NAMES, FOOT_VALVE, RELAY_VALVE, TRAILER_RELAY_MODULATOR
from components.relay_valve import RelayValve

sys.path.insert(0, str(Path(__file__).parent))
from conftest import mass_pressure_states, set_pressure  # noqa: E402

P_ATM = 101325.0
P_TANK = 951e3
THERMALS = ("isothermal", "isentropic", "adiabatic")


def relay_piston_state(rng, p, s):
    """A random relay-piston travel ``s = "x"`` (beyond the top stop, on the
    exhaust seat, around the crack point and the lapped band, metering,
    beyond the bottom stop) or velocity ``s = "v"`` (inside, at the edge of
    and beyond the stick band) for the RelayValve parameters ``p``."""
    xe, top = p.exhaust_lift, p.exhaust_lift + p.inlet_lift_max
    lap = p.valve_preload / p.seat_stiffness
    if s == "x":
        return rng.choice([rng.uniform(-3e-4, 0.0), rng.uniform(0.0, xe), xe + rng.uniform(-2 * lap, 2 * lap),
                           xe + rng.uniform(0.0, lap), rng.uniform(xe, top), rng.uniform(top, top + 3e-4)])
    vs = p.stick_velocity
    return rng.choice([rng.uniform(-vs, vs), rng.uniform(-0.5, 0.5), vs, -vs, 0.0])


def _valve_network(thermals=THERMALS):
    """Per thermal model two foot valves (different tank pressures and
    springs) whose deliveries pilot three relay valves (different crack
    pressures, piston areas, frictions) through orifices; relay deliveries to
    Type 30 / Type 24 chambers and a reservoir. Every other component is a
    compiled type (Supply, Atmosphere, Orifice, Reservoir, BrakeChamber)."""
    net = netsim.Network("valves")
    net.add(Supply("tank", pressure=P_TANK))
    net.add(Atmosphere("atm"))
    for th in thermals:
        fvs = [FootValve(f"fv_{th}_0", thermal=th),
               FootValve(f"fv_{th}_1", thermal=th, graduating_rate=1.5e5, valve_preload=10.0, pressure=3e5)]
        for fv in fvs:
            net.add(fv)
            net.connect("tank.port", f"{fv.name}.primary_supply")
            net.connect("tank.port", f"{fv.name}.secondary_supply")
            net.connect(f"{fv.name}.exhaust", "atm.port")
        rvs = [RelayValve(f"rv_{th}_0", thermal=th),
               RelayValve(f"rv_{th}_1", thermal=th, crack_pressure=6e4, piston_area=5e-3, coulomb=20.0),
               RelayValve(f"rv_{th}_2", thermal=th, coulomb=0.0, viscous=0.0, pressure=4e5)]
        pilots = [f"fv_{th}_0.primary_delivery", f"fv_{th}_0.secondary_delivery", f"fv_{th}_1.primary_delivery"]
        loads = [BrakeChamber.type30(f"ch_{th}_0", thermal=th), BrakeChamber.type24(f"ch_{th}_1", thermal=th),
                 Reservoir(f"ch_{th}_2", volume=1e-3, pressure=P_ATM, thermal=th)]
        for k, (rv, pilot, load) in enumerate(zip(rvs, pilots, loads)):
            net.add(rv)
            net.add(Orifice(f"pilot_{th}_{k}", area=10e-6))
            net.add(Orifice(f"line_{th}_{k}", area=80e-6))
            net.add(load)
            net.connect(pilot, f"pilot_{th}_{k}.a")
            net.connect(f"pilot_{th}_{k}.b", f"{rv.name}.control")
            net.connect("tank.port", f"{rv.name}.supply")
            net.connect(f"{rv.name}.exhaust", "atm.port")
            net.connect(f"{rv.name}.delivery", f"line_{th}_{k}.a")
            net.connect(f"line_{th}_{k}.b", f"{load.name}.port")
        # the second foot valve's secondary circuit to a reservoir
        net.add(Orifice(f"l2_{th}", area=30e-6))
        net.add(Reservoir(f"r2_{th}", volume=2e-3, pressure=P_ATM, thermal=th))
        net.connect(f"fv_{th}_1.secondary_delivery", f"l2_{th}.a")
        net.connect(f"l2_{th}.b", f"r2_{th}.port")
    return net


def _random_state(asm, rng):
    """A random state and input of :func:`_valve_network`'s assembly (see the module docstring)."""
    x = asm.x0.copy()
    comps = {c.name: c for g in asm.groups for c in g.components}
    levels = {}
    masses = mass_pressure_states(asm)
    pending = {}  # the random pressures of the volumes whose state is the mass, set once the pistons are
    for i, name in enumerate(asm.state_names):
        comp, s = name.split(".")
        if s.startswith("p") or i in masses:  # every pressure: a random level, +-20 %
            pname = masses.get(i, name).split(".")[1]
            lvl = levels.setdefault((comp, pname), rng.uniform(P_ATM, P_TANK))
            pending[i] = lvl * (1.0 + 0.2 * rng.uniform(-1.0, 1.0))
            if i not in masses:
                x[i] = pending.pop(i)
    for i, name in enumerate(asm.state_names):
        comp, s = name.split(".")
        c = comps[comp]
        if isinstance(c, RelayValve) and s in ("x", "v"):
            x[i] = relay_piston_state(rng, c.params, s)
        if (s == "m" or s.startswith("m_")) and i not in masses:  # adiabatic cavity masses: T 250 .. 400 K
            cav = s[2:]
            pn = asm.state_index[f"{comp}.p_{cav}" if cav else f"{comp}.p"]
            V = _volume(c, cav, x[asm.state_index[f"{comp}.x"]] if f"{comp}.x" in asm.state_index else 0.0)
            x[i] = x[pn] * V / (287.05 * rng.uniform(250.0, 400.0))
    for i, value in pending.items():  # a mass that is the state (isentropic, isothermal swept): from its pressure
        set_pressure(asm, x, masses[i], value)
    u = asm.u0.copy()
    for i, name in enumerate(asm.input_names):
        if name.endswith("pedal"):
            u[i] = rng.choice([0.0, 1.0, rng.uniform(0.0, 1.0), rng.uniform(0.1, 0.2)])
        elif name.endswith("pressure"):
            u[i] *= rng.uniform(0.8, 1.1)
        elif name.endswith("opening"):
            u[i] = rng.uniform(0.0, 1.0)
    return x, u


def _volume(c, cav, pos):
    p = c.params
    if isinstance(c, RelayValve):
        sign = 1.0 if cav == "control" else -1.0
        return getattr(p, f"{cav}_volume") + sign * p.piston_area * pos
    if isinstance(c, FootValve):
        return getattr(p, f"{cav}_volume")
    if isinstance(c, BrakeChamber):
        return p.dead_volume + p.area * pos
    return p.volume


def _reference(asm, x, u):
    """The numpy kernels' rhs, with the foot valves' seat flows by their numpy
    ``_sections``/``_flows`` too (``g.opt.compiled_flows = False``), so that the
    scalar seat-flow body the compiled kernel shares with
    :func:`components._fast.foot_valve_flows` is checked against the numpy
    reference as well."""
    foot = [g for g in asm.groups if g.cls is FootValve]
    asm.compiled = False
    for g in foot:
        g.opt["compiled_flows"] = False
    try:
        return asm.evaluate(x, u)
    finally:
        for g in foot:
            g.opt["compiled_flows"] = True
        asm.compiled = True


@pytest.fixture(scope="module")
def valves():
    return _valve_network().assemble()


def test_groups_are_compiled(valves):
    """Every thermal model forms its own group of each valve, and every group
    (valves and the rest) has a compiled kernel: the whole network runs the
    compiled rhs."""
    kinds = {}
    for g in valves.groups:
        spec = g.cls.compiled(g)
        assert spec is not None, g.cls.__name__
        kinds.setdefault(spec[1], []).append(g.n)
    assert kinds[RELAY_VALVE] == [3, 3, 3] and kinds[FOOT_VALVE] == [2, 2, 2]
    assert valves._compiled_rhs() is not None


def test_compiled_valves_match_numpy_kernels(valves):
    """Compiled rhs == numpy kernels to 1e-12 relative at 40 random states
    (positions across the stops, the crack point and the lapped band,
    velocities inside and beyond the stick band, pedal 0..1, pressures
    +-20 %), and the states the draw meant to reach are reached."""
    asm = valves
    rng = np.random.default_rng(610)
    ix = [asm.state_index[n] for n in asm.state_names if n.startswith("rv_") and n.endswith(".x")]
    seen = set()
    for _ in range(40):
        x, u = _random_state(asm, rng)
        xs = x[ix]
        seen |= {"below" if v < 0 else "lap" if 2.5e-3 <= v <= 2.5e-3 + 2e-5 else "above" if v > 5.5e-3 else ""
                 for v in xs}
        ref = _reference(asm, x, u)
        d = asm.evaluate(x, u)
        assert np.all(np.isfinite(ref))
        bad = np.abs(d - ref) > 1e-12 * np.abs(ref) + 1e-300
        assert not bad.any(), [(asm.state_names[i], d[i], ref[i]) for i in np.flatnonzero(bad)]
    assert {"below", "lap", "above"} <= seen


def test_foot_valve_pedal_sweep_matches():
    """At fixed pressures, the foot valve's rates over the whole pedal travel
    (0..1 in 51 steps: exhausts open, crack, lap, graduated inlets, the
    mechanical push of the relay piston) agree to 1e-12 relative, and they
    really change along the sweep (the comparison is not of constants)."""
    asm = _valve_network(("isentropic",)).assemble()
    rng = np.random.default_rng(611)
    x, u = _random_state(asm, rng)
    ip = [asm.input_index[n] for n in asm.input_names if n.endswith("pedal")]
    jp = asm.state_index["fv_isentropic_0.m_primary"]  # isentropic: the cavity's mass is its state
    rates = []
    for pedal in np.linspace(0.0, 1.0, 51):
        u[ip] = pedal
        ref = _reference(asm, x, u)
        d = asm.evaluate(x, u)
        np.testing.assert_allclose(d, ref, rtol=1e-12, atol=1e-300)
        rates.append(ref[jp])
    assert rates[0] < 0.0 < rates[-1]  # exhausting when released, filling when fully applied


def test_compiled_valves_simulate_with_rosenbrock():
    """The compiled integrator runs a foot-valve / relay-valve network: a
    full application (pedal 0 -> 1 at 0.05 s) puts the tank pressure on the
    relay domes, and within 1 s on ``Rosenbrock23`` each relay delivery laps
    at the tank pressure minus at most its crack pressure (the piston's force
    balance A_p (P_c - P_d) = F_0 + k x_e + F_v0 + mu_c at the closing inlet;
    less with a pushing poppet), and the result equals the default (numpy
    kernels, CVODE) integration to the tolerances."""
    from netsim.signals import Schedule

    net = _valve_network(("isentropic",))
    inputs = {f"fv_isentropic_{k}.pedal": Schedule([(0.0, 0.0), (0.05, 1.0)]) for k in range(2)}
    a = net.simulate(1.0, output_step=0.1, inputs=inputs, method="Rosenbrock23")
    b = net.simulate(1.0, output_step=0.1, inputs=inputs)
    for k, crack in enumerate((27.58e3, 6e4, 27.58e3)):
        pa = a[f"ch_isentropic_{k}.p"][-1]
        assert P_TANK - crack - 5e3 < pa < P_TANK
        assert abs(pa - b[f"ch_isentropic_{k}.p"][-1]) < 2e-3 * P_TANK


def test_options_not_compiled_return_none():
    """Linearization branches and subclasses with other equations keep the
    numpy kernels (the trailer relay modulator, with a third cavity, is not
    a relay valve to the kernels: it has its own kind 12), subclasses redefining the dome, extra states, the seats or the foot
    valve's sections; a subclass that redefines nothing keeps the kernel."""
    from components.trailer_relay_modulator import TrailerRelayModulator

    class Dome(RelayValve):
        _dome = "delivery"

    class Seats(RelayValve):
        @classmethod
        def _compute_seats(cls, g, x):
            return super()._compute_seats(g, x)

    class Extra(RelayValve):
        def _extra_states(self):
            return ()

    class Sections(FootValve):
        @classmethod
        def _sections(cls, g, x, u):
            return super()._sections(g, x, u)

    class Tagged(RelayValve):
        """Only a docstring: the same equations."""

    for cls in (TrailerRelayModulator, Dome, Seats, Extra):
        assert not same_kernels(cls, RelayValve, _RELAY_NAMES)
    assert not same_kernels(Sections, FootValve, _FOOT_NAMES)
    net = netsim.Network("sub")
    net.add(Supply("tank", pressure=P_TANK))
    net.add(Atmosphere("atm"))
    for k, cls in enumerate((TrailerRelayModulator, Dome, Seats, Extra, Tagged)):
        rv = cls(f"rv{k}")
        net.add(rv)
        net.add(Supply(f"ctl{k}", pressure=3e5))
        net.add(Orifice(f"o{k}", area=1e-6))
        net.connect(f"ctl{k}.port", f"o{k}.a")
        net.connect(f"o{k}.b", f"rv{k}.control")
        net.connect("tank.port", f"rv{k}.supply")
        net.connect(f"rv{k}.exhaust", "atm.port")
        net.add(Orifice(f"l{k}", area=1e-6))
        net.connect(f"rv{k}.delivery", f"l{k}.a")
        net.connect(f"l{k}.b", "atm.port")
    fv = Sections("fv")
    net.add(fv)
    net.connect("tank.port", "fv.primary_supply")
    net.connect("tank.port", "fv.secondary_supply")
    net.connect("fv.exhaust", "atm.port")
    for k in ("primary", "secondary"):
        net.add(Orifice(f"f{k}", area=1e-6))
        net.connect(f"fv.{k}_delivery", f"f{k}.a")
        net.connect(f"f{k}.b", "atm.port")
    asm = net.assemble()
    specs = {g.cls: g.cls.compiled(g) for g in asm.groups if issubclass(g.cls, (RelayValve, FootValve))}
    assert specs[Tagged] is not None and specs[Tagged][1] == RELAY_VALVE
    assert specs[TrailerRelayModulator][1] == TRAILER_RELAY_MODULATOR  # its own kind, not the relay valve's
    assert all(specs[c] is None for c in (Dome, Seats, Extra, Sections))
    with pytest.warns(netsim.KernelWarning):  # the others stay compiled; these run their numpy kernels in it
        f = asm._compiled_rhs()
    assert f is not None and {n for names, _ in asm.python_kernels for n in names} == {'rv1', 'rv2', 'rv3', 'fv'}
    asm.compiled = False  # the python kernels' own equations, inside the compiled rhs
    ref = asm.evaluate(asm.x0, asm.u0)
    asm.compiled = True
    np.testing.assert_allclose(f(asm.x0, asm.u0), ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref)))
    # a linearization branch: the numpy kernels only
    (g,) = [g for g in asm.groups if g.cls is Tagged]
    g.branch = "apply"
    try:
        assert Tagged.compiled(g) is None
    finally:
        g.branch = None


def test_scalar_helpers_match_numpy_references():
    """The scalar bodies in components._fast equal the numpy helpers of
    components._piston: poppet_contact across no contact, the lapped band
    (0 <= k_c delta <= F_v0: force k_c delta, lift 0) and lifted
    (F = F_v0 + k_v y); cavity_temperature for the three thermal models,
    including the adiabatic clip to [1, 1e4] K and the isentropic 1 Pa floor
    (non-physical trial states)."""
    from components._fast import cavity_temperature_scalar, poppet_contact_scalar
    from components._piston import cavity_temperature, poppet_contact

    rng = np.random.default_rng(612)
    kc, fv, kv = 1e6, 20.0, 5e3
    delta = np.concatenate([rng.uniform(-1e-3, 0.0, 20), rng.uniform(0.0, fv / kc, 20), rng.uniform(fv / kc, 3e-3, 20),
                            [0.0, fv / kc]])
    F, y = poppet_contact(delta, kc, fv, kv)
    got = np.array([poppet_contact_scalar(d, kc, fv, kv) for d in delta])
    np.testing.assert_array_equal(got[:, 0], F)
    np.testing.assert_array_equal(got[:, 1], y)
    lapped = (delta >= 0.0) & (kc * delta <= fv)
    assert np.all(y[lapped] == 0.0) and np.allclose(F[lapped], kc * delta[lapped], rtol=1e-15)
    lifted = kc * delta > fv
    np.testing.assert_allclose(F[lifted], fv + kv * y[lifted], rtol=1e-12)
    p = np.concatenate([rng.uniform(5e4, 1.2e6, 30), [-5e3, 0.0, 0.5]])
    m = np.concatenate([rng.uniform(1e-6, 1e-3, 30), [1e-5, 1e-5, 1e-5]])
    m[:3] = [1e-12, 0.0, 1e3]  # T far above 1e4 K, m at the floor, T below 1 K
    V = rng.uniform(1e-5, 1e-3, p.size)
    for code, mode in enumerate(THERMALS):
        ref = cavity_temperature(mode, p, m, V, 101325.0, 293.15)
        got = np.array([cavity_temperature_scalar(float(code), p[k], m[k], V[k], 101325.0, 293.15)
                        for k in range(p.size)])
        np.testing.assert_array_equal(got, ref)
    Ta = cavity_temperature("adiabatic", p, m, V, 101325.0, 293.15)
    assert Ta[0] == 1e4 and Ta[1] == 1e4 and Ta[2] == 1.0
