"""The public API of the foundation issue, exactly as written in the README."""

import numpy as np
import pytest

import netsim
from components import Atmosphere, BrakeChamber, Modulator, Orifice, Reservoir, Supply


def test_readme_example(tmp_path):
    net = netsim.Network("rig")
    tank = net.add(Reservoir("tank", volume=20e-3, pressure=951e3, temperature=298.0, thermal="adiabatic"))
    hole = net.add(Orifice("hole", area=20e-6, cd=0.8))
    net.add(Atmosphere("atm"))
    net.connect(tank.port, hole.a)              # Port objects
    net.connect("hole.b", "atm.port")           # strings
    res = net.simulate(t_end=1.0, output_step=1e-3)
    assert res.time.shape == (1001,) and res.time[-1] == pytest.approx(1.0)
    for n in ("tank.p", "tank.T", "tank.m", "hole.mdot"):
        assert n in res.names and res[n].shape == res.time.shape
    assert res.units["tank.p"] == "Pa" and res.units["tank.T"] == "K" and res.units["hole.mdot"] == "kg/s"
    assert np.all(np.diff(res["tank.p"]) < 0) and np.all(res["hole.mdot"] > 0)
    # mass balance of the stored outputs: dm/dt = -mdot
    dm = np.gradient(res["tank.m"], res.time)
    assert np.allclose(dm[1:-1], -res["hole.mdot"][1:-1], rtol=1e-3)
    # exports
    res.to_csv(tmp_path / "out.csv")
    head = (tmp_path / "out.csv").read_text().splitlines()[0]
    assert head.startswith("time [s],tank.p [Pa]")
    df = res.to_dataframe()
    assert list(df.columns) == res.names and df.index.name == "time"
    fig = res.plot(["tank.p", "hole.mdot"], path=tmp_path / "p.png")
    assert (tmp_path / "p.png").stat().st_size > 1000 and len(fig.axes) == 2
    with pytest.raises(netsim.NetworkError, match="did you mean 'tank.p'"):
        res["tank.P"]


def test_defaults_and_thermal_modes():
    a = Atmosphere("atm")
    assert a.params.pressure == 101325.0 and a.params.temperature == 293.15
    # the default changed from the seed's "isentropic" to "adiabatic" (issue 12, energy balance)
    assert Reservoir("t", volume=1e-3, pressure=2e5).params.thermal == "adiabatic"
    net = netsim.Network("modes")
    for mode in ("isothermal", "isentropic", "adiabatic"):
        net.add(Reservoir(f"t_{mode}", volume=1e-3, pressure=2e5, thermal=mode))
        net.add(Orifice(f"o_{mode}", area=1e-6))
        net.connect(f"t_{mode}.port", f"o_{mode}.a")
    net.add(Atmosphere("atm"))
    for mode in ("isothermal", "isentropic", "adiabatic"):
        net.connect(f"o_{mode}.b", "atm.port")
    # the isentropic tank's state is its mass (its pressure an output: netsim.gas.mass_is_state)
    assert net.state_names == ("t_isothermal.p", "t_isentropic.m", "t_adiabatic.p", "t_adiabatic.m")
    res = net.simulate(t_end=0.5, output_step=0.01)
    # outflow only: isentropic and adiabatic agree exactly (physics.md sec. 4)
    assert np.allclose(res["t_isentropic.p"], res["t_adiabatic.p"], rtol=1e-5)
    assert res.final("t_isothermal.T") == pytest.approx(293.15)
    # isentropic expansion: dP/dt carries gamma, so the adiabatic tank empties faster in pressure
    assert res.final("t_isothermal.p") > res.final("t_adiabatic.p")


def test_chamber_classmethods_and_variables():
    for ctor, n in ((BrakeChamber.type20, 20), (BrakeChamber.type24, 24), (BrakeChamber.type30, 30)):
        c = ctor("c")
        assert c.params.area == pytest.approx(n * 0.0254**2)
    c = BrakeChamber.type30("c", pressure=101325.0)
    x0 = c.initial_state()["x"]
    assert -1e-4 < x0 <= 0.0  # at rest on its stop (penalty penetration F_0 / k_stop)
    v_full = c.params.dead_volume + c.params.area * c.params.stroke
    assert v_full == pytest.approx(1.46e-3, rel=0.01)  # physics.md sec. 10: 89 in^3
    net = netsim.Network("ch")
    net.add(Supply("s", pressure=790.8e3))
    net.add(Modulator("m", supply_area=20e-6, exhaust_area=30e-6))
    net.add(c)
    net.add(Atmosphere("atm"))
    net.connect("s.port", "m.supply"); net.connect("m.delivery", "c.port"); net.connect("m.exhaust", "atm.port")
    res = net.simulate(t_end=0.5)
    for v in ("c.p", "c.T", "c.x", "c.v", "c.force", "c.V", "c.m"):
        assert v in res.names
    # 100 psig on a Type 30: 3000 lbf gross, less the return spring
    assert res.final("c.force") == pytest.approx(0.01935 * (790.8e3 - 101325.0) - 534.0 - 4204 * 0.04445, rel=0.01)


def test_network_is_a_networkx_graph(blowdown):
    import networkx as nx

    assert isinstance(blowdown.graph, nx.MultiGraph)
    assert set(blowdown.graph.nodes) == {"tank", "hole", "atm"}
    asm = blowdown.assemble()
    assert asm.jac_sparsity.shape == (2, 2)


@pytest.mark.parametrize("method", ["BDF", "Radau", "LSODA"])
def test_integrators_agree(blowdown, method):
    """The default CVODE and scipy's stiff methods give the same blowdown to
    within their tolerances (rtol 1e-8)."""
    ref = blowdown.simulate(t_end=0.5, output_step=1e-2, rtol=1e-8, atol=1e-8)
    res = blowdown.simulate(t_end=0.5, output_step=1e-2, rtol=1e-8, atol=1e-8, method=method)
    assert np.allclose(res["tank.p"], ref["tank.p"], rtol=1e-6)
    assert np.allclose(res["tank.m"], ref["tank.m"], rtol=1e-6)
