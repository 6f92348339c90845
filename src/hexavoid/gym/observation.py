"""The observation of :class:`~hexavoid.gym.env.AvoidEnv`: a fixed-size float32 vector made
from a contract :class:`~hexavoid.guidance.contract.View`, what the UAV knows, never the truth.

Layout (SI units, NED: x north, y east, z down), :data:`OWN` then ``n_tracks`` slots of
:data:`SLOT`:

==========  =============================================================  ==========
index       element                                                        unit
==========  =============================================================  ==========
0-2         UAV position minus the goal, ``r_ned - goal_ned``              m
3-5         UAV velocity ``v_ned``                                         m/s
6-8         roll, pitch, yaw (phi, theta, psi), wrapped to [-pi, pi)       rad
9-11        body rates p, q, r                                             rad/s
slot + 0-2  track's estimated obstacle centre minus the UAV position       m
slot + 3-5  track's estimated obstacle velocity minus the UAV velocity     m/s
slot + 6-8  track's estimated obstacle acceleration                        m/s^2
slot + 9    r_s: the running maximum measured radius + safety margin      m
slot + 10   present: 1 once the track has started (first detection)        1
slot + 11   ready: 1 once the filter's transient delay has passed          1
slot + 12   seen: 1 when a cluster of this frame fed the track             1
==========  =============================================================  ==========

slot k starts at ``OWN + k * SLOT``. The slots hold the started tracks, nearest estimated
centre first; a slot without a track is all zeros. A track's estimate is the filter's, also
while the obstacle is out of view (``seen`` 0): extrapolated with its estimated acceleration,
it can run to 1e4 m and more. Every element is clipped to the space's bounds
(:func:`bounds`: +-1e6, the run's divergence bound; angles +-pi; flags [0, 1]), a NaN (a
diverged state only) made 0.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from hexavoid.guidance.contract import View

__all__ = ["OWN", "SLOT", "size", "names", "bounds", "observation"]

OWN = 12  # the UAV's own elements
SLOT = 13  # per track slot
# the bound of each element's magnitude: the run's divergence bound (a state component
# beyond 1e6 ends it); a track's estimate extrapolated long out of view reaches 1e4 m
_POS_M = _VEL_MPS = _ACC_MPS2 = _RATE_RADPS = 1.0e6
_OWN_BOUND = (_POS_M,) * 3 + (_VEL_MPS,) * 3 + (math.pi,) * 3 + (_RATE_RADPS,) * 3
_SLOT_BOUND = (_POS_M,) * 3 + (_VEL_MPS,) * 3 + (_ACC_MPS2,) * 3 + (_POS_M, 1.0, 1.0, 1.0)
_FLAGS = (10, 11, 12)  # of a slot: bounded below by 0
NAMES = (
    "dx_goal_m", "dy_goal_m", "dz_goal_m", "vn_mps", "ve_mps", "vd_mps", "phi_rad", "theta_rad",
    "psi_rad", "p_radps", "q_radps", "r_radps",
)  # fmt: skip
_SLOT_NAMES = (
    "dx_m", "dy_m", "dz_m", "dvx_mps", "dvy_mps", "dvz_mps", "ax_mps2", "ay_mps2", "az_mps2",
    "r_s_m", "present", "ready", "seen",
)  # fmt: skip


def size(n_tracks: int) -> int:
    """The observation's length with ``n_tracks`` slots."""
    return OWN + n_tracks * SLOT


def names(n_tracks: int) -> tuple[str, ...]:
    """Each element's name, ``track<k>_<name>`` for slot k."""
    return NAMES + tuple(f"track{k}_{n}" for k in range(n_tracks) for n in _SLOT_NAMES)


def bounds(n_tracks: int) -> tuple[np.ndarray, np.ndarray]:
    """The observation space's low and high (float32): +-bound, flags in [0, 1]."""
    low, high = _bounds(n_tracks)
    return low.copy(), high.copy()


@functools.lru_cache(maxsize=8)
def _bounds(n_tracks: int) -> tuple[np.ndarray, np.ndarray]:
    high = np.array(_OWN_BOUND + _SLOT_BOUND * n_tracks, dtype=np.float32)
    low = -high
    for k in range(n_tracks):
        low[[OWN + k * SLOT + i for i in _FLAGS]] = 0.0
    low.flags.writeable = high.flags.writeable = False  # cached
    return low, high


def _wrapped(angle: np.ndarray) -> np.ndarray:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def observation(view: View, n_tracks: int) -> np.ndarray:
    """The observation (float32, :func:`size`) of ``view`` (see the module doc)."""
    obs = np.zeros(size(n_tracks))
    r, v = view.r_ned, view.v_ned
    obs[0:3] = r - view.goal_ned
    obs[3:6] = v
    obs[6:9] = _wrapped(view.euler_rad)
    obs[9:12] = view.omega_body_radps
    started = [(t, t.cluster >= 0) for t in view.tracks if t.started]
    # nearest estimated centre first; the estimate is in eq 19's order [x, vx, ax, y, ...]
    started.sort(key=lambda tm: float(np.linalg.norm(tm[0].estimate[0::3] - r)))
    for k, (track, seen) in enumerate(started[:n_tracks]):
        e, s = track.estimate, OWN + k * SLOT
        obs[s : s + 3] = e[0::3] - r
        obs[s + 3 : s + 6] = e[1::3] - v
        obs[s + 6 : s + 9] = e[2::3]
        obs[s + 9] = track.r_s_m
        obs[s + 10 : s + 13] = (1.0, float(track.ready), float(seen))
    low, high = _bounds(n_tracks)
    obs[np.isnan(obs)] = 0.0  # a diverged state only
    return np.clip(obs, low, high).astype(np.float32)
