"""6-DOF rigid-body dynamics of the hexacopter (paper eqs 1-5) and the RK4 step.

State vector ``x`` (12,): ``r_ned`` [m] (0:3), ``v_body`` [m/s] (3:6), Euler angles
``phi, theta, psi`` [rad] (6:9), ``omega_body = p, q, r`` [rad/s] (9:12).
Wrench ``u`` (4,): thrust ``T`` [N] along -z_body and moments ``L, M, N`` [N m].
Vehicle parameters travel to compiled code as a flat array built by :func:`pack_vehicle`.
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.frames import dcm, euler_rates, ned_from_body
from hexavoid.jit import njit
from hexavoid.params import VehicleParams

__all__ = [
    "N_STATE",
    "pack_vehicle",
    "dynamics",
    "dynamics_into",
    "rk4_step",
    "rk4_into",
    "velocity_ned",
    "velocity_ned_into",
]

N_STATE = 12
# indices of the packed vehicle array
V_MASS, V_JX, V_JY, V_JZ, V_G, V_W2MAX = 0, 1, 2, 3, 4, 5


def pack_vehicle(vp: VehicleParams) -> np.ndarray:
    """Flat float array of the rigid-body constants, in the V_* index order; ``V_W2MAX`` is
    each rotor's largest w^2 [rad^2/s^2] (inf: no limit), from ``max_thrust_to_weight``."""
    jx, jy, jz = vp.inertia_kgm2
    ttw = vp.max_thrust_to_weight
    weight = vp.mass_kg * vp.gravity_mps2
    w2_max = math.inf if ttw is None else ttw * weight / (6.0 * vp.thrust_coeff_Ns2)
    return np.array([vp.mass_kg, jx, jy, jz, vp.gravity_mps2, w2_max])


@njit
def dynamics_into(x: np.ndarray, u: np.ndarray, veh: np.ndarray, dx: np.ndarray) -> None:
    """Time derivative of the state (eqs 1-3, with eq 5's force and moment), written into
    ``dx`` (12,) so that the 100 Hz loop allocates nothing."""
    phi, theta, psi = x[6], x[7], x[8]
    ub, vb, wb = x[3], x[4], x[5]
    p, q, r = x[9], x[10], x[11]
    c = dcm(phi, theta, psi)
    m, g = veh[V_MASS], veh[V_G]
    jx, jy, jz = veh[V_JX], veh[V_JY], veh[V_JZ]
    dx[0], dx[1], dx[2] = ned_from_body(c, ub, vb, wb)  # eq 1: r_dot = C_bn^T v_b
    # eq 2: v_dot = F_b / m + C_bn g_n - omega x v_b, with F_b = [0, 0, -T] (eq 5)
    dx[3] = g * c[2] - (q * wb - r * vb)
    dx[4] = g * c[5] - (r * ub - p * wb)
    dx[5] = -u[0] / m + g * c[8] - (p * vb - q * ub)
    dx[6], dx[7], dx[8] = euler_rates(phi, theta, p, q, r)
    # eq 3: omega_dot = J^-1 (M - omega x J omega), J diagonal
    dx[9] = (u[1] - (q * jz * r - r * jy * q)) / jx
    dx[10] = (u[2] - (r * jx * p - p * jz * r)) / jy
    dx[11] = (u[3] - (p * jy * q - q * jx * p)) / jz


@njit
def dynamics(x: np.ndarray, u: np.ndarray, veh: np.ndarray) -> np.ndarray:
    """Time derivative (12,) of the state ``x`` under the wrench ``u``."""
    dx = np.empty(N_STATE)
    dynamics_into(x, u, veh, dx)
    return dx


@njit
def rk4_into(
    x: np.ndarray, u: np.ndarray, veh: np.ndarray, dt: float, work: np.ndarray, x_out: np.ndarray
) -> None:
    """One classical Runge-Kutta step of :func:`dynamics` with the wrench held over ``dt`` [s],
    from ``x`` into ``x_out``; ``work`` (5, 12) is scratch space, whose row 0 is left holding
    ``dynamics(x, u)``."""
    k1, k2, k3, k4, xs = work[0], work[1], work[2], work[3], work[4]
    dynamics_into(x, u, veh, k1)
    for i in range(N_STATE):
        xs[i] = x[i] + 0.5 * dt * k1[i]
    dynamics_into(xs, u, veh, k2)
    for i in range(N_STATE):
        xs[i] = x[i] + 0.5 * dt * k2[i]
    dynamics_into(xs, u, veh, k3)
    for i in range(N_STATE):
        xs[i] = x[i] + dt * k3[i]
    dynamics_into(xs, u, veh, k4)
    for i in range(N_STATE):
        x_out[i] = x[i] + (dt / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit
def rk4_step(x: np.ndarray, u: np.ndarray, veh: np.ndarray, dt: float) -> np.ndarray:
    """:func:`rk4_into` returning the new state."""
    x_out = np.empty(N_STATE)
    rk4_into(x, u, veh, dt, np.empty((5, N_STATE)), x_out)
    return x_out


@njit
def velocity_ned_into(x: np.ndarray, out: np.ndarray) -> None:
    """Velocity in NED [m/s] of state ``x`` (eq 1), written into ``out`` (3,)."""
    out[0], out[1], out[2] = ned_from_body(dcm(x[6], x[7], x[8]), x[3], x[4], x[5])


@njit
def velocity_ned(x: np.ndarray) -> np.ndarray:
    """Velocity in NED [m/s] of state ``x`` (eq 1)."""
    out = np.empty(3)
    velocity_ned_into(x, out)
    return out
