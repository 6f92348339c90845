"""The report's section on ``robust``, our avoidance (docs/robust.md): Simulations I and II
flown by it against the margin the paper claims for its own method, and how far that holds
when the obstacle's start moves by up to a centimetre. Its Simulation III rates are in the
campaign table beside the other algorithms' and the avoidability bound's."""

from __future__ import annotations

from typing import Any

from hexavoid.report.sensitivity import spread_rows
from hexavoid.sim.result import SimResult

__all__ = ["robust_section"]

_PAPER_M = {"sim1": 2.94, "sim2": 2.07}  # the paper's minimum distances (Sections 6.1, 6.2)


def robust_section(runs: dict[str, SimResult], spread: list[dict[str, Any]], d_sm: float) -> str:
    """``runs``: Simulation I and II (keys ``sim1``, ``sim2``) flown by ``robust``;
    ``spread``: their :func:`~hexavoid.report.sensitivity.sensitivity` over centimetre
    shifts; ``d_sm`` [m] the safety margin."""
    rows = ["| run | the paper's method, as the paper reports it | robust | margin kept |",
            "|---|---|---|---|"]  # fmt: skip
    for name, r in runs.items():
        s = r.summary
        sep = s["min_separation_m"]
        at = s["min_separation_time_s"]
        rows.append(f"| {name} | {_PAPER_M[name]:.2f} m | {sep:.3f} m at {at:.2f} s, "
                    f"{s['exit_status']} | {'yes' if sep >= d_sm else 'no'} |")  # fmt: skip
    kept = all(float(c["min_separation_m"].min()) >= d_sm for c in spread)
    span = spread[0]["shifts_m"] if spread else (0.0,)
    return (
        "## Our avoidance: robust\n\n"
        "`robust` is not the paper's method: it measures the obstacle by a least-squares sphere "
        "fit of the visible cap, starts its filter at the first measurement, tests the "
        "predicted relative motion under the command it will fly, and holds an avoidance until "
        "the closest approach has passed (`docs/robust.md`). Simulations I and II flown by it, "
        "against the minimum distance the paper reports for its own method:\n\n"
        + "\n".join(rows)
        + f"\n\nRepeated with the obstacle's start moved by {span[0] * 100:+.0f} to "
        f"{span[-1] * 100:+.0f} cm along north ({len(span)} runs each): the margin "
        f"d_sm = {d_sm:g} m is {'kept in every run' if kept else 'not kept in every run'}.\n\n"
        + "\n".join(spread_rows(spread))
        + "\n"
    )
