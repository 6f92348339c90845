"""Drawing several figures at once: each in a forked child process, on all cores.

matplotlib draws on one core, and a run's figures take longer than the run itself. Where
the platform forks, :func:`render` draws every figure but the last in a child process that
inherits the data (nothing is pickled), and the last one here; elsewhere it draws them in turn.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Sequence
from pathlib import Path

__all__ = ["render"]

Draw = Callable[[Path], object]  # draws one figure and writes it to the given path


def render(jobs: Sequence[tuple[Draw, Path]]) -> list[Path]:
    """Draw every ``(draw, path)`` job, concurrently where possible; returns the paths.
    A job that fails raises RuntimeError here (a child's traceback is on stderr)."""
    if len(jobs) > 1 and "fork" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("fork")
        children = [ctx.Process(target=draw, args=(path,)) for draw, path in jobs[:-1]]
        for child in children:
            child.start()
        draw, path = jobs[-1]
        draw(path)
        for child in children:
            child.join()
        failed = [str(path) for child, (_, path) in zip(children, jobs, strict=False)
                  if child.exitcode != 0]  # fmt: skip
        if failed:
            raise RuntimeError(f"drawing failed: {', '.join(failed)}")
    else:
        for draw, path in jobs:
            draw(path)
    return [path for _, path in jobs]
