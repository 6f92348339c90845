"""Whether this process may fork a child that goes on running Python, and on how many cores."""

from __future__ import annotations

import multiprocessing
import os
import threading

__all__ = ["can_fork", "usable_cores"]


def usable_cores() -> int:
    """The cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def can_fork() -> bool:
    """The platform forks and this process runs no other thread: a lock that another thread
    held at the fork (a Dask client's, say) would stay held in the child for ever."""
    return "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1
