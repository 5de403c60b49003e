"""System-level physics checks: whole simulated networks against closed forms.

Each test builds a network through the public API, integrates it and compares
with a solution derived in its docstring (notation of physics.md: R, gamma, the
choked flow function f_c = f(0) = 0.4842, r_c = 0.5283). The reference values
are computed here from the formulas, never from netsim's own gas functions.
"""

import math

import numpy as np
import pytest

import netsim
from components import Atmosphere, BrakeChamber, Modulator, Orifice, Reservoir, Supply
from layouts import seed_rig

G = 1.4
R = 287.05
RC = (2.0 / (G + 1.0)) ** (G / (G - 1.0))
FC = math.sqrt(G / 2.0 * (2.0 / (G + 1.0)) ** ((G + 1.0) / (G - 1.0)))
P_ATM = 101325.0
TIGHT = dict(rtol=1e-10, atol=1e-10)


def f_sub(r):
    """Subsonic flow function of physics.md sec. 1."""
    return math.sqrt(G / (G - 1.0) * (r ** (2.0 / G) - r ** ((G + 1.0) / G)))


def f_hand(r):
    return FC if r < RC else f_sub(r)


def relerr(a, b):
    return float(np.max(np.abs(np.asarray(a) / np.asarray(b) - 1.0)))


# ----------------------------------------------------------------- blowdown
V_B, A_B, CD_B, P0_B, T0_B = 5e-3, 20e-6, 0.8, 951e3, 298.0


def blowdown(thermal, t_end=2.5, **kw):
    net = netsim.Network(f"blowdown_{thermal}")
    net.add(Reservoir("tank", volume=V_B, pressure=P0_B, temperature=T0_B, thermal=thermal))
    net.add(Orifice("hole", area=A_B, cd=CD_B))
    net.add(Atmosphere("atm"))
    net.connect("tank.port", "hole.a")
    net.connect("hole.b", "atm.port")
    return net.simulate(t_end=t_end, output_step=1e-3, **{**TIGHT, **kw})


@pytest.fixture(scope="module")
def blowdowns():
    return {th: blowdown(th) for th in ("adiabatic", "isentropic", "isothermal")}


def test_adiabatic_choked_blowdown(blowdowns):
    """Rigid tank V, choked orifice Cd a to atmosphere, adiabatic (outflow only).

    Outflow mdot = Cd a P sqrt(2/(R T)) f_c. Energy balance (physics.md sec. 4)
    with dV = 0 and no inflow: dP/dt = -(gamma R T / V) mdot, dm/dt = -mdot.
    Then d ln P = gamma d ln m, so P/m^gamma is constant; with T = PV/(mR),
    T = T0 (P/P0)^((gamma-1)/gamma). Substituting T:

        dP/dt = -(gamma Cd a f_c sqrt(2 R T)/V) P = -K P (P/P0)^n,
        K = gamma Cd a f_c sqrt(2 R T0)/V,  n = (gamma-1)/(2 gamma).

    With u = P/P0: d(u^-n)/dt = n K, so

        P(t) = P0 (1 + n K t)^(-1/n) = P0 (1 + (gamma-1)/(2 gamma) K t)^(-2 gamma/(gamma-1)),

    valid while the orifice is choked, P > P_atm / r_c (up to t_c below).
    """
    res = blowdowns["adiabatic"]
    K = G * CD_B * A_B * FC * math.sqrt(2 * R * T0_B) / V_B
    n = (G - 1) / (2 * G)
    t_c = ((P_ATM / RC / P0_B) ** (-n) - 1.0) / (n * K)
    assert 1.5 < t_c < res.time[-1]  # the run does leave the choked range
    t = res.time
    p_cf = P0_B * (1.0 + n * K * t) ** (-1.0 / n)
    ok = t <= t_c
    assert np.all(res["tank.p"][ok] > P_ATM / RC)
    err_p = relerr(res["tank.p"][ok], p_cf[ok])
    err_T = relerr(res["tank.T"][ok], T0_B * (res["tank.p"][ok] / P0_B) ** ((G - 1) / G))
    assert err_p < 1e-5, err_p
    assert err_T < 1e-5, err_T
    # the orifice flow is the choked flow at the simulated state
    mdot_cf = CD_B * A_B * res["tank.p"] * np.sqrt(2 / (R * res["tank.T"])) * FC
    assert relerr(res["hole.mdot"][ok], mdot_cf[ok]) < 1e-9
    # past t_c the flow is subsonic, below the choked value: pressure lags the closed form
    assert np.all(res["tank.p"][t > t_c + 0.05] > p_cf[t > t_c + 0.05])


def test_isentropic_blowdown_equals_adiabatic(blowdowns):
    """For pure outflow the isentropic model T = T0 (P/P0)^((gamma-1)/gamma) with
    dP/dt = -(gamma R T / V) mdot is exactly the adiabatic model (derivation of
    the previous test, where T followed the same law), so both runs, and the
    closed form, must agree to integrator precision."""
    ad, ise = blowdowns["adiabatic"], blowdowns["isentropic"]
    K = G * CD_B * A_B * FC * math.sqrt(2 * R * T0_B) / V_B
    n = (G - 1) / (2 * G)
    t = ise.time
    ok = ise["tank.p"] > P_ATM / RC
    p_cf = P0_B * (1.0 + n * K * t) ** (-1.0 / n)
    assert relerr(ise["tank.p"][ok], p_cf[ok]) < 1e-5
    # whole run, including the subsonic part
    assert relerr(ise["tank.p"], ad["tank.p"]) < 1e-8
    assert relerr(ise["tank.T"], ad["tank.T"]) < 1e-8
    assert relerr(ise["tank.m"], ad["tank.m"]) < 1e-8
    assert relerr(ise["hole.mdot"][:-1], ad["hole.mdot"][:-1]) < 1e-7


def test_isothermal_choked_blowdown(blowdowns):
    """Isothermal tank: dP/dt = -(R T / V) mdot = -(Cd a f_c sqrt(2 R T)/V) P,
    a linear ODE, so P(t) = P0 exp(-t/tau), tau = V / (Cd a f_c sqrt(2 R T)),
    valid while choked: t < tau ln(P0 r_c / P_atm)."""
    res = blowdowns["isothermal"]
    tau = V_B / (CD_B * A_B * FC * math.sqrt(2 * R * T0_B))
    t_c = tau * math.log(P0_B * RC / P_ATM)
    assert t_c < res.time[-1]
    ok = res.time <= t_c
    err = relerr(res["tank.p"][ok], P0_B * np.exp(-res.time[ok] / tau))
    assert err < 1e-5, err
    np.testing.assert_array_equal(res["tank.T"], T0_B)


# ----------------------------------------------------------------- charging
V_C, A_C, CD_C, PS, TS, P0_C, T0_C = 5e-3, 10e-6, 0.8, 951e3, 298.0, 101325.0, 293.15


@pytest.mark.parametrize("thermal", ["adiabatic", "isothermal", "isentropic"])
def test_choked_charging(thermal):
    """Rigid volume V filled from a Supply (Ps, Ts) through a choked orifice.

    While P < r_c Ps the flow is the constant mdot = Cd a Ps sqrt(2/(R Ts)) f_c,
    so m(t) = m0 + mdot t in every thermal model, and:

    - adiabatic: dP/dt = (gamma-1) cp Ts mdot / V = gamma R Ts mdot / V, so
      P = P0 + gamma R Ts mdot t / V and T = P V / (m R);
    - isothermal: dP/dt = R T0 mdot / V, so P = P0 + R T0 mdot t / V;
    - isentropic (the seed's): dP/dt = gamma R T mdot / V with
      T = T0 (P/P0)^((gamma-1)/gamma); then d(P^(1/gamma))/dt =
      R T0 mdot / (V P0^((gamma-1)/gamma)), so
      P = (P0^(1/gamma) + R T0 mdot t / (V P0^((gamma-1)/gamma)))^gamma.
    """
    net = netsim.Network(f"charge_{thermal}")
    net.add(Supply("sup", pressure=PS, temperature=TS))
    net.add(Orifice("hole", area=A_C, cd=CD_C))
    net.add(Reservoir("tank", volume=V_C, pressure=P0_C, temperature=T0_C, thermal=thermal))
    net.connect("sup.port", "hole.a")
    net.connect("hole.b", "tank.port")
    res = net.simulate(t_end=1.5, output_step=1e-3, **TIGHT)
    t = res.time
    mdot = CD_C * A_C * PS * math.sqrt(2 / (R * TS)) * FC
    m0 = P0_C * V_C / (R * T0_C)
    if thermal == "adiabatic":
        p_cf = P0_C + G * R * TS * mdot * t / V_C
    elif thermal == "isothermal":
        p_cf = P0_C + R * T0_C * mdot * t / V_C
    else:
        k = (G - 1) / G
        p_cf = (P0_C ** (1 / G) + R * T0_C * mdot * t / (V_C * P0_C**k)) ** G
    ok = res["tank.p"] < RC * PS
    assert ok.sum() > 500 and not ok[-1]  # most of the run is choked, the end is not
    ok &= p_cf < RC * PS
    assert relerr(res["hole.mdot"][ok], mdot) < 1e-12
    assert relerr(res["tank.p"][ok], p_cf[ok]) < 1e-7
    assert relerr(res["tank.m"][ok], m0 + mdot * t[ok]) < 1e-7
    assert relerr(res["sup.mdot"][ok], mdot) < 1e-12
    if thermal == "adiabatic":
        T_cf = p_cf * V_C / ((m0 + mdot * t) * R)
        assert relerr(res["tank.T"][ok], T_cf[ok]) < 1e-7


# -------------------------------------------------- closed-network invariants
VOLS = (2e-3, 7e-3, 15e-3)
PRES = (900e3, 400e3, 150e3)


def three_tanks(thermal, temps, t_end=2.0):
    net = netsim.Network(f"closed_{thermal}")
    for i in range(3):
        net.add(Reservoir(f"t{i}", volume=VOLS[i], pressure=PRES[i], temperature=temps[i], thermal=thermal))
    net.add(Orifice("o01", area=3e-6))
    net.add(Orifice("o12", area=5e-6, cd=0.7))
    net.add(Orifice("o20", area=1e-6, cd=0.6))
    net.connect("t0.port", "o01.a"); net.connect("o01.b", "t1.port")
    net.connect("t1.port", "o12.a"); net.connect("o12.b", "t2.port")
    net.connect("t2.port", "o20.a"); net.connect("o20.b", "t0.port")
    return net.simulate(t_end=t_end, output_step=1e-3, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("thermal, temps", [
    ("adiabatic", (330.0, 290.0, 260.0)),
    ("isothermal", (293.15, 293.15, 293.15)),
])
def test_closed_network_conserves_pv_and_mass(thermal, temps):
    """Closed rigid network of three tanks joined by orifices.

    Adiabatic: V dP_i/dt = (gamma-1) H_i, H_i the net enthalpy inflow; each
    orifice carries cp T_upstream mdot out of one node and into the other, so
    sum H_i = 0 and d/dt sum(P_i V_i) = 0 (internal energy P V/(gamma-1) is
    conserved). Isothermal at one common T: V dP_i/dt = R T mdot_i and
    sum mdot_i = 0, so sum(P_i V_i) = R T sum(m_i) is conserved. Mass
    dm_i/dt = mdot_i sums to zero in both.
    """
    res = three_tanks(thermal, temps)
    pv = sum(res[f"t{i}.p"] * VOLS[i] for i in range(3))
    m = sum(res[f"t{i}.m"] for i in range(3))
    err_pv, err_m = relerr(pv, pv[0]), relerr(m, m[0])
    assert err_pv < 1e-7, err_pv
    assert err_m < 1e-7, err_m
    # and something did happen: pressures moved by a large fraction
    assert res.final("t0.p") < 0.6 * PRES[0] and res.final("t2.p") > 1.3 * PRES[2]
    if thermal == "adiabatic":
        # m is a state: its sum is conserved at integrator round-off
        assert err_m < 1e-12


def test_isentropic_network_does_not_conserve_pv():
    """The seed's isentropic model sets T_i = T0_i (P_i/P0_i)^((gamma-1)/gamma)
    regardless of what flows in, i.e. it assumes each tank's gas keeps its own
    entropy; the enthalpy carried between tanks is not accounted for, so
    sum(P V) drifts (physics.md sec. 4). Mass is still conserved: with
    P/T ~ P^(1/gamma), dm/dt = V/(gamma R T) dP/dt = mdot."""
    res = three_tanks("isentropic", (330.0, 290.0, 260.0))
    pv = sum(res[f"t{i}.p"] * VOLS[i] for i in range(3))
    m = sum(res[f"t{i}.m"] for i in range(3))
    assert relerr(pv, pv[0]) > 1e-3
    assert relerr(m, m[0]) < 1e-7


@pytest.mark.parametrize("T1, T2", [(293.15, 293.15), (340.0, 260.0)])
def test_two_isothermal_tanks_equilibrium(T1, T2):
    """Two isothermal tanks joined by an orifice end at a common pressure with
    the total mass m1 + m2 = p1 V1/(R T1) + p2 V2/(R T2) conserved:

        p_f = (p1 V1/T1 + p2 V2/T2) / (V1/T1 + V2/T2),

    which for T1 = T2 is (p1 V1 + p2 V2)/(V1 + V2). Near equilibrium the
    laminar branch makes the approach exponential (rate ~ 50 /s here)."""
    V1, V2, p1, p2 = 3e-3, 9e-3, 800e3, 120e3
    net = netsim.Network("two_tanks")
    net.add(Reservoir("a", volume=V1, pressure=p1, temperature=T1, thermal="isothermal"))
    net.add(Reservoir("b", volume=V2, pressure=p2, temperature=T2, thermal="isothermal"))
    net.add(Orifice("o", area=10e-6))
    net.connect("a.port", "o.a"); net.connect("o.b", "b.port")
    res = net.simulate(t_end=3.0, output_step=1e-3, rtol=1e-9, atol=1e-9)
    p_f = (p1 * V1 / T1 + p2 * V2 / T2) / (V1 / T1 + V2 / T2)
    if T1 == T2:
        assert p_f == pytest.approx((p1 * V1 + p2 * V2) / (V1 + V2), rel=1e-15)
    assert abs(res.final("a.p") / p_f - 1) < 1e-8
    assert abs(res.final("b.p") / p_f - 1) < 1e-8


# ------------------------------------------------------------------- Jobson
def jobson_hand(r, ci):
    """Cc(r) of physics.md sec. 2, written out independently of netsim.gas."""
    fd = 1 / ci - 1 / (2 * ci**2)
    phic2 = G * (2 / (G + 1)) ** ((G + 1) / (G - 1))
    if r > RC:
        phi2 = 2 * G / (G - 1) * (r ** (2 / G) - r ** ((G + 1) / G))
        return (1 - math.sqrt(1 - 4 * fd * r ** (2 / G) * (1 - r) / phi2)) / (2 * fd * r ** (1 / G))
    b = (RC - r) * RC ** (1 / G) / phic2
    return (1 + b - math.sqrt((1 + b) ** 2 - 4 * fd * RC ** (2 / G) * (1 - r) / phic2)) / (2 * fd * RC ** (1 / G))


@pytest.mark.parametrize("p0, ci, cv", [
    (951e3, 0.611, 1.0),    # r = 0.107, choked
    (951e3, 0.611, 0.982),
    (300e3, 0.65, 0.982),   # r = 0.338, choked
    (150e3, 0.611, 1.0),    # r = 0.676, subsonic
    (110e3, 0.7, 0.982),    # r = 0.921, subsonic
])
def test_jobson_orifice_initial_flow(p0, ci, cv):
    """Blowdown through Orifice(discharge="jobson"): Cd = Cv Cc(r) with r =
    P_atm/p, so at t = 0 mdot = Cv Cc(r) a p0 sqrt(2/(R T0)) f(r)."""
    T0, a = 298.0, 20e-6
    net = netsim.Network("jobson")
    net.add(Reservoir("tank", volume=20e-3, pressure=p0, temperature=T0, thermal="adiabatic"))
    net.add(Orifice("hole", area=a, discharge="jobson", ci=ci, cv=cv))
    net.add(Atmosphere("atm"))
    net.connect("tank.port", "hole.a"); net.connect("hole.b", "atm.port")
    res = net.simulate(t_end=0.005, output_step=1e-3)
    r = P_ATM / p0
    hand = cv * jobson_hand(r, ci) * a * p0 * math.sqrt(2 / (R * T0)) * f_hand(r)
    assert res["hole.mdot"][0] == pytest.approx(hand, rel=1e-12)
    if ci == 0.611 and r < RC:
        assert jobson_hand(r, ci) > 0.7414  # Cc rises above its r_c value when choked


# ------------------------------------------------------------ brake chamber
def chamber_rig(thermal, **chamber_kw):
    net = netsim.Network(f"chamber_{thermal}")
    net.add(Supply("sup", pressure=951e3, temperature=298.0))
    net.add(Orifice("o", area=20e-6, cd=0.8))
    ch = net.add(BrakeChamber.type30("chamber", thermal=thermal, **chamber_kw))
    net.connect("sup.port", "o.a"); net.connect("o.b", "chamber.port")
    return net, ch


def hand_equilibrium(q, P):
    """Frictionless static balance beyond shoe contact (x_c < x < L):
    A_p (P - P_atm) - F_0 - K_s x - K_load (x - x_c) = 0, so
    x = (A_p (P - P_atm) - F_0 + K_load x_c) / (K_s + K_load)."""
    x = (q.area * (P - q.p_atm) - q.spring_preload + q.load_stiffness * q.contact_stroke) / (
        q.spring_rate + q.load_stiffness)
    assert q.contact_stroke < x < q.stroke
    return x


def test_type30_data():
    """Type 30: 30 in^2, 2.5 in stroke (physics.md sec. 5), 1.46 L at full stroke (sec. 10)."""
    q = BrakeChamber.type30("c").params
    assert q.area == pytest.approx(30 * 0.0254**2, rel=1e-12) and q.area == pytest.approx(0.01935, rel=1e-3)
    assert q.stroke == pytest.approx(2.5 * 0.0254, rel=1e-12)
    assert q.dead_volume + q.area * q.stroke == pytest.approx(89 * 0.0254**3, rel=2e-3)


@pytest.mark.parametrize("thermal", ["isentropic", "adiabatic", "isothermal"])
def test_chamber_static_equilibrium_frictionless(thermal):
    """Type 30 chamber filled from a 951 kPa Supply through an orifice, Coulomb
    friction off. At rest (v = 0, no flow) the node equals the supply pressure
    and the piston sits where the static forces balance (see hand_equilibrium);
    the push-rod output is F = A_p (P - P_atm) - K_s x - F_0, which there equals
    the load reaction K_load (x - x_c)."""
    net, ch = chamber_rig(thermal, coulomb=0.0, temperature=298.0)
    res = net.simulate(t_end=2.0, output_step=1e-3, rtol=1e-9, atol=1e-9)
    q = ch.params
    P, x = res.final("chamber.p"), res.final("chamber.x")
    x_eq = hand_equilibrium(q, 951e3)
    assert abs(P / 951e3 - 1) < 1e-9
    assert abs(x - x_eq) < 1e-9
    assert abs(res.final("chamber.v")) < 1e-9
    F_hand = q.area * (res["chamber.p"] - q.p_atm) - q.spring_rate * res["chamber.x"] - q.spring_preload
    np.testing.assert_allclose(res["chamber.force"], F_hand, rtol=1e-12, atol=1e-9)
    assert res.final("chamber.force") == pytest.approx(q.load_stiffness * (x_eq - q.contact_stroke), rel=1e-9)


def test_chamber_static_equilibrium_with_coulomb_friction():
    """With the default Coulomb friction mu_c (Karnopp stick model) the piston
    comes to rest inside the static friction band: the net static force there
    has magnitude <= mu_c, i.e. |x - x_eq| <= mu_c / (K_s + K_load)."""
    net, ch = chamber_rig("isentropic", temperature=298.0)
    q = ch.params
    assert q.coulomb > 0
    res = net.simulate(t_end=2.0, output_step=1e-3, rtol=1e-9, atol=1e-9)
    P, x = res.final("chamber.p"), res.final("chamber.x")
    assert abs(P / 951e3 - 1) < 1e-9
    resid = q.area * (P - q.p_atm) - q.spring_preload - q.spring_rate * x - q.load_stiffness * (x - q.contact_stroke)
    assert abs(resid) <= q.coulomb * (1 + 1e-6)
    assert abs(x - hand_equilibrium(q, P)) <= q.coulomb / (q.spring_rate + q.load_stiffness) * (1 + 1e-6)
    assert abs(res.final("chamber.v")) < 1e-9


def test_adiabatic_chamber_with_friction_settles():
    """As the previous test, adiabatic, with the default CVODE integrator. (The
    m column of the Jacobian is exactly zero while air flows in, since dP/dt and
    dm/dt use the supply temperature; with method="BDF", scipy's num_jac grows
    its difference factor for that column by 10x at every Jacobian update at
    the sticking piston until m + h overflows: a scipy limitation, one reason
    CVODE is the default.)"""
    net, ch = chamber_rig("adiabatic", temperature=298.0)
    res = net.simulate(t_end=3.0, output_step=1e-3, rtol=1e-9, atol=1e-9)
    assert abs(res.final("chamber.p") / 951e3 - 1) < 1e-9


def test_chamber_holds_at_rest():
    """Type 30 at 101325 Pa, at rest at its own initial stroke (the preload
    presses it onto the stop), modulator in hold (command 0: both apertures
    closed). No flow, no net force: p, x, v stay exactly where they are."""
    net = netsim.Network("hold")
    net.add(Supply("sup", pressure=951e3, temperature=298.0))
    net.add(Modulator("mod", supply_area=20e-6, exhaust_area=30e-6))
    ch = net.add(BrakeChamber.type30("chamber", pressure=101325.0))
    net.add(Atmosphere("atm"))
    net.connect("sup.port", "mod.supply"); net.connect("mod.delivery", "chamber.port")
    net.connect("mod.exhaust", "atm.port")
    res = net.simulate(t_end=0.5, output_step=1e-3, inputs={"mod.command": 0.0})
    x0 = ch.equilibrium_stroke(101325.0)
    assert abs(x0) < 1e-4  # on the zero-stroke stop (penalty penetration F_0 / k_stop)
    assert np.max(np.abs(res["chamber.x"] - x0)) < 1e-9
    assert np.max(np.abs(res["chamber.p"] - 101325.0)) < 1e-9
    assert np.max(np.abs(res["chamber.v"])) < 1e-9
    assert np.all(res["mod.mdot_supply"] == 0.0) and np.all(res["mod.mdot_exhaust"] == 0.0)


# -------------------------------------------------------------- seed rig
@pytest.mark.parametrize("thermal", [None, "adiabatic", "isothermal"])
def test_seed_rig_full_apply_mass_balance(thermal):
    """Seed rig full apply (exhaust closed): the only flow into the chamber is
    the supply's, so m_chamber(t_end) - m_chamber(0) = int_0^t_end mdot_supply dt
    (trapezoid on the 1 ms output). Also at every sample, relative to the total."""
    res = seed_rig.run("full-apply") if thermal is None else seed_rig.run("full-apply", thermal=thermal)
    assert np.all(res["mod.mdot_exhaust"] == 0.0)
    m = res["chamber.m"]
    t = res.time
    mdot = res["supply.mdot"]
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (mdot[1:] + mdot[:-1]) * np.diff(t))])
    dm = m[-1] - m[0]
    assert dm > 0
    assert abs(dm / cum[-1] - 1) < 1e-3
    assert np.max(np.abs((m - m[0]) - cum)) / dm < 1e-3
    # and the chamber did fill to supply pressure
    assert res.final("chamber.p") == pytest.approx(seed_rig.P_SUPPLY, rel=1e-4)
