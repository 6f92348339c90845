"""Writing a run to disk: ``summary.json``, ``trace.parquet``, ``tracks.parquet`` and
(optionally) figures.

Each file is written under a temporary name in its folder, ``.{name}.{pid}-{random hex}.tmp``,
then renamed: a reader never sees half a file, and a writer killed midway leaves only a
temporary file that names it. JSON is strict: no NaN or infinities (:func:`write_json`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hexavoid.outdir import atomic_path

if TYPE_CHECKING:  # the campaign store and its figures use this module without the kernels
    from hexavoid.sim.result import SimResult

__all__ = ["write_json", "write_trace", "write_tracks", "write_run"]


def _strict(data: dict[str, Any]) -> dict[str, Any]:
    """``data`` with every non-finite float (in nested dicts and lists too) made None, and,
    when there was one, a top-level ``"non_finite"`` mapping each one's dotted path
    (``"algorithms.proposed.x"``, a list's items by index) to ``"inf"``, ``"-inf"`` or ``"nan"``."""
    found: dict[str, str] = {}

    def clean(value: Any, path: str) -> Any:
        if isinstance(value, float) and not math.isfinite(value):
            found[path] = str(value)
            return None
        if isinstance(value, dict):
            return {k: clean(v, f"{path}.{k}" if path else str(k)) for k, v in value.items()}
        if isinstance(value, list | tuple):
            return [clean(v, f"{path}.{i}" if path else str(i)) for i, v in enumerate(value)]
        return value

    out = clean(data, "")
    return {**out, "non_finite": found} if found else out


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` as strict JSON (:func:`_strict`), atomically."""
    text = json.dumps(_strict(data), indent=2, allow_nan=False) + "\n"
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_trace(path: Path, result: SimResult) -> None:
    """Write the run's 100 Hz trace as Parquet, atomically."""
    import pyarrow.parquet as pq

    table = result.to_arrow()
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def write_tracks(path: Path, result: SimResult) -> None:
    """Write the run's tracks (:meth:`~hexavoid.sim.result.SimResult.tracks_arrow`) as
    Parquet, atomically."""
    import pyarrow.parquet as pq

    table = result.tracks_arrow()
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def write_run(result: SimResult, out: Path) -> None:
    """``out/summary.json``, ``out/trace.parquet`` and, when the run kept its tracks,
    ``out/tracks.parquet``."""
    write_json(out / "summary.json", result.summary_file())
    write_trace(out / "trace.parquet", result)
    if getattr(result.trace, "track_log", None) is not None:
        write_tracks(out / "tracks.parquet", result)
