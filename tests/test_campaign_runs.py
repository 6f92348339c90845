"""Campaign runs: the same rows whatever the workers, batches, cluster or interruptions."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.dataset as ds
import pytest

from hexavoid.campaign.runner import run_campaign
from hexavoid.campaign.spec import load_campaign_spec
from hexavoid.errors import UserError

SEED = 11
SETS = ["base.duration_s=12"]  # the encounters are over well before (t_go <= 7.2 s)


def _rows(out: Path) -> str:
    """Every stored row but its timing, in a fixed order, as text (NaN compares equal)."""
    table = ds.dataset(out / "runs.parquet", format="parquet").to_table()
    table = table.drop_columns(["wall_time_s"]).sort_by([("index", "ascending"),
                                                         ("algorithm", "ascending")])  # fmt: skip
    return json.dumps(table.to_pylist())


@pytest.fixture(scope="module")
def spec():
    return load_campaign_spec("sim3", SETS)


@pytest.fixture(scope="module")
def reference(spec, tmp_path_factory):
    """A 10-scenario campaign on one worker, one scenario per batch."""
    out = tmp_path_factory.mktemp("ref")
    summary = run_campaign(spec, n=10, seed=SEED, workers=1, out=out, progress=False,
                           batch_size=1)  # fmt: skip
    return out, summary


def test_reference_campaign(reference):
    out, summary = reference
    assert summary["n_scenarios"] == 10 and summary["n_failed"] == 0
    assert summary["n_rejected_draws"] > 0 and summary["seed"] == SEED
    assert set(summary["algorithms"]) == {"proposed", "baseline", "none"}
    assert len(summary["pairs"]) == 3
    assert len(list((out / "runs.parquet").glob("part-*.parquet"))) == 10  # one per batch
    assert json.loads((out / "summary.json").read_text()) == summary


def test_two_workers_give_the_same_rows(spec, reference, tmp_path):
    run_campaign(spec, n=10, seed=SEED, workers=2, out=tmp_path, progress=False)
    assert _rows(tmp_path) == _rows(reference[0])


@pytest.mark.slow
def test_dask_cluster_gives_the_same_rows(spec, reference, tmp_path):
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(host="127.0.0.1", processes=True, n_workers=2,
                                       threads_per_worker=1, dashboard_address=None)  # fmt: skip
    with cluster:
        summary = run_campaign(spec, n=10, seed=SEED, scheduler=cluster.scheduler_address,
                               out=tmp_path, progress=False, batch_size=3)  # fmt: skip
    assert summary["n_scenarios"] == 10
    assert _rows(tmp_path) == _rows(reference[0])


def test_resume_keeps_finished_batches(spec, reference, tmp_path):
    first = run_campaign(spec, n=4, seed=SEED, workers=1, out=tmp_path, progress=False)
    parts = {p: p.stat().st_mtime_ns for p in (tmp_path / "runs.parquet").glob("*.parquet")}
    again = run_campaign(spec, n=4, seed=SEED, workers=1, out=tmp_path, progress=False)
    assert again["n_resumed"] == 4 and first["n_resumed"] == 0
    more = run_campaign(spec, n=10, seed=SEED, workers=2, out=tmp_path, progress=False)
    assert more["n_resumed"] == 4 and more["n_scenarios"] == 10
    assert all(p.stat().st_mtime_ns == t for p, t in parts.items())  # not recomputed
    assert _rows(tmp_path) == _rows(reference[0])


def test_another_spec_or_seed_is_refused_unless_forced(spec, tmp_path):
    run_campaign(spec, n=1, seed=SEED, workers=1, out=tmp_path, progress=False)
    other = load_campaign_spec("sim3", [*SETS, "draw.radius_m.high=2.0"])
    with pytest.raises(UserError, match=r"spec\.draw\.radius_m\.high: 3\.0 != 2\.0.*--force"):
        run_campaign(other, n=1, seed=SEED, workers=1, out=tmp_path, progress=False)
    with pytest.raises(UserError, match=r"seed: 11 != 12"):
        run_campaign(spec, n=1, seed=SEED + 1, workers=1, out=tmp_path, progress=False)
    s = run_campaign(other, n=1, seed=SEED, workers=1, out=tmp_path, progress=False, force=True)
    assert s["n_resumed"] == 0 and s["n_scenarios"] == 1


def test_rows_of_other_code_are_not_resumed(spec, tmp_path):
    """A campaign folder written by other hexavoid code (its manifest's code fingerprint
    differs) is refused: resuming would mix two versions' rows. The paper's report restarts it."""
    run_campaign(spec, n=2, seed=SEED, workers=1, out=tmp_path, progress=False)
    manifest = tmp_path / "manifest.json"
    held = json.loads(manifest.read_text())
    assert len(held["code"]) == 64  # a SHA-256 of this installation's sources
    manifest.write_text(json.dumps({**held, "code": "0" * 64}))
    with pytest.raises(UserError, match=r"rows written by other hexavoid code.*--force"):
        run_campaign(spec, n=2, seed=SEED, workers=1, out=tmp_path, progress=False)
    s = run_campaign(spec, n=2, seed=SEED, workers=1, out=tmp_path, progress=False,
                     restart_other_code=True)  # fmt: skip
    assert s["n_resumed"] == 0 and json.loads(manifest.read_text())["code"] == held["code"]
    other = load_campaign_spec("sim3", [*SETS, "draw.radius_m.high=2.0"])
    with pytest.raises(UserError, match=r"another campaign"):  # restarts only for other code
        run_campaign(other, n=1, seed=SEED, workers=1, out=tmp_path, progress=False,
                     restart_other_code=True)  # fmt: skip


def test_runs_that_raise_are_recorded_and_the_campaign_goes_on(tmp_path):
    # v_avg = 1e-300 m/s: eq 26's t_go = l_p / v_avg overflows eq 27's t_go^2 in every draw
    spec = load_campaign_spec("sim3", ["draw.avg_speed_mps=1e-300", 'algorithms=["none"]'])
    s = run_campaign(spec, n=4, seed=SEED, workers=1, out=tmp_path, progress=False)
    table = ds.dataset(tmp_path / "runs.parquet", format="parquet").to_table()
    errors = table.column("error").to_pylist()
    assert len(errors) == 4 and all(e.startswith("OverflowError: ") for e in errors)
    assert s["n_scenarios"] == 4 and s["n_failed"] == 4 and s["n_completed"] == 0
    assert s["collision_free_rate"] is None and s["collision_free_rate_ci95"] is None
    assert [f["index"] for f in s["failures"]] == [0, 1, 2, 3]
    assert table.column("l_p_m").null_count == 4  # nothing was drawn


@pytest.mark.slow
def test_sigkill_then_resume_gives_the_uninterrupted_rows(spec, reference, tmp_path):
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "hexavoid.cli", "campaign", "sim3", "--n", "10", "--seed",
           str(SEED), "--workers", "1", "--batch-size", "1", "--out", str(out), "--no-plots",
           *(a for s in SETS for a in ("--set", s))]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while len(list((out / "runs.parquet").glob("part-*"))) < 2:
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the campaign and its worker processes
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    done = len(list((out / "runs.parquet").glob("part-*")))
    assert 2 <= done < 10 and not (out / "summary.json").exists()
    resumed = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n_resumed"] >= done and summary["n_scenarios"] == 10
    assert _rows(out) == _rows(reference[0])


def _children(pid: int) -> list[int]:
    with open(f"/proc/{pid}/task/{pid}/children", encoding="ascii") as f:
        return [int(c) for c in f.read().split()]


def _gone(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as stat:  # a zombie is gone too
            return stat.read().rsplit(")", 1)[1].split()[0] == "Z"
    except FileNotFoundError:
        return True


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the kernel's parent-death signal")
def test_workers_end_when_the_campaign_process_is_killed(tmp_path):
    """SIGKILL to the campaign's process alone (not its group): its workers do not linger."""
    cmd = [sys.executable, "-m", "hexavoid.cli", "campaign", "sim3", "--n", "2000", "--workers",
           "2", "--out", str(tmp_path), "--no-plots", "--no-progress"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while not list((tmp_path / "runs.parquet").glob("part-*")):
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.01)
        workers = _children(proc.pid)
        assert len(workers) >= 2
    finally:
        proc.kill()
        proc.wait()
    deadline = time.monotonic() + 10
    while not all(map(_gone, workers)) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert all(map(_gone, workers)), [w for w in workers if not _gone(w)]


_POOL = """
import json, os, sys, threading
from pathlib import Path
from hexavoid.campaign.pool import local_pool
from hexavoid.campaign.runner import run_campaign
from hexavoid.campaign.spec import load_campaign_spec

def parents():
    with local_pool(2) as pool:
        return sorted({pool.submit(os.getppid).result() for _ in range(4)})

out, seed, spec = Path(sys.argv[1]), int(sys.argv[2]), load_campaign_spec("sim3", sys.argv[3:])
said = {"pid": os.getpid(), "alone": parents()}
run_campaign(spec, n=4, seed=seed, workers=2, out=out / "alone", progress=False)
stop = threading.Event()
other = threading.Thread(target=stop.wait)
other.start()
said["threaded"] = parents()
run_campaign(spec, n=4, seed=seed, workers=2, out=out / "threaded", progress=False)
stop.set()
print(json.dumps(said))
"""


@pytest.mark.slow
def test_workers_fork_from_here_unless_another_thread_runs(tmp_path):
    """In a fresh interpreter (this one may run Dask's thread): the workers are its children,
    and with another thread running they are the fork server's; the rows are the same."""
    run = subprocess.run([sys.executable, "-c", _POOL, str(tmp_path), str(SEED), *SETS],
                         capture_output=True, text=True, timeout=300, check=True)  # fmt: skip
    said = json.loads(run.stdout)
    assert said["alone"] == [said["pid"]]
    assert len(said["threaded"]) == 1 and said["threaded"] != [said["pid"]]
    assert _rows(tmp_path / "alone") == _rows(tmp_path / "threaded")
