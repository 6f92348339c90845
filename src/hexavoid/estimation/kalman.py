"""The 9-state constant-acceleration Kalman filter of paper eqs 19-22.

State order (eq 19): ``[x, x_dot, x_ddot, y, y_dot, y_ddot, z, z_dot, z_ddot]`` in NED [m, m/s,
m/s^2]. The measurement is the bounding-sphere centre (eq 21). The covariance update is the
Joseph form, which keeps ``P`` symmetric positive semi-definite.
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
    return np.kron(np.eye(3), block)


def measurement_matrix() -> np.ndarray:
    """H (3x9) of eq 21: the filter observes the three positions."""
    H = np.zeros((3, 9))
    H[0, 0] = H[1, 3] = H[2, 6] = 1.0
    return H


@njit
def kf_predict(
    x: np.ndarray, P: np.ndarray, F: np.ndarray, Q: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Time update: ``x = F x``, ``P = F P F^T + Q``."""
    return F @ x, F @ P @ F.T + Q


@njit
def kf_update(
    x: np.ndarray, P: np.ndarray, y: np.ndarray, H: np.ndarray, R: np.ndarray
) -> tuple[np.ndarray, np.ndarray, float]:
    """Measurement update with ``y`` (3,); returns x, P and the normalised innovation squared."""
    nu = y - H @ x
    S = H @ P @ H.T + R
    S_inv = np.linalg.inv(S)
    K = P @ H.T @ S_inv
    IKH = np.eye(x.shape[0]) - K @ H
    P_new = IKH @ P @ IKH.T + K @ R @ K.T  # Joseph form
    P_new = 0.5 * (P_new + P_new.T)
    return x + K @ nu, P_new, float(nu @ S_inv @ nu)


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
