"""Frames and angles (hexavoid.frames): the NED -> body rotation, Euler kinematics, wrapping."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from hexavoid.frames import C_bn, body_from_ned, dcm, euler_rates, ned_from_body, wrap_angle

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


def _eq4(phi: float, theta: float, psi: float) -> np.ndarray:
    """C_b/n of eq 4, typed entry by entry from the paper."""
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                              math.cos(psi), math.sin(psi))  # fmt: skip
    return np.array([
        [ct * cp, ct * sp, -st],
        [-cf * sp + sf * st * cp, cf * cp + sf * st * sp, sf * ct],
        [sf * sp + cf * st * cp, -sf * cp + cf * st * sp, cf * ct],
    ])  # fmt: skip


def _321(phi: float, theta: float, psi: float) -> np.ndarray:
    """The same rotation composed of its three axis rotations (3-2-1: yaw, then pitch, then
    roll), each the frame rotation [[1, 0, 0], [0, c, s], [0, -s, c]] about its own axis."""

    def about(axis: int, a: float) -> np.ndarray:
        i, j = [k for k in range(3) if k != axis]
        R = np.eye(3)
        R[i, i] = R[j, j] = math.cos(a)
        R[i, j], R[j, i] = math.sin(a), -math.sin(a)
        return R

    # about y the cyclic order (z, x) puts +sin below the diagonal: hence -theta
    return about(0, phi) @ about(1, -theta) @ about(2, psi)


@settings(max_examples=100, deadline=None)
@given(phis, thetas, psis, *(st.floats(-100.0, 100.0),) * 3)
def test_ned_from_body_is_the_transpose_of_eq_4(phi, theta, psi, x, y, z) -> None:
    C = _eq4(phi, theta, psi)
    np.testing.assert_allclose(C, _321(phi, theta, psi), atol=1e-15)
    c = dcm(phi, theta, psi)
    v_ned = np.array(ned_from_body(c, x, y, z))
    # body -> NED is C_b/n^T (eq 1); entries ~1e2 with a few roundings each: 1e-12 absolute
    np.testing.assert_allclose(v_ned, C.T @ np.array([x, y, z]), rtol=0.0, atol=1e-12)
    assert np.linalg.norm(v_ned) == pytest.approx(math.sqrt(x * x + y * y + z * z), abs=1e-12)
    np.testing.assert_allclose(body_from_ned(c, *v_ned), [x, y, z], rtol=0.0, atol=1e-12)


def test_ned_from_body_known_axes() -> None:
    def ned(euler_deg: tuple[float, float, float], body: tuple[float, float, float]):
        return ned_from_body(dcm(*np.radians(euler_deg)), *body)

    s30, c30 = math.sin(math.radians(30.0)), math.cos(math.radians(30.0))
    np.testing.assert_allclose(ned((0, 0, 0), (1, 2, 3)), [1, 2, 3], atol=1e-15)  # level north
    np.testing.assert_allclose(ned((0, 0, 90), (1, 0, 0)), [0, 1, 0], atol=1e-15)  # nose east
    np.testing.assert_allclose(ned((0, 0, 90), (0, 1, 0)), [-1, 0, 0], atol=1e-15)  # right: S
    np.testing.assert_allclose(ned((0, 0, 180), (1, 0, 0)), [-1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(ned((0, 30, 0), (1, 0, 0)), [c30, 0, -s30], atol=1e-15)  # nose up
    np.testing.assert_allclose(ned((90, 0, 0), (0, 1, 0)), [0, 0, 1], atol=1e-15)  # wing down
    # right wing down 30 deg: the body's z (down) leans west, so the thrust (-z_b) leans east
    np.testing.assert_allclose(ned((30, 0, 0), (0, 0, 1)), [0, -s30, c30], atol=1e-15)
    # nose east and up 30 deg: forward is east and up
    np.testing.assert_allclose(ned((0, 30, 90), (1, 0, 0)), [0, c30, -s30], atol=1e-15)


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
