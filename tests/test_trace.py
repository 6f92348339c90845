"""The trace: every column, computed when first read, agrees with the run's states (eq 1) and
the obstacle's motion."""

from __future__ import annotations

import numpy as np
import pytest

from hexavoid.sim.loop import simulate
from hexavoid.sim.result import TRACE_COLUMNS
from hexavoid.sim.scenario import load_scenario
from hexavoid.vehicle.dynamics import velocity_ned
from hexavoid.world.obstacles import Obstacle


@pytest.fixture(scope="module")
def sim2():
    sc = load_scenario("sim2")
    return sc, simulate(sc).trace


def test_every_column_has_a_row_per_step(sim2) -> None:
    _, tr = sim2
    assert tuple(tr) == tuple(dict(tr)) == TRACE_COLUMNS and len(tr) == len(TRACE_COLUMNS)
    n = tr["t_s"].size
    assert n > 500 and all(tr[name].shape == (n,) for name in TRACE_COLUMNS)
    assert tr["x_ned_m"] is tr["x_ned_m"]  # computed once, then kept
    assert "nope" not in tr
    with pytest.raises(KeyError):
        tr["nope"]


def test_velocity_and_speed_are_eq_1_of_each_state(sim2) -> None:
    _, tr = sim2
    state_names = TRACE_COLUMNS[1:13]
    states = np.column_stack([tr[name] for name in state_names])
    v_ned = np.column_stack([tr[f"v{a}_ned_mps"] for a in "ned"])
    assert np.array_equal(v_ned, np.array([velocity_ned(x) for x in states]))
    assert np.allclose(tr["speed_mps"], np.linalg.norm(states[:, 3:6], axis=1), atol=1e-12)


def test_obstacle_columns_and_separation_follow_its_motion(sim2) -> None:
    sc, tr = sim2
    o = sc.obstacles[0]
    ob = Obstacle(o.radius_m, np.array(o.position_ned_m), np.array(o.velocity_ned_mps),
                  np.array(o.acceleration_ned_mps2), np.zeros((1, 3)))  # fmt: skip
    for k in range(0, tr["t_s"].size, 97):
        t, r_uav = tr["t_s"][k], np.array([tr[f"{a}_ned_m"][k] for a in "xyz"])
        assert np.allclose([tr[f"obs_{a}_ned_m"][k] for a in "xyz"], ob.position(t))
        assert np.allclose([tr[f"obs_v{a}_ned_mps"][k] for a in "xyz"], ob.velocity(t))
        assert [tr[f"obs_a{a}_ned_mps2"][k] for a in "xyz"] == list(o.acceleration_ned_mps2)
        assert tr["separation_m"][k] == pytest.approx(ob.surface_distance(r_uav, t), abs=1e-9)


def test_a_run_without_an_obstacle_has_none_in_its_trace() -> None:
    sc = load_scenario("sim1", ["duration_s=2.0"])
    tr = simulate(sc.model_copy(update={"obstacles": []})).trace
    for name in [n for n in TRACE_COLUMNS if n.startswith("obs_")] + ["separation_m"]:
        assert np.isnan(tr[name]).all(), name
