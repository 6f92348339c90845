"""Guidance plugins (docs/plugins.md): the template flies none's runs bit for bit, a plugin's
error is its row's, names are the registry's, entry points are found by importlib.metadata."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from hexavoid.campaign.batch import scenario_rows
from hexavoid.campaign.spec import load_campaign_spec
from hexavoid.cli import main
from hexavoid.errors import UserError
from hexavoid.guidance import registry
from hexavoid.guidance.contract import Decision, Mode, PluginError, View
from hexavoid.guidance.plugin import as_plugin, load_plugin
from hexavoid.sim import stepper
from hexavoid.sim.loop import simulate
from hexavoid.sim.scenario import ScenarioError, load_scenario
from hexavoid.sim.stepper import Stepper
from test_stepper import same_run

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "docs" / "examples"
PLUGINS = Path(__file__).parent / "plugins"
for folder in (EXAMPLES, PLUGINS):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))

from boom import Boom  # noqa: E402
from goal import FlyToGoal  # noqa: E402


@pytest.mark.parametrize("name", ["sim1", "sim2"])
def test_the_template_flies_none_bit_for_bit(name: str) -> None:
    by_none = simulate(load_scenario(name, ["guidance.algorithm=none"]))
    by_plugin = simulate(load_scenario(name), plugin=FlyToGoal)  # the file says proposed
    same_run(by_none, by_plugin, "algorithm")
    assert by_plugin.summary["algorithm"] == "FlyToGoal"


def test_a_plugin_instance_is_copied_for_each_run() -> None:
    template = FlyToGoal()
    sc = load_scenario("sim2")
    simulate(sc, plugin=template)
    simulate(sc, plugin=template)
    assert template.frames == 0  # each run flew a copy of it


def test_a_velocity_command_is_the_aiming_point_the_controller_flies() -> None:
    """eqs 8-9: v = K_p (r_cmd - r) horizontally; eq 7 as a velocity loop vertically."""
    sc = load_scenario("sim2")
    view = Stepper(sc).observe()
    c = sc.controller
    d = Decision.velocity(view, (1.0, -2.0, 0.5))
    kp = c.omega_h_radps / (2 * c.zeta_h)
    kz = c.omega_v_radps / (2 * c.zeta_v)
    want = view.r_ned + np.array([1.0 / kp, -2.0 / kp, 0.5 / kz])
    assert np.allclose(d.r_cmd_ned, want) and d.mode is Mode.AVOID


class Climb:
    """Climbs at 1 m/s from the first frame: the UAV's altitude must follow."""

    def decide(self, view: View) -> Decision:
        return Decision.velocity(view, (0.0, 0.0, -1.0), Mode.GOAL)


def test_a_velocity_plugin_flies_its_velocity() -> None:
    """Within 10 %: the aiming point is held for the frame while the UAV closes on it (the
    steady climb is 0.915 m/s for 1 m/s commanded: docs/plugins.md)."""
    r = simulate(load_scenario("sim2", ["duration_s=6.0"]), plugin=Climb)
    t, vz = r.trace["t_s"], r.trace["vd_ned_mps"]
    assert np.all(np.abs(vz[t > 4.0] + 1.0) < 0.1)
    assert np.all(np.abs(r.trace["x_ned_m"] - r.trace["x_ned_m"][0]) < 1e-6)  # no goal-ward


def test_a_plugin_that_raises_names_its_own_error() -> None:
    with pytest.raises(PluginError, match=r"Boom.decide raised ValueError: boom \(frame 24, "):
        simulate(load_scenario("sim1"), plugin=Boom)


class NotADecision:
    def decide(self, view: View) -> object:
        return (0, view.goal_ned)


def test_what_is_not_a_decision_is_refused() -> None:
    with pytest.raises(PluginError, match="returned tuple, not a Decision"):
        simulate(load_scenario("sim2"), plugin=NotADecision)


def _rows(plugin: object, index: int) -> dict[str, dict]:
    spec = load_campaign_spec("sim3", ['algorithms=["none", "proposed"]'])
    spec = spec.model_copy(update={"plugin": as_plugin(plugin).name})
    return {r["algorithm"]: r for r in scenario_rows(spec, 0, index, None, as_plugin(plugin))}


def test_a_campaign_row_of_the_template_is_nones() -> None:
    for index in range(4):
        rows = _rows(FlyToGoal, index)
        a, b = rows["none"], rows["FlyToGoal"]
        assert a.get("error") is None and b.get("error") is None
        for key in a:
            if key not in ("algorithm", "wall_time_s", "separation_m"):
                assert a[key] == b[key] or (a[key] != a[key] and b[key] != b[key]), key
        assert np.array_equal(a["separation_m"], b["separation_m"])


def test_a_raising_plugin_fails_its_row_only() -> None:
    rows = _rows(Boom, 0)
    assert rows["Boom"]["error"].startswith(
        "PluginError: Boom.decide raised ValueError: boom (frame "
    )
    assert rows["none"].get("error") is None and rows["proposed"].get("error") is None
    assert rows["none"]["min_separation_m"] is not None


def test_a_spec_file_names_no_plugin(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="plugin: a spec file names no code"):
        load_campaign_spec("sim3", ["plugin=FlyToGoal"])


def test_an_unknown_algorithm_is_refused_with_the_valid_names() -> None:
    with pytest.raises(ScenarioError, match="unknown algorithm 'nosuch': one of proposed, "
                                            "baseline, none, robust"):  # fmt: skip
        load_scenario("sim2", ["guidance.algorithm=nosuch"])


def test_the_command_line_refuses_unknown_names_and_plugins(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["run", "sim2", "--set", "guidance.algorithm=nosuch", "--out",
                 str(tmp_path / "a")]) == 2  # fmt: skip
    assert "unknown algorithm 'nosuch': one of proposed" in capsys.readouterr().err
    assert main(["run", "sim2", "--plugin", "no_such_module:X", "--out", str(tmp_path)]) == 2
    assert "cannot import no_such_module" in capsys.readouterr().err
    assert main(["run", "sim2", "--plugin", "goal:NoSuch", "--out", str(tmp_path)]) == 2
    assert "goal has no NoSuch" in capsys.readouterr().err
    assert main(["run", "sim1", "--plugin", "boom:Boom", "--out", str(tmp_path / "b"),
                 "--no-plots"]) == 2  # fmt: skip
    assert "Boom.decide raised ValueError: boom" in capsys.readouterr().err


class RaisesWhenMade:
    def __init__(self) -> None:
        raise RuntimeError("no instance")

    def decide(self, view: View) -> Decision:  # pragma: no cover - never made
        return Decision(Mode.GOAL, view.goal_ned)


class HoldsALock:
    """An instance that can be neither copied nor pickled."""

    def __init__(self) -> None:
        import threading

        self.lock = threading.Lock()

    def decide(self, view: View) -> Decision:
        return Decision(Mode.GOAL, view.goal_ned)


class CallsItselfProposed:
    name = "proposed"

    def decide(self, view: View) -> Decision:
        return Decision(Mode.GOAL, view.goal_ned)


def test_a_plugin_that_cannot_be_made_or_sent_is_a_plugin_error(tmp_path: Path) -> None:
    with pytest.raises(PluginError, match="RaisesWhenMade: making an instance raised "
                                          "RuntimeError: no instance"):  # fmt: skip
        simulate(load_scenario("sim2"), plugin=RaisesWhenMade)
    rows = _rows(RaisesWhenMade, 0)
    assert rows["RaisesWhenMade"]["error"].startswith("PluginError: RaisesWhenMade: making")
    with pytest.raises(PluginError, match="HoldsALock: copying the instance raised TypeError"):
        simulate(load_scenario("sim2"), plugin=HoldsALock())
    from hexavoid.campaign.runner import run_campaign

    with pytest.raises(UserError, match="--plugin HoldsALock: cannot be sent to the workers"):
        run_campaign("sim3", n=2, workers=2, out=tmp_path / "c", progress=False,
                     plugin=HoldsALock())  # fmt: skip
    assert not (tmp_path / "c" / "runs.parquet").exists()


def test_a_plugin_may_not_take_an_algorithms_name() -> None:
    with pytest.raises(UserError, match="plugin name 'proposed' is an algorithm's already"):
        simulate(load_scenario("sim2"), plugin=CallsItselfProposed)


def test_a_yaw_command_is_a_real_number_not_a_bool() -> None:
    from hexavoid.guidance.plugin import command_of

    goal = np.array([25.0, 0.0, -3.0])
    assert command_of(Decision(Mode.GOAL, goal, np.float32(0.5)), "p", "")[2] == 0.5
    with pytest.raises(PluginError, match="psi_cmd_rad True"):
        command_of(Decision(Mode.GOAL, goal, True), "p", "")  # type: ignore[arg-type]


def test_load_plugin_names_it_by_its_class() -> None:
    assert load_plugin("goal:FlyToGoal").name == "FlyToGoal"
    assert load_plugin("boom:Boom").name == "Boom"


# --- entry points: a compiled decision from an installed distribution ----------------------

_KERNEL = """
import math
import numpy as np
from numba import njit

@njit
def to_goal(t_s, r_ned, v_ned, xhat, P, ready, r_s_m, seen, centre_ned, radius_m, goal_ned,
            memory):
    memory[0] += 1.0
    return 0, goal_ned.copy()

@njit
def climb(t_s, r_ned, v_ned, xhat, P, ready, r_s_m, seen, centre_ned, radius_m, goal_ned,
          memory):
    # avoids (memory: the frames it has) when the track is within r_s + 3 m: 2 m above it
    memory[0] += 1.0
    if ready and math.hypot(xhat[0] - r_ned[0], xhat[3] - r_ned[1]) < r_s_m + 3.0:
        memory[1] += 1.0
        return 1, np.array([goal_ned[0], goal_ned[1], xhat[6] - r_s_m - 2.0])
    return 0, goal_ned.copy()

@njit
def boom(t_s, r_ned, v_ned, xhat, P, ready, r_s_m, seen, centre_ned, radius_m, goal_ned,
         memory):
    if t_s > 1.0:
        raise ValueError("kernel boom")
    return 0, goal_ned.copy()

@njit
def bad_mode(t_s, r_ned, v_ned, xhat, P, ready, r_s_m, seen, centre_ned, radius_m, goal_ned,
             memory):
    return 7 if t_s > 0.5 else 0, goal_ned.copy()
"""
_ENTRY_POINTS = {"demo_goal": "to_goal", "demo_climb": "climb", "demo_boom": "boom",
                 "demo_bad_mode": "bad_mode"}  # fmt: skip


def install_kernels(root: Path) -> None:
    """A distribution in ``root`` with its METADATA and entry_points.txt, found as pip's once
    ``root`` is on sys.path."""
    (root / "hexplug_demo").mkdir()
    (root / "hexplug_demo" / "__init__.py").write_text(_KERNEL)
    info = root / "hexplug_demo-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: hexplug-demo\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[hexavoid.guidance]\n" + "".join(
        f"{name} = hexplug_demo:{fn}\n" for name, fn in _ENTRY_POINTS.items()))  # fmt: skip


@pytest.fixture
def installed_kernel(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    """The distribution of :func:`install_kernels` on sys.path; a fresh registry."""
    install_kernels(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(registry, "_TABLE", dict(registry._TABLE))
    monkeypatch.setattr(registry, "_searched", False)
    return "demo_goal"


@pytest.fixture
def no_stepper(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The Python-driven loop, counted: a run that reaches it records itself here."""
    called: list[str] = []
    real = stepper.Stepper.__init__

    def counted(self: stepper.Stepper, *args: object, **kwargs: object) -> None:
        called.append("Stepper")
        real(self, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(stepper.Stepper, "__init__", counted)
    return called


def test_an_entry_point_kernel_is_found_and_flies(installed_kernel: str,
                                                  no_stepper: list[str]) -> None:  # fmt: skip
    with pytest.raises(ValueError, match="unknown algorithm"):
        registry.entry("demo_goal_not_there")
    assert installed_kernel in registry.names()
    sc = load_scenario("sim2", [f"guidance.algorithm={installed_kernel}"])
    by_kernel = simulate(sc)
    assert no_stepper == []  # flown by the compiled run_frames, not frame by frame
    same_run(simulate(load_scenario("sim2", ["guidance.algorithm=none"])), by_kernel, "algorithm")
    assert by_kernel.summary["algorithm"] == installed_kernel


@pytest.mark.parametrize("name", ["sim1", "sim2"])
def test_a_kernel_flies_in_the_compiled_loop_as_frame_by_frame(
    installed_kernel: str, no_stepper: list[str], name: str
) -> None:
    """A kernel that avoids (its memory, AVOID, hexavoid's yaw rule) flies the same in
    run_frames as through the Stepper (Stepper.kernel_command), bit for bit."""
    sc = load_scenario(name, ["guidance.algorithm=demo_climb"])
    compiled = simulate(sc)
    assert no_stepper == []
    stepped = stepper.fly_stepped(sc, None)[0]
    assert no_stepper == ["Stepper"]
    same_run(stepped, compiled)
    assert np.any(compiled.trace["mode"] == 1)  # it avoided
    by_none = simulate(load_scenario(name, ["guidance.algorithm=none"]))
    assert not np.array_equal(by_none.trace["z_ned_m"], compiled.trace["z_ned_m"])


def test_a_raising_kernel_names_its_error_and_frame(installed_kernel: str) -> None:
    sc = load_scenario("sim2", ["guidance.algorithm=demo_boom"])
    with pytest.raises(PluginError) as compiled:
        simulate(sc)
    with pytest.raises(PluginError) as stepped:
        stepper.fly_stepped(sc, None)
    assert str(compiled.value).startswith("demo_boom raised ValueError: kernel boom (frame 11, ")
    assert str(compiled.value) == str(stepped.value)


def test_an_invalid_kernel_decision_ends_its_run(installed_kernel: str) -> None:
    with pytest.raises(PluginError, match=r"demo_bad_mode returned a mode other than 0 .* "
                                          r"\(frame 6, t = 0.60 s\)"):  # fmt: skip
        simulate(load_scenario("sim2", ["guidance.algorithm=demo_bad_mode"]))


def test_a_kernel_row_in_a_campaign_is_nones(installed_kernel: str,
                                             no_stepper: list[str]) -> None:  # fmt: skip
    spec = load_campaign_spec("sim3", ['algorithms=["none", "demo_goal", "demo_boom"]'])
    for index in range(3):
        rows = {r["algorithm"]: r for r in scenario_rows(spec, 0, index, None, None)}
        a, b = rows["none"], rows["demo_goal"]
        assert a.get("error") is None and b.get("error") is None
        for key in a:
            if key not in ("algorithm", "wall_time_s", "separation_m"):
                assert a[key] == b[key] or (a[key] != a[key] and b[key] != b[key]), key
        assert rows["demo_boom"]["error"].startswith("PluginError: demo_boom raised ValueError")
    assert no_stepper == []


def test_without_the_distribution_the_name_is_unknown(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(registry, "_TABLE", dict(registry._TABLE))
    monkeypatch.setattr(registry, "_searched", False)
    with pytest.raises(ScenarioError, match="unknown algorithm 'demo_goal'"):
        load_scenario("sim2", ["guidance.algorithm=demo_goal"])
