"""The paper-comparison report: every event of Sections 6.1-6.3, the paper's value beside ours.

Pure functions from results to Markdown; every number in the text is read off the traces
and summaries handed in, and each explanation states the measured evidence it rests on.
"""

from __future__ import annotations

from hexavoid.report.campaigns import ablation_section, sim3_section
from hexavoid.report.simulations import filter_section, sim1_section, sim2_section

__all__ = [
    "report",
    "sim1_section",
    "sim2_section",
    "filter_section",
    "sim3_section",
    "ablation_section",
]


def report(sections: list[str], figures: list[tuple[str, str]]) -> str:
    head = (
        "# hexavoid: Park & Cho (2020) reproduced with the `paper` profile\n\n"
        "Every value in the 'ours' columns is measured by `hexavoid paper` from the runs beside "
        "this file. The `paper` profile is the literal reading of the paper's equations "
        "(`docs/open-points.md` lists each choice); it is not tuned toward the paper's numbers. "
        "Where the two differ, the reason is given with the evidence from the trace.\n"
    )
    figs = "\n## Figures\n\n" + "\n".join(f"![{cap}]({path})\n\n{cap}\n" for cap, path in figures)
    return head + "\n" + "\n".join(sections) + figs
