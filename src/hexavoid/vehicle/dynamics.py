"""6-DOF rigid-body dynamics of the hexacopter (paper eqs 1-5) and the RK4 step.

State vector ``x`` (12,): ``r_ned`` [m] (0:3), ``v_body`` [m/s] (3:6), Euler angles
``phi, theta, psi`` [rad] (6:9), ``omega_body = p, q, r`` [rad/s] (9:12).
Wrench ``u`` (4,): thrust ``T`` [N] along -z_body and moments ``L, M, N`` [N m].
Vehicle parameters travel to compiled code as a flat array built by :func:`pack_vehicle`.
"""

from __future__ import annotations

import numpy as np

from hexavoid.frames import C_bn, euler_rates
from hexavoid.jit import njit
from hexavoid.params import VehicleParams

__all__ = ["N_STATE", "pack_vehicle", "dynamics", "rk4_step", "velocity_ned"]

N_STATE = 12
# indices of the packed vehicle array
V_MASS, V_JX, V_JY, V_JZ, V_G = 0, 1, 2, 3, 4


def pack_vehicle(vp: VehicleParams) -> np.ndarray:
    """Flat float array of the rigid-body constants, in the V_* index order."""
    jx, jy, jz = vp.inertia_kgm2
    return np.array([vp.mass_kg, jx, jy, jz, vp.gravity_mps2])


@njit
def dynamics(x: np.ndarray, u: np.ndarray, veh: np.ndarray) -> np.ndarray:
    """Time derivative of the state (eqs 1-3, with eq 5's force and moment)."""
    phi, theta, psi = x[6], x[7], x[8]
    v_b = x[3:6]
    w_b = x[9:12]
    C = C_bn(phi, theta, psi)
    m, g = veh[V_MASS], veh[V_G]
    J = np.array([veh[V_JX], veh[V_JY], veh[V_JZ]])
    dx = np.empty(N_STATE)
    dx[0:3] = C.T @ v_b  # eq 1: r_dot = C_bn^T v_b
    F_b = np.array([0.0, 0.0, -u[0]])  # eq 5
    g_b = C @ np.array([0.0, 0.0, g])
    dx[3:6] = F_b / m + g_b - np.cross(w_b, v_b)  # eq 2
    dx[6:9] = euler_rates(phi, theta, w_b[0], w_b[1], w_b[2])
    Jw = J * w_b
    dx[9:12] = (u[1:4] - np.cross(w_b, Jw)) / J  # eq 3, J diagonal
    return dx


@njit
def rk4_step(x: np.ndarray, u: np.ndarray, veh: np.ndarray, dt: float) -> np.ndarray:
    """One classical Runge-Kutta step of :func:`dynamics` with the wrench held over ``dt`` [s]."""
    k1 = dynamics(x, u, veh)
    k2 = dynamics(x + 0.5 * dt * k1, u, veh)
    k3 = dynamics(x + 0.5 * dt * k2, u, veh)
    k4 = dynamics(x + dt * k3, u, veh)
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@njit
def velocity_ned(x: np.ndarray) -> np.ndarray:
    """Velocity in NED [m/s] of state ``x`` (eq 1)."""
    return C_bn(x[6], x[7], x[8]).T @ x[3:6]
