"""The filter bank against dense, independent computations."""

import numpy as np
import pytest

from sketchwb_core import filterbank as fb
from sketchwb_core.bspline import CurveError
from oracles import cox_de_boor, gauss_nodes, uniform_level_knots


@pytest.mark.parametrize("j", [1, 2, 3, 4, 5, 6, 7, 8])
def test_gram_matches_dense_quadrature(j):
    x, w = gauss_nodes(np.linspace(0, 1, 2**j + 1), 6)
    B = cox_de_boor(uniform_level_knots(j), 3, x)
    G = B.T @ (w[:, None] * B)
    assert np.allclose(fb.gram_matrix(j).toarray(), G, rtol=0, atol=1e-14 * G.max() * 10)


@pytest.mark.parametrize("j", [1, 2, 3, 4, 6, 7, 9])
def test_refinement_reproduces_the_coarse_curve(j):
    rng = np.random.default_rng(j)
    c = rng.normal(size=(fb.n_poles_of_level(j - 1), 2))
    x = np.linspace(0, 1, 777)
    coarse = cox_de_boor(uniform_level_knots(j - 1), 3, x) @ c
    fine = cox_de_boor(uniform_level_knots(j), 3, x) @ (fb.refinement_matrix(j) @ c)
    assert np.allclose(coarse, fine, atol=1e-13)


@pytest.mark.parametrize("j", [1, 2, 3, 4, 5, 6, 7, 8])
def test_wavelets_are_orthogonal_to_the_coarse_space(j):
    x, w = gauss_nodes(np.linspace(0, 1, 2**j + 1), 6)
    Bf = cox_de_boor(uniform_level_knots(j), 3, x)
    Bc = cox_de_boor(uniform_level_knots(j - 1), 3, x)
    Q = fb.wavelet_matrix(j).toarray()
    inner = Bc.T @ (w[:, None] * (Bf @ Q))
    assert np.abs(inner).max() < 1e-13
    # together with the coarse space they span the fine space
    PQ = np.hstack([fb.refinement_matrix(j).toarray(), Q])
    assert PQ.shape[0] == PQ.shape[1]
    assert np.linalg.cond(PQ) < 1e3


def test_interior_wavelet_is_finkelstein_salesin():
    Q = fb.wavelet_matrix(8).toarray()
    for k in (3, 40, 64, 100):
        col = Q[:, k]
        nz = col[np.abs(col) > 1e-14]
        assert nz.size == 11
        assert np.allclose(nz / nz[0], [1, -124, 1677, -7904, 18482, -24264, 18482, -7904, 1677, -124, 1], rtol=1e-9)


@pytest.mark.parametrize("j", [fb.REFERENCE_LEVEL + 1, fb.REFERENCE_LEVEL + 3])
def test_assembled_levels_equal_direct_ones(j):
    assert np.allclose(fb.gram_matrix(j).toarray(), fb._gram_direct(j), atol=1e-17)
    assert np.allclose(fb.refinement_matrix(j).toarray(), fb._refinement_direct(j), atol=1e-15)
    assert np.allclose(fb.wavelet_matrix(j).toarray(), fb._wavelet_direct(j), atol=1e-9)


@pytest.mark.parametrize("j", [1, 2, 3, 5, 8, 12])
def test_decomposition_then_reconstruction_is_exact(j):
    rng = np.random.default_rng(100 + j)
    C = rng.normal(size=(fb.n_poles_of_level(j), 3)) * 1e3
    Cc, D = fb.analysis_step(C, j)
    R = fb.synthesis_step(Cc, D, j)
    assert np.abs(R - C).max() <= 1e-12 * np.abs(C).max()


def test_pole_counts():
    assert [fb.n_poles_of_level(j) for j in range(4)] == [4, 5, 7, 11]
    assert fb.level_of_pole_count(35) == 5
    for bad in (3, 6, 12, 0, -1):
        with pytest.raises(CurveError, match="2\\*\\*j \\+ 3"):
            fb.level_of_pole_count(bad)
    with pytest.raises(CurveError, match="level"):
        fb.refinement_matrix(0)
