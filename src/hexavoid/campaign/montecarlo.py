"""The encounter generator of Section 6.3 (eqs 26-29), one random stream per scenario.

Scenario ``index`` of a campaign with seed ``seed`` draws from its own stream,
``SeedSequence(seed, spawn_key=(index,))`` - the ``index``-th child that
``SeedSequence(seed).spawn`` would give - so what it draws never depends on worker count,
batch size or order. In ``count = "kept"`` mode an excluded draw is redrawn from the same
stream and counted; in ``"drawn"`` mode the scenario's single draw is kept or excluded.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, replace

import numpy as np

from hexavoid.campaign.spec import CampaignSpec, DrawSpec
from hexavoid.guidance.options import Algorithm
from hexavoid.sensing.lidar import pack_lidar, visible_points
from hexavoid.sim.scenario import ObstacleConfig, Scenario
from hexavoid.vehicle.dynamics import N_STATE

__all__ = ["Encounter", "MAX_DRAWS", "scenario_rng", "draw_encounter", "encounter_scenario"]

MAX_DRAWS = 100_000  # a scenario whose stream yields no kept draw in this many is an error

Vec = tuple[float, float, float]


@dataclass(frozen=True)
class Encounter:
    """One drawn obstacle (NED, SI) and how many draws its stream rejected before it."""

    l_p_m: float
    t_go_s: float
    v_o_mps: float
    a_o_mps2: float
    theta_p_rad: float
    varphi_p_rad: float
    radius_m: float
    r0_ned: Vec
    v0_ned: Vec
    a_ned: Vec
    rejected_draws: int
    excluded: bool  # only in "drawn" mode: the scenario's one draw was excluded


def scenario_rng(seed: int, index: int) -> np.random.Generator:
    """The random stream of scenario ``index``: child ``index`` of ``SeedSequence(seed)``."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))


def _in_fov(target_ned: np.ndarray, view_ned: Vec, yaw_rad: float, lid: np.ndarray) -> bool:
    """Whether ``target_ned`` lies in the LiDAR pyramid of a level UAV at ``view_ned``."""
    x = np.zeros(N_STATE)
    x[0:3] = view_ned
    x[8] = yaw_rad
    return bool(visible_points(target_ned.reshape(1, 3), x, lid).shape[0] == 1)


def _bounds(d: DrawSpec) -> tuple[np.ndarray, np.ndarray]:
    """The low ends and the widths of the six uniform draws of :func:`_draw_once`, in order."""
    ranges = (d.impact_distance_m, d.speed_mps, d.accel_mps2, d.theta_deg, d.varphi_deg,
              d.radius_m)  # fmt: skip
    low = np.array([u.low for u in ranges])
    return low, np.array([u.high for u in ranges]) - low


def _draw_once(
    rng: np.random.Generator, d: DrawSpec, bounds: tuple[np.ndarray, np.ndarray], start: Vec,
    heading: Vec,
) -> tuple[Encounter, Vec]:  # fmt: skip
    """One draw of eqs 26-29 (rejected_draws 0, not excluded) and its impact point."""
    # six draws of rng.uniform(low, high) in order, which is low + (high - low) rng.random():
    # the same numbers (tests/test_campaign_generator.py), in a fifth of the time
    low, width = bounds
    l_p, v_o, a_o, theta_deg, varphi_deg, radius = (low + width * rng.random(6)).tolist()
    theta, varphi = math.radians(theta_deg), math.radians(varphi_deg)
    t_go = l_p / d.avg_speed_mps  # eq 26
    L_p = 0.5 * a_o * t_go**2 + v_o * t_go  # eq 27
    u = (math.sin(theta) * math.cos(varphi), math.sin(theta) * math.sin(varphi),
         math.cos(theta))  # fmt: skip
    r_p = _vec(s + l_p * h for s, h in zip(start, heading, strict=True))
    enc = Encounter(
        l_p_m=l_p, t_go_s=t_go, v_o_mps=v_o, a_o_mps2=a_o, theta_p_rad=theta,
        varphi_p_rad=varphi, radius_m=radius,
        r0_ned=_vec(p + L_p * c for p, c in zip(r_p, u, strict=True)),  # eq 28
        v0_ned=_vec(-v_o * c for c in u), a_ned=_vec(-a_o * c for c in u),  # eq 29
        rejected_draws=0, excluded=False,
    )  # fmt: skip
    return enc, r_p


def _vec(items: Iterable[float]) -> Vec:
    x, y, z = items
    return (x, y, z)


def _excluded(enc: Encounter, r_p: Vec, spec: CampaignSpec, lid: np.ndarray) -> bool:
    d, uav = spec.draw, spec.base.uav
    if enc.t_go_s <= d.min_time_to_go_s:
        return True
    if d.fov_exclusion == "none":
        return False
    view = r_p if d.fov_exclusion == "approach" else uav.position_ned_m
    return not _in_fov(np.array(enc.r0_ned), view, math.radians(uav.yaw_deg), lid)


def draw_encounter(rng: np.random.Generator, spec: CampaignSpec) -> Encounter:
    """The encounter of one scenario, drawn from its stream ``rng`` (see the module doc).

    Raises ValueError when ``count = "kept"`` and no draw survives in :data:`MAX_DRAWS`.
    """
    uav = spec.base.uav
    start = uav.position_ned_m
    toward_goal = np.subtract(uav.goal_ned_m, start)
    heading = _vec((toward_goal / np.linalg.norm(toward_goal)).tolist())
    bounds = _bounds(spec.draw)
    # the FoV pyramid of the scenario's LiDAR, unbounded in range: a direction test
    lid = pack_lidar(spec.base.lidar.model_copy(update={"range_m": math.inf}))
    tries = 1 if spec.draw.count == "drawn" else MAX_DRAWS
    for rejected in range(tries):
        enc, r_p = _draw_once(rng, spec.draw, bounds, start, heading)
        if not _excluded(enc, r_p, spec, lid):
            return replace(enc, rejected_draws=rejected)
    if spec.draw.count == "drawn":
        return replace(enc, rejected_draws=1, excluded=True)
    raise ValueError(f"no draw survived the exclusions in {MAX_DRAWS} tries")


def encounter_scenario(spec: CampaignSpec, index: int, enc: Encounter, algo: Algorithm) -> Scenario:
    """The base scenario with the drawn obstacle, flown by ``algo``."""
    base = spec.base
    obstacle = ObstacleConfig(
        radius_m=enc.radius_m, position_ned_m=enc.r0_ned, velocity_ned_mps=enc.v0_ned,
        acceleration_ned_mps2=enc.a_ned,
    )  # fmt: skip
    return base.model_copy(
        update={
            "name": f"{spec.name}-{index:06d}",
            "obstacles": [obstacle],
            "guidance": base.guidance.model_copy(update={"algorithm": algo}),
        }
    )
