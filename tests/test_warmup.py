"""The cold compile on two cores: what the helper compiled is loaded here, not compiled again."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hexavoid.jit import jit_enabled
from hexavoid.sim.warmup import compile_part

_PROBE = """
import json
from hexavoid.estimation.track import track_step
from hexavoid.guidance.command import guidance_step
from hexavoid.perception.bounding import bounding_sphere, farthest_pair_in
from hexavoid.sim.inner_loop import fly
from hexavoid.sim.frame import sense, perceive, frame_step
from hexavoid.sim.loop import run_frames
import hexavoid.sim.warmup as warmup
import sys
if sys.argv[1:] == ["failing-helper"]:
    warmup._HELPER = "raise SystemExit(3)"
warmup.warm_up(notice_after_s=3600.0)
kernels = dict(sense=sense, farthest_pair_in=farthest_pair_in, bounding_sphere=bounding_sphere,
               track_step=track_step, guidance_step=guidance_step, fly=fly, perceive=perceive,
               frame_step=frame_step, run_frames=run_frames)
print(json.dumps({name: [len(k.stats.cache_hits), len(k.stats.cache_misses)]
                  for name, k in kernels.items()}))
"""


@pytest.mark.slow
@pytest.mark.skipif(not jit_enabled(), reason="compiles")
def test_a_cold_warm_up_loads_what_the_helper_compiled(tmp_path: Path) -> None:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    run = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                         text=True, check=True, timeout=600)  # fmt: skip
    stats = json.loads(run.stdout.strip().splitlines()[-1])
    hit, miss, untouched = [1, 0], [0, 1], [0, 0]
    # compiled by the helper process (perception, then the frame), loaded here; the farthest
    # pair and the bounding sphere are compiled into perceive (measure_clusters), never alone
    assert stats["sense"] == stats["perceive"] == stats["frame_step"] == hit
    assert stats["farthest_pair_in"] == stats["bounding_sphere"] == untouched
    # compiled here (decision, flight), the frame loop last
    assert stats["track_step"] == stats["guidance_step"] == stats["fly"] == miss
    assert stats["run_frames"] == miss
    # the next process loads everything
    again = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                           text=True, check=True, timeout=600)  # fmt: skip
    assert json.loads(again.stdout.strip().splitlines()[-1])["run_frames"] == hit


@pytest.mark.slow
@pytest.mark.skipif(not jit_enabled(), reason="compiles")
def test_a_helper_that_fails_only_costs_time(tmp_path: Path) -> None:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    run = subprocess.run([sys.executable, "-c", _PROBE, "failing-helper"], env=env,
                         capture_output=True, text=True, check=True, timeout=600)  # fmt: skip
    stats = json.loads(run.stdout.strip().splitlines()[-1])
    assert stats["frame_step"] == stats["run_frames"] == [0, 1]  # all compiled here
    assert "Traceback" not in run.stderr


def test_an_unknown_part_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown part"):
        compile_part("dynamics")


_SCIPY_PROBE = """
import sys
from hexavoid.sim.warmup import warm_up
from hexavoid.sim.loop import simulate
from hexavoid.sim.scenario import load_scenario
warm_up()
before = "scipy.linalg" in sys.modules
import scipy.linalg
print(before, simulate(load_scenario("sim1")).summary["min_separation_m"],
      float(scipy.linalg.det([[2.0, 0.0], [0.0, 3.0]])))
"""


@pytest.mark.slow
def test_the_warm_up_keeps_scipy_linalg_out_and_importable() -> None:
    run = subprocess.run([sys.executable, "-c", _SCIPY_PROBE], capture_output=True, text=True,
                         check=True, timeout=600)  # fmt: skip
    before, min_sep, det = run.stdout.split()
    assert before == "False"  # numba's BLAS check did not import it
    assert float(min_sep) == pytest.approx(0.862, abs=5e-4)  # Sim I, as the goldens have it
    assert float(det) == 6.0  # and it imports as usual afterwards
