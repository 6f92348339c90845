"""Figures drawn in forked children: every file written, failures raised in the parent.

The forking cases run in a fresh interpreter: this one may already run other threads (Dask
leaves one), and then :func:`render` rightly draws everything in turn.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

import pytest

from hexavoid.errors import UserError
from hexavoid.plots.render import render

_FRESH = """
import json, os, sys
from pathlib import Path
from hexavoid.plots.render import render

def write_pid(path):
    path.write_text(str(os.getpid()))

def fail(path):
    raise ValueError(f"no figure for {path.name}")

out = Path(sys.argv[1])
draws = [fail if name == "fail" else write_pid for name in sys.argv[2:]]
paths = [out / f"{k}.txt" for k in range(len(draws))]
try:
    render(list(zip(draws, paths)))
except RuntimeError as err:
    print(json.dumps({"pid": os.getpid(), "error": str(err)}))
else:
    print(json.dumps({"pid": os.getpid(), "pids": [int(p.read_text()) for p in paths]}))
"""


def _fresh_render(out: Path, *draws: str) -> dict[str, Any]:
    """Render jobs ("write" its pid, or "fail") in a fresh interpreter; what it printed."""
    run = subprocess.run([sys.executable, "-c", _FRESH, str(out), *draws], capture_output=True,
                         text=True, check=True, timeout=120)  # fmt: skip
    got: dict[str, Any] = json.loads(run.stdout.strip().splitlines()[-1])
    return got


def _write_pid(path: Path) -> None:
    path.write_text(str(os.getpid()))


def test_every_job_is_drawn_and_all_but_the_last_elsewhere(tmp_path: Path) -> None:
    got = _fresh_render(tmp_path, "write", "write", "write")
    assert got["pids"][-1] == got["pid"]
    assert len(set(got["pids"])) == 3


def test_a_failing_child_raises_here_with_its_traceback(tmp_path: Path) -> None:
    got = _fresh_render(tmp_path, "fail", "write")
    assert "ValueError: no figure for 0.txt" in got["error"] and "Traceback" in got["error"]
    assert int((tmp_path / "1.txt").read_text()) == got["pid"]  # the rest was drawn


def test_a_figure_that_cannot_be_written_is_a_user_error(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    for jobs in ([(_write_pid, blocker / "a.txt"), (_write_pid, tmp_path / "b.txt")],
                 [(_write_pid, tmp_path / "b.txt"), (_write_pid, blocker / "a.txt")]):  # fmt: skip
        with pytest.raises(UserError, match="cannot write"):
            render(jobs)


def test_with_another_thread_running_everything_is_drawn_here(tmp_path: Path) -> None:
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:
        paths = [tmp_path / f"{k}.txt" for k in range(3)]
        assert render([(_write_pid, p) for p in paths]) == paths
        assert {int(p.read_text()) for p in paths} == {os.getpid()}
    finally:
        stop.set()
        other.join()
