"""Behaviour of the seed rig's four scenarios (SAE 2000-01-3414 Figs. 4-7)."""

import numpy as np
import pytest

from layouts import seed_rig
from netsim.units import psig


@pytest.fixture(scope="module")
def runs():
    return {name: seed_rig.run(name) for name in seed_rig.SCENARIOS}


def test_sampled_at_1ms(runs):
    for res in runs.values():
        assert np.allclose(np.diff(res.time), 1e-3)


def test_full_apply_reaches_supply(runs):
    """Full build: the chamber rises to the supply pressure 951 kPa and never
    above it (flow stops at equal pressure); once the push rod has reached the
    brake load (after the free-stroke plateau near 200 kPa) the rise is monotone;
    the push rod ends at rest at its static stroke."""
    res = runs["full-apply"]
    p = res["chamber.p"]
    assert p[0] == pytest.approx(seed_rig.P_EXHAUST)
    assert p[-1] == pytest.approx(seed_rig.P_SUPPLY, rel=1e-5)
    late = res.time > 0.05
    assert np.all(np.diff(p[late]) > -1.0)  # Pa; monotone up to solver noise
    assert 1.5e5 < p[res.time <= 0.03].max() < 3e5  # the free-stroke plateau
    assert p.max() <= seed_rig.P_SUPPLY * (1 + 1e-6)
    assert abs(res.final("chamber.v")) < 1e-6
    t60 = res.crossing("chamber.p", psig(60))
    assert 0.02 < t60 < 0.45  # FMVSS 121 apply limit is 0.45 s


def test_pulsed_build_holds_between_pulses(runs):
    """Between build pulses the modulator holds: no flow, and once the push rod
    has settled the pressure stays put, so the response is a staircase."""
    res = runs["pulsed-build"]
    p, cmd = res["chamber.p"], res["mod.command"]
    hold = (cmd == 0.0)
    assert np.all(res["mod.mdot_supply"][hold] == 0.0)
    # late holds (piston resting on the brake load): pressure flat within 0.1 kPa
    for k in range(10, 19):
        t0, t1 = 0.05 * k + 0.02, 0.05 * (k + 1) - 0.001
        seg = p[(res.time >= t0) & (res.time <= t1)]
        assert np.ptp(seg) < 100.0
    steps = [res.at("chamber.p", 0.05 * k + 0.045) for k in range(20)]
    assert np.all(np.diff(steps) > 0)
    assert steps[-1] < seed_rig.P_SUPPLY


def test_full_exhaust_ends_at_atmosphere(runs):
    res = runs["full-exhaust"]
    p = res["chamber.p"]
    assert p[0] == pytest.approx(seed_rig.P0_TEST)
    assert p[-1] == pytest.approx(seed_rig.P_EXHAUST, rel=1e-4)
    assert np.all(np.diff(p) < 1.0)
    assert res.final("chamber.x") < 1e-3  # returned to its stop


def test_exhaust_build_pattern(runs):
    res = runs["exhaust-build"]
    p, t = res["chamber.p"], res.time
    for k in range(6):
        seg = p[(t >= 0.15 * k) & (t < 0.15 * (k + 1))]
        slope = np.sign(seg[-1] - seg[0])
        assert slope == (-1 if k % 2 == 0 else 1)
