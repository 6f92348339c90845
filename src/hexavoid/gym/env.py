"""``AvoidEnv``: one encounter of a campaign as a Gymnasium episode, one LiDAR frame a step.

Built on :class:`~hexavoid.sim.stepper.Stepper` (the compiled stages of the frame loop,
called from Python): each :meth:`AvoidEnv.step` turns the action into a velocity command,
flies the frame's 100 Hz steps with it (:meth:`~hexavoid.guidance.contract.Decision.velocity`,
the aiming point held for the frame), then senses, perceives and tracks the next frame for
the observation (:mod:`hexavoid.gym.observation`). The UAV measures and tracks as ``none``
does, as a plugin does (``docs/plugins.md``). See ``docs/gym.md``.
"""

from __future__ import annotations

import json
import math
import numbers
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from hexavoid.campaign.montecarlo import Encounter, encounter_scenario, scenario_encounter
from hexavoid.campaign.spec import CampaignSpec, load_campaign_spec
from hexavoid.guidance.contract import Decision, Mode, View
from hexavoid.guidance.registry import NONE
from hexavoid.gym.observation import bounds, observation
from hexavoid.sim.result import ExitStatus
from hexavoid.sim.stepper import Stepper

__all__ = ["AvoidEnv", "MAX_REDRAWS"]

MAX_REDRAWS = 1000  # of an episode's index, past the encounters a "drawn" spec excludes


def _positive(name: str, value: float, zero: bool = False) -> float:
    v = float(value)
    if not (math.isfinite(v) and (v >= 0.0 if zero else v > 0.0)):
        raise ValueError(f"{name}: must be finite and {'>= 0' if zero else '> 0'}, got {value!r}")
    return v


class AvoidEnv(gymnasium.Env[np.ndarray, np.ndarray]):
    """Avoid the moving obstacle of a campaign's encounter and reach the goal (``docs/gym.md``).

    Arguments (SI units, NED):

    - ``campaign``: a campaign spec, a built-in name (``"sim3"``) or a TOML file; ``sets``:
      its ``--set``-style overrides (``"base.guidance.speed_limit_mps=3.5"``);
      ``encounters``: a CSV or Parquet encounter table flown instead of the spec's
      generator (``encounters.file=PATH``; a relative path from the current folder for a
      built-in spec, else from the spec file's). An episode is the encounter of one campaign
      index, ``0 <= index < n_scenarios`` (the spec's; a table's encounters): the row that
      ``hexavoid campaign`` flies with the spec's seed.
    - ``max_speed_mps`` [m/s]: the bound of the commanded horizontal speed (the norm of its
      north and east parts); ``max_vertical_mps`` [m/s]: of the vertical one.
    - ``n_tracks``: the observation's track slots (nearest first; one track exists today).
    - reward weights: ``progress_per_m`` (per metre of distance to the goal gained),
      ``margin_penalty`` (per step whose true surface distance falls below the scenario's
      ``guidance.safety_margin_m``), ``contact_penalty`` (once, at contact or divergence).
    - ``render_mode``: only None (``metadata["render_modes"]`` is empty).

    Action: Box(-1, 1, (3,)), the velocity command [north, east, down] as fractions of the
    bounds; a horizontal part of norm above 1 is scaled to 1. Observation: the float32 Box of
    :mod:`hexavoid.gym.observation`. ``reset(options={"index": i})`` flies encounter ``i``;
    else the index is drawn from the env's ``np_random`` (``reset(seed=...)``).
    """

    metadata: dict[str, Any] = {"render_modes": [], "render_fps": 10}

    def __init__(
        self, campaign: str | Path = "sim3", sets: Sequence[str] = (),
        encounters: str | Path | None = None, max_speed_mps: float = 3.5,
        max_vertical_mps: float = 2.0, n_tracks: int = 1, progress_per_m: float = 1.0,
        margin_penalty: float = 1.0, contact_penalty: float = 100.0,
        render_mode: str | None = None,
    ) -> None:  # fmt: skip
        if render_mode is not None:
            raise ValueError(f"render_mode: only None is supported, got {render_mode!r}")
        if isinstance(sets, str):
            raise TypeError("sets: a sequence of 'key=value' strings, not one string")
        if int(n_tracks) != n_tracks or n_tracks < 0:
            raise ValueError(f"n_tracks: must be a whole number >= 0, got {n_tracks!r}")
        self.render_mode = render_mode
        # a TOML string, whatever the path looks like (a bare 123 would parse as a number)
        extra = [f"encounters.file={json.dumps(str(encounters))}"] if encounters else []
        self.campaign_spec: CampaignSpec = load_campaign_spec(campaign, [*sets, *extra])
        self.n_encounters = self.campaign_spec.n_scenarios
        self.max_speed_mps = _positive("max_speed_mps", max_speed_mps)
        self.max_vertical_mps = _positive("max_vertical_mps", max_vertical_mps)
        self.n_tracks = int(n_tracks)
        self.progress_per_m = _positive("progress_per_m", progress_per_m, zero=True)
        self.margin_penalty = _positive("margin_penalty", margin_penalty, zero=True)
        self.contact_penalty = _positive("contact_penalty", contact_penalty, zero=True)
        self.safety_margin_m = self.campaign_spec.base.guidance.safety_margin_m
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        low, high = bounds(self.n_tracks)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.index: int | None = None  # the episode's encounter
        self.encounter: Encounter | None = None
        self._stepper: Stepper | None = None
        self._view: View | None = None
        self._over = True
        self._goal = np.array(self.campaign_spec.base.uav.goal_ned_m)
        self._distance_m = math.nan

    @property
    def view(self) -> View:
        """The contract :class:`~hexavoid.guidance.contract.View` the last observation was
        made from (float64; what the UAV knows, as a plugin sees it: a hexavoid plugin can
        act as a policy through :meth:`velocity_command`'s inverse or its own aiming point)."""
        if self._view is None:
            raise RuntimeError("no episode yet: call reset()")
        return self._view

    def _draw_index(self, options: dict[str, Any] | None) -> tuple[int, Encounter]:
        spec, seed = self.campaign_spec, self.campaign_spec.seed
        unknown = sorted(set(options or {}) - {"index"})
        if unknown:
            raise ValueError(f"options: no option {unknown[0]!r} (only 'index')")
        if options and "index" in options:
            raw = options["index"]
            if isinstance(raw, bool) or not isinstance(raw, numbers.Integral):
                raise ValueError(f"options['index']: an integer, got {raw!r}")
            index = int(raw)
            if not 0 <= index < self.n_encounters:
                raise ValueError(f"options['index']: must be in [0, {self.n_encounters}), "
                                 f"got {options['index']!r}")  # fmt: skip
            enc = scenario_encounter(spec, seed, index)
            if enc.excluded:
                raise ValueError(f"options['index']: encounter {index} is excluded by [draw]")
            return index, enc
        for _ in range(MAX_REDRAWS):
            index = int(self.np_random.integers(self.n_encounters))
            enc = scenario_encounter(spec, seed, index)
            if not enc.excluded:
                return index, enc
        raise ValueError(f"no encounter kept in {MAX_REDRAWS} draws of the index")

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """A new episode: encounter ``options["index"]``, else one drawn from ``np_random``
        (seeded by ``seed``); the UAV at rest at its start, frame 0 sensed and tracked."""
        super().reset(seed=seed)
        self.index, self.encounter = self._draw_index(options)
        sc = encounter_scenario(self.campaign_spec, self.index, self.encounter, NONE)
        self._stepper = Stepper(sc)
        self._view = self._stepper.observe()
        self._distance_m = float(np.linalg.norm(self._view.r_ned - self._goal))
        self._over = False
        return observation(self._view, self.n_tracks), self._info(None, None)

    def velocity_command(self, action: Any) -> np.ndarray:
        """The velocity command [m/s, NED] of ``action`` (clipped to [-1, 1], NaN made 0; a
        horizontal part of norm above 1 scaled to 1)."""
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(3), -1.0, 1.0)
        a[np.isnan(a)] = 0.0
        h = math.hypot(a[0], a[1])
        scale = self.max_speed_mps / max(1.0, h)
        return np.array([a[0] * scale, a[1] * scale, a[2] * self.max_vertical_mps])

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Fly one LiDAR frame (0.1 s by default) with the velocity command of ``action``."""
        st, view = self._stepper, self._view
        if st is None or view is None or self._over:
            raise RuntimeError("the episode has ended (or not begun): call reset()")
        st.step(Decision.velocity(view, self.velocity_command(action), Mode.GOAL))
        separation = st.frame_separation_m()  # the truth, for the reward only
        self._view = view = st.known() if st.done else st.observe()
        distance = float(np.linalg.norm(view.r_ned - self._goal))
        progress, self._distance_m = self._distance_m - distance, distance
        status = st.exit_status
        contact = not separation > 0.0  # NaN: a diverged state
        diverged = status is ExitStatus.DIVERGED or not math.isfinite(distance)
        terminated = contact or diverged or status is ExitStatus.GOAL_REACHED
        truncated = status is ExitStatus.TIME_LIMIT and not terminated
        reward = self.progress_per_m * (progress if math.isfinite(progress) else 0.0)
        if not separation >= self.safety_margin_m:
            reward -= self.margin_penalty
        if contact or diverged:
            reward -= self.contact_penalty
        self._over = terminated or truncated
        ending = "contact" if contact and not diverged else (status.value if status else None)
        return (observation(view, self.n_tracks), float(reward), bool(terminated),
                bool(truncated), self._info(separation, ending))  # fmt: skip

    def _info(self, separation_m: float | None, ending: str | None) -> dict[str, Any]:
        """The step's info: the encounter's index, the frame and its time [s], how the episode
        ended (``"goal_reached"``, ``"time_limit"``, ``"diverged"``, ``"contact"``; None while
        it runs), and the frame's least true surface distance [m] (``separation_m``, the
        truth: for evaluation, not for the policy; absent at reset)."""
        view = self._view
        assert view is not None
        info: dict[str, Any] = {"index": self.index, "frame": view.frame, "t_s": view.t_s,
                                "ending": ending}  # fmt: skip
        if separation_m is not None:
            info["separation_m"] = separation_m
        return info

    def render(self) -> None:
        """Nothing to render (``render_mode`` is None)."""
        return None
