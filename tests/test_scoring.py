"""The CLEAR-MOT score of tracks against the truth (estimation/scoring.py): hand-built scenes
whose answers are derived in the comments, and small random scenes, unambiguous by
construction, against a reimplementation that scans each obstacle's sequence of frames."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexavoid.estimation.scoring import TrackingScore, score_tracks
from hexavoid.sim.output import write_json

Row = tuple[int, int, tuple[float, float, float], bool]  # frame, id, centre [m], confirmed


def score(truth_pos_m: np.ndarray, present: np.ndarray, radius_m: np.ndarray,
          rows: list[Row], match_m: float = 1.0) -> TrackingScore:  # fmt: skip
    """:func:`score_tracks` of the tracks given as rows."""
    frame = np.array([r[0] for r in rows], dtype=np.int64)
    ids = np.array([r[1] for r in rows], dtype=np.int64)
    pos = np.array([r[2] for r in rows], dtype=float).reshape(-1, 3)
    confirmed = np.array([r[3] for r in rows], dtype=bool)
    return score_tracks(truth_pos_m, present, radius_m, frame, ids, pos, confirmed, match_m)


def static(centres_m: list[tuple[float, float, float]], n_frames: int) -> np.ndarray:
    """(F, M, 3): obstacles standing at ``centres_m`` for ``n_frames`` frames."""
    return np.repeat(np.array(centres_m, dtype=float).reshape(1, -1, 3), n_frames, axis=0)


def on(truth: np.ndarray, f: int, m: int,
       offset_m: tuple[float, float, float] = (0, 0, 0)) -> tuple[float, float, float]:  # fmt: skip
    """Obstacle m's true centre in frame f, plus ``offset_m``."""
    x, y, z = truth[f, m] + np.array(offset_m)
    return float(x), float(y), float(z)


# Two obstacles, radius 0.5 m: with match_m 1.0 a hypothesis may match within 1.5 m.
R2 = np.array([0.5, 0.5])


def test_perfect_tracking() -> None:
    # Obstacle 0 moves 1 m a frame along x, obstacle 1 stands 10 m away; both seen in all 4
    # frames. Track 0 sits (0.3, 0.4, 0) off obstacle 0 (0.5 m), track 1 (0, 0.6, 0.8) off
    # obstacle 1 (1.0 m). All 8 truths matched, nothing else: MOTA = 1 - 0 / 8 = 1;
    # RMSE = sqrt((4 * 0.5^2 + 4 * 1.0^2) / 8) = sqrt(5 / 8).
    truth = static([(0, 0, 0), (0, 10, 0)], 4)
    truth[:, 0, 0] = np.arange(4.0)
    rows = [(f, 0, on(truth, f, 0, (0.3, 0.4, 0)), True) for f in range(4)]
    rows += [(f, 1, on(truth, f, 1, (0, 0.6, 0.8)), True) for f in range(4)]
    s = score(truth, np.ones((4, 2), bool), R2, rows)
    assert (s.ground_truth, s.hypotheses, s.matches, s.misses) == (8, 8, 8, 0)
    assert (s.false_positives, s.dont_care, s.id_switches, s.fragmentations) == (0, 0, 0, 0)
    assert (s.confirmed_tracks, s.false_tracks) == (2, 0)
    assert s.mota == 1.0
    assert s.position_rmse_m == pytest.approx(math.sqrt(5 / 8), rel=1e-12)


def test_missed_obstacle() -> None:
    # Obstacle 1 is seen in all 3 frames but never tracked: FN = 3 of GT = 6, MOTA = 0.5.
    # Never matched, it is never interrupted either: no fragmentation.
    truth = static([(0, 0, 0), (10, 0, 0)], 3)
    s = score(truth, np.ones((3, 2), bool), R2, [(f, 0, on(truth, f, 0), True) for f in range(3)])
    assert (s.ground_truth, s.matches, s.misses, s.false_positives) == (6, 3, 3, 0)
    assert (s.fragmentations, s.mota, s.position_rmse_m) == (0, 0.5, 0.0)


def test_false_track_far_from_all_obstacles() -> None:
    # One obstacle tracked exactly in 3 frames by id 0; id 7 is confirmed at (100, 100, 0)
    # in frames 1 and 2, 100 m from it: 2 FP, one false track of 2 confirmed ids;
    # MOTA = 1 - 2 / 3.
    truth = static([(0, 0, 0)], 3)
    rows = [(f, 0, on(truth, f, 0), True) for f in range(3)]
    rows += [(f, 7, (100.0, 100.0, 0.0), True) for f in (1, 2)]
    s = score(truth, np.ones((3, 1), bool), R2[:1], rows)
    assert (s.hypotheses, s.matches, s.false_positives, s.dont_care) == (5, 3, 2, 0)
    assert (s.confirmed_tracks, s.false_tracks) == (2, 1)
    assert s.mota == pytest.approx(1 - 2 / 3)


def test_two_tracks_swap_ids() -> None:
    # A at the origin, B 5 m away, 4 frames. Frames 0-1: id 1 on A, id 2 on B; frames 2-3
    # the other way round. In frame 2 neither correspondence is still valid (each id is 5 m
    # from its obstacle), so both are assigned anew: A gets 2 (last 1), B gets 1 (last 2):
    # 2 IDSW; frame 3 keeps them. MOTA = 1 - 2 / 8 = 0.75, no FN, no FP, no fragmentation.
    truth = static([(0, 0, 0), (5, 0, 0)], 4)
    rows = [(f, 1 if f < 2 else 2, on(truth, f, 0), True) for f in range(4)]
    rows += [(f, 2 if f < 2 else 1, on(truth, f, 1), True) for f in range(4)]
    s = score(truth, np.ones((4, 2), bool), R2, rows)
    assert (s.matches, s.false_positives, s.id_switches, s.fragmentations) == (8, 0, 2, 0)
    assert s.mota == 0.75


def test_kept_correspondence_beats_a_nearer_track() -> None:
    # Id 1 follows the obstacle 1.0 m off (within 1.5 m) in frames 0-2; id 2 appears exactly
    # on it in frames 1-2. Step 1 keeps id 1 (still within the threshold), so id 2 is FP in
    # both frames and nothing switches; nearest-first would have switched to id 2.
    # MOTA = 1 - 2 / 3; RMSE = 1.0.
    truth = static([(0, 0, 0)], 3)
    rows = [(f, 1, (1.0, 0.0, 0.0), True) for f in range(3)]
    rows += [(f, 2, (0.0, 0.0, 0.0), True) for f in (1, 2)]
    s = score(truth, np.ones((3, 1), bool), R2[:1], rows)
    assert (s.matches, s.false_positives, s.id_switches) == (3, 2, 0)
    assert (s.false_tracks, s.position_rmse_m) == (1, 1.0)


def test_assignment_least_total_distance_not_nearest_first() -> None:
    # One frame, on the x axis: A at 0, B at 1; id 1 at 0.4 (0.4 from A, 0.6 from B), id 2
    # at -0.5 (0.5 from A, 1.5 from B), all within 1.5 m. Nearest first pairs A-1 (0.4),
    # then B-2 (1.5): 1.9 in all; the least total is A-2 + B-1 = 0.5 + 0.6 = 1.1.
    # RMSE = sqrt((0.25 + 0.36) / 2).
    truth = static([(0, 0, 0), (1, 0, 0)], 1)
    rows: list[Row] = [(0, 1, (0.4, 0, 0), True), (0, 2, (-0.5, 0, 0), True)]
    s = score(truth, np.ones((1, 2), bool), R2, rows)
    assert (s.matches, s.false_positives) == (2, 0)
    assert s.position_rmse_m == pytest.approx(math.sqrt((0.25 + 0.36) / 2), rel=1e-12)


def test_assignment_most_pairs_first() -> None:
    # One frame: A at 0, B at 2.5; id 1 at 1.2 (1.2 from A, 1.3 from B), id 2 at -1.0 (1.0
    # from A, 3.5 from B: out). A-1 alone is a smaller total (1.2) than A-2 + B-1 (2.3) but
    # matches one pair; the most pairs win: 2 matches, RMSE = sqrt((1.0 + 1.69) / 2).
    truth = static([(0, 0, 0), (2.5, 0, 0)], 1)
    rows: list[Row] = [(0, 1, (1.2, 0, 0), True), (0, 2, (-1.0, 0, 0), True)]
    s = score(truth, np.ones((1, 2), bool), R2, rows)
    assert (s.matches, s.misses, s.false_positives) == (2, 0, 0)
    assert s.position_rmse_m == pytest.approx(math.sqrt((1.0 + 1.69) / 2), rel=1e-12)


def test_threshold_is_radius_plus_match_inclusive() -> None:
    # Radius 0.5, match_m 1.0: a track exactly 1.5 m off matches (<=); 1.5 m plus 1e-9
    # does not (FN and FP).
    truth = static([(0, 0, 0)], 2)
    s = score(truth, np.ones((2, 1), bool), R2[:1],
              [(0, 0, (1.5, 0, 0), True), (1, 0, (1.5 + 1e-9, 0, 0), True)])  # fmt: skip
    assert (s.matches, s.misses, s.false_positives) == (1, 1, 1)


def test_gap_in_tracking_is_one_fragmentation() -> None:
    # One obstacle seen in 6 frames; id 3 in frames 0-1 and 4-5, no track in 2-3: 2 FN,
    # matched -> unmatched -> matched: 1 fragmentation, same id: no IDSW. MOTA = 1 - 2 / 6.
    truth = static([(0, 0, 0)], 6)
    rows = [(f, 3, on(truth, f, 0), True) for f in (0, 1, 4, 5)]
    s = score(truth, np.ones((6, 1), bool), R2[:1], rows)
    assert (s.misses, s.fragmentations, s.id_switches) == (2, 1, 0)
    assert s.mota == pytest.approx(2 / 3)
    # Resumed by id 4 instead: the same fragmentation and one IDSW (4 after 3).
    rows = [(f, 3 if f < 2 else 4, on(truth, f, 0), True) for f in (0, 1, 4, 5)]
    s = score(truth, np.ones((6, 1), bool), R2[:1], rows)
    assert (s.misses, s.fragmentations, s.id_switches) == (2, 1, 1)
    # Tracked in frames 1, 3 and 5 only (the first frame's miss precedes any match): 2.
    rows = [(f, 3, on(truth, f, 0), True) for f in (1, 3, 5)]
    assert score(truth, np.ones((6, 1), bool), R2[:1], rows).fragmentations == 2


def test_coasting_through_absence_is_neither_fp_nor_switch() -> None:
    # The obstacle is seen in frames 0-1 and 4-5, not in 2-3; id 5 follows it 0.2 m off in
    # all 6 frames. Frames 2-3: id 5 is within 1.5 m of the absent obstacle: don't care, no
    # FP, and the correspondence is kept. GT = 4, all matched, MOTA 1, no fragmentation
    # (absent frames are skipped).
    truth = static([(0, 0, 0)], 6)
    present = np.array([[True], [True], [False], [False], [True], [True]])
    rows = [(f, 5, on(truth, f, 0, (0.2, 0, 0)), True) for f in range(6)]
    s = score(truth, present, R2[:1], rows)
    assert (s.ground_truth, s.hypotheses, s.matches, s.dont_care) == (4, 6, 4, 2)
    assert (s.false_positives, s.id_switches, s.fragmentations, s.false_tracks) == (0, 0, 0, 0)
    assert s.mota == 1.0
    # Id 6 appears exactly on the obstacle in frames 4-5: the kept correspondence takes id 5
    # back (step 1) and id 6 is FP twice, no IDSW.
    with_6 = rows + [(f, 6, on(truth, f, 0), True) for f in (4, 5)]
    s = score(truth, present, R2[:1], with_6)
    assert (s.matches, s.false_positives, s.id_switches) == (4, 2, 0)
    # Had id 5 drifted 3 m off during the absence, it is FP in frames 2-3 and the
    # correspondence is lost; in frame 4 the nearer id 6 is assigned: 1 IDSW (6 after 5),
    # then id 5 is FP in frames 4-5. FP = 2 + 2.
    drifted = [(f, 5, on(truth, f, 0, (3.0 if f in (2, 3) else 0.2, 0, 0)), True)
               for f in range(6)]  # fmt: skip
    s = score(truth, present, R2[:1], drifted + with_6[6:])
    assert (s.matches, s.false_positives, s.dont_care, s.id_switches) == (4, 4, 0, 1)


def test_present_obstacle_before_an_absent_ones_coasting() -> None:
    # Frame 0: B (at 1.0 on x) seen, id 1 on it. Frame 1: B absent, A (at 0) seen, id 1 at
    # 0.5, within 1.5 m of both: A takes it (a match, not don't care); A had no id before:
    # no IDSW. GT = 2, 2 matches.
    truth = static([(0, 0, 0), (1, 0, 0)], 2)
    present = np.array([[False, True], [True, False]])
    rows: list[Row] = [(0, 1, (1.0, 0, 0), True), (1, 1, (0.5, 0, 0), True)]
    s = score(truth, present, R2, rows)
    assert (s.matches, s.dont_care, s.false_positives, s.id_switches) == (2, 0, 0, 0)


def test_tentative_rows_are_ignored() -> None:
    # The perfect single-obstacle case (3 frames, id 0) plus tentative rows: id 9 far away
    # (would be FP), id 8 on the obstacle (would compete), and id 0 itself tentative in a
    # 4th frame where the obstacle is seen (would be a match): that frame is 1 FN.
    truth = static([(0, 0, 0)], 4)
    rows = [(f, 0, on(truth, f, 0), f < 3) for f in range(4)]
    rows += [(f, 9, (50.0, 0, 0), False) for f in range(4)]
    rows += [(f, 8, on(truth, f, 0), False) for f in range(4)]
    s = score(truth, np.ones((4, 1), bool), R2[:1], rows)
    assert (s.hypotheses, s.matches, s.misses, s.false_positives) == (3, 3, 1, 0)
    assert (s.confirmed_tracks, s.false_tracks, s.mota) == (1, 0, 0.75)


def test_no_frames() -> None:
    s = score(np.zeros((0, 2, 3)), np.zeros((0, 2), bool), R2, [])
    assert (s.ground_truth, s.hypotheses, s.confirmed_tracks, s.false_tracks) == (0, 0, 0, 0)
    assert math.isnan(s.mota) and math.isnan(s.position_rmse_m)


def test_no_obstacles() -> None:
    # Every confirmed row is FP (no obstacle, present or not, to match): 3 FP, 2 false
    # tracks; GT = 0, so MOTA is undefined (NaN), and so is the RMSE.
    rows: list[Row] = [(0, 0, (1, 2, 3), True), (1, 0, (1, 2, 3), True), (2, 4, (0, 0, 0), True)]
    s = score(np.zeros((3, 0, 3)), np.zeros((3, 0), bool), np.zeros(0), rows)
    assert (s.ground_truth, s.false_positives, s.confirmed_tracks, s.false_tracks) == (0, 3, 2, 2)
    assert math.isnan(s.mota) and math.isnan(s.position_rmse_m)


def test_no_tracks() -> None:
    # Two obstacles seen in 3 frames, no track: FN = GT = 6, MOTA = 0, RMSE undefined.
    s = score(static([(0, 0, 0), (5, 0, 0)], 3), np.ones((3, 2), bool), R2, [])
    assert (s.ground_truth, s.misses, s.mota) == (6, 6, 0.0)
    assert math.isnan(s.position_rmse_m)


def test_as_dict_is_json_ready_through_the_strict_writer(tmp_path: Path) -> None:
    # as_dict keeps NaN; the run's strict JSON writer makes it null and lists it.
    d = score(np.zeros((0, 1, 3)), np.zeros((0, 1), bool), R2[:1], []).as_dict()
    assert list(d) == list(TrackingScore.__dataclass_fields__)
    assert all(type(v) in (int, float) for v in d.values())
    write_json(tmp_path / "s.json", d)
    read = json.loads((tmp_path / "s.json").read_text())
    assert read["mota"] is None and read["non_finite"]["mota"] == "nan"


def _good() -> dict:
    return dict(truth_pos_m=np.zeros((2, 1, 3)), present=np.ones((2, 1), bool),
                radius_m=np.ones(1), track_frame=np.array([0, 1]), track_id=np.array([0, 0]),
                track_pos_m=np.zeros((2, 3)), track_confirmed=np.ones(2, bool))  # fmt: skip


@pytest.mark.parametrize("change, message", [
    ({"truth_pos_m": np.zeros((2, 1))}, r"truth_pos_m: shape \(F, M, 3\) expected, got \(2, 1\)"),
    ({"truth_pos_m": np.zeros((2, 1, 2))}, r"truth_pos_m: shape \(F, M, 3\)"),
    ({"present": np.ones((1, 1), bool)}, r"present: shape \(2, 1\) expected"),
    ({"radius_m": np.ones(2)}, r"radius_m: shape \(1,\) expected"),
    ({"track_frame": np.zeros((2, 1), int)}, r"track_frame: shape \(K,\) expected"),
    ({"track_id": np.array([0])}, r"track_id: shape \(2,\) expected"),
    ({"track_pos_m": np.zeros((2, 2))}, r"track_pos_m: shape \(2, 3\) expected"),
    ({"track_confirmed": np.ones(3, bool)}, r"track_confirmed: shape \(2,\) expected"),
    ({"present": np.ones((2, 1))}, r"present: bool dtype expected, got float64"),
    ({"track_id": np.array([0.0, 0.0])}, r"track_id: integer dtype expected"),
    ({"track_pos_m": np.full((2, 3), np.nan)}, r"track_pos_m: not finite"),
    ({"radius_m": -np.ones(1)}, r"must be >= 0"),
    ({"track_frame": np.array([0, 2])}, r"track_frame must lie in \[0, 2\)"),
    ({"track_id": np.array([-1, 0])}, r"track_id be >= 0"),
    ({"track_frame": np.array([1, 1])}, r"an id has two rows in one frame"),
])  # fmt: skip
def test_bad_input_raises(change: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        score_tracks(**{**_good(), **change})
    with pytest.raises(ValueError, match="match_m"):
        score_tracks(**_good(), match_m=-1.0)


SPACING_M = 10.0  # obstacles this far apart; a threshold is at most 1.0 + 1.0 m


@st.composite
def unambiguous_scene(draw: st.DrawFn) -> tuple:
    """Obstacles 10 m apart on the x axis, drifting together; each frame, each obstacle has
    at most one hypothesis within its threshold, and false tracks sit midway between
    obstacles (5 m from any): every pair is decided by the threshold alone."""
    F, M = draw(st.integers(0, 8)), draw(st.integers(0, 4))
    radius = np.array(draw(st.lists(st.floats(0.1, 1.0), min_size=M, max_size=M)))
    truth = np.zeros((F, M, 3))
    truth[:, :, 0] = SPACING_M * np.arange(M)
    truth[:, :, 1] = 0.3 * np.arange(F)[:, None]
    mostly = st.sampled_from([True, True, True, False])
    present = np.array(draw(st.lists(mostly, min_size=F * M, max_size=F * M)), bool)
    rows: list[Row] = []
    for f in range(F):
        slots = draw(st.lists(st.sampled_from(["none", "near", "near", "near", "far"]),
                              min_size=M + 1, max_size=M + 1))  # fmt: skip
        ids = list(range(M + 1)) if draw(mostly) else draw(st.permutations(range(M + 1)))
        for m, kind in enumerate(slots):
            if kind == "none" or (kind == "near" and m == M):
                continue
            if kind == "near":
                side_m = 0.99 * (radius[m] + 1.0) / math.sqrt(3)  # a cube in the threshold
                centre = truth[f, m] + draw(st.tuples(*[st.floats(-side_m, side_m)] * 3))
            else:
                centre = np.array([SPACING_M * (m - 0.5), 0.3 * f, 0.0])
            rows.append((f, ids[m], (centre[0], centre[1], centre[2]), draw(mostly)))
    order = draw(st.permutations(range(len(rows))))
    return truth, present.reshape(F, M), radius, [rows[i] for i in order]


def reference(truth: np.ndarray, present: np.ndarray, radius: np.ndarray,
              rows: list[Row]) -> dict:  # fmt: skip
    """The counts by the definitions, for scenes where the threshold alone pairs everything:
    each obstacle's matched id a frame, then IDSW and Frag by scanning its sequence."""
    F, M = present.shape
    matched = np.full((F, M), -1)  # the id matched to a present obstacle, else -1
    fp = dont_care = 0
    sq_m2: list[float] = []
    good_ids, confirmed_ids = set(), set()
    for f, i, c, confirmed in rows:
        if not confirmed:
            continue
        confirmed_ids.add(i)
        d = np.linalg.norm(truth[f] - np.array(c), axis=1) if M else np.zeros(0)
        near = np.flatnonzero(d <= radius + 1.0)
        assert len(near) <= 1
        if len(near) == 0:
            fp += 1
            continue
        good_ids.add(i)
        if present[f, near[0]]:
            matched[f, near[0]] = i
            sq_m2.append(d[near[0]] ** 2)
        else:
            dont_care += 1
    switches = frags = 0
    for m in range(M):
        seq = [int(matched[f, m]) for f in range(F) if present[f, m]]
        ids = [i for i in seq if i >= 0]
        switches += sum(a != b for a, b in zip(ids, ids[1:], strict=False))
        first = next((k for k, i in enumerate(seq) if i >= 0), len(seq))
        flags = [i >= 0 for i in seq[first:]]
        frags += sum(b and not a for a, b in zip(flags, flags[1:], strict=False))
    gt, n_match = int(present.sum()), len(sq_m2)
    return dict(ground_truth=gt, matches=n_match, misses=gt - n_match, false_positives=fp,
                dont_care=dont_care, id_switches=switches, fragmentations=frags,
                confirmed_tracks=len(confirmed_ids), false_tracks=len(confirmed_ids - good_ids),
                rmse=math.sqrt(sum(sq_m2) / n_match) if n_match else math.nan,
                mota=1 - (gt - n_match + fp + switches) / gt if gt else math.nan)  # fmt: skip


@settings(max_examples=300, deadline=None)
@given(unambiguous_scene())
def test_equals_the_sequence_scan_on_unambiguous_scenes(scene: tuple) -> None:
    truth, present, radius, rows = scene
    want = reference(truth, present, radius, rows)
    got = score(truth, present, radius, rows).as_dict()
    got["rmse"] = got.pop("position_rmse_m")
    assert got.pop("hypotheses") == sum(r[3] for r in rows)
    for key in ("rmse", "mota"):
        assert got.pop(key) == pytest.approx(want.pop(key), rel=1e-12, nan_ok=True)
    assert got == want
