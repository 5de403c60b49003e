"""Networks as data and files (netsim.serialize): round trips and hostile files."""

import json

import numpy as np
import pytest

import netsim
from components import Atmosphere, Orifice, Reservoir
from layouts import bobtail, tractor_trailer
from netsim import serialize
from netsim.signals import Step
from netsim.units import psig


def test_bobtail_yaml_round_trip_simulates_identically(tmp_path):
    """bobtail -> YAML -> network: the same components, parameters (options
    included), connections and meta, and a simulation equal to the last bit
    (every signal, 0.06 s of a full application: foot valve, relay valve, quick
    release, modulators, lines and chambers all move)."""
    net = bobtail.build()
    path = net.save(tmp_path / "bobtail.yaml")
    text = path.read_text()
    assert "type: RelayValve" in text and "gladhand_test_reservoir" in text
    back = netsim.load(path)
    assert back.to_dict() == net.to_dict()
    assert back.meta == net.meta
    assert back.state_names == net.state_names and back.input_names == net.input_names
    assert back.find(tag="gladhand_test_reservoir")[0].name == "control_gladhand"
    assert [c.name for c in back.find(tag="brake_chamber")] == [c.name for c in net.find(tag="brake_chamber")]
    inputs = {"foot_valve.pedal": Step(0.01, 0.0, 1.0)}
    r1 = net.simulate(t_end=0.06, inputs=inputs)
    r2 = back.simulate(t_end=0.06, inputs=inputs)
    assert r1.names == r2.names
    for n in r1.names:
        assert np.array_equal(r1[n], r2[n]), n
    assert r1.final("chamber_rl.p") > psig(5.0)   # the run did apply the brakes


def test_json_round_trip_and_dict(tmp_path):
    net = tractor_trailer.build()
    d = net.to_dict()
    json.dumps(d)  # plain data
    assert netsim.Network.from_dict(d).to_dict() == d
    p = net.save(tmp_path / "tt.json")
    assert netsim.load(p).to_dict() == d
    # options and non-default parameters survive
    comp = next(c for c in d["components"] if c["type"] == "Line")
    assert comp["params"]["model"] in ("lumped", "lowpass") and "ends" in comp["params"]


def _rig_yaml(extra_params="", type_="Orifice", extra=""):
    return f"""
netsim: 1
name: rig
meta: {{vehicle: truck}}
components:
  - {{name: tank, type: Reservoir, params: {{volume: 20 L, pressure: 100 psig, temperature: 298.0}}}}
  - name: hole
    type: {type_}
    params: {{area: 20 mm^2{extra_params}}}
  - {{name: atm, type: Atmosphere}}
connections:
  - [tank.port, hole.a]
  - [hole.b, atm.port]
{extra}"""


def test_hand_written_file_with_units():
    net = serialize.loads(_rig_yaml())
    assert net["hole"].params.area == pytest.approx(20e-6, rel=1e-15)
    assert net["tank"].params.volume == pytest.approx(0.02, rel=1e-15)
    assert net["tank"].params.pressure == pytest.approx(psig(100.0), rel=1e-15)
    assert net.meta == {"vehicle": "truck"}
    # YAML 1.2 exponent floats without a dot are numbers
    assert serialize.loads(_rig_yaml(", cd: 8e-1"))["hole"].params.cd == 0.8


@pytest.mark.parametrize("text, error, message", [
    (_rig_yaml(type_="Orifise"), serialize.FileFormatError, "unknown type 'Orifise'; did you mean 'Orifice'"),
    (_rig_yaml(type_="os.system"), serialize.FileFormatError, "unknown type 'os.system'"),
    (_rig_yaml(", cd: 3 psi"), serialize.FileFormatError, "parameter 'cd' is dimensionless"),
    (_rig_yaml().replace("20 mm^2", "20 psi"), serialize.FileFormatError,
     "'20 psi' has unit psi (a pressure), not an area in m^2"),
    (_rig_yaml().replace("20 mm^2", "20 furlongs"), serialize.FileFormatError, "unknown unit 'furlongs'"),
    (_rig_yaml(", aera: 1e-5"), netsim.ParameterError, "unknown parameter 'aera'"),
    (_rig_yaml().replace("20 mm^2", "-20 mm^2"), netsim.ParameterError, "greater than 0"),
    (_rig_yaml().replace("20 mm^2", ".inf"), serialize.FileFormatError, "not a finite number"),
    (_rig_yaml().replace("20 mm^2", "[1, [2, 3]]"), serialize.FileFormatError, "must be a number"),
    (_rig_yaml(extra="evil: 1\n"), serialize.FileFormatError, "unknown key(s) ['evil']"),
    (_rig_yaml().replace("hole.b, atm.port", "hole.c, atm.port"), netsim.NetworkError, "has no port 'c'"),
    (_rig_yaml().replace("  - [hole.b, atm.port]\n", ""), netsim.NetworkError, "unconnected port(s): hole.b"),
    (_rig_yaml().replace("netsim: 1", "netsim: 99"), serialize.FileFormatError, "version 99"),
    ("- just\n- a list\n", serialize.FileFormatError, "expected a mapping"),
    (_rig_yaml().replace("name: rig", "name: rig\nname: other"), serialize.FileFormatError, "duplicate key 'name'"),
    ("components: [{name: t, type: Reservoir, params: {volume: 1, pressure: 1e5}, tags: [brake_chamber]}]",
     serialize.FileFormatError, "tags ['brake_chamber'] differ"),
])
def test_malformed_files_get_clear_errors(tmp_path, text, error, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(error) as exc:
        netsim.load(path)
    assert message in str(exc.value)
    assert "bad.yaml" in str(exc.value)


def test_hostile_yaml_never_runs_code(tmp_path):
    """Python tags (object construction, os.system) are refused by the safe
    loader: the command never runs and the error says why."""
    flag = tmp_path / "pwned"
    text = f"netsim: 1\ncomponents: !!python/object/apply:os.system ['touch {flag}']\n"
    path = tmp_path / "evil.yaml"
    path.write_text(text)
    with pytest.raises(serialize.FileFormatError, match="not a safe, valid YAML"):
        netsim.load(path)
    assert not flag.exists()
    path.write_text("netsim: 1\ncomponents:\n  - !!python/name:os.system\n")
    with pytest.raises(serialize.FileFormatError):
        netsim.load(path)


def test_deeply_nested_junk_aliases_and_huge_files(tmp_path):
    p = tmp_path / "deep.yaml"
    p.write_text("meta: " + "[" * 5000 + "]" * 5000 + "\ncomponents: []\n")
    with pytest.raises(serialize.FileFormatError, match="nested deeper than 32"):
        netsim.load(p)
    p = tmp_path / "deep.json"
    p.write_text('{"meta": ' + "[" * 100000 + "]" * 100000 + "}")
    with pytest.raises(serialize.FileFormatError, match="nested"):
        netsim.load(p)
    # the "billion laughs": aliases are refused outright
    bomb = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{c}: &{c} [*{p_}, *{p_}, *{p_}, *{p_}, *{p_}, *{p_}, *{p_}, *{p_}, *{p_}]\n"
        for p_, c in zip("abcdefgh", "bcdefghi"))
    p = tmp_path / "bomb.yaml"
    p.write_text(bomb)
    with pytest.raises(serialize.FileFormatError, match="aliases"):
        netsim.load(p)
    p = tmp_path / "huge.yaml"
    p.write_text("meta: '" + "x" * (serialize.MAX_BYTES + 10) + "'\n")
    with pytest.raises(serialize.FileFormatError, match="larger than"):
        netsim.load(p)
    p = tmp_path / "nan.json"
    p.write_text('{"components": [], "meta": {"x": NaN}}')
    with pytest.raises(serialize.FileFormatError, match="NaN is not a finite number"):
        netsim.load(p)
    p = tmp_path / "many.json"
    p.write_text(json.dumps({"components": [{"name": f"t{i}", "type": "Atmosphere"}
                                            for i in range(serialize.MAX_COMPONENTS + 1)]}))
    with pytest.raises(serialize.FileFormatError, match="components"):
        netsim.load(p)


def test_unregistered_class_and_registry():
    class Tank(Reservoir):
        """A user's subclass: not loadable until registered."""

    net = netsim.Network("own")
    net.add(Tank("tank", volume=1e-3, pressure=5e5))
    net.add(Orifice("hole", area=1e-6))
    net.add(Atmosphere("atm"))
    net.connect("tank.port", "hole.a")
    net.connect("hole.b", "atm.port")
    with pytest.raises(netsim.NetworkError, match=r"not registered.*register\(Tank\)"):
        net.to_dict()
    serialize.register(Tank, name="test_serialize_Tank")
    try:
        back = netsim.Network.from_dict(net.to_dict())
        assert type(back["tank"]) is Tank
        with pytest.raises(netsim.NetworkError, match="already registered"):
            serialize.register(Reservoir, name="test_serialize_Tank")
    finally:
        serialize._REGISTRY.pop("test_serialize_Tank")
    assert "RelayValve" in serialize.registered() and "TestReservoir" in serialize.registered()


def test_meta_must_be_plain_data():
    net = bobtail.build()
    net.meta["when"] = object()
    with pytest.raises(serialize.FileFormatError, match="meta.when"):
        net.to_dict()
