"""Golden summaries of the paper scenarios, each flown by every algorithm: any change of
behaviour shows up here.

When to regenerate: only after an intended change of behaviour (a rule, a default, a
constant), once the new numbers are understood, and with the change and why each golden moved
explained in the commit message. Never to make a failing test pass without knowing why it
fails: a golden that moves unexpectedly is a change of behaviour to find first. Regenerate
only the cases the change explains, e.g. ``HEXAVOID_UPDATE_GOLDEN=1 pytest
tests/test_golden.py -k sim2-baseline`` (the variable rewrites every case that runs), and
check with ``git diff tests/data`` that nothing else moved. A new case is added the same way.

Simulation I's outcome depends on rounding (its modes chatter; the report's "How precise is one
run's number?"): evaluating the same algebra in another order, or on another libm, changes its
golden, not only a change of the method.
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
    "sim1-baseline": ("sim1", ["guidance.algorithm=baseline"]),
    "sim1-none": ("sim1", ["guidance.algorithm=none"]),
    "sim2-proposed": ("sim2", []),
    "sim2-baseline": ("sim2", ["guidance.algorithm=baseline"]),
    "sim2-none": ("sim2", ["guidance.algorithm=none"]),
    "sim1-robust": ("sim1", ["guidance.algorithm=robust"]),
    "sim2-robust": ("sim2", ["guidance.algorithm=robust"]),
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
