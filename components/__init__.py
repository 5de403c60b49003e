"""Component models for netsim, written against netsim's public component API."""

from .boundaries import Atmosphere, Supply
from .chamber import BrakeChamber
from .modulator import Modulator
from .orifice import Orifice
from .reservoir import Reservoir

__all__ = ["Atmosphere", "Supply", "Reservoir", "Orifice", "BrakeChamber", "Modulator"]
