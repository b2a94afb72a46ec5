"""The crosslink measurement kernels (measurements/kernels.py) over random cislunar geometries:
partials of every observable against central differences, agreement with the numpy oracle
(measurements/crosslink.py), symmetry in the ends, the size of the light-time correction."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from liaison_cli.constants import SPEED_OF_LIGHT_M_S
from liaison_cli.measurements import crosslink as oracle
from liaison_cli.measurements import kernels
from liaison_cli.measurements.observables import predict_between

# Positions within 5e8 m and speeds within 3 km/s: cislunar space, SI.
positions = arrays(np.float64, 3, elements=st.floats(-5e8, 5e8))
velocities = arrays(np.float64, 3, elements=st.floats(-3e3, 3e3))
states = st.builds(lambda r, v: np.concatenate([r, v]), positions, velocities)
pairs = st.tuples(states, states).filter(lambda p: np.linalg.norm(p[0][:3] - p[1][:3]) > 1e6)
#: The Earth-Moon rotating frame's rate, rad/s (1 / time unit of 4.343 days).
EM_FRAME_RATE = 1.0 / (4.343 * 86400.0)
#: Every kernel code with the frame rate it is tried at.
CODES = [
    (kernels.RANGE, 0.0),
    (kernels.RANGE_RATE, 0.0),
    (kernels.RANGE_LIGHT_TIME, 0.0),
    (kernels.RANGE_LIGHT_TIME, EM_FRAME_RATE),
]


def _value(code, frame_rate):
    return lambda xi, xt: predict_between(code, xi, xt, frame_rate_rad_s=frame_rate).value


def _central_differences(fn, xi, xt):
    """(6,), (6,): d fn / d xi and d fn / d xt; steps of 100 m and 10 m/s keep the rounding of
    values ~1e9 m below 1e-8 of the partials while truncation stays ~(h / rho)^2."""
    out = []
    for which in (0, 1):
        cols = []
        for j in range(6):
            h = 100.0 if j < 3 else 10.0
            e = np.zeros(6)
            e[j] = h
            args_p = [xi, xt]
            args_m = [xi, xt]
            args_p[which] = args_p[which] + e
            args_m[which] = args_m[which] - e
            cols.append((fn(*args_p) - fn(*args_m)) / (2 * h))
        out.append(np.array(cols))
    return out


def _relative_error(analytic, numeric):
    return np.abs(analytic - numeric).max() / max(np.abs(analytic).max(), 1e-300)


@pytest.mark.parametrize(("code", "frame_rate"), CODES)
@settings(max_examples=150, deadline=None)
@given(pair=pairs)
def test_kernel_partials_match_central_differences(code, frame_rate, pair):
    xi, xt = pair
    pred = predict_between(code, xi, xt, frame_rate_rad_s=frame_rate)
    fd_i, fd_t = _central_differences(_value(code, frame_rate), xi, xt)
    assert _relative_error(pred.partials_initiator, fd_i) <= 1e-7
    assert _relative_error(pred.partials_transponder, fd_t) <= 1e-7


@settings(max_examples=200, deadline=None)
@given(pair=pairs)
def test_instantaneous_kernels_equal_the_numpy_oracle_bit_for_bit(pair):
    """Same operations in the same order: the campaign's numbers did not move when the numpy
    model was replaced by the kernel."""
    xi, xt = pair
    for code, fn in (
        (kernels.RANGE, oracle.predict_range),
        (kernels.RANGE_RATE, oracle.predict_range_rate),
    ):
        got, want = predict_between(code, xi, xt), fn(xi, xt)
        np.testing.assert_array_equal(got.value, want.value)
        np.testing.assert_array_equal(got.partials_initiator, want.partials_initiator)
        np.testing.assert_array_equal(got.partials_transponder, want.partials_transponder)


@settings(max_examples=200, deadline=None)
@given(pair=pairs, frame_rate=st.sampled_from([0.0, EM_FRAME_RATE]))
def test_iterated_light_time_equals_the_closed_form_oracle(pair, frame_rate):
    """Fixed-point iteration (kernel) and the closed-form root of the quadratic with
    complex-step partials (oracle) solve the same equations: agreement to rounding (the
    oracle's quadratic formula loses a few digits: 1e-15 of the range, ~1e-6 m)."""
    xi, xt = pair
    got = predict_between(kernels.RANGE_LIGHT_TIME, xi, xt, frame_rate_rad_s=frame_rate)
    want = oracle.predict_range_light_time(xi, xt, frame_rate_rad_s=frame_rate)
    assert got.value == pytest.approx(want.value, rel=4e-15)
    np.testing.assert_allclose(got.partials_initiator, want.partials_initiator, rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        got.partials_transponder, want.partials_transponder, rtol=0, atol=1e-12
    )


@settings(max_examples=100, deadline=None)
@given(pair=pairs)
def test_range_and_range_rate_symmetric_in_the_ends(pair):
    xi, xt = pair
    for code in (kernels.RANGE, kernels.RANGE_RATE):
        np.testing.assert_allclose(
            predict_between(code, xi, xt).value,
            predict_between(code, xt, xi).value,
            rtol=1e-12,
            atol=1e-12,
        )


@settings(max_examples=100, deadline=None)
@given(pair=pairs)
def test_light_time_correction_is_of_order_v_over_c(pair):
    """Inertial ends: the correction is bounded by rho |v| / c (first order in v / c)."""
    xi, xt = pair
    geometric = predict_between(kernels.RANGE, xi, xt).value
    corrected = predict_between(kernels.RANGE_LIGHT_TIME, xi, xt).value
    bound = geometric * (np.linalg.norm(xi[3:]) + np.linalg.norm(xt[3:])) / SPEED_OF_LIGHT_M_S
    assert abs(corrected - geometric) <= 1.01 * bound + 1e-6


def test_light_time_range_of_ends_faster_than_light_is_nan():
    """A transponder at 2 c towards the initiator was 1e8 + 2 c tau away tau earlier: no root
    of the downlink's ``|D + tau v| = c tau``, so NaN (a diverged run), never a number."""
    xi = np.array([1e8, 0.0, 0.0, 0.0, 0.0, 0.0])
    xt = np.array([0.0, 0.0, 0.0, 2 * SPEED_OF_LIGHT_M_S, 0.0, 0.0])
    assert np.isnan(predict_between(kernels.RANGE_LIGHT_TIME, xi, xt).value)


def test_light_time_range_of_static_ends_is_the_distance():
    xi = np.array([1e8, 2e7, -3e6, 0.0, 0.0, 0.0])
    xt = np.array([-2e7, 5e6, 1e6, 0.0, 0.0, 0.0])
    assert predict_between(kernels.RANGE_LIGHT_TIME, xi, xt).value == pytest.approx(
        np.linalg.norm(xi[:3] - xt[:3]), rel=1e-15
    )


def test_batched_shapes():
    rng = np.random.default_rng(0)
    scale = np.array([1e8, 1e8, 1e8, 1e3, 1e3, 1e3])  # m, m/s
    xi = rng.normal(0, 1, (4, 3, 6)) * scale
    xt = rng.normal(0, 1, (4, 3, 6)) * scale
    for code, _ in CODES:
        pred = predict_between(code, xi, xt)
        assert pred.value.shape == (4, 3) and pred.partials_initiator.shape == (4, 3, 6)
        # the batched form is the scalar kernel applied to each pair
        d = np.empty(12)
        value = kernels.observe(code, xi[2, 1], xt[2, 1], 0.0, d)
        assert pred.value[2, 1] == value
        np.testing.assert_array_equal(pred.partials_transponder[2, 1], d[6:])
