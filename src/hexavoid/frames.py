"""Frames and angles, stated once.

Inertial frame: North-East-Down (NED), flat Earth. Body frame: origin at the centre of mass,
x forward (the LiDAR's boresight), y right, z down. Attitude: 3-2-1 (yaw psi, pitch theta,
roll phi) Euler angles. ``C_bn`` maps NED to body: ``v_body = C_bn @ v_ned``.
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.jit import njit

__all__ = ["C_bn", "euler_rates", "wrap_angle"]


@njit
def C_bn(phi: float, theta: float, psi: float) -> np.ndarray:
    """Direction cosine matrix NED -> body for 3-2-1 Euler angles [rad] (paper eq. 4)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    C = np.empty((3, 3))
    C[0, 0] = ct * cp
    C[0, 1] = ct * sp
    C[0, 2] = -st
    C[1, 0] = -cf * sp + sf * st * cp
    C[1, 1] = cf * cp + sf * st * sp
    C[1, 2] = sf * ct
    C[2, 0] = sf * sp + cf * st * cp
    C[2, 1] = -sf * cp + cf * st * sp
    C[2, 2] = cf * ct
    return C


@njit
def euler_rates(phi: float, theta: float, p: float, q: float, r: float) -> np.ndarray:
    """[phi_dot, theta_dot, psi_dot] from body rates [rad/s], standard 3-2-1 form (OPEN-POINTS 4).

    Singular at theta = +-90 deg, which the +-20 deg tilt limit keeps far away.
    """
    cf, sf = math.cos(phi), math.sin(phi)
    ct, tt = math.cos(theta), math.tan(theta)
    out = np.empty(3)
    out[0] = p + (q * sf + r * cf) * tt
    out[1] = q * cf - r * sf
    out[2] = (q * sf + r * cf) / ct
    return out


@njit
def wrap_angle(a: float) -> float:
    """Wrap an angle [rad] to [-pi, pi] (OPEN-POINTS 3)."""
    return math.atan2(math.sin(a), math.cos(a))
