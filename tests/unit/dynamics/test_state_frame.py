"""`StateFrame`, the one mapping between the dynamics' frame and EME2000 (dynamics/state_frame.py):
the inverse `from_eme2000` against the forward map (two code paths: `geocentric_to_synodic`
and `synodic_to_geocentric`, `eme2000_to_icrf` and `icrf_to_eme2000`), the inverse Jacobian
against the forward one's matrix inverse, the frame bias' exact Jacobian against central
differences and against ERFA's `bp00` matrix, covariances there and back, and the no-epoch
refusal."""

from __future__ import annotations

from types import SimpleNamespace

import erfa
import numpy as np
import pytest

from liaison_cli.dynamics.crtbp import CrtbpSystem
from liaison_cli.dynamics.state_frame import FrameMappingError, StateFrame
from liaison_cli.errors import InputError
from liaison_cli.frames import Frame
from liaison_cli.time import Epoch

EPOCH = Epoch.from_utc("2024-04-18T21:00:00")
RNG = np.random.default_rng(12)
#: Random states: positions to 4e8 m, velocities to 1 km/s (the Earth-Moon system's sizes).
STATES = RNG.normal(size=(5, 6)) * [2e8, 2e8, 5e7, 5e2, 5e2, 1e2] + [3e8, 0, 0, 0, 8e2, 0]
T_S = RNG.uniform(0.0, 14 * 86400.0, 5)


def _frames() -> dict[str, StateFrame]:
    crtbp = StateFrame.of_dynamics(CrtbpSystem.earth_moon(), EPOCH, where="test")
    gcrf = StateFrame.of_dynamics(
        SimpleNamespace(frame=Frame.EARTH_CENTRED_INERTIAL), EPOCH, where="test"
    )
    return {"crtbp": crtbp, "gcrf": gcrf}


FRAMES = _frames()


def _scale(states: np.ndarray) -> np.ndarray:
    """Per component, the size of the states (positions, velocities)."""
    r = np.abs(states[:, :3]).max()
    v = np.abs(states[:, 3:]).max()
    return np.array([r] * 3 + [v] * 3)


@pytest.mark.parametrize("name", sorted(FRAMES))
def test_from_eme2000_inverts_to_eme2000(name):
    frame = FRAMES[name]
    eme = frame.to_eme2000(STATES, T_S)
    back = frame.from_eme2000(eme, T_S)
    assert np.all(np.abs(back - STATES) <= 1e-13 * _scale(STATES)), np.abs(back - STATES)


@pytest.mark.parametrize("name", sorted(FRAMES))
def test_inverse_jacobian_is_the_inverse_and_covariances_go_there_and_back(name):
    frame = FRAMES[name]
    eme = frame.to_eme2000(STATES, T_S)
    J = frame.jacobian(STATES, T_S)
    J_inv = frame.jacobian(eme, T_S, inverse=True)
    for k in range(STATES.shape[0]):
        np.testing.assert_allclose(J_inv[k], np.linalg.inv(J[k]), rtol=1e-9, atol=1e-12)
    a = RNG.normal(size=(5, 6, 6)) * [1e3, 1e3, 1e3, 1e-2, 1e-2, 1e-2]
    P = a @ a.transpose(0, 2, 1)
    P_eme = frame.covariance_to_eme2000(P, STATES, T_S)
    back = frame.covariance_from_eme2000(P_eme, eme, T_S)
    sd = np.sqrt(np.einsum("kii->ki", P))
    norm = sd[:, :, None] * sd[:, None, :]  # as correlations: entries of one size
    np.testing.assert_allclose(back / norm, P / norm, rtol=0, atol=1e-9)


def test_the_frame_bias_jacobian_is_erfas_matrix_and_the_maps_slope():
    """block-diag(B, B) with B = ERFA bp00's frame bias; the map's central differences (an
    independent path) agree; the inverse is block-diag(B^T, B^T)."""
    frame = FRAMES["gcrf"]
    B = erfa.bp00(2451545.0, 0.0)[0]
    J = frame.jacobian(STATES, T_S)
    np.testing.assert_allclose(J[0], np.kron(np.eye(2), B), rtol=0, atol=1e-15)
    np.testing.assert_allclose(
        frame.jacobian(STATES, T_S, inverse=True)[0], np.kron(np.eye(2), B.T), rtol=0, atol=1e-15
    )
    step = np.array([1e3] * 3 + [1.0] * 3)
    for i in range(6):
        d = np.zeros(6)
        d[i] = step[i]
        column = (frame.to_eme2000(STATES + d, T_S) - frame.to_eme2000(STATES - d, T_S)) / (
            2 * step[i]
        )
        np.testing.assert_allclose(J[:, :, i], column, rtol=0, atol=1e-6)


def test_no_epoch_is_refused_saying_to_add_epoch_utc():
    with pytest.raises(FrameMappingError) as info:
        StateFrame.of_dynamics(CrtbpSystem.earth_moon(), None, where="scenario 'x'")
    assert isinstance(info.value, InputError)
    assert "epoch_utc" in str(info.value) and "scenario 'x'" in str(info.value)
