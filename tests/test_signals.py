"""Input signals: values, right-continuity and breakpoints honoured by the solver."""

import numpy as np
import pytest

import netsim
from netsim.signals import Constant, Function, Pulses, Ramp, Schedule, Step, as_signal


def test_step_right_continuous():
    s = Step(0.2, 0.0, 1.0)
    assert s(0.1999999) == 0.0 and s(0.2) == 1.0
    assert s.breakpoints(0.0, 1.0) == [0.2] and s.breakpoints(0.3, 1.0) == []


def test_ramp_values_and_breakpoints():
    r = Ramp(0.1, 0.3, 2.0, 4.0)
    assert r(0.0) == 2.0 and r(0.2) == pytest.approx(3.0) and r(1.0) == 4.0
    assert r.breakpoints(0.0, 1.0) == [0.1, 0.3] and not r.piecewise_constant


def test_schedule():
    s = Schedule([(0.0, 1), (0.2, 0), (0.35, -1)])
    t = np.array([0.0, 0.19, 0.2, 0.3, 0.35, 2.0])
    assert s.evaluate(t).tolist() == [1, 1, 0, 0, -1, -1]
    assert s.breakpoints(0.0, 1.0) == [0.2, 0.35]
    assert s.levels() == (-1.0, 0.0, 1.0)


def test_pulses_edges_and_count():
    p = Pulses(period=0.02, width=0.005, high=1, low=-1, start=0.01, count=3)
    bps = p.breakpoints(0.0, 1.0)
    assert bps == pytest.approx([0.01, 0.015, 0.03, 0.035, 0.05, 0.055])
    t = np.array([0.0, 0.01, 0.0149, 0.015, 0.03, 0.07, 0.5])
    assert p.evaluate(t).tolist() == [-1, 1, 1, -1, 1, -1, -1]


def test_as_signal():
    assert isinstance(as_signal(2.0), Constant)
    assert isinstance(as_signal(lambda t: t), Function)
    with pytest.raises(netsim.InputError):
        as_signal(True)


def test_solver_restarts_exactly_at_a_step(blowdown):
    """A tank that blows down only after the orifice opens: with the modulator's
    discrete command the flow must be exactly zero before the step time and the
    step must appear as an integration segment boundary."""
    from layouts import seed_rig

    net = seed_rig.build()
    res = net.simulate(t_end=0.2, output_step=1e-3, inputs={"mod.command": Step(0.0505, 0, 1)})
    assert res.stats["segments"] == 2
    before = res.time < 0.0505
    assert np.all(res["mod.mdot_supply"][before] == 0.0)
    assert np.all(res["chamber.p"][before] == res["chamber.p"][0])
    assert res["mod.mdot_supply"][res.time >= 0.051][0] > 0.0


def test_callable_input_with_breakpoint():
    from layouts import seed_rig

    net = seed_rig.build()
    res = net.simulate(t_end=0.1, inputs={"mod.command": lambda t: 0.0 if t < 0.03 else 1.0},
                       breakpoints=[0.03])
    assert res.stats["segments"] == 2
    assert res.at("chamber.p", 0.029) == pytest.approx(res["chamber.p"][0])
    assert res.final("chamber.p") > 2e5
