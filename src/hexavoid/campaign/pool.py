"""The local worker pool: processes forked from one server that preloads the batch code.

The server (multiprocessing's fork server) imports :mod:`hexavoid.campaign.preload`, which
loads the compiled kernels, and every worker forks from it: nothing is imported or loaded per
worker, and this process, which may run threads, is never forked. :func:`start_server` starts
the server early, so that its imports overlap this process's own start-up.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import forkserver

__all__ = ["start_server", "local_pool"]

_PRELOAD = ["hexavoid.campaign.preload"]


def _context() -> multiprocessing.context.BaseContext:
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(_PRELOAD)
    return ctx


def start_server() -> None:
    """Start the fork server now (it imports and loads the kernels in the background)."""
    _context()
    forkserver.ensure_running()


def local_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes forked from the (started or new) server."""
    return ProcessPoolExecutor(max_workers=workers, mp_context=_context())
