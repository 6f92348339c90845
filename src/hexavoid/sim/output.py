"""Writing a run to disk: ``summary.json``, ``trace.parquet`` and (optionally) figures."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hexavoid.errors import UserError

if TYPE_CHECKING:  # the campaign store and its figures use this module without the kernels
    from hexavoid.sim.result import SimResult

__all__ = ["prepare_out_dir", "write_json", "write_trace", "write_run"]


def prepare_out_dir(path: Path) -> Path:
    """Create ``path`` (and parents); a folder that cannot be written is a user error."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".hexavoid-write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as err:
        raise UserError(f"--out {path}: cannot write there ({err.strerror or err})") from None
    return path


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write JSON atomically (temporary name, then rename)."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    tmp.replace(path)


def write_trace(path: Path, result: SimResult) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.table(dict(result.trace)), path)


def write_run(result: SimResult, out: Path) -> None:
    """``out/summary.json`` and ``out/trace.parquet`` of one run."""
    write_json(out / "summary.json", result.summary)
    write_trace(out / "trace.parquet", result)
