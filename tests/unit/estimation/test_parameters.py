"""Measurement-model parameters: the kernel's term tables against the dense partials, the
roles the campaign's strategies give, and bad tables refused."""

from __future__ import annotations

import numpy as np
import pytest

from liaison_cli.campaign.setup import (
    BiasStrategy,
)
from liaison_cli.errors import InputError, LiaisonError
from liaison_cli.estimation.parameters import (
    MeasurementTerm,
    Parameter,
    ParameterKind,
    ParameterRole,
    parameter_partials,
    parameter_terms,
    term_tables,
)


def _clock_and_bias() -> tuple[Parameter, ...]:
    """A range bias on observable 0, a clock (offset on the range 0, drift t on the range and
    1 on the range-rate 1), and a bias on observable 2."""

    def par(name, kind, unit, terms):
        return Parameter(
            name=name,
            kind=kind,
            unit=unit,
            a_priori_sigma=1.0,
            true_value=0.0,
            role=ParameterRole.ESTIMATED,
            terms=tuple(MeasurementTerm(*t) for t in terms),
        )

    return (
        par("a.range.bias", ParameterKind.BIAS, "m", [(0, 1.0, 0.0)]),
        par("a.clock_offset", ParameterKind.CLOCK_OFFSET, "m", [(0, 1.0, 0.0)]),
        par("a.clock_drift", ParameterKind.CLOCK_DRIFT, "m/s", [(0, 0.0, 1.0), (1, 1.0, 0.0)]),
        par("b.range.bias", ParameterKind.BIAS, "m", [(2, 1.0, 0.0)]),
    )


@pytest.mark.parametrize("first_index", [0, 12])
def test_term_tables_give_the_dense_partials(first_index):
    """The kernel's sparse tables, expanded as the kernel does (partial c0 + c1 t of state
    ``index``), equal parameter_partials at every epoch."""
    parameters = _clock_and_bias()
    m, t_s = 4, np.array([0.0, 60.0, 3600.0, 86400.0 * 14])
    idx, coef = term_tables(parameters, m, first_index)
    dense = np.zeros((t_s.size, m, len(parameters)))
    for j in range(m):
        for e in range(idx.shape[1]):
            if idx[j, e] >= 0:
                dense[:, j, idx[j, e] - first_index] += coef[j, e, 0] + coef[j, e, 1] * t_s
    np.testing.assert_array_equal(dense, parameter_partials(parameters, m, t_s))
    assert idx.shape == (m, 3)  # observable 0 has three terms: the widest row
    assert np.all(idx[3] == -1)  # observable 3 has none


def test_parameter_terms_default_to_additive_biases():
    """``(m,)`` indices: one term per observable with partial 1 (a constant bias)."""
    idx, coef = parameter_terms(np.array([12, -1]))
    np.testing.assert_array_equal(idx, [[12], [-1]])
    np.testing.assert_array_equal(coef[:, 0], [[1.0, 0.0], [1.0, 0.0]])


def test_parameter_terms_refuse_mismatched_coefficients():
    with pytest.raises(InputError, match=r"expected \(2, 1, 2\)"):
        parameter_terms(np.array([12, -1]), np.zeros((2, 2, 2)))
    with pytest.raises(LiaisonError, match=r"expected \(m,\) or \(m, E\)"):
        parameter_terms(np.zeros((2, 1, 1), dtype=int))


def test_every_bias_strategy_has_the_role_of_its_name():
    """The campaign's strategies (scenario strings) map one to one onto the roles, whose
    values the results file stores."""
    roles = {strategy: strategy.role for strategy in BiasStrategy}
    assert len(set(roles.values())) == len(BiasStrategy) == len(ParameterRole)
    for strategy, role in roles.items():
        assert role.value == strategy.value
