"""The guidance algorithms, by name: one table (issue 17) instead of an enum, a table of codes
and a chain of ``if``s.

An entry says how runs of the algorithm are flown:

- ``code``: the branch of the compiled :func:`~hexavoid.guidance.command.guidance_step` of a
  built-in (``proposed``, ``baseline``, ``none``, ``robust``); numba compiles that branch
  into the frame loop (a decision passed to the loop as a function would cost the loop its
  on-disk cache, measured), so a built-in is added in ``guidance_step`` too;
- ``kernel``: the compiled decision of a package's entry point (group ``hexavoid.guidance``,
  :data:`ENTRY_POINT_GROUP`; ``code`` is :data:`A_KERNEL`), which the compiled frame loop
  calls through its ``kernel`` argument, typed as one first-class function type for every
  kernel (:mod:`hexavoid.guidance.kernel`), so the loop keeps its cache; its signature is
  that of :data:`KERNEL_SIGNATURE` (``docs/plugins.md``);
- ``models``: ``"scenario"`` measures with ``[guidance] bounding`` and tracks with the
  scenario's ``[estimator]``; ``"robust"`` with robust's own (``guidance/robust_params.py``).
  Two algorithms of the same models see the same (a campaign shares their sightings).

Scenario files and campaign specs name algorithms (:func:`check_name`); the names of the
entry points are valid once found, which the first unknown name triggers. Python plugins
(:mod:`hexavoid.guidance.plugin`) are not named here: they are code, given on the command
line or to the API, never by a file.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any, Literal

__all__ = ["AlgorithmEntry", "entry", "names", "check_name", "register", "load_entry_points",
           "ENTRY_POINT_GROUP", "KERNEL_SIGNATURE", "PROPOSED", "BASELINE", "NONE", "ROBUST",
           "A_PROPOSED", "A_BASELINE", "A_NONE", "A_ROBUST", "A_KERNEL"]  # fmt: skip

ENTRY_POINT_GROUP = "hexavoid.guidance"
KERNEL_SIGNATURE = (
    "decide(t_s, r_ned, v_ned, xhat, P, ready, r_s_m, seen, centre_ned, radius_m, goal_ned, "
    "memory) -> (mode, r_cmd_ned)"
)
PROPOSED, BASELINE, NONE, ROBUST = "proposed", "baseline", "none", "robust"
A_PROPOSED, A_BASELINE, A_NONE, A_ROBUST, A_KERNEL = 0, 1, 2, 3, 4


@dataclass(frozen=True)
class AlgorithmEntry:
    """One algorithm of the table (see the module doc)."""

    name: str
    code: int  # guidance_step's branch (A_*); A_KERNEL: ``kernel`` decides
    models: Literal["scenario", "robust"]  # its measurement model and estimator
    doc: str
    kernel: Any = None  # a compiled decision of KERNEL_SIGNATURE (entry points only)


_TABLE: dict[str, AlgorithmEntry] = {
    e.name: e
    for e in (
        AlgorithmEntry(PROPOSED, A_PROPOSED, "scenario", "Section 5 of the paper"),
        AlgorithmEntry(BASELINE, A_BASELINE, "scenario",
                       "the previous collision-cone method [37] (OPEN-POINTS 21)"),
        AlgorithmEntry(NONE, A_NONE, "scenario",
                       "fly to the goal: the reference for what avoidance bought"),
        AlgorithmEntry(ROBUST, A_ROBUST, "robust",
                       "ours, not the paper's: guidance/robust.py, docs/robust.md"),
    )
}  # fmt: skip
_searched = False  # whether the entry points were loaded


def register(name: str, kernel: Any, doc: str = "") -> AlgorithmEntry:
    """Add the compiled decision ``kernel`` (of :data:`KERNEL_SIGNATURE`) as the algorithm
    ``name``; ValueError when the name is taken by another."""
    held = _TABLE.get(name)
    if held is not None and held.kernel is not kernel:
        raise ValueError(f"algorithm {name!r} is already registered")
    if not name or not name.replace("_", "").replace("-", "").isalnum():
        raise ValueError(f"algorithm name {name!r}: letters, digits, '_' and '-' only")
    _TABLE[name] = AlgorithmEntry(name, A_KERNEL, "scenario", doc, kernel)
    return _TABLE[name]


def load_entry_points() -> None:
    """Register every entry point of the group ``hexavoid.guidance`` (each names a compiled
    decision), once; one that fails to load is refused with ValueError naming it."""
    global _searched
    if _searched:
        return
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            kernel = ep.load()
        except Exception as err:
            what = f"entry point {ep.name} = {ep.value!r} of group {ENTRY_POINT_GROUP}"
            raise ValueError(f"{what}: {type(err).__name__}: {err}") from err
        register(ep.name, kernel, f"entry point {ep.value}")  # the same again: a no-op
    _searched = True  # only when all loaded: a broken one is refused at every search


def names() -> tuple[str, ...]:
    """Every algorithm's name, the built-ins first, with the entry points'."""
    load_entry_points()
    return tuple(_TABLE)


def entry(name: str) -> AlgorithmEntry:
    """The algorithm ``name``; ValueError listing the valid names when there is none."""
    found = _TABLE.get(name)
    if found is None:
        load_entry_points()
        found = _TABLE.get(name)
    if found is None:
        raise ValueError(f"unknown algorithm {name!r}: one of {', '.join(names())} (a Python "
                         "plugin is given with --plugin module:Class, not by name)")  # fmt: skip
    return found


def check_name(name: str) -> str:
    """``name`` when it names an algorithm (the validator of scenario and spec fields)."""
    return entry(name).name
