"""Clusters and the multi-target tracker in the frame loop (issue 16, parts 2-4): several
obstacles through ``simulate``, and one obstacle's sphere never split into clusters. The
scenarios get their obstacles by ``model_copy`` of a validated one."""

from __future__ import annotations

import numpy as np
import pytest

from hexavoid.estimation.tracker import CONFIRMED
from hexavoid.guidance.registry import names
from hexavoid.sim.frame import TL_CLUSTER, TL_EST, TL_FRAME, TL_ID, TL_STATUS
from hexavoid.sim.inputs import build_world, loop_inputs
from hexavoid.sim.loop import fly_frames, simulate
from hexavoid.sim.scenario import ObstacleConfig, Scenario, load_scenario
from hexavoid.sim.trace import FRAME_N_VISIBLE
from hexavoid.world.obstacles import Obstacle


def _with(sc: Scenario, obstacles: list[ObstacleConfig]) -> Scenario:
    return sc.model_copy(update={"obstacles": obstacles})


def _separations(sc: Scenario, states: np.ndarray) -> np.ndarray:
    """The least distance [m] from the UAV's centre to each obstacle's surface over the run
    (the truth, from the recorded states)."""
    t = (np.arange(states.shape[0]) * sc.controller.dt_s)[:, None]
    out = []
    for o in sc.obstacles:
        ob = Obstacle(radius_m=o.radius_m, r0_ned=np.array(o.position_ned_m),
                      v0_ned=np.array(o.velocity_ned_mps), a_ned=np.array(o.acceleration_ned_mps2),
                      surface_body=np.zeros((1, 3)))  # fmt: skip
        out.append(float((np.linalg.norm(states[:, 0:3] - ob.position(t), axis=1)
                          - o.radius_m).min()))  # fmt: skip
    return np.array(out)


def test_two_obstacles_crossing_0_5_m_apart_get_two_confirmed_tracks() -> None:
    """A hovering UAV (``none``) sees two 0.5 m spheres pass each other with their surfaces
    0.5 m apart (centres 1.5 m) at t = 2 s: each is confirmed within 3 frames of first sight
    and keeps its track's id throughout, through ``simulate``. The filter starts at the first
    centre here, so that a track's estimate names its obstacle from its first frame."""
    base = load_scenario("sim2", ["guidance.algorithm=none", "duration_s=4.0",
                                  "uav.goal_ned_m=[0.0, 0.0, -3.0]",
                                  "estimator.init=first_measurement"])  # fmt: skip
    a = ObstacleConfig(radius_m=0.5, position_ned_m=(5.25, -6.0, -3.0),
                       velocity_ned_mps=(0.0, 3.0, 0.0))  # fmt: skip
    b = ObstacleConfig(radius_m=0.5, position_ned_m=(6.75, 6.0, -3.0),
                       velocity_ned_mps=(0.0, -3.0, 0.0))  # fmt: skip
    sc = _with(base, [a, b])
    r = simulate(sc)
    log = r.trace.track_log
    assert log is not None
    n_frames = int(np.sum(~np.isnan(r.trace._frames[:, 0])))  # the frames flown
    t_f = np.arange(n_frames) * sc.lidar.period_s
    truth = np.stack([np.array(o.position_ned_m) + np.array(o.velocity_ned_mps) * t_f[:, None]
                      for o in (a, b)])  # fmt: skip
    ids = np.full((n_frames, 2), -1)
    for row in log[log[:, TL_STATUS] == CONFIRMED]:
        f = int(row[TL_FRAME])
        centre = row[TL_EST : TL_EST + 9 : 3]
        i = int(np.argmin(np.linalg.norm(truth[:, f] - centre, axis=1)))
        assert np.linalg.norm(truth[i, f] - centre) < 0.6  # the obstacle it tracks
        assert ids[f, i] == -1  # one confirmed track an obstacle
        ids[f, i] = int(row[TL_ID])
    first = int(log[log[:, TL_CLUSTER] >= 0, TL_FRAME].min())  # first fed
    assert (ids[first + 2] >= 0).all()  # both confirmed within 3 frames of first sight
    assert ids[first + 2, 0] != ids[first + 2, 1]
    for i in range(2):
        held = ids[first + 2 :, i]
        assert (held[held >= 0] == ids[first + 2, i]).all()  # no identity switch


def test_robust_keeps_clear_of_two_obstacles_from_both_sides() -> None:
    """Two 1 m spheres on collision courses with the UAV's flight to the goal, one from the
    east at t = 3 s, one from the west at t = 5 s: robust's own flight with no obstacle hits
    both, ``robust`` keeps clear of both (least separation from the recorded states, each
    obstacle's truth)."""
    base = load_scenario("sim2", ["guidance.algorithm=robust"])
    east = ObstacleConfig(radius_m=1.0, position_ned_m=(10.4, 7.5, -3.0),
                          velocity_ned_mps=(0.0, -2.5, 0.0))  # fmt: skip
    west = ObstacleConfig(radius_m=1.0, position_ned_m=(19.6, -12.5, -3.0),
                          velocity_ned_mps=(0.0, 2.5, 0.0))  # fmt: skip
    sc = _with(base, [east, west])
    free = simulate(_with(base, [])).trace.states
    assert (_separations(sc, free) <= 0.0).all()  # collision courses, both
    r = simulate(sc)
    gaps = _separations(sc, r.trace.states)
    assert (gaps > 0.0).all(), gaps
    log = r.trace.track_log
    assert log is not None and len(set(log[:, TL_ID])) >= 2


@pytest.mark.parametrize("name", ["sim1", "sim2"])
@pytest.mark.parametrize("algorithm", names())
def test_one_sphere_is_one_cluster_every_frame(name: str, algorithm: str) -> None:
    """At the default tolerance (0.25 m, 2.5 x the 0.1 m lattice) every frame of the paper's
    runs that sees points makes one cluster of them all: one sphere, as before clustering."""
    sc = load_scenario(name, [f"guidance.algorithm={algorithm}"])
    inputs = loop_inputs(sc, build_world(sc))
    _, k_end = fly_frames(inputs)
    n_frames = -(-k_end // inputs.spf)
    seen = inputs.frames[:n_frames, FRAME_N_VISIBLE] > 0
    n = inputs.perception.n_spheres[:n_frames]
    assert seen.any() and (n[seen] == 1).all() and (n[~seen] == 0).all()
    points = inputs.perception.spheres[:n_frames, 0, 4]
    assert np.array_equal(points[seen], inputs.frames[:n_frames, FRAME_N_VISIBLE][seen])
