import matplotlib

matplotlib.use("Agg")

import pytest

import netsim
from components import Atmosphere, Orifice, Reservoir


@pytest.fixture
def blowdown():
    """The README's rig: 20 L tank at 951 kPa, 20 mm^2 orifice to atmosphere."""
    net = netsim.Network("rig")
    net.add(Reservoir("tank", volume=20e-3, pressure=951e3, temperature=298.0, thermal="adiabatic"))
    net.add(Orifice("hole", area=20e-6, cd=0.8))
    net.add(Atmosphere("atm"))
    net.connect("tank.port", "hole.a")
    net.connect("hole.b", "atm.port")
    return net
