"""A fixed-capacity multi-target tracker: one 9-state filter of eqs 19-22 per track (issue 16).

Each frame, :func:`tracker_step` takes the measured spheres of the frame's clusters (rows
``[cx, cy, cz, r]`` [m, NED]) and, in place:

1. predicts every live track's centre (``kf_predict`` on a copy of its filter) once the
   track is ready (``track_ready``: its filter's transient, ``delay_steps`` frames, is over);
   before that its reference is the centre last measured for it (Table 1's filter starts at
   ``x0`` = 0, far from the obstacle, and needs those frames to converge);
2. **gates**: cluster j gates to track k when ``|c_j - reference_k| <= gate_m (1 + u_k) +
   r_k``, with ``u_k`` the frames it has gone unseen in a row, at most ``coast_frames``
   (each adds ``gate_m`` of unmodelled motion) and ``r_k`` the track's running maximum
   radius (a partly seen sphere's measured centre lies up to about its radius from the true
   one); Euclidean, since Table 1's R (1e-8 m^2) would make a Mahalanobis gate far narrower
   than a cap's bias;
3. **merges**: a cluster to which two or more live tracks gate, each with ``r_j >
   merge_ratio * r_k``, is two obstacles seen as one: it feeds no track (each of them
   coasts) and starts none;
4. **assigns** (global nearest neighbour): the other clusters by the least total distance
   (:func:`~hexavoid.estimation.assignment.assign_min_cost`), a pair outside the gate costing
   :data:`OUT_OF_GATE` (more than any sum of gated distances: the most gated pairs win, then
   the least distance), such pairs then dropped;
5. **updates**: an assigned track by its cluster's centre, any other by the virtual
   measurement of eq 22 (coasting), both through
   :func:`~hexavoid.estimation.track.track_step` (which keeps the running max radius);
6. **confirms and deletes**: a tentative track is confirmed once seen in ``confirm_m`` of
   its first ``confirm_n`` frames, and deleted as soon as it no longer can; a confirmed track
   is deleted when unseen for more than ``coast_frames`` frames in a row;
7. **births**: a cluster neither assigned nor merged that gates to no live track starts a
   tentative track in the first free slot, with the next id (ids are unique and increase; a
   full tracker starts none): its filter at ``x0``, ``P0``, started by ``track_step`` as the
   single track of the paper is (``init_at_first``, ``update_at_first`` of the estimator). A
   cluster of a split, or a second cluster of one obstacle, that gates to a track starts none.

**The lone track** (``keep_last``, on by default): while one track is live and the frame has
one cluster, that cluster feeds it whether or not it gates, and the only live track is never
deleted (it coasts on eq 22 as long as it stays alone). With one obstacle the tracker is then
exactly the paper's single track (Section 4: started at the first detection, fed every
return, never ended), which the one-obstacle goldens hold bit for bit. That is the rule of
Table 1's filter, started at its prior (x0 = 0, P0 = 0), whose prediction cannot gate. A
filter started at its first measurement (``init_at_first``: ``robust``'s) predicts well enough
to gate, so its lone track must gate like any other: else, among several obstacles, a lone
track took the next obstacle's first cluster and its estimate read the jump as speed.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from pydantic import Field, model_validator

from hexavoid.estimation.assignment import assign_min_cost, assignment_work
from hexavoid.estimation.kalman import kf_predict, transition_matrix
from hexavoid.estimation.track import M_RADIUS, track_ready, track_step
from hexavoid.jit import copy_into, njit
from hexavoid.params import EstimatorParams
from hexavoid.validation import Model, PositiveFloat

__all__ = ["TrackerParams", "pack_tracker", "Tracks", "new_tracks", "TrackFilter",
           "tracker_filter", "MAX_TRACKS",
           "tracker_step", "live_tracks", "DELETED", "TENTATIVE", "CONFIRMED", "OUT_OF_GATE",
           "T_ID", "T_STATUS", "T_HITS", "T_AGE", "T_MISSES"]  # fmt: skip

DELETED, TENTATIVE, CONFIRMED = 0, 1, 2  # a track's status; a DELETED slot is free
T_ID, T_STATUS, T_HITS, T_AGE, T_MISSES = 0, 1, 2, 3, 4  # columns of Tracks.info
TP_GATE, TP_M, TP_N, TP_COAST, TP_MERGE, TP_KEEP_LAST = 0, 1, 2, 3, 4, 5  # pack_tracker's
MAX_TRACKS = 64  # the most track slots (and clusters a frame) a scenario may ask for
OUT_OF_GATE = 1e9  # [m] the cost of a pair outside the gate
_NOT_STARTED = np.array([0.0, -1.0, 0.0])  # track.py's meta of a track not started


class TrackerParams(Model):
    """The tracker's settings (module doc), a scenario's ``[tracker]`` table."""

    gate_m: PositiveFloat = 1.0  # [m] added to a track's radius: 10 m/s unmodelled a frame
    confirm_m: int = Field(default=2, ge=1)  # seen in this many ...
    confirm_n: int = Field(default=3, ge=1)  # ... of a track's first frames: confirmed
    coast_frames: int = Field(default=5, ge=0)  # [frames] a confirmed track coasts unseen
    merge_ratio: float = Field(default=1.2, ge=1.0)  # a merged cluster's radius / a track's
    capacity: int = Field(default=8, ge=1, le=MAX_TRACKS)  # track slots
    keep_last: bool = True  # the lone track is the paper's single track (module doc)

    @model_validator(mode="after")
    def _m_of_n(self) -> TrackerParams:
        if self.confirm_m > self.confirm_n:
            raise ValueError(f"confirm_m ({self.confirm_m}) must be <= confirm_n "
                             f"({self.confirm_n})")  # fmt: skip
        return self


def pack_tracker(tp: TrackerParams) -> np.ndarray:
    """Flat float array in the ``TP_*`` order."""
    return np.array([tp.gate_m, tp.confirm_m, tp.confirm_n, tp.coast_frames, tp.merge_ratio,
                     1.0 if tp.keep_last else 0.0], dtype=float)  # fmt: skip


class Tracks(NamedTuple):
    """The tracker's state for up to K tracks and C clusters a frame, updated in place."""

    x: np.ndarray  # (K, 9) estimates, eq 19's order [m, m/s, m/s^2, NED]
    P: np.ndarray  # (K, 9, 9) their covariances
    meta: np.ndarray  # (K, 3) track.py's meta: [started, frames since birth, max radius m]
    info: np.ndarray  # (K, 5) int64: id, status, hits, age [frames], frames unseen in a row
    next_id: np.ndarray  # (1,) int64: the id the next track gets
    predicted: np.ndarray  # (K, 3) this frame's gate references [m, NED] (module doc, 1)
    last: np.ndarray  # (K, 3) the centre last measured for each track [m, NED]
    assoc: np.ndarray  # output (C,) int64: the slot a cluster fed or started, else -1
    merged: np.ndarray  # output (C,) bool: the cluster was judged two obstacles as one
    fed: np.ndarray  # output (K,) int64: the cluster that fed a live slot this frame, else -1
    # scratch: the costs (K, C); the rows' slots (K,); each row's column (K,); the columns'
    # clusters, then those born (C,); the assignment's work; a filter's copy, x (9,), P (9, 9)
    work: tuple


def new_tracks(capacity: int, max_clusters: int, filt: TrackFilter | None = None) -> Tracks:
    """An empty tracker for ``capacity`` tracks and up to ``max_clusters`` clusters a frame;
    with ``filt`` (:func:`tracker_filter`) every slot holds its prior ``x0``, ``P0`` and a
    not-started ``meta`` (as the paper's single track before its first detection)."""
    K, C = capacity, max_clusters
    info = np.zeros((K, 5), np.int64)
    i64 = np.int64
    work = (np.empty((K, C)), np.empty(K, i64), np.empty(K, i64), np.empty(C, i64),
            assignment_work(K, C), np.empty(9), np.empty((9, 9)))  # fmt: skip
    x, P, meta = np.zeros((K, 9)), np.zeros((K, 9, 9)), np.zeros((K, 3))
    if filt is not None:
        x[:], P[:], meta[:] = filt.x0, filt.P0, _NOT_STARTED
    return Tracks(x, P, meta, info, np.zeros(1, np.int64), np.zeros((K, 3)), np.zeros((K, 3)),
                  np.full(C, -1, np.int64), np.zeros(C, np.bool_), np.full(K, -1, np.int64),
                  work)  # fmt: skip


class TrackFilter(NamedTuple):
    """Every track's filter and life cycle, from the algorithm's estimator (:class:`Track`'s)."""

    F: np.ndarray  # (9, 9) eq 20's transition
    Q: np.ndarray  # (9, 9)
    R: np.ndarray  # (3, 3)
    x0: np.ndarray  # (9,) the prior
    P0: np.ndarray  # (9, 9)
    period_s: float  # [s] the LiDAR's period
    coast_by_prediction: bool  # an unseen frame only predicts (``unseen = "predict"``)
    init_at_first: bool  # the first centre is the position (``init = "first_measurement"``)
    update_at_first: bool  # the first frame also updates (``update_on_first_detection``)
    delay_steps: int  # [frames] after the start, the track is ready for guidance


def tracker_filter(ep: EstimatorParams, period_s: float, exact_transition: bool) -> TrackFilter:
    """Every track's filter, as :class:`Track`'s: ``ep``'s matrices, start and delay (an
    unseen frame as ``ep.unseen`` says)."""
    return TrackFilter(transition_matrix(period_s, exact_transition), np.diag(ep.q_diag),
                       np.diag(ep.r_diag_m2), np.array(ep.x0, dtype=float),
                       np.diag(ep.p0_diag).astype(float), float(period_s),
                       ep.unseen == "predict", ep.init == "first_measurement",
                       ep.update_on_first_detection, int(ep.delay_steps))  # fmt: skip


@njit
def _distance(a: np.ndarray, k: int, meas: np.ndarray, j: int) -> float:
    dx, dy, dz = a[k, 0] - meas[j, 0], a[k, 1] - meas[j, 1], a[k, 2] - meas[j, 2]
    return float(np.sqrt(dx * dx + dy * dy + dz * dz))


@njit
def _gates(t: Tracks, k: int, meas: np.ndarray, j: int, gate_m: float, coast: int) -> bool:
    """Cluster j lies within track k's gate: ``gate_m`` of unmodelled motion for each frame
    since it was last seen (at most ``coast`` + 1 of them), beyond its running max radius
    (module doc, 2)."""
    reach = gate_m * (1 + min(t.info[k, T_MISSES], coast)) + t.meta[k, M_RADIUS]
    return _distance(t.predicted, k, meas, j) <= reach


@njit
def _predict(t: Tracks, F: np.ndarray, Q: np.ndarray, delay: int) -> None:
    xs, Ps = t.work[5], t.work[6]
    for k in range(t.info.shape[0]):
        if t.info[k, T_STATUS] == DELETED:
            continue
        if not track_ready(t.meta[k], delay):  # the filter's transient: the last centre
            copy_into(t.predicted[k], t.last[k])
            continue
        copy_into(xs, t.x[k])
        for i in range(9):
            copy_into(Ps[i], t.P[k, i])
        kf_predict(xs, Ps, F, Q)
        t.predicted[k, 0], t.predicted[k, 1], t.predicted[k, 2] = xs[0], xs[3], xs[6]


@njit
def _mark_merged(t: Tracks, meas: np.ndarray, n_meas: int, gate_m: float, ratio: float,
                 coast: int) -> None:  # fmt: skip
    for j in range(n_meas):
        count = 0
        for k in range(t.info.shape[0]):
            if (t.info[k, T_STATUS] != DELETED and _gates(t, k, meas, j, gate_m, coast)
                    and meas[j, 3] > ratio * t.meta[k, M_RADIUS]):  # fmt: skip
                count += 1
        t.merged[j] = count >= 2


@njit
def _assign(t: Tracks, meas: np.ndarray, n_meas: int, gate_m: float, coast: int,
            keep_last: bool, init_first: bool) -> None:  # fmt: skip
    """Global nearest neighbour of the live tracks and the clusters not merged: ``assoc``;
    with ``keep_last``, a lone track of a filter started at its prior takes a lone cluster,
    gated or not (module doc)."""
    cost, rows, row_col, cols, aw = t.work[0], t.work[1], t.work[2], t.work[3], t.work[4]
    nr = nc = 0
    for k in range(t.info.shape[0]):
        if t.info[k, T_STATUS] != DELETED:
            rows[nr] = k
            nr += 1
    for j in range(n_meas):
        t.assoc[j] = -1
        if not t.merged[j]:
            cols[nc] = j
            nc += 1
    if keep_last and not init_first and nr == 1 and nc == 1 and n_meas == 1:
        t.assoc[cols[0]] = rows[0]
        return
    for r in range(nr):
        for c in range(nc):
            k, j = rows[r], cols[c]
            gated = _gates(t, k, meas, j, gate_m, coast)
            cost[r, c] = _distance(t.predicted, k, meas, j) if gated else OUT_OF_GATE
    assign_min_cost(cost, nr, nc, row_col, aw)
    for r in range(nr):
        c = row_col[r]
        if c >= 0 and cost[r, c] < OUT_OF_GATE:
            t.assoc[cols[c]] = rows[r]


@njit
def _judge(t: Tracks, k: int, m: int, n: int, coast: int, lone: bool) -> None:
    """Confirm or delete track ``k`` after its frame (module doc, 6); a ``lone`` track (the
    only live one, with ``keep_last``) is never deleted."""
    info = t.info[k]
    if info[T_STATUS] == TENTATIVE:
        if info[T_HITS] >= m:
            info[T_STATUS] = CONFIRMED
        elif info[T_HITS] + (n - 1 - info[T_AGE]) < m and not lone:
            info[T_STATUS] = DELETED
    elif info[T_MISSES] > coast and not lone:
        info[T_STATUS] = DELETED


@njit
def live_tracks(t: Tracks) -> int:
    """The number of live (not deleted) slots."""
    n = 0
    for k in range(t.info.shape[0]):
        if t.info[k, T_STATUS] != DELETED:
            n += 1
    return n


@njit
def tracker_step(meas: np.ndarray, n_meas: int, t: Tracks, filt: TrackFilter,
                 params: np.ndarray) -> None:  # fmt: skip
    """Advance the tracker ``t`` (:func:`new_tracks`) one frame with the clusters' spheres
    ``meas[:n_meas]`` (rows [cx, cy, cz, r] [m, NED]; n_meas up to its cluster capacity),
    ``filt`` of :func:`tracker_filter` and ``params`` of :func:`pack_tracker`; writes
    ``t.assoc`` and ``t.merged`` for the clusters (module doc)."""
    F, Q, R, x0, P0, period_s, predict, init_first, update_first, delay = filt
    gate_m, ratio = params[TP_GATE], params[TP_MERGE]
    m, n, coast = int(params[TP_M]), int(params[TP_N]), int(params[TP_COAST])
    keep_last = params[TP_KEEP_LAST] > 0.0
    if n_meas == 0 and live_tracks(t) == 0:
        return  # nothing seen, nothing tracked: nothing changes
    _predict(t, F, Q, delay)
    _mark_merged(t, meas, n_meas, gate_m, ratio, coast)
    _assign(t, meas, n_meas, gate_m, coast, keep_last, init_first)
    n_live = live_tracks(t)
    lone = keep_last and n_live == 1
    born = t.work[3]  # the clusters that start a track, judged before any update
    n_born = 0
    for j in range(n_meas):
        if t.assoc[j] < 0 and not t.merged[j]:
            alone = True
            for k in range(t.info.shape[0]):
                if t.info[k, T_STATUS] != DELETED and _gates(t, k, meas, j, gate_m, coast):
                    alone = False
            if alone:
                born[n_born] = j
                n_born += 1
    fed = t.fed
    for k in range(t.info.shape[0]):
        fed[k] = -1
    for j in range(n_meas):
        if t.assoc[j] >= 0:
            fed[t.assoc[j]] = j
    for k in range(t.info.shape[0]):
        info = t.info[k]
        if info[T_STATUS] == DELETED:
            continue
        j = fed[k]
        track_step(t.x[k], t.P[k], t.meta[k], meas[max(j, 0), :3], j >= 0,
                   meas[max(j, 0), 3], F, Q, R, period_s, init_first, update_first,
                   predict)  # fmt: skip
        if j >= 0:
            t.last[k, 0], t.last[k, 1], t.last[k, 2] = meas[j, 0], meas[j, 1], meas[j, 2]
        info[T_AGE] += 1
        info[T_HITS] += 1 if j >= 0 and info[T_AGE] < n else 0
        info[T_MISSES] = 0 if j >= 0 else info[T_MISSES] + 1
        _judge(t, k, m, n, coast, lone)
    k = 0
    for b in range(n_born):
        while k < t.info.shape[0] and t.info[k, T_STATUS] != DELETED:
            k += 1
        if k == t.info.shape[0]:
            break
        j = born[b]
        copy_into(t.x[k], x0)
        for i in range(9):
            copy_into(t.P[k, i], P0[i])
        copy_into(t.meta[k], _NOT_STARTED)
        # the update's argument types (no literal True): track_step compiles once
        track_step(t.x[k], t.P[k], t.meta[k], meas[max(j, 0), :3], j >= 0,
                   meas[max(j, 0), 3], F, Q, R, period_s, init_first, update_first,
                   predict)  # fmt: skip
        t.last[k, 0], t.last[k, 1], t.last[k, 2] = meas[j, 0], meas[j, 1], meas[j, 2]
        t.info[k, T_ID], t.info[k, T_STATUS] = t.next_id[0], TENTATIVE
        t.info[k, T_HITS], t.info[k, T_AGE], t.info[k, T_MISSES] = 1, 0, 0
        t.next_id[0] += 1
        t.assoc[j], t.fed[k] = k, j
        _judge(t, k, m, n, coast, False)
