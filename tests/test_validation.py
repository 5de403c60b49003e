"""Every bad input gets a clear error naming the component, port or parameter,
raised before anything runs."""

import math

import numpy as np
import pytest

import netsim
from components import Atmosphere, BrakeChamber, Modulator, Orifice, Reservoir
from netsim import InputError, NetworkError, ParameterError, SolverError
from netsim.signals import Schedule, Step


def tank(name="tank", **kw):
    return Reservoir(name, volume=kw.pop("volume", 1e-3), pressure=kw.pop("pressure", 5e5), **kw)


# ------------------------------------------------------------------ parameters
@pytest.mark.parametrize("kw, words", [
    (dict(volume=-1e-3), ["Reservoir", "'tank'", "volume", "greater than 0"]),
    (dict(volume=0.0), ["volume"]),
    (dict(pressure=-5.0), ["pressure"]),
    (dict(temperature=0.0), ["temperature"]),
    (dict(thermal="polytropic"), ["thermal"]),
    (dict(volum=1.0), ["unknown parameter", "'volum'", "known: volume"]),
])
def test_reservoir_parameter_errors(kw, words):
    with pytest.raises(ParameterError) as e:
        tank(**kw)
    for w in words:
        assert w in str(e.value)


@pytest.mark.parametrize("cd", [0.0, -0.1, 1.01, float("nan")])
def test_cd_outside_unit_interval(cd):
    with pytest.raises(ParameterError, match=r"Orifice 'o'.*'cd'"):
        Orifice("o", area=1e-6, cd=cd)


def test_orifice_area_and_unknown_keyword():
    with pytest.raises(ParameterError, match="'area'"):
        Orifice("o", area=-1e-6)
    with pytest.raises(ParameterError, match="unknown parameter 'diameter'"):
        Orifice("o", area=1e-6, diameter=3e-3)


def test_jobson_rejects_cd():
    with pytest.raises(ParameterError, match="cd is not used with discharge='jobson'"):
        Orifice("o", area=1e-6, cd=0.7, discharge="jobson")
    Orifice("o", area=1e-6, discharge="jobson", ci=0.62)  # fine


def test_missing_required_and_bad_names():
    with pytest.raises(ParameterError, match="BrakeChamber 'c': missing required parameter 'area'"):
        BrakeChamber("c")
    with pytest.raises(ParameterError, match="name"):
        tank(name="bad name")
    with pytest.raises(ParameterError, match="name"):
        tank(name="")


def test_chamber_cross_check():
    with pytest.raises(ParameterError, match="BrakeChamber 'c': contact_stroke"):
        BrakeChamber.type30("c", contact_stroke=0.2)
    with pytest.raises(ParameterError, match="'stroke'"):
        BrakeChamber.type30("c", stroke=-0.01)


# ------------------------------------------------------------------ network
def test_duplicate_name():
    net = netsim.Network("n")
    net.add(tank())
    with pytest.raises(NetworkError, match="already has a component named 'tank'"):
        net.add(tank())
    assert len(net) == 1


def test_add_non_component():
    with pytest.raises(NetworkError, match="takes a component"):
        netsim.Network("n").add("tank")


def test_unknown_component_and_port():
    net = netsim.Network("n")
    net.add(tank())
    net.add(Orifice("hole", area=1e-6))
    with pytest.raises(NetworkError, match="no component named 'tnak'.*did you mean 'tank'"):
        net.connect("tnak.port", "hole.a")
    with pytest.raises(NetworkError, match="Reservoir 'tank' has no port 'out' \\(ports: port\\)"):
        net.connect("tank.out", "hole.a")
    with pytest.raises(NetworkError, match="'component.port'"):
        net.connect("tank", "hole.a")
    assert net.graph.number_of_edges() == 0


def test_port_objects_and_foreign_port():
    net = netsim.Network("n")
    t = net.add(tank())
    h = net.add(Orifice("hole", area=1e-6))
    net.connect(t.port, h.a)
    other = Orifice("hole2", area=1e-6)
    with pytest.raises(NetworkError, match="not added to this network"):
        net.connect(t.port, other.a)
    with pytest.raises(AttributeError, match="no attribute or port 'c'"):
        h.c


def test_unconnected_port_named():
    net = netsim.Network("n")
    net.add(tank())
    net.add(Orifice("hole", area=1e-6))
    net.connect("tank.port", "hole.a")
    with pytest.raises(NetworkError, match=r"unconnected port\(s\): hole.b \(Orifice flow port\)"):
        net.simulate(t_end=0.1)


def test_flow_port_joined_twice():
    net = netsim.Network("n")
    net.add(tank("t1"))
    net.add(tank("t2"))
    net.add(Orifice("hole", area=1e-6))
    net.connect("t1.port", "hole.a")
    with pytest.raises(NetworkError, match="flow port hole.a is already connected to t1.port"):
        net.connect("hole.a", "t2.port")


def test_two_flow_elements_need_a_volume():
    net = netsim.Network("n")
    net.add(Orifice("o1", area=1e-6))
    net.add(Orifice("o2", area=1e-6))
    with pytest.raises(NetworkError, match="o1.b and o2.a are both flow ports; put a volume between them"):
        net.connect("o1.b", "o2.a")


def test_two_volumes_need_a_flow_element():
    net = netsim.Network("n")
    net.add(tank("t1"))
    net.add(Atmosphere("atm"))
    with pytest.raises(NetworkError, match="both volume ports"):
        net.connect("t1.port", "atm.port")


def test_self_connection_and_empty_network():
    net = netsim.Network("n")
    net.add(Modulator("m", supply_area=1e-6, exhaust_area=1e-6))
    with pytest.raises(NetworkError, match="same component"):
        net.connect("m.supply", "m.delivery")
    with pytest.raises(NetworkError, match="has no components"):
        netsim.Network("empty").simulate(t_end=1.0)


# ------------------------------------------------------------------ simulate args
@pytest.mark.parametrize("kw, msg", [
    (dict(t_end=-1.0), "t_end"),
    (dict(t_end=0.0), "t_end"),
    (dict(t_end=math.inf), "t_end"),
    (dict(t_end=math.nan), "t_end"),
    (dict(t_end="1"), None),
    (dict(t_end=1.0, output_step=0.0), "output_step"),
    (dict(t_end=1.0, output_step=2.0), "output_step"),
    (dict(t_end=1.0, rtol=-1e-3), "rtol"),
    (dict(t_end=1.0, atol=math.nan), "atol"),
    (dict(t_end=1.0, method="RK45"), "method"),
    (dict(t_end=1.0, t_start=2.0), "t_start"),
])
def test_bad_simulation_arguments(blowdown, kw, msg):
    if msg is None:  # a numeric string is accepted as a number
        blowdown.simulate(**kw, output_step=0.1)
        return
    with pytest.raises(InputError, match=msg):
        blowdown.simulate(**kw)


def test_unknown_input_and_initial(blowdown):
    with pytest.raises(InputError, match="'hole.diameter' is not an input of network 'rig'"):
        blowdown.simulate(t_end=0.1, inputs={"hole.diameter": 0.5})
    with pytest.raises(NetworkError, match="'tank.q' is not a state"):
        blowdown.simulate(t_end=0.1, initial={"tank.q": 1.0})
    with pytest.raises(NetworkError, match="not finite for tank.p"):
        blowdown.simulate(t_end=0.1, initial={"tank.p": math.nan})


def seed():
    from layouts import seed_rig
    return seed_rig.build()


def test_discrete_command_levels_checked_before_running():
    net = seed()
    with pytest.raises(InputError, match=r"'mod.command': value 0.5 is not one of \[-1.0, 0.0, 1.0\]"):
        net.simulate(t_end=0.1, inputs={"mod.command": Schedule([(0.0, 1), (0.05, 0.5)])})
    with pytest.raises(InputError, match="'mod.command'"):
        net.simulate(t_end=0.1, inputs={"mod.command": 2})
    with pytest.raises(InputError, match="expected a number, a callable"):
        net.simulate(t_end=0.1, inputs={"mod.command": "build"})


def test_callable_command_checked_at_run_time():
    net = seed()
    with pytest.raises(InputError, match=r"'mod.command': value 0.3 at t = "):
        net.simulate(t_end=0.1, inputs={"mod.command": lambda t: 1.0 if t < 0.02 else 0.3})


def test_bad_signal_definitions():
    with pytest.raises(InputError, match="strictly increasing"):
        Schedule([(0.0, 1), (0.0, 0)])
    with pytest.raises(InputError, match="finite"):
        Step(math.inf, 0, 1)
    with pytest.raises(InputError, match="t1"):
        netsim.signals.Ramp(1.0, 0.5, 0, 1)
    with pytest.raises(InputError, match="period"):
        netsim.signals.Pulses(period=0.01, width=0.02)


class Bad(netsim.Component):
    """y' = -y while y >= 0.9, a non-finite derivative below (the solver-failure tests)."""

    states = (netsim.StateSpec("y", "-", "decaying value", scale=1.0),)

    def initial_state(self):
        return {"y": 1.0}

    @classmethod
    def derivatives(cls, g, x, u, P, T, m, H):
        return {"y": np.where(x["y"] < 0.9, np.nan, -x["y"])}


def test_solver_failure_names_time_and_state():
    """A model whose derivative turns NaN at t = 0.05 s: the error says when and which state."""
    net = netsim.Network("failing")
    net.add(Bad("d"))
    with pytest.raises(SolverError) as e:
        net.simulate(t_end=1.0)
    msg = str(e.value)
    assert "network 'failing'" in msg and "d.y" in msg
    t_fail = float(msg.split("t = ")[1].split(" ")[0])
    assert 0.09 < t_fail < 0.2  # y = exp(-t) reaches 0.9 at t = 0.105 s (the solver probes a step ahead)


@pytest.mark.parametrize("method", ["CVODE", "BDF", "Radau"])
def test_creeping_towards_an_undefined_state_stops_early(method):
    """y' = -y while y >= 0.9, NaN below: every step's trial state beyond
    y = 0.9 (t = ln(1/0.9) = 0.10536 s) is rejected and the next step is
    shorter, so the integrator creeps towards t = 0.10536 s and never passes
    it. Before netsim.solver.NONFINITE_TRIALS it spent its whole step limit
    there (CVODE: 200 000 steps, 1.26 million evaluations, about a minute);
    now it stops once the non-finite trials are most of the segment's
    evaluations, with the time and the state in the message."""
    net = netsim.Network("failing")
    net.add(Bad("d"))
    with pytest.raises(SolverError) as e:
        net.simulate(t_end=1.0, method=method)
    msg = str(e.value)
    assert "network 'failing'" in msg and "d.y" in msg, msg
    if "non-finite derivatives" in msg and "evaluations gave" in msg:  # the early stop, not another failure
        calls = int(msg.split("segment's ")[1].split(" ")[0])
        assert netsim.solver.NONFINITE_TRIALS <= calls < 2 * netsim.solver.NONFINITE_TRIALS + 1000, msg
    t_fail = float(msg.split("t = ")[1].split(" ")[0])
    assert 0.09 < t_fail < 0.2, msg
