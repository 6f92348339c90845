"""Whether this process may fork a child that goes on running Python."""

from __future__ import annotations

import multiprocessing
import threading

__all__ = ["can_fork"]


def can_fork() -> bool:
    """The platform forks and this process runs no other thread: a lock that another thread
    held at the fork (a Dask client's, say) would stay held in the child for ever."""
    return "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1
