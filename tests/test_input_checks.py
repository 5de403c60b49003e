"""Bad input on the public APIs gets a clear error naming the parameter before
anything runs (review of issues 4-7)."""

import math

import pytest

import netsim
from components import Orifice
from components.vehicle import Vehicle
from components.wheel import Wheel
from layouts import seed_rig


@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan])
def test_parameters_must_be_finite(value):
    """pydantic's ``gt``/``ge`` bounds let +inf through (inf > 0), so an
    ``area=inf`` orifice or an infinitely fast vehicle used to be accepted and
    ran into Inf/NaN states; every parameter model now refuses non-finite floats."""
    with pytest.raises(netsim.ParameterError, match="Orifice 'o': parameter 'area' = .*finite"):
        Orifice("o", area=value)
    with pytest.raises(netsim.ParameterError, match="Vehicle 'v': parameter 'speed'"):
        Vehicle("v", speed=value)
    with pytest.raises(netsim.ParameterError, match="Wheel 'w': parameter 'inertia'"):
        Wheel("w", inertia=value)
    with pytest.raises(netsim.ParameterError, match="Modulator 'mod': parameter 'supply_area'"):
        seed_rig.build().with_params({"mod.supply_area": value})


@pytest.mark.parametrize("kw, text", [
    (dict(slip_min=math.nan), "slip_min must be a finite number >= 0"),
    (dict(accel_hold=math.nan), "accel_hold must be a finite number >= 0"),
    (dict(v_min=-1.0), "v_min must be a finite number >= 0"),
    (dict(slip_exhaust=1.5), "slip_exhaust must be below 1"),
])
def test_threshold_abs_refuses_bad_thresholds(kw, text):
    """Every threshold is compared with a measured signal each sample: a NaN
    threshold makes the comparison always false (the phase never changes), a
    slip_exhaust >= 1 can never be exceeded (slip <= 1), so each is an error
    naming the controller and the parameter."""
    from components.abs import ThresholdABS

    with pytest.raises(netsim.InputError, match=f"ThresholdABS 'mod_fl': {text}"):
        ThresholdABS("mod_fl", "wheel_fl", **kw)


@pytest.mark.parametrize("kw, text", [
    (dict(p_max=math.nan), "p_max must be a finite positive"),
    (dict(p_max=50e3), r"p_max \(50000.0 Pa, absolute\) must be above p_atm"),
    (dict(ki=-1.0, sensors=["ch.p"]), "ki must be a finite non-negative"),
    (dict(period=0.0), "period must be a finite positive"),
    (dict(shares=[-0.5]), "shares must be finite numbers >= 0"),
    (dict(valves=[]), "give at least one valve"),
])
def test_ebs_controller_refuses_bad_settings(kw, text):
    """A NaN p_max made every command NaN (caught only mid-run), p_max below
    p_atm a command that can only exhaust; each is refused at construction."""
    from components.abs import EBSController

    args = dict(valves=["v"], demand=lambda t: 0.5, p_max=901325.0)
    args.update(kw)
    with pytest.raises(netsim.InputError, match=f"EBSController: {text}"):
        EBSController(**args)


def test_metric_times_outside_the_run_are_errors():
    """push_rod_force(at=...) read Result.at, which holds the end value for a
    time after the run (np.interp), and time_to(start=...) after the run gave
    NaN as if the level were never reached: both are now errors naming the
    metric; NaN times and unknown timing tests are refused when the metric is made."""
    from netsim import metrics

    res = seed_rig.build().simulate(t_end=0.05, inputs={"mod.command": 1.0})
    assert metrics.push_rod_force("chamber", at=0.05)(res) == pytest.approx(res.final("chamber.force"))
    with pytest.raises(netsim.InputError, match=r"push_rod_force\('chamber'\): at = 0.5 s is outside the run"):
        metrics.push_rod_force("chamber", at=0.5)(res)
    with pytest.raises(netsim.InputError, match=r"time_to\('chamber.p'\): start = 0.5 s is after the end"):
        metrics.time_to("chamber.p", 200e3, start=0.5)(res)
    with pytest.raises(netsim.InputError, match="until must be a finite time"):
        metrics.overshoot("chamber.p", until=math.nan)
    with pytest.raises(netsim.InputError, match="at must be a finite time"):
        metrics.push_rod_force("chamber", at=math.inf)
    with pytest.raises(netsim.InputError, match="test must be 'apply', 'release' or None"):
        metrics.timing("fmvss121", test="aply")
