"""Frames and angles, stated once.

Inertial frame: North-East-Down (NED), flat Earth. Body frame: origin at the centre of mass,
x forward (the LiDAR's boresight), y right, z down. Attitude: 3-2-1 (yaw psi, pitch theta,
roll phi) Euler angles. ``C_bn`` maps NED to body: ``v_body = C_bn @ v_ned``.
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.jit import njit

__all__ = ["dcm", "C_bn", "body_from_ned", "ned_from_body", "euler_rates", "wrap_angle"]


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
def body_from_ned(c: tuple, x: float, y: float, z: float) -> tuple[float, float, float]:
    """``C_bn @ [x, y, z]`` with ``c`` the nine entries of :func:`dcm`: NED to body."""
    return (
        c[0] * x + c[1] * y + c[2] * z,
        c[3] * x + c[4] * y + c[5] * z,
        c[6] * x + c[7] * y + c[8] * z,
    )


@njit
def ned_from_body(c: tuple, x: float, y: float, z: float) -> tuple[float, float, float]:
    """``C_bn^T @ [x, y, z]`` with ``c`` the nine entries of :func:`dcm`: body to NED."""
    return (
        c[0] * x + c[3] * y + c[6] * z,
        c[1] * x + c[4] * y + c[7] * z,
        c[2] * x + c[5] * y + c[8] * z,
    )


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
