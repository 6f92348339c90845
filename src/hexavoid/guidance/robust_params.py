"""The options of ``robust`` (``[guidance.robust]``), and how they reach the compiled loop.

``robust`` is ours, not the paper's (docs/robust.md). Its estimator is built from these
options (:func:`robust_estimator`), not from Table 1's ``[estimator]``; its decision reads a
flat array (:func:`pack_robust`, the R_* order) appended to the guidance options.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field

from hexavoid.params import ControllerParams, EstimatorParams, LidarParams, VehicleParams
from hexavoid.validation import Model, PositiveFloat

__all__ = ["RobustParams", "pack_robust", "robust_estimator", "cruise_cap_mps", "R_FIELDS"]


class RobustParams(Model):
    """``[guidance.robust]``: units in the names; every field has a default."""

    # measurement: "sphere_fit" (perception/sphere_fit.py) or "bounding" ([guidance] bounding)
    measurement: Literal["sphere_fit", "bounding"] = "sphere_fit"
    # estimator: started at the first centre, ready after this many further measurements
    ready_after_frames: int = Field(default=0, ge=0, le=1000)
    # with ready_after_frames = 0, the decision of the first frame (one centre, no velocity
    # yet) assumes the obstacle heads straight at the UAV at this speed (0: at rest)
    first_frame_speed_mps: float = Field(default=6.0, ge=0.0)
    meas_sigma_m: PositiveFloat = 0.01  # R = sigma^2 on each axis
    p0_speed_mps: PositiveFloat = 8.0  # initial velocity standard deviation
    p0_accel_mps2: PositiveFloat = 2.0  # initial acceleration standard deviation
    q_accel_m2ps4: float = Field(default=0.05, ge=0.0)  # process noise on the acceleration
    # threat test and escape: the UAV's point-mass response over the horizon
    horizon_s: PositiveFloat = 4.0
    step_s: PositiveFloat = 0.05
    buffer_m: float = Field(default=0.5, ge=0.0)  # wanted clearance beyond r_s = rho + d_sm
    n_headings: int = Field(default=24, ge=4, le=360)  # level escape directions
    aim_distance_m: PositiveFloat = 30.0  # how far ahead an escape aims (beyond: saturated)
    # vertical: an altitude command is a carrot that keeps eq 7's loop (no thrust limit) within
    # |v_z| <= vertical_speed_mps and |a_z| <= vertical_accel_mps2; escapes may climb or dive
    # (vertical_speed_mps = 0: level only, the goal's altitude commanded as it is)
    # defaults: a thrust-to-weight ratio of 2 (1 g of climb) and the 5 m/s that commercial
    # hexacopters climb and descend at (docs/robust.md)
    vertical_speed_mps: float = Field(default=5.0, ge=0.0)
    vertical_accel_mps2: PositiveFloat = 9.8
    vertical_penalty: float = Field(default=0.5, ge=0.0)  # progress given up for a vertical escape
    min_height_m: float = Field(default=1.0, ge=0.0)  # no dive below this height (z_ned = -h)
    # cruise cap: stop within the LiDAR range less this margin, after a reaction time
    cruise_cap: bool = True
    cruise_margin_m: float = Field(default=5.0, ge=0.0)
    cruise_reaction_s: float = Field(default=0.3, ge=0.0)


# Flat array read by guidance/robust.py, in this order.
(R_BUFFER, R_HORIZON, R_STEP, R_NHEAD, R_AIM_D, R_KP, R_KV, R_AMAX, R_VMAX, R_WV, R_ZV,
 R_CRUISE, R_VZMAX, R_VPEN, R_FLOOR, R_PRIOR, R_AZMAX, R_G) = range(18)  # fmt: skip
R_FIELDS = 18


def cruise_cap_mps(rp: RobustParams, cp: ControllerParams, vp: VehicleParams,
                   lp: LidarParams) -> float:  # fmt: skip
    """The highest speed from which the UAV stops within ``range - cruise_margin_m`` after
    ``cruise_reaction_s`` at its tilt-limited deceleration ``g tan(tilt)``: v t + v^2 / 2a = D;
    inf when ``cruise_cap`` is off."""
    if not rp.cruise_cap:
        return math.inf
    a = vp.gravity_mps2 * math.tan(math.radians(cp.tilt_limit_deg))
    d = max(lp.range_m - rp.cruise_margin_m, 0.0)
    t = rp.cruise_reaction_s
    return a * (-t + math.sqrt(t * t + 2.0 * d / a))


def pack_robust(rp: RobustParams, cp: ControllerParams, vp: VehicleParams, lp: LidarParams,
                speed_limit_mps: float | None) -> np.ndarray:  # fmt: skip
    """The R_* array: robust's options and the plant it predicts (eqs 7-12's gains, the tilt
    limit's acceleration, the speed limit (-1: none) and the cruise cap)."""
    return np.array([
        rp.buffer_m, rp.horizon_s, rp.step_s, float(rp.n_headings), rp.aim_distance_m,
        cp.omega_h_radps / (2.0 * cp.zeta_h), 2.0 * cp.zeta_h * cp.omega_h_radps,
        vp.gravity_mps2 * math.tan(math.radians(cp.tilt_limit_deg)),
        -1.0 if speed_limit_mps is None else speed_limit_mps,
        cp.omega_v_radps, cp.zeta_v, min(cruise_cap_mps(rp, cp, vp, lp), 1e9),
        rp.vertical_speed_mps, rp.vertical_penalty, -rp.min_height_m, rp.first_frame_speed_mps,
        rp.vertical_accel_mps2, vp.gravity_mps2,
    ])  # fmt: skip


def robust_estimator(rp: RobustParams) -> EstimatorParams:
    """The filter of ``robust``: eqs 19-21 started at the first measured centre with a wide
    velocity and acceleration prior, so that the second measurement fixes the velocity; a
    frame without points only predicts (eq 22's virtual measurement would hold the obstacle
    where it was predicted, and the next measurement's jump would read as speed)."""
    p0 = (rp.meas_sigma_m**2, rp.p0_speed_mps**2, rp.p0_accel_mps2**2)
    q = (1e-8, 1e-4, rp.q_accel_m2ps4)
    r = rp.meas_sigma_m**2
    return EstimatorParams(x0=(0.0,) * 9, p0_diag=p0 * 3, q_diag=q * 3, r_diag_m2=(r, r, r),
                           delay_steps=rp.ready_after_frames, update_on_first_detection=False,
                           init="first_measurement", unseen="predict")  # fmt: skip
