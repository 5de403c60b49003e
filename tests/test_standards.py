"""FMVSS 121 and ECE R13 timing checks on the seed rig (layouts with foot
valves are tested in their own files)."""


import pytest

import netsim
from layouts import seed_rig
from netsim.standards import ecer13, fmvss121
from netsim.units import psig


@pytest.fixture(scope="module")
def rig100():
    return seed_rig.build(supply_pressure=psig(100.0))


def test_fmvss121_default_rig_passes(rig100):
    rep = fmvss121(rig100)
    assert rep.passed and rep.vehicle == "truck"
    apply, release = rep.checks
    assert (apply.test, apply.limit, release.test, release.limit) == ("apply", 0.45, "release", 0.55)
    # the measured apply time is the crossing of 60 psig in the stored apply run
    res, _ = rep.results["apply"]
    assert apply.measured == pytest.approx(res.crossing("chamber.p", psig(60.0)))
    assert 0.0 < apply.measured < 0.45 and 0.0 < release.measured < 0.55
    df = rep.to_dataframe()
    assert list(df["passed"]) == [True, True]
    assert "PASS" in str(rep)


def test_slow_variant_fails_and_says_where():
    """A 2 mm^2 build aperture (a tenth of the default) fills the Type 30 far too
    slowly: choked flow ~ 3.6 g/s into about 1 L needs ~ 0.8 s to 60 psig."""
    rep = fmvss121(seed_rig.build(supply_pressure=psig(100.0), supply_area=2e-6))
    assert not rep.passed
    (fail,) = rep.failures
    assert fail.test == "apply" and fail.location == "chamber" and fail.measured > 0.45
    assert "FAIL" in str(rep)


def test_trailer_limits_are_used(rig100):
    rep = fmvss121(rig100, vehicle="trailer")
    assert [c.limit for c in rep.checks] == [0.50, 1.00]


def test_ecer13(rig100):
    rep = ecer13(rig100)
    (chk,) = rep.checks
    assert chk.limit == 0.6 and chk.passed and "least favourable" in chk.detail
    res, _ = rep.results["apply"]
    p = res["chamber.p"]
    level = 101325.0 + 0.75 * (p[-1] - 101325.0)
    assert chk.measured == pytest.approx(res.crossing("chamber.p", level))


def test_missing_meta_and_vehicle_errors():
    net = seed_rig.build()
    net.meta.pop("brake_control")
    with pytest.raises(netsim.NetworkError, match="brake_control"):
        fmvss121(net)
    with pytest.raises(netsim.InputError, match="vehicle class 'car'"):
        fmvss121(seed_rig.build(), vehicle="car")
    with pytest.raises(netsim.InputError, match="Annex VI"):
        ecer13(seed_rig.build(), vehicle="trailer")


def test_report_plot(rig100, tmp_path):
    rep = fmvss121(rig100)
    rep.plot(tmp_path / "r.png")
    assert (tmp_path / "r.png").stat().st_size > 5000


def test_per_chamber_vehicle_class(rig100):
    """meta['chamber_vehicle'] gives a unit's class: the tractor-trailer judges
    its trailer chambers by the trailer limits."""
    net = seed_rig.build(supply_pressure=psig(100.0))
    net.meta["chamber_vehicle"] = {"chamber": "trailer"}
    rep = fmvss121(net)
    assert [c.limit for c in rep.checks] == [0.50, 1.00]
    net.meta["chamber_vehicle"] = {"chamber": "car"}
    with pytest.raises(netsim.InputError, match="chamber_vehicle"):
        fmvss121(net)
    from layouts import tractor_trailer

    tt = tractor_trailer.build()
    assert tt.meta["chamber_vehicle"]["trailer_chamber_l1"] == "trailer"
