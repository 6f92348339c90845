"""Encounter tables: a campaign's encounters read from a CSV or Parquet file, validated once.

A table has one row per obstacle and exactly the columns :data:`COLUMNS` (any order): the
integer ``encounter`` id and the obstacle's radius, initial position, velocity and constant
acceleration (SI units, NED), named as in ``runs.parquet`` so that a campaign's encounters can
be flown again. The format is chosen by the file's extension (:data:`FORMATS`); CSV is read
with pyarrow.csv, every value as text (surrounding blanks ignored) and then parsed, so that a
bad value is named by its row (1-based, the header not counted) and column. An encounter has
as many obstacles as rows with its id, in file order; its rows must be adjacent (an id met
again after another id is refused, naming both rows), and at most
:data:`~hexavoid.sim.budget.MAX_OBSTACLES`. Ids are compared as integers ("07" is 7); the
encounters fly in the order of their first rows, whatever their ids.

The table is read in the main process when the spec is loaded (its SHA-256 goes into the
manifest) and travels, validated, inside the spec to the workers, which never read the file:
hence :data:`MAX_ENCOUNTERS`, well below ``MAX_SCENARIOS``. pyarrow's csv, parquet and compute
modules are imported only to read a table (not on a drawn campaign's start).
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
from pydantic import GetCoreSchemaHandler
from pydantic_core import core_schema

from hexavoid.errors import UserError, elide
from hexavoid.sim.budget import MAX_OBSTACLES

__all__ = ["COLUMNS", "OBSTACLE_COLUMNS", "FORMATS", "MAX_ENCOUNTERS", "MAX_TABLE_BYTES",
           "EncounterTable", "read_encounter_table", "table_of_runs"]  # fmt: skip

# the obstacle's columns of store.SCHEMA (tests/test_encounter_tables.py checks the names)
OBSTACLE_COLUMNS = (
    "radius_m", "obs_x0_ned_m", "obs_y0_ned_m", "obs_z0_ned_m", "obs_vx0_ned_mps",
    "obs_vy0_ned_mps", "obs_vz0_ned_mps", "obs_ax_ned_mps2", "obs_ay_ned_mps2", "obs_az_ned_mps2",
)  # fmt: skip
COLUMNS = ("encounter", *OBSTACLE_COLUMNS)
FORMATS = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}  # by extension, any case
# Each batch's task carries the whole table (88 B a row): 10^5 rows are 8.8 MB a batch, about
# 1 % of a one-second batch; MAX_SCENARIOS (10^8) is the generator's, which draws in the worker.
MAX_ENCOUNTERS = 100_000  # rows (obstacles) of a table
MAX_TABLE_BYTES = 256 * 2**20  # of the file, read whole (hashed and parsed from one read)
# pyarrow's messages
_RAGGED = re.compile(r"Row #(\d+): Expected (\d+) columns, got (\d+)")
_NOT_UTF8 = re.compile(r"In CSV column #(\d+): Row #(\d+): CSV conversion error to string: "
                       "invalid UTF8")  # fmt: skip


@dataclass(frozen=True, eq=False)
class EncounterTable:
    """A validated table: ``ids`` (int64) and ``values`` (float64, one column per
    :data:`OBSTACLE_COLUMNS`), one row per obstacle, read-only, in file order; ``sha256`` of
    the file's bytes. Its length is the number of encounters (adjacent rows of one id)."""

    label: str  # the file as the spec names it, for messages
    sha256: str
    ids: np.ndarray = field(repr=False)
    values: np.ndarray = field(repr=False)
    starts: np.ndarray = field(init=False, repr=False)  # each encounter's first row, and len

    def __post_init__(self) -> None:
        new = np.flatnonzero(self.ids[1:] != self.ids[:-1]) + 1
        starts = np.concatenate(([0], new, [self.ids.shape[0]]))
        starts.setflags(write=False)
        object.__setattr__(self, "starts", starts)

    @property
    def most_obstacles(self) -> int:
        """The most obstacles (rows) of one encounter."""
        return int(np.diff(self.starts).max())

    def __len__(self) -> int:
        return int(self.starts.shape[0] - 1)

    def obstacle(self, index: int) -> dict[str, float]:
        """The first obstacle of encounter ``index`` (:meth:`obstacles`)."""
        return self.obstacles(index)[0]

    def obstacles(self, index: int) -> list[dict[str, float]]:
        """Encounter ``index`` (0-based, in file order): its rows as {column: value} of
        :data:`OBSTACLE_COLUMNS`, in file order."""
        a, b = self.starts[index : index + 2].tolist()
        return [dict(zip(OBSTACLE_COLUMNS, row, strict=True)) for row in self.values[a:b].tolist()]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, EncounterTable):
            return NotImplemented
        return (self.sha256, self.label) == (other.sha256, other.label) and bool(
            np.array_equal(self.ids, other.ids) and np.array_equal(self.values, other.values)
        )

    def __hash__(self) -> int:
        return hash((self.sha256, len(self)))

    @classmethod
    def __get_pydantic_core_schema__(cls, source: Any, handler: GetCoreSchemaHandler) -> Any:
        return core_schema.is_instance_schema(cls)  # built by read_encounter_table only


def _fail(label: str, what: str, row: int | None = None, column: str | None = None) -> UserError:
    where = f" row {row + 1}," if row is not None else ""
    col = f" column {column}:" if column is not None else ":"
    return UserError(f"{label}{where}{col} {what}")


def _first_line(err: BaseException) -> str:
    return elide(" ".join(str(err).split()), 120, 20)


def _read_csv(data: bytes, label: str) -> pa.Table:
    import pyarrow.csv as csv

    if not data.lstrip(b"\xef\xbb\xbf").strip():
        raise _fail(label, "empty file")
    convert = csv.ConvertOptions(
        column_types=dict.fromkeys(COLUMNS, pa.string()),
        strings_can_be_null=False,
        quoted_strings_can_be_null=False,
    )
    try:
        reader = csv.open_csv(
            pa.BufferReader(data), read_options=csv.ReadOptions(use_threads=False),
            convert_options=convert,
        )  # fmt: skip
        _check_names(reader.schema.names, label)  # before a later block is converted
        batches, rows = [], 0
        for batch in reader:
            rows += batch.num_rows
            _check_size(rows, label)
            batches.append(batch)
    except UnicodeDecodeError:  # of the header's names
        raise _fail(label, "not a readable CSV file (its header is not UTF-8 text)") from None
    except pa.ArrowException as err:
        ragged, text = _RAGGED.search(str(err)), _NOT_UTF8.search(str(err))  # one thread:
        if ragged:  # pyarrow knows the line
            line, want, got = ragged.groups()
            raise UserError(f"{label} line {line}: expected {want} values, got {got}") from None
        if text:
            raise UserError(f"{label} line {text[2]}, column {int(text[1]) + 1} (from 1): not "
                            "UTF-8 text") from None  # fmt: skip
        raise _fail(label, f"not a readable CSV file ({_first_line(err)})") from None
    return pa.Table.from_batches(batches, reader.schema)


def _read_parquet(data: bytes, label: str) -> pa.Table:
    import pyarrow.parquet as pq

    try:
        file = pq.ParquetFile(pa.BufferReader(data))
        _check_names(file.schema_arrow.names, label)
        _check_size(file.metadata.num_rows, label)
        return file.read()
    except (pa.ArrowException, OSError, ValueError) as err:
        raise _fail(label, f"not a readable Parquet file ({_first_line(err)})") from None


def _check_names(names: list[str], label: str) -> None:
    seen = set()
    for name in names:
        if name in seen:
            raise _fail(label, f"column {elide(repr(name))} appears twice")
        seen.add(name)
    extra = [n for n in names if n not in COLUMNS]
    if extra:
        raise _fail(label, f"unknown column {elide(repr(extra[0]))} (a table has exactly the "
                           f"columns {COLUMNS[0]}, {COLUMNS[1]}, ... {COLUMNS[-1]})")  # fmt: skip
    missing = [c for c in COLUMNS if c not in seen]
    if missing:
        more = f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""
        raise _fail(label, f"missing column {missing[0]}{more}")


def _check_size(rows: int, label: str) -> None:
    if rows > MAX_ENCOUNTERS:
        raise _fail(label, f"more than {MAX_ENCOUNTERS} rows (the limit of a table)")


def _from_text(col: pa.ChunkedArray, name: str, label: str, integer: bool) -> pa.Array:
    """A text column parsed as int64 (``integer``) or float64; the first bad row is named."""
    import pyarrow.compute as pc

    text = pc.utf8_trim_whitespace(col.combine_chunks())
    target = pa.int64() if integer else pa.float64()
    try:
        return pc.cast(text, target)
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
        pass
    for row, value in enumerate(text.to_pylist()):  # only on the way to an error
        try:
            pc.cast(pa.array([value], pa.string()), target)
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
            must = f"must be {'an integer' if integer else 'a number'}, got {elide(repr(value))}"
            raise _fail(label, "missing value" if value == "" else must, row, name) from None
    raise _fail(label, "cannot be read as numbers", None, name)  # pragma: no cover


def _column(table: pa.Table, name: str, label: str) -> np.ndarray:
    """Column ``name`` as int64 (``encounter``) or float64 numbers, none missing."""
    import pyarrow.compute as pc

    col, integer = table.column(name), name == "encounter"
    kind = col.type
    if pa.types.is_string(kind) or pa.types.is_large_string(kind):
        col = _from_text(col, name, label, integer)
    elif integer and pa.types.is_floating(kind):  # a float column, even of whole numbers
        floats = col.to_numpy().astype(np.float64)
        not_whole = ~(floats == np.floor(floats))
        row = int(np.argmax(not_whole)) if not_whole.any() else 0
        raise _fail(label, f"must be an integer, got {float(floats[row])!r}", row, name)
    elif not (pa.types.is_integer(kind) or pa.types.is_floating(kind)):
        raise _fail(label, f"must hold {'integers' if integer else 'numbers'}, got type {kind}",
                    None, name)  # fmt: skip
    if col.null_count:  # a Parquet null ("" in a CSV was refused above)
        row = int(np.argmax(pc.is_null(col).to_numpy(zero_copy_only=False)))
        raise _fail(label, "missing value", row, name)
    values = col.to_numpy().astype(np.int64 if integer else np.float64)  # uint64: as bits
    bad = np.zeros(0, bool) if integer else ~np.isfinite(values)
    if bad.any():
        row = int(np.argmax(bad))
        raise _fail(label, f"must be finite, got {float(values[row])!r}", row, name)
    return values


def _validated(table: pa.Table, label: str, sha256: str) -> EncounterTable:
    if table.num_rows == 0:
        raise _fail(label, "no rows (a table needs at least one encounter)")
    ids = _column(table, "encounter", label)
    values = np.column_stack([_column(table, name, label) for name in OBSTACLE_COLUMNS])
    radius = values[:, 0]
    if (radius <= 0.0).any():
        row = int(np.argmax(radius <= 0.0))
        raise _fail(label, f"must be > 0, got {float(radius[row])!r}", row, "radius_m")
    starts = np.concatenate(([0], np.flatnonzero(ids[1:] != ids[:-1]) + 1))
    _, first, inverse = np.unique(ids[starts], return_index=True, return_inverse=True)
    again = np.flatnonzero(first[inverse] != np.arange(starts.shape[0]))
    if again.size:  # an id whose rows are not adjacent
        row, before = int(starts[again[0]]), int(starts[first[inverse[again[0]]]])
        raise _fail(label, f"encounter {int(ids[row])} is also row {before + 1}, with other "
                           "encounters between: the rows of an encounter (its obstacles) must "
                           "be adjacent", row, "encounter")  # fmt: skip
    sizes = np.diff(np.concatenate((starts, [ids.shape[0]])))
    if sizes.max() > MAX_OBSTACLES:
        big = int(np.argmax(sizes > MAX_OBSTACLES))
        row = int(starts[big]) + MAX_OBSTACLES
        raise _fail(label, f"encounter {int(ids[row])} has {int(sizes[big])} rows (obstacles), "
                           f"more than {MAX_OBSTACLES} (the limit of obstacles a run)", row,
                    "encounter")  # fmt: skip
    ids.setflags(write=False)
    values.setflags(write=False)
    return EncounterTable(label, sha256, ids, values)


def read_encounter_table(path: Path, label: str) -> EncounterTable:
    """The validated table in ``path`` (``label``: how messages name it). Refused with a
    one-line :class:`UserError` naming the file, and the row and column where one is at fault:
    an unknown extension, a file that is missing, not a regular file, unreadable, too large
    or not of its format; a missing, extra or repeated column; a value that is missing, not a
    number (an integer for ``encounter``), NaN or infinite; a radius <= 0; an id whose rows
    are not adjacent, or more than :data:`~hexavoid.sim.budget.MAX_OBSTACLES`; no rows, or
    more than :data:`MAX_ENCOUNTERS`."""
    kind = FORMATS.get(path.suffix.lower())
    if kind is None:
        raise _fail(label, "an encounter table must be a .csv, .parquet or .pq file "
                           "(chosen by its extension)")  # fmt: skip
    try:
        if not path.exists():
            raise _fail(label, f"no such file ({elide(str(path.absolute()))})")
        if not path.is_file():
            raise _fail(label, "not a regular file")
        if path.stat().st_size > MAX_TABLE_BYTES:
            raise _fail(label, f"larger than {MAX_TABLE_BYTES // 2**20} MiB (the limit)")
        data = path.read_bytes()
    except OSError as err:
        raise _fail(label, f"cannot be read ({err.strerror or err})") from None
    table = (_read_csv if kind == "csv" else _read_parquet)(data, label)
    return _validated(table, label, hashlib.sha256(data).hexdigest())


def table_of_runs(runs: pa.Table, algorithm: str | None = None) -> pa.Table:
    """The encounters of a campaign's ``runs.parquet`` rows (``runs``, as read with
    pyarrow.dataset) as an encounter table in :data:`COLUMNS`: one row per obstacle, its id
    the scenario's ``index``, the scenarios in ``index`` order and each one's obstacles in
    order (its ``obstacles`` list column), from the rows of ``algorithm`` (default: the first
    algorithm of the rows). Written as CSV or Parquet, it flies the same encounters again."""
    import pyarrow.compute as pc

    if algorithm is None:
        algorithm = runs.column("algorithm")[0].as_py()
    runs = runs.filter(pc.equal(runs.column("algorithm"), algorithm)).sort_by("index")
    ids = pc.list_parent_indices(runs.column("obstacles"))
    flat = pc.list_flatten(runs.column("obstacles"))
    columns = {"encounter": pc.take(runs.column("index"), ids)}
    columns.update({name: pc.struct_field(flat, name) for name in OBSTACLE_COLUMNS})
    return pa.table(columns)
