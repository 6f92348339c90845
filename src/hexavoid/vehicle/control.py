"""PD position, altitude and attitude control (paper eqs 7-15) with the errata of OPEN-POINTS 1-5.

Inputs: state ``x`` (see :mod:`hexavoid.vehicle.dynamics`), the desired position
``r_cmd_ned`` [m] and yaw ``psi_cmd`` [rad]. Output: the wrench ``T, L, M, N`` to allocate.
Gains travel to compiled code as a flat array built by :func:`pack_controller`.
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.frames import dcm, ned_from_body, wrap_angle
from hexavoid.jit import njit
from hexavoid.params import ControllerParams
from hexavoid.vehicle.dynamics import V_G, V_JX, V_JY, V_JZ, V_MASS

__all__ = ["pack_controller", "control"]

(C_WV, C_ZV, C_WH, C_ZH, C_WPHI, C_ZPHI, C_WTH, C_ZTH, C_WPSI, C_ZPSI, C_TILT, C_VMAX) = range(12)


def pack_controller(cp: ControllerParams, speed_limit_mps: float | None) -> np.ndarray:
    """Flat float array of the gains in the C_* order; ``speed_limit_mps=None`` -> no limit."""
    return np.array(
        [
            cp.omega_v_radps, cp.zeta_v, cp.omega_h_radps, cp.zeta_h,
            cp.omega_phi_radps, cp.zeta_phi, cp.omega_theta_radps, cp.zeta_theta,
            cp.omega_psi_radps, cp.zeta_psi, math.radians(cp.tilt_limit_deg),
            -1.0 if speed_limit_mps is None else speed_limit_mps,
        ]
    )  # fmt: skip


@njit
def _clip(a: float, lim: float) -> float:
    return min(max(a, -lim), lim)


@njit
def control(
    x: np.ndarray, r_cmd_ned: np.ndarray, psi_cmd: float, ctl: np.ndarray, veh: np.ndarray
) -> tuple[float, float, float, float]:
    """The commanded wrench (T, L, M, N) [N, N m] (eqs 7-15)."""
    phi, theta, psi = x[6], x[7], x[8]
    ub, vb, wb = x[3], x[4], x[5]
    p, q, r = x[9], x[10], x[11]
    c = dcm(phi, theta, psi)
    vn, ve, vd = ned_from_body(c, ub, vb, wb)  # eq 1
    m, g = veh[V_MASS], veh[V_G]
    wv, zv, wh, zh = ctl[C_WV], ctl[C_ZV], ctl[C_WH], ctl[C_ZH]
    # eq 7: T = m (2 zv wv z_dot + wv^2 (z - z_d) + g) / (cos phi cos theta)
    T = (
        m
        * (2 * zv * wv * vd + wv**2 * (x[2] - r_cmd_ned[2]) + g)
        / (math.cos(phi) * math.cos(theta))
    )
    # eqs 8-9 written as a velocity loop: a = 2 zh wh (v_cmd - v), v_cmd = wh/(2 zh) (r_d - r);
    # identical to the paper unless a speed limit (OPEN-POINTS 13) clips |v_cmd|.
    vx_cmd = wh / (2 * zh) * (r_cmd_ned[0] - x[0])
    vy_cmd = wh / (2 * zh) * (r_cmd_ned[1] - x[1])
    vmax = ctl[C_VMAX]
    speed_cmd = math.hypot(vx_cmd, vy_cmd)
    if vmax > 0.0 and speed_cmd > vmax:
        vx_cmd *= vmax / speed_cmd
        vy_cmd *= vmax / speed_cmd
    ax = 2 * zh * wh * (vx_cmd - vn)
    ay = 2 * zh * wh * (vy_cmd - ve)
    a_u = c[0] * ax + c[1] * ay  # eq 10: a_body = C_bn [ax, ay, 0]
    a_v = c[3] * ax + c[4] * ay
    tilt = ctl[C_TILT]
    phi_d = _clip(math.atan2(a_v, g), tilt)  # eq 11, limited to +-20 deg
    theta_d = _clip(math.atan2(-a_u, g), tilt)  # eq 12
    w_phi, w_th, w_psi = ctl[C_WPHI], ctl[C_WTH], ctl[C_WPSI]
    L = veh[V_JX] * (-2 * ctl[C_ZPHI] * w_phi * p + w_phi**2 * (phi_d - phi))  # eq 13
    M = veh[V_JY] * (-2 * ctl[C_ZTH] * w_th * q + w_th**2 * (theta_d - theta))  # eq 14
    # eq 15 with the yaw rate r (OPEN-POINTS 1) and a wrapped yaw error (OPEN-POINTS 3)
    N = veh[V_JZ] * (-2 * ctl[C_ZPSI] * w_psi * r + w_psi**2 * wrap_angle(psi_cmd - psi))
    return T, L, M, N
