"""The compiled hot path against its reference: the same source run as plain Python.

A subprocess with ``NUMBA_DISABLE_JIT=1`` runs :func:`pieces` (the 100 Hz inner loop, the
farthest pair of a 2000-point cloud, Sim I cut to 3.5 s, which covers the first detection
at 2.4 s and the first avoidance decisions, and Sim II flown by ``robust`` for 6 s) and
writes what it got; this process runs the same function compiled and compares.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hexavoid.jit import jit_enabled
from hexavoid.params import ControllerParams, VehicleParams
from hexavoid.perception.bounding import farthest_pair
from hexavoid.sim.inner_loop import fly
from hexavoid.sim.loop import simulate
from hexavoid.sim.scenario import load_scenario
from hexavoid.vehicle.control import pack_controller
from hexavoid.vehicle.dynamics import N_STATE, pack_vehicle
from hexavoid.vehicle.mixer import allocation_matrix, allocation_pinv


def pieces() -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Arrays and JSON-able scalars of the three pieces, whichever path is active."""
    vp = VehicleParams()
    x0 = np.zeros(N_STATE)
    x0[2], x0[8] = -3.0, 0.3
    states, wrenches, v_ned = np.empty((200, N_STATE)), np.empty((200, 4)), np.empty((200, 3))
    x_end, ok = fly(
        x0,
        np.array([25.0, -4.0, -5.0]),
        -0.5,
        pack_controller(ControllerParams(), None),
        pack_vehicle(vp),
        allocation_matrix(vp),
        allocation_pinv(vp),
        0.01,
        states,
        wrenches,
        v_ned,
    )
    i, j, d2 = farthest_pair(np.random.default_rng(7).normal(size=(2000, 3)))
    res = simulate(load_scenario("sim1", ["duration_s=3.5"]))
    summary = {k: v for k, v in res.summary.items() if k != "wall_time_s"}
    # robust (sphere fit, its own filter start, its decision) over its first avoidance
    rob = simulate(load_scenario("sim2", ["duration_s=6.0", "guidance.algorithm=robust"]))
    robust_summary = {k: v for k, v in rob.summary.items() if k != "wall_time_s"}
    arrays = {
        "states": states,
        "wrenches": wrenches,
        "velocities_ned": v_ned,
        "x_end": x_end,
        **{"trace_" + k: v for k, v in res.trace.items()},
        **{"robust_trace_" + k: v for k, v in rob.trace.items()},
    }
    scalars = {
        "ok": bool(ok),
        "pair": [int(i), int(j)],
        "d2": float(d2),
        "summary": summary,
        "robust_summary": robust_summary,
        "jit": jit_enabled(),
    }
    return arrays, scalars


_REFERENCE_RUN = """
import json, sys
import numpy as np
sys.path.insert(0, sys.argv[1])
from test_jit_reference import pieces
arrays, scalars = pieces()
np.savez(sys.argv[2] + "/ref.npz", **arrays)
with open(sys.argv[2] + "/ref.json", "w") as f:
    json.dump(scalars, f)
"""


@pytest.mark.slow
@pytest.mark.skipif(not jit_enabled(), reason="this process must run the compiled path")
def test_compiled_path_matches_the_plain_python_reference(tmp_path: Path) -> None:
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    proc = subprocess.run(
        [sys.executable, "-c", _REFERENCE_RUN, str(Path(__file__).parent), str(tmp_path)],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    ref = json.loads((tmp_path / "ref.json").read_text(encoding="utf-8"))
    ref_arrays = np.load(tmp_path / "ref.npz")
    assert ref["jit"] is False  # the subprocess really ran the reference path

    arrays, scalars = pieces()
    assert scalars["jit"] is True
    assert scalars["ok"] and ref["ok"]
    assert scalars["pair"] == ref["pair"]
    assert scalars["d2"] == ref["d2"]  # the same sums of squares in the same order
    assert scalars["summary"] == ref["summary"]  # every field, rounded to 1e-6 by the summary
    assert scalars["robust_summary"] == ref["robust_summary"]
    assert set(arrays) == set(ref_arrays.files)
    for name, got in arrays.items():
        # the same IEEE operations; BLAS and libm may differ in the last bits, and the stable
        # closed loop (200-350 steps) keeps that far below 1e-9 (measured: bitwise equal)
        np.testing.assert_allclose(got, ref_arrays[name], rtol=1e-9, atol=1e-9, err_msg=name)
