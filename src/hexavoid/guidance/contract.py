"""The contract of a guidance plugin (issue 17): what it sees each LiDAR frame, a
:class:`View`, and what it returns, a :class:`Decision` (``docs/plugins.md``).

A plugin is an object with ``decide(view: View) -> Decision``, called once a frame (10 Hz,
every ``lidar.period_s``), after the LiDAR, the perception and the filter of that frame, and
before its 100 Hz steps, which hold the command. It sees what the UAV could know: its own
state, the tracks of the filter and the spheres the LiDAR measured, never the true obstacle.
SI units, NED frame (x north, y east, z down: an altitude of 3 m is z = -3).

The arrays of a view are copies, read only: a plugin cannot change the filter it reads.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import Any

import numpy as np

from hexavoid.errors import UserError

__all__ = ["Mode", "Track", "Sphere", "View", "Decision", "PluginError"]


class Mode(IntEnum):
    """What the guidance is doing this frame (the trace's ``mode`` column; a run's
    avoidance intervals are its AVOID frames)."""

    GOAL = 0
    AVOID = 1


@dataclass(frozen=True)
class Track:
    """One obstacle track: the Kalman filter of eqs 19-22 (Section 4).

    ``estimate`` (9,): eq 19's order [x, vx, ax, y, vy, ay, z, vz, az] of the obstacle's
    centre [m, m/s, m/s^2, NED]; ``covariance`` (9, 9) its P in the same order (the diagonal:
    ``np.diag(covariance)``). ``started``: the track began at the first detection (before it,
    the estimate is the filter's prior); ``ready``: the filter-transient delay after it has
    passed (``estimator.delay_steps`` frames; the built-ins avoid only then).
    ``radius_max_m``: the running maximum of the measured radius; ``r_s_m`` = that + the
    safety margin d_sm (eq 18), the radius to keep the UAV's centre out of. ``track_id``: the
    tracker's id (unique in a run, increasing; -1 for the prior shown before any track);
    ``confirmed``: seen in M of its first N frames (``[tracker]``); ``used``: the built-ins
    avoid it this frame (ready, and confirmed unless it is the only track); ``cluster``: the
    index in the view's ``measured`` of the sphere that fed it this frame (-1: none, it
    coasted).
    """

    estimate: np.ndarray
    covariance: np.ndarray
    started: bool
    ready: bool
    radius_max_m: float
    r_s_m: float
    track_id: int = -1
    confirmed: bool = False
    used: bool = False
    cluster: int = -1


@dataclass(frozen=True)
class Sphere:
    """A measured sphere of this frame: one cluster's bounding sphere (or the model of
    ``[guidance] bounding``), centre [m, NED], radius [m], from its ``n_points``."""

    centre_ned: np.ndarray
    radius_m: float
    n_points: int


@dataclass(frozen=True)
class View:
    """What a plugin sees in frame ``frame`` (at ``t_s`` = frame x lidar.period_s).

    ``r_ned`` [m], ``v_ned`` [m/s]: the UAV's position and velocity; ``euler_rad`` (3,):
    roll, pitch, yaw (phi, theta, psi) [rad], body 3-2-1 from NED; ``omega_body_radps`` (3,):
    body rates p, q, r [rad/s]. ``goal_ned`` [m]. ``tracks``: every live :class:`Track` of the
    multi-target tracker, by id (with none live, the filter's prior, not started).
    ``measured``: one :class:`Sphere` per cluster of this frame's points (``[perception]``),
    ``(None,)`` when the LiDAR returned none.
    ``options``: the scenario's ``[guidance]`` section
    (:class:`~hexavoid.guidance.options.GuidanceParams`: ``safety_margin_m``,
    ``avoid_hold_s``, ...). ``kp_h_per_s`` and ``kz_per_s``: the controller's position gains
    that turn a velocity command into an aiming point (:meth:`Decision.velocity`).
    """

    frame: int
    t_s: float
    r_ned: np.ndarray
    v_ned: np.ndarray
    euler_rad: np.ndarray
    omega_body_radps: np.ndarray
    goal_ned: np.ndarray
    tracks: tuple[Track, ...]
    measured: tuple[Sphere | None, ...]
    options: Any
    kp_h_per_s: float
    kz_per_s: float


@dataclass(frozen=True)
class Decision:
    """What a plugin returns: the ``mode`` and an aiming point ``r_cmd_ned`` [m, NED] that
    the position controller (eqs 7-9) flies to and holds for the frame; ``psi_cmd_rad`` the
    yaw command [rad], or None for hexavoid's rule (while avoiding, the LiDAR faces the first
    track's estimate; else +x_b toward the goal, held within 0.5 m of it).

    ``Decision.velocity(view, v_cmd_ned)`` makes the aiming point of a velocity command
    [m/s, NED] instead: the horizontal loop of eqs 8-9 is v = K_p (r_cmd - r), so
    r_cmd = r + v_h / K_p; eq 7's vertical loop is a velocity loop of the same damping toward
    z + (2 zeta_v / omega_v) v_z. The controller's speed limit, if any, still applies.
    """

    mode: Mode
    r_cmd_ned: Any  # 3 floats [m, NED]
    psi_cmd_rad: float | None = None

    @classmethod
    def velocity(cls, view: View, v_cmd_ned: Any, mode: Mode = Mode.AVOID,
                 psi_cmd_rad: float | None = None) -> Decision:  # fmt: skip
        """The decision that flies the velocity ``v_cmd_ned`` [m/s, NED] from ``view``'s
        position (see the class doc)."""
        v = np.asarray(v_cmd_ned, dtype=float)
        r = view.r_ned
        aim = (r[0] + v[0] / view.kp_h_per_s, r[1] + v[1] / view.kp_h_per_s,
               r[2] + v[2] / view.kz_per_s)  # fmt: skip
        return cls(mode, aim, psi_cmd_rad)


class PluginError(UserError):
    """A plugin raised, or returned what is not a :class:`Decision`: its campaign row's
    ``error`` is ``"PluginError: <this message>"``; ``hexavoid run`` exits 2 with it."""
