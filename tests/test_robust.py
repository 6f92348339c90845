"""``robust``: its sphere fit, its decision's rules on built encounters, its options and the
import rule of the modules that decide (they never see the true obstacle)."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest

from hexavoid.guidance.command import new_memory
from hexavoid.guidance.proposed import AVOID, GOAL
from hexavoid.guidance.robust import (
    M_AVOIDING,
    M_CHOICE,
    _aim_z,
    first_frame_estimate,
    predicted_gap,
    robust_decision,
)
from hexavoid.guidance.robust_params import (
    R_AIM_D,
    R_AZMAX,
    R_FLOOR,
    R_KP,
    R_VZMAX,
    R_WV,
    R_ZV,
    RobustParams,
    cruise_cap_mps,
    pack_robust,
    robust_estimator,
)
from hexavoid.params import ControllerParams, LidarParams, VehicleParams
from hexavoid.perception.bounding import ENCLOSE_ALL, bounding_sphere, farthest_pair_work
from hexavoid.perception.sphere_fit import fit_sphere, sphere_fit
from hexavoid.sim.scenario import load_scenario
from hexavoid.world.obstacles import sphere_surface_points

SRC = Path(__file__).parent.parent / "src" / "hexavoid"


def _plant(**options: float) -> np.ndarray:
    return pack_robust(RobustParams(**options), ControllerParams(), VehicleParams(),
                       LidarParams(), 3.5)  # fmt: skip


def _cap(centre: np.ndarray, radius: float, toward: np.ndarray, half_angle_deg: float,
         spacing: float = 0.1) -> np.ndarray:  # fmt: skip
    """The points of a lattice sphere within ``half_angle_deg`` of the unit ``toward``."""
    pts = sphere_surface_points(radius, spacing)
    keep = pts @ toward >= radius * math.cos(math.radians(half_angle_deg))
    return pts[keep] + centre


# --- the sphere fit -----------------------------------------------------------------------


@pytest.mark.parametrize(("radius", "half_angle"), [(1.0, 20.0), (2.2, 35.0), (3.0, 90.0)])
def test_fit_is_exact_on_noise_free_caps(radius: float, half_angle: float) -> None:
    centre = np.array([12.0, -3.5, -2.0])
    toward = np.array([-1.0, 0.3, 0.1]) / np.linalg.norm([-1.0, 0.3, 0.1])
    pts = _cap(centre, radius, toward, half_angle)
    assert len(pts) >= 4
    ok, cx, cy, cz, rho = fit_sphere(pts)
    assert ok
    np.testing.assert_allclose([cx, cy, cz], centre, atol=1e-7)
    assert rho == pytest.approx(radius, abs=1e-7)


def test_fit_matches_lstsq_on_noisy_points() -> None:
    """The algebraic least-squares sphere, solved by numpy on the uncentred system."""
    rng = np.random.default_rng(3)
    pts = _cap(np.array([5.0, 1.0, -3.0]), 2.0, np.array([-1.0, 0.0, 0.0]), 40.0)
    pts = pts + rng.normal(scale=0.02, size=pts.shape)
    A = np.column_stack([2.0 * pts, np.ones(len(pts))])
    sol = np.linalg.lstsq(A, (pts**2).sum(axis=1), rcond=None)[0]
    want_rho = math.sqrt(sol[3] + sol[:3] @ sol[:3])
    ok, cx, cy, cz, rho = fit_sphere(pts)
    assert ok
    np.testing.assert_allclose([cx, cy, cz], sol[:3], rtol=0, atol=1e-8)
    assert rho == pytest.approx(want_rho, abs=1e-8)


def test_fit_falls_back_to_the_enclosing_sphere() -> None:
    work = farthest_pair_work(8)
    few = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])  # 3 points
    flat = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0],
                     [0.5, 0.5, 0.0]])  # coplanar  # fmt: skip
    for pts in (few, flat, few[:1]):
        assert not fit_sphere(pts)[0]
        c, r = sphere_fit(pts, work)
        c_ref, r_ref = bounding_sphere(pts, ENCLOSE_ALL, work)
        np.testing.assert_array_equal(c, c_ref)
        assert r == r_ref


# --- the decision -------------------------------------------------------------------------


def _xhat(pos: tuple[float, float, float], vel: tuple[float, float, float]) -> np.ndarray:
    x = np.zeros(9)
    x[0::3], x[1::3] = pos, vel
    return x


R_UAV, V_UAV, GOAL_NED = np.array([0.0, 0.0, -3.0]), np.array([3.5, 0.0, 0.0]), np.array(
    [25.0, 0.0, -3.0])  # fmt: skip


def _straight_line_gap(xhat: np.ndarray, r_s: float, horizon: float) -> float:
    """The UAV held at its velocity, the obstacle at its: the least centre distance - r_s."""
    t = np.linspace(0.0, horizon, 4001)[:, None]
    uav = R_UAV + V_UAV * t
    obs = xhat[0::3] + xhat[1::3] * t
    return float(np.min(np.linalg.norm(uav - obs, axis=1)) - r_s)


def test_an_obstacle_off_the_path_is_no_threat() -> None:
    p, mem = _plant(), new_memory(0.0)
    xhat = _xhat((10.0, 9.0, -3.0), (0.0, 0.0, 0.0))
    assert _straight_line_gap(xhat, 3.0, 4.0) > 2.0  # the test's own answer: far off the path
    mode, aim = robust_decision(R_UAV, V_UAV, xhat, 3.0, GOAL_NED, mem, p)
    assert mode == GOAL
    np.testing.assert_array_equal(aim, GOAL_NED)  # the goal as it is: the nominal flight's
    assert mem[M_AVOIDING] == 0.0


def test_an_obstacle_on_the_path_is_avoided_level_and_clear() -> None:
    """A sphere at rest 9 m ahead on the path: a threat; with vertical escapes off the aim is
    level, off the path, and flown straight at 3.5 m/s it would clear r_s."""
    p, mem = _plant(vertical_speed_mps=0.0), new_memory(0.0)
    xhat = _xhat((9.0, 0.0, -3.0), (0.0, 0.0, 0.0))
    r_s = 3.0
    assert _straight_line_gap(xhat, r_s, 4.0) < 0.0
    mode, aim = robust_decision(R_UAV, V_UAV, xhat, r_s, GOAL_NED, mem, p)
    assert mode == AVOID and mem[M_AVOIDING] == 1.0
    assert aim[2] == GOAL_NED[2]
    u = (aim - R_UAV)[:2] / np.linalg.norm((aim - R_UAV)[:2])
    # the test's answer: the ray from the UAV along u passes the centre by more than r_s
    # or turns away from it (the point mass needs room to turn: compare with a margin)
    along = 9.0 * u[0]
    miss = math.sqrt(max(81.0 - along**2, 0.0)) if along > 0.0 else 9.0
    assert miss > r_s - 0.5
    assert abs(u[1]) > 0.3  # it turns off the path


def _exhaustive_choice(xhat: np.ndarray, r_s: float, held: int, p: np.ndarray) -> int:
    """The documented rule, every candidate predicted whole: the clear one (gap >= buffer)
    of most progress (the first of equals), the held one if clear and within 0.25 of it,
    else the one of largest gap."""
    n, buffer, best, best_score, most, most_gap = 24, 0.5, -1, -math.inf, -1, -math.inf
    psi = math.atan2(GOAL_NED[1] - R_UAV[1], GOAL_NED[0] - R_UAV[0])
    gaps, scores = {}, {}
    for h in range(n + 1):
        far = R_UAV.copy()
        if h < n:
            far[:2] += p[R_AIM_D] * np.array([math.cos(psi + 2 * math.pi * h / n),
                                              math.sin(psi + 2 * math.pi * h / n)])  # fmt: skip
        for v, target_z in enumerate((GOAL_NED[2], -1e9, p[R_FLOOR])):
            k = 3 * h + v
            gaps[k] = predicted_gap(R_UAV, V_UAV, far, target_z, xhat, r_s, p)[0]
            scores[k] = (math.cos(2 * math.pi * h / n) if h < n else 0.0) - (0.5 if v else 0.0)
            if gaps[k] > most_gap:
                most, most_gap = k, gaps[k]
            if gaps[k] >= buffer and scores[k] > best_score:
                best, best_score = k, scores[k]
    if best < 0:
        return most
    if held >= 0 and gaps[held] >= buffer and scores[held] >= best_score - 0.25:
        return held
    return best


@pytest.mark.parametrize("seed", range(6))
def test_the_ordered_search_chooses_as_predicting_every_candidate_whole(seed: int) -> None:
    """robust predicts candidates in order of score and stops early; on random threats its
    choice is the exhaustive rule's, written out above, held choice or none."""
    rng = np.random.default_rng(seed)
    p = _plant()
    for _ in range(8):
        pos = (rng.uniform(4.0, 12.0), rng.uniform(-4.0, 4.0), -3.0 + rng.uniform(-2.0, 2.0))
        xhat = _xhat(pos, (rng.uniform(-6.0, 0.0), rng.uniform(-3.0, 3.0), rng.uniform(-1, 1)))
        r_s = rng.uniform(2.5, 5.0)
        held = int(rng.integers(-1, 75))
        mem = new_memory(0.0)
        mem[M_AVOIDING], mem[M_CHOICE], mem[7] = float(held >= 0), float(max(held, 0)), 1.0
        mode, _ = robust_decision(R_UAV, V_UAV, xhat, r_s, GOAL_NED, mem, p)
        if mode == AVOID:
            assert int(mem[M_CHOICE]) == _exhaustive_choice(xhat, r_s, held, p)


def test_the_avoidance_is_held_until_the_closest_approach_has_passed() -> None:
    p, mem = _plant(), new_memory(0.0)
    r_s = 3.0
    coming = _xhat((12.0, 0.0, -3.0), (-2.0, 0.0, 0.0))
    assert robust_decision(R_UAV, V_UAV, coming, r_s, GOAL_NED, mem, p)[0] == AVOID
    # still ahead, the goal path still blocked: held
    assert robust_decision(R_UAV, V_UAV, coming, r_s, GOAL_NED, mem, p)[0] == AVOID
    # the obstacle now behind and leaving: the closest approach is behind, the goal is clear
    gone = _xhat((-6.0, 0.0, -3.0), (-4.0, 0.0, 0.0))
    mode, aim = robust_decision(R_UAV, V_UAV, gone, r_s, GOAL_NED, mem, p)
    assert mode == GOAL and mem[M_AVOIDING] == 0.0
    np.testing.assert_array_equal(aim, GOAL_NED)


def test_the_first_frame_assumes_the_obstacle_heads_at_the_uav() -> None:
    xhat = _xhat((3.0, 4.0, -3.0), (0.0, 0.0, 0.0))
    est = first_frame_estimate(R_UAV, xhat, 6.0)
    np.testing.assert_allclose(est[0::3], [3.0, 4.0, -3.0])
    np.testing.assert_allclose(est[1::3], [-3.6, -4.8, 0.0])  # 6 m/s along (-3, -4, 0) / 5
    np.testing.assert_array_equal(est[2::3], 0.0)


def test_the_predicted_gap_of_a_hover_against_a_crossing_obstacle() -> None:
    """Hovering (aim = here, at rest), an obstacle crossing 4 m away at 2 m/s: its least
    centre distance is 4 m, at t = 2 s (the test's own algebra)."""
    p = _plant()
    here = np.array([0.0, 0.0, -3.0])
    xhat = _xhat((4.0, -4.0, -3.0), (0.0, 2.0, 0.0))
    gap, t = predicted_gap(here, np.zeros(3), here, -3.0, xhat, 1.0, p)
    assert gap == pytest.approx(3.0, abs=1e-9)
    assert t == pytest.approx(2.0, abs=1e-9)


def test_altitude_commands_respect_the_vertical_limits() -> None:
    p = _plant()
    wv, zv = p[R_WV], p[R_ZV]
    rng = np.random.default_rng(0)
    for _ in range(500):
        z, vz, target = rng.uniform(-8, 0), rng.uniform(-4, 4), rng.choice([-1e9, -1.0, -3.0])
        aim = _aim_z(z, vz, target, p)
        a_z = -2.0 * zv * wv * vz - wv * wv * (z - aim)  # eq 7's loop at this command
        assert abs(a_z) <= p[R_AZMAX] + 1e-9
        # it never pushes a vertical speed at or beyond the limit further out
        assert not (vz <= -p[R_VZMAX] and a_z < -1e-9)
        assert not (vz >= p[R_VZMAX] and a_z > 1e-9)


def test_the_cruise_cap_stops_within_the_range() -> None:
    rp, cp, vp, lp = RobustParams(), ControllerParams(), VehicleParams(), LidarParams()
    v = cruise_cap_mps(rp, cp, vp, lp)
    a = vp.gravity_mps2 * math.tan(math.radians(cp.tilt_limit_deg))
    assert v * rp.cruise_reaction_s + v * v / (2 * a) == pytest.approx(
        lp.range_m - rp.cruise_margin_m
    )
    assert cruise_cap_mps(RobustParams(cruise_cap=False), cp, vp, lp) == math.inf
    # a cap above the speed limit changes no command: the goal as it is
    assert _plant()[R_KP] > 0 and v > 3.5


def test_options_are_a_scenario_section() -> None:
    sc = load_scenario("sim2", ["guidance.algorithm=robust", "guidance.robust.buffer_m=1.5"])
    assert sc.guidance.robust.buffer_m == 1.5
    ep = robust_estimator(sc.guidance.robust)
    assert ep.init == "first_measurement" and ep.delay_steps == 0


# --- the import rule ----------------------------------------------------------------------

_FORBIDDEN = ("hexavoid.world", "hexavoid.sim", "hexavoid.campaign")


def _imports(path: Path) -> list[str]:
    names = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.append(node.module)
    return names


@pytest.mark.parametrize("package", ["guidance", "perception", "estimation"])
def test_import_rule_what_decides_never_sees_the_true_obstacle(package: str) -> None:
    files = sorted((SRC / package).glob("*.py"))
    assert files
    for path in files:
        bad = [n for n in _imports(path) if n.startswith(_FORBIDDEN)]
        assert not bad, f"{path.name} imports {bad}"


# --- campaigns: sightings are shared only between runs that measure alike ----------------

_OUTCOME = ("min_separation_m", "collided", "margin_violated", "exit_status", "duration_s")


def _rows(algorithms: str, index: int) -> dict[str, dict]:
    from hexavoid.campaign.batch import scenario_rows
    from hexavoid.campaign.spec import load_campaign_spec

    spec = load_campaign_spec("sim3", ["base.guidance.speed_limit_mps=3.5",
                                       f"algorithms={algorithms}"])  # fmt: skip
    return {r["algorithm"]: r for r in scenario_rows(spec, 0, index)}


@pytest.mark.parametrize("index", [2, 5])
def test_a_robust_row_is_the_same_beside_the_others(index: int) -> None:
    both = _rows('["none", "robust", "proposed"]', index)
    assert all(r.get("error") is None for r in both.values())
    alone = _rows('["robust"]', index)["robust"]
    paper = _rows('["none", "proposed"]', index)["proposed"]
    for key in _OUTCOME:
        assert both["robust"][key] == alone[key], key
        assert both["proposed"][key] == paper[key], key


def test_a_robust_run_refuses_a_sighting_measured_otherwise() -> None:
    from hexavoid.sim.loop import simulate_sighted

    none = load_scenario("sim2", ["guidance.algorithm=none"])
    _, sighting = simulate_sighted(none)
    with pytest.raises(ValueError, match="sighting"):
        simulate_sighted(load_scenario("sim2", ["guidance.algorithm=robust"]), None, sighting)
