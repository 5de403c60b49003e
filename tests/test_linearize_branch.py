"""Linearization on a branch of a non-smooth model (``branch="apply"``).

A lapped brake valve has no small-signal gain: inside its dead band (poppet
preload plus Coulomb friction) a small control change moves nothing. The
apply branch is the model of the valve *while it meters*: the inlet lift and
the poppet contact continue linearly through the crack point, the exhaust is
shut, and the piston slides (its Coulomb force is a constant and drops out of
the Jacobian). Its equilibrium is the point a slow application ends at.
"""

import sys
import warnings
from pathlib import Path

import control as ct
import numpy as np
import pytest

import netsim
from netsim import analysis
from netsim.signals import Step

sys.path.insert(0, str(Path(__file__).parent))
from test_linearize import bleed  # noqa: E402
from test_relay_valve import A_P, BAND, CRACK, rig  # noqa: E402

K_SPRING, K_SEAT, F_V0 = 1.0e4, 1.0e6, 20.0   # RelayValveParams defaults
P_CONTROL = 400e3


def test_apply_branch_equilibrium_is_the_sliding_balance():
    """Closed form of the apply-branch equilibrium of the relay valve.

    On the branch the inlet lift is ``y = (k_c d - F_v0)/(k_c + k_v)`` with
    ``d = x - x_e`` the poppet compression; no flow needs ``y = 0``, so
    ``d = F_v0 / k_c`` and the poppet pushes back with ``F_v0``. The piston
    balance with sliding friction (``+mu_c``, moving down) is
    ``A_p dP = F_0 + k (x_e + d) + F_v0 + mu_c`` and, with the crack-pressure
    definition ``A_p P_crack = F_0 + k x_e + F_v0 + mu_c``,
    ``dP = P_crack + k F_v0 / (k_c A_p) = 27579.0 + 52.0 = 27631.0 Pa``.
    The quasi-static slope of delivery on control is 1, so the DC gain of the
    branch model from the control pressure to the chamber is 1. The full
    model's residual at that point is zero too: every seat is shut (at its
    edge) and the friction holds the piston exactly at its breakaway force.
    """
    net = rig(load="chamber")
    op = net.operating_point(inputs={"ctl_rv.pressure": P_CONTROL}, branch="apply")
    assert op.converged and op.branch == "apply"
    dp = op["rv.p_control"] - op["rv.p_delivery"]
    assert dp == pytest.approx(CRACK + K_SPRING * F_V0 / (K_SEAT * A_P), rel=1e-9)
    assert op["ch_rv.p"] == pytest.approx(P_CONTROL - dp, rel=1e-9)
    assert op.is_equilibrium(1e-8)                 # of the full, non-smooth model
    with warnings.catch_warnings():
        warnings.simplefilter("error", netsim.LinearizationWarning)
        lin = net.linearize(["ctl_rv.pressure"], ["ch_rv.p"], at=op)   # branch taken from op
    assert lin.branch == "apply" and set(lin.frozen) == {"rv"}
    assert analysis.dc_gain(lin)[0, 0] == pytest.approx(1.0, abs=1e-5)
    # stable, apart from the stuck chamber's position: a zero eigenvalue the input cannot excite
    ev = np.sort_complex(np.linalg.eigvals(lin.A))
    assert np.sum(np.abs(ev) < 1e-6) == 1 and np.all(ev[np.abs(ev) >= 1e-6].real < 0)


def test_full_model_at_the_lapped_point_is_flagged():
    """Without the branch, the same point gives one-sided slopes that differ
    (the inlet seat at its edge, the piston at its breakaway force), and the
    warning says so: the central difference averages a zero and a non-zero slope."""
    net = rig(load="chamber")
    op = net.operating_point(inputs={"ctl_rv.pressure": P_CONTROL}, branch="apply")
    with pytest.warns(netsim.LinearizationWarning, match="one-sided slopes differ"):
        lin = net.linearize(["ctl_rv.pressure"], ["ch_rv.p"], at=op, branch=None)
    assert lin.branch is None


def test_apply_branch_matches_nonlinear_step_until_the_piston_stops():
    """A small control step from the apply-branch point, against the full model.

    The step is 0.1 % (400 Pa): the dome is fed through a 10 mm^2 pilot
    orifice at zero flow, whose law is laminar (linear) only for pressure
    ratios above b_lam = 0.999, i.e. within (1 - b_lam) p = 400 Pa; a larger
    step meets the square-root law and no linear model holds. The branch is
    exact while the relay piston slides down (inlet opening, friction
    +mu_c); when it comes to rest at its largest lift, static friction holds
    it there with the inlet open, while the branch model lets it slide back.
    Afterwards the inlet shuts only at ``dP = P_crack - 2 mu_c/A_p`` so the
    delivery settles above the branch's answer, by at most the hysteresis
    band ``(F_v0 + 2 mu_c)/A_p`` (9.36 kPa).
    """
    net = rig(load="chamber")
    op = net.operating_point(inputs={"ctl_rv.pressure": P_CONTROL}, branch="apply")
    lin = net.linearize(["ctl_rv.pressure"], ["ch_rv.p", "rv.x"], at=op)
    du = 0.001 * P_CONTROL
    res = net.simulate(t_end=0.3, inputs={"ctl_rv.pressure": Step(0.0, P_CONTROL, P_CONTROL + du)},
                       initial=op, output_step=1e-4)
    t = res.time
    dy = res["ch_rv.p"] - op["ch_rv.p"]
    yl, xl = np.asarray(ct.forced_response(analysis.scaled(lin), T=t, U=np.full_like(t, du)).outputs)
    # the branch holds while its own piston moves down (friction +mu_c): up to the linear lift's peak.
    # The lift follows the dome through the relay loop, whose slowest oscillatory poles here are
    # about -129 +- 495j and -173 +- 250j 1/s: a first peak near pi/250 ~ 13 ms at the latest,
    # and not before the dome has filled through the pilot (~1 ms): the window is the rise, not empty
    stop = int(np.argmax(xl))
    assert 0.001 < t[stop] < 0.02
    err = np.max(np.abs(dy[:stop] - yl[:stop])) / np.max(np.abs(dy[:stop]))
    assert err < 0.03
    x_full = res["rv.x"] - op["rv.x"]
    assert np.max(np.abs(x_full[:stop] - xl[:stop])) < 0.03 * xl[stop]
    assert yl[-1] == pytest.approx(du, rel=1e-3)          # DC gain 1
    assert du - 20.0 < dy[-1] < du + BAND


def test_branch_errors():
    net = bleed()
    with pytest.raises(netsim.InputError, match="branch 'apply'.*none declares"):
        net.operating_point(inputs={"o1.opening": 0.5}, branch="apply")
    relay = rig(load="chamber")
    op = relay.operating_point(inputs={"ctl_rv.pressure": P_CONTROL}, branch="apply")
    with pytest.raises(netsim.InputError, match="branch 'coast'.*branches: \\['apply', 'release'\\]"):
        relay.linearize(["ctl_rv.pressure"], ["ch_rv.p"], at=op, branch="coast")


def test_bobtail_apply_branch_gain_and_hysteresis():
    """Pedal -> rear chamber on the bobtail, apply branch at 30 % pedal.

    DC gain: the foot valve graduates 12.2 kPa per % travel (FootValveParams)
    and the relay follows with slope 1, so about 1.22e6 Pa per unit pedal; it
    must equal the finite-difference static gain between the branch
    equilibria at pedal 0.300 and 0.303 (computed independently by the
    operating-point solver). A 1 % pedal step on the full model ends within
    the relay's hysteresis band (9.36 kPa) above the branch's static answer.
    The dome pressure (foot valve + 6 m control line) follows the linear
    model while the foot valve meters, up to its first peak, within 9 %
    (measured: 8.2 % on the isothermal law this test runs on, under 8 % on
    the isentropic law it was first written for; the gap is the nonlinearity
    of the foot valve's metering over a 1 % step).
    """
    from layouts import bobtail

    # on the isothermal law (volumes and line nodes): with the adiabatic default every closed volume's
    # temperature is free at rest, a continuum of equilibria the operating-point solver only leaves by
    # Levenberg-Marquardt, which takes minutes on the bobtail's 252 states; the statics tested here
    # (foot valve graduation, relay slope 1, hysteresis band) do not depend on the thermal law.
    # (Isentropic, as this test was first written: since isentropic volumes and line nodes carry their
    # mass as the state, issue 17, the solve ends at residual 1.55e-10 > 1e-10 after 11 minutes;
    # isothermal, whose fixed volumes keep the pressure state, converges in about 70 s.)
    # the relay of the band quoted above (component defaults: 20 N poppet, 9.36 kPa band) at the 1500 N s/m
    # with which the 8-9 % dome tracking was measured; the layout's own relay (60 N, 500 N s/m,
    # docs/relay_settling.md) lets the piston move more within the 1 % step (8.7 %)
    # the service brakes (parking=False, charging=False), as the linearization tutorial: with the
    # compressor running the tanks have no equilibrium until the governor cuts out (this test took
    # 846 s on the default layout, most of it charging the tanks to 125 psi)
    net = bobtail.build(relay_viscous=1500.0, relay_valve_preload=20.0, parking=False, charging=False)
    net = net.with_params({f"{n}.thermal": "isothermal" for n, c in net.components.items()
                           if "thermal" in type(c.params).model_fields
                           and getattr(c.params, "model", "lumped") == "lumped"})
    p0, dp = 0.3, 0.003
    warm = net.simulate(t_end=1.0, inputs={"foot_valve.pedal": p0}, output_step=0.1)
    op = net.operating_point(inputs={"foot_valve.pedal": p0}, initial=warm, branch="apply")
    assert op.converged and op.is_equilibrium(1e-6)
    op2 = net.operating_point(inputs={"foot_valve.pedal": p0 + dp}, initial=op, branch="apply")
    static = (op2["chamber_rl.p"] - op["chamber_rl.p"]) / dp
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", netsim.LinearizationWarning)   # tanks' check valves, solenoid stops
        lin = net.linearize(["foot_valve.pedal"], ["chamber_rl.p", "relay.p_control"], at=op)
    dc = analysis.dc_gain(lin)[:, 0]
    assert static == pytest.approx(1.22e6, rel=0.02)
    assert dc[0] == pytest.approx(static, rel=2e-3)
    res = net.simulate(t_end=0.3, inputs={"foot_valve.pedal": Step(0.0, p0, p0 + dp)}, initial=op,
                       output_step=1e-3)
    t = res.time
    yl = np.asarray(ct.forced_response(analysis.scaled(lin), T=t, U=np.full_like(t, dp)).outputs)
    d_ch = res["chamber_rl.p"] - op["chamber_rl.p"]
    assert static * dp - 100.0 < d_ch[-1] < static * dp + BAND
    d_dome = res["relay.p_control"] - op["relay.p_control"]
    k = int(np.argmax(d_dome))
    assert np.max(np.abs(d_dome[:k + 1] - yl[1, :k + 1])) / d_dome[k] < 0.09
