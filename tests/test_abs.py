"""Wheel, tyre, vehicle and ABS physics on the two-wheel-end stopping rig
(layouts.stopping, rig=True: about 20 states, so a stop costs seconds).

Full 80 km/h stops of the bobtail and the tractor-trailer are run by
docs/make_abs_figures.py (minutes each), not here."""

import numpy as np
import pytest

import netsim
from components.tyre import SURFACES, burckhardt_mu, peak_friction, surface
from components.vehicle import G, Vehicle
from components.wheel import Wheel
from layouts import stopping


def test_energy_balance_kinetic_energy_lost_equals_brake_and_tyre_work():
    """Energy. Body: M dv/dt = -sum F_x; wheel i: J w_i' = r F_x,i - T_f,i.
    Hence d/dt [M v^2/2 + sum J w_i^2/2] = -sum F_x,i v + sum (r F_x,i - T_f,i) w_i
    = -sum [F_x,i (v - w_i r) + T_f,i w_i]: the kinetic energy lost equals the
    brake work int T_f w dt plus the tyre slip work int F_x (v - w r) dt,
    which the wheels integrate as the states e_brake and e_tyre. On a stop
    with ABS cycling (restarts, locking and recovering wheels) the balance
    must close to the solver tolerance (rtol 1e-6 on states of scale 1e5 J)."""
    rep = stopping.run(rig=True, surface="dry", abs=True, speed=10.0, t_end=0.5)
    res = rep.result
    J = {"wheel_fl": stopping.DEFAULTS["front_inertia"], "wheel_rl": stopping.DEFAULTS["rear_inertia"]}
    ke = res["vehicle.kinetic_energy"] + sum(0.5 * J[w] * res[f"{w}.omega"] ** 2 for w in J)
    work = sum(res[f"{w}.e_brake"] + res[f"{w}.e_tyre"] for w in J)
    lost = ke[0] - ke
    assert lost[-1] > 0.2 * ke[0]            # a real part of the energy went
    assert rep.cycles >= 1                   # and ABS cycled
    # rtol = 1e-6 and atol 1e-6 x scale 1e5 J = 0.1 J per energy state: 1e-6 of the 206 kJ is the tolerance
    # level (measured 6e-9; the old bound 1e-4 would have passed a balance off by 20 J)
    assert np.max(np.abs(lost - work)) < 1e-6 * ke[0]
    # both sinks are positive: the brake dissipates, the tyre slips
    assert np.all(np.diff(res["wheel_rl.e_brake"]) >= -1e-6) and res.final("wheel_rl.e_tyre") > 0


def test_burckhardt_peaks_and_shape():
    """Peak of c1 (1 - exp(-c2 s)) - c3 s at s* = ln(c1 c2 / c3) / c2 (closed
    form), checked against a dense grid; the named surfaces order as
    published (dry asphalt > wet > snow > ice; Burckhardt 1993)."""
    s = np.linspace(0.0, 1.0, 200001)
    peaks = {}
    for name, c in SURFACES.items():
        mu = burckhardt_mu(s, *c)
        s_star, mu_star = peak_friction(*c)
        assert mu_star == pytest.approx(mu.max(), rel=1e-6)
        if c[2] > 0:  # with c3 = 0 (ice) the curve rises monotonically: the peak is at s = 1
            assert s_star == pytest.approx(s[np.argmax(mu)], abs=1e-4)
        else:
            assert s_star == 1.0 and np.all(np.diff(mu) >= 0)
        peaks[name] = mu_star
    assert peaks["dry_asphalt"] > peaks["wet_asphalt"] > peaks["snow"] > peaks["ice"] == pytest.approx(0.05, rel=1e-3)
    assert peaks["dry_asphalt"] == pytest.approx(1.17, abs=0.005)
    assert surface("dry") == SURFACES["dry_asphalt"]
    with pytest.raises(netsim.ParameterError, match="Wheel 'w': unknown surface 'mud'"):
        Wheel("w", surface="mud")


def test_vehicle_static_and_dynamic_axle_loads():
    """Static loads phi W and (1 - phi) W; with a deceleration a the front
    gains M a h / L and the rear loses it (moment balance about the rear
    contact). Checked through the assembled node state at a_f = -5 m/s^2."""
    net = netsim.Network("car")
    car = net.add(Vehicle("car", mass=8000.0, front_fraction=0.6, cg_height=1.0, wheelbase=3.9, speed=10.0))
    for k, port in enumerate(("front", "front", "rear", "rear")):
        net.add(Wheel(f"w{k}", speed=10.0))
        net.connect(f"w{k}.road", f"car.{port}")
    res = net.simulate(t_end=0.01, output_step=0.005, initial={"car.a_f": -5.0})
    W = 8000.0 * G
    dF = 8000.0 * 5.0 * 1.0 / 3.9
    assert res["car.load_front"][0] == pytest.approx((0.6 * W + dF) / 2, rel=1e-12)
    assert res["car.load_rear"][0] == pytest.approx((0.4 * W - dF) / 2, rel=1e-12)
    assert 2 * (res["car.load_front"][0] + res["car.load_rear"][0]) == pytest.approx(W, rel=1e-12)
    assert car.params.trailer is False
    with pytest.raises(netsim.ParameterError, match="trailer_fraction > 0 needs trailer=True"):
        Vehicle("v", trailer_fraction=0.3)


def test_stopped_wheel_holds_and_vehicle_stops_cleanly():
    """A locked wheel (brake capacity above the tyre torque) is held at rest
    by static friction, never turned backwards; the slip regularization lets
    the tyre force fade at v -> 0, so the vehicle stops without reversing and
    StopWhen ends the run."""
    rep = stopping.run(rig=True, surface="dry", abs=False, speed=5.0, t_end=3.0)
    res = rep.result
    assert rep.stopped and res.final("vehicle.v") < 0.1
    assert res["vehicle.v"].min() >= 0.0
    for w in ("wheel_fl", "wheel_rl"):
        assert res[f"{w}.omega"].min() > -0.1      # inside the stick band, never reversing
    # the rear (over-braked) wheel is locked for most of the stop
    locked = res["wheel_rl.slip"] > 0.9
    assert locked.mean() > 0.5
    # distance from the application: at best the whole stop at Burckhardt's peak
    # friction (dry: 1.17 at slip 0.17); at worst the wheels slide at the locked
    # value mu(1) = c1 (1 - exp(-c2)) - c3 = 0.76 after the vehicle has coasted
    # through the pneumatic build-up, bounded by 0.3 s (the rig's chambers pass
    # 60 psig within about 0.1 s, docs/tutorials/abs.md)
    v0 = 5.0
    mu_peak = peak_friction(*surface("dry"))[1]
    mu_locked = float(burckhardt_mu(1.0, *surface("dry")))
    assert mu_peak == pytest.approx(1.17, abs=0.01) and mu_locked == pytest.approx(0.76, abs=0.01)
    assert v0 ** 2 / (2 * mu_peak * G) < rep.distance < v0 ** 2 / (2 * mu_locked * G) + v0 * 0.3


def test_ice_without_abs_the_wheels_lock():
    """On ice (Burckhardt mu <= 0.05) a full application locks both wheels
    within a few tenths of a second: the brake torque at full pressure is
    about 20 times what the tyre can transmit."""
    rep = stopping.run(rig=True, surface="ice", abs=False, speed=10.0, t_end=0.8)
    res = rep.result
    late = res.time > 0.5
    for w in ("wheel_fl", "wheel_rl"):
        assert np.all(res[f"{w}.slip"][late] > 0.95)
    assert rep.lockups == 2


def test_ice_with_abs_slip_in_band_and_near_ideal_deceleration():
    """With ABS on ice (10 m/s, 1.2 s of braking: a full ice stop takes 20 s,
    run by docs/make_abs_figures.py) the wheels do not lock, the mean slip
    stays below the exhaust threshold (the controller band), and the mean
    deceleration once ABS is cycling is at least 92 % of the friction limit
    mu_peak g (mu_peak = 0.05 on Burckhardt's ice), so the stop is at most
    1/0.92 - 1 = 9 % longer than the ideal v0^2 / (2 mu_peak g): the
    documented ABS allowance of docs/tutorials/abs.md."""
    rep = stopping.run(rig=True, surface="ice", abs=True, speed=10.0, t_end=1.2)
    res = rep.result
    assert rep.lockups == 0 and rep.peak_slip < 0.9
    assert rep.cycles >= 2
    abs_ctrl = stopping.controllers(stopping.build(rig=True))[0]
    assert rep.mean_slip < abs_ctrl.slip_exhaust
    decel = (res.at("vehicle.v", 0.4) - res.final("vehicle.v")) / (res.time[-1] - 0.4)
    assert decel >= 0.92 * 0.05 * G
    assert decel <= 0.05 * G * (1 + 1e-6)  # and never better than the friction limit


def test_faster_modulator_stops_no_longer_and_uses_no_more_air():
    """Same ABS braking on ice (rig, 10 m/s, 1.2 s) with a fast modulator (lag
    3 ms, physics.md sec. 6: fast chamber-mounted valves) and a conventional
    one (10 ms): the fast one ends slower (it decelerated more, so its stop is
    no longer: v is monotone in the stop) and draws no more air. On dry
    asphalt the distance changes by less than 0.5 % either way (a 15 m/s
    stop: fast 0.35 % longer; docs/abs_modulator_comparison.md): the claim is
    tested where ABS matters, on ice."""
    fast = stopping.run(rig=True, surface="ice", abs=True, speed=10.0, modulator_lag=3e-3, t_end=1.2)
    slow = stopping.run(rig=True, surface="ice", abs=True, speed=10.0, modulator_lag=10e-3, t_end=1.2)
    assert fast.cycles >= 2 and slow.cycles >= 2
    assert fast.result.final("vehicle.v") <= slow.result.final("vehicle.v")
    assert fast.air <= slow.air


def test_declared_jacobian_pattern_covers_wheels_vehicle_and_links():
    """The assembly's pattern (default declarations of Wheel and Vehicle,
    plus the link chamber.force -> wheel.push_force) must cover a central
    finite-difference Jacobian of the rig at a braking state."""
    net = stopping.build(rig=True)
    asm = net.assemble()
    rng = np.random.default_rng(3)
    x = asm.x0.copy()
    for name, val in {"chamber_fl.p": 5e5, "chamber_rl.p": 6e5, "tee.p": 7e5, "vehicle.a_f": -4.0}.items():
        x[asm.state_index[name]] = val
    x[asm.state_index["chamber_rl.x"]] = 0.03
    x[asm.state_index["wheel_rl.omega"]] *= 0.8
    x = x * (1 + 1e-3 * rng.standard_normal(x.size))
    u = asm.u0.copy()
    S = asm.jac_sparsity.toarray() != 0
    J = np.empty((asm.n_states, asm.n_states))
    for j in range(asm.n_states):
        h = 1e-6 * max(abs(x[j]), asm.state_scale[j])
        e = np.zeros(asm.n_states)
        e[j] = h
        J[:, j] = (asm.rhs(0.0, x + e, u.copy()) - asm.rhs(0.0, x - e, u.copy())) / (2 * h)
    assert not np.any((np.abs(J) > 1e-12) & ~S)
    w, c = asm.state_index["wheel_rl.omega"], asm.state_index["chamber_rl.p"]
    assert J[w, c] != 0 and S[w, c]      # the link: chamber pressure -> brake torque


def test_ebs_controller_sets_axle_pressure_by_signal():
    """EBSController: the demand signal (no pneumatic control line) sets the
    proportional valve's command; with its integral loop on the measured
    pressure, the chamber settles at p_atm + d (p_max - p_atm) within the
    valve's steady offset."""
    from components import Atmosphere, BrakeChamber, ProportionalValve, Supply
    from components.abs import EBSController

    net = netsim.Network("ebs")
    net.add(Supply("s", pressure=901325.0))
    net.add(ProportionalValve("v", supply_area=40e-6, exhaust_area=40e-6, underlap=0.005))
    net.add(BrakeChamber.type30("ch"))
    net.add(Atmosphere("atm"))
    net.connect("s.port", "v.supply")
    net.connect("v.delivery", "ch.port")
    net.connect("v.exhaust", "atm.port")
    ebs = EBSController(["v"], demand=lambda t: 0.5 if t >= 0.05 else 0.0, p_max=901325.0,
                        sensors=["ch.p"], ki=20.0)
    res = net.simulate(t_end=0.4, output_step=1e-3, controllers=[ebs])
    target = 101325.0 + 0.5 * 800e3
    assert res.final("ch.p") == pytest.approx(target, abs=3e3)
    assert res.at("ch.p", 0.04) < 102e3          # nothing before the demand
    times, values = res.commands["v.command"]
    assert times[1] == pytest.approx(0.05)


def test_stopping_layouts_build():
    """bobtail, tractor-trailer and EBS variants assemble with their wheels
    and links; unknown overrides and impossible combinations are errors."""
    for kw, n_wheels in ((dict(), 4), (dict(trailer=True), 8), (dict(control="ebs"), 4)):
        net = stopping.build(**kw)
        assert len(net.meta["stopping"]["wheels"]) == n_wheels
        assert net.assemble().n_states > 50
    net = stopping.build(surface="dry", surface_right="ice")
    assert net["wheel_fr"].params.c1 == pytest.approx(0.05) and net["wheel_fl"].params.c1 > 1.0
    with pytest.raises(netsim.ParameterError, match="unknown override"):
        stopping.build(sped=10.0)
    run_keys = {"abs", "t_end", "t_apply", "output_step", "period", "abs_params", "rtol"}
    for name, sc in stopping.SCENARIOS.items():   # every named stop builds
        stopping.build(**{k: v for k, v in sc["run"].items() if k not in run_keys})
    with pytest.raises(netsim.ParameterError, match="bobtail only"):
        stopping.build(trailer=True, control="ebs")
