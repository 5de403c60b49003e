"""netsim.registry (issue 13 item 6): the engine knows component types and
layouts only through the ``netsim.components`` / ``netsim.layouts`` entry
points that packages declare, netsim's own ``components`` and ``layouts``
among them (pyproject.toml)."""

import ast
import sys
import textwrap
from importlib.metadata import EntryPoint
from pathlib import Path

import pytest

import netsim
from netsim import cli, registry, serialize

ROOT = Path(__file__).resolve().parents[1]


def test_the_engine_imports_no_component_or_layout_package():
    """No module of netsim/ imports ``components`` or ``layouts`` (at top
    level or inside a function): read from the syntax tree of every module,
    so a new import anywhere fails this test. Doctests (strings) may."""
    offenders = []
    for path in sorted((ROOT / "netsim").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            offenders += [f"{path.name}:{node.lineno} {n}" for n in names
                          if n.split(".")[0] in ("components", "layouts")]
    assert not offenders, offenders


def test_the_package_declares_its_components_and_layouts():
    """pyproject.toml's entry points are what the installed package reports."""
    assert [m.__name__ for m in registry.component_modules()] == ["components"]
    assert registry.layout_names() == ["bobtail", "bobtail_reduced", "seed_rig", "stopping", "tractor_trailer",
                                       "trailer"]
    assert cli.available_layouts() == registry.layout_names()
    assert {"Reservoir", "RelayValve", "SpringBrakeChamber"} <= set(serialize.registered())


@pytest.fixture
def third_party(tmp_path, monkeypatch):
    """A package of one's own, installed as entry points: a component module
    and a layout module on sys.path, declared in both groups."""
    (tmp_path / "my_valves_pkg.py").write_text(textwrap.dedent('''
        from components import Reservoir

        class BigTank(Reservoir):
            """A user's tank class (same physics)."""

        __all__ = ["BigTank"]
    '''))
    (tmp_path / "my_truck_layout.py").write_text(textwrap.dedent('''
        import netsim
        from components import Atmosphere, Orifice
        from my_valves_pkg import BigTank

        SCENARIOS = {"blowdown": dict(t_end=0.2, inputs={}, description="tank to atmosphere")}

        def build(**overrides):
            net = netsim.Network("my_truck")
            net.add(BigTank("tank", volume=20e-3, pressure=900e3))
            net.add(Orifice("hole", area=5e-6))
            net.add(Atmosphere("atm"))
            net.connect("tank.port", "hole.a")
            net.connect("hole.b", "atm.port")
            return net
    '''))
    monkeypatch.syspath_prepend(str(tmp_path))
    eps = {registry.COMPONENTS_GROUP: [EntryPoint("my_valves", "my_valves_pkg", registry.COMPONENTS_GROUP)],
           registry.LAYOUTS_GROUP: [EntryPoint("my_truck", "my_truck_layout", registry.LAYOUTS_GROUP)]}
    own = registry._entry_points
    monkeypatch.setattr(registry, "_entry_points", lambda group: sorted(own(group) + eps.get(group, []),
                                                                        key=lambda e: e.name))
    monkeypatch.setattr(serialize, "_REGISTRY", dict(serialize._REGISTRY))
    monkeypatch.setattr(serialize, "_DEFAULTS_LOADED", False)
    yield
    for mod in ("my_valves_pkg", "my_truck_layout"):
        sys.modules.pop(mod, None)


def test_a_third_party_package_loads_from_files_and_runs_from_the_cli(third_party, tmp_path, capsys):
    """Its component class loads from a network file by name, its layout
    runs from ``netsim run`` and is listed by ``netsim layouts``, with no
    edit to netsim."""
    net = cli.load_layout("my_truck").build()
    d = net.to_dict()
    assert d["components"][0]["type"] == "BigTank"
    back = netsim.Network.from_dict(d)
    assert type(back["tank"]).__name__ == "BigTank"
    assert "my_truck" in cli.available_layouts()
    assert cli.main(["run", "my_truck", "--scenario", "blowdown", "--t-end", "0.05"]) == 0
    assert "my_truck" in capsys.readouterr().out


def test_unknown_layout_and_broken_entry_point_are_named(monkeypatch):
    with pytest.raises(netsim.NetsimError, match=r"no layout 'nope'; available: bobtail, .*netsim\.layouts"):
        cli.load_layout("nope")
    bad = EntryPoint("broken", "no_such_module_xyz", registry.LAYOUTS_GROUP)
    monkeypatch.setattr(registry, "_entry_points", lambda group: [bad] if group == registry.LAYOUTS_GROUP else [])
    with pytest.raises(netsim.NetsimError, match=r"entry point 'broken' = 'no_such_module_xyz' of group "
                                                 r"'netsim.layouts' failed to load"):
        cli.load_layout("broken")


def test_component_types_names_what_is_missing():
    Reservoir, Orifice = serialize.component_types("Reservoir", "Orifice")
    assert Reservoir.__name__ == "Reservoir" and Orifice.__name__ == "Orifice"
    with pytest.raises(netsim.NetworkError, match=r"'Nope' are not registered"):
        serialize.component_types("Reservoir", "Nope")
