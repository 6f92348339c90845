"""Writing a run to disk: ``summary.json``, ``trace.parquet`` and (optionally) figures.

Each file is written under a temporary name in its folder, ``.{name}.{pid}-{random hex}.tmp``,
then renamed: a reader never sees half a file, and a writer killed midway leaves only a
temporary file that names it. JSON is strict: no NaN or infinities (:func:`write_json`).
"""

from __future__ import annotations

import contextlib
import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hexavoid.errors import UserError
from hexavoid.outdir import writer_id

if TYPE_CHECKING:  # the campaign store and its figures use this module without the kernels
    from hexavoid.sim.result import SimResult

__all__ = ["write_json", "write_trace", "write_run"]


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


@contextlib.contextmanager
def _atomic(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path`` to write, renamed to ``path`` when the block ends
    and removed when it fails; an OSError is a user error naming ``path``."""
    tmp = path.with_name(f".{path.name}.{writer_id()}.tmp")
    try:
        yield tmp
        tmp.replace(path)
    except OSError as err:
        raise UserError(f"{path}: cannot write ({err.strerror or err})") from None
    finally:
        with contextlib.suppress(OSError):  # gone already once renamed
            tmp.unlink(missing_ok=True)


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` as strict JSON (:func:`_strict`), atomically."""
    text = json.dumps(_strict(data), indent=2, allow_nan=False) + "\n"
    with _atomic(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_trace(path: Path, result: SimResult) -> None:
    """Write the run's 100 Hz trace as Parquet, atomically."""
    import pyarrow.parquet as pq

    table = result.to_arrow()
    with _atomic(path) as tmp:
        pq.write_table(table, tmp)


def write_run(result: SimResult, out: Path) -> None:
    """``out/summary.json`` and ``out/trace.parquet`` of one run."""
    write_json(out / "summary.json", result.summary)
    write_trace(out / "trace.parquet", result)
