"""The local worker pool: processes forked from one server that preloads the batch code.

The server (multiprocessing's fork server) imports :mod:`hexavoid.campaign.preload`, which
loads the compiled kernels, and every worker forks from it: nothing is imported or loaded per
worker, and this process, which may run threads, is never forked. The server starts with the
pool's first task, after the campaign's inputs are checked: a refused campaign starts nothing.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

__all__ = ["local_pool"]


def local_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes forked from the (running or new) server."""
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["hexavoid.campaign.preload"])
    return ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
