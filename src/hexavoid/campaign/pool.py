"""The local worker pool: processes forked with the batch code imported and the compiled
kernels loaded, so that nothing is imported or loaded per worker.

Where this process may fork (:func:`hexavoid.forking.can_fork`, as in the command line) the
workers fork from it, after it loads the kernels; elsewhere (a notebook, a process with a Dask
client) they fork from multiprocessing's fork server, which imports
:mod:`hexavoid.campaign.preload`. Forking from here saves the server's start, about 0.5 s of a
500-scenario campaign. Either starts with the pool, after the campaign's inputs are checked:
a refused campaign starts nothing. On Linux a worker ends when the process it forked from
does, even when that one is killed with SIGKILL.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import signal
import sys
from concurrent.futures import ProcessPoolExecutor
from multiprocessing.context import BaseContext

from hexavoid.forking import can_fork

__all__ = ["local_pool", "forks_here"]


def forks_here() -> bool:
    """Whether :func:`local_pool`'s workers fork from this process (else from the server)."""
    return can_fork()


def local_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes that start with the kernels loaded (see the module)."""
    ctx: BaseContext
    if forks_here():
        from hexavoid.campaign import batch  # noqa: F401  (what the workers run)
        from hexavoid.sim.warmup import warm_up

        warm_up()
        ctx = multiprocessing.get_context("fork")
    else:
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["hexavoid.campaign.preload"])
    return ProcessPoolExecutor(workers, mp_context=ctx, initializer=_end_with_parent)


def _end_with_parent() -> None:
    """In a worker, on Linux: the kernel kills it when the process it forked from dies, even
    by SIGKILL (a worker waiting for its next batch would otherwise wait for ever)."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None).prctl(1, signal.SIGKILL)  # 1: PR_SET_PDEATHSIG
