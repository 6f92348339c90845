"""The encounter generator of Section 6.3 (eqs 26-29), one random stream per scenario; and
the encounters of a spec's ``[encounters]`` table instead (:func:`scenario_encounter`).

Scenario ``index`` of a campaign with seed ``seed`` draws from its own stream,
``SeedSequence(seed, spawn_key=(index,))`` - the ``index``-th child that
``SeedSequence(seed).spawn`` would give - so what it draws never depends on worker count,
batch size or order. In ``count = "kept"`` mode an excluded draw is redrawn from the same
stream and counted; in ``"drawn"`` mode the scenario's single draw is kept or excluded.
With ``draw.n_obstacles`` (issue 16) the stream then gives the count and each further
obstacle, drawn and excluded as the first (:func:`draw_encounter`); a table's encounter is
its rows of one id.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from hexavoid.campaign.spec import CampaignSpec, DrawSpec
from hexavoid.sensing.lidar import pack_lidar, visible_points
from hexavoid.sim.scenario import ObstacleConfig, Scenario
from hexavoid.vehicle.dynamics import N_STATE

__all__ = ["Encounter", "MAX_DRAWS", "scenario_rng", "draw_encounter", "table_encounter",
           "scenario_encounter", "encounter_scenario"]  # fmt: skip

MAX_DRAWS = 100_000  # a scenario whose stream yields no kept draw in this many is an error

Vec = tuple[float, float, float]


@dataclass(frozen=True)
class Encounter:
    """One drawn obstacle (NED, SI) and how many draws its stream rejected before it; one of
    an encounter table has no draw parameters (None). ``more``: the encounter's further
    obstacles, each an Encounter of its own (``more`` empty); :attr:`obstacles`: all."""

    l_p_m: float | None
    t_go_s: float | None
    v_o_mps: float | None
    a_o_mps2: float | None
    theta_p_rad: float | None
    varphi_p_rad: float | None
    radius_m: float
    r0_ned: Vec
    v0_ned: Vec
    a_ned: Vec
    rejected_draws: int
    excluded: bool  # only in "drawn" mode: the scenario's one draw was excluded
    more: tuple[Encounter, ...] = ()

    @property
    def obstacles(self) -> tuple[Encounter, ...]:
        """Every obstacle of the encounter, this one first."""
        return (self, *self.more)


def scenario_rng(seed: int, index: int) -> np.random.Generator:
    """The random stream of scenario ``index``: child ``index`` of ``SeedSequence(seed)``."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))


def _fov_state(yaw_rad: float) -> np.ndarray:
    """A level UAV at the origin with heading ``yaw_rad``: the FoV test of :func:`_in_fov`."""
    x = np.zeros(N_STATE)
    x[8] = yaw_rad
    return x


def _in_fov(target_ned: Vec, view_ned: Vec, x_fov: np.ndarray, lid: np.ndarray) -> bool:
    """Whether ``target_ned`` lies in the LiDAR pyramid of the UAV ``x_fov`` moved to
    ``view_ned`` (the offset is the one the pyramid test takes from them itself)."""
    offset = np.array([[t - v for t, v in zip(target_ned, view_ned, strict=True)]])
    return bool(visible_points(offset, x_fov, lid).shape[0] == 1)


def _bounds(d: DrawSpec) -> tuple[np.ndarray, np.ndarray]:
    """The low ends and the widths of the six uniform draws of :func:`_draw_once`, in order."""
    ranges = (d.impact_distance_m, d.speed_mps, d.accel_mps2, d.theta_deg, d.varphi_deg,
              d.radius_m)  # fmt: skip
    low = np.array([u.low for u in ranges])
    return low, np.array([u.high for u in ranges]) - low


class _Draw(NamedTuple):
    """One draw of eqs 26-28, before the exclusions."""

    l_p: float
    v_o: float
    a_o: float
    theta: float
    varphi: float
    radius: float
    t_go: float
    u: Vec  # the unit vector from the impact point to the obstacle's start
    r_p: Vec  # the impact point
    r0: Vec  # the obstacle's start


def _draw_once(
    rng: np.random.Generator, d: DrawSpec, bounds: tuple[np.ndarray, np.ndarray], start: Vec,
    heading: Vec,
) -> _Draw:  # fmt: skip
    """One draw of eqs 26-28 from ``rng``; the Encounter is built only for the kept one."""
    # six draws of rng.uniform(low, high) in order, which is low + (high - low) rng.random():
    # the same numbers (tests/test_campaign_generator.py), in a fifth of the time
    low, width = bounds
    l_p, v_o, a_o, theta_deg, varphi_deg, radius = (low + width * rng.random(6)).tolist()
    theta, varphi = math.radians(theta_deg), math.radians(varphi_deg)
    t_go = l_p / d.avg_speed_mps  # eq 26
    L_p = 0.5 * a_o * t_go**2 + v_o * t_go  # eq 27
    sin_theta = math.sin(theta)
    ux, uy, uz = sin_theta * math.cos(varphi), sin_theta * math.sin(varphi), math.cos(theta)
    px, py, pz = (
        start[0] + l_p * heading[0],
        start[1] + l_p * heading[1],
        start[2] + l_p * heading[2],
    )
    r0 = (px + L_p * ux, py + L_p * uy, pz + L_p * uz)  # eq 28
    return _Draw(l_p, v_o, a_o, theta, varphi, radius, t_go, (ux, uy, uz), (px, py, pz), r0)


def _encounter(draw: _Draw, rejected: int, excluded: bool) -> Encounter:
    """The encounter of ``draw``, with the obstacle's velocity and acceleration (eq 29)."""
    v_o, a_o, u = draw.v_o, draw.a_o, draw.u
    return Encounter(
        l_p_m=draw.l_p, t_go_s=draw.t_go, v_o_mps=v_o, a_o_mps2=a_o, theta_p_rad=draw.theta,
        varphi_p_rad=draw.varphi, radius_m=draw.radius, r0_ned=draw.r0,
        v0_ned=(-v_o * u[0], -v_o * u[1], -v_o * u[2]),  # eq 29
        a_ned=(-a_o * u[0], -a_o * u[1], -a_o * u[2]),
        rejected_draws=rejected, excluded=excluded,
    )  # fmt: skip


def _excluded(
    draw: _Draw, d: DrawSpec, spec: CampaignSpec, x_fov: np.ndarray, lid: np.ndarray
) -> bool:
    if draw.t_go <= d.min_time_to_go_s:
        return True
    if d.fov_exclusion == "none":
        return False
    view = draw.r_p if d.fov_exclusion == "approach" else spec.base.uav.position_ned_m
    return not _in_fov(draw.r0, view, x_fov, lid)


def draw_encounter(rng: np.random.Generator, spec: CampaignSpec) -> Encounter:
    """The encounter of one scenario, drawn from its stream ``rng`` (see the module doc).

    The first obstacle is drawn as the paper's one; then, from the same stream, the count
    ``n`` of ``draw.n_obstacles`` (integers, both ends included), then each of the ``n - 1``
    others as the first, independently (its own impact point), each with the exclusions
    applied to it alone. With ``count = "drawn"`` each obstacle is drawn once, and the
    scenario is excluded when one of them is (the count is not drawn when the first is).

    Raises ValueError when ``count = "kept"`` and no draw survives in :data:`MAX_DRAWS`, or
    when the spec has no ``[draw]``.
    """
    d = spec.draw
    if d is None:
        raise ValueError("the spec has no [draw]: its encounters are a table's")
    uav = spec.base.uav
    start = uav.position_ned_m
    toward_goal = np.subtract(uav.goal_ned_m, start)
    hx, hy, hz = (toward_goal / np.linalg.norm(toward_goal)).tolist()
    bounds = _bounds(d)
    # the FoV pyramid of the scenario's LiDAR, unbounded in range: a direction test
    lid = pack_lidar(spec.base.lidar.model_copy(update={"range_m": math.inf}))
    x_fov = _fov_state(math.radians(uav.yaw_deg))
    first = _draw_kept(rng, d, spec, bounds, start, (hx, hy, hz), x_fov, lid)
    low, high = d.n_obstacles.low, d.n_obstacles.high
    if first.excluded or high == 1:  # the paper's encounter: nothing more drawn
        return first
    n = int(rng.integers(low, high, endpoint=True))
    more = tuple(_draw_kept(rng, d, spec, bounds, start, (hx, hy, hz), x_fov, lid)
                 for _ in range(n - 1))  # fmt: skip
    if d.count == "drawn" and any(o.excluded for o in more):
        return replace(first, excluded=True, more=more)
    return replace(first, more=more)


def _draw_kept(
    rng: np.random.Generator, d: DrawSpec, spec: CampaignSpec,
    bounds: tuple[np.ndarray, np.ndarray], start: Vec, heading: Vec, x_fov: np.ndarray,
    lid: np.ndarray,
) -> Encounter:  # fmt: skip
    """One obstacle: drawn until one survives the exclusions (``count = "kept"``), or once."""
    tries = 1 if d.count == "drawn" else MAX_DRAWS
    for rejected in range(tries):
        draw = _draw_once(rng, d, bounds, start, heading)
        if not _excluded(draw, d, spec, x_fov, lid):
            return _encounter(draw, rejected, excluded=False)
    if d.count == "drawn":
        return _encounter(draw, 1, excluded=True)
    raise ValueError(f"no draw survived the exclusions in {MAX_DRAWS} tries")


def _table_obstacle(o: dict[str, float]) -> Encounter:
    return Encounter(
        l_p_m=None, t_go_s=None, v_o_mps=None, a_o_mps2=None, theta_p_rad=None,
        varphi_p_rad=None, radius_m=o["radius_m"],
        r0_ned=(o["obs_x0_ned_m"], o["obs_y0_ned_m"], o["obs_z0_ned_m"]),
        v0_ned=(o["obs_vx0_ned_mps"], o["obs_vy0_ned_mps"], o["obs_vz0_ned_mps"]),
        a_ned=(o["obs_ax_ned_mps2"], o["obs_ay_ned_mps2"], o["obs_az_ned_mps2"]),
        rejected_draws=0, excluded=False,
    )  # fmt: skip


def table_encounter(spec: CampaignSpec, index: int) -> Encounter:
    """Encounter ``index`` (0-based, file order) of the spec's encounter table, its rows its
    obstacles: never excluded, no draw parameters. Raises ValueError when the spec has no
    table loaded."""
    table = spec.encounters.table if spec.encounters is not None else None
    if table is None:
        raise ValueError("the spec's encounter table is not loaded")
    first, *more = (_table_obstacle(o) for o in table.obstacles(index))
    return replace(first, more=tuple(more))


def scenario_encounter(spec: CampaignSpec, seed: int, index: int) -> Encounter:
    """The encounter of scenario ``index``: the table's ``index``-th row, or drawn from the
    scenario's stream (``seed`` draws nothing for a table)."""
    if spec.encounters is not None:
        return table_encounter(spec, index)
    return draw_encounter(scenario_rng(seed, index), spec)


def _config(o: Encounter) -> ObstacleConfig:
    return ObstacleConfig(radius_m=o.radius_m, position_ned_m=o.r0_ned, velocity_ned_mps=o.v0_ned,
                          acceleration_ned_mps2=o.a_ned)  # fmt: skip


def encounter_scenario(spec: CampaignSpec, index: int, enc: Encounter, algo: str) -> Scenario:
    """The base scenario with the encounter's obstacles, flown by ``algo``."""
    base = spec.base
    obstacles = [_config(o) for o in enc.obstacles]
    return base.model_copy(
        update={
            "name": f"{spec.name}-{index:06d}",
            "obstacles": obstacles,
            "guidance": base.guidance.model_copy(update={"algorithm": algo}),
        }
    )
