"""Sampled controllers in the loop (netsim.controllers): sample instants,
zero-order hold, restarts only where a command changed, the command history,
stopping, errors; signal links and port domains."""

import math

import numpy as np
import pytest

import netsim
from components import Orifice, Reservoir, Supply
from netsim.controllers import Controller, StopWhen, sampled
from netsim.gas import LAMBDA2, R_AIR
from netsim.signals import Schedule


def fill_rig():
    """Supply 800 kPa -> orifice (input o.opening) -> isothermal 1 L tank: 3 states or fewer."""
    net = netsim.Network("fill")
    net.add(Supply("s", pressure=800e3))
    net.add(Orifice("o", area=3e-6))
    net.add(Reservoir("tank", volume=1e-3, pressure=101325.0, thermal="isothermal"))
    net.connect("s.port", "o.a")
    net.connect("o.b", "tank.port")
    return net


class Recorder(Controller):
    """Sets o.opening from a table of (time, value) and records what it read."""

    def __init__(self, table=(), period=1e-3, offset=0.0):
        self.table, self.period, self.offset = list(table), period, offset
        self.reads, self.sets = ("tank.p", "o.mdot"), ("o.opening",)

    def reset(self):
        self.seen = []

    def step(self, t, values):
        self.seen.append((t, values["tank.p"], values["o.mdot"]))
        val = 1.0
        for tk, v in self.table:
            if t >= tk - 1e-12:
                val = v
        return {"o.opening": val}


def test_holding_controller_costs_no_restart_and_changes_nothing():
    """A controller that samples every 1 ms but always returns the input's
    current value must not restart the integrator (one segment, zero restarts)
    and must give the uncontrolled run's answer (same integrator, the
    difference is the tolerance-level path of the solver)."""
    net = fill_rig()
    ref = net.simulate(t_end=0.5, output_step=1e-3)
    c = Recorder()
    res = net.simulate(t_end=0.5, output_step=1e-3, controllers=[c])
    assert res.stats["restarts"] == 0
    assert res.stats["segments"] == 1
    assert res.stats["samples"] == 501
    assert np.allclose(res["tank.p"], ref["tank.p"], rtol=1e-5, atol=1.0)
    # the command history holds the initial value only
    times, values = res.commands["o.opening"]
    assert list(times) == [0.0] and list(values) == [1.0]


def test_changes_restart_exactly_there_and_match_a_schedule():
    """Commands that change at three samples give three restarts, and the run
    equals the same piecewise-constant input given as a Schedule (whose
    breakpoints restart the solver at the same instants)."""
    table = [(0.1, 0.0), (0.2, 0.5), (0.35, 1.0)]
    net = fill_rig()
    res = net.simulate(t_end=0.5, output_step=1e-3, controllers=[Recorder(table)])
    ref = net.simulate(t_end=0.5, output_step=1e-3,
                       inputs={"o.opening": Schedule([(0.0, 1.0)] + table)})
    assert res.stats["restarts"] == 3
    times, values = res.commands["o.opening"]
    assert np.allclose(times, [0.0, 0.1, 0.2, 0.35]) and list(values) == [1.0, 0.0, 0.5, 1.0]
    assert np.allclose(res["tank.p"], ref["tank.p"], rtol=1e-5, atol=5.0)
    # zero-order hold, right-continuous: the stored input column
    assert res.at("o.opening", 0.15) == 0.0 and res["o.opening"][np.searchsorted(res.time, 0.2)] == 0.5


def test_samples_at_period_and_offset_read_the_state_there():
    """Samples fall at t_start + offset + k * period; the values read are the
    state and outputs at those instants (compared with the stored result on
    the same grid)."""
    net = fill_rig()
    c = Recorder(period=2e-3, offset=0.5e-3)
    res = net.simulate(t_end=0.1, output_step=0.5e-3, controllers=[c])
    ts = np.array([s[0] for s in c.seen])
    assert np.allclose(ts, 0.5e-3 + 2e-3 * np.arange(ts.size))
    assert ts[-1] <= 0.1 and ts[-1] > 0.1 - 2e-3
    p_read = np.array([s[1] for s in c.seen])
    m_read = np.array([s[2] for s in c.seen])
    idx = [int(np.argmin(np.abs(res.time - t))) for t in ts]
    assert np.allclose(p_read, res["tank.p"][idx], rtol=1e-9)
    assert np.allclose(m_read, res["o.mdot"][idx], rtol=1e-9)


def test_function_controller_and_scipy_method():
    """A plain function with a period (netsim.controllers.sampled) works, and
    with scipy's BDF it gives the CVODE answer.

    Bang-bang on 300 kPa: the tank fills through the choked orifice (p / p_s
    = 0.375 < 0.528) at dp/dt = R T mdot / V = Cd A p_s lambda2 sqrt(R T) / V
    = 381 kPa/s (isothermal tank, supply at 293.15 K), the valve closes at the
    first sample at or above 300 kPa, so the final pressure overshoots by at
    most one period of filling: 300 kPa <= p_end <= 300 kPa + 1 ms x 381 kPa/s."""
    @sampled(period=1e-3, reads=["tank.p"], sets=["o.opening"])
    def bang_bang(t, v):
        return {"o.opening": 1.0 if v["tank.p"] < 300e3 else 0.0}

    net = fill_rig()
    a = net.simulate(t_end=1.0, output_step=1e-2, controllers=[bang_bang])
    b = net.simulate(t_end=1.0, output_step=1e-2, controllers=[bang_bang], method="BDF")
    rate = 0.8 * 3e-6 * 800e3 * LAMBDA2 * math.sqrt(R_AIR * 293.15) / 1e-3
    assert rate == pytest.approx(381.4e3, rel=1e-3)
    assert 300e3 <= a.final("tank.p") <= 300e3 + 1e-3 * rate
    assert a.stats["restarts"] == b.stats["restarts"] == 1
    assert abs(a.final("tank.p") - b.final("tank.p")) < 200.0


def test_stop_simulation_ends_the_run():
    """StopWhen raises StopSimulation at the first sample past the level: the
    result ends there and says why."""
    net = fill_rig()
    res = net.simulate(t_end=5.0, output_step=1e-2, controllers=[StopWhen("tank.p", above=200e3)])
    assert res.stats["stopped_at"] == pytest.approx(res.time[-1])
    assert res.time[-1] < 5.0 and res["tank.p"][-1] > 200e3 and res["tank.p"][-2] <= 200e3 + 1e3
    assert "tank.p" in res.stats["stop_reason"]


def test_controller_errors_name_the_controller_and_signal():
    net = fill_rig()

    class Bad(Recorder):
        def __init__(self, **kw):
            super().__init__(**kw)

    c = Bad()
    c.reads = ("tank.P",)
    with pytest.raises(netsim.InputError, match=r"controller 'Bad': reads 'tank.P'.*did you mean 'tank.p'"):
        net.simulate(t_end=0.1, controllers=[c])
    c = Bad()
    c.sets = ("o.open",)
    with pytest.raises(netsim.InputError, match="sets 'o.open', which is not an input"):
        net.simulate(t_end=0.1, controllers=[c])
    with pytest.raises(netsim.InputError, match="also given in inputs="):
        net.simulate(t_end=0.1, controllers=[Recorder()], inputs={"o.opening": 0.5})
    with pytest.raises(netsim.InputError, match="already sets"):
        net.simulate(t_end=0.1, controllers=[Recorder(), Recorder()])
    with pytest.raises(netsim.InputError, match=r"value 2 for 'o.opening' at t = 0 s is outside \[0.0, 1.0\]"):
        net.simulate(t_end=0.1, controllers=[Recorder(table=[(0.0, 2.0)])])
    c = Recorder()
    c.period = -1.0
    with pytest.raises(netsim.InputError, match="period must be a finite positive"):
        net.simulate(t_end=0.1, controllers=[c])

    @sampled(1e-3, reads=[], sets=["o.opening"])
    def wrong_key(t, v):
        return {"s.pressure": 1e5}

    with pytest.raises(netsim.InputError, match="returned 's.pressure'.*not in its sets"):
        net.simulate(t_end=0.1, controllers=[wrong_key])


# ----------------------------------------------------------------- links and domains
def test_links_refuse_inputs_read_before_links_are_evaluated_and_unit_mismatches():
    """Links are written after node_state and port_flows (netsim.links). A
    Supply's pressure is read by its node_state, so a link into it was seen
    one evaluation late: a single rhs call gave the downstream tank dp/dt = 0
    instead of the 286 kPa/s of the same pressure given as an input (the old
    test passed only on the persistence of the segment's input array). Such
    targets are refused; only inputs a class declares in ``link_inputs``
    (Wheel.push_force) can be linked, with the source in the same unit (a link
    has no gain). The other link errors: unknown input, already linked, cycle,
    and a linked input driven by inputs=. The Jacobian coverage of a link is
    checked on the stopping rig (tests/test_abs.py)."""
    from components.wheel import Wheel
    from layouts import stopping

    net = fill_rig()
    net.add(Supply("s2", pressure=101325.0))
    net.add(Wheel("w1"))
    net.add(Wheel("w2"))
    with pytest.raises(netsim.NetworkError, match="Supply does not declare 'pressure' as a link input"):
        net.link("tank.p", "s2.pressure")
    with pytest.raises(netsim.NetworkError, match=r"link 'tank.p' \[Pa\] -> 'w1.push_force' \[N\]: .*units must match"):
        net.link("tank.p", "w1.push_force")
    with pytest.raises(netsim.NetworkError, match="has no input 'push_forc'"):
        net.link("w2.tyre_force", "w1.push_forc")
    net.link("w2.tyre_force", "w1.push_force")
    with pytest.raises(netsim.NetworkError, match="already linked"):
        net.link("w2.normal_load", "w1.push_force")
    with pytest.raises(netsim.NetworkError, match="cycle"):
        net.link("w1.tyre_force", "w2.push_force")
    rig = stopping.build(rig=True)
    with pytest.raises(netsim.InputError, match="'wheel_fl.push_force' is linked to 'chamber_fl.force'"):
        rig.simulate(t_end=0.01, inputs={"wheel_fl.push_force": 1e3})

def test_port_domains_do_not_mix():
    from components.vehicle import Vehicle
    from components.wheel import Wheel

    net = fill_rig()
    net.add(Wheel("w"))
    net.add(Vehicle("car"))
    with pytest.raises(netsim.NetworkError, match=r"w.road \(tyre\) and tank.port \(pneumatic\)"):
        net.connect("w.road", "tank.port")
    net.connect("w.road", "car.front")  # same domain: fine
