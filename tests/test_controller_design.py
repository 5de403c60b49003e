"""The wheel-end pressure loop of docs/tutorials/controller_design.md (issue 15 item 4):
per-mode plants of the reduced bobtail's wheel end against closed-form orifice
filling, the PWM pressure loop's linear design against the first-order
margin formula, the loop in the nonlinear wheel end against its stated
tracking band, and PWMSlipABS in a stop and its input checks."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest
from scipy.optimize import brentq

import netsim
from layouts import stopping
from netsim.errors import InputError
from netsim.gas import GAMMA, R_AIR

P_ATM = 101325.0
SUPPLY = 700e3          # the front delivery pressure of a full application, about (absolute) [Pa]


@pytest.fixture(scope="module")
def reduced():
    return stopping.build(reduced=True)


@pytest.fixture(scope="module")
def we(reduced):
    return stopping.wheel_end(reduced, "fl", SUPPLY)


def _choked(cda, p, T):
    """Choked orifice mass flow [kg/s]: Cd a p sqrt(gamma / (R T)) (2 / (gamma + 1))^((gamma + 1) / (2 (gamma - 1)))."""
    return cda * p * math.sqrt(GAMMA / (R_AIR * T)) * (2 / (GAMMA + 1)) ** ((GAMMA + 1) / (2 * (GAMMA - 1)))


def test_mode_rates_match_closed_form_choked_filling_and_blowdown(we):
    """At 150 kPa gauge both seats are choked (p_atm / p = 0.40 and p / p_supply
    = 0.36, below 0.528). With the piston at rest (v = 0, so dV/dt = 0) the
    adiabatic chamber's energy balance gives exactly dp/dt = gamma R T_in mdot / V:
    T_in the supply's 293.15 K filling, the chamber's own T blowing down."""
    p0 = P_ATM + 150e3
    m = stopping.mode_plants(we, p0)
    assert set(m) == {"build", "hold", "exhaust"}
    mod, ch = we["mod"].params, we["chamber"].params
    hold = m["hold"].system.operating_point
    V, T = hold["chamber.V"], hold["chamber.T"]
    assert abs(hold["chamber.v"]) < 1e-6                       # the piston rests
    build = GAMMA * R_AIR * 293.15 * _choked(mod.cd * mod.supply_area, SUPPLY, 293.15) / V
    exhaust = -GAMMA * R_AIR * T * _choked(mod.cd * mod.exhaust_area, m["exhaust"].pressure, T) / V
    assert m["build"].rate == pytest.approx(build, rel=1e-3)
    assert m["exhaust"].rate == pytest.approx(exhaust, rel=1e-3)
    assert abs(m["hold"].rate) < 1.0                           # Pa/s: the sealed chamber holds
    assert m["hold"].time_constant == math.inf or m["hold"].time_constant > 100.0
    # the solenoid lag is a pole of every mode: -1 / lag
    for mp in m.values():
        assert np.min(np.abs(mp.system.poles() + 1.0 / mod.lag)) < 1e-6 / mod.lag
        assert mp.pressure == pytest.approx(p0, abs=1.0)
    assert ch.thermal == "adiabatic"


def test_mode_plants_checks_the_pressure(we):
    with pytest.raises(netsim.ParameterError, match="between atmospheric and the delivery"):
        stopping.mode_plants(we, SUPPLY + 1e3)
    with pytest.raises(netsim.ParameterError, match="no mod_xx"):
        stopping.wheel_end(stopping.build(rig=True), "xx", SUPPLY)
    with pytest.raises(netsim.ParameterError, match="above atmospheric"):
        stopping.wheel_end(stopping.build(rig=True), "fl", 90e3)


def _loop(K, lag, Td):
    num, den = ct.pade(Td, 3)
    return ct.tf([K], [lag, 1, 0]) * ct.tf(num, den)


def test_pressure_loop_design_meets_crossover_and_margin():
    """K chosen for 60 deg phase margin on K / (s (lag s + 1)) e^{-s Td} (Pade 3):
    python-control's margin agrees with the closed form
    PM = 90 deg - atan(wc lag) - wc Td at the crossover |L(j wc)| = 1, and the
    closed-loop step settles without steady error (type-1 loop)."""
    lag, Td = 8e-3, 5e-3
    K = brentq(lambda k: ct.margin(_loop(k, lag, Td))[1] - 60.0, 5.0, 200.0)
    gm, pm, wg, wc = ct.margin(_loop(K, lag, Td))
    assert pm == pytest.approx(60.0, abs=0.1)
    assert K / (wc * math.sqrt(1 + (wc * lag) ** 2)) == pytest.approx(1.0, rel=1e-3)   # |L(j wc)| = 1
    closed_form = 90.0 - math.degrees(math.atan(wc * lag)) - math.degrees(wc * Td)
    assert pm == pytest.approx(closed_form, abs=0.5)
    assert 35.0 < wc < 45.0 and 20 * math.log10(gm) > 12.0
    info = ct.step_info(ct.feedback(_loop(K, lag, Td), 1))
    assert info["SteadyStateValue"] == pytest.approx(1.0, abs=1e-6)
    assert info["Overshoot"] < 10.0


def test_pwm_pressure_loop_tracks_a_demand_on_the_nonlinear_wheel_end(we):
    """The PWM loop (1 ms samples, 10 ms PWM period, K = 43 1/s) on the reduced
    wheel end, demand 300 kPa gauge then a step to 400 kPa: settled within the
    duty's resolution, about rate / (2 N K) = 8.3 MPa/s / (2 10 43.3 1/s) = 9.6 kPa
    (allowed 12 kPa), and the step's 63 % point within 1/K + the PWM delay
    (23 + 5 ms, allowed 15-50 ms)."""
    m = stopping.mode_plants(we, P_ATM + 300e3)
    K = 43.3
    lo, hi = P_ATM + 300e3, P_ATM + 400e3
    c = stopping.PWMSlipABS("mod", "chamber", m["build"].rate, -m["exhaust"].rate, K,
                            demand=lambda t: lo if t < 0.5 else hi)
    res = we.simulate(0.9, output_step=1e-3, controllers=[c])
    t, p = res.time, res["chamber.p"]
    band = m["build"].rate / (2 * 10 * K)
    assert 8e3 < band < 12e3
    for t0, t1, target in ((0.35, 0.5, lo), (0.7, 0.9, hi)):
        sel = (t >= t0) & (t < t1)
        assert np.max(np.abs(p[sel] - target)) < 12e3, (target, p[sel].min(), p[sel].max())
    p_start = np.interp(0.5, t, p)
    t63 = t[(t >= 0.5) & (p >= p_start + 0.63 * (hi - p_start))][0] - 0.5
    assert 0.015 < t63 < 0.050, t63
    assert c.cycles >= 0 and "mod.exhaust" in res.commands


def test_pwm_slip_abs_stops_the_reduced_bobtail_on_snow(reduced):
    """40 km/h on snow (Burckhardt peak 0.19 at slip 0.06), full brake, a
    PWMSlipABS per wheel end: the vehicle stops, no wheel locks, the mean slip
    is near the 0.12 set-point, within a few % of the friction-limited
    distance v^2 / (2 mu_peak g)."""
    rates = {"front": (8.26e6, 6.83e6), "rear": (8.20e6, 6.50e6)}
    rep = stopping.run(reduced=True, surface="snow", speed=40 / 3.6, t_end=12.0,
                       make_abs=stopping.pwm_controllers, abs_params=dict(rates=rates, gain=43.3))
    assert rep.stopped and rep.lockups == 0
    assert 0.09 < rep.mean_slip < 0.15, rep.mean_slip
    assert rep.distance < 1.15 * rep.ideal_distance, (rep.distance, rep.ideal_distance)


def test_pwm_slip_abs_checks_its_parameters():
    ok = dict(build_rate=8e6, exhaust_rate=7e6, gain=40.0)
    with pytest.raises(InputError, match="whole number of sample periods"):
        stopping.PWMSlipABS("m", "c", **ok, demand=lambda t: 3e5, pwm_period=2.5e-3)
    with pytest.raises(InputError, match="exactly one of wheels"):
        stopping.PWMSlipABS("m", "c", **ok)
    with pytest.raises(InputError, match="exactly one of wheels"):
        stopping.PWMSlipABS("m", "c", **ok, wheels="w", demand=lambda t: 3e5)
    with pytest.raises(InputError, match="slip_target"):
        stopping.PWMSlipABS("m", "c", **ok, wheels="w", slip_target=0.2, slip_on=0.1)
    with pytest.raises(InputError, match="gain must be a finite positive"):
        stopping.PWMSlipABS("m", "c", 8e6, 7e6, -1.0, wheels="w")
    with pytest.raises(InputError, match="build_rate"):
        stopping.PWMSlipABS("m", "c", math.nan, 7e6, 40.0, wheels="w")
    with pytest.raises(InputError, match="kp > 0 or ki > 0"):
        stopping.PWMSlipABS("m", "c", **ok, wheels="w", kp=0.0, ki=0.0)
    with pytest.raises(InputError, match="no rates"):
        stopping.pwm_controllers(stopping.build(rig=True), rates={"rear": (8e6, 7e6)})
