import matplotlib

matplotlib.use("Agg")

import os

# one compiled backend for every network of the suite (netsim.kernels.KERNEL_SETS; issue 14: a cold run
# otherwise compiles about 90 kernel sets); set before netsim is imported, inherited by subprocesses
os.environ.setdefault("NETSIM_KERNEL_SETS", "package")

import numpy as np
import pytest

import netsim
from components import Atmosphere, Orifice, Reservoir


@pytest.fixture(scope="session", autouse=True)
def _shared_kernels():
    """The package's compiled kernel functions and integrators, compiled (or
    loaded from the cache) before the first test of each worker, the two
    xdist workers taking them in opposite orders under a lock each
    (netsim.kernels.precompile): on a fresh clone each is compiled once, by
    one worker, in parallel with the other's."""
    from netsim import kernels as K

    if K.KERNEL_SETS == "package":
        worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
        kernels, links = K.compiled_set(K.package_kernels("components"))
        K.precompile(kernels, reverse=int(worker.lstrip("gw") or 0) % 2 == 1, links=links)


@pytest.fixture
def blowdown():
    """The README's rig: 20 L tank at 951 kPa, 20 mm^2 orifice to atmosphere."""
    net = netsim.Network("rig")
    net.add(Reservoir("tank", volume=20e-3, pressure=951e3, temperature=298.0, thermal="adiabatic"))
    net.add(Orifice("hole", area=20e-6, cd=0.8))
    net.add(Atmosphere("atm"))
    net.connect("tank.port", "hole.a")
    net.connect("hole.b", "atm.port")
    return net


def central_jacobian(asm, x, rel=1e-6):
    """Dense central-difference Jacobian of ``asm.rhs`` at ``x`` (inputs ``asm.u0``),
    step ``rel`` times max(|x_k|, state scale): the reference the tests hold
    declared sparsity patterns and eigenvalues against."""
    n = x.size
    J = np.zeros((n, n))
    for k in range(n):
        h = rel * max(abs(x[k]), asm.state_scale[k])
        e = np.zeros(n)
        e[k] = h
        J[:, k] = (asm.rhs(0.0, x + e, asm.u0) - asm.rhs(0.0, x - e, asm.u0)) / (2 * h)
    return J


def mass_pressure_states(asm):
    """``{state index: "component.p..."}`` of every volume whose state is its
    mass with no pressure state beside it (isentropic volumes, isothermal
    chambers and piston cavities: :func:`netsim.gas.mass_is_state`), keyed to
    the name of the pressure it stands for (``m`` -> ``p``, ``m_x`` -> ``p_x``,
    ``m3`` -> ``p3``)."""
    out = {}
    for j, name in enumerate(asm.state_names):
        comp, s = name.split(".", 1)
        if asm.state_units[j] == "kg" and s.startswith("m") and f"{comp}.p{s[1:]}" not in asm.state_index:
            out[j] = f"{comp}.p{s[1:]}"
    return out


def set_pressure(asm, x, name, value):
    """Give the volume pressure ``name`` ("comp.p", "comp.p_x", "comp.p3") the
    value ``value`` [Pa] in the state vector ``x`` (in place): the state
    itself, or the mass that gives that pressure at ``x``'s other states
    (:meth:`netsim.Component.mass_for_pressure`)."""
    if name in asm.state_index:
        x[asm.state_index[name]] = value
        return
    comp, s = name.split(".", 1)
    c = asm.network[comp]
    own = {sp.name: x[asm.state_index[f"{comp}.{sp.name}"]] for sp in c.state_specs()}
    mname, m = c.mass_for_pressure(s, value, own)
    x[asm.state_index[f"{comp}.{mname}"]] = m


def pressure_at(asm, x, name, u=None):
    """The volume pressure ``name`` [Pa] at the state ``x``: the state, or the output variable."""
    if name in asm.state_index:
        return float(x[asm.state_index[name]])
    _, out = asm.evaluate(x, asm.u0 if u is None else u, want_outputs=True, derivatives=False)
    return float(out[name])


# --- a summary per module at the end of a run (also under pytest-xdist) --------------------------


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    """One line per test module: passed / failed / skipped and the time its tests took."""
    per: dict[str, dict] = {}
    for key in ("passed", "failed", "error", "skipped", "xfailed", "xpassed"):
        for rep in terminalreporter.stats.get(key, []):
            nodeid = getattr(rep, "nodeid", "")
            if not nodeid:
                continue
            mod = nodeid.split("::", 1)[0]
            d = per.setdefault(mod, {"passed": 0, "failed": 0, "skipped": 0, "seconds": 0.0})
            if key in ("failed", "error"):
                d["failed"] += 1
            elif key == "skipped":
                d["skipped"] += 1
            elif getattr(rep, "when", "call") == "call":
                d["passed"] += 1
    for rep in (r for v in terminalreporter.stats.values() for r in v if hasattr(r, "duration")):
        mod = getattr(rep, "nodeid", "").split("::", 1)[0]
        if mod in per:
            per[mod]["seconds"] += rep.duration
    if not per:
        return
    terminalreporter.section("per module (test time summed over workers)")
    width = max(len(m) for m in per)
    for mod in sorted(per):
        d = per[mod]
        extra = "".join(f", {d[k]} {k}" for k in ("failed", "skipped") if d[k])
        terminalreporter.write_line(f"{mod:<{width}}  {d['passed']:4d} passed{extra}  {d['seconds']:7.1f} s")


# --- the slow selection ---------------------------------------------------------------------------
# Tests that took more than about 10 s each in a full run on the project's 2-core machine (pytest
# --durations, issue 14, machine loaded: 1051 s wall for the whole suite). They are marked "slow":
# `make test` leaves them out, `make test-slow` (and .ci/run) runs them with the docs pages.
# Re-measure with `make test-all` (its 15 slowest are listed) and keep this list to what is slow.
SLOW = {
    "tests/test_linearize_branch.py::test_bobtail_apply_branch_gain_and_hysteresis",
    "tests/test_standards.py::test_release_starts_at_95_psig[tractor_trailer]",
    "tests/test_standards.py::test_release_starts_at_95_psig[bobtail]",
    "tests/test_compiled_mech.py::test_rig_ice_abs_stretch_ndf_and_cvode_compiled_agree_with_cvode_numpy",
    "tests/test_compiled_flow.py::test_rosenbrock23_runs_lines_and_valves",
    "tests/test_compiled_misc.py::test_ebs_stop_compiled_cvode_agrees_with_numpy_cvode",
    "tests/test_layouts.py::test_bobtail_fmvss121_passes_and_a_slow_variant_fails",
    # issue 16 part A: the parking scenarios compile their own whole-network kernels (minutes on a fresh cache)
    "tests/test_thermal.py::test_vehicle_scenarios_keep_chambers_below_gamma_T_source[bobtail-parking]",
    "tests/test_thermal.py::test_vehicle_scenarios_keep_chambers_below_gamma_T_source[trailer-parking]",
    "tests/test_thermal.py::test_vehicle_scenarios_keep_chambers_below_gamma_T_source[tractor_trailer-parking]",
    "tests/test_thermal.py::test_vehicle_scenarios_keep_chambers_below_gamma_T_source[tractor_trailer-breakaway]",
    "tests/test_fast_path.py::test_compiled_foot_valve_flows_match_numpy[layouts.bobtail]",
    "tests/test_line_gasdynamics.py::test_line_never_goes_negative_draining_a_small_tank",
    "tests/test_first_minutes.py::test_dask_study_from_a_script_without_a_main_guard",
    "tests/test_euler_reference.py::test_shock_tube_converges_to_exact_riemann_solution[sod]",
    "tests/test_thermal.py::test_vehicle_scenarios_keep_chambers_below_gamma_T_source[tractor_trailer-abs-cycling]",
    "tests/test_study.py::test_study_on_an_existing_dask_cluster",
    "tests/test_euler_reference.py::test_small_step_arrival_converges",
    "tests/test_compiled_trailer_relay_modulator.py::test_tractor_trailer_rosenbrock_runs",
    "tests/test_first_minutes.py::test_margins_of_a_19_state_loop_agree_with_its_frequency_response",
    # issue 14 (make test under 150 s on a fresh clone): the heaviest system-level runs of the fast tier,
    # 5-26 s each (on a fresh cache test_cold_start's compiles a second kernel set), go to make test-slow;
    # the fast tier keeps a lighter test of each property (the bobtail and trailer scenarios, the compiled
    # threads, the closed random networks, the local executor's killed worker)
    "tests/test_thermal.py::test_vehicle_scenarios_keep_chambers_below_gamma_T_source[tractor_trailer-release]",
    "tests/test_thermal.py::test_vehicle_scenarios_keep_chambers_below_gamma_T_source[tractor_trailer-graduated]",
    "tests/test_thermal.py::test_vehicle_scenarios_keep_chambers_below_gamma_T_source[tractor_trailer-full-application]",
    "tests/test_thermal.py::test_vehicle_scenarios_keep_chambers_below_gamma_T_source[tractor_trailer-primary-loss]",
    "tests/test_standards.py::test_release_starts_at_95_psig[trailer]",
    "tests/test_reliability.py::test_threads_get_the_serial_answer_bit_for_bit[False]",
    "tests/test_reliability.py::test_branch_linearizations_in_threads_get_the_serial_answer_bit_for_bit",
    "tests/test_property_networks.py::test_random_valve_networks_stay_physical_and_conserve_mass",
    "tests/test_study_reliability.py::test_dask_a_killed_worker_costs_only_its_own_variant",
    "tests/test_cold_start.py::test_bobtail_identical_through_its_own_set_and_the_package_set",
    "tests/test_thermal.py::test_vehicle_scenarios_keep_chambers_below_gamma_T_source[bobtail-abs-cycling]",
    "tests/test_thermal.py::test_vehicle_scenarios_keep_chambers_below_gamma_T_source[trailer-abs-cycling]",
    "tests/test_thermal.py::test_vehicle_scenarios_keep_chambers_below_gamma_T_source[bobtail-primary-loss]",
    "tests/test_thermal.py::test_vehicle_scenarios_keep_chambers_below_gamma_T_source[bobtail-graduated]",
    "tests/test_compiled_trailer_relay_modulator.py::test_trailer_scenarios_ndf_match_cvode[abs-cycling]",
    "tests/test_study.py::test_study_dask_local_cluster_gives_the_same_table",
    "tests/test_layouts.py::test_tractor_trailer_full_application",
    "tests/test_valve_settling.py::test_foot_valve_is_wide_open_at_full_pedal[tractor_trailer]",
}


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.nodeid in SLOW:
            item.add_marker(pytest.mark.slow)
