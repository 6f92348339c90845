"""A rotor limit (``vehicle.max_thrust_to_weight``): off in Table 1, and when set the rotors
saturate as a real vehicle's do."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexavoid.params import ControllerParams, VehicleParams
from hexavoid.sim.inner_loop import fly
from hexavoid.vehicle.control import pack_controller
from hexavoid.vehicle.dynamics import V_W2MAX, pack_vehicle
from hexavoid.vehicle.mixer import allocation_matrix, allocation_pinv, mix


def test_no_limit_by_default_and_the_cap_lifts_the_ratio() -> None:
    assert pack_vehicle(VehicleParams())[V_W2MAX] == math.inf
    vp = VehicleParams(max_thrust_to_weight=2.0)
    w2_max = pack_vehicle(vp)[V_W2MAX]
    assert 6 * vp.thrust_coeff_Ns2 * w2_max == pytest.approx(2.0 * vp.mass_kg * vp.gravity_mps2)
    B, B_pinv = allocation_matrix(vp), allocation_pinv(vp)
    w2, u = mix(np.array([1e4, 0.0, 0.0, 0.0]), B, B_pinv, w2_max)  # far beyond the rotors
    assert np.allclose(w2, w2_max) and u[0] == pytest.approx(2.0 * vp.mass_kg * vp.gravity_mps2)
    assert np.allclose(mix(np.array([1e4, 0.0, 0.0, 0.0]), B, B_pinv)[1][0], 1e4)  # no cap


@pytest.mark.parametrize("ratio", [None, 1.5, 2.0])
def test_a_climb_command_accelerates_at_most_the_ratio_less_one_g(ratio: float | None) -> None:
    """From hover, a point 100 m above: the upward acceleration is (ratio - 1) g at most."""
    vp = VehicleParams(max_thrust_to_weight=ratio)
    veh, ctl = pack_vehicle(vp), pack_controller(ControllerParams(), None)
    B, B_pinv = allocation_matrix(vp), allocation_pinv(vp)
    n, dt = 200, 0.01
    x = np.zeros(12)
    x[2] = -3.0
    states, wrenches, v_ned = np.empty((n, 12)), np.empty((n, 4)), np.empty((n, 3))
    _, ok = fly(x, np.array([0.0, 0.0, -103.0]), 0.0, ctl, veh, B, B_pinv, dt, states,
                wrenches, v_ned)  # fmt: skip
    assert ok
    up = -np.diff(v_ned[:, 2]) / dt  # NED: up is -z
    g = vp.gravity_mps2
    if ratio is None:
        assert up.max() > 5.0 * g  # eq 7's thrust grows with the height error, unbounded
    else:
        assert up.max() <= (ratio - 1.0) * g + 1e-6 and up.max() > 0.9 * (ratio - 1.0) * g
