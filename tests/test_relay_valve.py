"""RelayValve: crack, apply/lap/release, hysteresis band, no chatter, errors.

Numbers derived from the defaults (RelayValveParams): A_p = 3.848e-3 m^2,
P_crack = 4 psi = 27.58 kPa, poppet preload F_v0 = 20 N, Coulomb friction
mu_c = 8 N, return spring k = 1e4 N/m over the exhaust gap x_e = 2.5 mm, so the
return spring preload is F_0 = A_p P_crack - k x_e - F_v0 - mu_c = 53.1 N.
Piston force balance (quasi-static, small lifts) with dP = P_control - P_delivery:

- inlet opens (piston moving down, friction up):      dP = P_crack                      = 27.58 kPa
- inlet recloses (piston moving up, friction down):   dP = P_crack - 2 mu_c / A_p      = 23.42 kPa
- exhaust recloses (moving down):                     dP = P_crack - F_v0 / A_p        = 22.39 kPa
- exhaust opens (moving up):                          dP = P_crack - (F_v0 + 2 mu_c)/A_p = 18.23 kPa

so the valve is lapped (both seats shut) for 18.23 <= dP <= 27.58 kPa and the
hysteresis band between a slow apply and a slow release is (F_v0 + 2 mu_c)/A_p
= 9.36 kPa.
"""

import numpy as np
import pytest

import netsim
from components import Atmosphere, BrakeChamber, Orifice, Reservoir, Supply
from components.relay_valve import RelayValve
from netsim import ParameterError
from netsim.signals import Function, Schedule
from netsim.units import PSI

P_ATM = 101325.0
P_TANK = 951e3
A_P = 3.848e-3
CRACK = 4.0 * PSI
OPEN_IN = CRACK                                   # 27.58 kPa
CLOSE_IN = CRACK - 2 * 8.0 / A_P                  # 23.42 kPa
CLOSE_EX = CRACK - 20.0 / A_P                     # 22.39 kPa
OPEN_EX = CRACK - (20.0 + 2 * 8.0) / A_P          # 18.23 kPa
BAND = (20.0 + 2 * 8.0) / A_P                     # 9.36 kPa


# The rig tests check the valve's force-balance statics and hysteresis bands, whose measured following
# lags (within 0.5-0.7 kPa of the closed forms) were taken with the seed's isentropic cavities and
# chamber; the adiabatic default (issue 12) cools the exhausting gas and moves those lags by up to 4 kPa,
# so the rig keeps the law it was measured with. The layouts' runs use the default.
THERMAL = "isentropic"


def rig(load="chamber", relays=None, **kw):
    """Tank -> relay supply; a control supply (pressure input ``ctl.pressure``)
    -> 10 mm^2 pilot orifice -> dome; delivery -> 80 mm^2 line -> Type 30
    chamber (or an isothermal reservoir of ``load`` m^3)."""
    net = netsim.Network("relay")
    net.add(Supply("tank", pressure=P_TANK))
    net.add(Atmosphere("atm"))
    relays = relays or [RelayValve("rv", **{"thermal": THERMAL, **kw})]
    for r in relays:
        n = r.name
        net.add(Supply(f"ctl_{n}", pressure=P_ATM))
        net.add(Orifice(f"pilot_{n}", area=10e-6))
        net.add(r)
        net.add(Orifice(f"line_{n}", area=80e-6))
        if load == "chamber":
            net.add(BrakeChamber.type30(f"ch_{n}", thermal=THERMAL))
        else:
            net.add(Reservoir(f"ch_{n}", volume=load, pressure=P_ATM, thermal="isothermal"))
        net.connect(f"ctl_{n}.port", f"pilot_{n}.a")
        net.connect(f"pilot_{n}.b", f"{n}.control")
        net.connect("tank.port", f"{n}.supply")
        net.connect(f"{n}.exhaust", "atm.port")
        net.connect(f"{n}.delivery", f"line_{n}.a")
        net.connect(f"line_{n}.b", f"ch_{n}.port")
    return net


def ramp_profile(t_up=(0.1, 2.1), t_down=(3.1, 5.1), p_top=P_ATM + 700e3):
    a0, a1 = t_up
    b0, b1 = t_down
    rise = p_top - P_ATM

    def f(t):
        return P_ATM + rise * min(max(t - a0, 0.0) / (a1 - a0), 1.0) - rise * min(max(t - b0, 0.0) / (b1 - b0), 1.0)

    return Function(f, breakpoints=[a0, a1, b0, b1])


@pytest.fixture(scope="module")
def cycle():
    """Slow cycle: control ramps 101 -> 801 kPa in 2 s, holds 1 s, ramps back in 2 s."""
    return rig().simulate(t_end=5.5, inputs={"ctl_rv.pressure": ramp_profile()})


def test_defaults_give_the_documented_forces():
    rv = RelayValve("rv")
    q = rv.params
    assert q.crack_pressure == pytest.approx(27.58e3, rel=1e-3)
    assert q.piston_area * q.crack_pressure - q.spring_rate * q.exhaust_lift - q.valve_preload - q.coulomb \
        == pytest.approx(53.1, abs=0.05)
    assert BAND == pytest.approx(9.36e3, rel=1e-3)


def test_crack_pressure():
    """Below the crack pressure the piston cannot close the exhaust and lift the
    poppet: a 20 kPa control (77 N < F_0 + k x_e + F_v0 + mu_c = 106 N) leaves the
    delivery at atmosphere. At 40 kPa the valve delivers P_c - dP with dP in the
    apply band [23.42, 27.58] kPa, i.e. 12.4 .. 16.6 kPa gauge."""
    for gauge, lo, hi in ((20e3, -1.0, 1.0), (40e3, 40e3 - OPEN_IN - 500, 40e3 - CLOSE_IN + 500)):
        res = rig(load=1.5e-3).simulate(t_end=1.0, inputs={"ctl_rv.pressure": P_ATM + gauge})
        pd = res.final("rv.p_delivery") - P_ATM
        assert lo <= pd <= hi, (gauge, pd)
        assert res.final("rv.mode") == (0.0 if gauge > 30e3 else -1.0)


def test_apply_follows_control_less_crack(cycle):
    """Slow apply into a chamber: the piston regulates on its opening edge, the
    delivery trails the control by the crack pressure (27.58 kPa) within 0.5 kPa,
    with the inlet open (mode +1)."""
    res = cycle
    mid = (res.time > 0.5) & (res.time < 2.0)
    dp = res["rv.p_control"][mid] - res["rv.p_delivery"][mid]
    assert np.all(np.abs(dp - OPEN_IN) < 500.0), (dp.min(), dp.max())
    assert np.all(res["rv.mode"][mid] == 1.0)
    assert np.all(np.diff(res["rv.p_delivery"][mid]) > 0)


def test_laps_and_holds(cycle):
    """With the control held at 801 kPa the delivery balances it less a
    differential inside the lap band [18.23, 27.58] kPa: both seats shut
    (mode 0), no flow, delivery and piston flat."""
    res = cycle
    hold = (res.time > 2.4) & (res.time < 3.05)
    dp = res["rv.p_control"][hold] - res["rv.p_delivery"][hold]
    assert np.all((dp > OPEN_EX) & (dp < OPEN_IN))
    assert np.all(res["rv.mode"][hold] == 0.0)
    assert np.all(res["rv.mdot_supply"][hold] == 0.0) and np.all(res["rv.mdot_exhaust"][hold] == 0.0)
    assert np.ptp(res["rv.p_delivery"][hold]) < 1.0
    assert np.ptp(res["rv.x"][hold]) < 1e-9


def test_release_follows_control_and_hysteresis_band(cycle):
    """Slow release: the exhaust opens at dP = 18.23 kPa (moving up, friction
    down), the delivery follows the falling control 18.2 kPa below it (within
    0.5 kPa; slightly less because the open exhaust means x < x_e, softer spring),
    and ends at atmosphere. At equal control pressure the release branch lies
    above the apply branch by the hysteresis band (F_v0 + 2 mu_c)/A_p = 9.36 kPa
    (measured 9.7 kPa)."""
    res = cycle
    mid = (res.time > 3.5) & (res.time < 4.8)
    dp = res["rv.p_control"][mid] - res["rv.p_delivery"][mid]
    assert np.all(np.abs(dp - OPEN_EX) < 500.0), (dp.min(), dp.max())
    assert np.all(res["rv.mode"][mid] == -1.0)
    assert res.final("rv.p_delivery") == pytest.approx(P_ATM, abs=50.0)
    assert res.final("ch_rv.p") == pytest.approx(P_ATM, abs=200.0)
    # hysteresis: delivery at the same control pressure on both branches
    pc, pd = res["rv.p_control"], res["rv.p_delivery"]
    up, down = (res.time > 0.3) & (res.time < 2.1), (res.time > 3.1) & (res.time < 5.0)
    levels = np.linspace(300e3, 700e3, 5)
    pd_up = np.interp(levels, pc[up], pd[up])
    pd_down = np.interp(levels, pc[down][::-1], pd[down][::-1])
    band = pd_down - pd_up
    assert np.all(np.abs(band - BAND) < 700.0), band
    assert band.min() > 8e3  # clearly visible


def test_step_apply_and_release():
    """Fast control step to 701 kPa and back: the delivery follows on apply
    (inlet wide open, reaches P_c - P_crack, then laps) and on release
    (exhaust opens, back to atmosphere). Measured: the chamber reaches 90 % of
    its final pressure within 0.1 s and falls below 5 psi 0.1 s after release."""
    top = P_ATM + 600e3
    res = rig().simulate(t_end=1.0, inputs={"ctl_rv.pressure": Schedule([(0.0, top), (0.5, P_ATM)])})
    pc, pd = res.at("rv.p_control", 0.49), res.at("rv.p_delivery", 0.49)
    assert OPEN_EX < pc - pd < OPEN_IN
    assert res.at("rv.mode", 0.49) == 0.0
    modes = res["rv.mode"]
    assert modes[(res.time > 0.0) & (res.time < 0.01)].max() == 1.0
    assert modes[(res.time > 0.5) & (res.time < 0.55)].min() == -1.0
    p_final = res.at("ch_rv.p", 0.49)
    t90 = res.crossing("ch_rv.p", P_ATM + 0.9 * (p_final - P_ATM))
    assert 0.0 < t90 < 0.1
    after = res.time >= 0.5
    t5 = res.time[after][np.argmax(res["ch_rv.p"][after] <= P_ATM + 5 * PSI)] - 0.5
    assert 0.0 < t5 < 0.1
    assert res.final("ch_rv.p") == pytest.approx(P_ATM, abs=100.0)


def test_delivery_reaches_supply_when_control_exceeds_it():
    """Control above supply + crack: the inlet stays open and the delivery ends
    at the tank pressure exactly (laminar branch at equal pressures: finite, no
    NaN), mode +1."""
    res = rig(load=1.5e-3).simulate(t_end=1.0, inputs={"ctl_rv.pressure": P_TANK + 100e3})
    assert res.final("rv.p_delivery") == pytest.approx(P_TANK, abs=20.0)
    assert res.final("rv.mode") == 1.0
    for name in res.names:
        assert np.all(np.isfinite(res[name])), name


def test_rest_is_an_equilibrium():
    """Everything at atmosphere: the piston sits on its top stop (penetration
    F_0 / (k_stop + k) = 5.3 um), nothing moves, no flow, few RHS calls."""
    res = rig(load=1.5e-3).simulate(t_end=2.0)
    assert np.ptp(res["rv.x"]) < 1e-12
    assert res.final("rv.x") == pytest.approx(-53.1 / (1e7 + 1e4), rel=1e-3)
    assert np.all(res["rv.mdot_supply"] == 0.0)
    assert res.stats["nfev"] < 200


def test_long_hold_does_not_chatter():
    """A 10 s hold costs (almost) no right-hand-side calls: the lapped piston
    sticks (Karnopp) and the seats are shut, so the ODE is at rest."""
    prof = Schedule([(0.0, P_ATM + 500e3)])
    short = rig().simulate(t_end=0.5, inputs={"ctl_rv.pressure": prof})
    long = rig().simulate(t_end=10.5, inputs={"ctl_rv.pressure": prof})
    assert long.stats["nfev"] - short.stats["nfev"] < 300
    late = long.time > 0.5
    assert np.all(long["rv.mode"][late] == 0.0)
    assert np.ptp(long["rv.p_delivery"][late]) < 1.0


def test_two_valves_share_one_kernel():
    """Two relay valves of different crack pressure (4 and 8 psi) form one
    kernel group (vectorized) and each laps in its own band."""
    r1, r2 = RelayValve("a"), RelayValve("b", crack_pressure=8.0 * PSI)
    net = rig(load=1.5e-3, relays=[r1, r2])
    groups = [g for g in net.assemble().groups if g.cls is RelayValve]
    assert len(groups) == 1 and groups[0].n == 2
    step = P_ATM + 500e3
    res = net.simulate(t_end=0.6, inputs={"ctl_a.pressure": step, "ctl_b.pressure": step})
    for name, crack in (("a", CRACK), ("b", 8.0 * PSI)):
        dp = res.final(f"{name}.p_control") - res.final(f"{name}.p_delivery")
        assert crack - BAND < dp < crack, (name, dp)


@pytest.mark.parametrize("thermal", ["isothermal", "adiabatic"])
def test_thermal_options(thermal):
    """The other thermal models run and lap the same way (adiabatic adds mass
    states; the isothermal cavities, swept by the piston, carry their masses
    instead of their pressures, which are then outputs)."""
    net = rig(load=1.5e-3, thermal=thermal)
    res = net.simulate(t_end=0.5, inputs={"ctl_rv.pressure": P_ATM + 500e3})
    assert "rv.m_delivery" in net.state_names
    assert ("rv.p_delivery" in net.state_names) == (thermal == "adiabatic")
    dp = res.final("rv.p_control") - res.final("rv.p_delivery")
    assert OPEN_EX < dp < OPEN_IN


@pytest.mark.parametrize("kw, words", [
    (dict(crack_pressure=1000.0), ["RelayValve 'rv'", "crack_pressure", "too low"]),
    (dict(piston_area=-1e-3), ["'piston_area'", "greater than 0"]),
    (dict(delivery_volume=10e-6), ["delivery_volume", "sweeps"]),
    (dict(coulomb=-1.0), ["'coulomb'"]),
    (dict(thermal="polytropic"), ["'thermal'"]),
    (dict(crack=4.0), ["unknown parameter 'crack'"]),
])
def test_parameter_errors(kw, words):
    with pytest.raises(ParameterError) as e:
        RelayValve("rv", **kw)
    for w in words:
        assert w in str(e.value)
