"""The 100 Hz part of the loop: control -> mixer -> vehicle, between two LiDAR frames."""

from __future__ import annotations

import numpy as np

from hexavoid.jit import copy_into, fill_nan, njit
from hexavoid.vehicle.control import control
from hexavoid.vehicle.dynamics import V_W2MAX, rk4_into
from hexavoid.vehicle.mixer import mix_into

__all__ = ["fly"]

_SANE_STATE = 1e6  # |state| beyond this (or NaN) is divergence


@njit
def fly(
    x: np.ndarray,
    r_cmd_ned: np.ndarray,
    psi_cmd: float,
    ctl: np.ndarray,
    veh: np.ndarray,
    B: np.ndarray,
    B_pinv: np.ndarray,
    dt: float,
    states: np.ndarray,
    wrenches: np.ndarray,
    velocities_ned: np.ndarray,
) -> tuple[np.ndarray, bool]:
    """Advance ``states.shape[0]`` steps of ``dt`` [s] holding the guidance command.

    Row k of ``states`` gets the state at the start of step k, row k of ``velocities_ned`` its
    velocity in NED [m/s] (eq 1, the RK4 step's first stage) and row k of ``wrenches`` the
    wrench the rotors made during it. Returns the final state and False on divergence, after
    which the rows of the steps not flown are NaN.
    """
    work = np.empty((5, x.shape[0]))
    w2 = np.empty(B_pinv.shape[0])
    x_next = np.empty_like(x)
    for k in range(states.shape[0]):
        copy_into(states[k], x)
        u_cmd = control(x, r_cmd_ned, psi_cmd, ctl, veh)
        mix_into(u_cmd, B, B_pinv, veh[V_W2MAX], w2, wrenches[k])
        rk4_into(x, wrenches[k], veh, dt, work, x_next)
        for i in range(3):
            velocities_ned[k, i] = work[0, i]  # k1 = dynamics(x): its first three are r_dot
        x, x_next = x_next, x
        for v in x:
            if not (abs(v) < _SANE_STATE):
                fill_nan(states[k + 1 :])
                fill_nan(wrenches[k + 1 :])
                fill_nan(velocities_ned[k + 1 :])
                return x, False
    return x, True
