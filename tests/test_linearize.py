"""Operating points, linearization and python-control systems."""

import warnings

import control as ct
import numpy as np
import pytest

import netsim
from components import Atmosphere, Orifice, Reservoir, Supply
from netsim import analysis
from netsim.gas import B_LAM_DEFAULT, R_AIR, flow_function
from netsim.signals import Step


def bleed(opening_area=10e-6, thermal="isothermal"):
    """Supply 800 kPa -> o1 -> 5 L tank -> o2 -> atmosphere."""
    net = netsim.Network("bleed")
    net.add(Supply("s", pressure=800e3))
    net.add(Orifice("o1", area=opening_area))
    net.add(Reservoir("tank", volume=5e-3, pressure=101325.0, thermal=thermal))
    net.add(Orifice("o2", area=10e-6))
    net.add(Atmosphere("atm"))
    net.connect("s.port", "o1.a"); net.connect("o1.b", "tank.port")
    net.connect("tank.port", "o2.a"); net.connect("o2.b", "atm.port")
    return net


def test_operating_point_is_solved_with_residual():
    """With o1 half open both orifices are choked at the steady state:
    Cd a1/2 * 800 kPa = Cd a2 * p  ->  p = 400 kPa exactly (choked flow is
    linear in the upstream pressure, same temperature)."""
    net = bleed()
    op = net.operating_point(inputs={"o1.opening": 0.5})
    assert op.converged and op.residual < 1e-9 and op.is_equilibrium()
    assert op["tank.p"] == pytest.approx(400e3, rel=1e-9)
    assert op["o1.opening"] == 0.5
    assert op["o1.mdot"] == pytest.approx(op["o2.mdot"], rel=1e-9)
    # a non-equilibrium state is reported as such
    off = net.operating_point(inputs={"o1.opening": 0.5}, initial={"tank.p": 3e5}, solve=False)
    assert off.residual > 1e-3 and not off.is_equilibrium() and off.worst == "tank.p"


def test_readme_linearization_example():
    net = bleed()
    op = net.operating_point(inputs={"o1.opening": 0.5})
    lin = net.linearize(inputs=["o1.opening"], outputs=["tank.p"], at=op)
    assert isinstance(lin, ct.StateSpace)
    assert lin.input_labels == ["o1_opening"] and lin.output_labels == ["tank_p"] and lin.state_labels == ["tank_p"]
    res = net.simulate(t_end=2.0, inputs={"o1.opening": Step(0.0, 0.5, 0.505)}, initial=op)
    assert res["tank.p"][0] == pytest.approx(op["tank.p"])


def test_linear_model_matches_small_step():
    """1 % step of the opening (0.5 -> 0.505) at the choked operating point: the
    nonlinear deviation of tank.p and the linear model's step response agree
    within 1 % of the deviation over the transient; the DC gain equals the
    static gain from two solved operating points (finite difference)."""
    net = bleed()
    op = net.operating_point(inputs={"o1.opening": 0.5})
    lin = net.linearize(inputs=["o1.opening"], outputs=["tank.p"], at=op)
    res = net.simulate(t_end=10.0, output_step=1e-2, inputs={"o1.opening": Step(0.0, 0.5, 0.505)}, initial=op)
    dy = res["tank.p"] - op["tank.p"]
    yl = ct.step_response(lin, res.time).outputs.squeeze() * 0.005
    assert np.max(np.abs(dy - yl)) < 0.01 * np.max(np.abs(dy))
    op2 = net.operating_point(inputs={"o1.opening": 0.505})
    static = (op2["tank.p"] - op["tank.p"]) / 0.005
    assert float(ct.dcgain(lin)) == pytest.approx(static, rel=1e-3)  # both ~ 800 kPa per unit opening


def test_linear_network_gives_exact_matrices():
    """Two isothermal tanks at the same pressure joined by an orifice: inside the
    laminar branch (r > b_lam) mdot = K (p1 - p2) with
    K = Cd a sqrt(2/(R T)) f(b_lam) / (1 - b_lam), so
    dp1/dt = -R T K (p1 - p2) / V1,  dp2/dt = R T K (p1 - p2) / V2:
    linear in the states, the linearization must return exactly these."""
    T, V1, V2, cd, a = 293.15, 2e-3, 5e-3, 0.8, 4e-6
    net = netsim.Network("pair")
    net.add(Reservoir("t1", volume=V1, pressure=3e5, thermal="isothermal"))
    net.add(Orifice("o", area=a, cd=cd))
    net.add(Reservoir("t2", volume=V2, pressure=3e5, thermal="isothermal"))
    net.connect("t1.port", "o.a"); net.connect("o.b", "t2.port")
    op = net.operating_point(solve=False)
    assert op.residual == 0.0
    lin = net.linearize(inputs=[], outputs=["t1.p", "t2.p", "o.mdot"], at=op)
    K = cd * a * np.sqrt(2 / (R_AIR * T)) * flow_function(B_LAM_DEFAULT) / (1 - B_LAM_DEFAULT)
    A = np.array([[-R_AIR * T * K / V1, R_AIR * T * K / V1], [R_AIR * T * K / V2, -R_AIR * T * K / V2]])
    assert np.allclose(lin.A, A, rtol=1e-6, atol=0)
    assert np.allclose(lin.C, [[1, 0], [0, 1], [K, -K]], rtol=1e-6)


def test_custom_linear_component_exact():
    """A component with dx/dt = -x/tau + k u: A = -1/tau, B = k exactly."""

    class FirstOrder(netsim.Component):
        states = (netsim.StateSpec("y", "-", "output", scale=1.0),)
        inputs = (netsim.InputSpec("u", "-", "input", default=0.0),)

        def initial_state(self):
            return {"y": 0.0}

        @classmethod
        def derivatives(cls, g, x, u, P, T, m, H):
            return {"y": -x["y"] / 0.2 + 3.0 * u["u"]}

    net = netsim.Network("fo")
    net.add(FirstOrder("f"))
    op = net.operating_point(inputs={"f.u": 0.1})
    assert op["f.y"] == pytest.approx(0.06)
    lin = net.linearize(["f.u"], ["f.y"], at=op)
    assert lin.A[0, 0] == pytest.approx(-5.0, rel=1e-9) and lin.B[0, 0] == pytest.approx(3.0, rel=1e-9)


def test_warnings_for_dead_input_and_kink():
    """Two warnings: a state that is not an equilibrium (the linearization is
    then along a trajectory), and an input with no small-signal effect: the
    opening of an orifice between two tanks at equal pressure changes an area
    through which nothing flows, so dB = 0."""
    net = bleed()
    op = net.operating_point(inputs={"o1.opening": 0.5})
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        net.linearize(["o1.opening"], ["tank.p"], at=net.operating_point(initial=op, solve=False))
    assert any("not an equilibrium" in str(x.message) for x in w)
    # two equal-pressure tanks: the opening of the joining orifice has no small-signal effect
    pair = netsim.Network("pair")
    pair.add(Reservoir("t1", volume=1e-3, pressure=3e5)); pair.add(Orifice("o", area=1e-6))
    pair.add(Reservoir("t2", volume=1e-3, pressure=3e5))
    pair.connect("t1.port", "o.a"); pair.connect("o.b", "t2.port")
    with pytest.warns(netsim.LinearizationWarning, match="o.opening has no small-signal effect"):
        lin = pair.linearize(["o.opening"], ["t1.p"], at=pair.operating_point(solve=False))
    assert np.all(lin.B == 0)


def test_discrete_input_refused():
    from layouts import seed_rig

    net = seed_rig.build()
    with pytest.raises(netsim.InputError, match="discrete"):
        net.linearize(["mod.command"], ["chamber.p"], at=net.operating_point(solve=False))


def test_to_control_nlsys_round_trip():
    """The nlsys form agrees with simulate() and python-control's own tools."""
    net = bleed()
    sysn = net.to_control(inputs=["o1.opening"], outputs=["tank.p", "o1.mdot"])
    assert isinstance(sysn, ct.NonlinearIOSystem)
    assert sysn.state_labels == ["tank_p"] and sysn.output_labels == ["tank_p", "o1_mdot"]
    T = np.linspace(0, 1.0, 101)
    resp = ct.input_output_response(sysn, T, U=0.5 * np.ones_like(T), X0=[101325.0], solve_ivp_method="BDF",
                                    solve_ivp_kwargs={"rtol": 1e-8, "atol": 1e-3})
    ref = net.simulate(t_end=1.0, output_step=0.01, inputs={"o1.opening": 0.5}, rtol=1e-8, atol=1e-8)
    assert np.allclose(resp.outputs[0], ref["tank.p"], rtol=1e-5)
    opc = ct.find_operating_point(sysn, x0=[3e5], u0=[0.5])
    assert opc.states[0] == pytest.approx(400e3, rel=1e-6)
    # closed loop with a PI controller on the opening through interconnect
    pi = ct.tf2io(ct.tf([1e-6, 1e-6], [1, 0]), inputs="e", outputs="o1_opening", name="pi") \
        if hasattr(ct, "tf2io") else ct.ss(ct.tf([1e-6, 1e-6], [1, 0]), inputs="e", outputs="o1_opening", name="pi")
    err = ct.summing_junction(inputs=["r", "-tank_p"], output="e")
    cl = ct.interconnect([sysn, pi, err], inputs="r", outputs="tank_p")
    assert cl.nstates == 2


def test_reduce_chain_keeps_dominant_poles_and_bound():
    """Balanced truncation of an 8-tank chain to 3 states: the measured peak
    frequency-response error stays below the reported bound 2 sum(dropped
    Hankel values); the modal reduction keeps exactly the 3 slowest poles and
    the DC gain."""
    net = netsim.Network("chain")
    net.add(Supply("s", pressure=500e3))
    prev = "s.port"
    for k in range(8):
        net.add(Orifice(f"o{k}", area=10e-6))
        net.add(Reservoir(f"v{k}", volume=1e-3, pressure=101325.0, thermal="isothermal"))
        net.connect(prev, f"o{k}.a"); net.connect(f"o{k}.b", f"v{k}.port"); prev = f"v{k}.port"
    net.add(Orifice("out", area=10e-6)); net.add(Atmosphere("atm"))
    net.connect(prev, "out.a"); net.connect("out.b", "atm.port")
    lin = net.linearize(["s.pressure"], ["v7.p"], at=net.operating_point())
    om = np.logspace(-3, 4, 500)
    full = ct.frequency_response(lin, om).complex
    bal = analysis.reduce(lin, 3, "balanced")
    err = np.max(np.abs(full - ct.frequency_response(bal.model, om).complex))
    assert bal.model.nstates == 3 and err <= bal.error_bound
    modal = analysis.reduce(lin, 3, "modal")
    slow = analysis.dominant_poles(lin, 3)
    assert np.allclose(np.sort(modal.kept_poles.real), np.sort(slow.real))
    assert float(ct.dcgain(modal.model)) == pytest.approx(float(ct.dcgain(lin)), rel=1e-9)
    assert len(modal.dropped_poles) == 5


def test_bode_and_margins(tmp_path):
    net = bleed()
    lin = net.linearize(["o1.opening"], ["tank.p"], at=net.operating_point(inputs={"o1.opening": 0.5}))
    resp = analysis.bode(lin, omega=np.logspace(-4, 3, 200), path=tmp_path / "b.png")
    assert (tmp_path / "b.png").stat().st_size > 5000
    assert resp.magnitude.squeeze()[0] == pytest.approx(abs(float(ct.dcgain(lin))), rel=1e-2)
    loop = lin * ct.tf([2e-6, 1e-6], [1, 0])  # PI on the opening [1/Pa]
    m = analysis.margins(loop, path=tmp_path / "m.png")
    gm, pm, _, wpc, *_ = ct.stability_margins(loop)
    assert m["phase_margin"] == pytest.approx(pm)
    if wpc > 0.0:
        assert m["gain_margin"] == pytest.approx(gm)
    else:  # python-control's round-off phase crossover at 0 rad/s (gm ~1e-14): dropped, no real crossover
        assert gm < 1e-6 and m["gain_margin"] == np.inf and np.isnan(m["phase_crossover"])
    assert m["phase_margin"] > 30


def test_seed_rig_averaged_modulator_small_step():
    """Seed rig with the duty-ratio (averaged PWM) modulator at d = 0.6: air flows
    supply -> chamber -> exhaust, the chamber settles near 842 kPa. A 1 % duty
    step (0.6 -> 0.606): the linear model's step response follows the nonlinear
    deviation of chamber.p within 5 % of its peak over 0.5 s (the piston sticks
    by Coulomb friction at the operating point, a kink the linearization reports),
    and its DC gain equals the static gain of two solved operating points."""
    from layouts import seed_rig

    net = seed_rig.build(modulator="averaged")
    op = net.operating_point(inputs={"mod.duty": 0.6})
    assert op.converged and 7e5 < op["chamber.p"] < 9.51e5
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", netsim.LinearizationWarning)
        lin = net.linearize(["mod.duty"], ["chamber.p"], at=op)
    res = net.simulate(t_end=0.5, output_step=1e-3, inputs={"mod.duty": Step(0.0, 0.6, 0.606)}, initial=op)
    dy = res["chamber.p"] - op["chamber.p"]
    yl = ct.step_response(lin, res.time).outputs.squeeze() * 0.006
    assert np.max(np.abs(dy - yl)) < 0.05 * np.max(np.abs(dy))
    op2 = net.operating_point(inputs={"mod.duty": 0.606})
    assert float(ct.dcgain(lin)) == pytest.approx((op2["chamber.p"] - op["chamber.p"]) / 0.006, rel=0.02)


def test_min_norm_newton_lands_on_the_nearest_member_of_a_continuum():
    """A residual whose zeros form a continuum (the line z0 + z1 = 2, as the
    equilibria of a closed adiabatic volume form a line of temperatures): from
    the guess (3, 0) the minimum-norm Gauss-Newton step is the orthogonal
    projection onto the line, (2.5, -0.5), in one step (the residual is linear);
    a second, decoupled nonlinear equation z2^2 = 4 converges to 2 from 3."""
    import scipy.sparse as sp

    from netsim.linearize import _min_norm_newton

    def fun(z):
        return np.array([z[0] + z[1] - 2.0, z[0] + z[1] - 2.0, z[2] ** 2 - 4.0])

    pattern = sp.csc_matrix(np.array([[1, 1, 0], [1, 1, 0], [0, 0, 1]]))
    z, r = _min_norm_newton(fun, np.array([3.0, 0.0, 3.0]), pattern, tol=1e-12)
    assert r <= 1e-12
    assert z == pytest.approx([2.5, -0.5, 2.0], abs=1e-6)


def test_margins_ignore_a_round_off_phase_crossover_at_zero(monkeypatch):
    """A phase crossover that python-control reports at exactly 0 rad/s (round-off
    in the phase of a loop with an integrator: |L(0)| is infinite, the gain
    margin it gives ~1e-16) is dropped: the gain margin is that of the
    crossovers above 0, or inf (phase crossover nan) when there are none."""
    from netsim import analysis

    real = ct.stability_margins
    L = ct.tf([2.0, 3.0], [1.0, 1.0, 0.0])  # PI on a first-order lag: no phase crossover

    def spurious(sys, returnall=False, **kw):
        if returnall:
            gm, pm, sm, wpc, wgc, wms = real(sys, returnall=True, **kw)
            return np.append([1.2e-16], gm), pm, sm, np.append([0.0], wpc), wgc, wms
        _, pm, sm, _, wgc, wms = real(sys, **kw)
        return 1.2e-16, pm, sm, 0.0, wgc, wms

    monkeypatch.setattr(ct, "stability_margins", spurious)
    m = analysis.margins(L)
    assert m["gain_margin"] == np.inf and np.isnan(m["phase_crossover"])
    assert m["phase_margin"] > 0.0
