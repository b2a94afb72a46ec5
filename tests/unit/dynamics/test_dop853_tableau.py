"""The vendored DOP853 tableau: equal to scipy's transcription, and of the orders it claims.

scipy's private ``scipy.integrate._ivp.dop853_coefficients`` is used here as a test oracle only
(the package itself must not import it: ``tests/test_architecture.py``). The order conditions
are checked independently of any transcription, by Butcher's rooted-tree conditions
``b . Phi(t) = 1 / gamma(t)`` for every rooted tree ``t`` up to the order (Hairer, Norsett &
Wanner, *Solving ODEs I*, 2nd ed., section II.2, Theorem 2.13): 200 conditions for order 8.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from liaison_cli.dynamics import dop853_tableau as tableau

#: Every order condition of the claimed order holds to float64 rounding (observed <= 1.1e-15);
#: the first condition beyond it fails by >= 2.7e-5, so 1e-13 separates the two by 8 decades.
ORDER_CONDITION_TOL = 1e-13

ARRAYS = ("C", "A", "B", "E3", "E5", "D")


@functools.cache
def _rooted_trees(order: int) -> tuple[tuple, ...]:
    """Rooted trees with ``order`` nodes, each a tuple of its child subtrees in canonical order."""
    if order == 1:
        return ((),)
    found = set()
    for children in _forests(order - 1, None):
        found.add(tuple(sorted(children, key=repr)))
    return tuple(sorted(found, key=repr))


def _forests(n_nodes: int, largest: tuple | None):
    """Multisets of rooted trees with ``n_nodes`` nodes in all, members in non-increasing order."""
    if n_nodes == 0:
        yield ()
        return
    for size in range(1, n_nodes + 1):
        for tree in _rooted_trees(size):
            key = (size, repr(tree))
            if largest is not None and key > largest:
                continue
            for rest in _forests(n_nodes - size, key):
                yield (tree, *rest)


def _size(tree: tuple) -> int:
    return 1 + sum(_size(child) for child in tree)


def _density(tree: tuple) -> int:
    """Butcher's ``gamma(t)``: the tree's order times its children's densities."""
    return _size(tree) * int(np.prod([_density(child) for child in tree]))


def _stage_weights(a: np.ndarray, tree: tuple) -> np.ndarray:
    """``Phi_i(t)`` without the final ``b``: the product over children of ``A @ Phi(child)``."""
    phi = np.ones(a.shape[0])
    for child in tree:
        phi = phi * (a @ _stage_weights(a, child))
    return phi


def _worst_order_residual(b: np.ndarray, order: int) -> float:
    a = np.asarray(tableau.A[: tableau.N_STAGES, : tableau.N_STAGES])
    return max(
        abs(b @ _stage_weights(a, tree) - 1.0 / _density(tree)) for tree in _rooted_trees(order)
    )


def test_tree_enumeration_counts_match_oeis_a000081():
    """The numbers of rooted trees of orders 1-8 (1, 1, 2, 4, 9, 20, 48, 115) are OEIS A000081;
    a wrong enumerator would leave order conditions unchecked."""
    counts = [len(_rooted_trees(n)) for n in range(1, 9)]
    assert counts == [1, 1, 2, 4, 9, 20, 48, 115]


@pytest.mark.parametrize("name", ARRAYS)
def test_vendored_arrays_equal_scipys_transcription_bit_for_bit(name):
    oracle = pytest.importorskip("scipy.integrate._ivp.dop853_coefficients")
    vendored, expected = getattr(tableau, name), getattr(oracle, name)
    assert vendored.dtype == np.float64 and vendored.shape == expected.shape
    assert np.array_equal(vendored.view(np.uint64), expected.view(np.uint64)), name


def test_vendored_sizes_equal_scipys():
    oracle = pytest.importorskip("scipy.integrate._ivp.dop853_coefficients")
    assert (tableau.N_STAGES, tableau.N_STAGES_EXTENDED, tableau.INTERPOLATOR_POWER) == (
        oracle.N_STAGES,
        oracle.N_STAGES_EXTENDED,
        oracle.INTERPOLATOR_POWER,
    )


@pytest.mark.parametrize("name", ARRAYS)
def test_arrays_are_read_only(name):
    """A caller cannot change the integrator by writing into its tableau."""
    with pytest.raises(ValueError, match="read-only"):
        getattr(tableau, name).flat[0] = 0.5


def test_nodes_are_row_sums_of_a_on_all_sixteen_stages():
    """``c_i = sum_j a_ij`` (the stage times are consistent with the stage values), including
    the FSAL row (``c_13 = 1 = sum b``) and the three dense-output stages."""
    np.testing.assert_allclose(tableau.A.sum(axis=1), tableau.C, rtol=0.0, atol=1e-15)


def test_tableau_is_explicit():
    assert not np.any(np.triu(tableau.A)), "a_ij must vanish for j >= i (explicit method)"


def test_weights_are_the_fsal_row_and_sum_to_one():
    assert np.array_equal(tableau.B, tableau.A[tableau.N_STAGES, : tableau.N_STAGES])
    assert tableau.B.sum() == pytest.approx(1.0, abs=1e-15)
    assert tableau.C[tableau.N_STAGES] == 1.0  # the 13th stage is f(t + h, y_new)


@pytest.mark.parametrize("order", range(1, 9))
def test_quadrature_conditions_to_order_8(order):
    """``sum_i b_i c_i^(k-1) = 1/k`` for k = 1..8: the bushy trees, stated directly."""
    c = tableau.C[: tableau.N_STAGES]
    assert abs(tableau.B @ c ** (order - 1) - 1.0 / order) < ORDER_CONDITION_TOL


@pytest.mark.parametrize("order", range(1, 9))
def test_main_method_satisfies_every_order_condition_to_order_8(order):
    assert _worst_order_residual(tableau.B, order) < ORDER_CONDITION_TOL


def test_main_method_is_not_of_order_9():
    """The conditions really discriminate: DOP853 is an 8th-order method, not a 9th."""
    assert _worst_order_residual(tableau.B, 9) > 1e3 * ORDER_CONDITION_TOL


@pytest.mark.parametrize(
    ("name", "order"),
    [("E5", 5), ("E3", 3)],
    ids=["fifth-order-estimator", "third-order-estimator"],
)
def test_error_estimators_compare_with_embedded_methods_of_their_order(name, order):
    """``b - E`` is the embedded solution each error estimate compares against: of order 5
    for ``E5`` (``er1`` ... ``er12``) and 3 for ``E3`` (``bhh1``, ``bhh2``, ``bhh3``), and not
    one order higher (Hairer, Norsett & Wanner II.10, the 8(5,3) pair). Their 13th (FSAL)
    weight is zero."""
    estimator = getattr(tableau, name)
    assert estimator[tableau.N_STAGES] == 0.0
    embedded = tableau.B - estimator[: tableau.N_STAGES]
    for k in range(1, order + 1):
        assert _worst_order_residual(embedded, k) < ORDER_CONDITION_TOL, (name, k)
    assert _worst_order_residual(embedded, order + 1) > 1e3 * ORDER_CONDITION_TOL
