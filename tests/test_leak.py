"""Leak to atmosphere: choked blowdown law, inflow below atmosphere, finite at rest."""

import numpy as np
import pytest

import netsim
from components.leak import Leak
from components.reservoir import Reservoir
from netsim.gas import GAMMA, R_AIR, flow_function, orifice_mass_flow

V, P0, T0, AREA, CD = 20e-3, 951e3, 298.0, 50e-6, 0.8
F_CHOKED = float(flow_function(0.0))  # 0.4842


def leaking_tank(thermal, pressure=P0, area=AREA):
    net = netsim.Network("leak")
    net.add(Reservoir("tank", volume=V, pressure=pressure, temperature=T0, thermal=thermal))
    net.add(Leak("hole", area=area, cd=CD))
    net.connect("tank.port", "hole.port")
    return net


@pytest.mark.parametrize("thermal", ["isentropic", "adiabatic"])
def test_choked_adiabatic_blowdown_law(thermal):
    """Choked outflow from an adiabatic (= isentropic for outflow only,
    physics.md sec. 4) tank:

    dP/dt = -(gamma R T / V) mdot,  mdot = Cd a P sqrt(2/(R T)) f_c,
    T = T0 (P/P0)^k, k = (gamma-1)/gamma, so with alpha = gamma Cd a f_c sqrt(2 R T0) / V

        dy/dt = -alpha y^(1 + k/2),  y = P/P0   =>   P = P0 (1 + (k/2) alpha t)^(-2/k).

    Valid while p_atm / P < r_c, i.e. P > 192 kPa; checked from 951 kPa down
    to 336 kPa (t = 2 s, a 50 mm^2 leak on a 20 L tank) within 1e-5
    (measured 5e-8)."""
    k = (GAMMA - 1.0) / GAMMA
    alpha = GAMMA * CD * AREA * F_CHOKED * np.sqrt(2.0 * R_AIR * T0) / V
    res = leaking_tank(thermal).simulate(t_end=2.0, output_step=0.02, rtol=1e-8, atol=1e-9)
    exact = P0 * (1.0 + 0.5 * k * alpha * res.time) ** (-2.0 / k)
    assert 1.5 * 192e3 < exact[-1] < 0.4 * P0  # well down, still choked at the end
    assert np.max(np.abs(res["tank.p"] / exact - 1.0)) < 1e-5
    # the leak's flow is the choked flow of the current tank state
    i = -1
    m_exact = CD * AREA * res["tank.p"][i] * np.sqrt(2.0 / (R_AIR * res["tank.T"][i])) * F_CHOKED
    assert res["hole.mdot"][i] == pytest.approx(m_exact, rel=1e-6)


def test_choked_isothermal_blowdown_is_exponential():
    """Isothermal tank: dP/dt = -(R T/V) Cd a P sqrt(2/(R T)) f_c = -P / tau with
    tau = V / (Cd a f_c sqrt(2 R T)) = 2.50 s here, so P = P0 exp(-t/tau);
    checked down to 286 kPa (t = 3 s, still choked) within 1e-5 (measured 5e-8)."""
    tau = V / (CD * AREA * F_CHOKED * np.sqrt(2.0 * R_AIR * T0))
    assert tau == pytest.approx(2.497, rel=1e-3)
    res = leaking_tank("isothermal").simulate(t_end=3.0, output_step=0.02, rtol=1e-8, atol=1e-9)
    assert res.final("tank.p") < 0.31 * P0
    assert np.max(np.abs(res["tank.p"] / (P0 * np.exp(-res.time / tau)) - 1.0)) < 1e-5


def test_air_drawn_in_below_atmosphere():
    """A tank below atmospheric pressure fills from the atmosphere: mdot out of
    the node is negative and the pressure rises towards p_atm, never above."""
    res = leaking_tank("isothermal", pressure=60e3, area=20e-6).simulate(t_end=5.0, output_step=0.05)  # tau ~ 6 s
    assert np.all(res["hole.mdot"] <= 0.0)
    assert res["hole.mdot"][0] < 0.0
    p = res["tank.p"]
    assert np.all(np.diff(p) >= -1.0)  # Pa: monotone up to solver noise (atol 0.1 Pa)
    assert p[-1] == pytest.approx(101325.0, abs=50.0)
    assert p.max() <= 101325.0 + 1.0


def test_no_flow_at_atmospheric_pressure_and_finite_at_zero():
    """At P = p_atm the leak is at rest (laminar branch, no NaN); at P = 0 the
    flow is the finite inflow from the atmosphere."""
    net = leaking_tank("isentropic", pressure=101325.0)
    res = net.simulate(t_end=1.0, output_step=0.1)
    assert np.all(res["hole.mdot"] == 0.0)
    assert np.all(res["tank.p"] == 101325.0)
    m0 = orifice_mass_flow(0.0, 293.15, 101325.0, 293.15, CD * AREA)
    assert np.isfinite(m0) and m0 < 0.0


def test_bad_parameters():
    with pytest.raises(netsim.ParameterError, match="area"):
        Leak("l", area=-1e-6)
    with pytest.raises(netsim.ParameterError, match="cd"):
        Leak("l", area=1e-6, cd=1.5)
    with pytest.raises(netsim.ParameterError, match="unknown parameter 'diameter'"):
        Leak("l", area=1e-6, diameter=1e-3)
