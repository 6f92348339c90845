"""Six-rotor allocation (paper eq 6) and its minimum-norm inverse (OPEN-POINTS 5).

``w2`` (6,) holds the squared rotor speeds [rad^2/s^2]; ``u`` (4,) the wrench ``T, L, M, N``.
A wrench is realised by the pseudo-inverse of the 4x6 matrix, rotors that would need
``w^2 < 0`` are clipped to zero, and the plant receives what the clipped rotors make.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from hexavoid.jit import njit
from hexavoid.params import VehicleParams

__all__ = ["allocation_matrix", "allocation_pinv", "mix", "mix_into"]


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
    """Minimum-norm right inverse (6x4) of eq 6's matrix (rank 4), a new array."""
    return _pinv_of(vp).copy()


@functools.lru_cache(maxsize=16)
def _pinv_of(vp: VehicleParams) -> np.ndarray:
    """One SVD per vehicle (campaigns fly thousands of runs of one vehicle)."""
    return np.linalg.pinv(allocation_matrix(vp))


@njit
def mix_into(
    u_cmd: tuple[float, float, float, float] | np.ndarray,
    B: np.ndarray,
    B_pinv: np.ndarray,
    w2_max: float,
    w2: np.ndarray,
    u: np.ndarray,
) -> None:
    """Rotor commands ``w2`` (6,) for the wrench ``u_cmd``, each clipped to [0, ``w2_max``]
    (inf: no upper limit), and into ``u`` (4,) the wrench the clipped rotors really make."""
    for i in range(B_pinv.shape[0]):
        acc = 0.0
        for j in range(4):
            acc += B_pinv[i, j] * u_cmd[j]
        w2[i] = min(max(acc, 0.0), w2_max)  # 0 <= w^2 <= the rotor's limit
    for i in range(4):
        acc = 0.0
        for j in range(B.shape[1]):
            acc += B[i, j] * w2[j]
        u[i] = acc


@njit
def mix(
    u_cmd: tuple[float, float, float, float] | np.ndarray, B: np.ndarray, B_pinv: np.ndarray,
    w2_max: float = math.inf,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Rotor commands ``w2`` for the wrench ``u_cmd``, and the wrench they really make."""
    w2, u = np.empty(B_pinv.shape[0]), np.empty(4)
    mix_into(u_cmd, B, B_pinv, w2_max, w2, u)
    return w2, u
