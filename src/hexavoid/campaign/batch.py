"""One unit of campaign work: a batch of scenario indices -> their rows, as a pyarrow table.

This is the function that executors run (local processes or Dask workers): it depends only
on its arguments, so a scenario's row is the same wherever and with whatever it is batched.
A scenario that raises is recorded with its error; the rest of the batch goes on. So is a
plugin's (``spec.plugin``, flown by the object ``plugin``): ``"PluginError: <its message>"``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
import pyarrow as pa

from hexavoid.campaign.bound import encounter_bound
from hexavoid.campaign.montecarlo import Encounter, encounter_scenario, scenario_encounter
from hexavoid.campaign.spec import CampaignSpec
from hexavoid.campaign.store import SCHEMA
from hexavoid.guidance.contract import PluginError
from hexavoid.guidance.registry import NONE
from hexavoid.sim.inputs import Nominal, Sighting, sighting_key
from hexavoid.sim.loop import nominal_flight, simulate_sighted
from hexavoid.sim.result import SimResult

__all__ = ["run_batch", "scenario_rows", "error_rows"]

# Fields of a run's summary copied into its row unchanged.
_OUTCOME = (
    "min_separation_m", "min_separation_time_s", "collided", "margin_violated", "exit_status",
    "first_detection_time_s", "goal_reached_time_s", "max_speed_mps", "duration_s",
)  # fmt: skip


def _describe(err: BaseException) -> str:
    return f"{type(err).__name__}: {err}"


def error_rows(spec: CampaignSpec, index: int, error: str) -> list[dict[str, Any]]:
    """The rows of scenario ``index`` when it could not be flown at all: ``error`` says why."""
    return [{"index": index, "algorithm": a, "excluded": False, "error": error}
            for a in spec.flown]  # fmt: skip


def _obstacle_fields(o: Encounter) -> dict[str, Any]:
    rx, ry, rz = o.r0_ned
    vx, vy, vz = o.v0_ned
    ax, ay, az = o.a_ned
    return {
        "radius_m": o.radius_m, "obs_x0_ned_m": rx, "obs_y0_ned_m": ry, "obs_z0_ned_m": rz,
        "obs_vx0_ned_mps": vx, "obs_vy0_ned_mps": vy, "obs_vz0_ned_mps": vz,
        "obs_ax_ned_mps2": ax, "obs_ay_ned_mps2": ay, "obs_az_ned_mps2": az,
    }  # fmt: skip


def _draw_fields(enc: Encounter) -> dict[str, Any]:
    obstacles = [_obstacle_fields(o) for o in enc.obstacles]
    return {
        "excluded": enc.excluded, "rejected_draws": sum(o.rejected_draws for o in enc.obstacles),
        "l_p_m": enc.l_p_m,
        "t_go_s": enc.t_go_s, "v_o_mps": enc.v_o_mps, "a_o_mps2": enc.a_o_mps2,
        "theta_p_rad": enc.theta_p_rad, "varphi_p_rad": enc.varphi_p_rad,
        **obstacles[0], "n_obstacles": len(obstacles), "obstacles": obstacles,
    }  # fmt: skip


def scenario_rows(
    spec: CampaignSpec, seed: int, index: int, nominal: Nominal | None = None,
    plugin: Any = None,
) -> list[dict[str, Any]]:  # fmt: skip
    """The rows of scenario ``index``, one per algorithm, all on the same encounter;
    ``nominal``, the :func:`~hexavoid.sim.loop.nominal_flight` of ``spec.base``, saves time,
    as does the sighting of its first run, given to the others. ``plugin`` flies the row
    of ``spec.plugin`` (:func:`~hexavoid.guidance.plugin.as_plugin`), measuring as ``none``."""
    try:
        enc = scenario_encounter(spec, seed, index)
    except Exception as err:  # recorded with its error (e.g. an overflow); the campaign goes on
        return error_rows(spec, index, _describe(err))
    rows = {a: {"index": index, "algorithm": a, **_draw_fields(enc)} for a in spec.flown}
    if enc.excluded:
        return list(rows.values())
    # the run that never avoids first: every other run sees what it saw until it avoids, if it
    # measures as that run did (sighting_key); a run that measures otherwise (robust) keeps
    # its own sighting for the runs that measure as it does
    sightings: list[Sighting] = []
    sighting: Sighting | None = None  # the first run's, for the bound's flight by none
    unavoided: SimResult | None = None  # the run by none, which the bound starts from
    for algo in sorted(spec.flown, key=lambda a: a != NONE):
        row = rows[algo]
        wall0 = time.perf_counter()
        try:
            by_plugin = algo == spec.plugin
            if by_plugin and plugin is None:
                raise PluginError(f"{algo}: the campaign was not given its plugin")
            sc = encounter_scenario(spec, index, enc, NONE if by_plugin else algo)
            key = sighting_key(sc)
            fits = next((s for s in sightings if s.depends_on == key), None)
            result, seen = simulate_sighted(sc, nominal, fits, plugin if by_plugin else None)
            outcome = {k: result.summary[k] for k in _OUTCOME}
            outcome["obstacles"] = [{**o, **of} for o, of in zip(
                row["obstacles"], result.obstacles, strict=True)]  # fmt: skip
            outcome["tracking"] = result.tracking
            outcome["separation_m"] = result.trace["separation_m"][:: spec.series_stride].astype(
                np.float32
            )
        except Exception as err:  # recorded with its error; the campaign goes on
            row["error"] = _describe(err)
        else:
            if fits is None:
                sightings.append(seen)
            sighting = seen if sighting is None else sighting
            unavoided = result if algo == NONE else unavoided
            row.update(outcome)
        row["wall_time_s"] = time.perf_counter() - wall0
    if spec.bound:
        bound: dict[str, Any]
        try:
            bound = _bound_fields(spec, index, enc, nominal, sighting, unavoided)
        except Exception as err:  # the campaign asked for it: the scenario failed
            bound = {"error": f"bound: {_describe(err)}"}
        for row in rows.values():
            row.update(bound)
    return list(rows.values())


def _bound_fields(
    spec: CampaignSpec, index: int, enc: Encounter, nominal: Nominal | None,
    sighting: Sighting | None, unavoided: SimResult | None,
) -> dict[str, float]:  # fmt: skip
    """The encounter's avoidability bound (:mod:`hexavoid.campaign.bound`), from its run by
    ``none`` (``unavoided``; flown here when the campaign does not fly ``none``)."""
    sc = encounter_scenario(spec, index, enc, NONE)
    if unavoided is None:
        if sighting is not None and sighting.depends_on != sighting_key(sc):
            sighting = None  # measured by another model (robust's): fly it unsighted
        unavoided = simulate_sighted(sc, nominal, sighting)[0]
    b = encounter_bound(sc, unavoided)
    return {"bound_min_separation_m": b.min_separation_m, "bound_slack_s": b.slack_s}


def run_batch(
    spec: CampaignSpec, seed: int, indices: Sequence[int], plugin: Any = None
) -> pa.Table:
    """The rows of every scenario in ``indices``, in :data:`~hexavoid.campaign.store.SCHEMA`;
    ``plugin`` flies ``spec.plugin``'s rows."""
    try:
        nominal: Nominal | None = nominal_flight(spec.base)
    except Exception:  # noqa: BLE001 - then every run raises too, and its row says why
        nominal = None
    rows = [row for index in indices
            for row in scenario_rows(spec, seed, int(index), nominal, plugin)]  # fmt: skip
    return pa.Table.from_pylist(rows, schema=SCHEMA)
