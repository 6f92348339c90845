"""A Gymnasium environment of hexavoid (issue 17): ``hexavoid/Avoid-v0``, :class:`AvoidEnv`.

Needs the optional extra: ``pip install 'hexavoid[gym]'`` (gymnasium >= 1.0). Importing this
module registers the id (Gymnasium 1.x discovers no plugin by entry point), so::

    import gymnasium
    import hexavoid.gym  # noqa: F401  (registers hexavoid/Avoid-v0)

    env = gymnasium.make("hexavoid/Avoid-v0", campaign="sim3", max_speed_mps=3.5)
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

or, with no import: ``gymnasium.make("hexavoid.gym:hexavoid/Avoid-v0")``. One step is one
LiDAR frame (0.1 s). The observation, action, reward and episodes: ``docs/gym.md``,
:mod:`hexavoid.gym.env`, :mod:`hexavoid.gym.observation`.
"""

from __future__ import annotations

import gymnasium

from hexavoid.gym.env import AvoidEnv

__all__ = ["AvoidEnv", "ENV_ID"]

ENV_ID = "hexavoid/Avoid-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(ENV_ID, entry_point="hexavoid.gym:AvoidEnv")
