"""Public building blocks for component authors: scalar ``numba.njit``
functions to call from a compiled kernel (:class:`netsim.kernels.Kernel`,
:class:`netsim.kernels.KernelComponent`), the same functions the package's
own kernels use (one source each).

=================================  ===========================================
function                           what
=================================  ===========================================
:func:`orifice_flow`               ``(mdot, H)`` from side 1 to side 2 through
                                   an effective area ``cda`` (isentropic
                                   nozzle, laminar band, smooth upstream
                                   temperature; physics.md sec. 1)
:func:`orifice_mass_flow`          the mass flow alone, both temperatures given
:func:`isentropic_temperature`     T(p) = T0 (p / p0)^((gamma - 1) / gamma)
:func:`gas_temperature`            T of a volume by thermal mode (0
                                   isothermal T0, 1 isentropic, 2 adiabatic
                                   p V / (m R), floored as the package does)
:func:`pressure_rate`              dp/dt of a volume by thermal mode (gas
                                   balance with moving walls, ``dV/dt``)
:func:`mass_pressure`              p of a volume whose state is its mass
                                   (1 isentropic p0 (m/(V rho0))^gamma,
                                   0 isothermal m R T0 / V): the package's
                                   choice where m is not linear in p, so
                                   that closed networks keep their mass to
                                   round-off (physics.md sec. 4)
:func:`stop_force`                 penalty force of hard stops at ``lo`` and
                                   ``hi`` (stiffness, damping; only pushing)
:func:`karnopp_friction`           Karnopp stick-slip Coulomb friction force
:func:`seat_area`                  poppet curtain area min(pi d max(h, 0), cap)
:func:`smooth_opening`             C1 smoothstep opening of a crack pressure
:func:`jobson_contraction`         Jobson's Cc(r) of a sharp-edged orifice
=================================  ===========================================

:data:`THERMAL_MODES` maps the ``thermal`` option's values to the mode codes.
The numpy references of these laws, for checks, are :mod:`netsim.gas` and
:mod:`components._piston`.
"""

from __future__ import annotations

from netsim._fast import isentropic_temperature_scalar as isentropic_temperature
from netsim._fast import jobson_contraction_scalar as jobson_contraction
from netsim._fast import orifice_mass_flow_scalar as orifice_mass_flow

from ._fast import _karnopp as karnopp_friction
from ._fast import _pressure_rate as pressure_rate
from ._fast import _seat as seat_area
from ._fast import _seat_flow as orifice_flow
from ._fast import _smooth_opening as smooth_opening
from ._fast import _stop as stop_force
from ._fast import _temperature as gas_temperature
from ._fast import mass_pressure_scalar as mass_pressure
from ._spec import MODES as THERMAL_MODES

__all__ = ["orifice_flow", "orifice_mass_flow", "isentropic_temperature", "gas_temperature", "pressure_rate",
           "mass_pressure", "stop_force", "karnopp_friction", "seat_area", "smooth_opening", "jobson_contraction", "THERMAL_MODES"]
