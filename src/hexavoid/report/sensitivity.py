"""How far an outcome of the literal method is a property of the method, and how far of rounding.

A run is repeated with the obstacle's start moved along north by a few nanometres, far below
anything a sensor or the paper could resolve; a well-posed outcome would not move. The spread
of the minimum distance over these repeats is the honest precision of a single run's number.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hexavoid.sim.loop import simulate
from hexavoid.sim.scenario import Scenario, load_scenario

__all__ = ["SHIFTS_M", "CM_SHIFTS_M", "shifted", "sensitivity", "spread_rows",
           "sensitivity_section"]  # fmt: skip

SHIFTS_M = tuple(k * 1e-9 for k in range(-10, 11))  # the repeats: -10 nm .. +10 nm
CM_SHIFTS_M = tuple(k * 1e-3 for k in range(-10, 11))  # robust's: -1 cm .. +1 cm, mm apart


def shifted(sc: Scenario, dx_m: float) -> Scenario:
    """``sc`` with its first obstacle's start moved ``dx_m`` [m] along north."""
    ob = sc.obstacles[0]
    x, y, z = ob.position_ned_m
    moved = ob.model_copy(update={"position_ned_m": (x + dx_m, y, z)})
    return sc.model_copy(update={"obstacles": [moved, *sc.obstacles[1:]]})


def sensitivity(
    name: str, sets: tuple[str, ...] = (), shifts_m: tuple[float, ...] = SHIFTS_M
) -> dict[str, Any]:
    """Minimum separation [m] and number of avoidance intervals of scenario ``name`` for each
    of ``shifts_m`` (one of them 0)."""
    sc = load_scenario(name, list(sets))
    runs = [simulate(shifted(sc, d)).summary for d in shifts_m]
    return {
        "name": name if not sets else f"{name} ({', '.join(sets)})",
        "shifts_m": shifts_m,
        "min_separation_m": np.array([r["min_separation_m"] for r in runs], dtype=float),
        "avoid_intervals": np.array([len(r["avoidance_intervals_s"]) for r in runs]),
    }


def spread_rows(cases: list[dict[str, Any]]) -> list[str]:
    """The table of :func:`sensitivity`'s cases: unshifted, min - median - max, intervals."""
    rows = ["| run | minimum distance: unshifted | min - median - max | avoidance intervals |",
            "|---|---|---|---|"]  # fmt: skip
    for c in cases:
        d, n = c["min_separation_m"], c["avoid_intervals"]
        at_zero = c["shifts_m"].index(0.0)
        rows.append(
            f"| {c['name']} | {d[at_zero]:.3f} m | {d.min():.3f} - {np.median(d):.3f} - "
            f"{d.max():.3f} m | {n.min()} - {n.max()} |"
        )
    return rows


def sensitivity_section(cases: list[dict[str, Any]]) -> str:
    rows = spread_rows(cases)
    k = len(SHIFTS_M)
    return (
        "## How precise is one run's number?\n\n"
        f"Each run below is repeated {k} times with the obstacle's start moved by "
        f"{SHIFTS_M[0] * 1e9:.0f} to {SHIFTS_M[-1] * 1e9:+.0f} nm along north. Where the "
        "guidance's threat test flips between frames (the mode chatter of Simulation I), a "
        "change at the level of rounding changes which frames avoid, and the minimum distance "
        "with it: the spread is the precision of that outcome.\n\n" + "\n".join(rows) + "\n"
    )
