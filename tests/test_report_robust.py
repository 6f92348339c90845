"""The report's robust section and the bound's columns in the Simulation III table."""

from __future__ import annotations

import numpy as np

from hexavoid.report.campaigns import sim3_section
from hexavoid.report.robust import robust_section
from hexavoid.report.sensitivity import CM_SHIFTS_M, sensitivity
from hexavoid.sim.loop import simulate
from hexavoid.sim.scenario import load_scenario


def test_robust_keeps_the_margin_in_sim1_and_sim2_under_centimetre_shifts() -> None:
    """The issue's goal, measured as the report measures it: Simulation I and II flown by
    robust keep d_sm = 2 m, and still do when the obstacle's start moves by up to 1 cm."""
    runs = {n: simulate(load_scenario(n, ["guidance.algorithm=robust"])) for n in ("sim1", "sim2")}
    spread = [sensitivity(n, ("guidance.algorithm=robust",), CM_SHIFTS_M[::5]) for n in runs]
    for case in spread:
        assert len(case["min_separation_m"]) == 5 and np.all(case["min_separation_m"] >= 2.0)
    text = robust_section(runs, spread, 2.0)
    assert "kept in every run" in text and "| sim1 | 2.94 m |" in text


def _summary(bound: bool) -> dict[str, object]:
    algo = {"n_scenarios": 4, "margin_kept_rate": 0.5, "margin_kept_rate_ci95": [0.1, 0.9],
            "collision_free_rate": 0.75, "collision_free_rate_ci95": [0.3, 0.95], "n_failed": 0,
            "min_separation_m": {"min": 0.0, "p05": 0.0, "median": 1.0}}  # fmt: skip
    if bound:
        algo |= {"avoided_of_avoidable": 0.75, "collided_with_slack_1s": 1}
    s: dict[str, object] = {"algorithms": {"proposed": algo}, "pairs": [], "n_scenarios": 4,
                            "n_rejected_draws": 9, "margin_kept_rate": 0.5,
                            "primary_algorithm": "proposed"}  # fmt: skip
    if bound:
        s["bound"] = {"n_scenarios": 4, "collision_free_rate": 1.0, "margin_kept_rate": 0.75,
                      "collision_free_rate_ci95": [0.5, 1.0],
                      "margin_kept_rate_ci95": [0.3, 0.95], "n_slack_at_least_1s": 2}  # fmt: skip
    return s


def test_the_bound_sits_beside_every_rate_of_a_bounded_campaign() -> None:
    text = sim3_section([("with", _summary(True)), ("without", _summary(False))])
    assert "| with | the bound | 4 | 0.750 [0.300, 0.950] | 1.000 [0.500, 1.000] |" in text
    assert "| with | proposed | 4 |" in text and " 0.750 | 1 |" in text
    assert "| without | proposed | 4 |" in text and "| without | the bound" not in text
    assert "'the bound' is the avoidability bound" in text
