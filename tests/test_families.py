"""The encounter families of scenarios/families (written by tools/families.py): each spec
loads, its encounters are what its description says, and a few of them fly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow.csv as pacsv
import pytest

from hexavoid.campaign.runner import run_campaign
from hexavoid.campaign.spec import load_campaign_spec

FAMILIES = Path(__file__).resolve().parents[1] / "scenarios" / "families"
TABLES = ("head_on", "decelerating", "hover_crossing")


def _table(name: str) -> dict[str, np.ndarray]:
    t = pacsv.read_csv(FAMILIES / f"{name}.csv")
    return {c: t.column(c).to_numpy() for c in t.column_names}


def test_the_tables_are_what_their_families_say() -> None:
    head = _table("head_on")
    assert np.all(head["obs_vx0_ned_mps"] <= -2.0) and np.all(head["obs_vy0_ned_mps"] == 0.0)
    assert np.all(head["obs_x0_ned_m"] > 8.0) and np.all(np.abs(head["obs_y0_ned_m"]) <= 1.0)
    dec = _table("decelerating")
    v = np.stack([dec[f"obs_v{a}0_ned_mps"] for a in "xyz"], axis=1)
    a = np.stack([dec[f"obs_a{a}_ned_mps2"] for a in "xyz"], axis=1)
    assert np.all(np.einsum("ij,ij->i", v, a) < 0.0)  # braking
    hover = _table("hover_crossing")
    r = np.stack([hover[f"obs_{a}0_ned_m"] for a in "xyz"], axis=1) - [0.0, 0.0, -3.0]
    v = np.stack([hover[f"obs_v{a}0_ned_mps"] for a in "xyz"], axis=1)
    t_close = -np.einsum("ij,ij->i", r, v) / np.einsum("ij,ij->i", v, v)
    miss = np.linalg.norm(r + v * t_close[:, None], axis=1)
    assert np.all((t_close > 1.9) & (t_close < 5.1)) and np.all(miss <= 3.0 + 1e-6)
    for name in TABLES:
        assert len(_table(name)["encounter"]) == 500


@pytest.mark.parametrize("name", [*TABLES, "fast", "steep"])
def test_each_family_flies(name: str, tmp_path: Path) -> None:
    spec = load_campaign_spec(FAMILIES / f"{name}.toml")
    assert spec.base.guidance.speed_limit_mps == 3.5 and spec.n_scenarios == 500
    s = run_campaign(spec, n=2, workers=1, out=tmp_path, progress=False)
    assert s["n_scenarios"] == 2 and s["n_failed"] == 0
