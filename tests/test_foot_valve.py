"""FootValve: graduated delivery vs pedal travel, dual circuit, failure modes, no chatter.

Numbers from the defaults (FootValveParams): primary area A_1 = 1.9635e-3 m^2,
graduating spring k_g = 1.2e5 N/m, plunger stroke 20 mm, free travel 0.5 mm,
exhaust lift 2 mm, primary return spring 20 N + 5e3 N/m, poppet preload
F_v = 15 N. The primary laps on apply where

    k_g (u s_max - s_f - x_e) - F_r1 - k_r1 x_e - F_v = A_1 (P_1 - P_atm)

i.e. P_1 gauge = 1.2223 MPa * (u - 0.14375): delivery starts at 14.4 % travel,
rises 12.2 kPa per % travel and balances 1.047 MPa gauge at full travel, so a
951 kPa (849.7 kPa gauge) tank is reached at u = 0.839 and the inlet stays
wide open up to u = 1. On release the exhaust opens F_v / A_1 = 7.6 kPa higher.
The secondary (relay) piston delivers 2 psi = 13.8 kPa less than the primary.
With the primary empty the primary piston pushes the relay piston after its
2 mm gap: P_2 gauge = (F_1 - F_v - 1.3e5 N/m * 2 mm - 27.1 N) / A_2, 900 kPa
gauge at full travel.

The loads are 1 L isothermal reservoirs behind 30 mm^2 lines (rigid, so the
valve's own characteristic is seen); one test drives two Type 30 chambers.
"""

import numpy as np
import pytest

import netsim
from components import Atmosphere, BrakeChamber, Orifice, Reservoir, Supply
from components.foot_valve import FootValve
from netsim import InputError, ParameterError
from netsim.signals import Function, Schedule
from netsim.units import PSI

P_ATM = 101325.0
P_TANK = 951e3
SLOPE = 1.2e5 * 0.020 / 1.9635e-3     # 1.2223 MPa per unit travel
U_CRACK = (0.5e-3 + 2e-3 + 45.0 / 1.2e5) / 0.020   # 0.14375
DIFF2 = 2.0 * PSI                      # secondary differential
LAP = 15.0 / 1.9635e-3                 # 7.64 kPa primary lap band


def rig(p1=P_TANK, p2=P_TANK, load="tank", **kw):
    net = netsim.Network("fv")
    net.add(Supply("t1", pressure=p1))
    net.add(Supply("t2", pressure=p2))
    net.add(Atmosphere("atm"))
    net.add(FootValve("fv", **kw))
    net.connect("t1.port", "fv.primary_supply")
    net.connect("t2.port", "fv.secondary_supply")
    net.connect("fv.exhaust", "atm.port")
    for k in ("primary", "secondary"):
        net.add(Orifice(f"l_{k}", area=30e-6))
        if load == "tank":
            net.add(Reservoir(f"r_{k}", volume=1e-3, pressure=P_ATM, thermal="isothermal"))
        else:
            net.add(BrakeChamber.type30(f"r_{k}"))
        net.connect(f"fv.{k}_delivery", f"l_{k}.a")
        net.connect(f"l_{k}.b", f"r_{k}.port")
    return net


def cycle_pedal():
    """0 -> 1 over 5 s, hold 2 s, 1 -> 0 over 5 s."""
    return Function(lambda t: min(t / 5.0, 1.0) if t < 7.0 else max(1.0 - (t - 7.0) / 5.0, 0.0),
                    breakpoints=[5.0, 7.0])


# tight tolerances: the monotonicity checks below are at the 10 Pa level, and
# at the default rtol = 1e-6 the integration error near 951 kPa is ~100 Pa
TIGHT = dict(rtol=1e-8, atol=1e-8)


@pytest.fixture(scope="module")
def cycle():
    return rig().simulate(t_end=12.5, inputs={"fv.pedal": cycle_pedal()}, **TIGHT)


@pytest.fixture(scope="module")
def primary_failed():
    return rig(p1=P_ATM).simulate(t_end=12.5, inputs={"fv.pedal": cycle_pedal()}, **TIGHT)


def test_static_characteristic():
    fv = FootValve("fv")
    assert fv.balance_pressure(U_CRACK) == pytest.approx(0.0, abs=1e-6)
    assert fv.balance_pressure(1.0) == pytest.approx(SLOPE * (1 - U_CRACK), rel=1e-9)
    assert fv.balance_pressure(1.0) == pytest.approx(1.0466e6, rel=1e-4)
    assert fv.balance_pressure(0.5, "secondary") == pytest.approx(fv.balance_pressure(0.5) - DIFF2, rel=1e-9)
    assert fv.balance_pressure(1.0, "secondary_alone") == pytest.approx(900.4e3, rel=1e-3)
    u = np.linspace(0, 1, 21)
    assert np.all(np.diff([fv.balance_pressure(x) for x in u]) > 0)


def test_apply_ramp_is_graduated_and_monotone(cycle):
    """Slow pedal ramp: primary delivery never falls, follows the balance
    pressure 1.2223 MPa (u - 0.144) within 5 kPa (a little below it, 1.8 kPa
    at u = 0.2 growing to 3.6 kPa at u = 0.8: the inlet must stay open enough
    to feed the line, and the flow per lift falls as the delivery nears the
    tank), and the secondary trails it by 2 psi (13.8 kPa) within 1.5 kPa."""
    res = cycle
    up = res.time <= 5.0
    p1 = res["fv.p_primary"][up] - P_ATM
    p2 = res["fv.p_secondary"][up] - P_ATM
    # monotone up to the equalization of cavity and line (a few Pa)
    assert np.all(np.diff(p1) > -10.0) and np.all(np.diff(p2) > -10.0)
    assert np.all(np.diff(res["r_primary.p"][up]) > -1.0) and np.all(np.diff(res["r_secondary.p"][up]) > -1.0)
    u = res["fv.pedal"][up]
    grad = (u > 0.2) & (u < 0.8)
    bal = SLOPE * (u[grad] - U_CRACK)
    assert np.all(np.abs(p1[grad] - bal) < 5e3), np.abs(p1[grad] - bal).max()
    assert np.all(np.abs(p1[grad] - p2[grad] - DIFF2) < 1.5e3)
    assert np.all(res["fv.mode_primary"][up][grad] == 1.0)
    # nothing delivered before the crack travel
    assert np.all(np.abs(p1[u < U_CRACK - 0.01]) < 1.0)


def test_full_travel_delivers_supply(cycle):
    """At full travel the spring balance (1.047 MPa gauge) exceeds the tank
    (849.7 kPa gauge), both inlets stay open and both deliveries sit at the
    tank pressure (within 20 Pa)."""
    res = cycle
    full = (res.time > 5.5) & (res.time < 7.0)
    assert np.all(np.abs(res["fv.p_primary"][full] - P_TANK) < 20.0)
    assert np.all(np.abs(res["fv.p_secondary"][full] - P_TANK) < 20.0)
    assert np.all(res["fv.mode_primary"][full] == 1.0) and np.all(res["fv.mode_secondary"][full] == 1.0)
    # the tank pressure is reached at u = 0.839 (plus the line's lag)
    t_reach = res.crossing("fv.p_primary", P_TANK - 1e3)
    assert 0.82 < t_reach / 5.0 < 0.88


def test_release_ramp_follows_down_to_atmosphere(cycle):
    """Releasing: the primary exhaust opens F_v/A_1 = 7.6 kPa above the apply
    balance, so the delivery falls monotonically above it by 7.6 kPa plus the
    exhaust's proportional droop (the exhaust opens -F_1/(k_g + k_r1), i.e.
    64 kPa per mm, wider as the pressure and so the flow per area fall):
    measured 11.4 kPa at u = 0.7 to 19.8 kPa at u = 0.2. Both circuits end at
    atmosphere."""
    res = cycle
    down = res.time >= 7.0
    p1 = res["fv.p_primary"][down] - P_ATM
    assert np.all(np.diff(p1) < 10.0) and np.all(np.diff(res["fv.p_secondary"][down]) < 10.0)
    assert np.all(np.diff(res["r_primary.p"][down]) < 1.0) and np.all(np.diff(res["r_secondary.p"][down]) < 1.0)
    u = res["fv.pedal"][down]
    grad = (u > 0.2) & (u < 0.7)
    excess = p1[grad] - SLOPE * (u[grad] - U_CRACK)
    assert np.all((excess > LAP - 500.0) & (excess < 25e3)), (excess.min(), excess.max())
    assert np.all(res["fv.mode_primary"][down][grad] == -1.0)
    assert res.final("fv.p_primary") == pytest.approx(P_ATM, abs=10.0)
    assert res.final("fv.p_secondary") == pytest.approx(P_ATM, abs=10.0)
    assert res.final("r_primary.p") == pytest.approx(P_ATM, abs=10.0)


@pytest.mark.parametrize("u", [0.3, 0.5, 0.7])
def test_steady_states_lap_at_the_balance(u):
    """A held pedal: the deliveries settle on the inlet closing edge (P_1 = the
    balance pressure within 0.3 kPa, P_2 = P_1 - 2 psi within 0.3 kPa), lapped,
    with no flow."""
    res = rig().simulate(t_end=2.0, inputs={"fv.pedal": u})
    p1 = res.final("fv.p_primary") - P_ATM
    p2 = res.final("fv.p_secondary") - P_ATM
    assert p1 == pytest.approx(SLOPE * (u - U_CRACK), abs=300.0)
    assert p1 - p2 == pytest.approx(DIFF2, abs=300.0)
    assert res.final("fv.mode_primary") == 0.0 and res.final("fv.mode_secondary") == 0.0
    assert abs(res.final("fv.mdot_primary")) < 1e-7


def test_secondary_works_with_primary_at_atmosphere(primary_failed):
    """Primary tank empty (at atmosphere): the primary piston is pushed through
    its 2 mm gap onto the relay piston, which still delivers a graduated,
    monotone secondary pressure (the 'secondary_alone' balance within 3 kPa)
    and the full tank pressure at full travel. The primary stays at atmosphere."""
    res = primary_failed
    fv = FootValve("fv")
    up = res.time <= 5.0
    p2 = res["fv.p_secondary"][up]
    assert np.all(np.diff(p2) > -10.0) and np.all(np.diff(res["r_secondary.p"][up]) > -1.0)
    u = res["fv.pedal"][up]
    bal = np.array([fv.balance_pressure(x, "secondary_alone") for x in u])
    grad = (bal > 50e3) & (bal < 800e3)
    assert grad.sum() > 500
    assert np.all(np.abs(p2[grad] - P_ATM - bal[grad]) < 3e3)
    full = (res.time > 5.5) & (res.time < 7.0)
    assert np.all(np.abs(res["fv.p_secondary"][full] - P_TANK) < 20.0)
    assert np.all(res["fv.push_force"][full] > 0.0)
    assert np.all(np.abs(res["fv.p_primary"] - P_ATM) < 1.0)
    assert res.final("fv.p_secondary") == pytest.approx(P_ATM, abs=10.0)


def test_primary_works_with_secondary_at_atmosphere():
    """Secondary tank empty: the primary circuit is unaffected."""
    res = rig(p2=P_ATM).simulate(t_end=2.0, inputs={"fv.pedal": 0.5})
    assert res.final("fv.p_primary") - P_ATM == pytest.approx(SLOPE * (0.5 - U_CRACK), abs=300.0)
    assert abs(res.final("fv.p_secondary") - P_ATM) < 1.0


def test_long_hold_does_not_chatter():
    """Holding the pedal for 10 s costs almost no RHS calls: in the lap both
    seats are shut, the quasi-static pistons have no state."""
    short = rig().simulate(t_end=1.0, inputs={"fv.pedal": 0.5})
    long = rig().simulate(t_end=11.0, inputs={"fv.pedal": 0.5})
    assert long.stats["nfev"] - short.stats["nfev"] < 100
    late = long.time > 1.0
    assert np.ptp(long["fv.p_primary"][late]) < 1.0


def test_chambers_full_application():
    """A full, fast application into two Type 30 chambers (isentropic): the
    chambers reach 60 psi well within FMVSS 121's 0.45 s and the tank pressure
    at the end; a release empties them below 5 psi."""
    res = rig(load="chamber").simulate(t_end=2.0, inputs={"fv.pedal": Schedule([(0.0, 1.0), (1.0, 0.0)])})
    t60 = res.crossing("r_primary.p", P_ATM + 60 * PSI)
    assert 0.0 < t60 < 0.45
    assert res.at("r_secondary.p", 0.99) == pytest.approx(P_TANK, abs=100.0)
    assert res.final("r_primary.p") < P_ATM + 5 * PSI


def test_pedal_out_of_bounds():
    with pytest.raises(InputError, match="fv.pedal"):
        rig().simulate(t_end=0.1, inputs={"fv.pedal": 1.2})


@pytest.mark.parametrize("kw, words", [
    (dict(secondary_differential=1000.0), ["FootValve 'fv'", "secondary_differential", "too low"]),
    (dict(free_travel=19e-3), ["free_travel", "plunger_stroke"]),
    (dict(graduating_rate=100.0), ["graduating_rate", "full travel"]),
    (dict(primary_area=0.0), ["'primary_area'", "greater than 0"]),
    (dict(secondary_spring_rate=0.0), ["'secondary_spring_rate'"]),
    (dict(pedal=0.5), ["unknown parameter 'pedal'"]),
])
def test_parameter_errors(kw, words):
    with pytest.raises(ParameterError) as e:
        FootValve("fv", **kw)
    for w in words:
        assert w in str(e.value)
