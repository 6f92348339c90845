"""Stand-ins for plotting functions, for the tests of :mod:`hexavoid.plots.render`: importable
by name, as :func:`~hexavoid.plots.render.figure_process` needs."""

from __future__ import annotations

import os
from pathlib import Path

from hexavoid.errors import UserError


def write_pid(path: Path) -> int:
    """Writes this process's id to ``path`` and returns it."""
    path.write_text(str(os.getpid()))
    return os.getpid()


def fail(path: Path) -> None:
    raise ValueError(f"no figure for {path.name}")


def refuse(path: Path) -> None:
    raise UserError(f"{path}: cannot write there")
