"""The ledger of a campaign folder: ``batches.jsonl``, one line per stored batch.

Each line records a batch file of ``runs.parquet/``: its name, the scenario indices it holds
(as half-open ranges), its row count and the SHA-256 of its bytes. A batch's line is appended
(and flushed to disk) before its file is renamed into place, so a file that no line records
was not written by this campaign: copied, foreign or stray. A line whose file is absent is a
batch that never landed (a kill between the two steps): its scenarios are flown again.

:func:`check` compares the folder with the ledger: every file must be recorded, hash as
recorded, and hold scenarios no other batch holds.
"""

from __future__ import annotations

import bisect
import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hexavoid.outdir import atomic_path

__all__ = ["LEDGER", "BatchRecord", "Problem", "ranges_of", "read_ledger", "append", "rewrite",
           "check"]  # fmt: skip

LEDGER = "batches.jsonl"


@dataclass(frozen=True)
class BatchRecord:
    """One stored batch: ``file`` in ``runs.parquet/``, its scenario ``ranges`` ([start, stop)
    pairs), ``rows`` and ``sha256`` (hex) of the file's bytes."""

    file: str
    ranges: tuple[tuple[int, int], ...]
    rows: int
    sha256: str

    def indices(self) -> np.ndarray:
        """The scenario indices the batch holds, sorted."""
        if not self.ranges:
            return np.empty(0, dtype=np.int64)
        return np.concatenate([np.arange(a, b, dtype=np.int64) for a, b in self.ranges])

    def line(self) -> str:
        return json.dumps({"file": self.file, "ranges": [list(r) for r in self.ranges],
                           "rows": self.rows, "sha256": self.sha256}) + "\n"  # fmt: skip


@dataclass(frozen=True)
class Problem:
    """What is wrong with one file of ``runs.parquet/`` (or one line of the ledger)."""

    name: str
    reason: str


def ranges_of(indices: np.ndarray) -> tuple[tuple[int, int], ...]:
    """Sorted unique ``indices`` as half-open runs: [0, 1, 2, 5] -> ((0, 3), (5, 6))."""
    idx = np.unique(np.asarray(indices, dtype=np.int64))
    if idx.size == 0:
        return ()
    breaks = np.flatnonzero(np.diff(idx) != 1) + 1
    starts = np.concatenate(([idx[0]], idx[breaks]))
    stops = np.concatenate((idx[breaks - 1] + 1, [idx[-1] + 1]))
    return tuple((int(a), int(b)) for a, b in zip(starts, stops, strict=True))


def _record(raw: object) -> BatchRecord:
    if not isinstance(raw, dict) or set(raw) != {"file", "ranges", "rows", "sha256"}:
        raise ValueError("not a batch record")
    file, ranges, rows, sha = raw["file"], raw["ranges"], raw["rows"], raw["sha256"]
    if not isinstance(file, str) or os.sep in file or file.startswith("."):
        raise ValueError("bad file name")
    pairs = tuple((int(a), int(b)) for a, b in ranges)
    if any(not 0 <= a < b for a, b in pairs) or type(rows) is not int or not isinstance(sha, str):
        raise ValueError("bad ranges, rows or hash")
    return BatchRecord(file, pairs, rows, sha)


def read_ledger(path: Path) -> tuple[dict[str, BatchRecord], list[Problem]]:
    """The records by file name, in the order written (a later line for the same file wins),
    and the lines that are not records (each a :class:`Problem` naming the line)."""
    records: dict[str, BatchRecord] = {}
    problems: list[Problem] = []
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return records, problems
    except (OSError, UnicodeDecodeError) as err:
        return records, [Problem(path.name, f"unreadable ({err})")]
    for number, line in enumerate(text.splitlines(), start=1):
        try:
            record = _record(json.loads(line))
        except (ValueError, TypeError):
            problems.append(Problem(f"{path.name} line {number}", "not a batch record"))
            continue
        records.pop(record.file, None)
        records[record.file] = record
    return records, problems


def append(path: Path, record: BatchRecord) -> None:
    """Append ``record`` to the ledger and flush it to disk."""
    with open(path, "a", encoding="utf-8") as f:
        f.write(record.line())
        f.flush()
        os.fsync(f.fileno())


def rewrite(path: Path, records: list[BatchRecord]) -> None:
    """Replace the ledger with ``records``, atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text("".join(r.line() for r in records), encoding="utf-8")


def sha256_of(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def check(
    runs_dir: Path, records: dict[str, BatchRecord]
) -> tuple[list[BatchRecord], list[Problem]]:
    """The records whose files are there and sound, in ledger order, and a :class:`Problem`
    for every other entry of ``runs_dir``: not a regular file, not recorded, a hash that
    differs from the record (changed, truncated), or scenarios an earlier batch holds.
    Hidden entries (temporary files) are not looked at; records without a file are dropped."""
    names = (
        sorted(n for n in os.listdir(runs_dir) if not n.startswith("."))
        if runs_dir.is_dir()
        else []
    )
    problems: list[Problem] = []
    present: set[str] = set()
    for name in names:
        path = runs_dir / name
        if path.is_symlink() or not path.is_file():
            problems.append(Problem(name, "not a file hexavoid wrote"))
        elif name not in records:
            problems.append(Problem(name, f"not recorded in {LEDGER} (copied or foreign)"))
        elif sha256_of(path.read_bytes()) != records[name].sha256:
            problems.append(
                Problem(name, f"its SHA-256 differs from {LEDGER}'s (changed or truncated)")
            )
        else:
            present.add(name)
    good: list[BatchRecord] = []
    starts: list[int] = []  # the good batches' ranges, sorted and disjoint, and their batch
    stops: list[int] = []
    owners: list[str] = []
    for record in records.values():
        if record.file not in present:
            continue
        clash = next((owners[i - 1] for a, b in record.ranges  # the last range starting < b
                      if (i := bisect.bisect_left(starts, b)) and stops[i - 1] > a),
                     None)  # fmt: skip
        if clash is not None:
            problems.append(Problem(record.file, f"holds scenarios that {clash} holds too"))
            continue
        for a, b in record.ranges:
            i = bisect.bisect_left(starts, a)
            starts.insert(i, a)
            stops.insert(i, b)
            owners.insert(i, record.file)
        good.append(record)
    return good, problems
