"""The LiDAR of eq 16 (OPEN-POINTS 10): the field-of-view pyramid, and its skip test."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexavoid.params import LidarParams
from hexavoid.sensing.lidar import could_see_sphere, pack_lidar, visible_points
from hexavoid.world.obstacles import sphere_surface_points

LP = LidarParams()
LID = pack_lidar(LP)
R_UAV = np.array([1.0, 2.0, -3.0])
TAN_H = math.tan(math.radians(LP.hfov_deg / 2))  # 85 deg half-width
TAN_V = math.tan(math.radians(LP.vfov_deg / 2))  # 15 deg half-height
EPS = 1e-6  # relative step across a boundary, far above rounding (~1e-15) of the test


def _uav(phi: float = 0.0, theta: float = 0.0, psi: float = 0.0) -> np.ndarray:
    x = np.zeros(12)
    x[0:3], x[6:9] = R_UAV, (phi, theta, psi)
    return x


def _sees(offset_ned, x: np.ndarray | None = None) -> bool:
    """Whether the LiDAR returns the single point R_UAV + offset_ned."""
    pt = (R_UAV + np.asarray(offset_ned, dtype=float))[None, :]
    return visible_points(pt, _uav() if x is None else x, LID).shape[0] == 1


def test_range_along_the_boresight() -> None:
    assert _sees([9.9, 0.0, 0.0])
    assert not _sees([10.1, 0.0, 0.0])
    assert _sees([LP.range_m, 0.0, 0.0])  # 0 < x_b <= d_a: the range itself is in
    assert not _sees([-1.0, 0.0, 0.0])  # behind
    assert not _sees([0.0, 0.0, 0.0])  # x_b = 0 is not ahead
    # the pyramid measures range along x_b: 9.9 m ahead and 20 m aside (22 m away) is returned
    assert _sees([9.9, 20.0, 0.0])


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_pyramid_edges(sign: float) -> None:
    xb = 5.0
    assert _sees([xb, sign * xb * TAN_H * (1 - EPS), 0.0])  # just inside +-85 deg
    assert not _sees([xb, sign * xb * TAN_H * (1 + EPS), 0.0])  # just outside
    assert _sees([xb, 0.0, sign * xb * TAN_V * (1 - EPS)])  # just inside +-15 deg
    assert not _sees([xb, 0.0, sign * xb * TAN_V * (1 + EPS)])
    # a corner: both limits at once
    assert _sees([xb, sign * xb * TAN_H * (1 - EPS), -sign * xb * TAN_V * (1 - EPS)])


def test_a_yawed_uav_sees_the_rotated_point() -> None:
    east = _uav(psi=math.pi / 2)
    assert _sees([0.0, 9.9, 0.0], east)  # east is now ahead
    assert not _sees([0.0, 10.1, 0.0], east)
    assert not _sees([9.9, 0.0, 0.0], east)  # north is now square to the left: x_b = 0
    assert not _sees([0.0, -9.9, 0.0], east)  # west is behind
    ne = _uav(psi=math.pi / 4)
    u = np.array([math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0])
    assert _sees(9.9 * u, ne) and not _sees(10.1 * u, ne)


def test_a_pitched_uav_loses_the_level_view() -> None:
    # nose up 20 deg: a level point ahead sits 20 deg below the boresight, outside +-15 deg
    up = _uav(theta=math.radians(20.0))
    assert not _sees([5.0, 0.0, 0.0], up)
    el = math.radians(20.0)  # while a point 20 deg above the horizon is straight ahead
    assert _sees([5.0 * math.cos(el), 0.0, -5.0 * math.sin(el)], up)


def test_visible_points_keeps_rows_in_order() -> None:
    pts = R_UAV + np.array([[5.0, 0.0, 0.0], [-5.0, 0.0, 0.0], [3.0, 1.0, 0.0], [20.0, 0, 0]])
    np.testing.assert_array_equal(visible_points(pts, _uav(), LID), pts[[0, 2]])
    assert visible_points(np.empty((0, 3)), _uav(), LID).shape == (0, 3)


def test_could_see_sphere_known_cases() -> None:
    x = _uav()
    assert could_see_sphere(R_UAV + [11.0, 0.0, 0.0], 2.0, x, LID)  # front face within range
    assert not could_see_sphere(R_UAV + [12.5, 0.0, 0.0], 2.0, x, LID)  # beyond d_a
    assert not could_see_sphere(R_UAV + [-2.5, 0.0, 0.0], 2.0, x, LID)  # wholly behind
    assert could_see_sphere(R_UAV, 2.0, x, LID)  # around the sensor


@settings(max_examples=100, deadline=None)
@given(
    st.tuples(*(st.floats(-15.0, 15.0),) * 3),
    st.floats(0.3, 3.0),
    st.floats(-0.35, 0.35),
    st.floats(-0.35, 0.35),
    st.floats(-math.pi, math.pi),
)
def test_could_see_sphere_is_never_false_when_points_are_visible(
    offset, radius, phi, theta, psi
) -> None:
    """The loop skips a sphere when could_see_sphere is False; that must never drop points."""
    x = _uav(phi, theta, psi)
    centre = R_UAV + np.array(offset)
    cloud = sphere_surface_points(radius, 0.1) + centre
    if visible_points(cloud, x, LID).shape[0] > 0:
        assert could_see_sphere(centre, radius, x, LID)
