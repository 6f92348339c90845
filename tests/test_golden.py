"""Golden summaries of the paper scenarios: any change of behaviour shows up here.

After an intended change, regenerate with ``HEXAVOID_UPDATE_GOLDEN=1 pytest tests/test_golden.py``
and explain the change in the commit message. Simulation I's outcome depends on rounding (its
modes chatter; the report's "How precise is one run's number?"): evaluating the same algebra in
another order, or on another libm, changes its golden, not only a change of the method.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from hexavoid.sim.loop import simulate
from hexavoid.sim.scenario import load_scenario

DATA = Path(__file__).parent / "data" / "golden"
CASES = {
    "sim1": ("sim1", []),
    "sim2-proposed": ("sim2", []),
    "sim2-baseline": ("sim2", ["guidance.algorithm=baseline"]),
    "sim2-none": ("sim2", ["guidance.algorithm=none"]),
}
VOLATILE = {"wall_time_s"}


@pytest.mark.parametrize("case", sorted(CASES))
def test_golden_summary(case: str) -> None:
    name, sets = CASES[case]
    summary = {k: v for k, v in simulate(load_scenario(name, sets)).summary.items()
               if k not in VOLATILE}  # fmt: skip
    path = DATA / f"{case}.json"
    if os.environ.get("HEXAVOID_UPDATE_GOLDEN") == "1":
        DATA.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(summary, indent=2, sort_keys=True) + "\n")
    golden = json.loads(path.read_text())
    assert summary.keys() == golden.keys()
    for key, want in golden.items():
        got = summary[key]
        if isinstance(want, float):
            assert got == pytest.approx(want, rel=1e-6, abs=1e-6), key
        else:
            assert got == want, key
