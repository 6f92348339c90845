"""Table 1 of the paper: every physical and tuning constant, with its unit, in one place.

The values are the paper's (OPEN-POINTS 2: the omega gains are rad/s, not rad/s^2).
Each section can be overridden field by field from a scenario file.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator

from hexavoid.validation import Model, PositiveFloat, Vec3, Vec9

__all__ = ["VehicleParams", "ControllerParams", "LidarParams", "EstimatorParams", "MAX_DELAY_STEPS"]

MAX_DELAY_STEPS = 1_000_000  # the filter's delay, in LiDAR frames (the paper's: 5)


class VehicleParams(Model):
    """Hexacopter rigid body and rotors (Table 1, 'Hexacopter dynamics')."""

    mass_kg: PositiveFloat = 2.356
    inertia_kgm2: Vec3 = (1.676e-1, 1.676e-1, 2.974e-1)  # Jx, Jy, Jz
    arm_length_m: PositiveFloat = 0.5  # l
    thrust_coeff_Ns2: PositiveFloat = 1.1e-1  # k_f  [N s^2] per (rad/s)^2
    drag_coeff_Nms2: PositiveFloat = 5.2e-2  # k_tau [N m s^2]
    gravity_mps2: PositiveFloat = 9.8
    # Table 1 gives no rotor limit (None: none). A number caps every rotor's w^2 so that all
    # six at the cap lift this many times the weight: the climb and the attitude authority
    # then saturate as a real vehicle's do (a hexacopter's is typically 1.5-3).
    max_thrust_to_weight: float | None = Field(default=None, gt=1.0)

    @field_validator("inertia_kgm2")
    @classmethod
    def _inertia_positive(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        if min(v) <= 0.0:
            raise ValueError(f"moments of inertia must be > 0, got {min(v)!r}")
        return v


class ControllerParams(Model):
    """PD gains of eqs 7-15 (Table 1, 'Hexacopter controller'); omegas in rad/s."""

    omega_v_radps: PositiveFloat = 3.0
    zeta_v: PositiveFloat = 0.8
    omega_h_radps: PositiveFloat = 3.0
    zeta_h: PositiveFloat = 0.8
    omega_phi_radps: PositiveFloat = 15.0
    zeta_phi: PositiveFloat = 0.7
    omega_theta_radps: PositiveFloat = 15.0
    zeta_theta: PositiveFloat = 0.7
    omega_psi_radps: PositiveFloat = 5.0
    zeta_psi: PositiveFloat = 0.9
    tilt_limit_deg: float = Field(default=20.0, gt=0.0, lt=90.0)  # |phi_d|, |theta_d| limit
    dt_s: PositiveFloat = 0.01  # integration and control step


class LidarParams(Model):
    """The LiDAR of eq. 16 (Table 1, 'LiDAR sensor')."""

    period_s: PositiveFloat = 0.1  # Delta t_l
    range_m: PositiveFloat = 10.0  # d_a
    hfov_deg: float = Field(default=170.0, gt=0.0, lt=180.0)  # H_fv
    vfov_deg: float = Field(default=30.0, gt=0.0, lt=180.0)  # V_fv


class EstimatorParams(Model):
    """The 9-state Kalman filter (Table 1, 'Kalman filter'); state order of eq. 19."""

    x0: Vec9 = (0.0,) * 9
    p0_diag: Vec9 = (0.0,) * 9
    q_diag: Vec9 = (1e-8, 1e-4, 1.0, 1e-8, 1e-4, 1.0, 1e-8, 1e-4, 1.0)
    r_diag_m2: Vec3 = (1e-8, 1e-8, 1e-8)
    # LiDAR steps before guidance uses the filter
    delay_steps: int = Field(default=5, ge=0, le=MAX_DELAY_STEPS)
    # OPEN-POINTS 12: the paper's Fig. 8 shows the estimate still zero at first detection.
    update_on_first_detection: bool = False
    # OPEN-POINTS 18: "zero" is Table 1's x0; "first_measurement" starts at the first centre.
    init: Literal["zero", "first_measurement"] = "zero"
    # a frame without points: eq 22's virtual measurement (the paper), or the prediction alone
    unseen: Literal["virtual_measurement", "predict"] = "virtual_measurement"

    @field_validator("p0_diag", "q_diag")
    @classmethod
    def _variances_nonnegative(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        if min(v) < 0.0:
            raise ValueError(f"variances must be >= 0, got {min(v)!r}")
        return v

    @field_validator("r_diag_m2")
    @classmethod
    def _noise_positive(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        if min(v) <= 0.0:  # R > 0 keeps the innovation covariance invertible
            raise ValueError(f"measurement variances must be > 0, got {min(v)!r}")
        return v
