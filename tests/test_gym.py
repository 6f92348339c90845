"""The Gymnasium environment hexavoid/Avoid-v0 (hexavoid.gym, issue 17 part 3)."""

from __future__ import annotations

import ast
import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402
from gymnasium.vector import SyncVectorEnv  # noqa: E402

from hexavoid.campaign.encounters import read_encounter_table  # noqa: E402
from hexavoid.campaign.montecarlo import encounter_scenario, scenario_encounter  # noqa: E402
from hexavoid.guidance.contract import Decision, Mode  # noqa: E402
from hexavoid.gym import ENV_ID, AvoidEnv  # noqa: E402
from hexavoid.gym.observation import OWN, SLOT, observation, size  # noqa: E402
from hexavoid.sim.loop import simulate  # noqa: E402
from hexavoid.sim.stepper import Stepper  # noqa: E402

SRC = Path(__file__).parents[1] / "src" / "hexavoid"
TABLE = SRC / "scenarios" / "families" / "head_on.csv"


def _episode(env: AvoidEnv, actions: list[np.ndarray], **reset: object) -> list[np.ndarray]:
    obs, _ = env.reset(**reset)  # type: ignore[arg-type]
    seen = [obs]
    for a in actions:
        obs, _, terminated, truncated, _ = env.step(a)
        seen.append(obs)
        if terminated or truncated:
            break
    return seen


def test_check_env_passes_with_no_warning() -> None:
    env = gymnasium.make(ENV_ID)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []
    assert env.observation_space.shape == (size(1),) == (OWN + SLOT,)
    assert env.action_space.shape == (3,)
    env.close()


def test_a_vector_of_four_envs_steps() -> None:
    envs = SyncVectorEnv([lambda: gymnasium.make(ENV_ID) for _ in range(4)])
    obs, infos = envs.reset(seed=3)
    assert obs.shape == (4, OWN + SLOT) and obs.dtype == np.float32
    assert len(set(infos["index"].tolist())) > 1  # seeds 3..6: other encounters
    envs.action_space.seed(3)
    for _ in range(30):
        obs, rewards, terminated, truncated, _ = envs.step(envs.action_space.sample())
        assert obs.shape == (4, OWN + SLOT) and rewards.shape == (4,)
        assert np.isfinite(obs).all() and np.isfinite(rewards).all()
    envs.close()


def test_a_thousand_random_steps_stay_in_the_space() -> None:
    env = gymnasium.make(ENV_ID)
    env.action_space.seed(0)
    obs, _ = env.reset(seed=0)
    episodes = 0
    for _ in range(1000):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs) and np.isfinite(obs).all()
        assert math.isfinite(reward) and info["separation_m"] >= 0.0
        if terminated or truncated:
            episodes += 1
            assert info["ending"] in ("goal_reached", "time_limit", "diverged", "contact")
            obs, _ = env.reset()
    assert episodes >= 3  # 250 frames at most an episode (sim3: 25 s)
    env.close()


def test_the_same_seed_flies_the_same_episode_and_another_another() -> None:
    rng = np.random.default_rng(1)
    actions = [rng.uniform(-1, 1, 3) for _ in range(40)]
    a, b = AvoidEnv(), AvoidEnv()
    first = _episode(a, actions, seed=7)
    again = _episode(b, actions, seed=7)
    assert a.index == b.index and len(first) == len(again)
    assert all(np.array_equal(x, y) for x, y in zip(first, again, strict=True))
    _episode(b, actions, seed=8)
    assert b.index != a.index and b.encounter != a.encounter
    # the next unseeded reset goes on drawing from the same stream
    a.reset(seed=7)
    b.reset(seed=7)
    assert a.reset()[1]["index"] == b.reset()[1]["index"]


def test_options_index_picks_the_campaign_row_and_a_table_its_rows() -> None:
    env = AvoidEnv()
    _, info = env.reset(options={"index": 42})
    spec = env.campaign_spec
    assert info["index"] == 42 and env.encounter == scenario_encounter(spec, spec.seed, 42)
    with pytest.raises(ValueError, match="index"):
        env.reset(options={"index": env.n_encounters})
    for bad, needle in ((2.7, "an integer, got 2.7"), (True, "an integer, got True"),
                        (None, "an integer, got None")):  # fmt: skip
        with pytest.raises(ValueError, match=needle):
            env.reset(options={"index": bad})
    with pytest.raises(ValueError, match="no option 'idx'"):
        env.reset(options={"idx": 3})
    assert env.reset(options={"index": np.int64(7)})[1]["index"] == 7
    table = read_encounter_table(TABLE, "head_on.csv")
    on_table = AvoidEnv(encounters=TABLE)
    assert on_table.n_encounters == len(table)
    on_table.reset(options={"index": 5})
    enc = on_table.encounter
    assert enc is not None and enc.radius_m == table.obstacle(5)["radius_m"]
    assert enc.r0_ned[0] == table.obstacle(5)["obs_x0_ned_m"]


def test_an_action_that_flies_at_the_goal_flies_the_run_by_none() -> None:
    """With bounds wide enough that the action r_cmd = goal needs lies inside [-1, 1], the
    velocity command's aiming point is the goal (to rounding): the run by none, frame by
    frame, to its stop rule. A goal 2 m above the start makes the vertical axis count."""
    sets = ["base.uav.goal_ned_m=[25.0, 0.0, -5.0]"]
    env = AvoidEnv(sets=sets, max_speed_mps=60.0, max_vertical_mps=60.0)
    spec = env.campaign_spec
    for index in range(20):  # an encounter that none flies without contact
        sc = encounter_scenario(spec, index, scenario_encounter(spec, spec.seed, index), "none")
        run = simulate(sc)
        if not run.summary["collided"]:
            break
    assert run.summary["exit_status"] == "goal_reached"
    obs, _ = env.reset(options={"index": index})
    frames = [env.view.r_ned]  # float64: the observation's float32 would round the aim
    done = False
    while not done:
        view = env.view  # the controller's gains, as a plugin sees them
        to_goal = view.goal_ned - view.r_ned
        action = np.array([view.kp_h_per_s * to_goal[0], view.kp_h_per_s * to_goal[1],
                           view.kz_per_s * to_goal[2]]) / 60.0  # fmt: skip
        assert np.abs(action).max() <= 1.0
        obs, _, terminated, truncated, info = env.step(action)
        assert np.allclose(obs[0:3], env.view.r_ned - view.goal_ned, atol=1e-5)
        frames.append(env.view.r_ned)
        done = terminated or truncated
    assert info["ending"] == "goal_reached"
    assert np.array_equal(frames[-1], frames[-2])  # the stop rule's frame flies no step
    xyz = np.column_stack([run.trace[c] for c in ("x_ned_m", "y_ned_m", "z_ned_m")])
    flown = np.array(frames[:-1])
    assert len(flown) == len(xyz[:: sc.steps_per_frame])  # the same frame ends it
    assert np.abs(flown - xyz[:: sc.steps_per_frame]).max() < 1e-9


def test_the_observation_holds_no_truth_before_the_first_detection() -> None:
    """The track slot is zero until the LiDAR first sees the obstacle (which exists from
    the start), then holds the filter's estimate, not the true obstacle."""
    env = AvoidEnv()
    obs, _ = env.reset(options={"index": 1})
    assert env.encounter is not None
    sc = encounter_scenario(env.campaign_spec, 1, env.encounter, "none")
    st = Stepper(sc)  # the same run, to read the views it makes
    s = OWN  # the first slot
    present_at = None
    for f in range(250):
        view = st.observe()
        assert np.array_equal(obs, observation(view, 1))
        if obs[s + 10] == 0.0:
            assert not view.tracks[0].started and not obs[s : s + SLOT].any()
        else:
            present_at = f if present_at is None else present_at
            est = view.tracks[0].estimate
            # the filter's, extrapolated out of view (to 1e6 m and more: clipped)
            rel = np.clip(est[0::3] - view.r_ned, -1e6, 1e6)
            assert np.allclose(obs[s : s + 3], rel, rtol=1e-6, atol=1e-5)
            truth = st._world.obstacles[0].position(view.t_s) - view.r_ned
            assert not np.allclose(obs[s : s + 3], truth, atol=1e-6)
        action = np.array([1.0, 0.0, 0.0])
        st.step(Decision.velocity(view, env.velocity_command(action), Mode.GOAL))
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated or st.done:
            break
    assert present_at is not None and present_at > 0


def test_the_reward_penalises_the_margin_and_contact_by_the_truth() -> None:
    """With no progress weight the reward is -1 per frame inside the margin (the true
    surface distance), -100 more at contact, which ends the episode."""
    env = AvoidEnv(progress_per_m=0.0, margin_penalty=1.0, contact_penalty=100.0)
    inside, contacts = 0, 0
    for index in range(50):  # flying at the goal until an encounter ends in contact
        obs, _ = env.reset(options={"index": index})
        terminated = truncated = False
        while not (terminated or truncated):
            action = -obs[0:3] / max(1.0, float(np.linalg.norm(obs[0:2])))
            obs, reward, terminated, truncated, info = env.step(action)
            sep = info["separation_m"]
            if sep <= 0.0:
                assert terminated and info["ending"] == "contact" and reward == -101.0
                contacts += 1
            else:
                assert reward == (-1.0 if sep < 2.0 else 0.0)
                assert terminated == (info["ending"] == "goal_reached")
                inside += sep < 2.0
        if contacts:
            break
    assert contacts == 1 and inside > 0
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(3))


def test_progress_is_the_distance_to_the_goal_gained() -> None:
    env = AvoidEnv(margin_penalty=0.0, contact_penalty=0.0, progress_per_m=2.0)
    obs, _ = env.reset(seed=5)
    for _ in range(20):
        new, reward, *_ = env.step(np.array([1.0, 0.0, 0.0]))
        gained = np.linalg.norm(obs[0:3].astype(float)) - np.linalg.norm(new[0:3].astype(float))
        assert reward == pytest.approx(2.0 * gained, abs=1e-4)
        obs = new
    assert np.linalg.norm(obs[0:3]) < 25.0 - 3.0  # it flew toward the goal


def test_the_action_is_bounded_and_bad_options_are_refused() -> None:
    env = AvoidEnv(max_speed_mps=3.0, max_vertical_mps=1.0)
    assert np.allclose(env.velocity_command([1, 1, -1]), [3 / math.sqrt(2), 3 / math.sqrt(2), -1])
    assert np.allclose(env.velocity_command([5, 0, 9]), [3, 0, 1])
    assert np.allclose(env.velocity_command([0.5, 0, 0]), [1.5, 0, 0])
    for kwargs, needle in (({"max_speed_mps": 0.0}, "max_speed_mps"),
                           ({"n_tracks": -1}, "n_tracks"),
                           ({"render_mode": "human"}, "render_mode"),
                           ({"sets": "base.duration_s=3"}, "sets")):  # fmt: skip
        with pytest.raises((ValueError, TypeError), match=needle):
            AvoidEnv(**kwargs)  # type: ignore[arg-type]
    wide = AvoidEnv(n_tracks=3)
    obs, _ = wide.reset(seed=0)
    assert obs.shape == (OWN + 3 * SLOT,) and not obs[OWN + SLOT :].any()  # one track today


def test_registration_needs_no_import_of_gymnasium_by_hexavoid() -> None:
    code = ("import sys, hexavoid; assert 'gymnasium' not in sys.modules; "
            "import gymnasium; env = gymnasium.make('hexavoid.gym:hexavoid/Avoid-v0'); "
            "print(env.observation_space.shape)")  # fmt: skip
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300, check=True)  # fmt: skip
    assert done.stdout.strip() == f"({OWN + SLOT},)"


def test_the_observation_module_imports_nothing_of_the_truth() -> None:
    tree = ast.parse((SRC / "gym" / "observation.py").read_text(encoding="utf-8"))
    names = [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module]
    assert names and not [n for n in names if n.startswith(("hexavoid.world", "hexavoid.sim",
                                                            "hexavoid.campaign"))]  # fmt: skip
