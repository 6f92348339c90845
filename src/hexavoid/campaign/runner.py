"""``run_campaign``: draw, fly and store a campaign on local processes or a Dask cluster.

The folder is held by one writer for the campaign's life (:func:`hexavoid.outdir.writer_lock`);
its store is checked before anything is flown (:mod:`hexavoid.campaign.store`), the batches
run through :mod:`hexavoid.campaign.dispatch`, and the summary is computed from the checked
rows.
"""

from __future__ import annotations

import pickle
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from hexavoid.campaign.dispatch import dask_backend, execute, local_backend, ship_by_value
from hexavoid.campaign.progress import Progress
from hexavoid.campaign.spec import MAX_SCENARIOS, MAX_SEED, CampaignSpec, load_campaign_spec
from hexavoid.campaign.store import SCHEMA, CampaignStore
from hexavoid.errors import UserError, elide
from hexavoid.forking import usable_cores
from hexavoid.guidance.plugin import Plugin, as_plugin
from hexavoid.outdir import writer_lock

if TYPE_CHECKING:
    import pyarrow as pa

__all__ = ["run_campaign", "CampaignResult", "max_workers", "MAX_WORKERS_PER_CORE",
           "MAX_BATCH_SIZE"]  # fmt: skip

MAX_WORKERS_PER_CORE = 4  # --workers above this many per usable core is refused
MAX_BATCH_SIZE = 10**6  # --batch-size (--n and --seed: the spec's ranges)


class CampaignResult(dict[str, Any]):
    """What :func:`run_campaign` returns: the summary it wrote (``summary.json``, this dict's
    items), its :class:`~hexavoid.campaign.store.CampaignStore` (``.store``) and the rows
    (:meth:`runs`)."""

    def __init__(self, summary: dict[str, Any], store: CampaignStore) -> None:
        super().__init__(summary)
        self.store = store

    def runs(self, columns: list[str] | None = None) -> pa.Table:
        """The campaign's rows (``runs.parquet``, checked against its ledger): one per
        scenario and algorithm, sorted by algorithm and index; ``index``, ``algorithm`` and
        the named columns of docs/campaigns.md (all when ``columns`` is None) in their units;
        ``.to_pandas()`` makes it a frame. ValueError for a name no row has."""
        if isinstance(columns, str) or (columns is not None and not all(
                isinstance(c, str) for c in columns)):  # fmt: skip
            raise ValueError(f"columns {columns!r}: a list of column names, or None")
        unknown = [c for c in columns or [] if c not in SCHEMA.names]
        if unknown:
            raise ValueError(f"columns: no column {unknown[0]!r} (docs/campaigns.md lists them)")
        n = int(self["n_scenarios"])
        return self.store.read(SCHEMA.names if columns is None else list(columns), n)


def _check_shippable(plugin: Plugin, scheduler: str | None) -> None:
    """Refuse (:class:`UserError`) a plugin the workers cannot be sent: local processes
    get it pickled, a Dask cluster cloudpickled (its module by value)."""
    try:
        if scheduler is None:
            pickle.dumps(plugin)
        else:
            import cloudpickle

            cloudpickle.dumps(plugin)
    except Exception as err:
        raise UserError(f"--plugin {plugin.name}: cannot be sent to the workers "
                        f"({type(err).__name__}: {elide(str(err))})") from None  # fmt: skip


def max_workers() -> int:
    """The most local workers a campaign may ask for: MAX_WORKERS_PER_CORE a usable core."""
    return MAX_WORKERS_PER_CORE * usable_cores()


def run_campaign(
    spec: CampaignSpec | str | Path, *, n: int | None = None, seed: int | None = None,
    workers: int | None = None, scheduler: str | None = None, out: Path, force: bool = False,
    progress: bool = True, batch_size: int | None = None, restart_other_code: bool = False,
    repair: bool = False, plugin: Any = None,
) -> CampaignResult:  # fmt: skip
    """Run (or resume) a campaign into the folder ``out``; returns the summary it wrote, with
    the store (:class:`CampaignResult`).

    ``spec``: a :class:`CampaignSpec`, a TOML file or a built-in name (``sim3``). ``n`` and
    ``seed`` default to the spec's. ``workers``: local processes (default all cores);
    ``scheduler``: the address of a running Dask scheduler to use instead. ``batch_size``:
    scenarios per task (default: sized from the measured cost). Scenarios already in ``out``
    are kept, unless other hexavoid code wrote them (refused, or with ``restart_other_code``
    cleared); ``force`` deletes what hexavoid wrote in ``out`` first; ``repair`` sets aside
    the batch files that fail the store's check and flies their scenarios again. ``plugin``
    (a class, an instance or ``load_plugin("package.module:Class")``; ``docs/plugins.md``)
    is flown beside the spec's algorithms on the same encounters, under its name; a run in
    which it raises is a failed row with its error. Refused (:class:`UserError`) while
    another process writes to ``out``.
    """
    wall0 = time.perf_counter()
    if not isinstance(spec, CampaignSpec):
        spec = load_campaign_spec(spec)
    n = spec.n_scenarios if n is None else n
    seed = spec.seed if seed is None else seed
    for flag, value, low, high in (("--n", n, 1, MAX_SCENARIOS), ("--seed", seed, 0, MAX_SEED),
                                   ("--workers", workers, 1, max_workers()),
                                   ("--batch-size", batch_size, 1, MAX_BATCH_SIZE)):  # fmt: skip
        if value is not None and (isinstance(value, bool) or not low <= value <= high):
            raise UserError(f"{flag} {value}: must be an integer from {low} to {high}")
    if spec.encounters is not None and n > spec.encounters.n_encounters:
        raise UserError(f"--n {n}: the encounter table {elide(spec.encounters.file)} holds only "
                        f"{spec.encounters.n_encounters} encounters")  # fmt: skip
    if plugin is not None:
        plugin = as_plugin(plugin)  # refuses a registered algorithm's name
        if plugin.name in spec.algorithms:
            raise UserError(f"--plugin: its name {plugin.name!r} is an algorithm's already; "
                            "give the class a name attribute of its own")  # fmt: skip
        spec = spec.model_copy(update={"plugin": plugin.name})
        if scheduler is not None:
            ship_by_value(plugin)
        _check_shippable(plugin, scheduler)
    if workers is not None and scheduler is not None:
        raise UserError("--workers and --scheduler: give one (a cluster brings its own workers)")
    with writer_lock(out, "campaign"):
        store = CampaignStore.open(out, spec, seed, force=force, repair=repair,
                                   restart_other_code=restart_other_code)  # fmt: skip
        missing = np.setdiff1d(np.arange(n), store.done_indices())
        n_resumed = n - int(missing.size)
        slots = 0
        if missing.size:
            backend = (
                dask_backend(scheduler)
                if scheduler is not None
                else local_backend(min(workers or usable_cores(), int(missing.size)))
            )
            with backend as b, Progress(spec.name, n, n_resumed, enabled=progress) as bar:
                slots = b.slots
                execute(spec, seed, missing, store, b, batch_size, bar, plugin=plugin)
        from hexavoid.campaign.summary import SUMMARY_COLUMNS, summarise  # not on the start's path

        table = store.read(SUMMARY_COLUMNS, n)
        summary = summarise(table, spec, seed=seed, n=n, wall_time_s=time.perf_counter() - wall0,
                            n_resumed=n_resumed)  # fmt: skip
        summary["workers"] = slots  # parallel slots that flew this call's scenarios
        summary["set_aside"] = [{"file": p.name, "reason": p.reason} for p in store.set_aside]
        store.write_json("summary.json", summary)
    return CampaignResult(summary, store)
