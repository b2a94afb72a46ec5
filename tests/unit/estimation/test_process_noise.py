"""State noise compensation: the filter kernel's numba form against the numpy form, for every
form (hypothesis over intervals and values), and the forms' physics."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from liaison_cli.estimation.process_noise import (
    Q_FORM_CONTINUOUS,
    Q_FORM_PAPER,
    ProcessNoiseForm,
    add_process_noise,
    process_noise_covariance,
    process_noise_terms,
)

#: A few ulps: the two forms order the same products differently (numpy: (dt^4/3) sigma^2,
#: numba: dt^4 sigma^2 / 3), and numba's dt**4 is repeated multiplication, Python's is pow().
_RTOL = 8 * np.finfo(float).eps

dts = st.floats(1e-3, 30 * 86400.0)  # s: a millisecond cadence to a month-long outage
values = st.floats(0.0, 1.0)  # sigma m/s^2 or q m^2/s^3: the scenario's range (inputs.md)
#: Below the smallest normal number the products lose their relative precision (subnormals):
#: there the forms agree to that absolute floor (m^2, m^2/s, m^2/s^2).
_ATOL = np.finfo(float).tiny


def _kernel_form(form: ProcessNoiseForm, q_value: np.ndarray, dt_s: float) -> np.ndarray:
    """The kernel's block-diagonal Q ``(6 n_sc, 6 n_sc)``: its terms added to a zero P."""
    Qs = np.full((q_value.size, 3), np.nan)
    process_noise_terms(Qs, q_value, form.kernel_code, dt_s)
    P = np.zeros((6 * q_value.size, 6 * q_value.size))
    add_process_noise(P, Qs)
    return P


@settings(max_examples=200, deadline=None)
@given(
    form=st.sampled_from(list(ProcessNoiseForm)),
    dt_s=dts,
    q=st.lists(values, min_size=1, max_size=4),
)
def test_numba_form_equals_numpy_form(form, dt_s, q):
    """Every spacecraft's 6x6 block of the kernel's Q is the numpy form to a few ulps, and the
    blocks between spacecraft are zero."""
    q_value = np.array(q)
    got = _kernel_form(form, q_value, dt_s)
    expected = np.zeros_like(got)
    for s, value in enumerate(q_value):
        expected[6 * s : 6 * s + 6, 6 * s : 6 * s + 6] = process_noise_covariance(form, value, dt_s)
    np.testing.assert_allclose(got, expected, rtol=_RTOL, atol=_ATOL)


def test_kernel_codes_derive_from_the_enum():
    """One code per form, distinct, and the module constants the kernels compile in."""
    codes = [form.kernel_code for form in ProcessNoiseForm]
    assert len(set(codes)) == len(codes)
    assert ProcessNoiseForm.PAPER.kernel_code == Q_FORM_PAPER
    assert ProcessNoiseForm.CONTINUOUS.kernel_code == Q_FORM_CONTINUOUS


@given(dt_s=dts, sigma=st.floats(1e-12, 1e-3))
def test_paper_form_is_dt_times_the_continuous_form(dt_s, sigma):
    """docs/design/filters.md: the paper's Q_m is dt times the white-acceleration Q with
    q = sigma^2 (same units: m^2, m^2/s, m^2/s^2)."""
    paper = process_noise_covariance(ProcessNoiseForm.PAPER, sigma, dt_s)
    continuous = process_noise_covariance(ProcessNoiseForm.CONTINUOUS, sigma**2, dt_s)
    np.testing.assert_allclose(paper, dt_s * continuous, rtol=_RTOL)


@pytest.mark.parametrize("form", list(ProcessNoiseForm))
def test_white_acceleration_covariance_by_monte_carlo(form):
    """The continuous form is the covariance of the position and velocity a white acceleration
    of spectral density q builds up over dt, estimated independently: many runs of a
    finely sampled white-noise acceleration (an Euler-Maruyama integration), per axis. The
    paper form is dt times it (with q = sigma^2), checked the same way."""
    rng = np.random.default_rng(7)
    dt_s, n_steps, n_runs = 60.0, 100, 40_000
    value = 1e-6 if form is ProcessNoiseForm.PAPER else 1e-12
    q = value**2 * dt_s if form is ProcessNoiseForm.PAPER else value  # continuous density
    h = dt_s / n_steps
    accel = rng.standard_normal((n_runs, n_steps)) * np.sqrt(q / h)  # white, density q
    v = np.cumsum(accel, axis=1) * h
    # exact integration of position over each step of constant acceleration
    r = np.sum(v - 0.5 * accel * h, axis=1) * h
    sample = np.cov(np.stack([r, v[:, -1]]))
    Q = process_noise_covariance(form, value, dt_s)
    expected = Q[np.ix_([0, 3], [0, 3])]
    # sampling: a variance from 40,000 runs has a standard error of sqrt(2 / 40,000) = 0.7 %
    # (the r-v covariance, correlation 0.87, about 0.8 %); 100 steps: O(1e-4) discretisation
    np.testing.assert_allclose(sample, expected, rtol=0.04)
    axis = np.arange(6) % 3
    assert np.all(Q[axis[:, None] != axis[None, :]] == 0.0)  # the axes are independent
