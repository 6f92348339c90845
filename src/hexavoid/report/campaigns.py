"""The Simulation III section and the single-change variants of the paper profile."""

from __future__ import annotations

from typing import Any

from hexavoid.report.facts import fmt
from hexavoid.sim.result import SimResult

__all__ = ["sim3_section", "ablation_section"]


def sim3_section(campaigns: list[tuple[str, dict[str, Any]]]) -> str:
    """One table row per (campaign, algorithm) and the paired comparisons of each campaign."""
    head = "## Simulation III: Monte Carlo (Section 6.3)\n\n"
    if not campaigns:
        return head + "Not run (`--n 0`).\n"
    bounded = any("bound" in summary for _, summary in campaigns)
    out = [
        head,
        "| campaign | algorithm | cases | margin kept (>= d_sm) [95 % CI] | "
        "collision-free [95 % CI] | min separation: min / p05 / median [m] | failed |"
        + (" of the avoidable, contact-free | collisions with >= 1 s slack |" if bounded else ""),
        "|---|---|---|---|---|---|---|" + ("---|---|" if bounded else ""),
    ]
    pairs = []
    for label, summary in campaigns:
        rows = list(summary["algorithms"].items())
        if "bound" in summary:
            rows.append(("the bound", summary["bound"]))
        for name, a in rows:
            mk, cf = a["margin_kept_rate_ci95"], a["collision_free_rate_ci95"]
            ms = a.get("min_separation_m")
            seps = f"{ms['min']:.2f} / {ms['p05']:.2f} / {ms['median']:.2f}" if ms else "-"
            line = (
                f"| {label} | {name} | {a['n_scenarios']} | {a['margin_kept_rate']:.3f} "
                f"[{mk[0]:.3f}, {mk[1]:.3f}] | {a['collision_free_rate']:.3f} "
                f"[{cf[0]:.3f}, {cf[1]:.3f}] | {seps} | {a.get('n_failed', '-')} |"
            )
            if bounded:
                line += (f" {a['avoided_of_avoidable']:.3f} | {a['collided_with_slack_1s']} |"
                         if "avoided_of_avoidable" in a else " - | - |")  # fmt: skip
            out.append(line)
        for pr in summary["pairs"]:
            c = pr["collision_free"]
            pairs.append(
                f"- {label}: `{pr['a']}` against `{pr['b']}` on the same {pr['n']} encounters: "
                f"{c['only_a']} collision-free only with `{pr['a']}`, {c['only_b']} only with "
                f"`{pr['b']}` (McNemar p = {c['mcnemar_p']:.3g})."
            )
    first = campaigns[0][1]
    out.append(
        f"\nThe paper: 500 of 500 cases keep the minimum separation above d_sm = 2 m. Ours: "
        f"{first['n_scenarios']} cases kept after exclusion ({first['n_rejected_draws']} draws "
        f"rejected), of which {first['margin_kept_rate']:.1%} keep it with "
        f"`{first['primary_algorithm']}`. The generator places the impact at the time the UAV "
        f"would reach it at v_avg = 3.5 m/s (eq 26), but the literal controller flies much faster "
        f"(OPEN-POINTS 13), so the encounters are not the ones the generator meant; the "
        f"speed-limited campaign flies them as intended. OPEN-POINTS 24: with a 10 m range, "
        f"obstacles at 2-6 m/s plus up to 2 m/s^2 and a tilt-limited lateral acceleration of "
        f"g tan 20 deg = 3.57 m/s^2, part of these encounters cannot be kept beyond 2 m by any "
        f"manoeuvre started at first detection; the `none` rows show how many were never "
        f"dangerous, and the pairs below how many each method saved. A campaign labelled "
        f"'diagnostic' is not the paper: it changes only the filter's start and tuning and "
        f"holds an avoidance 1 s, to show how much of the gap the filter transient and the "
        f"mode chatter explain.\n"
    )
    if bounded:
        out.append(
            "'the bound' is the avoidability bound of each encounter: the same vehicle and "
            "controller, knowing the obstacle's future from first detection, flying toward a "
            "point a LiDAR range away along each of 26 directions (`docs/campaigns.md`). 'Of the "
            "avoidable' is an algorithm's contact-free share of the encounters the bound keeps "
            "contact-free; the last column counts its collisions where the bound could still "
            "have started a second late. The bound is loose here: Table 1's controller limits "
            "the tilt but not the thrust, so escapes with a vertical component climb or dive at "
            "several g (`docs/bound-2026-12-17.md`).\n"
        )
    return "\n".join(out + pairs) + "\n"


def ablation_section(rows: list[tuple[str, str, SimResult]]) -> str:
    """Single-choice variants of the paper profile, to show which open point causes what."""
    out = [
        "## What each open point costs (variants of the paper profile, one change each)\n",
        "| scenario | change | min separation [m] | at [s] | avoidance intervals | "
        "max speed [m/s] |",
        "|---|---|---|---|---|---|",
    ]
    for scen, change, r in rows:
        s = r.summary
        out.append(
            f"| {scen} | {change} | {fmt(s['min_separation_m'], '', 3)} | "
            f"{fmt(s['min_separation_time_s'], '')} | "
            f"{len(s['avoidance_intervals_s'])} | {fmt(s['max_speed_mps'], '', 2)} |"
        )
    return "\n".join(out) + "\n"
