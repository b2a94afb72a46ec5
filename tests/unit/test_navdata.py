"""cli/navdata.py: message epochs across a leap second, the interpolation check."""

from __future__ import annotations

import numpy as np

from liaison_cli.cli.navdata import interpolation_error_m, interpolation_warnings, message_epochs
from liaison_cli.time import Epoch


def test_utc_epochs_count_the_leap_second_of_2016():
    """IERS Bulletin C 52: a leap second was inserted at 2016-12-31T23:59:60 UTC; TDB
    seconds past an epoch before it land on :60 and then on the next day's 00:00:00."""
    start = Epoch.from_utc("2016-12-31T23:59:58")
    epochs = message_epochs(start, np.array([0.0, 1.0, 2.0, 3.0]), "UTC", decimals=3)
    assert epochs.format() == [
        "2016-12-31T23:59:58.000",
        "2016-12-31T23:59:59.000",
        "2016-12-31T23:59:60.000",
        "2017-01-01T00:00:00.000",
    ]
    # TDB has no leap second: the same seconds are plain calendar steps
    tdb = message_epochs(start, np.array([0.0, 3.0]), "TDB", decimals=3).seconds_since(
        message_epochs(start, np.array([0.0]), "TDB", decimals=3)
    )
    np.testing.assert_allclose(tdb, [0.0, 3.0], atol=1e-3)


def test_the_interpolation_check_is_exact_for_polynomials_of_degree_7():
    """Lagrange interpolation through 8 points reproduces a degree-7 polynomial exactly."""
    rng = np.random.default_rng(5)
    t = np.sort(rng.uniform(0.0, 10.0, 40))
    coefficients = rng.normal(size=(8, 3))
    x = np.stack([np.polyval(coefficients[:, i], t) for i in range(3)], axis=1)
    assert interpolation_error_m(t, x) <= 1e-6 * np.abs(x).max()


def test_the_interpolation_check_flags_a_fast_circle_sampled_coarsely():
    """A 2,000 km circle of period 2 h: sampled every 10 min it cannot be interpolated to
    metres; every 30 s it can."""

    def circle(step_s):
        t = np.arange(0.0, 6 * 3600.0, step_s)
        w = 2 * np.pi / 7200.0
        x = 2e6 * np.stack([np.cos(w * t), np.sin(w * t), 0 * t], axis=1)
        return t, np.concatenate([x, np.zeros_like(x)], axis=1)[None]

    t, states = circle(600.0)
    assert interpolation_warnings(t, ["fast"], states, "sample finer")
    t, states = circle(30.0)
    assert interpolation_warnings(t, ["fast"], states, "sample finer") == []
