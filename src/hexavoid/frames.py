"""Frames and angles, stated once.

Inertial frame: North-East-Down (NED), flat Earth. Body frame: origin at the centre of mass,
x forward (the LiDAR's boresight), y right, z down. Attitude: 3-2-1 (yaw psi, pitch theta,
roll phi) Euler angles. ``C_bn`` maps NED to body: ``v_body = C_bn @ v_ned``.
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.jit import njit

__all__ = ["dcm", "C_bn", "euler_rates", "wrap_angle"]


@njit
def dcm(phi: float, theta: float, psi: float) -> tuple[float, ...]:
    """The nine entries of ``C_bn`` row by row, for 3-2-1 Euler angles [rad] (paper eq. 4)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return (
        ct * cp, ct * sp, -st,
        -cf * sp + sf * st * cp, cf * cp + sf * st * sp, sf * ct,
        sf * sp + cf * st * cp, -sf * cp + cf * st * sp, cf * ct,
    )  # fmt: skip


@njit
def C_bn(phi: float, theta: float, psi: float) -> np.ndarray:
    """Direction cosine matrix NED -> body (3x3) of :func:`dcm`."""
    return np.array(dcm(phi, theta, psi)).reshape(3, 3)


@njit
def euler_rates(
    phi: float, theta: float, p: float, q: float, r: float
) -> tuple[float, float, float]:
    """(phi_dot, theta_dot, psi_dot) from body rates [rad/s], standard 3-2-1 form (OPEN-POINTS 4).

    Singular at theta = +-90 deg, which the +-20 deg tilt limit keeps far away.
    """
    cf, sf = math.cos(phi), math.sin(phi)
    ct, tt = math.cos(theta), math.tan(theta)
    return (p + (q * sf + r * cf) * tt, q * cf - r * sf, (q * sf + r * cf) / ct)


@njit
def wrap_angle(a: float) -> float:
    """Wrap an angle [rad] to [-pi, pi] (OPEN-POINTS 3)."""
    return math.atan2(math.sin(a), math.cos(a))
