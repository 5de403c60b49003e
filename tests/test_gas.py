"""Unit tests of the pure flow physics in :mod:`netsim.gas` (physics.md sec. 1-4).

Every reference value below is either a published number (physics.md) or is
recomputed here from the textbook formula, independently of the code under test.
"""

import math

import numpy as np
import pytest

from netsim import gas
from netsim.gas import (
    B_LAM_DEFAULT,
    CP_AIR,
    GAMMA,
    LAMBDA1,
    LAMBDA2,
    R_AIR,
    R_CRIT,
    flow_function,
    isentropic_temperature,
    iso6358_mass_flow,
    jobson_contraction,
    normalized_flow,
    orifice_mass_flow,
    volume_pressure_rate,
)

G = 1.4
R = 287.05
F_CHOKED = math.sqrt(G / 2.0 * (2.0 / (G + 1.0)) ** ((G + 1.0) / (G - 1.0)))  # 0.48418


def f_sub_ref(r):
    """Subsonic flow function, written out from physics.md sec. 1."""
    r = np.asarray(r, float)
    return np.sqrt(G / (G - 1.0) * (r ** (2.0 / G) - r ** ((G + 1.0) / G)))


# ------------------------------------------------------------------ constants
def test_constants():
    assert GAMMA == 1.4 and R_AIR == 287.05
    assert R_CRIT == pytest.approx((2.0 / 2.4) ** 3.5, rel=1e-15)
    assert round(R_CRIT, 4) == 0.5283
    assert round(LAMBDA1, 4) == 2.6458
    assert round(LAMBDA2, 4) == 0.6847
    assert CP_AIR == pytest.approx(G * R / (G - 1.0), rel=1e-15)


# -------------------------------------------------------------- flow function
def test_flow_function_choked_value():
    assert flow_function(0.0) == pytest.approx(F_CHOKED, rel=1e-14)
    assert round(flow_function(0.0), 4) == 0.4842
    # the whole choked branch is flat
    r = np.linspace(0.0, R_CRIT, 200, endpoint=False)
    np.testing.assert_allclose(flow_function(r), F_CHOKED, rtol=1e-14)


def test_flow_function_zero_at_one():
    assert flow_function(1.0) == 0.0
    assert flow_function(1.0, b_lam=B_LAM_DEFAULT) == 0.0


def test_flow_function_continuous_at_critical_ratio():
    below = flow_function(R_CRIT * (1.0 - 1e-12))
    at = flow_function(R_CRIT)
    above = flow_function(R_CRIT * (1.0 + 1e-12))
    assert abs(at - below) < 1e-13
    assert abs(above - at) < 1e-13
    # the subsonic formula evaluated at r_c gives the choked value
    assert float(f_sub_ref(R_CRIT)) == pytest.approx(F_CHOKED, rel=1e-14)


def test_flow_function_maximum_is_at_critical_ratio():
    """d/dr [r^(2/g) - r^((g+1)/g)] = 0 at r = r_c: the subsonic branch peaks
    there, so the choked value is the maximum of f over [0, 1]."""
    r = np.linspace(0.0, 1.0, 200001)
    f = flow_function(r)
    assert f.max() <= F_CHOKED * (1.0 + 1e-14)
    # the subsonic formula, continued below r_c, is smaller than f_c there too
    rs = np.linspace(0.01, 1.0, 100001)
    fs = f_sub_ref(rs)
    assert abs(rs[np.argmax(fs)] - R_CRIT) < 2e-5
    assert fs.max() == pytest.approx(F_CHOKED, rel=1e-9)
    # strictly decreasing on the subsonic branch
    sub = r > R_CRIT
    assert np.all(np.diff(f[sub]) < 0.0)


def test_flow_function_subsonic_matches_formula():
    r = np.linspace(R_CRIT, 1.0, 1001)
    np.testing.assert_allclose(flow_function(r), f_sub_ref(r), rtol=1e-13, atol=1e-15)


def test_flow_function_laminar_branch():
    b = B_LAM_DEFAULT
    fb = float(f_sub_ref(b))
    r = np.linspace(b, 1.0, 101)
    np.testing.assert_allclose(flow_function(r, b_lam=b), fb * (1.0 - r) / (1.0 - b), rtol=1e-12, atol=1e-16)
    # value-matched at b_lam and unchanged below it
    assert abs(flow_function(b * (1 + 1e-13), b_lam=b) - fb) < 1e-10  # slope fb/(1-b) = 31.6
    r = np.linspace(0.0, b, 1001)
    np.testing.assert_array_equal(flow_function(r, b_lam=b), flow_function(r))


# ------------------------------------------------------------ orifice flow
CDA = 16e-6
T_U = 298.0


def test_orifice_mass_flow_choked_reference():
    """Choked air flow, mdot = Cd a P sqrt(2/(R T)) f_c (Anderson: 0.0404 P Cd a / sqrt(T))."""
    m = orifice_mass_flow(951e3, T_U, 101325.0, 293.15, CDA)
    assert m == pytest.approx(CDA * 951e3 * math.sqrt(2.0 / (R * T_U)) * F_CHOKED, rel=1e-13)
    assert m == pytest.approx(0.0404 * 951e3 * CDA / math.sqrt(T_U), rel=1e-3)


def test_laminar_mdot_continuous_and_monotone_in_dp():
    """Sweep p_u - p_d through the threshold p_d/p_u = b_lam, at fixed p_d
    and at fixed p_u: mdot rises monotonically and has no jump."""
    b = B_LAM_DEFAULT
    pd = 500e3
    pu_thr = pd / b
    pu = np.concatenate([np.linspace(pd, pu_thr, 2001), np.linspace(pu_thr, pd / 0.99, 2001)[1:]])
    m = orifice_mass_flow(pu, T_U, pd, T_U, CDA, b)
    assert np.all(np.diff(m) > 0.0)
    # continuity: the jump across the threshold is no larger than a tiny step
    eps = 1e-9 * pu_thr
    m_lo = orifice_mass_flow(pu_thr - eps, T_U, pd, T_U, CDA, b)
    m_hi = orifice_mass_flow(pu_thr + eps, T_U, pd, T_U, CDA, b)
    slope = (m[-1] - m[0]) / (pu[-1] - pu[0])
    assert abs(m_hi - m_lo) < 10 * slope * 2 * eps
    # fixed upstream, falling downstream pressure
    pu0 = 600e3
    pdv = np.linspace(pu0, 0.98 * pu0, 4001)
    m2 = orifice_mass_flow(pu0, T_U, pdv, T_U, CDA, b)
    assert np.all(np.diff(m2) > 0.0)
    k = np.searchsorted(-pdv, -b * pu0)
    assert abs(m2[k] - m2[k - 1]) < 5 * np.max(np.diff(m2))


def test_laminar_branch_is_linear_with_finite_slope():
    """For r > b_lam at fixed p_d: mdot = Cd a sqrt(2/(RT)) f(b)/(1-b) (p_u - p_d),
    so d mdot / d(dp) is finite at dp = 0 (the pure law has an infinite slope)."""
    b = B_LAM_DEFAULT
    pd = 300e3
    k = CDA * math.sqrt(2.0 / (R * T_U)) * float(f_sub_ref(b)) / (1.0 - b)
    dp = np.array([1e-6, 1e-3, 1.0, 10.0, 100.0, 0.9 * pd * (1 / b - 1)])
    m = orifice_mass_flow(pd + dp, T_U, pd, T_U, CDA, b)
    np.testing.assert_allclose(m / dp, k, rtol=1e-6)
    # without the regularization the slope grows without bound as dp -> 0
    m_pure = orifice_mass_flow(pd + dp[:3], T_U, pd, T_U, CDA, b_lam=None)
    assert np.all(np.diff(m_pure / dp[:3]) < 0) and m_pure[0] / dp[0] > 100 * k


@pytest.mark.parametrize("b_lam", [B_LAM_DEFAULT, 0.995, None])
def test_orifice_flow_finite_at_equal_and_zero_pressure(b_lam):
    with np.errstate(all="raise"):
        for p in (0.0, 1.0, 101325.0, 951e3):
            m = orifice_mass_flow(p, T_U, p, T_U, CDA, b_lam)
            assert m == 0.0 and math.isfinite(m)
        m = orifice_mass_flow(np.zeros(5), T_U, np.zeros(5), T_U, CDA, b_lam)
        assert np.all(m == 0.0)
        # one side empty: choked flow into vacuum, finite
        m = orifice_mass_flow(0.0, T_U, 5e5, T_U, CDA, b_lam)
        assert math.isfinite(m) and m < 0.0


def test_orifice_flow_reverse_antisymmetry():
    rng = np.random.default_rng(1)
    p1 = rng.uniform(0.0, 1.2e6, 2000)
    p2 = rng.uniform(0.0, 1.2e6, 2000)
    p2[:200] = p1[:200] * (1.0 - rng.uniform(0.0, 2e-3, 200))  # many inside the laminar band
    p2[200:220] = p1[200:220]  # equal pressures
    T = 310.0
    fwd = orifice_mass_flow(p1, T, p2, T, CDA)
    rev = orifice_mass_flow(p2, T, p1, T, CDA)
    np.testing.assert_array_equal(fwd, -rev)
    assert np.all(np.sign(fwd) == np.sign(p1 - p2))


def test_orifice_flow_uses_upstream_temperature():
    m_fwd = orifice_mass_flow(5e5, 400.0, 2e5, 250.0, CDA)
    m_rev = orifice_mass_flow(2e5, 250.0, 5e5, 400.0, CDA)
    assert m_fwd == pytest.approx(CDA * 5e5 * math.sqrt(2.0 / (R * 400.0)) * F_CHOKED, rel=1e-13)
    assert m_rev == -m_fwd


# -------------------------------------------------------------- normalized F
def test_normalized_flow_is_f_over_f0():
    r = np.linspace(0.0, 1.0, 1001)
    np.testing.assert_allclose(normalized_flow(r), flow_function(r) / flow_function(0.0), rtol=1e-14)
    # seed's form: (lambda1/lambda2) sqrt(r^(2/g) - r^((g+1)/g)) on the subsonic branch
    rs = r[r >= R_CRIT]
    F_seed = LAMBDA1 / LAMBDA2 * np.sqrt(rs ** (2 / G) - rs ** ((G + 1) / G))
    np.testing.assert_allclose(normalized_flow(rs), F_seed, rtol=1e-12, atol=1e-15)
    assert normalized_flow(0.2) == 1.0 and normalized_flow(1.0) == 0.0
    assert normalized_flow(R_CRIT) == pytest.approx(1.0, rel=1e-14)


# ------------------------------------------------------------------- Jobson
def test_jobson_published_values():
    assert round(jobson_contraction(0.0, 0.611), 4) == 0.8724
    assert round(jobson_contraction(R_CRIT, 0.611), 4) == 0.7414
    assert jobson_contraction(1.0, 0.611) == pytest.approx(0.611, abs=1e-12)


@pytest.mark.parametrize("ci", [0.55, 0.611, 0.7, 0.8, 0.9, 1.0])
def test_jobson_tends_to_ci(ci):
    """Cc(r) -> Ci as r -> 1. For Ci < 1 the approach is linear in 1 - r; at
    Ci = 1 the quadratic has a double root there and the approach is ~ sqrt(1 - r)."""
    eps = (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-7)
    errs = [abs(jobson_contraction(1.0 - e, ci) - ci) for e in eps]
    assert all(a > b for a, b in zip(errs[1:-1], errs[2:]))
    if ci < 1.0:
        assert errs[-2] < 1e-4 and errs[-1] < 1e-6
    else:
        assert errs[-1] < 1e-3
    assert jobson_contraction(1.0, ci) == pytest.approx(ci, abs=1e-12)


@pytest.mark.parametrize("ci", [0.55, 0.611, 0.7, 0.9])
def test_jobson_continuous_at_critical_ratio(ci):
    lo = jobson_contraction(R_CRIT * (1 - 1e-10), ci)
    at = jobson_contraction(R_CRIT, ci)
    hi = jobson_contraction(R_CRIT * (1 + 1e-10), ci)
    assert abs(lo - at) < 1e-9 and abs(hi - at) < 1e-9


@pytest.mark.parametrize("ci", [
    0.55, 0.611, 0.65, 0.7, 0.74,
    # Found while writing these tests: with constant f_d the formula of physics.md
    # sec. 2 is monotone only for Ci <= 0.75; above, Cc dips below Ci (e.g. Ci = 0.9:
    # Cc(0.8) = 0.8387) before rising back to Ci at r = 1. The code follows the
    # formula; Orifice accepts ci up to 1. See the test report.
    pytest.param(0.8, marks=pytest.mark.xfail(strict=True, reason="Jobson formula non-monotone for Ci > 0.75")),
    pytest.param(0.9, marks=pytest.mark.xfail(strict=True, reason="Jobson formula non-monotone for Ci > 0.75")),
])
def test_jobson_monotone_decreasing(ci):
    r = np.linspace(0.0, 1.0, 20001)
    cc = jobson_contraction(r, ci)
    assert np.all(np.diff(cc) <= 1e-12)
    assert np.all(np.diff(cc[:-2]) < 0.0)
    assert np.all(cc >= ci - 1e-12)
    # including the stitch at 1 - 1e-6 where the 0/0 limit takes over
    r = 1.0 - np.geomspace(1e-3, 1e-9, 200)
    assert np.all(np.diff(jobson_contraction(r, ci)) <= 1e-12)


def test_jobson_matches_formula():
    """Independent transcription of physics.md sec. 2."""
    ci = 0.611
    fd = 1 / ci - 1 / (2 * ci**2)
    phic2 = G * (2 / (G + 1)) ** ((G + 1) / (G - 1))
    rc = (2 / (G + 1)) ** (G / (G - 1))
    for r in (0.0, 0.1, 0.3, 0.5, rc, 0.6, 0.8, 0.95, 0.999):
        if r > rc:
            phi2 = 2 * G / (G - 1) * (r ** (2 / G) - r ** ((G + 1) / G))
            cc = (1 - math.sqrt(1 - 4 * fd * r ** (2 / G) * (1 - r) / phi2)) / (2 * fd * r ** (1 / G))
        else:
            b = (rc - r) * rc ** (1 / G) / phic2
            cc = (1 + b - math.sqrt((1 + b) ** 2 - 4 * fd * rc ** (2 / G) * (1 - r) / phic2)) / (2 * fd * rc ** (1 / G))
        assert jobson_contraction(r, ci) == pytest.approx(cc, rel=1e-12), r


# ----------------------------------------------------------------- ISO 6358
def test_iso6358_with_critical_b_matches_isentropic():
    """With C rho0 sqrt(T0) = Cd a sqrt(2/R) f_c both laws give the same choked
    flow; with b = r_c the ellipse stays within 0.2 % of choked flow of the
    isentropic law (physics.md sec. 3: about 0.15 %)."""
    C, rho0, T0 = 1e-8, 1.185, 293.15
    cda = C * rho0 * math.sqrt(T0) / (math.sqrt(2.0 / R) * F_CHOKED)
    assert cda * 1e6 / (C * 1e8) == pytest.approx(5.02, rel=1e-3)  # Cd a [mm^2] ~ 5.02 C [dm^3/(s bar)]
    pu, Tu = 800e3, 310.0
    r = np.linspace(0.0, 1.0, 100001)
    iso = iso6358_mass_flow(pu, Tu, r * pu, C, R_CRIT)
    ise = orifice_mass_flow(pu, Tu, r * pu, Tu, cda, b_lam=None)
    err = np.max(np.abs(iso - ise)) / iso[0]
    assert err < 2e-3
    assert err > 1e-3  # it is an approximation, not the same law
    np.testing.assert_allclose(iso[r <= R_CRIT], ise[r <= R_CRIT], rtol=1e-12)
    assert iso[-1] == 0.0


def test_iso6358_formula():
    C, b = 2e-8, 0.3
    pu, Tu = 6e5, 300.0
    ch = C * 1.185 * pu * math.sqrt(293.15 / Tu)
    assert iso6358_mass_flow(pu, Tu, 1e5, C, b) == pytest.approx(ch, rel=1e-14)
    r = 0.65
    assert iso6358_mass_flow(pu, Tu, r * pu, C, b) == pytest.approx(ch * math.sqrt(1 - ((r - b) / (1 - b)) ** 2), rel=1e-14)


# ---------------------------------------------------------- isentropic T, rates
def test_isentropic_temperature():
    assert isentropic_temperature(951e3, 101325.0, 298.0) == pytest.approx(298.0 * (951e3 / 101325.0) ** (0.4 / 1.4), rel=1e-14)
    assert round(isentropic_temperature(951e3, 101325.0, 298.0), 1) == 565.0
    assert isentropic_temperature(5e5, 5e5, 300.0) == 300.0
    # below 1 Pa (solver trial states only) the pressure is floored at 1 Pa so T stays > 0
    T_floor = 300.0 * (1.0 / 5e5) ** (0.4 / 1.4)
    assert isentropic_temperature(0.0, 5e5, 300.0) == pytest.approx(T_floor, rel=1e-12)
    assert isentropic_temperature(-1e5, 5e5, 300.0) == pytest.approx(T_floor, rel=1e-12)
    assert T_floor > 0
    # round trip: p0 -> p1 -> p0
    T1 = isentropic_temperature(2e5, 8e5, 320.0)
    assert isentropic_temperature(8e5, 2e5, T1) == pytest.approx(320.0, rel=1e-14)


def test_volume_pressure_rate_modes():
    p, T, V, m = 3e5, 310.0, 2e-3, 1.5e-3
    # rigid volume, net inflow m
    iso = volume_pressure_rate("isothermal", p, T, V, 0.0, m, 0.0)
    assert iso == pytest.approx(R * T * m / V, rel=1e-14)
    isen = volume_pressure_rate("isentropic", p, T, V, 0.0, m, 0.0)
    assert isen == pytest.approx(G * iso, rel=1e-14)
    # adiabatic: (gamma-1) H / V with H = cp T_source mdot
    Ts = 350.0
    ad = volume_pressure_rate("adiabatic", p, T, V, 0.0, m, CP_AIR * Ts * m)
    assert ad == pytest.approx(G * R * Ts * m / V, rel=1e-13)
    # outflow: H = cp T mdot with the volume's own T -> identical to isentropic
    ad_out = volume_pressure_rate("adiabatic", p, T, V, 0.0, -m, CP_AIR * T * -m)
    assert ad_out == pytest.approx(volume_pressure_rate("isentropic", p, T, V, 0.0, -m, 0.0), rel=1e-13)
    # moving boundary, no flow: -P V'/V isothermal, -gamma P V'/V otherwise
    dV = 1e-3
    assert volume_pressure_rate("isothermal", p, T, V, dV, 0.0, 0.0) == pytest.approx(-p * dV / V, rel=1e-14)
    assert volume_pressure_rate("isentropic", p, T, V, dV, 0.0, 0.0) == pytest.approx(-G * p * dV / V, rel=1e-14)
    assert volume_pressure_rate("adiabatic", p, T, V, dV, 0.0, 0.0) == pytest.approx(-G * p * dV / V, rel=1e-14)
    # element-wise on arrays
    out = volume_pressure_rate("isothermal", np.full(3, p), np.full(3, T), np.full(3, V), np.zeros(3), np.array([0, m, -m]), np.zeros(3))
    np.testing.assert_allclose(out, [0.0, iso, -iso], rtol=1e-14)
    assert set(gas.THERMAL_MODES) == {"isothermal", "isentropic", "adiabatic"}


def test_compiled_kernels_equal_reference():
    """The numba ufuncs used in the right-hand side equal the numpy reference
    implementations to rounding, over random states including equal pressures,
    zero pressure and reverse flow."""
    from netsim import gas

    rng = np.random.default_rng(1)
    n = 20000
    p1 = rng.uniform(0, 2e6, n)
    p2 = rng.uniform(0, 2e6, n)
    p2[:500] = p1[:500]
    p2[500:1000] = p1[500:1000] * (1 - rng.uniform(0, 2e-3, 500))
    p1[1000:1100] = 0.0
    T1, T2 = rng.uniform(200, 600, n), rng.uniform(200, 600, n)
    a = rng.uniform(0, 1e-4, n)
    fast = gas.orifice_mass_flow(p1, T1, p2, T2, a)
    ref = gas.orifice_mass_flow_reference(p1, T1, p2, T2, a)
    assert np.all(np.isfinite(fast))
    assert np.allclose(fast, ref, rtol=1e-12, atol=1e-18)
    Tf = gas.isentropic_temperature(p1, 101325.0, 298.0)
    assert np.allclose(Tf, gas.isentropic_temperature_reference(p1, 101325.0, 298.0), rtol=1e-12)


def test_orifice_flow_blends_upstream_temperature():
    """gas.orifice_flow: outside the laminar band it is the plain law with the
    upstream side's temperature; inside, the flow is continuous with a
    continuous slope across p1 = p2 although T1 != T2 (the plain law's slope
    jumps by sqrt(T1/T2) there), and H = cp T_u mdot."""
    from netsim import gas

    p2, T1, T2, cda = 3e5, 400.0, 300.0, 1e-5
    # outside the band: identical to the plain law
    for p1 in (6e5, 1.5e5):
        m, H = gas.orifice_flow(p1, T1, p2, T2, cda)
        assert m == pytest.approx(gas.orifice_mass_flow(p1, T1, p2, T2, cda), rel=1e-12)
        Tu = T1 if p1 > p2 else T2
        assert H == pytest.approx(gas.CP_AIR * Tu * m, rel=1e-12)
    # across zero flow: slopes from the left and right agree
    h = 1e-4
    d = lambda p: (gas.orifice_flow(p + h, T1, p2, T2, cda)[0] - gas.orifice_flow(p - h, T1, p2, T2, cda)[0]) / (2 * h)
    assert d(p2 + 0.01) == pytest.approx(d(p2 - 0.01), rel=1e-3)
    plain = lambda p: (gas.orifice_mass_flow(p + h, T1, p2, T2, cda) - gas.orifice_mass_flow(p - h, T1, p2, T2, cda)) / (2 * h)
    assert plain(p2 + 0.01) / plain(p2 - 0.01) == pytest.approx(np.sqrt(T2 / T1), rel=1e-3)
    assert gas.orifice_flow(p2, T1, p2, T2, cda)[0] == 0.0
    assert np.isfinite(gas.orifice_flow(5e5, 300.0, 2e5, 300.0, cda, b_lam=None)[0])
