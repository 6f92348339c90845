"""The cold compile on two cores: the helper's half is loaded, not compiled again, here."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hexavoid.jit import jit_enabled
from hexavoid.sim.warmup import compile_half

_PROBE = """
import json
from hexavoid.estimation.track import track_step
from hexavoid.guidance.command import guidance_step
from hexavoid.perception.bounding import bounding_sphere
from hexavoid.sim.inner_loop import fly
from hexavoid.sim.loop import sense, frame_step, run_frames
from hexavoid.sim.warmup import warm_up
warm_up(notice_after_s=3600.0)
kernels = dict(sense=sense, bounding_sphere=bounding_sphere, track_step=track_step,
               guidance_step=guidance_step, fly=fly, frame_step=frame_step, run_frames=run_frames)
print(json.dumps({name: [len(k.stats.cache_hits), len(k.stats.cache_misses)]
                  for name, k in kernels.items()}))
"""


@pytest.mark.skipif(not jit_enabled(), reason="compiles")
def test_a_cold_warm_up_loads_the_helpers_half_from_the_cache(tmp_path: Path) -> None:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    run = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                         text=True, check=True, timeout=600)  # fmt: skip
    stats = json.loads(run.stdout.strip().splitlines()[-1])
    hit, miss = [1, 0], [0, 1]
    # compiled by the helper process, loaded here
    assert stats["sense"] == stats["bounding_sphere"] == stats["track_step"] == hit
    # compiled here, the frame loop last
    assert stats["guidance_step"] == stats["fly"] == miss
    assert stats["frame_step"] == stats["run_frames"] == miss
    # the next process loads everything
    again = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                           text=True, check=True, timeout=600)  # fmt: skip
    assert json.loads(again.stdout.strip().splitlines()[-1])["run_frames"] == hit


def test_an_unknown_half_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown half"):
        compile_half("dynamics")
