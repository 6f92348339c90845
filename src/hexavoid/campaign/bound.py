"""The avoidability bound of an encounter: how far from its obstacles physics lets the UAV stay.

It scores an algorithm against what is possible, beside the campaign, never fed back. With
perfect knowledge of every obstacle's future from first detection (``t_d``: the first frame
in which the LiDAR of the flight without avoidance returns a point of one), the scenario's
own vehicle and controller (its tilt and speed limits included) fly a family of escape
manoeuvres from the state that flight has at ``t_d + delay``:

- toward a fixed point ``aim_distance_m`` away along each of the 26 directions of
  :func:`escape_directions` (the neighbours of a cube's centre, normalised), holding the yaw;
- and the flight without avoidance itself.

``min_separation_m`` (:func:`bound_of`) is the best of the family's minimum separations
(surface distance, as a run's ``min_separation_m``: before the manoeuvre, the flight without
avoidance counts), the manoeuvres starting at ``t_d``. ``slack_s`` is how long after ``t_d``
the best manoeuvre could still start and keep contact-free: the delays 0, 0.05, ... 2.0 s are
tried in turn and the last one before the first that fails is the slack; 2.0 when the flight
without avoidance never touches an obstacle; NaN when no manoeuvre avoids contact even at
``t_d`` (or nothing is ever detected and the flight without avoidance touches).

The aiming distance defaults to the LiDAR's range: no guidance that sees only its LiDAR aims
farther than it sees. The paper's controller limits the tilt (and, with a speed limit, the
horizontal speed) but not the thrust, so a vertical escape toward a far point would climb at
many g; a point within the range keeps its vertical command (``omega_v^2`` times the distance)
of the order the guidance's own aiming points give.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from hexavoid.jit import njit
from hexavoid.sim.inputs import flight_params
from hexavoid.sim.result import SimResult
from hexavoid.sim.scenario import Scenario
from hexavoid.sim.stages import FlightParams
from hexavoid.vehicle.control import control
from hexavoid.vehicle.dynamics import V_W2MAX, rk4_into
from hexavoid.vehicle.mixer import mix_into

__all__ = ["Bound", "escape_directions", "escape_separation", "bound_of", "encounter_bound",
           "obstacle_rows", "DELAYS_S", "SLACK_MAX_S"]  # fmt: skip

SLACK_MAX_S = 2.0
DELAYS_S = tuple(round(0.05 * i, 2) for i in range(41))  # 0, 0.05, ... 2.0 s
_SANE_STATE = 1e6  # |state| beyond this (or NaN): the flight diverged, it escapes nothing


def escape_directions() -> np.ndarray:
    """The 26 unit vectors (26, 3) [NED] from a cube's centre to its other lattice points."""
    cube = [d for d in itertools.product((-1.0, 0.0, 1.0), repeat=3) if any(d)]
    dirs = np.array(cube)
    return dirs / np.linalg.norm(dirs, axis=1)[:, None]


@njit
def _separation(x: np.ndarray, t_s: float, obstacles: np.ndarray) -> float:
    """Least surface distance [m] from the UAV of state ``x`` to ``obstacles`` ((m, 10):
    r0, v0, a [NED], radius) at ``t_s``; 0 at or inside one."""
    least = math.inf
    for i in range(obstacles.shape[0]):
        o = obstacles[i]
        d2 = 0.0
        for j in range(3):
            c = o[j] + o[3 + j] * t_s + 0.5 * o[6 + j] * t_s * t_s
            d2 += (x[j] - c) ** 2
        least = min(least, max(0.0, math.sqrt(d2) - o[9]))
    return least


@njit
def escape_separation(
    x0: np.ndarray, t0_s: float, n_steps: int, aim_ned: np.ndarray, psi_cmd: float,
    ctl: np.ndarray, veh: np.ndarray, B: np.ndarray, B_pinv: np.ndarray, dt: float,
    obstacles: np.ndarray, give_up_m: float,
) -> float:  # fmt: skip
    """The least separation [m] from ``obstacles`` of ``n_steps`` steps of ``dt`` flown from
    the state ``x0`` at ``t0_s`` holding the command (``aim_ned``, ``psi_cmd``), states at
    every step's start and the last one's end included. It stops as soon as the separation is
    ``give_up_m`` or less (it returns that value then: no better than ``give_up_m``); a
    diverged flight is contact (0)."""
    x = x0.copy()
    x_next = np.empty_like(x)
    work = np.empty((5, x.shape[0]))
    w2 = np.empty(B_pinv.shape[0])
    u = np.empty(4)
    least = math.inf
    for k in range(n_steps + 1):
        least = min(least, _separation(x, t0_s + k * dt, obstacles))
        if least <= give_up_m or k == n_steps:
            return least
        mix_into(control(x, aim_ned, psi_cmd, ctl, veh), B, B_pinv, veh[V_W2MAX], w2, u)
        rk4_into(x, u, veh, dt, work, x_next)
        x, x_next = x_next, x
        for v in x:
            if not (abs(v) < _SANE_STATE):
                return 0.0
    return least


@dataclass(frozen=True)
class Bound:
    """The bound of one encounter (see the module doc)."""

    min_separation_m: float
    slack_s: float


def bound_of(
    states: np.ndarray, first_detection_step: int | None, n_steps: int, obstacles: np.ndarray,
    vehicle: FlightParams, dt: float,
    aim_distance_m: float,
) -> Bound:  # fmt: skip
    """The bound of an encounter whose flight without avoidance recorded ``states`` (k, 12)
    at the starts of its steps of ``dt`` [s] (it may have stopped early, at its goal) and
    first detected an obstacle at step ``first_detection_step`` (None: never); the
    manoeuvres fly until step ``n_steps`` (the scenario's duration). ``vehicle`` as the run's
    loop packs it (:func:`~hexavoid.sim.inputs.flight_params`); ``obstacles`` (m, 10): r0, v0,
    a [NED], radius."""
    veh, ctl, B, B_pinv = vehicle.vehicle, vehicle.controller, vehicle.B, vehicle.B_pinv
    k_end = states.shape[0]
    nominal = np.array([_separation(states[k], k * dt, obstacles) for k in range(k_end)])
    before = np.minimum.accumulate(np.concatenate(([math.inf], nominal)))  # before[k]: steps < k
    held = float(before[-1])
    if first_detection_step is None or first_detection_step >= k_end:
        return Bound(held, SLACK_MAX_S if held > 0.0 else math.nan)
    dirs = escape_directions()

    def flown(k: int, d: np.ndarray, give_up_m: float) -> float:
        x = states[k]
        aim = x[0:3] + aim_distance_m * d
        escaped = escape_separation(x, k * dt, n_steps - k, aim, float(x[8]), ctl, veh, B,
                                    B_pinv, dt, obstacles, give_up_m)  # fmt: skip
        return min(float(before[k]), escaped)

    k_d = first_detection_step
    best, order = held, []
    for i, d in enumerate(dirs):
        s = flown(k_d, d, best)
        order.append((s, i))
        best = max(best, s)
    if held > 0.0:
        return Bound(best, SLACK_MAX_S)
    slack, tries = math.nan, [i for _, i in sorted(order, reverse=True)]
    for delay in DELAYS_S:
        k = k_d + round(delay / dt)
        if k >= k_end:
            break
        ok = next((i for i in tries if flown(k, dirs[i], 0.0) > 0.0), None)
        if ok is None:
            break
        slack = delay
        tries.remove(ok)
        tries.insert(0, ok)  # the manoeuvre that worked is tried first at the next delay
    return Bound(best, slack)


def obstacle_rows(sc: Scenario) -> np.ndarray:
    """The obstacles of ``sc`` as :func:`bound_of` takes them: (m, 10) r0, v0, a [NED],
    radius."""
    return np.array([[*o.position_ned_m, *o.velocity_ned_mps, *o.acceleration_ned_mps2,
                      o.radius_m] for o in sc.obstacles]).reshape(-1, 10)  # fmt: skip


def encounter_bound(sc: Scenario, unavoided: SimResult) -> Bound:
    """The bound of the encounter of ``sc`` from ``unavoided``, ``sc`` flown by ``none``,
    the manoeuvres aiming ``sc.lidar.range_m`` away."""
    dt = sc.controller.dt_s
    t_d = unavoided.summary["first_detection_time_s"]
    k_d = None if t_d is None else round(t_d / dt)
    return bound_of(unavoided.trace.states, k_d, sc.n_steps, obstacle_rows(sc),
                    flight_params(sc), dt, sc.lidar.range_m)  # fmt: skip
