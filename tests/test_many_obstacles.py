"""Worlds with any number of obstacles (issue 16, parts 1 and 5): a scenario's repeated
``[[obstacles]]``, the per-obstacle truth in ``summary.json``, the counts of each obstacle's
returned points (copied with a sighting, bit for bit), the generator's ``draw.n_obstacles``,
and the refusals of too many."""

from __future__ import annotations

import hashlib
import json
import struct
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from hexavoid.campaign.bound import encounter_bound, obstacle_rows
from hexavoid.campaign.montecarlo import (
    _fov_state,
    _in_fov,
    draw_encounter,
    encounter_scenario,
    scenario_rng,
)
from hexavoid.campaign.spec import load_campaign_spec
from hexavoid.cli import MAX_ERROR_CHARS, main
from hexavoid.errors import UserError
from hexavoid.sensing.lidar import pack_lidar
from hexavoid.sim.budget import MAX_OBSTACLES
from hexavoid.sim.loop import nominal_flight, simulate, simulate_sighted
from hexavoid.sim.result import SimResult
from hexavoid.sim.scenario import Scenario, ScenarioError, load_scenario
from hexavoid.sim.stepper import Stepper

EXAMPLE = Path(__file__).resolve().parents[1] / "scenarios" / "examples" / "three_obstacles.toml"
ALGORITHMS = ["proposed", "baseline", "none", "robust"]
MANY = ["draw.n_obstacles={low=2, high=5}"]


def _refused(code: int, err: str, named: str) -> None:
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert len(err) <= MAX_ERROR_CHARS + 1, err
    assert named in err, err


def _per_obstacle(sc: Scenario, res: SimResult) -> list[dict]:
    """Each obstacle's closest approach and first detection, from the states and the loop's
    counts with plain numpy (independently of SimResult.obstacles)."""
    tr = res.trace
    t = tr["t_s"]
    r = np.column_stack([tr[f"{a}_ned_m"] for a in "xyz"])
    spf = sc.steps_per_frame
    out = []
    for i, o in enumerate(sc.obstacles):
        c = (np.array(o.position_ned_m) + np.array(o.velocity_ned_mps) * t[:, None]
             + 0.5 * np.array(o.acceleration_ned_mps2) * t[:, None] ** 2)  # fmt: skip
        sep = np.maximum(0.0, np.linalg.norm(r - c, axis=1) - o.radius_m)
        k = int(np.nanargmin(sep))
        frames = np.flatnonzero(tr.visible[: -(-t.size // spf), i] > 0)
        out.append({"min_separation_m": round(float(sep[k]), 6),
                    "min_separation_time_s": round(float(t[k]), 6),
                    "first_detection_time_s": round(float(t[frames[0] * spf]), 6)
                    if frames.size else None})  # fmt: skip
    return out


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_three_obstacles_fly_with_every_algorithm(algorithm: str) -> None:
    sc = load_scenario(EXAMPLE, [f"guidance.algorithm={algorithm}"])
    assert len(sc.obstacles) == 3
    res = simulate(sc)
    s, per = res.summary, res.obstacles
    assert per == _per_obstacle(sc, res)
    assert s["min_separation_m"] == min(o["min_separation_m"] for o in per)
    seen = [o["first_detection_time_s"] for o in per if o["first_detection_time_s"] is not None]
    assert s["first_detection_time_s"] == min(seen)
    # the merged cloud's count is the obstacles' counts summed, in every frame sensed
    n_frames = -(-res.trace["t_s"].size // sc.steps_per_frame)
    counts = res.trace.visible[:n_frames]
    frame_counts = res.trace["n_visible"][:: sc.steps_per_frame]
    assert np.array_equal(counts.sum(axis=1), frame_counts)
    assert res.summary_file()["obstacles"] == per


def test_the_example_sees_every_obstacle_and_none_collides_with_one() -> None:
    res = simulate(load_scenario(EXAMPLE, ["guidance.algorithm=none"]))
    assert all(o["first_detection_time_s"] is not None for o in res.obstacles)
    assert res.summary["collided"]  # with no avoidance it hits one of them
    assert sum(o["min_separation_m"] == 0.0 for o in res.obstacles) >= 1


@pytest.mark.parametrize("name", ["sim1", "sim2"])
def test_one_obstacles_entry_is_the_summarys(name: str) -> None:
    res = simulate(load_scenario(name))
    s = res.summary
    assert res.obstacles == [{k: s[k] for k in ("min_separation_m", "min_separation_time_s",
                                                "first_detection_time_s")}]  # fmt: skip
    assert "obstacles" not in s  # the summary of the API (and the goldens) as before


def test_hexavoid_run_writes_each_obstacle(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "run"
    assert main(["run", str(EXAMPLE), "--out", str(out)]) == 0
    on_disk = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert len(on_disk["obstacles"]) == 3
    assert on_disk["min_separation_m"] == min(o["min_separation_m"] for o in on_disk["obstacles"])
    assert (out / "figures" / "trajectory_3d.png").stat().st_size > 0


def test_the_trajectory_figure_draws_every_obstacle() -> None:
    fig = simulate(load_scenario(EXAMPLE, ["guidance.algorithm=baseline"])).plot()
    labels = [t.get_text() for ax in fig.axes for t in
              (ax.get_legend().get_texts() if ax.get_legend() else [])]  # fmt: skip
    labels += [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    labels += [h.get_label() for ax in fig.axes for h in ax.get_legend_handles_labels()[0]]
    for i in range(3):
        assert any(label.startswith(f"obstacle {i} at its min. separation") for label in labels)


# ---- the counts of each obstacle's points, copied with a sighting ----


def _same(a: SimResult, b: SimResult) -> None:
    for name, column in a.trace.items():
        assert np.array_equal(column, b.trace[name], equal_nan=True), name
    assert np.array_equal(a.trace.visible, b.trace.visible, equal_nan=True)
    assert {**a.summary, "wall_time_s": 0} == {**b.summary, "wall_time_s": 0}
    assert a.obstacles == b.obstacles


def _many_scenarios(n: int) -> list[Scenario]:
    spec = load_campaign_spec("sim3", MANY)
    out = []
    for index in range(n):
        enc = draw_encounter(scenario_rng(spec.seed, index), spec)
        out += [encounter_scenario(spec, index, enc, a) for a in ("proposed", "baseline", "none")]
    return out


@pytest.mark.parametrize("index", range(3))
def test_a_sighting_of_several_obstacles_is_copied_bit_for_bit(index: int) -> None:
    runs = _many_scenarios(index + 1)[-3:]
    assert len(runs[0].obstacles) >= 2
    nominal = nominal_flight(runs[0])
    _, sighting = simulate_sighted(runs[2])  # none's
    for sc in runs:
        _same(simulate(sc), simulate_sighted(sc, nominal, sighting)[0])


def test_the_stepper_writes_the_same_counts() -> None:
    for algorithm in ALGORITHMS:
        sc = load_scenario(EXAMPLE, [f"guidance.algorithm={algorithm}"])
        st = Stepper(sc)
        while not st.done:
            st.observe()
            st.step_builtin()
        _same(simulate(sc), st.result())


# ---- the generator ----

# The encounters of sim3 (seed 7, indices 0-299) as the generator drew them before
# draw.n_obstacles existed (main at e77ff28), hashed: each encounter's 16 floats and its
# rejected draws and exclusion, in order.
BEFORE = {
    "kept": "4c4b96eab9038ba144960d56ac29128c24e50bba5c2c7cd595de068cc42c4111",
    "drawn": "6e51d577d1693f80fbc310e3a3c988b0a2ce5516f280995e26193c045367a8c7",
    "start_bearing": "020816637406fad6417d9ea70988da5943aa9aec3c2bdf50dc055cd80cbff85c",
}
MODES = {"kept": [], "drawn": ["draw.count=drawn"],
         "start_bearing": ["draw.fov_exclusion=start_bearing"]}  # fmt: skip


def _digest(sets: list[str], first_only: bool = False) -> str:
    spec = load_campaign_spec("sim3", sets)
    h = hashlib.sha256()
    for index in range(300):
        e = draw_encounter(scenario_rng(7, index), spec)
        assert first_only or e.more == ()
        vals = [e.l_p_m, e.t_go_s, e.v_o_mps, e.a_o_mps2, e.theta_p_rad, e.varphi_p_rad,
                e.radius_m, *e.r0_ned, *e.v0_ned, *e.a_ned]  # fmt: skip
        h.update(struct.pack("<16d", *vals))
        h.update(struct.pack("<q?", e.rejected_draws, e.excluded))
    return h.hexdigest()


@pytest.mark.parametrize("mode", sorted(MODES))
def test_one_obstacle_draws_the_encounters_it_drew_before(mode: str) -> None:
    assert _digest(MODES[mode]) == BEFORE[mode]
    assert _digest([*MODES[mode], "draw.n_obstacles={low=1, high=1}"]) == BEFORE[mode]


def test_several_obstacles_are_drawn_after_the_first() -> None:
    spec1 = load_campaign_spec("sim3")
    spec = load_campaign_spec("sim3", MANY)
    uav = spec.base.uav
    heading = np.subtract(uav.goal_ned_m, uav.position_ned_m)
    heading /= np.linalg.norm(heading)
    lid = pack_lidar(spec.base.lidar.model_copy(update={"range_m": float("inf")}))
    x_fov = _fov_state(np.radians(uav.yaw_deg))
    counts = []
    for index in range(200):
        one = draw_encounter(scenario_rng(3, index), spec1)
        many = draw_encounter(scenario_rng(3, index), spec)
        assert many == replace(one, more=many.more)  # the first as before, then the others
        counts.append(len(many.obstacles))
        assert len({(o.l_p_m, o.theta_p_rad) for o in many.obstacles}) == len(many.obstacles)
        for o in many.obstacles:  # each its own impact point on the path, each kept alone
            assert o.t_go_s > spec.draw.min_time_to_go_s and not o.excluded
            r_p = tuple(np.add(uav.position_ned_m, o.l_p_m * heading).tolist())
            assert _in_fov(o.r0_ned, r_p, x_fov, lid)  # seen from its own impact point
    assert set(counts) == {2, 3, 4, 5}


def test_drawn_mode_excludes_a_scenario_when_one_obstacle_is() -> None:
    spec = load_campaign_spec("sim3", ["draw.count=drawn", *MANY])
    encs = [draw_encounter(scenario_rng(5, i), spec) for i in range(300)]
    later = [e for e in encs if any(o.excluded for o in e.more)]
    assert later and all(e.excluded for e in later)  # the first kept, a later one excluded
    assert all(e.more == () for e in encs if e.excluded and e not in later)  # the first's


@pytest.mark.parametrize(
    ("value", "named"),
    [("{low=0, high=2}", "n_obstacles.low"), ("{low=3, high=2}", "high (2) must be >= low"),
     (f"{{low=1, high={MAX_OBSTACLES + 1}}}", "n_obstacles.high"),
     ("{low=1.5, high=2}", "n_obstacles.low"), ("3", "n_obstacles")],
)  # fmt: skip
def test_a_bad_count_is_one_line(value: str, named: str, tmp_path: Path,
                                 capsys: pytest.CaptureFixture) -> None:  # fmt: skip
    code = main(["campaign", "sim3", "--n", "1", "--no-plots", "--out", str(tmp_path / "o"),
                 "--set", f"draw.n_obstacles={value}"])  # fmt: skip
    _refused(code, capsys.readouterr().err, named)


def test_the_budget_counts_every_drawn_obstacle() -> None:
    load_campaign_spec("sim3", MANY)
    with pytest.raises(ScenarioError, match="draw.radius_m.high"):  # 64 x 11 310 points is fine,
        load_campaign_spec("sim3", ["draw.n_obstacles={low=1, high=64}",  # 64 x 2.5e5 is not
                                    "draw.radius_m={low=1.0, high=14.0}"])  # fmt: skip


# ---- the bound, against every obstacle ----


def test_the_bound_scores_against_every_obstacle() -> None:
    spec = load_campaign_spec("sim3", MANY)
    index = next(
        i for i in range(50) if len(draw_encounter(scenario_rng(spec.seed, i), spec).obstacles) >= 3
    )
    enc = draw_encounter(scenario_rng(spec.seed, index), spec)
    sc = encounter_scenario(spec, index, enc, "none")
    assert obstacle_rows(sc).shape == (len(enc.obstacles), 10)
    res = simulate(sc)
    b = encounter_bound(sc, res)
    assert b.min_separation_m >= res.summary["min_separation_m"]  # none's flight is one of them
    # scored against the first obstacle alone, the bound is never below the one of all
    first = sc.model_copy(update={"obstacles": sc.obstacles[:1]})
    alone = encounter_bound(first, simulate(first))
    assert alone.min_separation_m >= res.obstacles[0]["min_separation_m"]


# ---- too many ----


def _toml(n: int) -> str:
    one = "[[obstacles]]\nradius_m = 0.5\nposition_ned_m = [30.0, 0.0, -3.0]\n"
    return ('name = "many"\nduration_s = 2.0\n[uav]\ngoal_ned_m = [25.0, 0.0, -3.0]\n'
            + one * n)  # fmt: skip


def test_the_limit_of_obstacles_flies(tmp_path: Path) -> None:
    path = tmp_path / "limit.toml"
    path.write_text(_toml(MAX_OBSTACLES), encoding="utf-8")
    res = simulate(load_scenario(path))
    assert len(res.obstacles) == MAX_OBSTACLES and res.trace.visible.shape[1] == MAX_OBSTACLES


@pytest.mark.parametrize("n", [MAX_OBSTACLES + 1, 10_000])
def test_a_huge_obstacle_count_is_one_line(n: int, tmp_path: Path,
                                           capsys: pytest.CaptureFixture) -> None:  # fmt: skip
    path = tmp_path / "many.toml"
    path.write_text(_toml(n), encoding="utf-8")
    code = main(["run", str(path), "--no-plots", "--out", str(tmp_path / "o")])
    _refused(code, capsys.readouterr().err, f"limit {MAX_OBSTACLES}")
    with pytest.raises(ScenarioError, match="obstacles"):
        load_scenario(path)
    assert issubclass(ScenarioError, UserError)


def test_the_total_of_surface_points_is_limited(tmp_path: Path) -> None:
    big = "[[obstacles]]\nradius_m = 30.0\nposition_ned_m = [90.0, 0.0, -3.0]\n"  # 1.13e6 points
    path = tmp_path / "big.toml"
    path.write_text(_toml(0) + big * 2, encoding="utf-8")
    with pytest.raises(ScenarioError, match="in all"):
        load_scenario(path)
