#!/usr/bin/env python3
"""Encounter families the paper's generator does not draw, written as encounter tables.

Each family is a CSV of ``N`` encounters (the columns of ``runs.parquet``, one obstacle a row)
and a campaign spec beside it, in ``scenarios/families/``, flown at the 3.5 m/s cruise the
paper's generator assumes by ``robust``-era algorithms alike:

- ``head_on``: from ahead on the path, straight at the UAV (a lateral and vertical offset of
  the impact point within 1 m), 2-8 m/s, no acceleration;
- ``decelerating``: from inside the LiDAR's field of view (within 80 deg of the heading,
  within 30 deg of level), 3-8 m/s, braking at 0.5-2 m/s^2 yet still closing at the impact;
- ``hover_crossing``: a hovering UAV (as in Simulation I) and traffic crossing within 0-3 m
  of it from inside its field of view, 2-6 m/s;
- ``fast`` and ``steep`` need no table: the paper's generator with other ranges (``[draw]``
  overrides in their specs: 6-10 m/s; climbing from within 25 deg of straight below, with
  no FoV exclusion).

The impact is timed as eq 26 does: the UAV at ``V_CRUISE`` reaches the impact point when the
obstacle does. Deterministic: ``python tools/families.py`` rewrites the same files.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "src" / "hexavoid" / "scenarios" / "families"
N = 500
SEED = 20261217
V_CRUISE = 3.5  # m/s, the speed limit the specs set and eq 26's v_avg
START, GOAL = np.array([0.0, 0.0, -3.0]), np.array([25.0, 0.0, -3.0])
COLUMNS = ["encounter", "radius_m", "obs_x0_ned_m", "obs_y0_ned_m", "obs_z0_ned_m",
           "obs_vx0_ned_mps", "obs_vy0_ned_mps", "obs_vz0_ned_mps", "obs_ax_ned_mps2",
           "obs_ay_ned_mps2", "obs_az_ned_mps2"]  # fmt: skip


def _unit(azimuth: float, elevation: float) -> np.ndarray:
    """NED unit vector at ``azimuth`` from +x (toward +y) and ``elevation`` above level."""
    return np.array([math.cos(elevation) * math.cos(azimuth),
                     math.cos(elevation) * math.sin(azimuth), -math.sin(elevation)])  # fmt: skip


def _row(i: int, radius: float, impact: np.ndarray, u: np.ndarray, v: float, a: float,
         t_go: float) -> list[float]:  # fmt: skip
    """An obstacle that reaches ``impact`` at ``t_go`` moving along -``u`` at ``v`` (at the
    start) with acceleration ``a`` along -``u`` (negative: braking)."""
    start = impact + u * (v * t_go + 0.5 * a * t_go**2)
    return [i, radius, *start, *(-v * u), *(-a * u)]


def head_on(rng: np.random.Generator) -> list[list[float]]:
    rows = []
    for i in range(N):
        l_p = rng.uniform(8.0, 25.0)
        impact = START + np.array([l_p, rng.uniform(-1, 1), rng.uniform(-1, 1)])
        rows.append(_row(i, rng.uniform(1, 3), impact, np.array([1.0, 0, 0]),
                         rng.uniform(2, 8), 0.0, l_p / V_CRUISE))  # fmt: skip
    return rows


def decelerating(rng: np.random.Generator) -> list[list[float]]:
    rows: list[list[float]] = []
    while len(rows) < N:
        l_p = rng.uniform(5.0, 25.0)
        t_go = l_p / V_CRUISE
        v, brake = rng.uniform(3, 8), rng.uniform(0.5, 2.0)
        if v - brake * t_go <= 0.5:  # it would stop, or turn back, before the impact
            continue
        u = _unit(math.radians(rng.uniform(-80, 80)), math.radians(rng.uniform(-30, 30)))
        rows.append(_row(len(rows), rng.uniform(1, 3), START + [l_p, 0, 0], u, v, -brake, t_go))
    return rows


def hover_crossing(rng: np.random.Generator) -> list[list[float]]:
    rows = []
    for i in range(N):
        u = _unit(math.radians(rng.uniform(-80, 80)), math.radians(rng.uniform(-10, 10)))
        side = np.cross(u, [0.0, 0.0, 1.0])
        side /= np.linalg.norm(side)
        impact = START + side * rng.uniform(-3, 3)
        rows.append(_row(i, rng.uniform(1, 3), impact, u, rng.uniform(2, 6), 0.0,
                         rng.uniform(2.0, 5.0)))  # fmt: skip
    return rows


_SPEC = """# {doc}
# Written by tools/families.py; flown at the 3.5 m/s cruise of eq 26's v_avg.
#   hexavoid campaign scenarios/families/{name}.toml --out runs/{name}
name = "{name}"
algorithms = ["proposed", "baseline", "none"]
{extra_top}
[base]
name = "{name}"
duration_s = 25.0

[base.uav]
position_ned_m = [0.0, 0.0, -3.0]
goal_ned_m = {goal}

[base.guidance]
profile = "paper"
speed_limit_mps = 3.5
{tail}"""

FAMILIES = {
    "head_on": ("From ahead on the path, straight at the UAV.", head_on),
    "decelerating": ("Braking obstacles from inside the field of view.", decelerating),
    "hover_crossing": ("A hovering UAV and crossing traffic.", hover_crossing),
}
DRAWN = {
    "fast": ("The paper's generator with obstacles at 6-10 m/s.",
             "speed_mps = { low = 6.0, high = 10.0 }"),
    "steep": ("The paper's generator with obstacles climbing from within 25 deg of straight "
              "below (theta_p <= 25 deg), no FoV exclusion: seen late, if at all.",
              'theta_deg = { low = 0.0, high = 25.0 }\nfov_exclusion = "none"'),
}  # fmt: skip


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    for k, (name, (doc, make)) in enumerate(FAMILIES.items()):
        rows = make(np.random.default_rng([SEED, k]))
        with open(OUT / f"{name}.csv", "w", newline="", encoding="utf-8") as f:
            writer = csv.writer(f)
            writer.writerow(COLUMNS)
            writer.writerows([int(r[0]), *(f"{x:.6f}" for x in r[1:])] for r in rows)
        goal = "[0.0, 0.0, -3.0]" if name == "hover_crossing" else "[25.0, 0.0, -3.0]"
        (OUT / f"{name}.toml").write_text(_SPEC.format(
            doc=doc, name=name, extra_top="", goal=goal,
            tail=f'\n[encounters]\nfile = "{name}.csv"\n'), encoding="utf-8")  # fmt: skip
    for name, (doc, draw) in DRAWN.items():
        (OUT / f"{name}.toml").write_text(_SPEC.format(
            doc=doc, name=name, extra_top="n_scenarios = 500\nseed = 20261217\n",
            goal="[25.0, 0.0, -3.0]", tail=f"\n[draw]\n{draw}\n"), encoding="utf-8")  # fmt: skip


if __name__ == "__main__":
    main()
