"""Six-rotor allocation (eq 6), its minimum-norm inverse and rotor clipping (OPEN-POINTS 5)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import null_space

from hexavoid.params import VehicleParams
from hexavoid.vehicle.mixer import allocation_matrix, allocation_pinv, mix

VP = VehicleParams()
B = allocation_matrix(VP)
B_PINV = allocation_pinv(VP)
MG = VP.mass_kg * VP.gravity_mps2


def test_allocation_matrix_is_eq_6_entry_by_entry() -> None:
    """Eq 6 typed from the paper, with Table 1's k_f = 0.11, k_tau = 0.052, l = 0.5 m."""
    kf, kt, l = 0.11, 0.052, 0.5  # noqa: E741 (the paper's symbol)
    assert (VP.thrust_coeff_Ns2, VP.drag_coeff_Nms2, VP.arm_length_m) == (kf, kt, l)
    r3 = np.sqrt(3.0) / 2.0
    eq6 = np.array([
        [kf, kf, kf, kf, kf, kf],
        [-kf * l / 2, -kf * l, -kf * l / 2, kf * l / 2, kf * l, kf * l / 2],
        [r3 * kf * l, 0.0, -r3 * kf * l, -r3 * kf * l, 0.0, r3 * kf * l],
        [kt, -kt, kt, -kt, kt, -kt],
    ])  # fmt: skip
    assert B.shape == (4, 6)
    for i in range(4):
        for j in range(6):
            assert B[i, j] == pytest.approx(eq6[i, j], rel=1e-15, abs=0.0), (i, j)
    # the same rows from the geometry: rotor k's thrust -k_f w^2 z_b at (x_k, y_k, 0) makes
    # the moment (x_k, y_k, 0) x (0, 0, -k_f w^2) = k_f w^2 (-y_k, x_k, 0), with the rotors
    # l from the centre at 30 + 60 (k - 1) deg from the nose towards the right (rotor 1 front
    # right, rotor 2 on the right, ...)
    ang = np.radians(30.0 + 60.0 * np.arange(6))
    np.testing.assert_allclose(B[1], -kf * l * np.sin(ang), atol=1e-16)
    np.testing.assert_allclose(B[2], kf * l * np.cos(ang), atol=1e-16)


def test_allocation_has_full_row_rank_and_a_right_inverse() -> None:
    assert B.shape == (4, 6) and B_PINV.shape == (6, 4)
    assert np.linalg.matrix_rank(B) == 4
    np.testing.assert_allclose(B @ B_PINV, np.eye(4), atol=1e-14)


def test_pinv_is_the_minimum_norm_solution() -> None:
    # the minimum-norm solution has no component along B's null space (2-dimensional here)
    N = null_space(B)
    assert N.shape == (6, 2)
    u = np.array([MG, 0.3, -0.2, 0.1])
    np.testing.assert_allclose(N.T @ (B_PINV @ u), 0.0, atol=1e-12)


# Wrenches near hover: T in [0.5, 2] m g, |L|, |M|, |N| <= 1 N m. Each rotor's w^2 is
# T / (6 k_f) >= 17.5 rad^2/s^2 plus at most sum_j |B_pinv[i, j]| * 1 N m = 14.5 in magnitude,
# so every such wrench is feasible (all w^2 > 0) and must be reproduced.
@settings(max_examples=100, deadline=None)
@given(
    st.floats(0.5, 2.0),
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
)
def test_feasible_wrench_round_trips(t_over_mg: float, L: float, M: float, N: float) -> None:
    u = np.array([t_over_mg * MG, L, M, N])
    w2, u_real = mix(u, B, B_PINV)
    assert np.all(w2 > 0.0)
    # B @ pinv(B) = I to ~1e-15; entries of B times w^2 ~ 50 give ~1e-13 absolute
    np.testing.assert_allclose(u_real, u, rtol=0.0, atol=1e-12)


def test_infeasible_wrench_is_clipped_and_realised_as_the_rotors_make_it() -> None:
    # a large negative yaw moment at low thrust needs w^2 < 0 on the three rotors with +k_tau
    u = np.array([0.2 * MG, 0.0, 0.0, -5.0])
    assert np.min(B_PINV @ u) < 0.0
    w2, u_real = mix(u, B, B_PINV)
    assert np.all(w2 >= 0.0)
    assert np.count_nonzero(w2 == 0.0) == 3
    np.testing.assert_array_equal(u_real, B @ w2)  # what the clipped rotors make
    # clipping the negative rotors up to zero adds thrust and weakens the yaw moment
    assert u_real[0] > u[0]
    assert u[3] < u_real[3] < 0.0
