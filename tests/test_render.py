"""Figures drawn in forked children: every file written, failures raised in the parent."""

from __future__ import annotations

import os
import threading
from pathlib import Path

import pytest

from hexavoid.errors import UserError
from hexavoid.plots.render import render


def _write_pid(path: Path) -> None:
    path.write_text(str(os.getpid()))


def _fail(path: Path) -> None:
    raise ValueError(f"no figure for {path.name}")


def test_every_job_is_drawn_and_all_but_the_last_elsewhere(tmp_path: Path) -> None:
    paths = [tmp_path / f"{k}.txt" for k in range(3)]
    assert render([(_write_pid, p) for p in paths]) == paths
    pids = [int(p.read_text()) for p in paths]
    assert pids[-1] == os.getpid()
    assert len(set(pids)) == 3


def test_a_failing_child_raises_here_with_its_traceback(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError, match="ValueError: no figure for a.txt"):
        render([(_fail, tmp_path / "a.txt"), (_write_pid, tmp_path / "b.txt")])
    assert (tmp_path / "b.txt").exists()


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
