"""Campaign spec files: TOML -> a validated, frozen :class:`CampaignSpec`.

A campaign is a base scenario (the ``[base]`` table, with the same keys as a scenario file but
no ``[[obstacles]]``: the obstacle is drawn), the distributions of eqs 26-29 (``[draw]``), the
algorithms to compare on the same encounters, the default size and seed. Like scenario files,
specs are data: unknown keys, wrong types, NaN and infinities, and a campaign whose largest
drawn obstacle would take a run beyond the limits of :mod:`hexavoid.sim.budget`, are refused
with a one-line :class:`ScenarioError` naming the field.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, Strict, model_validator

from hexavoid.guidance.options import Algorithm
from hexavoid.sim.budget import check_drawn_obstacle
from hexavoid.sim.scenario import DEFAULT_POINT_SPACING_M, Scenario, load_model
from hexavoid.validation import Model, Name, NonNegFloat, PositiveFloat, whole_steps

__all__ = ["Uniform", "DrawSpec", "CampaignSpec", "load_campaign_spec", "CAMPAIGN_BUILTINS",
           "MAX_SCENARIOS", "MAX_SEED"]  # fmt: skip

CAMPAIGN_BUILTINS = ("sim3",)
MAX_SCENARIOS = 10**8  # n_scenarios (the paper's: 500)
MAX_SEED = 2**63 - 1  # seed, from 0


class Uniform(Model):
    """A continuous uniform distribution on ``[low, high]``."""

    low: float
    high: float

    @model_validator(mode="after")
    def _ordered(self) -> Uniform:
        if self.high < self.low:
            raise ValueError(f"high ({self.high}) must be >= low ({self.low})")
        return self


class DrawSpec(Model):
    """The ``[draw]`` table: the generator of Section 6.3 (eqs 26-29) and its exclusions."""

    impact_distance_m: Uniform = Uniform(low=0.0, high=25.0)  # l_p, along start -> goal
    avg_speed_mps: PositiveFloat = 3.5  # v_avg of eq 26
    min_time_to_go_s: NonNegFloat = 2.0  # draws with t_go <= this are excluded
    speed_mps: Uniform = Uniform(low=2.0, high=6.0)  # v_o
    accel_mps2: Uniform = Uniform(low=0.0, high=2.0)  # a_o
    theta_deg: Uniform = Uniform(low=0.0, high=180.0)  # theta_p of eq 28
    varphi_deg: Uniform = Uniform(low=0.0, high=360.0)  # varphi_p of eq 28
    radius_m: Uniform = Uniform(low=1.0, high=3.0)
    # OPEN-POINTS 22, "approaching from the direction outside the FoV":
    #   "approach": the obstacle's start, seen from the impact point by a UAV with its initial
    #     attitude, lies outside the LiDAR pyramid (H x V, unbounded range);
    #   "start_bearing": the same test seen from the UAV's start instead of the impact point;
    #   "none": no FoV exclusion.
    fov_exclusion: Literal["approach", "start_bearing", "none"] = "approach"
    # OPEN-POINTS 22, "500 scenarios": "kept" = N scenarios survive the exclusions (rejected
    # draws are redrawn and counted); "drawn" = N draws, the excluded ones are not simulated.
    count: Literal["kept", "drawn"] = "kept"

    @model_validator(mode="after")
    def _positive(self) -> DrawSpec:
        for name in ("impact_distance_m", "speed_mps", "accel_mps2"):
            if getattr(self, name).low < 0.0:
                raise ValueError(f"{name}.low must be >= 0, got {getattr(self, name).low}")
        if self.radius_m.low <= 0.0:
            raise ValueError(f"radius_m.low must be > 0, got {self.radius_m.low}")
        return self


class CampaignSpec(Model):
    """A whole campaign file. ``algorithms[0]`` is the primary one of the summary."""

    name: Name = "campaign"
    n_scenarios: int = Field(default=500, ge=1, le=MAX_SCENARIOS)  # default of --n
    seed: int = Field(default=0, ge=0, le=MAX_SEED)  # default of --seed
    algorithms: list[Annotated[Algorithm, Strict(False)]] = Field(
        default=[Algorithm.PROPOSED], min_length=1
    )
    series_period_s: PositiveFloat = 0.1  # period of the stored separation-vs-time series
    base: Scenario
    draw: DrawSpec = DrawSpec()

    @model_validator(mode="before")
    @classmethod
    def _algorithm_at_top(cls, data: Any) -> Any:
        base = data.get("base") if isinstance(data, dict) else None
        guidance = base.get("guidance") if isinstance(base, dict) else None
        if isinstance(guidance, dict) and "algorithm" in guidance:
            raise ValueError(
                "base.guidance.algorithm: not allowed in a campaign; list them at the top level "
                "(algorithms = [...])"
            )
        return data

    @model_validator(mode="after")
    def _consistent(self) -> CampaignSpec:
        if len(set(self.algorithms)) != len(self.algorithms):
            raise ValueError(f"algorithms: listed twice in {[a.value for a in self.algorithms]}")
        if self.base.obstacles:
            raise ValueError("base.obstacles: not allowed in a campaign; the obstacle is drawn")
        start, goal = self.base.uav.position_ned_m, self.base.uav.goal_ned_m
        if math.dist(start, goal) == 0.0:
            raise ValueError(f"base.uav.goal_ned_m: must differ from the start {start}")
        self.series_stride  # noqa: B018 - raises ValueError when the periods do not nest
        # the drawn obstacle has the default point spacing
        check_drawn_obstacle(self.base, self.draw.radius_m.high, DEFAULT_POINT_SPACING_M)
        return self

    @property
    def series_stride(self) -> int:
        """Number of 100 Hz trace steps between two stored separation samples."""
        return whole_steps(self.series_period_s, self.base.controller.dt_s, "series_period_s",
                           "base.controller.dt_s")  # fmt: skip


def load_campaign_spec(source: str | Path, sets: list[str] | None = None) -> CampaignSpec:
    """A validated campaign spec from a TOML file or built-in name (``sim3``), with ``--set``."""
    return load_model(CampaignSpec, source, CAMPAIGN_BUILTINS, sets)
