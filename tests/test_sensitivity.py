"""The nanometre-shift repeats of the report (hexavoid.report.sensitivity)."""

from __future__ import annotations

import numpy as np

from hexavoid.report.sensitivity import SHIFTS_M, sensitivity, sensitivity_section, shifted
from hexavoid.sim.scenario import load_scenario


def test_shift_moves_only_the_obstacle_start_along_north() -> None:
    sc = load_scenario("sim1")
    moved = shifted(sc, 3e-9)
    x, y, z = sc.obstacles[0].position_ned_m
    assert moved.obstacles[0].position_ned_m == (x + 3e-9, y, z)
    assert moved.obstacles[0].velocity_ned_mps == sc.obstacles[0].velocity_ned_mps
    assert moved.uav == sc.uav and moved.guidance == sc.guidance
    assert shifted(sc, 0.0) == sc


def test_sim2_is_insensitive_and_sim1_is_not() -> None:
    """The report's finding: Simulation II's minimum distance does not move under nanometre
    shifts; Simulation I's mode chatter makes it range over more than half a metre."""
    sim2 = sensitivity("sim2")
    assert len(sim2["min_separation_m"]) == len(SHIFTS_M)
    assert np.ptp(sim2["min_separation_m"]) < 1e-6
    sim1 = sensitivity("sim1")
    assert np.ptp(sim1["min_separation_m"]) > 0.5
    text = sensitivity_section([sim1, sim2])
    assert "| sim1 |" in text and "| sim2 |" in text
