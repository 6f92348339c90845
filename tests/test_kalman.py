"""The 9-state constant-acceleration Kalman filter (eqs 19-22) and the track life cycle."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm
from scipy.stats import chi2

from hexavoid.estimation.kalman import (
    kf_predict,
    kf_update,
    measurement_matrix,
    transition_matrix,
    virtual_measurement,
)
from hexavoid.estimation.track import Track
from hexavoid.params import EstimatorParams

DT = 0.1  # the LiDAR period


def position(x: np.ndarray) -> np.ndarray:
    return x[0::3]  # eq 19 order: x, x_dot, x_ddot, y, ...


def velocity(x: np.ndarray) -> np.ndarray:
    return x[1::3]


def acceleration(x: np.ndarray) -> np.ndarray:
    return x[2::3]


H = measurement_matrix()


def _continuous_model_F(dt: float) -> np.ndarray:
    """The exact transition of constant acceleration, by integrating its continuous model
    x_dot = A x (per axis: position' = velocity, velocity' = acceleration, acceleration' = 0)
    over dt: F = expm(A dt). Built without :func:`transition_matrix`, as the truth's model."""
    A = np.zeros((9, 9))
    for a in range(0, 9, 3):
        A[a, a + 1] = A[a + 1, a + 2] = 1.0
    return expm(A * dt)


def _eq20_as_printed(dt: float) -> np.ndarray:
    """Eq 20 as the paper prints it: ones on the diagonal, dt on the first superdiagonal of
    each axis block, nothing else (no dt^2 / 2)."""
    F = np.eye(9)
    for a in range(0, 9, 3):
        F[a, a + 1] = F[a + 1, a + 2] = dt
    return F


@pytest.mark.parametrize("dt", [0.1, 0.05, 1.0])
def test_transition_matrix_is_the_integrated_model_or_eq_20_as_printed(dt: float) -> None:
    # expm of the nilpotent A is I + A dt + A^2 dt^2 / 2 to rounding
    np.testing.assert_allclose(transition_matrix(dt, exact=True), _continuous_model_F(dt),
                               rtol=0.0, atol=1e-15)  # fmt: skip
    np.testing.assert_array_equal(transition_matrix(dt, exact=False), _eq20_as_printed(dt))
    block = transition_matrix(dt, exact=True)[3:6, 3:6]  # the y axis, entry by entry
    np.testing.assert_array_equal(block, [[1.0, dt, 0.5 * dt * dt], [0.0, 1.0, dt], [0, 0, 1]])


def _wiener_q(dt: float, q: float) -> np.ndarray:
    """Discrete Q of a continuous white-noise jerk of intensity q [m^2/s^5], per axis."""
    blk = q * np.array(
        [[dt**5 / 20, dt**4 / 8, dt**3 / 6], [dt**4 / 8, dt**3 / 3, dt**2 / 2],
         [dt**3 / 6, dt**2 / 2, dt]]
    )  # fmt: skip
    return np.kron(np.eye(3), blk)


TABLE1 = EstimatorParams()
CASES = {
    # Table 1's diagonal Q and R = 1e-8 m^2, and a jerk-noise Q with a 0.1 m sensor
    "table1": (np.diag(TABLE1.q_diag), np.diag(TABLE1.r_diag_m2)),
    "wiener": (_wiener_q(DT, 1.0), 1e-2 * np.eye(3)),
}
N_RUNS, N_STEPS = 50, 100


def _monte_carlo(Q: np.ndarray, R: np.ndarray, exact_filter: bool, seed: int):
    """NEES (runs, steps) and NIS (runs, steps) of the filter on exact constant-acceleration
    truth driven by white noise of covariance Q, seen through white noise of covariance R."""
    rng = np.random.default_rng(seed)
    # the truth moves by the integrated continuous model, not by the matrix under test
    F_true, F_filt = _continuous_model_F(DT), transition_matrix(DT, exact=exact_filter)
    P0 = np.kron(np.eye(3), np.diag([1.0, 1.0, 0.1]))
    Lq, Lr, L0 = (np.linalg.cholesky(M) for M in (Q, R, P0))
    nees, nis = np.empty((N_RUNS, N_STEPS)), np.empty((N_RUNS, N_STEPS))
    for i in range(N_RUNS):
        x_true = L0 @ rng.standard_normal(9)  # truth drawn from the filter's prior N(0, P0)
        x, P = np.zeros(9), P0.copy()
        for k in range(N_STEPS):
            x_true = F_true @ x_true + Lq @ rng.standard_normal(9)
            y = H @ x_true + Lr @ rng.standard_normal(3)
            kf_predict(x, P, F_filt, Q)
            nis[i, k] = kf_update(x, P, y, R)
            e = x_true - x
            nees[i, k] = e @ np.linalg.solve(P, e)
    return nees, nis


def _fraction_inside(nees: np.ndarray) -> float:
    """Share of steps whose run-averaged NEES lies in the two-sided 95 % chi-square interval
    (N * mean NEES ~ chi2(9 N) for a consistent filter)."""
    lo, hi = chi2.ppf([0.025, 0.975], 9 * N_RUNS) / N_RUNS
    m = nees.mean(axis=0)
    return float(np.mean((m >= lo) & (m <= hi)))


@pytest.mark.parametrize("case", sorted(CASES))
def test_filter_is_consistent_on_its_own_model(case: str) -> None:
    Q, R = CASES[case]
    nees, nis = _monte_carlo(Q, R, exact_filter=True, seed=20200313)
    # 95 % of steps are expected inside; the steps are correlated in time, so allow 90 %
    assert _fraction_inside(nees) >= 0.90
    assert 8.5 < nees.mean() < 9.5  # E[NEES] = dim x = 9
    # innovations of a consistent filter are white: the sum of all NIS ~ chi2(3 N K)
    lo, hi = chi2.ppf([0.025, 0.975], 3 * nis.size) / nis.size
    assert lo <= nis.mean() <= hi


@pytest.mark.parametrize("case", sorted(CASES))
def test_eq20_as_printed_is_inconsistent_with_constant_acceleration(case: str) -> None:
    """exact=False drops dt^2/2 a from the position: on the same truth the NEES test fails,
    which also shows the consistency test above can fail."""
    Q, R = CASES[case]
    nees, _ = _monte_carlo(Q, R, exact_filter=False, seed=20200313)
    assert _fraction_inside(nees) < 0.5
    assert nees.mean() > 10.0


def _block_diagonal_spd(rng: np.random.Generator, scale: float) -> np.ndarray:
    """A random 9x9 SPD matrix with three 3x3 axis blocks and no cross-axis terms."""
    blocks = []
    for _ in range(3):
        A = rng.normal(0.0, scale, (3, 3))
        blocks.append(A @ A.T + 1e-3 * scale**2 * np.eye(3))
    M = np.zeros((9, 9))
    for a, blk in enumerate(blocks):
        M[3 * a : 3 * a + 3, 3 * a : 3 * a + 3] = blk
    return M


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), exact=st.booleans())
def test_axis_by_axis_filter_equals_the_9_state_matrix_form(seed: int, exact: bool) -> None:
    """Predict and update, computed on the axis blocks, equal the textbook 9-state formulas
    (x = F x, P = F P F^T + Q; K = P H^T S^-1, Joseph form) on block-diagonal P, Q, R."""
    rng = np.random.default_rng(seed)
    F = transition_matrix(DT, exact)
    P, Q = _block_diagonal_spd(rng, 1.0), _block_diagonal_spd(rng, 0.1)
    R = np.diag(rng.uniform(1e-4, 1.0, 3))
    x, y = rng.normal(0.0, 5.0, 9), rng.normal(0.0, 5.0, 3)
    x_pred, P_pred = F @ x, F @ P @ F.T + Q
    S = H @ P_pred @ H.T + R
    K = P_pred @ H.T @ np.linalg.inv(S)
    nu = y - H @ x_pred
    IKH = np.eye(9) - K @ H
    x_want, P_want = x_pred + K @ nu, IKH @ P_pred @ IKH.T + K @ R @ K.T
    kf_predict(x, P, F, Q)
    np.testing.assert_allclose(x, x_pred, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(P, P_pred, rtol=1e-12, atol=1e-12)
    nis = kf_update(x, P, y, R)
    np.testing.assert_allclose(x, x_want, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(P, 0.5 * (P_want + P_want.T), rtol=1e-10, atol=1e-12)
    assert nis == pytest.approx(float(nu @ np.linalg.solve(S, nu)), rel=1e-10)
    off_axis = np.kron(1.0 - np.eye(3), np.ones((3, 3))).astype(bool)
    assert not P[off_axis].any()  # no cross-axis term appears


@settings(max_examples=50, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    log_r=st.floats(-10.0, 0.0),
    exact=st.booleans(),
    updates=st.lists(st.booleans(), min_size=1, max_size=40),
)
def test_covariance_stays_symmetric_psd(seed: int, log_r: float, exact: bool, updates) -> None:
    rng = np.random.default_rng(seed)
    F = transition_matrix(DT, exact)
    Q = np.diag(TABLE1.q_diag)
    R = 10.0**log_r * np.eye(3)
    x, P = np.zeros(9), np.diag(rng.uniform(0.0, 10.0, 9))
    for do_update in updates:
        kf_predict(x, P, F, Q)
        if do_update:
            nis = kf_update(x, P, rng.normal(0.0, 10.0, 3), R)
            assert nis >= 0.0
            np.testing.assert_array_equal(P, P.T)  # the update symmetrises exactly
        ev = np.linalg.eigvalsh(0.5 * (P + P.T))
        # Joseph form: PSD up to rounding relative to the largest variance
        assert ev.min() >= -1e-12 * max(ev.max(), 1.0)


@settings(max_examples=50, deadline=None)
@given(
    st.lists(st.floats(-100.0, 100.0), min_size=9, max_size=9),
    st.floats(0.01, 1.0),
)
def test_virtual_measurement_is_the_prediction(x_list, dt: float) -> None:
    x = np.array(x_list)
    y = virtual_measurement(x, dt)
    # eq 22 is the constant-acceleration position p + v dt + a dt^2 / 2 (rounding ~1e-14 of 1e2)
    kinematic = position(x) + velocity(x) * dt + 0.5 * acceleration(x) * dt * dt
    np.testing.assert_allclose(y, kinematic, rtol=0, atol=1e-12)
    # which is H F x of the exact transition, and differs from eq 20 as printed (p + v dt) by
    # the missing dt^2/2 a
    np.testing.assert_allclose(y, H @ transition_matrix(dt, exact=True) @ x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        y - H @ _eq20_as_printed(dt) @ x, 0.5 * dt**2 * acceleration(x), atol=1e-12
    )


def test_track_life_cycle() -> None:
    ep = EstimatorParams()  # x0 = 0, P0 = 0, no update on first detection, 5-step delay
    radii = [0.8, 1.3, None, 0.5, 1.1]  # frames 1..5 after the first detection
    assert ep.delay_steps == len(radii)
    tr = Track(ep, DT, exact_transition=True)
    for _ in range(3):  # nothing seen yet: nothing starts
        tr.step(None, 0.0)
    assert not tr.started and not tr.ready
    c0 = np.array([9.98, 0.0, -3.0])
    tr.step(c0, 0.9)
    # first detection starts the filter without updating it: the estimate is still x0
    assert tr.started and not tr.ready
    np.testing.assert_array_equal(tr.x, ep.x0)
    assert tr.radius_max_m == 0.9
    expected_max = [0.9, 1.3, 1.3, 1.3, 1.3]
    for k, (rad, r_max) in enumerate(zip(radii, expected_max, strict=True), start=1):
        centre = None if rad is None else c0 - 0.3 * k * np.array([1.0, 0.0, 0.0])
        tr.step(centre, 0.0 if rad is None else rad)
        assert tr.radius_max_m == r_max  # running maximum, untouched by empty frames
        # ready exactly delay_steps frames after the first detection
        assert tr.ready == (k >= ep.delay_steps)


def test_track_first_detection_variants() -> None:
    c0 = np.array([9.98, 1.0, -3.0])
    tr = Track(EstimatorParams(init="first_measurement"), DT, exact_transition=True)
    tr.step(c0, 1.0)
    np.testing.assert_array_equal(position(tr.x), c0)
    np.testing.assert_array_equal(velocity(tr.x), 0.0)
    tr = Track(EstimatorParams(update_on_first_detection=True), DT, exact_transition=True)
    tr.step(c0, 1.0)
    # P0 = 0, so the prior is Q: the gain 1e-8 / (1e-8 + 1e-8) pulls the position half-way
    np.testing.assert_allclose(position(tr.x), 0.5 * c0, rtol=1e-12)
    tr = Track(EstimatorParams(delay_steps=0), DT, exact_transition=True)
    tr.step(c0, 1.0)
    assert tr.ready


def test_virtual_update_keeps_the_prediction_and_shrinks_the_covariance() -> None:
    """OPEN-POINTS 11: with nothing seen, the eq 22 measurement adds no information to the
    estimate (it stays at F x) but the update still shrinks P."""
    ep = EstimatorParams(init="first_measurement", p0_diag=(1.0,) * 9)
    tr = Track(ep, DT, exact_transition=True)
    tr.step(np.array([5.0, 0.0, -3.0]), 1.0)
    tr.step(np.array([4.7, 0.1, -3.0]), 1.0)
    x_prev, P_prev = tr.x.copy(), tr.P.copy()
    tr.step(None, 0.0)
    x_pred, P_pred = x_prev.copy(), P_prev.copy()
    kf_predict(x_pred, P_pred, tr.F, tr.Q)
    np.testing.assert_allclose(tr.x, x_pred, rtol=0, atol=1e-12)
    assert np.trace(tr.P) < np.trace(P_pred)


def test_coasting_by_prediction_keeps_the_prediction_and_its_covariance() -> None:
    """``unseen = "predict"``: a frame without points is the prediction alone, x = F x and
    P = F P F' + Q, so the covariance grows where eq 22's update would shrink it; the next
    measurement then weighs as much as a fresh one."""
    ep = EstimatorParams(init="first_measurement", p0_diag=(1.0,) * 9, unseen="predict")
    tr = Track(ep, DT, exact_transition=True)
    tr.step(np.array([5.0, 0.0, -3.0]), 1.0)
    tr.step(np.array([4.7, 0.1, -3.0]), 1.0)
    x_pred, P_pred = tr.x.copy(), tr.P.copy()
    kf_predict(x_pred, P_pred, tr.F, tr.Q)
    trace_before = np.trace(tr.P)
    tr.step(None, 0.0)
    np.testing.assert_array_equal(tr.x, x_pred)
    np.testing.assert_array_equal(tr.P, P_pred)
    assert np.trace(tr.P) > trace_before
    assert tr.meta[1] == 2.0  # the frame counts
