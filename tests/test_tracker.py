"""The multi-target tracker (estimation/tracker.py) on built encounters seen by the LiDAR,
and its assignment solver (estimation/assignment.py) against scipy."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from hexavoid.estimation.assignment import assign_min_cost, assignment_work
from hexavoid.estimation.scoring import TrackingScore, score_tracks
from hexavoid.estimation.tracker import (
    CONFIRMED,
    DELETED,
    T_ID,
    T_STATUS,
    TrackerParams,
    new_tracks,
    pack_tracker,
    tracker_filter,
    tracker_step,
)
from hexavoid.guidance.robust_params import RobustParams, robust_estimator
from hexavoid.params import EstimatorParams, LidarParams
from hexavoid.perception.bounding import ENCLOSE_FARTHEST_PAIR, farthest_pair_work
from hexavoid.perception.cluster_spheres import measure_clusters
from hexavoid.perception.clusters import cluster_work, clusters_into
from hexavoid.sensing.lidar import pack_lidar, visible_points_of
from hexavoid.world.obstacles import sphere_surface_points

RADIUS_M, PERIOD_S, TOL_M = 0.5, 0.1, 0.25
SURFACE = sphere_surface_points(RADIUS_M, 0.1)


@pytest.mark.parametrize("shape", [(0, 0), (0, 3), (1, 1), (3, 3), (4, 7), (7, 4), (16, 16),
                                   (5, 16), (16, 2)])  # fmt: skip
def test_assignment_equals_scipy(shape: tuple[int, int]) -> None:
    rng = np.random.default_rng(sum(shape))
    work, out = assignment_work(16, 16), np.empty(16, np.int64)
    for trial in range(30):
        C = rng.uniform(0.0, 10.0, shape)
        if trial % 3 == 0:  # ties and gated pairs, as the tracker builds them
            C = np.where(rng.random(shape) < 0.4, 1e9, np.round(C))
        total = assign_min_cost(C, shape[0], shape[1], out, work)
        rows, cols = linear_sum_assignment(C)
        assert total == pytest.approx(C[rows, cols].sum(), rel=1e-12, abs=1e-9)
        chosen = out[: shape[0]][out[: shape[0]] >= 0]
        assert len(chosen) == min(shape) and len(set(chosen.tolist())) == len(chosen)
        assert total == pytest.approx(sum(C[i, out[i]] for i in range(shape[0]) if out[i] >= 0))


class Flown(NamedTuple):
    ids: np.ndarray  # (frames, obstacles): the confirmed track its cluster fed (-1: none)
    seen: np.ndarray  # (frames, obstacles): any of its points returned
    merged: np.ndarray  # (frames, obstacles): its cluster judged merged
    score: TrackingScore  # the confirmed tracks against the truth (CLEAR-MOT)


def fly(
    centres: np.ndarray, yaw_rad: np.ndarray, lidar: LidarParams | None = None,
    tp: TrackerParams | None = None,
) -> Flown:  # fmt: skip
    """A UAV hovering at the origin (yaw per frame) sees obstacles at ``centres`` (obstacles,
    frames, 3); every track's filter starts at its first centre, so that its estimate is
    where its obstacle is from the start and the score below means what it says."""
    n_obs, n_frames, _ = centres.shape
    lid, x = pack_lidar(lidar or LidarParams()), np.zeros(12)
    cw = cluster_work(n_obs * len(SURFACE))
    fp = farthest_pair_work(n_obs * len(SURFACE))
    filt = tracker_filter(EstimatorParams(init="first_measurement"), PERIOD_S, False)
    tracks, params = new_tracks(8, 16, filt), pack_tracker(tp or TrackerParams())
    meas = np.empty((16, 4))
    ids = np.full((n_frames, n_obs), -1)
    seen, merged = np.zeros((n_frames, n_obs), bool), np.zeros((n_frames, n_obs), bool)
    rows: list[tuple[int, int, np.ndarray, bool]] = []  # frame, id, centre, confirmed
    for f in range(n_frames):
        x[8] = yaw_rad[f]
        clouds = [visible_points_of(SURFACE, centres[i, f], x, lid) for i in range(n_obs)]
        first = np.cumsum([0] + [len(c) for c in clouds])
        n_clusters = clusters_into(np.concatenate(clouds), TOL_M, 3, cw)
        n_meas = measure_clusters(cw, n_clusters, ENCLOSE_FARTHEST_PAIR, fp, meas)
        tracker_step(meas, n_meas, tracks, filt, params)
        for i in range(n_obs):
            if len(clouds[i]) == 0:
                continue
            seen[f, i] = True
            c = cw.labels[first[i]]
            merged[f, i] = tracks.merged[c]
            k = tracks.assoc[c]
            if k >= 0 and tracks.info[k, T_STATUS] == CONFIRMED:
                ids[f, i] = tracks.info[k, T_ID]
        live = [k for k in range(len(tracks.info)) if tracks.info[k, T_STATUS] != DELETED]
        rows += [(f, int(tracks.info[k, T_ID]), tracks.x[k, 0:9:3].copy(),
                  bool(tracks.info[k, T_STATUS] == CONFIRMED)) for k in live]  # fmt: skip
    score = score_tracks(centres.transpose(1, 0, 2), seen, np.full(n_obs, RADIUS_M),
                         np.array([r[0] for r in rows], np.int64),
                         np.array([r[1] for r in rows], np.int64),
                         np.array([r[2] for r in rows]).reshape(-1, 3),
                         np.array([r[3] for r in rows], bool))  # fmt: skip
    return Flown(ids, seen, merged, score)


def straight(start: tuple, velocity: tuple, n_frames: int) -> np.ndarray:
    t = np.arange(n_frames)[:, None] * PERIOD_S
    return np.array(start) + np.array(velocity) * t


def test_two_obstacles_crossing_0_5_m_apart() -> None:
    """Issue 16's goal: both confirmed within 3 frames of first sight, no identity switch.
    They pass each other with their surfaces 0.5 m apart (centres 1.5 m) at t = 2 s, where B
    turns from its approach (first seen at frame 6, coming within the LiDAR's 10 m) to move
    alongside A in the opposite sense."""
    n = 41
    a = straight((5.25, -6.0, 0.0), (0.0, 3.0, 0.0), n)
    b = straight((6.75 + 5.0, 6.0, 0.0), (-2.5, -3.0, 0.0), n)
    b[20:] = straight((6.75, 0.0, 0.0), (0.0, -3.0, 0.0), n - 20)[: n - 20]
    ids, seen, merged, score = fly(np.stack([a, b]), np.zeros(n))
    assert not merged.any()
    for i in range(2):
        first = int(np.argmax(seen[:, i]))
        assert ids[first + 2, i] >= 0  # confirmed within 3 frames of first sight
        assert (ids[first + 2 :, i][seen[first + 2 :, i]] == ids[first + 2, i]).all()
    assert np.argmax(seen[:, 1]) == 6
    assert ids[first + 2, 0] != ids[first + 2, 1]
    # scored against the truth: two tracks, each its obstacle's throughout; each present
    # obstacle unmatched only in its first frame (its track tentative then)
    assert (score.confirmed_tracks, score.false_tracks, score.id_switches) == (2, 0, 0)
    assert score.fragmentations == 0 and score.false_positives == 0
    assert score.misses == 2 and score.mota == pytest.approx(1 - 2 / seen.sum())


def test_merging_and_splitting_clusters() -> None:
    """Surfaces 0.1 m apart (< tol) at the closest: one cluster for a few frames, judged
    merged, both tracks coast through it and take their own obstacle again after it."""
    n = 41
    a = straight((5.45, -3.0, 0.0), (0.0, 1.5, 0.0), n)
    b = straight((6.55, 3.0, 0.0), (0.0, -1.5, 0.0), n)
    ids, seen, merged, score = fly(np.stack([a, b]), np.zeros(n))
    assert merged[:, 0].sum() >= 2 and (merged[:, 0] == merged[:, 1]).all()
    assert (ids[merged] == -1).all()
    before, after = ids[10], ids[~merged.any(axis=1)][-1]
    assert before[0] != before[1] and (before == after).all()
    assert set(np.unique(ids)) == {-1, *before.tolist()}  # no track born of the merge
    # the coasting tracks stay on their obstacles: no switch, no gap, nothing false
    assert (score.confirmed_tracks, score.false_tracks, score.id_switches) == (2, 0, 0)
    assert score.fragmentations == 0 and score.false_positives == 0


@pytest.mark.parametrize(("away", "same_id"), [(4, True), (5, True), (6, False), (10, False)])
def test_leaving_and_reentering_the_field_of_view(away: int, same_id: bool) -> None:
    """The UAV turns away (60 degrees of FoV) for ``away`` frames: a confirmed track coasts
    (eq 22) up to coast_frames = 5 frames unseen and takes the obstacle back; unseen for a
    sixth frame it is deleted, and the obstacle's next track gets a new id, confirmed within
    3 frames of re-entry. The lone track is the paper's (``keep_last``, never deleted), so
    the life cycle is tested with ``keep_last`` off."""
    n = 32
    a = straight((6.0, -3.0, 0.0), (0.0, 2.0, 0.0), n)
    yaw = np.zeros(n)
    yaw[15 : 15 + away] = np.pi / 2
    ids, seen, _, score = fly(a[None], yaw, LidarParams(hfov_deg=60.0),
                              TrackerParams(keep_last=False))  # fmt: skip
    assert not seen[15 : 15 + away, 0].any() and seen[15 + away :, 0].all()
    before, back = ids[14, 0], ids[15 + away + 2 :, 0]
    assert before >= 0 and (back == back[0]).all() and back[0] >= 0
    assert (back[0] == before) == same_id
    if same_id:
        assert ids[15 + away, 0] == before  # at once
    else:
        assert back[0] == before + 1
    # scored: unseen frames are no one's; a new id after deletion is a switch, and the
    # re-entry frame before the new track is confirmed a gap
    assert score.confirmed_tracks == (1 if same_id else 2) and score.false_tracks == 0
    assert score.id_switches == (0 if same_id else 1)
    assert score.fragmentations == (0 if same_id else 1)


def test_deleted_slots_are_reused_and_ids_increase() -> None:
    tracks = new_tracks(2, 4)
    filt, params = tracker_filter(EstimatorParams(), PERIOD_S, False), pack_tracker(TrackerParams())
    meas = np.array([[0.0, 0.0, 0.0, 0.5], [0.0, 9.0, 0.0, 0.5], [0.0, -9.0, 0.0, 0.5]])
    tracker_step(meas, 3, tracks, filt, params)  # two slots: the third cluster starts none
    assert tracks.info[:, T_ID].tolist() == [0, 1] and tracks.assoc[:3].tolist() == [0, 1, -1]
    for _ in range(2):  # tentative, unseen twice: 1 + 1 < 2 of 3 -> deleted
        tracker_step(meas, 0, tracks, filt, params)
    assert (tracks.info[:, T_STATUS] == DELETED).all()
    tracker_step(meas[2:], 1, tracks, filt, params)
    assert tracks.info[0, T_ID] == 2 and tracks.assoc[0] == 0


@pytest.mark.parametrize(
    ("unseen", "offset_m", "taken"),
    [(3, 4.2, True), (3, 4.8, False), (30, 6.2, True), (30, 6.8, False)],
)
def test_a_lone_track_started_at_its_first_centre_gates(unseen: int, offset_m: float,
                                                        taken: bool) -> None:  # fmt: skip
    """robust's filter (started at its first centre) gates even alone: after ``unseen`` frames
    its gate is gate_m (1 + min(unseen, coast_frames)) + r = 1 (1 + 3) + 0.5 = 4.5 m, or at
    most 1 (1 + 5) + 0.5 = 6.5 m however long it coasts; a cluster farther from its
    prediction starts a track of its own (the lone track is kept: never deleted)."""
    filt = tracker_filter(robust_estimator(RobustParams()), PERIOD_S, False)
    tracks, params = new_tracks(8, 16, filt), pack_tracker(TrackerParams())
    still = np.array([[10.0, 0.0, 0.0, 0.5]])
    for _ in range(3):  # an obstacle at rest: confirmed, its velocity estimate ~0
        tracker_step(still, 1, tracks, filt, params)
    for _ in range(unseen):
        tracker_step(still, 0, tracks, filt, params)
    assert tracks.info[0, T_STATUS] == CONFIRMED
    tracker_step(still + [offset_m, 0.0, 0.0, 0.0], 1, tracks, filt, params)
    assert (tracks.assoc[0] == 0) == taken
    assert (tracks.info[1, T_STATUS] == DELETED) == taken  # else a new, tentative track
