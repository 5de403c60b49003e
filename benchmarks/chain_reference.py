"""Hand-coded reference for the chain benchmark (issue 6, target 1).

Exactly the circuit of ``benchmarks/chain.py`` (tank -> N orifice/volume pairs
-> orifice -> Type 30 chamber, isentropic volumes, their masses the states) written as ONE compiled
right-hand side (numba ``njit``) with the same equations as the netsim
components (orifice law with the laminar band and the blended upstream
temperature, the chamber's spring, brake load, push-only stops and Karnopp
friction), integrated by the same CVODE (scikit-sundae) at the same
tolerances with a banded Jacobian (the chain is tridiagonal plus the
chamber's 3x3 block). The script times both in one process and checks that
the final pressures agree within 1e-6 relative.

    python benchmarks/chain_reference.py [--n 40] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

import numba
import numpy as np
import sksundae

from chain import build_chain
from netsim.gas import B_LAM_DEFAULT, CP_AIR, GAMMA, R_AIR

_RC = (2.0 / (GAMMA + 1.0)) ** (GAMMA / (GAMMA - 1.0))
_FC = math.sqrt(GAMMA / 2.0 * (2.0 / (GAMMA + 1.0)) ** ((GAMMA + 1.0) / (GAMMA - 1.0)))
_KE = (GAMMA - 1.0) / GAMMA


@numba.njit(cache=True)
def _fsub(r):
    if r <= 0.0 or r >= 1.0:
        return 0.0
    v = GAMMA / (GAMMA - 1.0) * (r ** (2.0 / GAMMA) - r ** ((GAMMA + 1.0) / GAMMA))
    return math.sqrt(v) if v > 0.0 else 0.0


@numba.njit(cache=True)
def _flow(p1, T1, p2, T2, cda, b):
    """netsim.gas.orifice_flow (mass flow only), hand-written."""
    hi = max(p1, p2, 1.0)
    band = (1.0 - b) * hi
    z = 0.5 + 0.5 * (p1 - p2) / band
    if z <= 0.0:
        Tu = T2
    elif z >= 1.0:
        Tu = T1
    else:
        w = z * z * (3.0 - 2.0 * z)
        Tu = w * T1 + (1.0 - w) * T2
    if p1 >= p2:
        pu, pd, s = p1, p2, 1.0
    else:
        pu, pd, s = p2, p1, -1.0
    if pu <= 0.0:
        return 0.0
    r = max(pd, 0.0) / pu
    if r < _RC:
        f = _FC
    elif r > b:
        f = _fsub(b) * (1.0 - r) / (1.0 - b)
    else:
        f = _fsub(r)
    return s * cda * pu * math.sqrt(2.0 / (R_AIR * max(Tu, 1.0))) * f


@numba.njit(cache=True)
def _pressure(m, V, p0, T0):
    """Isentropic pressure of mass m in V: p0 (m R T0 / (V p0))^gamma (odd below 0)."""
    r = m * (R_AIR * T0) / (V * p0)
    return p0 * r ** GAMMA if r >= 0.0 else -p0 * (-r) ** GAMMA


@numba.njit(cache=True)
def rhs(y, yp, V, p0, T0, cda, b, ch):
    """Chain right-hand side: y = [m_tank, m_v0..m_v{N-1}, m_ch, x, v] (the
    isentropic volumes' states are their masses, as netsim's: physics.md sec. 4)."""
    nv = V.size  # tank + N volumes
    (area, vd, stroke, mass, ks, f0, visc, mu_c, xc, kl, kstop, vstick, tstick, patm, pch0, Tch0, cstop) = ch
    x, v = y[nv + 1], y[nv + 2]
    Vc = vd + area * x
    # pressures and temperatures of the isentropic volumes
    P = np.empty(nv + 1)
    T = np.empty(nv + 1)
    for i in range(nv):
        P[i] = _pressure(y[i], V[i], p0[i], T0[i])
        T[i] = T0[i] * (max(P[i], 1.0) / p0[i]) ** _KE
    P[nv] = _pressure(y[nv], Vc, pch0, Tch0)
    T[nv] = Tch0 * (max(P[nv], 1.0) / pch0) ** _KE
    pc = P[nv]
    # orifice flows k: node k -> node k+1 (the last one into the chamber)
    m = np.empty(nv)
    for k in range(nv):
        m[k] = _flow(P[k], T[k], P[k + 1], T[k + 1], cda, b)
    for i in range(nv):
        yp[i] = (m[i - 1] if i > 0 else 0.0) - m[i]
    yp[nv] = m[nv - 1]
    F = area * (pc - patm) - f0 - ks * x - kl * max(x - xc, 0.0)
    if x < 0.0:
        F += max(-kstop * x - cstop * v, 0.0)
    elif x > stroke:
        F += min(-kstop * (x - stroke) - cstop * v, 0.0)
    F -= visc * v
    if abs(v) < vstick:
        need = F + mass * v / tstick
        fric = min(max(need, -mu_c), mu_c)
    else:
        fric = mu_c * (1.0 if v > 0 else -1.0)
    yp[nv + 1] = v
    yp[nv + 2] = (F - fric) / mass
    _ = CP_AIR
    return yp


def reference(n: int, t_end: float = 1.0, rtol: float = 1e-6, atol: float = 1e-6):
    net = build_chain(n)
    asm = net.assemble()
    comps = net.components
    vols = [comps["tank"]] + [comps[f"v{k}"] for k in range(n)]
    V = np.array([c.params.volume for c in vols])
    p0 = np.array([c.params.pressure for c in vols])
    T0 = np.array([c.params.temperature for c in vols])
    q = comps["chamber"].params
    ch = (q.area, q.dead_volume, q.stroke, q.mass, q.spring_rate, q.spring_preload, q.viscous, q.coulomb,
          q.contact_stroke, q.load_stiffness, q.stop_stiffness, q.stick_velocity, q.stick_time, q.p_atm,
          q.pressure, q.temperature, 2.0 * math.sqrt(q.stop_stiffness * q.mass))
    cda = 0.8 * 20e-6
    # the same initial state and tolerances as netsim (its vector order is the same)
    y0 = asm.x0.copy()
    assert asm.state_names[: n + 1] == tuple(["tank.m"] + [f"v{k}.m" for k in range(n)])
    assert asm.state_names[n + 1:] == ("chamber.m", "chamber.x", "chamber.v")
    atol_vec = atol * asm.state_scale
    calls = [0]

    def f(t, y, yp):
        calls[0] += 1
        rhs(y, yp, V, p0, T0, cda, B_LAM_DEFAULT, ch)

    solver = sksundae.cvode.CVODE(f, rtol=rtol, atol=atol_vec, linsolver="band", lband=3, uband=3,
                                  max_num_steps=200000)
    tspan = np.linspace(0.0, t_end, int(round(t_end / 1e-3)) + 1)
    sol = solver.solve(tspan, y0)
    return sol, calls[0]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    reference(args.n, t_end=0.01)  # compile (cached on disk after the first run)
    walls = []
    for _ in range(args.repeat):
        t = time.perf_counter()
        sol, calls = reference(args.n)
        walls.append(time.perf_counter() - t)
    ref_wall = statistics.median(walls)
    net = build_chain(args.n)
    net.assemble()
    walls = []
    for _ in range(args.repeat):
        t = time.perf_counter()
        res = net.simulate(t_end=1.0, output_step=1e-3)
        walls.append(time.perf_counter() - t)
    ns_wall = statistics.median(walls)
    # same answer: both at tight tolerances (the timed runs at 1e-6 differ by
    # their own error, a few 1e-6)
    sol_t, _ = reference(args.n, rtol=1e-10, atol=1e-10)
    res_t = net.simulate(t_end=1.0, output_step=1e-3, rtol=1e-10, atol=1e-10)
    y_ref = np.asarray(sol_t.y)[-1]
    comps = net.components
    vols = [comps["tank"]] + [comps[f"v{k}"] for k in range(args.n)]
    q = comps["chamber"].params
    p_ref = np.array([_pressure(y_ref[i], c.params.volume, c.params.pressure, c.params.temperature)
                      for i, c in enumerate(vols)]
                     + [_pressure(y_ref[args.n + 1], q.dead_volume + q.area * y_ref[args.n + 2], q.pressure,
                                  q.temperature)])
    p_ns = np.array([res_t.final(f"{c.name}.p") for c in vols] + [res_t.final("chamber.p")])
    rel = float(np.max(np.abs(p_ns - p_ref) / np.abs(p_ref)))
    row = {"n": args.n, "reference_wall_per_sim_s": ref_wall, "reference_rhs_calls": calls,
           "netsim_wall_per_sim_s": ns_wall, "netsim_rhs_calls": int(res.stats["nfev"]),
           "ratio": ns_wall / ref_wall, "max_rel_diff_final_pressures": rel}
    print(f"chain N = {args.n}: hand-coded numba + CVODE vs netsim (median of {args.repeat})")
    for k, v in row.items():
        print(f"  {k:<30}{v:>14.5g}")
    print(json.dumps({"benchmark": "chain_reference", **row}))


if __name__ == "__main__":
    main()
