"""Scoring a run's tracks against the ground truth, after the run (CLEAR-MOT and Frag).

Nothing here feeds back into the run: :func:`score_tracks` takes the truth and the tracker's
rows once the run is over. Its inputs, for F frames and M obstacles:

- ``truth_pos_m`` (F, M, 3): each obstacle's true centre at each frame's time [m, NED];
  ``present`` (F, M): the obstacle is a ground-truth object that frame (at least one LiDAR
  return); ``radius_m`` (M,): its radius [m].
- The tracks in long format, one row per live track per frame: ``track_frame`` (K,) the frame
  index, ``track_id`` (K,) the track's id (>= 0, one row per id a frame), ``track_pos_m`` (K, 3)
  its estimated centre [m, NED], ``track_confirmed`` (K,). Only confirmed rows are
  **hypotheses**; tentative rows are ignored.

**Matching rule.** Hypothesis h may match obstacle m when ``|pos_h - truth_m| <= radius_m[m] +
match_m`` (a partly seen sphere's measured centre can be about a radius off). Each frame, in
this order (Bernardin & Stiefelhagen 2008, with absent obstacles as "don't care"):

1. **keep**: a present obstacle keeps the hypothesis it corresponded to after the last frame
   when that hypothesis is still confirmed and may still match it;
2. **assign** the other present obstacles and hypotheses by the minimum-cost assignment
   (:func:`~hexavoid.estimation.assignment.assign_min_cost`): the most pairs that may match,
   then the least total distance among them;
3. **don't care**: an absent obstacle keeps its correspondence when its hypothesis is left
   over and may still match it (a track coasting through an occlusion); any other left-over
   hypothesis that may match some absent obstacle is also don't care. A don't-care hypothesis
   is neither a match nor a false positive;
4. every other left-over hypothesis is a **false positive** (FP), every unmatched present
   obstacle a **miss** (FN).

A present obstacle matched to an id other than the last one it was matched to (in any earlier
frame) is an **id switch** (IDSW); because step 3 keeps a coasting track's correspondence, a
track that takes its obstacle back after an occlusion is kept by step 1, not switched, while
one re-tracked under a new id (its track deleted meanwhile) is a switch. An obstacle
unmatched while present that is matched again, having been matched before, is a
**fragmentation** (Li, Huang & Nevatia 2009); frames where it is absent are skipped, so an
occlusion alone is none. ``MOTA = 1 - (FN + FP + IDSW) / GT`` with GT the present
(frame, obstacle) pairs, NaN when GT = 0; ``position_rmse_m`` is the RMS of the matches'
centre errors, NaN without a match. A **false track** is a confirmed id none of whose
confirmed rows was matched or don't care.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from hexavoid.estimation.assignment import assign_min_cost, assignment_work
from hexavoid.jit import njit

__all__ = ["TrackingScore", "score_tracks"]

NO_ID = -1  # an obstacle with no correspondence (track ids are >= 0)


@dataclass(frozen=True)
class TrackingScore:
    """A run's tracks scored against the truth (module doc); counts over all frames."""

    ground_truth: int  # GT: present (frame, obstacle) pairs
    hypotheses: int  # confirmed rows: matches + false_positives + dont_care
    matches: int  # present obstacles matched (GT = matches + misses)
    misses: int  # FN: present obstacles unmatched
    false_positives: int  # FP: hypotheses matched to nothing, not even as don't care
    dont_care: int  # hypotheses left to absent obstacles
    id_switches: int  # IDSW
    fragmentations: int  # Frag
    confirmed_tracks: int  # distinct ids confirmed at least once
    false_tracks: int  # confirmed ids never matched nor don't care
    position_rmse_m: float  # [m] RMS of the matches' centre errors; NaN without a match
    mota: float  # 1 - (FN + FP + IDSW) / GT; NaN when GT == 0

    def as_dict(self) -> dict[str, int | float]:
        """The fields by name, as Python ints and floats; NaN stays NaN (the run's strict
        JSON writer, ``sim.output.write_json``, makes it None and lists it)."""
        return asdict(self)


def _checked(truth_pos_m: np.ndarray, present: np.ndarray, radius_m: np.ndarray,
             track_frame: np.ndarray, track_id: np.ndarray, track_pos_m: np.ndarray,
             track_confirmed: np.ndarray, match_m: float) -> tuple[np.ndarray, ...]:  # fmt: skip
    """The inputs as arrays, or ValueError naming the first that breaks the module doc's form."""
    truth, seen, radius = np.asarray(truth_pos_m), np.asarray(present), np.asarray(radius_m)
    frame, ids = np.asarray(track_frame), np.asarray(track_id)
    pos, confirmed = np.asarray(track_pos_m), np.asarray(track_confirmed)
    if truth.ndim != 3 or truth.shape[2] != 3:
        raise ValueError(f"truth_pos_m: shape (F, M, 3) expected, got {truth.shape}")
    if frame.ndim != 1:
        raise ValueError(f"track_frame: shape (K,) expected, got {frame.shape}")
    (F, M, _), K = truth.shape, len(frame)
    for name, a, shape in [("present", seen, (F, M)), ("radius_m", radius, (M,)),
                           ("track_id", ids, (K,)), ("track_pos_m", pos, (K, 3)),
                           ("track_confirmed", confirmed, (K,))]:  # fmt: skip
        if a.shape != shape:
            raise ValueError(f"{name}: shape {shape} expected (F={F}, M={M}, K={K}), "
                             f"got {a.shape}")  # fmt: skip
    for name, a, kind in [("present", seen, "b"), ("track_confirmed", confirmed, "b"),
                          ("track_frame", frame, "iu"), ("track_id", ids, "iu")]:  # fmt: skip
        if a.dtype.kind not in kind:
            raise ValueError(f"{name}: {'bool' if kind == 'b' else 'integer'} dtype expected, "
                             f"got {a.dtype}")  # fmt: skip
    for name, a in [("truth_pos_m", truth), ("radius_m", radius), ("track_pos_m", pos)]:
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name}: not finite")
    if not (math.isfinite(match_m) and match_m >= 0.0) or np.any(radius < 0.0):
        raise ValueError(f"radius_m and match_m must be >= 0, got match_m={match_m}")
    if np.any((frame < 0) | (frame >= F)) or np.any(ids < 0):
        raise ValueError(f"track_frame must lie in [0, {F}) and track_id be >= 0")
    order = np.lexsort((ids, frame))  # by frame, then id: a repeated pair lies side by side
    if np.any((np.diff(frame[order]) == 0) & (np.diff(ids[order]) == 0)):
        raise ValueError("track_id: an id has two rows in one frame")
    return truth.astype(float), seen, radius.astype(float), frame, ids, pos.astype(float), \
        confirmed  # fmt: skip


def score_tracks(truth_pos_m: np.ndarray, present: np.ndarray, radius_m: np.ndarray,
                 track_frame: np.ndarray, track_id: np.ndarray, track_pos_m: np.ndarray,
                 track_confirmed: np.ndarray, match_m: float = 1.0) -> TrackingScore:  # fmt: skip
    """The tracks' CLEAR-MOT score against the truth by the module doc's rules."""
    truth, seen, radius, frame, ids, pos, confirmed = _checked(
        truth_pos_m, present, radius_m, track_frame, track_id, track_pos_m, track_confirmed,
        match_m)  # fmt: skip
    F, M = seen.shape
    rows = np.flatnonzero(confirmed)  # the hypotheses, then sorted by frame (stable)
    rows = rows[np.argsort(frame[rows], kind="stable")]
    confirmed_ids = np.unique(ids[rows])
    track = np.searchsorted(confirmed_ids, ids[rows])  # dense: each row's id is confirmed_ids[i]
    bounds = np.searchsorted(frame[rows], np.arange(F + 1))  # frame f's: bounds[f]:bounds[f+1]
    per_frame = int((bounds[1:] - bounds[:-1]).max(initial=0))  # the most hypotheses a frame
    n_match, n_fp, n_dont_care, n_switch, n_frag, n_good, sq_error_m2 = _score_frames(
        np.ascontiguousarray(truth), np.ascontiguousarray(seen), radius + match_m, bounds,
        track.astype(np.int64, copy=False), pos[rows], len(confirmed_ids),
        assignment_work(M, per_frame))  # fmt: skip
    n_gt = int(np.count_nonzero(seen))
    return TrackingScore(
        ground_truth=n_gt, hypotheses=len(rows), matches=n_match, misses=n_gt - n_match,
        false_positives=n_fp, dont_care=n_dont_care, id_switches=n_switch,
        fragmentations=n_frag, confirmed_tracks=len(confirmed_ids),
        false_tracks=len(confirmed_ids) - n_good,
        position_rmse_m=math.sqrt(sq_error_m2 / n_match) if n_match else math.nan,
        mota=1.0 - (n_gt - n_match + n_fp + n_switch) / n_gt if n_gt else math.nan,
    )  # fmt: skip


@njit
def _score_frames(truth: np.ndarray, seen: np.ndarray, threshold_m: np.ndarray,
                  bounds: np.ndarray, track: np.ndarray, pos: np.ndarray, n_tracks: int,
                  work: tuple) -> tuple[int, int, int, int, int, int, float]:  # fmt: skip
    """The module doc's rules frame by frame, for hypotheses sorted by frame (frame f's are
    rows ``bounds[f]:bounds[f + 1]``) with dense track indices ``track`` in [0, n_tracks):
    matches, FP, don't care, IDSW, Frag, tracks matched or don't care, the squared errors'
    sum [m^2]."""
    F, M = seen.shape
    H = work[2].shape[0]  # at least the most hypotheses in one frame
    dist = np.zeros((M, H))  # [m] obstacle to hypothesis (column) this frame
    may = np.zeros((M, H), np.bool_)  # within the obstacle's threshold
    cost = np.zeros((M, H))  # step 2's problem: free obstacles by free columns
    col_of = np.full(n_tracks, -1)  # each track's column this frame, -1 without a row
    corr = np.full(M, NO_ID)  # the track each obstacle corresponds to after the last frame
    last = np.full(M, NO_ID)  # the track each obstacle was last matched to
    interrupted = np.zeros(M, np.bool_)  # matched before, unmatched since while present
    good = np.zeros(n_tracks, np.bool_)  # tracks matched or don't care in some frame
    obj_col = np.full(M, -1)  # the column each obstacle took this frame
    taken = np.zeros(H, np.bool_)  # the column is matched to a present obstacle
    free_obj = np.zeros(M, np.int64)  # step 2's rows: the present obstacles not kept
    free_col = np.zeros(H, np.int64)  # and its columns: the hypotheses not taken
    row_col = np.zeros(M, np.int64)  # step 2's answer: each row's column, or -1
    n_match = n_fp = n_dont_care = n_switch = n_frag = 0
    sq_error_m2 = 0.0
    for f in range(F):
        a, n = bounds[f], bounds[f + 1] - bounds[f]
        for j in range(n):
            col_of[track[a + j]] = j
            taken[j] = False
            for m in range(M):
                sq_m2 = 0.0
                for k in range(3):
                    sq_m2 += (truth[f, m, k] - pos[a + j, k]) ** 2
                dist[m, j] = math.sqrt(sq_m2)
                may[m, j] = dist[m, j] <= threshold_m[m]
        for m in range(M):  # 1. keep
            j = col_of[corr[m]] if corr[m] != NO_ID else -1
            obj_col[m] = j if seen[f, m] and j >= 0 and may[m, j] else -1
            if obj_col[m] >= 0:
                taken[j] = True
        n_obj = n_col = 0  # 2. assign: the most pairs that may match, then the least total
        for m in range(M):
            if seen[f, m] and obj_col[m] < 0:
                free_obj[n_obj], n_obj = m, n_obj + 1
        for j in range(n):
            if not taken[j]:
                free_col[n_col], n_col = j, n_col + 1
        longest_m = 0.0
        for r in range(n_obj):
            for c in range(n_col):
                if may[free_obj[r], free_col[c]]:
                    longest_m = max(longest_m, dist[free_obj[r], free_col[c]])
        big = 1.0 + min(n_obj, n_col) * longest_m  # a pair that may not match: more than
        for r in range(n_obj):  # any sum of those that may
            for c in range(n_col):
                m, j = free_obj[r], free_col[c]
                cost[r, c] = dist[m, j] if may[m, j] else big
        assign_min_cost(cost, n_obj, n_col, row_col, work)
        for r in range(n_obj):
            m, j = free_obj[r], free_col[row_col[r]] if row_col[r] >= 0 else -1
            if j >= 0 and may[m, j]:
                obj_col[m], taken[j] = j, True
        for m in range(M):  # 3. don't care, coasting kept
            j = col_of[corr[m]] if corr[m] != NO_ID else -1
            if not seen[f, m] and j >= 0 and not taken[j] and may[m, j]:
                obj_col[m] = j
        for j in range(n):  # 3. don't care, any other; 4. FP
            dont_care = False
            for m in range(M):
                dont_care |= not seen[f, m] and may[m, j]
            if taken[j] or dont_care:
                good[track[a + j]] = True
            n_dont_care += not taken[j] and dont_care
            n_fp += not taken[j] and not dont_care
        for m in range(M):  # correspondences; IDSW, Frag, RMSE of the matches
            j = obj_col[m]
            h = track[a + j] if j >= 0 else NO_ID
            if not seen[f, m]:
                corr[m] = h
            elif j < 0:
                corr[m] = NO_ID
                interrupted[m] |= last[m] != NO_ID
            else:
                n_match += 1
                sq_error_m2 += dist[m, j] ** 2
                n_switch += last[m] != NO_ID and last[m] != h
                n_frag += interrupted[m]
                corr[m] = last[m] = h
                interrupted[m] = False
        for j in range(n):
            col_of[track[a + j]] = -1
    return n_match, n_fp, n_dont_care, n_switch, n_frag, int(np.count_nonzero(good)), sq_error_m2
