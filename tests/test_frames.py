"""Frames and angles (hexavoid.frames): the NED -> body rotation, Euler kinematics, wrapping."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from hexavoid.frames import C_bn, euler_rates, wrap_angle

# Attitudes away from the 3-2-1 singularity (|theta| < 80 deg; the tilt limit is 20 deg).
phis = st.floats(-math.pi, math.pi)
thetas = st.floats(-1.4, 1.4)
psis = st.floats(-math.pi, math.pi)
rates = st.floats(-5.0, 5.0)


@settings(max_examples=100, deadline=None)
@given(phis, thetas, psis)
def test_C_bn_is_a_proper_rotation(phi: float, theta: float, psi: float) -> None:
    C = C_bn(phi, theta, psi)
    # orthonormal and det +1 to a few ulp of the unit entries
    np.testing.assert_allclose(C @ C.T, np.eye(3), atol=1e-14)
    assert abs(np.linalg.det(C) - 1.0) < 1e-14


@settings(max_examples=100, deadline=None)
@given(phis, thetas, psis)
def test_C_bn_matches_scipy_intrinsic_zyx(phi: float, theta: float, psi: float) -> None:
    # scipy's intrinsic "ZYX" (yaw, pitch, roll) rotation maps body -> NED, so C_bn is its transpose
    R = Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix()
    np.testing.assert_allclose(C_bn(phi, theta, psi), R.T, atol=1e-14)


def test_C_bn_known_cases() -> None:
    north, east, down = np.eye(3)
    # nose east (psi = 90 deg): north lies to the left (-y_body), east straight ahead (+x_body)
    C = C_bn(0.0, 0.0, math.pi / 2)
    np.testing.assert_allclose(C @ north, [0.0, -1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(C @ east, [1.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(C @ down, [0.0, 0.0, 1.0], atol=1e-15)
    # nose up 30 deg: "down" gains a -x_body (backwards) component -sin(theta)
    th = math.radians(30.0)
    np.testing.assert_allclose(C_bn(0.0, th, 0.0) @ down, [-math.sin(th), 0.0, math.cos(th)])
    # right wing down 30 deg: "down" gains a +y_body (right) component sin(phi)
    ph = math.radians(30.0)
    np.testing.assert_allclose(C_bn(ph, 0.0, 0.0) @ down, [0.0, math.sin(ph), math.cos(ph)])


@settings(max_examples=100, deadline=None)
@given(rates, rates, rates, psis)
def test_euler_rates_are_body_rates_when_level(p: float, q: float, r: float, psi: float) -> None:
    # at phi = theta = 0 the 3-2-1 kinematics are the identity (yaw does not enter)
    np.testing.assert_allclose(euler_rates(0.0, 0.0, p, q, r), [p, q, r], atol=1e-15)


@settings(max_examples=100, deadline=None)
@given(phis, thetas, psis, rates, rates, rates)
def test_euler_rates_agree_with_the_dcm_kinematics(
    phi: float, theta: float, psi: float, p: float, q: float, r: float
) -> None:
    """dC_bn/dt = -[omega_body x] C_bn: the Euler-angle rates must turn C_bn at the body rates."""
    e = np.array([phi, theta, psi])
    e_dot = np.array(euler_rates(phi, theta, p, q, r))
    h = 1e-6
    C_plus = C_bn(*(e + h * e_dot))
    C_minus = C_bn(*(e - h * e_dot))
    C_dot_fd = (C_plus - C_minus) / (2 * h)
    W = np.array([[0.0, -r, q], [r, 0.0, -p], [-q, p, 0.0]])
    # central difference: truncation h^2 |e_dot|^3 / 6 <= 3e-8 (|e_dot| <= ~60 rad/s at
    # theta = 1.4 rad) plus rounding eps / h ~ 1e-10
    np.testing.assert_allclose(C_dot_fd, -W @ C_bn(phi, theta, psi), atol=1e-6)


@settings(max_examples=100, deadline=None)
@given(st.floats(-1e3, 1e3))
def test_wrap_angle(a: float) -> None:
    w = wrap_angle(a)
    assert -math.pi <= w <= math.pi
    # idempotent to a few ulp of pi
    assert abs(wrap_angle(w) - w) < 1e-14
    # a whole number of turns removed; sin/cos of |a| <= 1e3 lose ~|a| eps of phase
    turns = (w - a) / (2 * math.pi)
    assert abs(turns - round(turns)) < 1e-12


def test_wrap_angle_known_values() -> None:
    assert wrap_angle(0.0) == 0.0
    assert abs(wrap_angle(3 * math.pi / 2) + math.pi / 2) < 1e-15
    assert abs(wrap_angle(-3 * math.pi / 2) - math.pi / 2) < 1e-15
    assert abs(wrap_angle(2 * math.pi + 0.25) - 0.25) < 1e-15
