"""Where a campaign's batches run, and what happens when a worker dies.

One code path for both backends: a ``concurrent.futures.Executor`` (a local process pool, or
a Dask client's executor) receives batches of scenario indices and returns their rows.
Batches are sized from the measured cost of the runs to take about ``TARGET_BATCH_S`` each,
and at most two per slot are in flight, so memory stays flat. Each finished batch is stored
at once.

A local worker that dies (the kernel's OOM killer, a signal) breaks the whole pool: every
batch in flight fails with it and no one can tell whose worker died. The pool is replaced,
and those batches are flown again one at a time ("suspects"), so the one that kills its
worker again is known: it is split in two until a single scenario is left, which is then
recorded as failed; the others' rows are as if nothing had happened. On Dask, whose
scheduler retries a task whose worker died, a task that killed workers too often
(``KilledWorker``) is split the same way.

Every contact with a Dask scheduler runs under a deadline (distributed's own connect waits
for ever for a peer that accepts and never answers its handshake).
"""

from __future__ import annotations

import math
import sys
import threading
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pyarrow as pa

from hexavoid.campaign.pool import local_pool
from hexavoid.campaign.progress import Progress
from hexavoid.campaign.spec import CampaignSpec
from hexavoid.campaign.store import SCHEMA, CampaignStore
from hexavoid.errors import UserError

__all__ = ["Backend", "local_backend", "dask_backend", "execute", "TARGET_BATCH_S",
           "SCHEDULER_TIMEOUT_S", "WORKER_DIED"]  # fmt: skip

TARGET_BATCH_S = 1.0  # wall time one batch should take on one worker
SCHEDULER_TIMEOUT_S = 20.0  # connecting to a Dask scheduler and its handshake, at most
WORKER_DIED = "WorkerDied: the worker process flying this scenario died (killed or crashed)"
_MIN_COST_S = 1e-3  # floor of the per-scenario cost estimate (excluded draws cost ~nothing)


@dataclass
class Backend:
    """An executor with ``slots`` parallel workers. ``renew`` replaces a broken pool (local
    only); ``died`` are the errors that mean a batch killed its worker (Dask's
    ``KilledWorker``)."""

    executor: Executor
    slots: int
    renew: Callable[[], Executor] | None = None
    died: tuple[type[BaseException], ...] = field(default=())


def _run_batch(spec: CampaignSpec, seed: int, indices: list[int], plugin: Any = None) -> pa.Table:
    """:func:`hexavoid.campaign.batch.run_batch`, imported where it runs: with a Dask
    cluster this process never needs the compiled kernels."""
    from hexavoid.campaign.batch import run_batch

    return run_batch(spec, seed, indices, plugin)


@contextmanager
def local_backend(workers: int) -> Iterator[Backend]:
    """``workers`` local processes (:func:`hexavoid.campaign.pool.local_pool`)."""
    backend = Backend(local_pool(workers), workers)

    def renew() -> Executor:
        backend.executor.shutdown(wait=True, cancel_futures=True)
        backend.executor = local_pool(workers)
        return backend.executor

    backend.renew = renew
    try:
        yield backend
    finally:
        backend.executor.shutdown(wait=True, cancel_futures=True)


def _within(seconds: float, what: str, fn: Any) -> Any:
    """``fn()`` in a daemon thread, or UserError naming ``what`` past ``seconds``."""
    box: dict[str, Any] = {}

    def call() -> None:
        try:
            box["value"] = fn()
        except BaseException as err:  # noqa: BLE001 - handed to the caller below
            box["error"] = err

    thread = threading.Thread(target=call, name="hexavoid-scheduler", daemon=True)
    thread.start()
    thread.join(seconds)
    if thread.is_alive():
        raise UserError(f"{what}: no answer within {seconds:.0f} s (is it a Dask scheduler?)")
    if "error" in box:
        err = box["error"]
        raise UserError(f"{what}: cannot connect ({type(err).__name__}: {err})") from None
    return box["value"]


def ship_by_value(plugin: Any) -> None:
    """Pickle the module of ``plugin`` (a :class:`~hexavoid.guidance.plugin.Plugin`) by value
    for Dask's workers, which may not have it: what it imports they must have."""
    import cloudpickle

    source = plugin.source
    module = sys.modules.get((source if isinstance(source, type) else type(source)).__module__)
    if module is not None and module.__name__ != "__main__" and not module.__name__.startswith(
            "hexavoid."):  # fmt: skip
        cloudpickle.register_pickle_by_value(module)


@contextmanager
def dask_backend(scheduler: str) -> Iterator[Backend]:
    """The workers of the Dask scheduler at ``scheduler``."""
    from distributed import Client
    from distributed.scheduler import KilledWorker

    from hexavoid.sim.warmup import warm_up

    what = f"--scheduler {scheduler}"

    def connect() -> tuple[Any, int]:
        client = Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT_S}s", set_as_default=False)
        return client, sum(client.nthreads().values())

    client, slots = _within(SCHEDULER_TIMEOUT_S, what, connect)
    with client:
        if slots == 0:
            raise UserError(f"{what}: the cluster has no workers")
        warm_up()  # fills the on-disk cache that workers on this machine then load
        yield Backend(client.get_executor(pure=False), slots, died=(KilledWorker,))


def _failed_table(spec: CampaignSpec, index: int) -> pa.Table:
    from hexavoid.campaign.batch import error_rows

    return pa.Table.from_pylist(error_rows(spec, index, WORKER_DIED), schema=SCHEMA)


def execute(
    spec: CampaignSpec, seed: int, missing: np.ndarray, store: CampaignStore,
    backend: Backend, batch_size: int | None, progress: Progress, fly: Any = _run_batch,
    plugin: Any = None,
) -> None:  # fmt: skip
    """Fly the scenarios ``missing`` (sorted indices) and store each batch as it finishes.
    ``fly(spec, seed, indices)`` makes a batch's table in a worker (``run_batch``); with a
    ``plugin``, ``fly(spec, seed, indices, plugin)`` (pickled with each batch)."""
    cost_s = math.inf  # estimated seconds per scenario on one worker; first batches are 1
    pos = 0
    pending: dict[Future[pa.Table], tuple[list[int], bool]] = {}  # chunk, flown alone
    suspects: deque[list[int]] = deque()

    def submit(chunk: list[int], alone: bool) -> None:
        try:
            extra = () if plugin is None else (plugin,)
            pending[backend.executor.submit(fly, spec, seed, chunk, *extra)] = (chunk, alone)
        except BrokenProcessPool:  # it broke before this batch reached it
            suspects.appendleft(chunk) if alone else suspects.append(chunk)
            raise

    def store_table(table: pa.Table, count: int) -> None:
        nonlocal cost_s
        store.write_batch(table)
        progress.update(count)
        spent = float(np.nansum(table.column("wall_time_s").to_numpy(zero_copy_only=False)))
        measured = max(spent / count, _MIN_COST_S)
        cost_s = measured if math.isinf(cost_s) else 0.7 * cost_s + 0.3 * measured

    def killed_its_worker(chunk: list[int]) -> None:
        if len(chunk) == 1:
            store_table(_failed_table(spec, chunk[0]), 1)
        else:
            half = len(chunk) // 2
            suspects.extendleft([chunk[half:], chunk[:half]])

    try:
        while pos < missing.size or pending or suspects:
            broke = False
            try:
                if suspects and not pending:
                    submit(suspects.popleft(), alone=True)
                while not suspects and pos < missing.size and len(pending) < 2 * backend.slots:
                    if batch_size:
                        size = batch_size
                    else:  # ~TARGET_BATCH_S each, but enough batches left for every slot
                        share = math.ceil((missing.size - pos) / backend.slots)
                        size = max(1, min(math.ceil(TARGET_BATCH_S / cost_s), share))
                    chunk = missing[pos : pos + size].tolist()
                    pos += len(chunk)
                    submit(chunk, alone=False)
            except BrokenProcessPool:
                broke = True
            finished = set() if broke else wait(pending, return_when=FIRST_COMPLETED)[0]
            for fut in finished:
                chunk, alone = pending.pop(fut)
                try:
                    table = fut.result()
                except BrokenProcessPool:
                    broke = True
                    if alone:
                        killed_its_worker(chunk)
                    else:
                        suspects.append(chunk)
                except backend.died:
                    killed_its_worker(chunk)
                else:
                    store_table(table, len(chunk))
            if broke:  # every other batch in flight went down with the pool
                wait(pending)
                for fut, (chunk, _alone) in list(pending.items()):
                    del pending[fut]
                    if fut.exception() is None:
                        store_table(fut.result(), len(chunk))
                    else:
                        suspects.append(chunk)
                assert backend.renew is not None  # only a local pool breaks
                backend.renew()
    except BaseException:
        for fut in pending:
            fut.cancel()
        raise
