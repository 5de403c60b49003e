"""The proportional (EBS-style) pressure-control valve."""

import warnings

import control as ct
import numpy as np
import pytest

import netsim
from components import Atmosphere, BrakeChamber, Supply
from components.proportional_valve import ProportionalValve
from netsim.signals import Step


def rig(**kw):
    net = netsim.Network("ebs")
    net.add(Supply("supply", pressure=951e3, temperature=298.0))
    net.add(ProportionalValve("pv", supply_area=20e-6, exhaust_area=30e-6, **kw))
    net.add(BrakeChamber.type30("chamber", temperature=298.0, coulomb=0.0))
    net.add(Atmosphere("atm"))
    net.connect("supply.port", "pv.supply"); net.connect("pv.delivery", "chamber.port")
    net.connect("pv.exhaust", "atm.port")
    return net


def test_delivery_follows_command():
    """A command step to 500 kPa: the chamber settles within the band's small
    offset (|e| < u0 B = 600 Pa) of it; back to 101325 Pa it exhausts."""
    net = rig()
    res = net.simulate(t_end=1.5, inputs={"pv.command": netsim.signals.Schedule([(0, 101325.0), (0.05, 5e5), (0.8, 101325.0)])})
    assert abs(res.at("chamber.p", 0.75) - 5e5) < 600.0
    assert res.final("chamber.p") < 101325.0 + 2e3
    with pytest.raises(netsim.ParameterError, match="underlap"):
        ProportionalValve("x", supply_area=1e-6, exhaust_area=1e-6, underlap=0.7)


def test_linearizes_smoothly_at_balance():
    """Underlapped: at balance both seats pass a flow, the model is smooth (no
    kink warning for the command), and the DC gain is ~1. The linear range is
    the error band |e| < u0 B in which neither seat closes: with u0 = 0.25 and
    B = 30 kPa that is 7.5 kPa, so a 1 % step of a 500 kPa command (5 kPa)
    stays linear and the nonlinear response matches the linear model within
    5 % of its peak (with the default u0 = 0.02 the exhaust seat closes within
    the first ms and the response is that of the build seat alone)."""
    net = rig(underlap=0.25)
    op = net.operating_point(inputs={"pv.command": 5e5})
    assert op.converged
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        lin = net.linearize(["pv.command"], ["chamber.p"], at=op)
    assert not any("pv.command" in str(x.message) for x in w)
    res = net.simulate(t_end=0.5, inputs={"pv.command": Step(0.0, 5e5, 5.05e5)}, initial=op)
    dy = res["chamber.p"] - op["chamber.p"]
    yl = ct.step_response(lin, res.time).outputs.squeeze() * 5e3
    assert np.max(np.abs(dy - yl)) < 0.05 * np.max(np.abs(dy))
    assert float(ct.dcgain(lin)) == pytest.approx(1.0, abs=0.02)
