"""The proposed decision's pruning (Figure 4c-d), the choice among the candidates, the
all-pruned case (OPEN-POINTS 16) and v ~ 0 (OPEN-POINTS 15), on built encounters whose answer
is worked out here (tests/guidance_reference.py: plain numpy from the paper's equations)."""

from __future__ import annotations

import numpy as np
import pytest

from guidance_reference import (
    Obstacle,
    circle,
    closest_to,
    pruned,
    tangent_candidates,
    threat_time,
    unit,
)
from hexavoid.guidance.options import GuidanceParams, pack_guidance
from hexavoid.guidance.proposed import AVOID, GOAL, proposed_decision

GP = GuidanceParams()
HORIZON, STEP, DT_P = GP.detect_horizon_s, GP.detect_step_s, GP.prune_step_s
N_P, N_C = round(GP.prune_horizon_s / GP.prune_step_s), GP.n_candidates
ORIGIN = np.zeros(3)
ALL = np.ones(N_C, dtype=bool)


def _decide(
    r: np.ndarray, v: np.ndarray, obs: Obstacle, r_s: float, **settings: object
) -> tuple[int, np.ndarray, float]:
    return proposed_decision(r, v, obs.xhat, r_s, pack_guidance(GuidanceParams(**settings)))


# An obstacle from the east crossing the path of a UAV flying north at 2 m/s, half a metre
# below its level (so that no two candidates tie): threat at t_a = 4.0 s
V_CROSS = np.array([2.0, 0.0, 0.0])
CROSSING = Obstacle(np.array([10.0, 10.0, 0.5]), np.array([0.0, -2.0, 0.0]), np.zeros(3))


@pytest.mark.parametrize("prune_horizon_s", [0.0, 0.5, 1.0])
def test_pruning_drops_the_candidates_inside_a_later_predicted_sphere(
    prune_horizon_s: float,
) -> None:
    """Candidates inside a sphere predicted over (t_a, t_a + Delta t_p] are dropped, the last
    step included; the kept one nearest the velocity is chosen (Figure 4d: not the nearest
    of all: the western candidates lie where the obstacle is going)."""
    step = 0.5
    mode, aim, t_a = _decide(ORIGIN, V_CROSS, CROSSING, 3.0, prune_horizon_s=prune_horizon_s,
                             prune_step_s=step)  # fmt: skip
    want_t, margin = threat_time(ORIGIN, V_CROSS, CROSSING, 3.0, HORIZON, STEP)
    assert margin > 1e-6 and mode == AVOID and t_a == pytest.approx(want_t, abs=1e-12)
    cands = tangent_candidates(ORIGIN, CROSSING.at(t_a), 3.0, N_C)
    gone, margin = pruned(cands, CROSSING, t_a, 3.0, round(prune_horizon_s / step), step)
    assert margin > 1e-6
    best = closest_to(ORIGIN, V_CROSS, cands, ~gone)
    np.testing.assert_allclose(aim, cands[best], atol=1e-12)
    nearest_of_all = closest_to(ORIGIN, V_CROSS, cands, ALL)
    assert (best != nearest_of_all) == (prune_horizon_s > 0.0)  # the pruning bites


def test_the_default_pruning_of_the_crossing() -> None:
    mode, aim, t_a = _decide(ORIGIN, V_CROSS, CROSSING, 3.0)
    assert mode == AVOID and t_a == pytest.approx(4.0, abs=1e-12)
    cands = tangent_candidates(ORIGIN, CROSSING.at(4.0), 3.0, N_C)
    gone, margin = pruned(cands, CROSSING, 4.0, 3.0, N_P, DT_P)
    assert margin > 1e-6 and 0 < gone.sum() < N_C
    assert gone[closest_to(ORIGIN, V_CROSS, cands, ALL)]
    np.testing.assert_allclose(aim, cands[closest_to(ORIGIN, V_CROSS, cands, ~gone)], atol=1e-12)


def _receding_encounters(n: int) -> list[tuple[np.ndarray, np.ndarray, Obstacle, float]]:
    """UAVs overtaking obstacles that recede along the line of sight, the velocity a little
    off it: the sphere at t_a + j dt lies further along the cone's axis, and a point of the
    tangent circle is at distance^2 r^2 + 2 s r^2 / D + s^2 > r^2 from it (s = |v_o| j dt),
    so no later sphere covers any candidate. The candidates all lie on the sphere at t_a."""
    rng = np.random.default_rng(18)
    out: list[tuple[np.ndarray, np.ndarray, Obstacle, float]] = []
    while len(out) < n:
        u = unit(rng.normal(size=3))
        side = rng.normal(size=3)
        side = unit(side - (side @ u) * u)
        r0, s_o, r_s = rng.normal(scale=5.0, size=3), rng.uniform(0.5, 2.0), rng.uniform(3, 5)
        v = (s_o + rng.uniform(2.0, 5.0)) * unit(u + rng.uniform(0.03, 0.1) * side)
        obs = Obstacle(r0 + rng.uniform(15.0, 40.0) * u, s_o * u, np.zeros(3))
        t_a, margin = threat_time(r0, v, obs, r_s, HORIZON, STEP)
        if t_a > 0.0 and margin > 1e-6:
            out.append((r0, v, obs, r_s))
    return out


def test_the_sphere_at_t_a_itself_prunes_nothing() -> None:
    """The cone's own sphere at t_a holds every candidate on its surface: pruning starts
    after t_a (Figure 4c), else rounding would drop about half of the tangent points. Over
    30 built encounters every candidate is kept and the one nearest the velocity chosen."""
    for r0, v, obs, r_s in _receding_encounters(30):
        t_a, _ = threat_time(r0, v, obs, r_s, HORIZON, STEP)
        mode, aim, got_t = proposed_decision(r0, v, obs.xhat, r_s, pack_guidance(GP))
        assert mode == AVOID and got_t == pytest.approx(t_a, abs=1e-12)
        cands = tangent_candidates(r0, obs.at(t_a), r_s, N_C)
        gap = np.abs(np.linalg.norm(cands - obs.at(t_a), axis=1) - r_s)
        assert gap.max() < 1e-12  # on the sphere at t_a, to rounding
        gone, margin = pruned(cands, obs, t_a, r_s, N_P, DT_P)
        assert not gone.any() and margin > 1e-3
        np.testing.assert_allclose(aim, cands[closest_to(r0, v, cands, ALL)], atol=1e-9)


# Head-on, slightly offset: the sphere coming towards the UAV covers the whole tangent circle
# at every later step (distance^2 r^2 - 2 s r^2 / D + s^2 < r^2 for s < 2 r^2 / D)
HEAD_ON = Obstacle(np.array([20.0, 0.5, 0.3]), np.array([-1.0, 0.0, 0.0]), np.zeros(3))


@pytest.mark.parametrize("all_pruned", ["unpruned", "goal"])
def test_when_every_candidate_is_pruned(all_pruned: str) -> None:
    """OPEN-POINTS 16: ``unpruned`` chooses among all candidates, ``goal`` does not avoid."""
    mode, aim, t_a = _decide(ORIGIN, V_CROSS, HEAD_ON, 3.0, all_pruned=all_pruned)
    want_t, margin = threat_time(ORIGIN, V_CROSS, HEAD_ON, 3.0, HORIZON, STEP)
    assert margin > 1e-6 and t_a == pytest.approx(want_t, abs=1e-12)  # 5.7 s
    cands = tangent_candidates(ORIGIN, HEAD_ON.at(t_a), 3.0, N_C)
    gone, margin = pruned(cands, HEAD_ON, t_a, 3.0, N_P, DT_P)
    assert gone.all() and margin > 1e-6
    if all_pruned == "goal":
        assert mode == GOAL
    else:
        assert mode == AVOID
        np.testing.assert_allclose(aim, cands[closest_to(ORIGIN, V_CROSS, cands, ALL)], atol=1e-12)


# v ~ 0 (OPEN-POINTS 15). A hovering UAV is inside the sphere predicted at t_a (eq 24 with
# v = 0 puts the UAV's predicted position where it is), so the escape circle: radius r_s
# about the predicted track's point nearest the UAV, square to the estimated velocity. The
# obstacle comes from the north, 1 m east of the UAV, and the estimate bends its track west
# (a = -0.2 m/s^2 east): at t_a = 3.6 s it is at (2.8, 1 - 0.1 t_a^2, 0) = (2.8, -0.296, 0).
BENT = Obstacle(np.array([10.0, 1.0, 0.0]), np.array([-2.0, 0.0, 0.0]), np.array([0.0, -0.2, 0.0]))
FOOT = np.array([0.0, 1.0 - 0.1 * 3.6**2, 0.0])  # the track's point nearest the UAV at t_a
ESCAPE = circle(FOOT, 3.0, np.array([-1.0, 0.0, 0.0]), N_C)  # index 0 west, 9 down, 18 east


def _kept_escape() -> np.ndarray:
    gone, margin = pruned(ESCAPE, BENT, 3.6, 3.0, N_P, DT_P)
    assert margin > 1e-6 and gone.any() and not gone.all()
    return ~gone


def test_at_rest_the_kept_candidate_farthest_from_the_predicted_track() -> None:
    """``track_clearance``: the kept candidate whose least distance to the predicted centres
    over [t_a, t_a + Delta t_p] is largest: the track bends west, so the eastern one, FOOT +
    (0, 3, 0) = (0, 2.704, 0)."""
    mode, aim, t_a = _decide(ORIGIN, np.zeros(3), BENT, 3.0)
    assert mode == AVOID and t_a == pytest.approx(3.6, abs=1e-12)
    track = np.array([BENT.at(3.6 + j * DT_P) for j in range(N_P + 1)])
    clearance = np.min(np.linalg.norm(ESCAPE[:, None, :] - track[None], axis=2), axis=1)
    best = int(np.argmax(np.where(_kept_escape(), clearance, -np.inf)))
    assert best == 18
    np.testing.assert_allclose(aim, [0.0, 2.704, 0.0], atol=1e-12)


def test_at_rest_the_first_kept_candidate() -> None:
    """``first``: the kept candidate of lowest index; 0-7 (the western ones) are pruned."""
    mode, aim, _ = _decide(ORIGIN, np.zeros(3), BENT, 3.0, zero_velocity="first")
    first = int(np.argmax(_kept_escape()))
    assert mode == AVOID and first == 8
    np.testing.assert_allclose(aim, ESCAPE[first], atol=1e-12)


@pytest.mark.parametrize("speed", [0.0999, 0.1, 0.2])
def test_the_velocity_rule_holds_from_zero_speed_mps_up(speed: float) -> None:
    """Below ``zero_speed_mps`` (0.1 m/s) the velocity is "~0"; from it up the kept candidate
    nearest the velocity (here climbing) is chosen. The climb moves the UAV's predicted
    position up by 0.72 m at most: t_a and the escape circle stay the same."""
    v = np.array([0.0, 0.0, -speed])
    mode, aim, t_a = _decide(ORIGIN, v, BENT, 3.0)
    assert mode == AVOID and t_a == pytest.approx(3.6, abs=1e-12)
    want = 18 if speed < 0.1 else closest_to(ORIGIN, v, ESCAPE, _kept_escape())
    assert want != 18 or speed < 0.1
    np.testing.assert_allclose(aim, ESCAPE[want], atol=1e-12)
