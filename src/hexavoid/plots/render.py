"""Drawing several figures at once: each in a forked child process, on all cores.

matplotlib draws on one core, and a run's figures take longer than the run itself. Where the
platform forks and this process runs no other thread, :func:`render` draws every figure but
the last in a child process that inherits the data (nothing is pickled), and the last one
here; elsewhere it draws them in turn.
"""

from __future__ import annotations

import multiprocessing
import threading
import traceback
from collections.abc import Callable, Sequence
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from pathlib import Path

from hexavoid.errors import UserError

__all__ = ["render"]

Draw = Callable[[Path], object]  # draws one figure and writes it to the given path


def render(jobs: Sequence[tuple[Draw, Path]]) -> list[Path]:
    """Draw every ``(draw, path)`` job, concurrently where possible; returns the paths.

    A figure that cannot be written raises :class:`~hexavoid.errors.UserError`; any other
    failure of a child raises RuntimeError with the child's traceback.
    """
    if len(jobs) < 2 or not _can_fork():
        for draw, path in jobs:
            _draw(draw, path)
        return [path for _, path in jobs]
    ctx = multiprocessing.get_context("fork")
    children = []
    for draw, path in jobs[:-1]:
        receive, send = ctx.Pipe(duplex=False)
        child = ctx.Process(target=_draw_in_child, args=(draw, path, send))
        child.start()
        send.close()
        children.append((child, receive))
    try:
        _draw(*jobs[-1])
    finally:  # every child is waited for, whatever happened here
        failures = [_outcome(child, receive) for child, receive in children]
    for kind, message in filter(None, failures):
        raise UserError(message) if kind == "user" else RuntimeError(message)
    return [path for _, path in jobs]


def _can_fork() -> bool:
    """Forking is safe here: the platform forks and this process runs no other thread (a
    thread's lock held at the fork, a Dask client's say, would stay held in the child)."""
    return "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1


def _outcome(child: BaseProcess, receive: Connection) -> tuple[str, str] | None:
    """What the child sent (see :func:`_draw_in_child`), once it has ended."""
    try:
        outcome: tuple[str, str] | None = receive.recv()
    except EOFError:
        outcome = ("bug", f"the process drawing a figure died (exit code {child.exitcode})")
    child.join()
    return outcome


def _draw(draw: Draw, path: Path) -> None:
    try:
        draw(path)
    except OSError as err:
        raise UserError(f"{path.parent}: cannot write ({err.strerror or err})") from None


def _draw_in_child(draw: Draw, path: Path, send: Connection) -> None:
    """Run in the child: sends None when done, else ``(kind, message)`` for the parent to
    raise."""
    try:
        _draw(draw, path)
    except UserError as err:
        send.send(("user", str(err)))
    except Exception:  # reported to the parent, which raises it
        send.send(("bug", traceback.format_exc()))
    else:
        send.send(None)
