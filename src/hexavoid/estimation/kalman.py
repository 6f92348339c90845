"""The 9-state constant-acceleration Kalman filter of paper eqs 19-22.

State order (eq 19): ``[x, x_dot, x_ddot, y, y_dot, y_ddot, z, z_dot, z_ddot]`` in NED [m, m/s,
m/s^2]. The measurement is the bounding-sphere centre (eq 21). The covariance update is the
Joseph form, which keeps ``P`` symmetric positive semi-definite.

F, H, Q and R have no terms that couple two axes (Table 1's Q and R are diagonal, and the
transition acts on each axis alone), so a P that starts without them keeps none, and the
9-state filter is exactly three 3-state filters on the blocks ``[3a:3a+3, 3a:3a+3]``. That is
how :func:`kf_predict` and :func:`kf_update` compute it, in place, with the cross-axis terms of
``P`` left untouched (zero); ``tests/test_kalman.py`` checks them against the 9x9 matrix form.
"""

from __future__ import annotations

import numpy as np

from hexavoid.jit import njit

__all__ = [
    "transition_matrix",
    "measurement_matrix",
    "kf_predict",
    "kf_update",
    "virtual_measurement",
    "steady_state_error_poles",
]


def transition_matrix(dt_s: float, exact: bool) -> np.ndarray:
    """F (9x9). ``exact=False`` is eq 20 as printed: position gains ``dt x_dot`` only, without
    the ``dt^2/2 x_ddot`` term of constant acceleration; ``exact=True`` adds it."""
    block = np.array(
        [[1.0, dt_s, 0.5 * dt_s**2 if exact else 0.0], [0.0, 1.0, dt_s], [0.0, 0.0, 1.0]]
    )
    F = np.zeros((9, 9))
    for a in range(0, 9, 3):  # one block per axis: np.kron(np.eye(3), block), 16 -> 2.4 us
        F[a : a + 3, a : a + 3] = block
    return F


def measurement_matrix() -> np.ndarray:
    """H (3x9) of eq 21: the filter observes the three positions."""
    H = np.zeros((3, 9))
    H[0, 0] = H[1, 3] = H[2, 6] = 1.0
    return H


@njit
def kf_predict(x: np.ndarray, P: np.ndarray, F: np.ndarray, Q: np.ndarray) -> None:
    """Time update in place, axis by axis: ``x = F x``, ``P = F P F^T + Q``."""
    FP = np.empty((3, 3))
    for a in range(0, 9, 3):
        x0, x1, x2 = x[a], x[a + 1], x[a + 2]
        for i in range(3):
            x[a + i] = F[a + i, a] * x0 + F[a + i, a + 1] * x1 + F[a + i, a + 2] * x2
        for i in range(3):
            for j in range(3):
                FP[i, j] = (F[a + i, a] * P[a, a + j] + F[a + i, a + 1] * P[a + 1, a + j]
                            + F[a + i, a + 2] * P[a + 2, a + j])  # fmt: skip
        for i in range(3):
            for j in range(3):
                P[a + i, a + j] = (FP[i, 0] * F[a + j, a] + FP[i, 1] * F[a + j, a + 1]
                                   + FP[i, 2] * F[a + j, a + 2] + Q[a + i, a + j])  # fmt: skip


@njit
def kf_update(x: np.ndarray, P: np.ndarray, y: np.ndarray, R: np.ndarray) -> float:
    """Measurement update in place with the measured position ``y`` (3,) (H of eq 21), axis by
    axis; returns the normalised innovation squared. Joseph form, then exact symmetry."""
    nis = 0.0
    A = np.empty((3, 3))
    for k in range(3):
        a, r = 3 * k, R[k, k]
        s = P[a, a] + r  # S = H P H^T + R
        nu = y[k] - x[a]
        g = (P[a, a] / s, P[a + 1, a] / s, P[a + 2, a] / s)  # K = P H^T S^-1
        for i in range(3):
            x[a + i] += g[i] * nu
        # Joseph form (I - K H) P (I - K H)^T + K R K^T; (I - K H) P = P - K P[0, :]
        for i in range(3):
            for j in range(3):
                A[i, j] = P[a + i, a + j] - g[i] * P[a, a + j]
        for i in range(3):
            for j in range(3):
                P[a + i, a + j] = A[i, j] - A[i, 0] * g[j] + g[i] * r * g[j]
        for i in range(3):
            for j in range(i + 1, 3):
                P[a + i, a + j] = P[a + j, a + i] = 0.5 * (P[a + i, a + j] + P[a + j, a + i])
        nis += nu * nu / s
    return nis


@njit
def virtual_measurement(x_prev: np.ndarray, dt_s: float) -> np.ndarray:
    """eq 22: y = r + dt v + dt^2/2 a of the previous estimate, used when nothing is seen."""
    y = np.empty(3)
    for k in range(3):
        y[k] = x_prev[3 * k] + dt_s * x_prev[3 * k + 1] + 0.5 * dt_s**2 * x_prev[3 * k + 2]
    return y


def steady_state_error_poles(
    F: np.ndarray, H: np.ndarray, Q: np.ndarray, R: np.ndarray
) -> np.ndarray:
    """Eigenvalues of the steady-state error dynamics ``(I - K H) F`` of the filter.

    The estimation error of a converged filter evolves as ``e_k+1 = (I - K H) F e_k``; a pole
    near -1 means an error that flips sign every frame and dies slowly.
    """
    import scipy.linalg  # only the report needs it

    P = scipy.linalg.solve_discrete_are(F.T, H.T, Q, R)  # prior covariance
    K = P @ H.T @ np.linalg.inv(H @ P @ H.T + R)
    poles: np.ndarray = np.linalg.eigvals((np.eye(F.shape[0]) - K @ H) @ F)
    return poles
