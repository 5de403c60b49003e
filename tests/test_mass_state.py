"""Mass conservation by construction (issue 17, item 9).

An isentropic volume and an isothermal volume whose size changes (a brake
chamber, a piston cavity) carry their mass ``m`` [kg] as their state instead
of their pressure (:func:`netsim.gas.mass_is_state`); the pressure follows
from it, ``P = P0 (m / (V rho0))^gamma`` (rho0 = P0 / (R T0)) or
``P = m R T0 / V(x)``, and is an output variable. These tests hold the
consequences: closed networks keep their total mass to round-off, the
isentropic relations hold along a run, the results agree with a tight run of
the same network (the model is the old ``dP/dt`` formulation's in exact
arithmetic), and the pressure stays available (outputs, initial overrides).
"""

import math

import numpy as np
import pytest

import netsim
from components import Atmosphere, BrakeChamber, Line, Orifice, Reservoir
from netsim.gas import GAMMA, R_AIR, isentropic_pressure, isentropic_pressure_reference, mass_is_state, \
    mass_of_pressure, orifice_mass_flow, pressure_of_mass

RTOL = dict(rtol=1e-6)
TIGHT = dict(rtol=1e-10, atol=1e-12)


def drift(res, names):
    """Largest relative deviation of the summed masses ``names`` from their start."""
    m = sum(res[n] for n in names)
    return float(np.max(np.abs(m - m[0])) / m[0])


def two_tanks(thermal="isentropic"):
    net = netsim.Network("two_tanks")
    net.add(Reservoir("a", volume=0.02, pressure=9e5, thermal=thermal))
    net.add(Reservoir("b", volume=0.005, pressure=1.2e5, thermal=thermal))
    net.add(Orifice("o", area=2e-6))
    net.connect("a.port", "o.a")
    net.connect("o.b", "b.port")
    return net


def tank_line_chamber(thermal="isentropic"):
    net = netsim.Network("tank_line_chamber")
    net.add(Reservoir("tank", volume=0.02, pressure=9e5, thermal=thermal))
    net.add(Line("line", length=2.0, bore=0.01, thermal=thermal, pressure=1.2e5))
    net.add(BrakeChamber.type30("chamber", pressure=1.2e5, thermal=thermal))
    net.connect("tank.port", "line.a")
    net.connect("line.b", "chamber.port")
    return net


def test_mass_is_the_state_where_it_is_nonlinear_in_p():
    """The states of the two isentropic tanks, the isentropic line's nodes and
    chamber are masses; the isothermal tank keeps its pressure, the
    isothermal chamber carries its mass; the adiabatic ones carry both."""
    assert two_tanks().state_names == ("a.m", "b.m")
    assert two_tanks("isothermal").state_names == ("a.p", "b.p")
    names = tank_line_chamber().state_names
    assert names[:1] == ("tank.m",) and "chamber.m" in names and "chamber.p" not in names
    assert {n for n in names if n.startswith("line.")} >= {"line.m0", "line.m1"}
    assert not any(n.startswith("line.p") for n in names)
    iso = tank_line_chamber("isothermal").state_names
    assert "tank.p" in iso and "line.p0" in iso and "chamber.m" in iso and "chamber.p" not in iso
    assert (mass_is_state("isentropic", False), mass_is_state("isothermal", True),
            mass_is_state("isothermal", False), mass_is_state("adiabatic", True)) == (True, True, False, False)
    with pytest.raises(ValueError, match="thermal mode"):
        mass_is_state("polytropic", False)


@pytest.mark.parametrize("build, names", [
    (two_tanks, ["a.m", "b.m"]),
    (tank_line_chamber, ["tank.m", "line.mass", "chamber.m"]),
])
def test_closed_isentropic_network_conserves_mass_to_round_off(build, names):
    """A closed network of isentropic volumes keeps its total mass to
    round-off (relative drift below 1e-12 at rtol = 1e-6; with the pressure
    as the state it drifted by about 1e-7, the integration tolerance).

    Why: each volume's state is its mass, with ``dm_i/dt = sum_k s_ik F_k``,
    the sum of the mass flows F_k of the flow elements (orifice, the line's
    faces) at its ports (s_ik = +1 into, -1 out of volume i); every flow
    leaves one node and enters another, so ``sum_i s_ik = 0`` for each k and
    ``d/dt sum_i m_i = sum_k F_k sum_i s_ik = 0`` identically. The total mass
    is a linear invariant of the right-hand side, and every integrator step
    (a linear combination of right-hand-side evaluations and of past states)
    changes it only by rounding. The nonlinear relation ``P(m)`` enters the
    flows, not the balance."""
    res = build().simulate(0.5, output_step=0.005, **RTOL)
    assert res.final("chamber.p" if "chamber.m" in names else "b.p") > 1.5e5  # air really moved
    assert drift(res, names) < 1e-12


@pytest.mark.parametrize("build, names", [
    (lambda: tank_line_chamber("isothermal"), ["tank.m", "line.mass", "chamber.m"]),
])
def test_closed_isothermal_chamber_network_conserves_mass_to_round_off(build, names):
    """An isothermal chamber's mass p V(x) / (R T) is not linear in p; as the
    state (P = m R T / V(x)) it is kept to round-off like the tank's and the
    line's (linear in their pressures), for the reason in
    :func:`test_closed_isentropic_network_conserves_mass_to_round_off`."""
    res = build().simulate(0.5, output_step=0.005, **RTOL)
    assert res.final("chamber.x") > 0.01  # the piston stroked: V(x) changed
    assert drift(res, names) < 1e-12


def test_isentropic_blowdown_follows_the_isentrope_and_the_closed_form():
    """A single isentropic tank blowing down through a choked orifice.

    Along the run the outputs satisfy the isentropic relations to rounding:
    p / rho^gamma = p0 / rho0^gamma with rho = m / V (the state is m, p is
    computed from it), T = T0 (p/p0)^((gamma-1)/gamma) and T = p V / (m R).
    With choked flow mdot = -K p / sqrt(T) (K = Cd a sqrt(2/R) f_c) and
    r = m/m0, p = p0 r^gamma, T = T0 r^(gamma-1):
    dr/dt = -c r^((gamma+1)/2), c = K p0 / (m0 sqrt(T0)), so
    p/p0 = (1 + (gamma-1)/2 c t)^(-2 gamma/(gamma-1)) and, eliminating t,
    T = T0 (p/p0)^((gamma-1)/gamma) along the closed form as well."""
    V, p0, T0, area, cd = 5e-3, 951e3, 298.0, 20e-6, 0.8
    net = netsim.Network("blowdown")
    net.add(Reservoir("tank", volume=V, pressure=p0, temperature=T0, thermal="isentropic"))
    net.add(Orifice("hole", area=area, cd=cd))
    net.add(Atmosphere("atm"))
    net.connect("tank.port", "hole.a")
    net.connect("hole.b", "atm.port")
    assert net.state_names == ("tank.m",)
    res = net.simulate(2.5, output_step=1e-3, **TIGHT)
    p, T, m = res["tank.p"], res["tank.T"], res["tank.m"]
    rho0 = p0 / (R_AIR * T0)
    assert p[-1] < 0.3 * p0  # a real blowdown
    np.testing.assert_allclose(p / (m / V) ** GAMMA, p0 / rho0**GAMMA, rtol=1e-12)
    np.testing.assert_allclose(T, T0 * (p / p0) ** ((GAMMA - 1.0) / GAMMA), rtol=1e-12)
    np.testing.assert_allclose(T, p * V / (m * R_AIR), rtol=1e-12)
    # the closed form while choked (atmosphere below R_CRIT p)
    m0 = p0 * V / (R_AIR * T0)
    c = float(orifice_mass_flow(p0, T0, 101325.0, T0, cd * area)) / m0
    choked = p > 101325.0 / 0.5283
    assert choked.sum() > 300
    t = res.time[choked]
    p_cf = p0 * (1.0 + 0.5 * (GAMMA - 1.0) * c * t) ** (-2.0 * GAMMA / (GAMMA - 1.0))
    np.testing.assert_allclose(p[choked], p_cf, rtol=1e-8)
    np.testing.assert_allclose(T[choked], T0 * (p_cf / p0) ** ((GAMMA - 1.0) / GAMMA), rtol=1e-8)


@pytest.mark.parametrize("thermal", ["isentropic", "isothermal"])
def test_seed_rig_pressures_agree_with_a_tight_run(thermal):
    """The seed rig (supply -> modulator -> Type 30 chamber) with an
    isentropic or isothermal chamber, whose state is now its mass: the
    chamber pressure of a full apply and release at the default tolerance
    (rtol 1e-6) agrees with the same network at rtol 1e-10 to within the
    solver tolerance (the m-state model is the former p-state one in exact
    arithmetic, so this is what the former results were held to as well)."""
    from layouts import seed_rig
    from netsim.signals import Schedule

    inputs = {"mod.command": Schedule([(0.0, 1.0), (0.3, -1.0)])}
    a = seed_rig.build(thermal=thermal).simulate(0.6, output_step=1e-3, inputs=inputs)
    b = seed_rig.build(thermal=thermal).simulate(0.6, output_step=1e-3, inputs=inputs, **TIGHT)
    assert "chamber.m" in seed_rig.build(thermal=thermal).state_names
    assert a["chamber.p"].max() > 7.5e5 and a["chamber.p"][-1] < 3e5
    # (measured: 3.1 Pa isentropic, 0.9 Pa isothermal, as the adiabatic chamber's 1.2 Pa)
    assert np.max(np.abs(a["chamber.p"] - b["chamber.p"])) < 2e-5 * 951e3
    assert np.max(np.abs(a["chamber.m"] - b["chamber.m"])) / b["chamber.m"].max() < 2e-5


def test_pressure_of_mass_is_the_inverse_and_finite():
    """pressure_of_mass inverts mass_of_pressure (isentropic and isothermal),
    the compiled isentropic pressure equals the numpy reference, and no
    mass gives NaN: m > 0 gives p > 0, m = 0 gives 0 and a negative trial
    mass the odd extension -p(-m) (continuous, monotonic)."""
    V, p0, T0 = 1.3e-3, 2e5, 310.0
    p = np.array([1.0, 1e3, 101325.0, 5e5, 9.5e5, 1e8])
    for mode in ("isentropic", "isothermal"):
        m = mass_of_pressure(mode, p, V, p0, T0)
        np.testing.assert_allclose(pressure_of_mass(mode, m, V, p0, T0), p, rtol=1e-13)
    m = np.array([-1e-3, -1e-300, 0.0, 1e-300, 1e-12, 1e-3, 1.0, 1e3])
    pc, pr = isentropic_pressure(m, V, p0, T0), isentropic_pressure_reference(m, V, p0, T0)
    assert np.all(np.isfinite(pc)) and np.all(np.diff(pc) >= 0.0)
    np.testing.assert_allclose(pc, pr, rtol=1e-14, atol=0.0)
    assert np.all(pc[m > 0] >= 0.0) and np.all(pc[m >= 1e-12] > 0.0) and pc[2] == 0.0 and pc[0] == -isentropic_pressure(1e-3, V, p0, T0)
    with pytest.raises(ValueError, match="isentropic"):
        pressure_of_mass("adiabatic", 1e-3, V, p0, T0)


def test_initial_pressure_override_sets_the_mass():
    """``initial={"chamber.p": ...}`` (and a tank's, a line node's) still
    works where the pressure is no longer a state: it sets the mass that
    gives that pressure (at the chamber's stroke); giving both the pressure
    and the mass, or a non-physical pressure, is an error naming them."""
    net = tank_line_chamber()
    asm = net.assemble()
    x = asm.initial({"chamber.p": 3e5, "tank.p": 8e5, "line.p1": 2e5})
    _, out = asm.evaluate(x, asm.u0, want_outputs=True, derivatives=False)
    assert out["chamber.p"] == pytest.approx(3e5, rel=1e-12)
    assert out["tank.p"] == pytest.approx(8e5, rel=1e-12)
    assert out["line.p1"] == pytest.approx(2e5, rel=1e-12)
    res = net.simulate(0.01, initial={"chamber.p": 3e5})
    assert res["chamber.p"][0] == pytest.approx(3e5, rel=1e-12)
    iso = tank_line_chamber("isothermal")
    xi = iso.assemble().initial({"chamber.p": 4e5})
    c = iso["chamber"].params
    V = c.dead_volume + c.area * xi[iso.assemble().state_index["chamber.x"]]
    assert xi[iso.assemble().state_index["chamber.m"]] == pytest.approx(4e5 * V / (R_AIR * c.temperature), rel=1e-14)
    with pytest.raises(netsim.InputError, match="'chamber.p' or 'chamber.m'"):
        asm.initial({"chamber.p": 3e5, "chamber.m": 1e-3})
    with pytest.raises(netsim.InputError, match="chamber.p = -5 Pa is not a physical absolute pressure"):
        asm.initial({"chamber.p": -5.0})
    with pytest.raises(netsim.InputError, match="'chamber.q' is not a state"):
        asm.initial({"chamber.q": 1.0})


def test_linearization_output_is_the_pressure():
    """``linearize(..., outputs=["chamber.p"])`` works with the pressure as
    an output variable (isentropic seed rig with the averaged modulator):
    its DC gain matches two solved operating points, as with the p state."""
    import warnings

    from layouts import seed_rig

    net = seed_rig.build(modulator="averaged", thermal="isentropic")
    op = net.operating_point(inputs={"mod.duty": 0.6})
    assert op.converged and 7e5 < op["chamber.p"] < 9.51e5
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", netsim.LinearizationWarning)
        lin = net.linearize(["mod.duty"], ["chamber.p"], at=op)
    op2 = net.operating_point(inputs={"mod.duty": 0.606})
    import control as ct

    gain = float(ct.dcgain(lin))
    assert gain == pytest.approx((op2["chamber.p"] - op["chamber.p"]) / 0.006, rel=0.02)
    assert math.isfinite(gain) and gain > 0.0
