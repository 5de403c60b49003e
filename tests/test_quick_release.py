"""Quick release valve: apply, hold band, release at the valve, faster release than through the line."""

import numpy as np
import pytest

import netsim
from components.boundaries import Atmosphere, Supply
from components.chamber import BrakeChamber
from components.line import HOSE_BORE, Line
from components.modulator import Modulator
from components.quick_release import QuickReleaseValve
from components.reservoir import Reservoir
from netsim.signals import Schedule
from netsim.units import PSI, psig

DIFF, BAND = 1.0 * PSI, 0.5 * PSI


def bench(p_inlet, p_delivery, **qr):
    """Fixed inlet pressure -> QR valve -> 1.5 L delivery volume; exhaust to atmosphere."""
    net = netsim.Network("qr")
    net.add(Supply("ctl", pressure=p_inlet))
    net.add(QuickReleaseValve("qr", **qr))
    net.add(Reservoir("ch", volume=1.5e-3, pressure=p_delivery, thermal="isothermal"))
    net.add(Atmosphere("atm"))
    net.connect("ctl.port", "qr.inlet")
    net.connect("qr.delivery", "ch.port")
    net.connect("qr.exhaust", "atm.port")
    return net


def test_applies_and_laps_within_the_differential():
    """Control at 60 psig on a delivery volume at atmosphere: air passes
    inlet -> delivery with the exhaust sealed (zero exhaust flow throughout);
    the diaphragm edge reseats once delivery is within the apply differential
    (1 psi) of control, so delivery ends between p_in - 1.5 psi and p_in - 1 psi
    (Bendix: 'within 1 psi of control pressure'), rising monotonically."""
    res = bench(psig(60.0), 101325.0).simulate(t_end=2.0, output_step=1e-3)
    p = res["ch.p"]
    assert np.all(res["qr.mdot_exhaust"] == 0.0) and np.all(res["qr.opening_exhaust"] == 0.0)
    assert np.all(res["qr.mdot_apply"] >= 0.0)
    assert np.all(np.diff(p) >= -1.0)
    assert psig(60.0) - DIFF - BAND < p[-1] < psig(60.0) - DIFF
    # lapped: the last half second holds within 0.2 kPa
    assert np.ptp(p[res.time > 1.5]) < 200.0
    print(f"delivery {(psig(60.0) - p[-1]) / PSI:.2f} psi below control; 50 psig at {res.crossing('ch.p', psig(50.0)) * 1e3:.0f} ms")


@pytest.mark.parametrize("offset_psi", [-0.9, -0.5, 0.0, 0.5, 0.9])
def test_holds_inside_the_differential_band(offset_psi):
    """With the inlet within the hold band, -release_differential < p_in - p_del
    < apply_differential (here up to 0.9 psi either way), both seats are shut:
    no flow at all, the delivery pressure does not move."""
    p_del = psig(60.0)
    res = bench(p_del + offset_psi * PSI, p_del).simulate(t_end=0.5, output_step=0.01)
    assert np.all(res["qr.mdot_apply"] == 0.0) and np.all(res["qr.mdot_exhaust"] == 0.0)
    assert np.all(res["ch.p"] == p_del)


def test_release_exhausts_at_the_valve_not_through_the_inlet():
    """Control dropped to atmosphere with 60 psig in the delivery: the exhaust
    seat opens and the delivery vents through the exhaust port; nothing flows
    back through the inlet (the diaphragm edge seals it). The delivery ends
    between release_differential and release_differential + band above the
    inlet (~1 psig residual, below a chamber's ~4 psi push-out)."""
    res = bench(101325.0, psig(60.0)).simulate(t_end=2.0, output_step=1e-3)
    assert np.all(res["qr.mdot_apply"] == 0.0) and np.all(res["qr.opening_apply"] == 0.0)
    assert np.all(res["qr.mdot_exhaust"] >= 0.0)
    assert res["qr.mdot_exhaust"][0] > 0.0
    assert 101325.0 + DIFF < res.final("ch.p") < 101325.0 + DIFF + BAND
    assert np.all(res["ctl.mdot"] == 0.0)


def test_static_characteristic_disjoint_paths():
    """Sweep p_in - p_del from -60 to +60 kPa at p_del = 500 kPa in one
    vectorized evaluation: never both paths open, no flow in the hold band,
    apply flow >= 0, both flows continuous (no jump at the differentials) and
    finite."""
    net = bench(500e3, 500e3)
    asm = net.assemble()
    dp = np.linspace(-60e3, 60e3, 6001)
    X = np.repeat(asm.x0[None, :], dp.size, axis=0)
    U = np.repeat(asm.u0[None, :], dp.size, axis=0)
    X[:, asm.state_index["ch.p"]] = 500e3
    U[:, asm.input_index["ctl.pressure"]] = 500e3 + dp
    _, out = asm.evaluate(X, U, want_outputs=True)
    ma, me = out["qr.mdot_apply"], out["qr.mdot_exhaust"]
    assert np.all(np.isfinite(ma)) and np.all(np.isfinite(me))
    assert np.all((ma == 0.0) | (me == 0.0))
    assert np.all(ma >= 0.0) and np.all(me >= 0.0)
    hold = (dp > -DIFF) & (dp < DIFF)
    assert np.all(ma[hold] == 0.0) and np.all(me[hold] == 0.0)
    assert np.max(np.abs(np.diff(ma))) < 0.01 * ma.max()
    assert np.max(np.abs(np.diff(me))) < 0.01 * me.max()


def brake_circuit(with_qr: bool):
    """Foot valve (a modulator: build, then exhaust, 40 mm^2 each way) fed at
    100 psig -> 6 m of 3/8 in hose (lumped line, automatic N = 35) -> Type 24 chamber, either
    directly or through a QR valve at the chamber whose exhaust is as large as
    the foot valve's (40 mm^2), so that the only difference is where the air
    leaves."""
    net = netsim.Network("front" + ("_qr" if with_qr else ""))
    net.add(Supply("res", pressure=psig(100.0)))
    net.add(Modulator("fv", supply_area=40e-6, exhaust_area=40e-6))
    net.add(Atmosphere("atm"))
    net.add(Line("ln", length=6.0, bore=HOSE_BORE["3/8"], ends="volume-volume" if with_qr else "volume-flow"))
    net.add(BrakeChamber.type24("ch"))
    net.connect("res.port", "fv.supply")
    net.connect("fv.exhaust", "atm.port")
    net.connect("fv.delivery", "ln.a")
    if with_qr:
        net.add(QuickReleaseValve("qr", exhaust_area=40e-6))
        net.connect("ln.b", "qr.inlet")
        net.connect("qr.delivery", "ch.port")
        net.connect("qr.exhaust", "atm.port")
    else:
        net.connect("ln.b", "ch.port")
    return net


def test_releases_faster_than_back_through_the_line():
    """Apply for 0.5 s, then exhaust the foot valve. Without the QR valve the
    chamber air has to travel back through 6 m of hose and out of the foot
    valve; with it, it leaves next to the chamber. Release time from the foot
    valve's exhaust command to 5 psig in the chamber (the FMVSS 121 S5.3.4
    release criterion): with the QR valve at most 75 % of the time without it
    (measured: 168 ms vs 293 ms), both within FMVSS's 0.55 s. The applied
    pressure is within the QR's differential (1 psi + band) of the non-QR one.
    During apply the exhaust stays shut except for a brief vent when the
    line's pressure wave, reflected from the filled chamber, dips the inlet
    more than 1 psi below the delivery (~15 ms around 0.27 s, 0.9 % of the
    applied air): a real effect of a QR valve at the end of a ringing line."""
    t_rel = 0.5
    cmd = Schedule([(0.0, 1), (t_rel, -1)])
    out = {}
    for qr in (False, True):
        res = brake_circuit(qr).simulate(t_end=0.9, output_step=1e-3, inputs={"fv.command": cmd})
        p_applied = res.at("ch.p", t_rel)
        late = res.time >= t_rel
        assert res["ch.p"][late].min() <= psig(5.0)
        t5 = res.time[late][np.argmax(res["ch.p"][late] <= psig(5.0))] - t_rel
        out[qr] = (p_applied, t5)
        if qr:
            apply = res.time < t_rel
            m_exh = np.trapezoid(res["qr.mdot_exhaust"][apply], res.time[apply])
            m_app = np.trapezoid(res["qr.mdot_apply"][apply], res.time[apply])
            assert m_exh < 0.02 * m_app
            assert np.all(res["qr.mdot_apply"][late & (res.time > t_rel + 0.02)] == 0.0)
            assert res["qr.mdot_exhaust"][late].max() > 0.0
    (p0, t0), (p1, t1) = out[False], out[True]
    print(f"release to 5 psig: {t0 * 1e3:.0f} ms through the line, {t1 * 1e3:.0f} ms with QR valve; "
          f"applied {p0 / 1e3:.1f} vs {p1 / 1e3:.1f} kPa")
    assert t1 < 0.75 * t0
    assert t0 < 0.55 and t1 < 0.55
    assert p0 - DIFF - BAND - 1e3 < p1 <= p0


def test_bad_parameters():
    with pytest.raises(netsim.ParameterError, match="exhaust_area"):
        QuickReleaseValve("q", exhaust_area=-1e-6)
    with pytest.raises(netsim.ParameterError, match="release_differential"):
        QuickReleaseValve("q", release_differential=-1.0)
    with pytest.raises(netsim.ParameterError, match="band"):
        QuickReleaseValve("q", band=0.0)
    with pytest.raises(netsim.ParameterError, match="unknown parameter 'area'"):
        QuickReleaseValve("q", area=1e-5)
