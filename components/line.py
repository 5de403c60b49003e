"""A pneumatic line (tube or hose): lumped transmission line or the seed's low-pass filter.

Two models (physics.md section 9):

``model="lumped"`` (default)
    A ladder of N segments on a staggered grid: N pressure nodes (compliances)
    ``p0 .. p{N-1}`` and mass-flow states (inertances with friction) on the
    faces between them. Pressure waves travel at the speed of sound and reflect
    at closed or open ends; the line's own volume is part of the network.
``model="lowpass"``
    The seed's "long line approximation": a first-order filter (optionally
    behind a cascade of first-order delay stages) on the inlet pressure drives
    an orifice of the line's bore area into the far volume. Cheap (one to a few
    states), tunable to measurements, no line volume, no waves.

When to prefer which
--------------------
Use ``lumped`` when wave effects or the line's volume matter: lines whose
transit time L/c is not small against the valve and chamber time scales (a
10 m line: 29 ms), fast valves (ABS modulators switching in 3-40 ms, physics.md
sec. 6), dead-end overshoot, resonance of ABS cycling with the line
(quarter-wave frequency c/(4L) = 8.7 Hz at 10 m), and lines whose volume is
comparable to the end volumes (10 m of 13 mm bore hold 1.33 L, about a Type 30
chamber at full stroke). Use ``lowpass`` for fast system-level runs where a
line is short against its end volumes, or where tau and delay have been tuned
to measured responses (the seed's practice); it cannot reflect, resonate or
store air.

References
----------
.. [1] Acarman et al., SAE 2000-01-3414, 2000 (long line approximation by a tuned low-pass filter).
.. [2] Binder, R. C., Schuder, C. B., "The influence of tubing on pneumatic
   transmission lines", Trans. ASME 1959 (transmission-line theory).
.. [3] White, F. M., Fluid Mechanics, 7th ed., McGraw-Hill 2011, sec. 6.4-6.6
   (Hagen-Poiseuille law, Blasius smooth-pipe correlation f = 0.3164 Re^-0.25,
   valid for 4e3 < Re < 1e5).
.. [4] SAE J1402 (air brake hose) and SAE J844 (nylon air brake tubing):
   bores of the common sizes, see :data:`HOSE_BORE`.
"""

from __future__ import annotations

import math
from typing import Literal, Optional

import numpy as np

from netsim import Component, Parameters, PortSpec, StateSpec, VariableSpec, param
from netsim.gas import B_LAM_DEFAULT, CP_AIR, GAMMA, R_AIR, R_CRIT, orifice_flow

from ._fast import line_end_enthalpy_v, line_rates
from ._piston import cavity_pressure, cavity_temperature
from netsim.units import INCH

__all__ = ["Line", "LineParams", "HOSE_BORE", "MAX_SEGMENTS", "POINTS_PER_WAVELENGTH", "MOMENTUM_UPWIND"]

HOSE_BORE = {"3/8": 0.375 * INCH, "1/2": 0.5 * INCH, "5/8": 0.625 * INCH}
"""Nominal bores [m] of SAE J1402 air brake hose, named by the hose size in
inches (the size is the nominal inside diameter): 3/8 in = 9.5 mm (~10 mm),
1/2 in = 12.7 mm (~13 mm), 5/8 in = 15.9 mm. The ECE R13 coupling-head test
pipe is 13 mm bore (physics.md sec. 10)."""

MAX_SEGMENTS = 400
"""Largest number of segments of a lumped line [-] (beyond it the ODE gets large
and the per-component dense Jacobian block expensive; lower ``f_max``)."""

POINTS_PER_WAVELENGTH = 10.0
"""Segments per wavelength at ``f_max`` when N is chosen automatically [-]."""

_BLASIUS_CROSS = 64.0 / 0.3164  # Re^0.75 at which Blasius equals 64/Re (Re = 1187)
_P_FLOOR = 100.0  # Pa: floor for the density of a node driven to ~0 Pa

MOMENTUM_UPWIND = 0.25
"""Upwind weight of the convective momentum flux rho u^2 A of a node [-]: with
the node's mass flux Fc = (F_i + F_(i+1))/2, the flux is (1 - w) Fc^2/(rho_i A)
(central: the node's mean velocity) plus w Fc u_donor (the donor face's
velocity; continuous where the flow reverses, as both vanish with Fc). Pure central (w = 0) is the most accurate on coarse
ladders but fails (negative densities) on fine ones behind a strong starting
shock; w = 0.25 was the smallest weight that stayed positive for a 790 kPa
start into 1.2 m of 3/8 in hose at 7-112 segments, and puts the steady choked
flow 3.4 % above Fanno at 7 segments against about 7 % fully upwind (assumed from
those exploratory runs; tests/test_line_gasdynamics.py checks 7 and 28 segments)."""

_MODE = {"isothermal": 0, "isentropic": 1, "adiabatic": 2}


Model = Literal["lumped", "lowpass"]
Ends = Literal["flow-flow", "volume-flow", "flow-volume", "volume-volume"]
Thermal = Literal["adiabatic", "isentropic", "isothermal"]

_LUMPED_ONLY = ("f_max", "segments", "viscosity", "turbulent", "thermal", "damping", "entry_loss",
                "unsteady_friction")
_LOWPASS_ONLY = ("tau", "delay", "delay_stages", "cd", "b_lam")


class LineParams(Parameters):
    length: float = param(unit="m", gt=0.0, le=1000.0,
                          doc="Length L of the line (tractor: foot valve to rear axle ~5-10 m; "
                              "tractor-trailer gladhand to trailer axles ~10-15 m)")
    bore: float = param(unit="m", gt=0.0, le=0.1,
                        doc="Inside diameter d; SAE J1402 hose 3/8 in ~ 9.5 mm, 1/2 in ~ 12.7 mm (HOSE_BORE)")
    model: Model = param("lumped", unit="-",
                         doc="'lumped' transmission-line ladder or the seed's 'lowpass' filter (module docstring)")
    ends: Ends = param("flow-flow", unit="-",
                       doc="Port kinds of ends a and b: 'flow' joins a volume (tank, chamber); 'volume' is the "
                           "line's own end compliance and joins a flow element (valve, orifice)")
    thermal: Thermal = param("adiabatic", unit="-",
                             doc="Thermal model of the nodes (lumped): 'adiabatic' (energy balance with the "
                                 "enthalpy carried through the faces; conserves energy, wave speed sqrt(gamma R T)), "
                                 "'isentropic' (T tied to p; the earlier default, not energy-conserving) or "
                                 "'isothermal' (wave speed sqrt(R T), slow processes)")
    pressure: float = param(101325.0, unit="Pa", gt=0.0, le=1e7,
                            doc="Initial absolute pressure along the line (reference P_0 of the isentropic model)")
    temperature: float = param(293.15, unit="K", gt=0.0, le=1000.0,
                               doc="Initial gas temperature (reference T_0 of the isentropic model; sets c for N)")
    f_max: float = param(200.0, unit="Hz", gt=0.0, le=1e5,
                         doc="Highest frequency to be resolved by the lumped ladder; N is chosen so that a "
                             "segment is at most c/(10 f_max) long (assumed default: valve switching in "
                             "3-50 ms puts the brake-signal content below ~100-200 Hz)")
    segments: Optional[int] = param(None, unit="-", ge=1, le=MAX_SEGMENTS,
                                    doc="Number N of pressure nodes (lumped); None chooses it from f_max")
    viscosity: float = param(1.8e-5, unit="Pa s", gt=0.0, le=1e-3,
                             doc="Dynamic viscosity mu of air (1.81e-5 Pa s at 20 C, 1.84e-5 at 25 C; "
                                 "nearly independent of pressure)")
    turbulent: bool = param(True, unit="-",
                            doc="Add the turbulent (Blasius) friction at high Reynolds number; False: laminar only")
    unsteady_friction: bool = param(True, unit="-",
                                    doc="Add the frequency-dependent (unsteady) wall friction, with the thermal "
                                        "boundary layer's loss as an equivalent friction (lumped): two extra states "
                                        "per flow face, a two-term weighting fitted to the exact laminar tube "
                                        "(components._fast.UNSTEADY_M). Steady friction alone damps brake-line "
                                        "modes about five times too little (physics.md sec. 11)")
    damping: float = param(0.1, unit="-", ge=0.0, le=5.0,
                           doc="Numerical damping ratio of the shortest ladder mode (lumped): a damper of time "
                               "constant damping*h/c in parallel with every compliance; damps the ladder's "
                               "spurious ringing behind a step front (0.31 of it at f_max). Default 0.1: the "
                               "smallest tried (0.5, 0.25, 0.1, 0) that keeps a 10 kPa front's 10 % arrival "
                               "within 5 % of the Euler reference at the default resolution (-3.0 %; 0.5 "
                               "gives -8.9 %), the unsteady friction damping the physical modes")
    entry_loss: float = param(0.5, unit="-", ge=0.0, le=10.0,
                              doc="Loss coefficient K of the entry from a volume into the bore (lumped, flow ends), "
                                  "in velocity heads rho u^2/2 on top of the isentropic acceleration: 0.5 a "
                                  "sharp-edged (square) entry, 0.04 a well-rounded one (Idelchik, Handbook of "
                                  "Hydraulic Resistance, diagram 3-1; Crane TP-410 A-29). Assumed default 0.5: "
                                  "brake fittings are square-edged")
    tau: Optional[float] = param(None, unit="s", gt=0.0, le=100.0,
                                 doc="Time constant of the low-pass filter (lowpass); None: the acoustic transit "
                                     "time L/c (assumed: the seed tuned it to data and gives no value)")
    delay: float = param(0.0, unit="s", ge=0.0, le=100.0,
                         doc="Mean transport delay ahead of the filter (lowpass), as a cascade of first-order "
                             "stages; 0: none")
    delay_stages: int = param(4, unit="-", ge=1, le=50,
                              doc="Number n of first-order stages of the delay cascade (each delay/n)")
    cd: float = param(0.8, unit="-", gt=0.0, le=1.0,
                      doc="Discharge coefficient of the bore-area flow element (lowpass); 0.8 as the seed's orifices")
    b_lam: float = param(B_LAM_DEFAULT, unit="-", gt=R_CRIT, lt=1.0,
                         doc="Laminar threshold pressure ratio of the bore-area flow element (lowpass), physics.md sec. 1")


class Line(Component):
    """A pneumatic line with ends ``a`` and ``b``.

    Parameters
    ----------
    name : str
    length : float
        Length L [m].
    bore : float
        Inside diameter d [m] (:data:`HOSE_BORE` for SAE J1402 sizes).
    model : {"lumped", "lowpass"}
        Line model, see below and the module docstring for which to prefer.
    ends : {"flow-flow", "volume-flow", "flow-volume", "volume-volume"}
        Port kinds of ``a`` and ``b``. A ``flow`` end joins a volume port (a
        tank, a chamber, a junction); a ``volume`` end is the line's own end
        node (half a segment of compliance) and joins flow ports (a valve, a
        modulator, an orifice). ``lowpass`` needs ``"flow-flow"``.
    thermal : {"adiabatic", "isentropic", "isothermal"}
        Thermal model of the nodes [-] (lumped), default adiabatic (energy balance).
    pressure : float
        Initial absolute pressure [Pa], default 101325.0.
    temperature : float
        Initial temperature [K], default 293.15.
    f_max : float
        Frequency of interest [Hz], default 200 (lumped, sets N).
    segments : int, optional
        Number N of pressure nodes (lumped), overriding ``f_max``.
    viscosity : float
        Dynamic viscosity of air [Pa s], default 1.8e-5.
    turbulent : bool
        Include the Blasius turbulent friction [-], default True.
    damping : float
        Numerical damping ratio beta of the shortest ladder mode [-], default 0.1 (lumped).
    entry_loss : float
        Entry loss coefficient K [-] at flow ends, default 0.5 (square-edged; lumped).
    unsteady_friction : bool
        Frequency-dependent friction, two states per flow face [-], default True (lumped).
    tau : float, optional
        Filter time constant [s] (lowpass), default L/c.
    delay : float
        Mean transport delay [s] (lowpass), default 0.
    delay_stages : int
        Stages of the delay cascade [-] (lowpass), default 4.
    cd : float
        Discharge coefficient of the bore flow element [-] (lowpass), default 0.8.
    b_lam : float
        Laminar threshold pressure ratio [-] (lowpass), default 0.999.

    Notes
    -----
    **Lumped model** (physics.md sec. 9.1 has the full equations and what
    validates them). Bore area A = pi d^2 / 4. A staggered finite-volume
    ladder of the 1-D Euler equations: N nodes i = 0..N-1 (pressure p_i and,
    for the default energy balance, mass m_i) and N+1 faces j = 0..N (mass
    flows F_j towards b), face j between node j-1 and node j; face 0 is end
    ``a``, face N end ``b``.

    - A *flow* end is a face whose mass flow is a state (``mdot0`` resp.
      ``mdot{N}``) over half a segment; entry and exit conditions apply there.
    - A *volume* end is a node at the very end of the line (half a segment of
      volume); its face flow is the net inflow from the flow elements
      connected to it (not a state).

    The segment length h follows from L = (N - n_vol / 2) h, n_vol the number
    of volume ends, so that the node volumes V_i = A h w_i (w_i = 1 or 1/2)
    sum to A L. Nodes, ``thermal="adiabatic"``:
    dm_i/dt = F_i - F_{i+1}, dp_i/dt = (gamma - 1)(H_i - H_{i+1})/V_i with the
    face enthalpy flows H_j = F_j (c_p T_up + u_j^2/2) (T_i = p_i V_i/(m_i R));
    ``isothermal``: dp_i/dt = R T_0 (F_i - F_{i+1})/V_i; ``isentropic``: the
    node's state is its mass, dm_i/dt = F_i - F_{i+1}, and
    p_i = P_0 (m_i/(V_i rho_0))^gamma, rho_0 = P_0/(R T_0) (the seed's
    dp_i/dt = gamma R T_i (F_i - F_{i+1})/V_i in exact arithmetic, with the
    line's mass linear in the states: a closed network keeps it to
    round-off; the node pressures are the output variables ``p{i}``). Inner faces:

    .. math:: \\frac{dF_j}{dt} = \\frac{A}{h}\\Big(\\tilde p_{j-1} - \\tilde p_j
        + \\frac{I_{j-1} - I_j}{A} - \\Delta p_{f,j} - \\Delta p_{u,j}\\Big)

    with the nodes' momentum fluxes I_i = rho_i u_i^2 A (a quarter upwind,
    :data:`MOMENTUM_UPWIND`), which make the line choke; steady friction
    Delta p_f = (128 mu l/(pi d^4)) (F/rho) sqrt(1 + (Re^{3/4}/202.3)^2)
    (the smooth laminar/Blasius blend), and the unsteady friction
    Delta p_u = r_lam (z_1 + z_2)/(2 rho) with dz_k/dt = m_k dF/dt - n_k (nu/R^2) z_k
    (:data:`components._fast.UNSTEADY_M`, fitted to the exact laminar tube
    with viscous and thermal boundary layers). At a flow end the gas enters
    from a volume isentropically to the entry plane's static pressure (at
    most to M = 1) with a loss ``entry_loss`` rho u^2/2, and leaves as a jet
    at the volume's pressure or, below it, at the critical pressure of the
    end node's stagnation state (a choked exit).

    Choice of N: a lumped ladder has the dispersion relation
    omega = (2c/h) sin(kh/2). With ``segments`` unset, N is the smallest
    number giving h <= c / (10 f_max) (10 segments per wavelength at f_max).
    A 10 m line at 293 K with f_max = 200 Hz gets N = 59.

    Numerical damping: the faces see p_i + tau_d dp_i/dt instead of p_i (a
    Kelvin-Voigt damper in parallel with each compliance, tau_d = beta h / c,
    beta = ``damping``): a harmonic wave of angular frequency omega is damped
    with ratio omega tau_d / 2, i.e. beta for the shortest ladder mode. Mass
    and steady states are untouched. ``damping=0`` gives the plain ladder.

    Jacobian: the line declares its banded pattern (``internal_sparsity``,
    ``port_states``, ``feedthrough``), so the solver's band stays a few states
    wide however many segments the line has.

    **Low-pass model.** No volume. The virtual pressure p_f follows the
    pressure p_a of the node at ``a``:

    .. math:: \\tau \\frac{dp_f}{dt} = p_{in} - p_f,

    with p_in = p_a, or, with ``delay`` > 0, the output of n first-order
    stages ``p_d0 .. p_d{n-1}`` of time constant delay/n each
    (d p_dk/dt = (p_d{k-1} - p_dk) n / delay, p_d{-1} = p_a): a cascade with
    the same total mean delay as a pure transport delay (its impulse response
    is the Erlang density of mean ``delay`` and standard deviation
    delay/sqrt(n), tending to the pure delay as n grows). The mass flow
    from p_f (at the temperature of node a) to node b is the orifice law of
    :func:`netsim.gas.orifice_mass_flow` with effective area cd * A, and the
    same flow is drawn from node a, so mass and energy are conserved. For
    constant p_a and no delay, p_f(t) = p_a + (p_f(0) - p_a) exp(-t/tau).

    **Ports** ``a`` and ``b``, kinds per ``ends``.
    **States** lumped: ``p0 .. p{N-1}`` [Pa] (isentropic: ``m0 .. m{N-1}`` [kg]
    instead; adiabatic: both), ``mdot{j}`` [kg/s] for every
    face that is a state (j = 1..N-1, plus 0 and N at flow ends);
    lowpass: ``p_d0 .. p_d{n-1}`` (if delay > 0) and ``p_f`` [Pa].
    **Variables** ``mdot_a`` (flow into the line at a), ``mdot_b`` (flow out of
    the line at b) [kg/s], ``p_a``, ``p_b`` [Pa] (pressures at the two ends),
    ``mass`` [kg] (air in the line; 0 for lowpass), ``p_f`` [Pa] (lowpass),
    ``p0 .. p{N-1}`` [Pa] (isentropic lumped: the node pressures).
    No inputs.

    Examples
    --------
    >>> ln = Line("hose", length=10.0, bore=HOSE_BORE["1/2"])
    >>> ln.n_segments, [s.name for s in ln.state_specs()][:3]
    (59, ['p0', 'p1', 'p2'])
    >>> [(p.name, p.kind) for p in Line("x", length=2.0, bore=0.01, ends="volume-flow").port_specs()]
    [('a', 'volume'), ('b', 'flow')]
    """

    Params = LineParams

    def __init__(self, name: str, length: float, bore: float, model: Model = "lumped", **kw):
        super().__init__(name, length=length, bore=bore, model=model, **kw)

    # ------------------------------------------------------------ checks
    def check(self):
        p = self.params
        given = p.model_fields_set
        if p.model == "lumped":
            wrong = [k for k in _LOWPASS_ONLY if k in given]
            if wrong:
                self.fail(f"{', '.join(wrong)} only apply to model='lowpass' (this line is 'lumped')")
        else:
            wrong = [k for k in _LUMPED_ONLY if k in given]
            if wrong:
                self.fail(f"{', '.join(wrong)} only apply to model='lumped' (this line is 'lowpass')")
            if p.ends != "flow-flow":
                self.fail(f"model='lowpass' has no volume of its own, so ends must be 'flow-flow', not {p.ends!r}; "
                          "use model='lumped' to join flow elements directly")
            if "delay_stages" in given and p.delay == 0.0:
                self.fail("delay_stages is set but delay = 0 s; give a delay > 0 or drop delay_stages")
        if p.bore > p.length:
            self.fail(f"bore ({p.bore} m) is larger than the length ({p.length} m); check the units (m)")
        self._n = self._choose_segments() if p.model == "lumped" else 0

    @property
    def n_vol_ends(self) -> int:
        """Number of ends of kind ``volume`` (0, 1 or 2)."""
        return self.params.ends.split("-").count("volume")

    @property
    def wave_speed(self) -> float:
        """Speed of sound sqrt(k R T_0) of the line's gas at its initial temperature [m/s]
        (k = gamma, or 1 for an isothermal lumped line)."""
        p = self.params
        k = 1.0 if (p.model == "lumped" and p.thermal == "isothermal") else GAMMA
        return math.sqrt(k * R_AIR * p.temperature)

    @property
    def transit_time(self) -> float:
        """Acoustic transit time L / c [s]."""
        return self.params.length / self.wave_speed

    @property
    def n_segments(self) -> int:
        """Number N of pressure nodes of the lumped ladder (0 for lowpass)."""
        return self._n

    @property
    def segment_length(self) -> float:
        """Segment length h = L / (N - n_vol/2) [m] (lumped)."""
        return self.params.length / (self._n - 0.5 * self.n_vol_ends)

    @property
    def tau_effective(self) -> float:
        """Filter time constant [s]: ``tau``, or L/c when not given (lowpass)."""
        return self.params.tau if self.params.tau is not None else self.transit_time

    def _choose_segments(self) -> int:
        p = self.params
        nv = self.n_vol_ends
        if p.segments is not None:
            if nv == 2 and p.segments < 2:
                self.fail("ends='volume-volume' needs segments >= 2 (one node at each end)")
            return int(p.segments)
        h_max = self.wave_speed / (POINTS_PER_WAVELENGTH * p.f_max)
        n = max(int(math.ceil(p.length / h_max - 1e-9 + 0.5 * nv)), 2 if nv == 2 else 1)
        if n > MAX_SEGMENTS:
            self.fail(f"f_max = {p.f_max:g} Hz needs {n} segments for a {p.length:g} m line "
                      f"(more than {MAX_SEGMENTS}); lower f_max or give segments=")
        return n

    # ------------------------------------------------------------ declarations
    def port_specs(self):
        ka, kb = self.params.ends.split("-")
        doc = {"flow": "joins a volume port (tank, chamber, junction)",
               "volume": "the line's end node; joins flow ports (valve, orifice)"}
        return (PortSpec("a", ka, "end a: " + doc[ka]), PortSpec("b", kb, "end b: " + doc[kb]))

    def _faces(self) -> list[int]:
        """Indices j of the faces whose mass flow is a state."""
        ka, kb = self.params.ends.split("-")
        n = self._n
        faces = list(range(1, n))
        if ka == "flow":
            faces.insert(0, 0)
        if kb == "flow":
            faces.append(n)
        return faces

    def state_specs(self):
        p = self.params
        if p.model == "lowpass":
            s = ()
            if p.delay > 0.0:
                s = tuple(StateSpec(f"p_d{k}", "Pa", f"output of delay stage {k}", scale=1e5)
                          for k in range(p.delay_stages))
            return s + (StateSpec("p_f", "Pa", "filtered (virtual) inlet pressure", scale=1e5),)
        A = 0.25 * math.pi * p.bore**2
        # nominal mass flow: choked flow of the bore at 1 bar (atol of a flow state)
        m_scale = 0.0404 * 1e5 * A / math.sqrt(p.temperature)
        m0 = 1e5 * A * self.segment_length / (R_AIR * p.temperature)
        masses = tuple(StateSpec(f"m{i}", "kg", f"mass of air in node {i}", scale=m0) for i in range(self._n))
        if p.thermal == "isentropic":  # the mass is the state (netsim.gas.mass_is_state)
            nodes = masses
        else:
            nodes = tuple(StateSpec(f"p{i}", "Pa", f"pressure of node {i}", scale=1e5) for i in range(self._n))
        if p.thermal == "adiabatic":
            nodes += masses
        faces = tuple(StateSpec(f"mdot{j}", "kg/s", f"mass flow through face {j} (towards b)", scale=m_scale)
                      for j in self._faces())
        if p.unsteady_friction:
            for k in (1, 2):
                faces += tuple(StateSpec(f"z{k}_{j}", "kg/s", f"unsteady-friction state {k} of face {j} "
                                                               "(Trikha term; kg/s of equivalent flow)", scale=m_scale)
                               for j in self._faces())
        return nodes + faces

    def variable_specs(self):
        v = (VariableSpec("mdot_a", "kg/s", "mass flow into the line at end a"),
             VariableSpec("mdot_b", "kg/s", "mass flow out of the line at end b"),
             VariableSpec("p_a", "Pa", "pressure at end a"),
             VariableSpec("p_b", "Pa", "pressure at end b"),
             VariableSpec("mass", "kg", "mass of air in the line (0 for lowpass)"))
        if self.params.model == "lowpass":
            v += (VariableSpec("p_f", "Pa", "filtered (virtual) inlet pressure"),)
        elif self.params.thermal == "isentropic":  # the node pressures, where the masses are the states
            v += tuple(VariableSpec(f"p{i}", "Pa", f"pressure of node {i}") for i in range(self._n))
        return v

    def mass_volume(self, name, states):
        """Node i's pressure ``"p{i}"`` from its mass ``"m{i}"`` on an isentropic
        lumped line (:meth:`netsim.Component.mass_volume`)."""
        p = self.params
        if p.model != "lumped" or p.thermal != "isentropic" or not name.startswith("p") or not name[1:].isdigit():
            return None
        i = int(name[1:])
        if i >= self._n:
            return None
        return f"m{i}", "isentropic", self.node_volumes()[i], p.pressure, p.temperature

    # ------------------------------------------------------------ Jacobian structure
    def _n_node_states(self) -> int:
        return 2 * self._n if self.params.thermal == "adiabatic" else self._n

    def _index(self):
        """Positions in ``state_specs()`` order of the state faces: face j -> n_node_states + k."""
        base = self._n_node_states()
        return {j: base + k for k, j in enumerate(self._faces())}

    def _positions(self) -> np.ndarray:
        """Position along the ladder of every state, in node units: node i (its
        pressure and mass) at i, face j at j - 1/2."""
        n = self._n
        pos = [float(i) for i in range(n)]
        if self.params.thermal == "adiabatic":
            pos += [float(i) for i in range(n)]
        pos += [j - 0.5 for j in self._faces()] * (3 if self.params.unsteady_friction else 1)
        return np.array(pos)

    def _kinds(self) -> np.ndarray:
        """Kind of every state, in ``state_specs()`` order: 0 node (pressure,
        mass), 1 face flow, 2 unsteady-friction state."""
        nf = len(self._faces())
        k = [0] * self._n_node_states() + [1] * nf
        if self.params.unsteady_friction:
            k += [2] * (2 * nf)
        return np.array(k)

    def internal_sparsity(self):
        """Banded pattern of the lumped ladder (None, dense, for lowpass).

        With positions in node units (node i at i, face j at j - 1/2): a node's
        rates read its two faces' flows (distance 1/2) and, through the face
        densities and upwind temperatures, the nodes beside it (distance 1); a
        face's flow and its unsteady-friction states read the pressures,
        (damped) pressure rates and momentum fluxes of the two nodes beside it,
        which read their own faces' flows and neighbours (nodes within 1.5,
        flows within 1), and the face's own friction states."""
        if self.params.model == "lowpass":
            return None
        pos = self._positions()
        kind = self._kinds()
        d = np.abs(pos[:, None] - pos[None, :])
        node_row = (kind == 0)[:, None]
        col_node, col_flow, col_z = ((kind == k)[None, :] for k in (0, 1, 2))
        from_node = (col_node & (d <= 1.0)) | (col_flow & (d <= 0.5))
        from_face = (col_node & (d <= 1.5)) | (col_flow & (d <= 1.0)) | (col_z & (d == 0.0))
        return np.where(node_row, from_node, from_face)

    def port_states(self, port):
        """States touching end ``port``: the end node (pressure, mass: its
        temperature and density set the outflowing enthalpy, and at a volume
        end the port's state) and the flows and friction states of the faces
        beside it (at a flow end the end face, whose flow is the port's; the
        next face sees the end node's damped pressure and momentum flux)."""
        if self.params.model == "lowpass":
            return None
        pos = self._positions()
        kind = self._kinds()
        end = 0.0 if port == "a" else self._n - 1.0
        d = np.abs(pos - end)
        return [int(k) for k in np.flatnonzero(((kind == 0) & (d == 0.0)) | ((kind > 0) & (d <= 0.5)))]

    def feedthrough(self, port):
        """The lumped line's end flows are states: no direct dependence on the
        other end's node. The lowpass flow depends on both ends' nodes."""
        if self.params.model == "lowpass":
            return super().feedthrough(port)
        return ()

    def node_volumes(self) -> np.ndarray:
        """Volumes V_i = A h w_i of the lumped nodes [m^3] (w_i = 1/2 at a volume
        end, else 1; they sum to A L)."""
        q = self.params
        w = np.ones(self._n)
        ka, kb = q.ends.split("-")
        if ka == "volume":
            w[0] -= 0.5
        if kb == "volume":
            w[-1] -= 0.5
        return 0.25 * math.pi * q.bore**2 * self.segment_length * w

    def initial_state(self):
        p = self.params
        x = {s.name: (p.pressure if s.unit == "Pa" else 0.0) for s in self.state_specs()}
        if p.model == "lumped" and p.thermal in ("adiabatic", "isentropic"):
            for i, V in enumerate(self.node_volumes()):
                x[f"m{i}"] = p.pressure * V / (R_AIR * p.temperature)
        return x

    # ------------------------------------------------------------ kernels
    @classmethod
    def prepare(cls, g):
        c0 = g.components[0]
        q = g.p
        q["A"] = 0.25 * np.pi * q.bore**2
        g.opt["flow_a"], g.opt["flow_b"] = (k == "flow" for k in g.opt.ends.split("-"))
        if g.opt.model == "lowpass":
            q["tau_eff"] = np.array([c.tau_effective for c in g.components])
            q["cda"] = q.cd * q.A
            g.opt["n_delay"] = int(c0.params.delay_stages) if c0.params.delay > 0.0 else 0
            if g.opt.n_delay:
                q["tau_stage"] = q.delay / g.opt.n_delay
            return
        n = c0.n_segments
        g.opt["N"] = n
        g.opt["mode"] = float(_MODE[g.opt.thermal])
        g.opt["n_node_states"] = 2 * n if g.opt.thermal == "adiabatic" else n
        faces = c0._faces()
        assert faces == list(range(faces[0], faces[-1] + 1))  # a contiguous range of faces
        g.opt["face_slice"] = slice(faces[0], faces[-1] + 1)
        g.opt["p_names"] = tuple(f"p{i}" for i in range(n)) if g.opt.thermal != "isentropic" else ()
        g.opt["m_names"] = tuple(f"m{i}" for i in range(n)) if g.opt.thermal != "isothermal" else ()
        g.opt["f_names"] = tuple(f"mdot{j}" for j in faces)
        g.opt["z_names"] = (tuple(f"z{k}_{j}" for k in (1, 2) for j in faces) if g.opt.unsteady_friction else ())
        h = np.array([c.segment_length for c in g.components])
        lw = np.ones(n + 1)
        if g.opt.flow_a:
            lw[0] = 0.5
        if g.opt.flow_b:
            lw[n] = 0.5
        q["V"] = np.array([c.node_volumes() for c in g.components])   # (n_inst, N)
        ell = h[:, None] * lw[None, :]                                  # (n_inst, N+1)
        A_ell = q.A[:, None] / ell
        r_lam = 128.0 * q.viscosity[:, None] * ell / (np.pi * q.bore[:, None] ** 4)
        q["re_per_mdot"] = 4.0 / (np.pi * q.bore * q.viscosity)
        q["mu_r2"] = q.viscosity / (0.5 * q.bore) ** 2
        q["A_ell_f"] = np.ascontiguousarray(A_ell[:, g.opt.face_slice])
        q["r_lam_f"] = np.ascontiguousarray(r_lam[:, g.opt.face_slice])
        q["tau_d"] = q.damping * h / np.array([c.wave_speed for c in g.components])
        g.opt["damped"] = bool(np.any(q.tau_d > 0.0))

    @classmethod
    def compiled(cls, g):
        """The compiled whole-network kernel of this exact class
        (:mod:`components._compiled_flow`), or None."""
        from . import _compiled_flow

        if not _compiled_flow.same_kernels(g.cls, Line):
            return None
        return _compiled_flow.line(g)

    @staticmethod
    def _block(x, start, names):
        """States ``names`` (positions ``start ..`` of the group's state-major
        block) as one ``(..., n_inst, len(names))`` array: a view in an
        assembled evaluation (:meth:`netsim.assembly.StateDict.block`), a
        stacked copy for a plain dict."""
        if hasattr(x, "block"):
            return x.block(start, start + len(names))
        return np.stack([x[s] for s in names], axis=-1)

    @classmethod
    def _nodes(cls, g, x):
        """Node pressures, masses (adiabatic; else the pressures again, unread)
        and temperatures, shape (..., n_inst, N) (computed once per evaluation:
        cached in the evaluation's state dict ``x``)."""
        memo = getattr(x, "memo", None)
        if memo is not None:
            return memo("line_nodes", cls._compute_nodes, g, x)
        return cls._compute_nodes(g, x)

    @classmethod
    def _compute_nodes(cls, g, x):
        if g.opt.thermal == "isentropic":  # the masses are the states
            m = cls._block(x, 0, g.opt.m_names)
            p = cavity_pressure("isentropic", m, g.p.V, g.p.pressure[:, None], g.p.temperature[:, None])
        else:
            p = cls._block(x, 0, g.opt.p_names)
            m = cls._block(x, g.opt.N, g.opt.m_names) if g.opt.m_names else p
        T = cavity_temperature(g.opt.thermal, p, m if g.opt.m_names else None, g.p.V, g.p.pressure[:, None],
                               g.p.temperature[:, None])
        return p, m, T

    @classmethod
    def node_state(cls, g, x, u):
        if g.opt.model == "lowpass":
            return {}, {}
        p, _, T = cls._nodes(g, x)
        P, Tn = {}, {}
        if not g.opt.flow_a:
            P["a"], Tn["a"] = p[..., 0], T[..., 0]
        if not g.opt.flow_b:
            P["b"], Tn["b"] = p[..., -1], T[..., -1]
        return P, Tn

    @classmethod
    def _lowpass_flow(cls, g, x, P, T):
        """The bore orifice driven by the filtered pressure ``p_f``, limited by
        the flow the ends' own pressures allow: zero when the two disagree in
        direction, at most the bore's flow from ``P_a`` (so the line never
        pumps air against the pressure difference, and stops as its source
        empties: that flow vanishes with the upstream pressure)."""
        mf, Hf = orifice_flow(x["p_f"], T["a"], P["b"], T["b"], g.p.cda, g.p.b_lam)
        m0, H0 = orifice_flow(P["a"], T["a"], P["b"], T["b"], g.p.cda, g.p.b_lam)
        same = mf * m0 > 0.0
        own = np.abs(mf) <= np.abs(m0)
        m = np.where(same, np.where(own, mf, m0), 0.0)
        H = np.where(same, np.where(own, Hf, H0), 0.0)
        return m, H

    @classmethod
    def port_flows(cls, g, x, u, P, T):
        if g.opt.model == "lowpass":
            m, H = cls._lowpass_flow(g, x, P, T)
            return {"a": m, "b": -m}, {"a": H, "b": -H}
        if not (g.opt.flow_a or g.opt.flow_b):
            return {}, {}
        p, _, Tn = cls._nodes(g, x)
        m, H = {}, {}
        if g.opt.flow_a:
            ma = x["mdot0"]
            m["a"] = ma
            H["a"] = line_end_enthalpy_v(ma, T["a"], p[..., 0], Tn[..., 0], g.p.A, _P_FLOOR)
        if g.opt.flow_b:
            mb = x[f"mdot{g.opt.N}"]
            m["b"] = -mb
            H["b"] = line_end_enthalpy_v(-mb, T["b"], p[..., -1], Tn[..., -1], g.p.A, _P_FLOOR)
        return m, H

    @classmethod
    def _face_flows(cls, g, x, m):
        """Mass flows through all faces 0..N, shape (..., n_inst, N+1)."""
        N = g.opt.N
        Fs = cls._block(x, g.opt.n_node_states, g.opt.f_names)
        if g.opt.flow_a and g.opt.flow_b:
            return Fs
        F = np.empty(Fs.shape[:-1] + (N + 1,))
        f0, f1 = g.opt.face_slice.start, g.opt.face_slice.stop
        F[..., f0:f1] = Fs
        if not g.opt.flow_a:
            F[..., 0] = m["a"]
        if not g.opt.flow_b:
            F[..., N] = -m["b"]
        return F

    @classmethod
    def derivatives(cls, g, x, u, P, T, m, H):
        if g.opt.model == "lowpass":
            d = {}
            src = P["a"]
            for k in range(g.opt.n_delay):
                d[f"p_d{k}"] = (src - x[f"p_d{k}"]) / g.p.tau_stage
                src = x[f"p_d{k}"]
            d["p_f"] = (src - x["p_f"]) / g.p.tau_eff
            return d
        p, mn, _ = cls._nodes(g, x)
        F = cls._face_flows(g, x, m)
        zero = np.zeros(p.shape[:-1])
        Ha = H.get("a", zero) if not g.opt.flow_a else zero
        Hb = H.get("b", zero) if not g.opt.flow_b else zero
        if g.opt.z_names:
            z = cls._block(x, g.opt.n_node_states + len(g.opt.f_names), g.opt.z_names)
        else:
            z = np.zeros(p.shape[:-1] + (0,))
        return cls._rates(g, p, mn, F, z, P, T, Ha, Hb)

    @classmethod
    def _rates(cls, g, p, mn, F, z, P, T, Ha, Hb):
        """The lumped derivatives by :func:`components._fast.line_rates`, the
        single source of the line's equations (shared with the compiled
        whole-network kernel)."""
        q = g.p
        lead = p.shape[:-2]
        n, N = p.shape[-2:]
        fs = g.opt.face_slice
        ns = g.opt.n_node_states + (fs.stop - fs.start) + len(g.opt.z_names)

        B = int(np.prod(lead, dtype=np.int64)) if lead else 1

        def b3(a):  # (B, rows, n); B explicit: an empty block (no unsteady-friction states) has no -1 to infer
            return np.array(np.broadcast_to(a, lead + a.shape[-2:]).reshape((B,) + a.shape[-2:]), order="C")

        def b2(a):
            return np.array(np.broadcast_to(a, lead + (n,)).reshape(B, n), order="C")

        out = np.empty((B, n, ns))
        line_rates(b3(p), b3(mn), b3(F), b3(z), b2(P["a"]), b2(P["b"]), b2(T["a"]), b2(T["b"]), b2(Ha), b2(Hb),
                   g.opt.mode, q.V, q.tau_d, q.A_ell_f, q.r_lam_f, q.re_per_mdot, q.A, q.entry_loss,
                   MOMENTUM_UPWIND, fs.start, fs.stop, bool(g.opt.flow_a), bool(g.opt.flow_b), g.opt.damped,
                   bool(g.opt.turbulent), bool(g.opt.unsteady_friction), q.mu_r2, _P_FLOOR, _BLASIUS_CROSS, q.pressure, q.temperature, out)
        if not lead:
            return out[0].T
        return out.reshape(lead + (n, ns)).swapaxes(-1, -2)

    @classmethod
    def outputs(cls, g, x, u, P, T, m, H):
        if g.opt.model == "lowpass":
            mab, _ = cls._lowpass_flow(g, x, P, T)
            return {"mdot_a": mab, "mdot_b": mab, "p_a": P["a"], "p_b": P["b"],
                    "mass": np.zeros_like(mab), "p_f": x["p_f"]}
        p, mn, Tn = cls._nodes(g, x)
        F = cls._face_flows(g, x, m)
        if g.opt.m_names:
            mass = np.sum(mn, axis=-1)
        else:
            mass = np.sum(p * g.p.V / (R_AIR * Tn), axis=-1)
        out = {"mdot_a": F[..., 0], "mdot_b": F[..., -1], "p_a": P["a"], "p_b": P["b"], "mass": mass}
        if not g.opt.p_names:  # isentropic: the node pressures
            out.update({f"p{i}": p[..., i] for i in range(g.opt.N)})
        return out
