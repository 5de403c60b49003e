"""netsim.solver.band_order: the state ordering of CVODE's and the compiled
integrators' banded LU (issue 12 item 7, speed)."""

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import reverse_cuthill_mckee

from layouts import bobtail, tractor_trailer
from netsim.solver import band_order


def _bandwidth(S, perm):
    P = S[perm][:, perm].tocoo()
    return int(np.max(np.abs(P.row - P.col))) if P.nnz else 0


@pytest.mark.parametrize("n,k,seed", [(40, 1, 0), (60, 2, 1), (200, 3, 2)])
def test_a_shuffled_band_matrix_gets_its_band_back(n, k, seed):
    """A band matrix of half-width k, its rows and columns shuffled by one
    random permutation: some ordering has bandwidth k (the original), and a
    band's level structure from an end state has width k, so the ordering
    found is within k of the optimum: bw <= 2k - 1 and a permutation."""
    rng = np.random.default_rng(seed)
    B = sp.diags([np.ones(n - abs(d)) for d in range(-k, k + 1)], list(range(-k, k + 1)), shape=(n, n)).tocsr()
    q = rng.permutation(n)
    S = B[q][:, q]
    perm, bw = band_order(S)
    assert sorted(perm.tolist()) == list(range(n))
    assert bw == _bandwidth(S, perm) and k <= bw <= max(1, 2 * k - 1)


def test_disconnected_components_and_trivial_patterns():
    S = sp.block_diag([sp.eye(3), sp.diags([1, 1, 1], [-1, 0, 1], shape=(4, 4)), sp.eye(1)]).tocsr()
    perm, bw = band_order(S)
    assert sorted(perm.tolist()) == list(range(8)) and bw == 1
    assert band_order(sp.eye(5).tocsr())[1] == 0


@pytest.mark.parametrize("build,bw_max", [(bobtail.build, 44), (lambda: bobtail.build(parking=False, charging=False), 26),
                                          (tractor_trailer.build, 71)])
def test_layout_bands_are_narrower_than_a_single_start(build, bw_max):
    """Never wider than scipy's single-start reverse Cuthill-McKee (kept
    unless strictly narrower), and on the layouts much narrower: 77 -> 44,
    46 -> 26 and 95 -> 71 when this was written (the banded LU costs
    ~ n bw^2, so a third to two thirds less)."""
    S = build().assemble().jac_sparsity.tocsr()
    base = np.asarray(reverse_cuthill_mckee((S + S.T).tocsr(), symmetric_mode=True))
    perm, bw = band_order(S)
    assert bw == _bandwidth(S, perm) and bw <= bw_max < _bandwidth(S, base)
