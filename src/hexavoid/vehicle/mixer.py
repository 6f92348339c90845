"""Six-rotor allocation (paper eq 6) and its minimum-norm inverse (OPEN-POINTS 5).

``w2`` (6,) holds the squared rotor speeds [rad^2/s^2]; ``u`` (4,) the wrench ``T, L, M, N``.
A wrench is realised by the pseudo-inverse of the 4x6 matrix, rotors that would need
``w^2 < 0`` are clipped to zero, and the plant receives what the clipped rotors make.
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.jit import njit
from hexavoid.params import VehicleParams

__all__ = ["allocation_matrix", "allocation_pinv", "mix"]


def allocation_matrix(vp: VehicleParams) -> np.ndarray:
    """The 4x6 matrix B of eq 6: ``u = B @ w2``."""
    kf, kt, arm = vp.thrust_coeff_Ns2, vp.drag_coeff_Nms2, vp.arm_length_m
    s3 = math.sqrt(3.0) / 2.0
    return np.array(
        [
            [kf, kf, kf, kf, kf, kf],
            [-0.5 * kf * arm, -kf * arm, -0.5 * kf * arm, 0.5 * kf * arm, kf * arm, 0.5 * kf * arm],
            [s3 * kf * arm, 0.0, -s3 * kf * arm, -s3 * kf * arm, 0.0, s3 * kf * arm],
            [kt, -kt, kt, -kt, kt, -kt],
        ]
    )


def allocation_pinv(vp: VehicleParams) -> np.ndarray:
    """Minimum-norm right inverse (6x4) of eq 6's matrix (rank 4)."""
    return np.linalg.pinv(allocation_matrix(vp))


@njit
def mix(u_cmd: np.ndarray, B: np.ndarray, B_pinv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotor commands ``w2`` for the wrench ``u_cmd``, and the wrench they really make."""
    w2 = B_pinv @ u_cmd
    for i in range(w2.shape[0]):
        if w2[i] < 0.0:
            w2[i] = 0.0
    return w2, B @ w2
