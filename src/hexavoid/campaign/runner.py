"""``run_campaign``: draw, fly and store a campaign on local processes or a Dask cluster.

Both run through one code path: a ``concurrent.futures.Executor`` (a process pool, or a Dask
client's executor) receives batches of scenario indices and returns their rows. Batches are
sized from the measured cost of the runs to take about ``TARGET_BATCH_S`` each, so the task
overhead stays small at millions of scenarios, and at most two per worker are in flight, so
memory stays flat. Each finished batch is written at once; a re-run resumes from the store.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from hexavoid.campaign.pool import local_pool
from hexavoid.campaign.progress import Progress
from hexavoid.campaign.spec import CampaignSpec, load_campaign_spec
from hexavoid.campaign.store import CampaignStore
from hexavoid.errors import UserError
from hexavoid.forking import usable_cores

__all__ = ["run_campaign", "TARGET_BATCH_S"]

TARGET_BATCH_S = 1.0  # wall time one batch should take on one worker
_MIN_COST_S = 1e-3  # floor of the per-scenario cost estimate (excluded draws cost ~nothing)


@contextlib.contextmanager
def _executor(workers: int | None, scheduler: str | None) -> Iterator[tuple[Executor, int]]:
    """The executor and its number of parallel slots."""
    if scheduler is None:
        n = workers or usable_cores()
        with local_pool(n) as pool:
            yield pool, n
        return
    from distributed import Client

    from hexavoid.sim.warmup import warm_up

    try:
        client = Client(scheduler, timeout="10s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as err:
        raise UserError(f"--scheduler {scheduler}: cannot connect ({err})") from None
    with client:
        slots = sum(client.nthreads().values())
        if slots == 0:
            raise UserError(f"--scheduler {scheduler}: the cluster has no workers")
        warm_up()  # fills the on-disk cache that workers on this machine then load
        yield client.get_executor(pure=False), slots


def _run_batch(spec: CampaignSpec, seed: int, indices: list[int]) -> pa.Table:
    """:func:`hexavoid.campaign.batch.run_batch`, imported where it runs: with a Dask
    cluster this process never needs the compiled kernels."""
    from hexavoid.campaign.batch import run_batch

    return run_batch(spec, seed, indices)


def _execute(
    spec: CampaignSpec, seed: int, missing: np.ndarray, store: CampaignStore,
    executor: Executor, slots: int, batch_size: int | None, progress: Progress,
) -> None:  # fmt: skip
    """Run the scenarios ``missing`` (sorted indices) and store each batch as it finishes."""
    cost_s = math.inf  # estimated seconds per scenario on one worker; first batches are 1
    pos = 0
    pending: dict[Future[pa.Table], int] = {}
    try:
        while pos < missing.size or pending:
            while pos < missing.size and len(pending) < 2 * slots:
                if batch_size:
                    size = batch_size
                else:  # ~TARGET_BATCH_S each, but enough batches left for every slot
                    share = math.ceil((missing.size - pos) / slots)
                    size = max(1, min(math.ceil(TARGET_BATCH_S / cost_s), share))
                chunk = missing[pos : pos + size].tolist()
                pending[executor.submit(_run_batch, spec, seed, chunk)] = len(chunk)
                pos += len(chunk)
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                count = pending.pop(fut)
                table = fut.result()
                store.write_batch(table)
                progress.update(count)
                spent = float(np.nansum(table.column("wall_time_s").to_numpy()))
                measured = max(spent / count, _MIN_COST_S)
                cost_s = measured if math.isinf(cost_s) else 0.7 * cost_s + 0.3 * measured
    except BaseException:
        for fut in pending:
            fut.cancel()
        raise


def run_campaign(
    spec: CampaignSpec | str | Path, *, n: int | None = None, seed: int | None = None,
    workers: int | None = None, scheduler: str | None = None, out: Path, force: bool = False,
    progress: bool = True, batch_size: int | None = None, restart_other_code: bool = False,
) -> dict[str, Any]:  # fmt: skip
    """Run (or resume) a campaign into the folder ``out``; returns the summary it wrote.

    ``spec``: a :class:`CampaignSpec`, a TOML file or a built-in name (``sim3``). ``n`` and
    ``seed`` default to the spec's. ``workers``: local processes (default all cores);
    ``scheduler``: the address of a running Dask scheduler to use instead. ``batch_size``:
    scenarios per task (default: sized from the measured cost). Scenarios already in ``out``
    are kept, unless other hexavoid code wrote them (refused, or with ``restart_other_code``
    cleared); ``force`` clears ``out``'s campaign files first.
    """
    wall0 = time.perf_counter()
    if not isinstance(spec, CampaignSpec):
        spec = load_campaign_spec(spec)
    n = spec.n_scenarios if n is None else n
    seed = spec.seed if seed is None else seed
    for flag, value, low in (("--n", n, 1), ("--seed", seed, 0), ("--workers", workers, 1),
                             ("--batch-size", batch_size, 1)):  # fmt: skip
        if value is not None and (isinstance(value, bool) or value < low):
            raise UserError(f"{flag} {value}: must be an integer >= {low}")
    if workers is not None and scheduler is not None:
        raise UserError("--workers and --scheduler: give one (a cluster brings its own workers)")
    store = CampaignStore.open(out, spec, seed, force=force,
                               restart_other_code=restart_other_code)  # fmt: skip
    missing = np.setdiff1d(np.arange(n), store.done_indices())
    n_resumed = n - int(missing.size)
    if missing.size:
        with _executor(workers, scheduler) as (executor, slots):
            with Progress(spec.name, n, n_resumed, enabled=progress) as bar:
                _execute(spec, seed, missing, store, executor, slots, batch_size, bar)
    from hexavoid.campaign.summary import SUMMARY_COLUMNS, summarise  # not on the start's path

    table = store.read(SUMMARY_COLUMNS, n)
    summary = summarise(table, spec, seed=seed, n=n, wall_time_s=time.perf_counter() - wall0,
                        n_resumed=n_resumed)  # fmt: skip
    store.write_json("summary.json", summary)
    return summary
