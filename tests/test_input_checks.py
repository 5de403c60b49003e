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
