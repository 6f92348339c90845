"""The documented template on the real command line, in a subprocess with docs/examples on
PYTHONPATH: ``run`` and a two-worker ``campaign`` fly what ``none`` flies, bit for bit; a
plugin that raises fails its rows only; a Dask cluster receives the plugin pickled."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

ROOT = Path(__file__).resolve().parents[1]
PATHS = os.pathsep.join([str(ROOT / "docs" / "examples"), str(Path(__file__).parent / "plugins")])

pytestmark = pytest.mark.slow  # processes


def _hexavoid(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": PATHS}
    return subprocess.run([sys.executable, "-m", "hexavoid.cli", *args], capture_output=True,
                          text=True, timeout=300, env=env)  # fmt: skip


def test_run_with_the_template_is_none_bit_for_bit(tmp_path: Path) -> None:
    a, b = tmp_path / "plugin", tmp_path / "none"
    assert _hexavoid("run", "sim2", "--plugin", "goal:FlyToGoal", "--out", str(a),
                     "--no-plots").returncode == 0  # fmt: skip
    assert _hexavoid("run", "sim2", "--set", "guidance.algorithm=none", "--out", str(b),
                     "--no-plots").returncode == 0  # fmt: skip
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    assert sa.pop("algorithm") == "FlyToGoal" and sb.pop("algorithm") == "none"
    sa.pop("wall_time_s"), sb.pop("wall_time_s")
    assert sa == sb
    ta, tb = (pq.read_table(d / "trace.parquet") for d in (a, b))
    assert ta.column_names == tb.column_names
    for name in ta.column_names:
        assert np.array_equal(ta[name].to_numpy(), tb[name].to_numpy(), equal_nan=True), name


def _rows(out: Path) -> dict[str, list[dict]]:
    rows = pq.read_table(out / "runs.parquet").sort_by("index").to_pylist()
    by: dict[str, list[dict]] = {}
    for r in rows:
        by.setdefault(r["algorithm"], []).append(r)
    return by


def _same_rows(a: list[dict], b: list[dict]) -> None:
    assert len(a) == len(b) > 0
    for ra, rb in zip(a, b, strict=True):
        for key in ra:
            if key not in ("algorithm", "wall_time_s"):
                assert ra[key] == rb[key] or (ra[key] != ra[key] and rb[key] != rb[key]), key


def test_a_two_worker_campaign_flies_the_template_as_none(tmp_path: Path) -> None:
    done = _hexavoid("campaign", "sim3", "--n", "8", "--workers", "2", "--set",
                     'algorithms=["none"]', "--plugin", "goal:FlyToGoal", "--out",
                     str(tmp_path), "--no-plots", "--no-progress")  # fmt: skip
    assert done.returncode == 0, done.stderr
    rows = _rows(tmp_path)
    _same_rows(rows["none"], rows["FlyToGoal"])
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert list(summary["algorithms"]) == ["none", "FlyToGoal"]


def test_a_raising_plugin_fails_its_rows_and_the_campaign_goes_on(tmp_path: Path) -> None:
    done = _hexavoid("campaign", "sim3", "--n", "4", "--workers", "2", "--set",
                     'algorithms=["none"]', "--plugin", "boom:Boom", "--out", str(tmp_path),
                     "--no-plots", "--no-progress")  # fmt: skip
    assert done.returncode == 0, done.stderr  # as for any failed row
    rows = _rows(tmp_path)
    assert all(r["error"] is None for r in rows["none"])
    assert all(r["error"].startswith("PluginError: Boom.decide raised ValueError: boom")
               for r in rows["Boom"])  # fmt: skip
    assert json.loads(done.stdout.splitlines()[0])["n_failed"] == 0  # the primary: none
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["algorithms"]["Boom"]["n_failed"] == 4


def test_a_dask_cluster_receives_the_plugin_pickled(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    sys.path.insert(0, str(ROOT / "docs" / "examples"))
    try:
        from goal import FlyToGoal

        from hexavoid.campaign.runner import run_campaign
        from hexavoid.campaign.spec import load_campaign_spec

        spec = load_campaign_spec("sim3", ['algorithms=["none"]'])
        cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=True,
                                           host="127.0.0.1", dashboard_address=None)  # fmt: skip
        with cluster:
            run_campaign(spec, n=4, scheduler=cluster.scheduler_address, out=tmp_path,
                         progress=False, plugin=FlyToGoal)  # fmt: skip
    finally:
        sys.path.remove(str(ROOT / "docs" / "examples"))
    rows = _rows(tmp_path)
    _same_rows(rows["none"], rows["FlyToGoal"])
