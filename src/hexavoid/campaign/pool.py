"""The local worker pool: processes forked with the batch code imported and the compiled
kernels loaded, so that nothing is imported or loaded per worker.

Where this process may fork (:func:`hexavoid.forking.can_fork`, as in the command line) the
workers fork from it, after it loads the kernels; elsewhere (a notebook, a process with a Dask
client) they fork from multiprocessing's fork server, which imports
:mod:`hexavoid.campaign.preload`. Forking from here saves the server's start, about 0.5 s of a
500-scenario campaign. Either starts with the pool, after the campaign's inputs are checked:
a refused campaign starts nothing.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

from hexavoid.forking import can_fork

__all__ = ["local_pool"]


def local_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes that start with the kernels loaded (see the module)."""
    if can_fork():
        from hexavoid.campaign import batch  # noqa: F401  (what the workers run)
        from hexavoid.sim.warmup import warm_up

        warm_up()
        return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork"))
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["hexavoid.campaign.preload"])
    return ProcessPoolExecutor(workers, mp_context=ctx)
