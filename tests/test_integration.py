"""Integration of the parallel features: files, variants and studies (issue 5) of
networks with signal links, port domains, wheels, vehicles and controllers
(issue 7) and the compiled fast paths (issue 6).

Every check compares a network with its copy (saved and loaded, pickled,
rebuilt by ``with_params``): the copy must be the same model, so its
simulation is the same bit for bit, and a copy that cannot be the same model
(a replacement without a linked signal) is an error naming the link.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import netsim
from components import BrakeChamber, Leak, Orifice, Reservoir, Supply, Vehicle, Wheel
from layouts import stopping
from netsim import PortSpec, serialize
from netsim.links import links_of

T_APPLY = 0.02
INPUTS = {"apply.opening": netsim.signals.Step(T_APPLY, 0.0, 1.0)}


def _rig(**kw):
    """The two-wheel-end stopping rig (about 20 states): vehicle, two wheels, two chamber -> wheel links."""
    return stopping.build(rig=True, **kw)


def _stop(net, t_end=0.25):
    """A short full-brake run with the rig's ABS and stop detector (a fresh set of controllers)."""
    return net.simulate(t_end, output_step=1e-3, inputs=INPUTS, controllers=stopping.controllers(net))


def _same_run(a, b):
    assert a.names == b.names
    for n in a.names:
        np.testing.assert_array_equal(a[n], b[n], err_msg=n)
    ca, cb = getattr(a, "commands", {}), getattr(b, "commands", {})
    assert set(ca) == set(cb)
    for k in ca:
        np.testing.assert_array_equal(ca[k][0], cb[k][0], err_msg=k)
        np.testing.assert_array_equal(ca[k][1], cb[k][1], err_msg=k)


# ------------------------------------------------------------------ registry
def test_wheel_and_vehicle_are_registered_and_validated():
    """The new components are loadable by name, and a bad value in a file is
    the component's own error naming the component and parameter."""
    reg = serialize.registered()
    assert reg["Wheel"] is Wheel and reg["Vehicle"] is Vehicle
    d = _rig().to_dict()
    types = {c["name"]: c["type"] for c in d["components"]}
    assert types["vehicle"] == "Vehicle" and types["wheel_fl"] == "Wheel"
    bad = [c for c in d["components"] if c["name"] == "wheel_fl"][0]
    bad["params"]["inertia"] = -1.0
    with pytest.raises(netsim.ParameterError, match=r"wheel_fl.*inertia"):
        netsim.Network.from_dict(d)


# --------------------------------------------------------------- files
@pytest.mark.parametrize("suffix", [".yaml", ".json"])
def test_stopping_rig_saved_and_loaded_stops_identically(tmp_path, suffix):
    """A network with links, tyre-domain ports and the stopping meta, saved and
    loaded: the same dict, the same links in order, the same meta (plain lists),
    and the same controlled stop bit for bit (ABS commands included). Without
    its links the loaded wheels would have no brake torque at all."""
    net = _rig()
    path = net.save(tmp_path / f"rig{suffix}")
    back = netsim.load(path)
    assert links_of(back) == links_of(net) == [("chamber_fl.force", "wheel_fl.push_force"),
                                               ("chamber_rl.force", "wheel_rl.push_force")]
    assert back.meta == net.meta and back.to_dict() == net.to_dict()
    assert back["vehicle"].port_specs()[0].domain == "tyre"
    a, b = _stop(net), _stop(back)
    _same_run(a, b)
    assert a.final("wheel_fl.brake_torque") > 1e3  # the link delivers the chamber's force
    # and the metrics of the stopping layout read the loaded meta
    assert stopping.metrics(back, b, T_APPLY).row() == stopping.metrics(net, a, T_APPLY).row()


def test_networks_without_links_write_no_links_key():
    """Files of pneumatic-only networks are unchanged by the links feature."""
    from layouts import seed_rig

    assert "links" not in seed_rig.build().to_dict()


@pytest.mark.parametrize("links, match", [
    ([["chamber_fl.force", "wheel_fl.push_forc"]], r"links\[0\].*has no input 'push_forc'"),
    ([["chamber_fl.forc", "wheel_fl.push_force"]], r"links\[0\].*no state or variable 'forc'"),
    ([["chamber_fl.force"]], r"links\[0\] must be a pair"),
    ([["chamber_fl.force", "wheel_fl.push_force"], ["chamber_rl.force", "wheel_fl.push_force"]],
     r"links\[1\].*already linked"),
    ("chamber_fl.force", r"links must be a list"),
])
def test_bad_links_in_a_file_are_clear_errors(links, match):
    d = _rig().to_dict()
    d["links"] = links
    with pytest.raises(netsim.NetworkError, match=match):
        serialize.from_dict(d, "rig.yaml")


def test_a_hand_edited_connection_across_port_domains_is_an_error():
    """A wheel's tyre-domain road port joined to a pneumatic volume port is refused on loading."""
    d = _rig().to_dict()
    d["connections"] = [["wheel_fl.road", "tank.port"] if c == ["wheel_fl.road", "vehicle.front"] else c
                        for c in d["connections"]]
    with pytest.raises(netsim.NetworkError, match=r"connections\[\d+\].*different port domains"):
        serialize.from_dict(d, "rig.yaml")


# ----------------------------------------------------------- variants
def test_with_params_keeps_the_links():
    """A parameter variant is the same model with one number changed: with an
    unchanged value it stops identically; with twice the front brake gain the
    wheel's brake torque capacity is still G l_s F_rod of the *linked* chamber
    force, now with 2 G (the link feeds the rebuilt wheel)."""
    net = _rig()
    same = net.with_params({"wheel_fl.radius": net["wheel_fl"].params.radius})
    assert links_of(same) == links_of(net)
    a = _stop(net, t_end=0.12)
    _same_run(a, _stop(same, t_end=0.12))
    g = net["wheel_fl"].params.brake_gain
    big = net.with_params({"wheel_fl.brake_gain": 2 * g})
    assert links_of(big) == links_of(net)
    b = _stop(big, t_end=0.12)
    k = int(np.argmin(np.abs(a.time - 0.05)))  # chambers filling
    k = int(np.argmin(np.abs(a.time - 0.05)))  # chambers filling, no ABS command yet
    assert a["chamber_fl.force"][k] > 100.0
    ls = net["wheel_fl"].params.slack_length
    np.testing.assert_allclose(a["wheel_fl.brake_capacity"][k], g * ls * a["chamber_fl.force"][k], rtol=1e-12)
    np.testing.assert_allclose(b["wheel_fl.brake_capacity"][k], 2 * g * ls * b["chamber_fl.force"][k], rtol=1e-12)


def test_replace_keeps_links_or_names_the_link_it_cannot_keep():
    net = _rig()
    new = net.replace("wheel_fl", Wheel("wheel_fl", surface="ice", speed=net["wheel_fl"].params.speed,
                                        brake_gain=net["wheel_fl"].params.brake_gain))
    assert links_of(new) == links_of(net)
    assert links_of(net)[0] == ("chamber_fl.force", "wheel_fl.push_force")  # the original untouched
    # a tank in place of the chamber: same port, but no push-rod force to feed the wheel
    with pytest.raises(netsim.NetworkError, match=r"chamber_fl\.force \(the source of the link"):
        net.replace("chamber_fl", Reservoir("chamber_fl", volume=1e-3, pressure=101325.0))
    # the same check through a study variant, before anything runs
    with pytest.raises(netsim.NetworkError, match="chamber_fl.force"):
        netsim.Study(base=net, variants=[{"chamber_fl": Reservoir("chamber_fl", volume=1e-3, pressure=101325.0)}],
                     t_end=0.1, metrics={"v": netsim.metrics.final("vehicle.v")}).run(executor="serial",
                                                                                       progress=False)


class _NoInputWheel(Wheel):
    """A wheel without the push_force input (a replacement that cannot take the link)."""

    inputs = ()


class _PneumaticRoad(Leak):
    """A flow element whose port is named like a wheel's but is pneumatic."""

    ports = (PortSpec("road", "flow", "pneumatic"),)


def test_replace_checks_link_targets_and_port_domains():
    net = _rig()
    p = net["wheel_fl"].params
    with pytest.raises(netsim.NetworkError, match=r"wheel_fl\.push_force \(the target of the link.*no such input"):
        net.replace("wheel_fl", _NoInputWheel("wheel_fl", speed=p.speed))
    with pytest.raises(netsim.NetworkError, match="road is a pneumatic-domain flow port, was tyre-domain flow"):
        net.replace("wheel_fl", _PneumaticRoad("wheel_fl", area=1e-6))


# ---------------------------------------------------------- pickling
def _mixed():
    """Chamber force into one wheel, and a flow element's output variable into
    the other (a plumbing check of a source group with flow ports)."""
    net = netsim.Network("mixed")
    net.add(Supply("s", pressure=800e3))
    net.add(Orifice("valve", area=4e-6))
    net.add(BrakeChamber.type24("chamber"))
    net.connect("s.port", "valve.a")
    net.connect("valve.b", "chamber.port")
    net.add(Vehicle("vehicle", mass=2000.0, front_fraction=0.5, cg_height=0.8, wheelbase=3.0, speed=10.0,
                    front_wheels=1, rear_wheels=1))
    for w in ("wf", "wr"):
        net.add(Wheel(w, speed=10.0))
    net.connect("wf.road", "vehicle.front")
    net.connect("wr.road", "vehicle.rear")
    net.link("chamber.force", "wf.push_force")
    net.link("wf.tyre_force", "wr.push_force")   # a flow element's variable as a source (Wheel: flow port)
    return net


def test_pickled_networks_and_assemblies_keep_their_links():
    """Networks pickle with their links (the assembly is rebuilt); an assembly
    pickled itself (new group objects, new ids) evaluates its links exactly as
    the original, also for a source variable of a flow element."""
    net = _mixed()
    asm = net.assemble()
    x = asm.x0.copy()
    x[asm.state_index["chamber.p"]] = 500e3
    x[asm.state_index["chamber.x"]] = 0.02
    x[asm.state_index["wf.omega"]] *= 0.9   # slipping: a tyre force to feed wr.push_force
    u = asm.u0.copy()
    d0, out0 = asm.evaluate(x, u.copy(), want_outputs=True)
    assert out0["wr.brake_capacity"] > 0 and out0["wf.brake_capacity"] > 0
    for clone in (pickle.loads(pickle.dumps(asm)), pickle.loads(pickle.dumps(net)).assemble()):
        d1, out1 = clone.evaluate(x, u.copy(), want_outputs=True)
        np.testing.assert_array_equal(d1, d0)
        for k in out0:
            np.testing.assert_array_equal(out1[k], out0[k], err_msg=k)
    back = pickle.loads(pickle.dumps(net))
    assert links_of(back) == links_of(net)
    _same_run(net.simulate(0.05, output_step=1e-3), back.simulate(0.05, output_step=1e-3))


def test_compiled_paths_do_not_skip_links():
    """The compiled whole-network kernel evaluates links from states and from
    the outputs its backend lists (components._compiled.OUTPUTS: the chamber's
    force, the wheel's tyre force); a link from any other output must keep
    the network on the numpy kernels (which evaluate it) and Rosenbrock23
    must refuse with a clear error instead of integrating the model without
    its links. Vehicle.force (the sum of the tyre forces, read from the node
    flows) is such an output: linked into a wheel's push force (same unit),
    the network has no compiled rhs. (The values of compiled links against
    the numpy path: tests/test_compiled_mech.py.)"""
    asm = _rig().assemble()
    assert asm.links is not None and asm._compiled_rhs() is not None  # chamber.force -> wheel.push_force
    net = netsim.Network("lk")
    net.add(Vehicle("car", front_wheels=1, rear_wheels=1, speed=10.0))
    net.add(Wheel("w1", speed=10.0))
    net.add(Wheel("w2", speed=9.0))
    net.connect("w1.road", "car.front")
    net.connect("w2.road", "car.rear")
    assert net.assemble()._compiled_rhs() is not None  # without the link: all compiled
    net.link("car.force", "w1.push_force")
    asm = net.assemble()
    assert asm._compiled_rhs() is None and asm.compiled_integrator() is None
    with pytest.raises(netsim.InputError, match="signal links"):
        net.simulate(0.01, method="Rosenbrock23")


# ------------------------------------------------------------- studies
def test_study_over_a_stopping_scenario_with_a_controller_factory():
    """A Study of the rig with ABS controllers made per variant: its rows are
    the single runs of each variant with the same controllers (serial and
    process pool alike), a heavier vehicle decelerates less, and bad controller
    names are errors before anything runs."""
    net = _rig()
    metrics = {"v_end": netsim.metrics.final("vehicle.v"), "slip": netsim.metrics.peak("wheel_fl.slip"),
               "hold": netsim.metrics.peak("mod_fl.hold")}  # a controller-driven input is a signal too
    m = net["vehicle"].params.mass
    study = netsim.Study(base=net, variants={"base": {}, "heavy": {"vehicle.mass": 1.5 * m}}, t_end=0.25,
                         inputs=INPUTS, metrics=metrics, controllers=lambda n: stopping.controllers(n))
    serial = study.run(executor="serial", progress=False)
    assert list(serial.error) == ["", ""]
    single = _stop(net)
    assert serial.v_end[0] == single.final("vehicle.v")
    assert serial.slip[0] == float(single["wheel_fl.slip"].max())
    assert serial.v_end[1] > serial.v_end[0]  # same brakes, 1.5x the mass: less speed lost
    assert serial.hold[0] == float(single["mod_fl.hold"].max()) and serial.hold[0] in (0.0, 1.0)
    local = study.run(executor="local", workers=2, progress=False)
    assert local[["v_end", "slip"]].equals(serial[["v_end", "slip"]])
    # a list of controllers (reset before each run) gives the same table
    listed = netsim.Study(base=net, variants={"base": {}, "heavy": {"vehicle.mass": 1.5 * m}}, t_end=0.25,
                          inputs=INPUTS, metrics=metrics, controllers=stopping.controllers(net))
    assert listed.run(executor="serial", progress=False)[["v_end", "slip"]].equals(serial[["v_end", "slip"]])
    with pytest.raises(netsim.InputError, match="not a state, variable or input"):
        netsim.Study(base=net, t_end=0.1, inputs=INPUTS, metrics=metrics,
                     controllers=lambda n: stopping.controllers(n) + [
                         netsim.controllers.StopWhen("vehicle.speed", below=0.1)])
    with pytest.raises(netsim.InputError, match="a single controller goes in a list"):
        netsim.Study(base=net, t_end=0.1, inputs=INPUTS, metrics=metrics,
                     controllers=netsim.controllers.StopWhen("vehicle.v", below=0.1))
    with pytest.raises(netsim.InputError, match="linked"):
        netsim.Study(base=net, t_end=0.1, inputs={"wheel_fl.push_force": 1e3}, metrics=metrics)


def test_networks_pickle_after_running_on_the_compiled_path():
    """A network that has run (its assembly holding the compiled rhs closure
    and solver caches) pickles for a study's workers, and the copy runs the
    same to the last bit on the compiled path."""
    from layouts import seed_rig

    net = seed_rig.build()
    inputs = {"mod.command": 1.0}
    a = net.simulate(0.05, inputs=inputs)
    asm = net.assemble()
    assert asm._crhs not in (None, False)  # the compiled rhs was built and used
    back = pickle.loads(pickle.dumps(net))
    clone = pickle.loads(pickle.dumps(asm))
    assert clone._crhs is False and back._assembly is None
    _same_run(a, back.simulate(0.05, inputs=inputs))
    x = asm.x0 * 1.01
    np.testing.assert_array_equal(clone.rhs(0.0, x, asm.u0.copy()), asm.rhs(0.0, x, asm.u0.copy()))


def test_linear_analysis_refuses_linked_inputs():
    """A linked input is overwritten by its link in every evaluation: as a
    linearization input its column would be silently zero, as an operating
    point input silently ignored; both are errors naming the link."""
    net = _mixed()
    with pytest.raises(netsim.InputError, match=r"'wf.push_force' is linked to 'chamber.force'"):
        net.linearize(inputs=["wf.push_force"], outputs=["wf.omega"])
    with pytest.raises(netsim.InputError, match="linked"):
        net.to_control(inputs=["wf.push_force"], outputs=["wf.omega"])
    with pytest.raises(netsim.InputError, match="linked"):
        net.operating_point(inputs={"wr.push_force": 100.0}, solve=False)
    # the module functions guard themselves too, not only the Network methods
    from netsim import linearize as lz

    with pytest.raises(netsim.InputError, match="linked"):
        lz.linearize(net, ["wf.push_force"], ["wf.omega"])
    with pytest.raises(netsim.InputError, match="linked"):
        lz.operating_point(net, inputs={"wr.push_force": 100.0}, solve=False)


def test_rosenbrock23_with_sampled_controllers():
    """``simulate(method="Rosenbrock23", controllers=...)`` (issue 6's compiled
    integrator with issue 7's controllers; was a KeyError): a 1 ms pressure
    band controller on the seed rig (build below 40 psig, exhaust above 50,
    hold between) makes the same command history as with CVODE, and the
    pressures agree within the integration tolerance (rtol 1e-7 of ~4e5 Pa:
    a few Pa)."""
    from layouts import seed_rig
    from netsim.controllers import sampled
    from netsim.units import psig

    @sampled(period=1e-3, reads=["chamber.p"], sets=["mod.command"])
    def band(t, v):
        p = v["chamber.p"]
        return {"mod.command": 1.0 if p < psig(40) else (-1.0 if p > psig(50) else 0.0)}

    net = seed_rig.build()
    a = net.simulate(0.3, controllers=[band], rtol=1e-7)
    b = net.simulate(0.3, controllers=[band], rtol=1e-7, method="Rosenbrock23")
    assert a.stats["restarts"] >= 2 and b.stats["restarts"] == a.stats["restarts"]
    for k in (0, 1):
        np.testing.assert_array_equal(b.commands["mod.command"][k], a.commands["mod.command"][k])
    np.testing.assert_allclose(b["chamber.p"], a["chamber.p"], rtol=0, atol=20.0)
    assert psig(40) - 5e3 < b.final("chamber.p") < psig(50) + 5e3
    with pytest.raises(netsim.InputError, match="piecewise-constant"):
        net.simulate(0.01, controllers=[band], method="Rosenbrock23", inputs={"supply.pressure": lambda t: 9e5})


def test_a_study_file_refuses_a_stopping_scenario(tmp_path):
    """layouts.stopping's scenarios run with controllers (stopping.run); a study
    file holds no controllers, and must not silently run a coasting vehicle."""
    from netsim.serialize import FileFormatError
    from netsim.study_file import load_study

    f = tmp_path / "stop.yaml"
    f.write_text("base: {layout: stopping, build: {rig: true}}\nscenario: rig-ice-abs\nt_end: 0.1\n"
                 "metrics: {v: {final: vehicle.v}}\n")
    with pytest.raises(FileFormatError, match=r"scenario 'rig-ice-abs'.*it has run.*controllers="):
        load_study(f)


@pytest.mark.parametrize("kw", [{}, {"trailer": True}, {"control": "ebs"}, {"surface": "wet", "surface_right": "ice"}])
def test_every_stopping_network_round_trips_through_yaml(kw):
    """The bobtail, tractor-trailer (its trailer axle group and eight wheels),
    EBS and split-friction stops: the loaded network is the same model (dict,
    links in order, meta with the trailer and surface facts, state and input
    vectors)."""
    net = stopping.build(**kw)
    back = serialize.loads(serialize.dumps(net, "yaml"), "yaml")
    assert back.to_dict() == net.to_dict() and back.meta == net.meta
    assert links_of(back) == links_of(net) and len(links_of(net)) == len(net.meta["stopping"]["wheels"])
    assert back.state_names == net.state_names and back.input_names == net.input_names
