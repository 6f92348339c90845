"""Figures drawn in forked children: every file written, failures raised in the parent.

The forking cases run in a fresh interpreter: this one may already run other threads (Dask
leaves one), and then :func:`render` rightly draws everything in turn.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import threading
import time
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

out, processes = Path(sys.argv[1]), int(sys.argv[2])
draws = [fail if name == "fail" else write_pid for name in sys.argv[3].split(",")]
costs = [float(c) for c in sys.argv[4].split(",")] if len(sys.argv) > 4 else None
paths = [out / f"{k}.txt" for k in range(len(draws))]
try:
    render(list(zip(draws, paths)), costs, processes)
except RuntimeError as err:
    print(json.dumps({"pid": os.getpid(), "error": str(err)}))
else:
    print(json.dumps({"pid": os.getpid(), "pids": [int(p.read_text()) for p in paths]}))
"""


def _fresh_render(
    out: Path, processes: int, draws: str, costs: str | None = None
) -> dict[str, Any]:
    """Render jobs (``draws``: "write" its pid, or "fail", comma-separated) on ``processes``
    in a fresh interpreter; what it printed."""
    args = [str(out), str(processes), draws, *([costs] if costs else [])]
    run = subprocess.run([sys.executable, "-c", _FRESH, *args], capture_output=True, text=True,
                         check=True, timeout=120)  # fmt: skip
    got: dict[str, Any] = json.loads(run.stdout.strip().splitlines()[-1])
    return got


def _write_pid(path: Path) -> None:
    path.write_text(str(os.getpid()))


def test_every_job_is_drawn_and_all_but_the_last_elsewhere(tmp_path: Path) -> None:
    got = _fresh_render(tmp_path, 3, "write,write,write")
    assert got["pids"][-1] == got["pid"]
    assert len(set(got["pids"])) == 3


def test_jobs_are_spread_over_the_processes_by_cost(tmp_path: Path) -> None:
    """Two processes, one job as costly as the other three: it is drawn alone, elsewhere;
    with equal costs the shares alternate, and this process draws the last job's."""
    got = _fresh_render(tmp_path, 2, "write,write,write,write", "3,1,1,1")
    alone, *rest = got["pids"]
    assert alone != got["pid"] and rest == [got["pid"]] * 3
    got = _fresh_render(tmp_path, 2, "write,write,write,write")
    assert got["pids"][1::2] == [got["pid"]] * 2 and len(set(got["pids"][0::2]) - {got["pid"]}) == 1
    got = _fresh_render(tmp_path, 1, "write,write")
    assert got["pids"] == [got["pid"]] * 2


def test_a_failing_child_raises_here_with_its_traceback(tmp_path: Path) -> None:
    got = _fresh_render(tmp_path, 2, "fail,write")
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


_FIGURE_PROCESS = """
import json, multiprocessing, os, sys, time
from pathlib import Path
from hexavoid.plots.render import figure_process

out, mode = Path(sys.argv[1]), sys.argv[2]
function = {"twice": "write_pid", "wait": "write_pid"}.get(mode, mode)
try:
    with figure_process("drawjobs", function) as draw:
        if mode == "twice":
            print(json.dumps({"pid": os.getpid(), "children": [draw(out / "a"), draw(out / "b")],
                              "imported_here": "drawjobs" in sys.modules}))
        elif mode == "wait":
            print(json.dumps({"child": draw(out / "a")}), flush=True)
            time.sleep(60)  # killed here
        elif mode == "raise":
            raise KeyError("the run failed")
        else:
            draw(out / "x")
except Exception as err:
    print(json.dumps({"error": type(err).__name__, "message": str(err),
                      "children_left": len(multiprocessing.active_children())}))
"""


def _fresh_figure_process(out: Path, mode: str) -> subprocess.Popen[str]:
    """A fresh interpreter running :func:`figure_process` on a job of :mod:`drawjobs`."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(__file__).parent), *sys.path])}
    return subprocess.Popen([sys.executable, "-c", _FIGURE_PROCESS, str(out), mode],
                            stdout=subprocess.PIPE, text=True, env=env)  # fmt: skip


def _figure_process_says(out: Path, mode: str) -> dict[str, Any]:
    proc = _fresh_figure_process(out, mode)
    stdout, _ = proc.communicate(timeout=120)
    assert proc.returncode == 0
    said: dict[str, Any] = json.loads(stdout)
    return said


def test_the_figure_process_draws_elsewhere_and_imports_the_module_there(tmp_path: Path) -> None:
    said = _figure_process_says(tmp_path, "twice")
    first, second = said["children"]
    assert first == second != said["pid"]  # one process, not this one
    assert int((tmp_path / "b").read_text()) == second
    assert said["imported_here"] is False


@pytest.mark.parametrize(
    ("mode", "error", "message"),
    [
        ("refuse", "UserError", "cannot write there"),
        ("fail", "RuntimeError", r"(?s)Traceback.*ValueError: no figure for x"),
        ("raise", "KeyError", "the run failed"),
    ],
)
def test_the_figure_process_raises_here_what_failed_and_ends(
    tmp_path: Path, mode: str, error: str, message: str
) -> None:
    said = _figure_process_says(tmp_path, mode)
    assert said["error"] == error and re.search(message, said["message"]), said
    assert said["children_left"] == 0


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat", encoding="ascii") as stat:  # a zombie is not alive
        return stat.read().rsplit(")", 1)[1].split()[0] != "Z"


def test_the_figure_process_ends_when_its_parent_is_killed(tmp_path: Path) -> None:
    parent = _fresh_figure_process(tmp_path, "wait")
    assert parent.stdout is not None
    child = json.loads(parent.stdout.readline())["child"]
    parent.kill()
    assert parent.wait(timeout=60) == -9
    deadline = time.monotonic() + 10.0
    while _alive(child) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(child), f"figure process {child} outlived its parent"
