"""simulate(method="Rosenbrock23"): whole segments in compiled code (issue 6).

The method is the L-stable Rosenbrock 2(3) pair of Shampine and Reichelt
(MATLAB's ode23s) run by ``components._compiled.rosenbrock23`` on the
compiled whole-network right-hand side; it must reproduce a closed form and
CVODE's trajectories to within the tolerances asked for.
"""

import math

import numpy as np
import pytest

import netsim
from components import Atmosphere, Orifice, Reservoir
from layouts import seed_rig
from netsim.gas import GAMMA as G
from netsim.gas import R_AIR as R
from netsim.signals import Ramp, Schedule

FC = math.sqrt(G / 2.0 * (2.0 / (G + 1.0)) ** ((G + 1.0) / (G - 1.0)))
RC = (2.0 / (G + 1.0)) ** (G / (G - 1.0))


def test_adiabatic_choked_blowdown_closed_form():
    """Rigid 5 L tank at 951 kPa, 298 K, adiabatic, blowing down through a
    choked orifice (Cd a = 0.8 x 20 mm^2) to the atmosphere. As derived in
    tests/test_closed_form.py::test_adiabatic_choked_blowdown, while choked

        P(t) = P0 (1 + n K t)^(-1/n),  K = gamma Cd a f_c sqrt(2 R T0) / V,
        n = (gamma - 1) / (2 gamma).

    At rtol = atol = 1e-8 the Rosenbrock run matches it to 1e-6 relative over
    the choked part (the CVODE test asks 1e-5 at 1e-10)."""
    V, A, CD, P0, T0 = 5e-3, 20e-6, 0.8, 951e3, 298.0
    net = netsim.Network("blowdown")
    net.add(Reservoir("tank", volume=V, pressure=P0, temperature=T0, thermal="adiabatic"))
    net.add(Orifice("hole", area=A, cd=CD))
    net.add(Atmosphere("atm"))
    net.connect("tank.port", "hole.a")
    net.connect("hole.b", "atm.port")
    res = net.simulate(t_end=1.5, output_step=1e-3, rtol=1e-8, atol=1e-8, method="Rosenbrock23")
    K = G * CD * A * FC * math.sqrt(2 * R * T0) / V
    n = (G - 1) / (2 * G)
    ok = res["tank.p"] > 101325.0 / RC
    assert ok.sum() > 1000
    p_cf = P0 * (1.0 + n * K * res.time) ** (-1.0 / n)
    err = float(np.max(np.abs(res["tank.p"][ok] / p_cf[ok] - 1.0)))
    assert err < 1e-6, err


@pytest.mark.parametrize("scenario", sorted(seed_rig.SCENARIOS))
def test_seed_rig_scenarios_match_cvode(scenario):
    """Every seed-rig scenario (full apply, pulsed build, full exhaust,
    exhaust/build) at the default tolerances (rtol = atol = 1e-6): chamber
    pressure within 2e-5 of 1 MPa and stroke within 1e-5 m of CVODE's at every
    sample (both integrators' own errors are of order 1e-6 relative)."""
    sc = seed_rig.SCENARIOS[scenario]
    net = seed_rig.build(**sc["build"])
    ref = net.simulate(t_end=sc["t_end"], inputs=sc["inputs"])
    ros = net.simulate(t_end=sc["t_end"], inputs=sc["inputs"], method="Rosenbrock23")
    assert ros.stats["segments"] == ref.stats["segments"]
    np.testing.assert_array_equal(ros.time, ref.time)
    assert np.max(np.abs(ros["chamber.p"] - ref["chamber.p"])) < 20.0
    assert np.max(np.abs(ros["chamber.x"] - ref["chamber.x"])) < 1e-5


def test_abs_cycling_matches_cvode():
    """2 s of build/hold/exhaust every 20 ms (100 segments): the saw-tooth of
    the chamber pressure agrees with CVODE's to 20 Pa everywhere, i.e. no
    error accumulates over the restarts."""
    k = 100
    cmd = Schedule([(i * 0.02, (1.0, 0.0, -1.0)[i % 3]) for i in range(k)])
    net = seed_rig.build()
    ref = net.simulate(t_end=2.0, inputs={"mod.command": cmd})
    ros = net.simulate(t_end=2.0, inputs={"mod.command": cmd}, method="Rosenbrock23")
    assert np.max(np.abs(ros["chamber.p"] - ref["chamber.p"])) < 20.0
    assert ros.stats["rhs_calls"] > 0 and ros.stats["njev"] > 0


def test_rosenbrock_errors():
    """A network with a component outside the compiled set, and a continuous
    (ramp) input, are refused with a message naming the reason."""
    net = netsim.Network("jobson")  # a Jobson-discharge orifice has no compiled kernel
    net.add(Reservoir("tank", volume=1e-3, pressure=5e5))
    net.add(Orifice("o", area=1e-6, discharge="jobson"))
    net.add(Atmosphere("atm"))
    net.connect("tank.port", "o.a")
    net.connect("o.b", "atm.port")
    with pytest.raises(netsim.InputError, match="compiled kernels"):
        net.simulate(t_end=0.01, method="Rosenbrock23")
    rig = seed_rig.build()
    with pytest.raises(netsim.InputError, match="piecewise-constant"):
        rig.simulate(t_end=0.01, method="Rosenbrock23", inputs={"supply.pressure": Ramp(0.0, 0.005, 9e5, 9.5e5)})


def test_rosenbrock_failure_is_reported():
    """A step budget too small for the run stops the compiled integrator with
    status -1 and the number of valid output rows, which the solver turns into
    a truncated segment marked failed (so ``simulate`` raises a SolverError at
    the last good time, not a silently cut result)."""
    import components._compiled as cc

    net = seed_rig.build()
    integ = net.assemble().compiled_integrator()
    asm = net.assemble()
    t_out = np.linspace(0.0, 0.1, 101)
    Y, status, nf, nj, h, done = integ(asm.x0, asm.u0, 0.0, t_out, 1e-6, 1e-6 * asm.state_scale,
                                       asm.state_scale, np.inf, 1e-6, max_steps=5)
    assert status == -1 and 0 < done < t_out.size and np.all(np.isfinite(Y[:done]))
    assert cc.JAC_REUSE >= 1
