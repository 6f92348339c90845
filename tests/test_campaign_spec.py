"""Campaign spec files: the shipped sim3, and one-line errors naming the bad field."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from hexavoid.campaign.spec import load_campaign_spec
from hexavoid.errors import UserError

GOOD = """
name = "t"
algorithms = ["proposed", "none"]
[base]
duration_s = 10.0
[base.uav]
goal_ned_m = [25.0, 0.0, -3.0]
[draw]
speed_mps = { low = 2.0, high = 6.0 }
"""


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "spec.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_sim3_is_the_papers_campaign():
    spec = load_campaign_spec("sim3")
    d = spec.draw
    assert spec.n_scenarios == 500
    assert spec.algorithms == ["proposed", "baseline", "none"]
    assert (d.impact_distance_m.low, d.impact_distance_m.high) == (0.0, 25.0)
    assert d.avg_speed_mps == 3.5 and d.min_time_to_go_s == 2.0
    assert (d.speed_mps.low, d.speed_mps.high) == (2.0, 6.0)
    assert (d.accel_mps2.low, d.accel_mps2.high) == (0.0, 2.0)
    assert (d.theta_deg.high, d.varphi_deg.high) == (180.0, 360.0)
    assert (d.radius_m.low, d.radius_m.high) == (1.0, 3.0)
    assert spec.base.uav.position_ned_m == (0.0, 0.0, -3.0)
    assert spec.base.uav.goal_ned_m == (25.0, 0.0, -3.0)
    assert spec.base.guidance.profile == "paper" and spec.series_stride == 10
    # long enough to reach the farthest impact point at v_avg, whatever the stop rule does
    assert spec.base.duration_s > d.impact_distance_m.high / d.avg_speed_mps


def test_a_good_file_loads(tmp_path):
    spec = load_campaign_spec(_write(tmp_path, GOOD))
    assert spec.algorithms == ["proposed", "none"]
    assert spec.draw.speed_mps.high == 6.0 and spec.base.duration_s == 10.0


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (("[base]", "[base]\nbogus = 1"), "base.bogus: unknown key"),
        (("[base.uav]", "[base.uav]\nbogus = 1"), "base.uav.bogus: unknown key"),
        (('name = "t"', 'name = "t"\nbogus = 1'), "bogus: unknown key"),
        (("[draw]", "[draw]\nbogus = 1"), "draw.bogus: unknown key"),
        (("high = 6.0 }", "high = 6.0, mid = 1.0 }"), "draw.speed_mps.mid: unknown key"),
        (("high = 6.0", "high = nan"), "draw.speed_mps.high"),
        (("high = 6.0", "high = inf"), "draw.speed_mps.high"),
        (("high = 6.0", 'high = "6"'), "draw.speed_mps.high"),
        (("high = 6.0", "high = 1.0"), "draw.speed_mps: high (1.0) must be >= low (2.0)"),
        (("duration_s = 10.0", "duration_s = nan"), "base.duration_s"),
        (("duration_s = 10.0", "duration_s = true"), "base.duration_s"),
        (('"none"]', '"none", "none"]'), "algorithms: listed twice"),
        (('"none"]', '"bogus"]'), "algorithms.1"),
        (("[base.uav]", "[base.guidance]\nalgorithm = \"none\"\n[base.uav]"),
         "base.guidance.algorithm: not allowed"),
        (("[draw]", "[[base.obstacles]]\nradius_m = 1.0\nposition_ned_m = [9.0, 0.0, -3.0]\n"
                    "[draw]"), "base.obstacles: not allowed"),
        (('name = "t"', 'name = "t"\nseries_period_s = 0.015'), "series_period_s (0.015)"),
        (('name = "t"', 'name = "t"\nn_scenarios = 0'), "n_scenarios"),
        (("goal_ned_m = [25.0, 0.0, -3.0]", "goal_ned_m = [0.0, 0.0, -3.0]"),
         "base.uav.goal_ned_m: must differ"),
    ],
)  # fmt: skip
def test_bad_files_name_the_field(tmp_path, change, field):
    old, new = change
    assert old in GOOD
    path = _write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(UserError) as err:
        load_campaign_spec(path)
    msg = str(err.value)
    assert field in msg and "\n" not in msg, msg


def test_overrides_reach_nested_fields():
    spec = load_campaign_spec("sim3", ["base.duration_s=12", "algorithms=[\"none\"]",
                                       "draw.radius_m.high=2.5"])  # fmt: skip
    assert spec.base.duration_s == 12.0 and spec.algorithms == ["none"]
    assert math.isclose(spec.draw.radius_m.high, 2.5)
    with pytest.raises(UserError, match="draw.nope"):
        load_campaign_spec("sim3", ["draw.nope=1"])
