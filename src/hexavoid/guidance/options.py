"""Guidance settings and the decisions the paper leaves open (OPEN-POINTS 6 and 13-23).

Every open point is a field here with its reason beside it. The ``paper`` profile is the
literal reading of the paper's equations; where the paper does not cover a case, the value
chosen is stated as ours. A profile only fills the fields a scenario leaves unset.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

import numpy as np
from pydantic import AfterValidator, Field, model_validator

from hexavoid.guidance.registry import PROPOSED, check_name
from hexavoid.guidance.robust_params import RobustParams
from hexavoid.validation import Model, PositiveFloat

__all__ = ["AlgorithmName", "GuidanceParams", "PROFILES", "pack_guidance", "MAX_CANDIDATES",
           "MAX_GRID_POINTS", "G_ROBUST"]  # fmt: skip

MAX_CANDIDATES = 10_000  # aiming points on the tangent circle (the paper's profile: 36)
MAX_GRID_POINTS = 1_000_000  # of the detection and the pruning grids, each (paper: 300, 10)
# an algorithm of the registry (guidance/registry.py): proposed, baseline, none, robust, and
# the compiled decisions of entry points
AlgorithmName = Annotated[str, AfterValidator(check_name)]


# Values of the open points, by profile. "paper": the literal reading.
PROFILES: dict[str, dict[str, Any]] = {
    "paper": {
        "speed_limit_mps": None,  # 13: eqs 7-15 and Table 1 write no speed limit
        "inside_cone": "escape_circle",  # 14: ours; the paper does not say
        "zero_velocity": "track_clearance",  # 15: ours; the paper does not say
        "all_pruned": "unpruned",  # 16: ours; the paper does not say
        "avoid_hold_s": 0.0,  # 17: "heads back to the goal point from this moment"
        "bounding": "farthest_pair",  # 19: eq 18 as written
        "candidates": "3d",  # 20: the whole tangent circle, as Figure 4 draws it
        "stop_rule": "goal_and_clear",  # 23: ours; the runs end "when the goal is reached"
        # OPEN-POINTS 11 (settled): eq 22's virtual measurement equals the filter's prediction,
        # which holds only with the dt^2/2 term that eq 20 as printed lacks. With the printed
        # matrix the two disagree by dt^2/2 a and the estimate grows without bound while the
        # obstacle is out of view (measured: about x1.5 per frame in Sim I), which the paper's
        # Figures 8 and 11 do not show. So the paper profile takes the exact transition.
        "exact_transition": True,
    },
}
# the fields' defaults are the paper profile's: its values are written once, above
_PAPER = PROFILES["paper"]


class GuidanceParams(Model):
    """The ``[guidance]`` section of a scenario."""

    algorithm: AlgorithmName = PROPOSED
    profile: Literal["paper"] = "paper"
    safety_margin_m: PositiveFloat = 2.0  # d_sm (Table 1)
    detect_horizon_s: PositiveFloat = 30.0  # max Delta t_d (Table 1)
    # OPEN-POINTS 6: the grid of Delta t_d and the pruning horizon Delta t_p are lost from
    # Table 1. Ours: Delta t_d on the LiDAR period's grid; Delta t_p = 1 s on the same grid.
    detect_step_s: PositiveFloat = 0.1
    prune_horizon_s: float = Field(default=1.0, ge=0.0)
    prune_step_s: PositiveFloat = 0.1
    n_candidates: int = Field(default=36, ge=2, le=MAX_CANDIDATES)  # on the tangent circle (ours)
    # "reached the goal" (OPEN-POINTS 23, ours): within this distance and below this speed
    goal_tolerance_m: PositiveFloat = 0.2
    goal_speed_mps: PositiveFloat = 0.2
    zero_speed_mps: PositiveFloat = 0.1  # below this the UAV's velocity is "~0" (15)
    # --- open points filled from the profile when not given ---
    speed_limit_mps: PositiveFloat | None = _PAPER["speed_limit_mps"]
    # 14: "escape_circle": radius r_s about the point of the predicted track nearest the UAV,
    # square to the obstacle's velocity (sideways out of its path); "great_circle": the
    # predicted sphere's circle square to the line of sight; "goal": no avoidance.
    inside_cone: Literal["escape_circle", "great_circle", "goal"] = _PAPER["inside_cone"]
    zero_velocity: Literal["track_clearance", "first"] = _PAPER["zero_velocity"]
    all_pruned: Literal["unpruned", "goal"] = _PAPER["all_pruned"]
    avoid_hold_s: float = Field(default=_PAPER["avoid_hold_s"], ge=0.0)
    bounding: Literal["farthest_pair", "enclose_all"] = _PAPER["bounding"]
    candidates: Literal["3d", "horizontal"] = _PAPER["candidates"]
    stop_rule: Literal["goal_and_clear", "duration"] = _PAPER["stop_rule"]
    exact_transition: bool = _PAPER["exact_transition"]
    # options of the ``robust`` algorithm (ours; guidance/robust_params.py, docs/robust.md)
    robust: RobustParams = RobustParams()

    @model_validator(mode="before")
    @classmethod
    def _fill_from_profile(cls, data: Any) -> Any:
        if isinstance(data, dict) and data.get("profile", "paper") in PROFILES:
            return {**PROFILES[data.get("profile", "paper")], **data}
        return data

    @model_validator(mode="after")
    def _grids_bounded(self) -> GuidanceParams:
        """Each frame evaluates the detection and the pruning grids point by point."""
        for horizon, step in (("detect_horizon_s", "detect_step_s"),
                              ("prune_horizon_s", "prune_step_s")):  # fmt: skip
            h, s = getattr(self, horizon), getattr(self, step)
            if h / s > MAX_GRID_POINTS:
                raise ValueError(f"{horizon}: {h:g} s is {h / s:.1e} steps of {step} = {s:g} s "
                                 f"(limit {MAX_GRID_POINTS})")  # fmt: skip
        return self


# Flat float array handed to the compiled guidance kernels, in this index order.
(G_DET_H, G_DET_DT, G_PRUNE_H, G_PRUNE_DT, G_NCAND, G_ZERO_V, G_INSIDE_GOAL, G_ZV_FIRST,
 G_PRUNED_GOAL, G_HORIZONTAL, G_INSIDE_ESCAPE) = range(11)  # fmt: skip
G_ROBUST = 11  # robust's R_* array follows (guidance_state appends it for ``robust`` only)


def pack_guidance(gp: GuidanceParams) -> np.ndarray:
    """The settings the compiled kernels need, as a float array in the G_* order."""
    return np.array(
        [
            gp.detect_horizon_s, gp.detect_step_s, gp.prune_horizon_s, gp.prune_step_s,
            float(gp.n_candidates), gp.zero_speed_mps, float(gp.inside_cone == "goal"),
            float(gp.zero_velocity == "first"), float(gp.all_pruned == "goal"),
            float(gp.candidates == "horizontal"), float(gp.inside_cone == "escape_circle"),
        ]
    )  # fmt: skip
