"""The filter's covariance time update with dynamic-parameter columns (a spacecraft's Cr,
estimated or considered) against the dense product ``Phi M Phi^T`` of the augmented state
``[spacecraft states, estimated parameters, consider parameters]`` written out in numpy."""

from __future__ import annotations

import numpy as np
import pytest

from liaison_cli.estimation.time_update import block_time_update, dynamic_parameter_update


def _spd(rng: np.random.Generator, n: int) -> np.ndarray:
    a = rng.standard_normal((n, n))
    return a @ a.T + n * np.eye(n)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_time_update_equals_the_dense_augmented_product(seed):
    """Two spacecraft, a range bias (estimated, no dynamics), spacecraft 0's Cr estimated and
    spacecraft 1's considered beside a second consider parameter: ``P``, ``C`` after the
    kernel's update equal the blocks of ``Phi M Phi^T`` for the dense ``Phi`` (STM blocks, the
    Cr columns, ones for the parameters; M = [[P, C], [C^T, B]]) to rounding."""
    rng = np.random.default_rng(seed)
    n_sc, p, q = 2, 2, 2  # estimated: [bias, Cr_0]; considered: [Cr_1, clock]
    n = 6 * n_sc + p
    M = _spd(rng, n + q)
    P, C, B = M[:n, :n].copy(), M[:n, n:].copy(), M[n:, n:].copy()
    Phi = rng.standard_normal((n_sc, 6, 6))
    psi = rng.standard_normal((n_sc, 6)) * 10.0
    estimated = np.array([6 * n_sc + 1, -1], dtype=np.int64)
    considered = np.array([-1, 0], dtype=np.int64)

    dense = np.eye(n + q)
    for s in range(n_sc):
        dense[6 * s : 6 * s + 6, 6 * s : 6 * s + 6] = Phi[s]
    dense[0:6, 6 * n_sc + 1] = psi[0]
    dense[6:12, n + 0] = psi[1]
    expected = dense @ M @ dense.T

    block_time_update(P, C, Phi, n_sc, np.empty((6, 6)), np.empty(6))
    dynamic_parameter_update(P, C, B, psi, estimated, considered, np.empty(n))
    np.testing.assert_allclose(P, expected[:n, :n], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(C, expected[:n, n:], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(B, expected[n:, n:], rtol=0, atol=0)  # B stays
    np.testing.assert_array_equal(P, P.T)


def test_no_dynamic_parameter_leaves_the_block_update():
    """With every index -1 the update is the block-diagonal one, bit for bit."""
    rng = np.random.default_rng(5)
    n = 13
    P = _spd(rng, n)
    C = rng.standard_normal((n, 1))
    Phi = rng.standard_normal((2, 6, 6))
    block_time_update(P, C, Phi, 2, np.empty((6, 6)), np.empty(6))
    P1, C1 = P.copy(), C.copy()
    none = np.full(2, -1, dtype=np.int64)
    dynamic_parameter_update(P, C, np.eye(1), np.ones((2, 6)), none, none, np.empty(n))
    np.testing.assert_array_equal(P, P1)
    np.testing.assert_array_equal(C, C1)
