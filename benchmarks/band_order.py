"""Benchmark: the banded LU's state ordering (issue 12 item 7, speed).

For the default bobtail, its service brakes alone and the tractor-trailer:
the band of scipy's single-start reverse Cuthill-McKee against
``netsim.solver.band_order`` (several starts), the time to find each, and a
1 s full application under each ordering (CVODE, rtol 1e-6): the CPU time
(``time.process_time``, min of ``--repeat`` runs after a warm-up), the
right-hand-side calls and the largest difference of the chamber pressures
between the two orderings [Pa] (round-off changes the step sequence, so the
answers agree to the solver tolerance, not to the bit). Prints a table and
one JSON line.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np
from scipy.sparse.csgraph import reverse_cuthill_mckee

from layouts import bobtail, tractor_trailer
from netsim import solver
from netsim.signals import Step


def single_start(asm):
    """scipy's reverse Cuthill-McKee (the ordering before band_order) and its bandwidth."""
    S = asm.jac_sparsity.tocsr()
    perm = np.asarray(reverse_cuthill_mckee((S + S.T).tocsr(), symmetric_mode=True), dtype=np.intp)
    P = S[perm][:, perm].tocoo()
    return perm, int(np.max(np.abs(P.row - P.col)))


CASES = {
    "bobtail": (bobtail.build, {"foot_valve.pedal": Step(0.0, 0.0, 1.0)}),
    "bobtail service brakes": (lambda: bobtail.build(parking=False, charging=False),
                               {"foot_valve.pedal": Step(0.0, 0.0, 1.0)}),
    "tractor_trailer": (tractor_trailer.build, {"foot_valve.pedal": Step(0.0, 0.0, 1.0)}),
}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cases", nargs="*", default=list(CASES))
    a = ap.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.2f}")
    orderings = {"single start (scipy)": single_start, "band_order": solver._band_order}
    rows = []
    for name in a.cases:
        build, inputs = CASES[name]
        res = {}
        for label, order in orderings.items():
            solver._band_order = order
            net = build()
            asm = net.assemble()
            t = time.perf_counter()
            _, bw = order(asm)
            t_order = time.perf_counter() - t
            net.simulate(1.0, inputs=inputs)  # warm-up: compilation, the assembly's caches
            cpu = []
            for _ in range(a.repeat):
                t = time.process_time()
                r = net.simulate(1.0, inputs=inputs)
                cpu.append(time.process_time() - t)
            res[label] = r
            rows.append(dict(network=name, ordering=label, states=asm.n_states, band=bw,
                             order_ms=round(t_order * 1e3, 1), cpu_s=round(min(cpu), 3),
                             rhs_calls=int(r.stats["rhs_calls"])))
        solver._band_order = orderings["band_order"]
        a_, b_ = res.values()
        chambers = [n for n in a_.names if n.startswith("chamber") and n.endswith(".p")]
        dp = max(float(np.max(np.abs(a_[n] - b_[n]))) for n in chambers)
        rows[-1]["max_chamber_dp_Pa"] = rows[-2]["max_chamber_dp_Pa"] = round(dp, 3)
    print(f"{'network':24s} {'ordering':22s} {'states':>6s} {'band':>5s} {'order [ms]':>10s} "
          f"{'CPU 1 s [s]':>11s} {'rhs calls':>9s} {'max chamber dp [Pa]':>19s}")
    for r in rows:
        print(f"{r['network']:24s} {r['ordering']:22s} {r['states']:6d} {r['band']:5d} {r['order_ms']:10.1f} "
              f"{r['cpu_s']:11.3f} {r['rhs_calls']:9d} {r['max_chamber_dp_Pa']:19.3f}")
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
