"""Check valve: one-way flow, crack pressure, smooth opening, bobtail tank protection."""

import numpy as np
import pytest

import netsim
from components.boundaries import Supply
from components.check_valve import CheckValve, smooth_opening
from components.leak import Leak
from components.orifice import Orifice
from components.reservoir import Reservoir
from netsim.gas import orifice_mass_flow
from netsim.units import PSI, psig

AREA = 40e-6
CRACK, BAND = 1.0 * PSI, 0.5 * PSI


def two_tanks(p_in, p_out):
    """20 L tank 'up' -> CheckValve 'cv' (40 mm^2) -> 20 L tank 'down'."""
    net = netsim.Network("cv")
    net.add(Reservoir("up", volume=20e-3, pressure=p_in))
    net.add(Reservoir("down", volume=20e-3, pressure=p_out))
    net.add(CheckValve("cv", area=AREA))
    net.connect("up.port", "cv.inlet")
    net.connect("cv.outlet", "down.port")
    return net


def test_no_reverse_flow():
    """With the outlet above the inlet (300 kPa against 800 kPa) the valve is
    shut: the flow is exactly zero at all times and neither tank moves."""
    res = two_tanks(300e3, 800e3).simulate(t_end=1.0, output_step=0.01)
    assert np.all(res["cv.mdot"] == 0.0)
    assert np.all(res["cv.opening"] == 0.0)
    assert np.all(res["up.p"] == 300e3) and np.all(res["down.p"] == 800e3)


def test_static_characteristic():
    """Over a sweep of dp = p_in - p_out at p_in = 800 kPa (evaluated in one
    vectorized call): zero flow for dp <= crack (1 psi) and for every dp < 0;
    the full-area orifice flow for dp >= crack + band; continuous and
    monotone non-decreasing in dp in between; never negative, never NaN."""
    net = two_tanks(800e3, 800e3)
    asm = net.assemble()
    dp = np.linspace(-50e3, 30e3, 4001)
    X = np.repeat(asm.x0[None, :], dp.size, axis=0)
    X[:, asm.state_index["down.p"]] = 800e3 - dp
    U = np.repeat(asm.u0[None, :], dp.size, axis=0)
    _, out = asm.evaluate(X, U, want_outputs=True)
    m = out["cv.mdot"]
    assert np.all(np.isfinite(m)) and np.all(m >= 0.0)
    assert np.all(m[dp <= CRACK] == 0.0)
    full = dp >= CRACK + BAND
    T = out["up.T"][full]
    m_full = orifice_mass_flow(800e3, T, 800e3 - dp[full], out["down.T"][full], 0.8 * AREA)
    assert np.allclose(m[full], m_full, rtol=1e-12)
    assert np.all(np.diff(m) >= 0.0)
    assert np.max(np.diff(m)) < 0.01 * m.max()  # no jump at the crack pressure
    assert smooth_opening(CRACK + 0.5 * BAND, CRACK, BAND) == pytest.approx(0.5)


def test_opens_above_crack_and_settles_at_supply_minus_crack():
    """A 5 L tank at 500 kPa fed from an 800 kPa supply: the valve opens and
    fills the tank, which stops at p_supply - crack (the poppet reseats; the
    smooth closing leaves it between p_s - crack - band and p_s - crack), with
    the flow decreasing monotonically to zero and few right-hand-side calls
    (no chatter while the poppet closes)."""
    net = netsim.Network("fill")
    net.add(Supply("s", pressure=800e3))
    net.add(CheckValve("cv", area=AREA))
    net.add(Reservoir("tank", volume=5e-3, pressure=500e3, thermal="isothermal"))
    net.connect("s.port", "cv.inlet")
    net.connect("cv.outlet", "tank.port")
    res = net.simulate(t_end=3.0, output_step=0.01)
    p_end = res.final("tank.p")
    assert 800e3 - CRACK - BAND < p_end < 800e3 - CRACK
    m = res["cv.mdot"]
    assert m[0] > 0.0 and np.all(m >= 0.0)
    assert np.all(np.diff(m) <= 1e-9)
    assert res.stats["nfev"] < 1500


def test_bobtail_tank_keeps_its_pressure_when_the_source_drops():
    """A bobtail's supply (wet) tank and its protected service tank, both at
    120 psig, joined by a check valve. A fault (a 100 mm^2 leak, a broken 3/8 in
    line) empties the wet tank to atmosphere within a few seconds: behind the
    check valve the service tank keeps its pressure exactly. With a plain orifice in place of the check
    valve (the counterfactual) the service tank would empty with it, which is
    why the tanks have check valves."""
    def run(valve):
        net = netsim.Network("bobtail")
        net.add(Reservoir("wet", volume=20e-3, pressure=psig(120.0)))
        net.add(Reservoir("service", volume=20e-3, pressure=psig(120.0)))
        net.add(Leak("fault", area=100e-6))
        net.add(valve)
        a, b = ("inlet", "outlet") if isinstance(valve, CheckValve) else ("a", "b")
        net.connect("wet.port", "fault.port")
        net.connect("wet.port", f"{valve.name}.{a}")
        net.connect(f"{valve.name}.{b}", "service.port")
        return net.simulate(t_end=8.0, output_step=0.05)

    res = run(CheckValve("cv", area=AREA))
    assert res.final("wet.p") < psig(5.0)
    assert np.all(res["service.p"] == psig(120.0))
    assert np.all(res["cv.mdot"] == 0.0)
    bad = run(Orifice("cv", area=AREA))
    assert bad.final("service.p") < psig(10.0)


def test_bad_parameters():
    with pytest.raises(netsim.ParameterError, match="area"):
        CheckValve("c", area=0.0)
    with pytest.raises(netsim.ParameterError, match="crack_pressure"):
        CheckValve("c", area=AREA, crack_pressure=-1.0)
    with pytest.raises(netsim.ParameterError, match="band"):
        CheckValve("c", area=AREA, band=0.0)
    with pytest.raises(netsim.ParameterError, match="unknown parameter 'reverse'"):
        CheckValve("c", area=AREA, reverse=True)
