"""Entry-point kernels in fresh processes: the compiled frame loop that flies them is loaded
from numba's on-disk cache (no compile in a second process), and a two-worker campaign flies
the kernel that goes to the goal as ``none``, bit for bit, in the compiled loop."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from test_plugin_cli import _rows, _same_rows
from test_plugins import install_kernels

pytestmark = pytest.mark.slow  # processes

_RUN = """
import json
from hexavoid.sim import loop, stepper
from hexavoid.sim.scenario import load_scenario
steps = []
stepper.Stepper.__init__ = lambda *a, **k: steps.append(1)  # never reached
loop.simulate(load_scenario("sim2", ["guidance.algorithm=demo_goal"]))
stats = loop.run_frames.stats
print(json.dumps({"hits": sum(stats.cache_hits.values()),
                  "misses": sum(stats.cache_misses.values()),
                  "compiled": len(loop.run_frames.overloads), "stepper": len(steps)}))
"""


def _python(root: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(root), str(Path(__file__).parent)])}
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=300,
                          env=env, check=False)  # fmt: skip


def test_a_second_process_loads_the_kernel_loop_from_the_cache(tmp_path: Path) -> None:
    """numba's own counters: the second process compiled no run_frames (a miss is a compile),
    it loaded it (a hit). NUMBA_CACHE_DIR, set by hexavoid.jit, is the same for both."""
    install_kernels(tmp_path)
    runs = [_python(tmp_path, "-c", _RUN) for _ in range(2)]
    for proc in runs:
        assert proc.returncode == 0, proc.stderr
    second = json.loads(runs[1].stdout.splitlines()[-1])
    assert second == {"hits": 1, "misses": 0, "compiled": 1, "stepper": 0}, second


def test_a_two_worker_campaign_flies_the_kernel_as_none(tmp_path: Path) -> None:
    install_kernels(tmp_path)
    out = tmp_path / "out"
    done = _python(tmp_path, "-m", "hexavoid.cli", "campaign", "sim3", "--n", "8", "--workers",
                   "2", "--set", 'algorithms=["none", "demo_goal"]', "--out", str(out),
                   "--no-plots", "--no-progress")  # fmt: skip
    assert done.returncode == 0, done.stderr
    rows = _rows(out)
    _same_rows(rows["none"], rows["demo_goal"])
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary["algorithms"]) == ["none", "demo_goal"]
