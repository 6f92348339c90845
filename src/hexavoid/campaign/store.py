"""The campaign folder: ``manifest.json``, ``runs.parquet/`` (one Parquet file per batch) and
the ledger ``batches.jsonl`` (:mod:`hexavoid.campaign.ledger`) that records every batch.

Each finished batch is serialised in memory, hashed, written under a hidden temporary name
that carries the writer's identity, flushed to disk, recorded in the ledger and renamed into
place. Re-opening the folder with the same spec and seed resumes from the recorded batches
after checking every file against its record; rows are only ever read from bytes that hash
as recorded. A file that fails (not recorded, changed, overlapping) stops the campaign with a
:class:`UserError` naming it, unless ``repair`` sets it aside in ``set-aside/`` so that its
scenarios are flown again. The manifest holds the spec, the seed and the fingerprint of the
code that wrote the rows; a different one on an existing folder is refused unless ``force``
deletes what hexavoid wrote there (and nothing else).

The caller holds the folder's writer lock (:func:`hexavoid.outdir.writer_lock`).

pyarrow's parquet, dataset and compute modules are imported where they are used (0.1 s): a
campaign's start, which its workers wait for, does not need them.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
from importlib.metadata import version
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
from pydantic import ValidationError

from hexavoid.campaign import ledger
from hexavoid.campaign.ledger import LEDGER, BatchRecord, Problem
from hexavoid.campaign.spec import CampaignSpec
from hexavoid.errors import UserError
from hexavoid.fingerprint import code_fingerprint
from hexavoid.outdir import folder_kind, refuse_links, writer_id
from hexavoid.sim.output import write_json
from hexavoid.validation import format_validation_error

__all__ = ["SCHEMA", "OBSTACLE", "TRACKING", "CampaignStore", "FIGURES", "SET_ASIDE"]

_F, _I, _B, _S = pa.float64(), pa.int64(), pa.bool_(), pa.string()
# Each obstacle of an encounter: the encounter table's columns (campaign.encounters), and
# the run's outcome against it alone (sim.result.SimResult.obstacles; null when not flown).
OBSTACLE = pa.struct(
    [(name, _F) for name in (
        "radius_m", "obs_x0_ned_m", "obs_y0_ned_m", "obs_z0_ned_m", "obs_vx0_ned_mps",
        "obs_vy0_ned_mps", "obs_vz0_ned_mps", "obs_ax_ned_mps2", "obs_ay_ned_mps2",
        "obs_az_ned_mps2", "min_separation_m", "min_separation_time_s", "first_detection_time_s",
    )]
)  # fmt: skip
# A run's tracks scored against the truth (sim.result.SimResult.tracking; the score's NaN,
# and a run not flown, null)
TRACKING = pa.struct(
    [(name, _I) for name in (
        "ground_truth", "hypotheses", "matches", "misses", "false_positives", "dont_care",
        "id_switches", "fragmentations", "confirmed_tracks", "false_tracks",
    )] + [("position_rmse_m", _F), ("mota", _F)]
)  # fmt: skip
# One row per (scenario index, algorithm): the draw, the run's outcome, its timing. The draw
# and obs_* columns are the first obstacle's; ``obstacles`` lists every one (the first too);
# ``rejected_draws`` counts the draws rejected for all of them.
SCHEMA = pa.schema(
    [
        ("index", _I), ("algorithm", _S), ("excluded", _B), ("rejected_draws", _I),
        ("l_p_m", _F), ("t_go_s", _F), ("v_o_mps", _F), ("a_o_mps2", _F),
        ("theta_p_rad", _F), ("varphi_p_rad", _F), ("radius_m", _F),
        ("obs_x0_ned_m", _F), ("obs_y0_ned_m", _F), ("obs_z0_ned_m", _F),
        ("obs_vx0_ned_mps", _F), ("obs_vy0_ned_mps", _F), ("obs_vz0_ned_mps", _F),
        ("obs_ax_ned_mps2", _F), ("obs_ay_ned_mps2", _F), ("obs_az_ned_mps2", _F),
        ("n_obstacles", _I), ("obstacles", pa.list_(OBSTACLE)),
        ("min_separation_m", _F), ("min_separation_time_s", _F), ("collided", _B),
        ("margin_violated", _B), ("exit_status", _S), ("first_detection_time_s", _F),
        ("goal_reached_time_s", _F), ("max_speed_mps", _F), ("duration_s", _F),
        ("tracking", TRACKING),
        ("bound_min_separation_m", _F), ("bound_slack_s", _F),  # null unless spec.bound
        ("error", _S), ("wall_time_s", _F),
        ("separation_m", pa.list_(pa.float32())),  # every series_period_s from t = 0
    ]
)  # fmt: skip

_MANIFEST, _RUNS, _SUMMARY, _FIGURES = "manifest.json", "runs.parquet", "summary.json", "figures"
FIGURES = ("separation_all.png", "min_separation.png", "bound.png")  # the campaign's figures
SET_ASIDE = "set-aside"  # where repair moves the files that fail the check
_FORMAT = 2  # 2: the ledger records every batch
_OUR_TMP = re.compile(r"\..+\.\d+-[0-9a-f]+\.tmp")  # a temporary file of a hexavoid writer
_V1_BATCH = re.compile(r"part-\d{10}\.parquet")  # format 1 kept no ledger: its batch names


def _read_manifest(path: Path) -> dict[str, Any]:
    try:
        held = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise UserError(f"{path}: unreadable ({err}); use --force to start over") from None
    if not isinstance(held, dict):
        raise UserError(f"{path}: not a campaign manifest; use --force to start over")
    return held


def _first_difference(a: Any, b: Any, path: str = "") -> str:
    """Where two JSON values first differ, e.g. ``spec.base.duration_s: 25.0 != 8.0``."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if a.get(key) != b.get(key):
                return _first_difference(a.get(key), b.get(key), f"{path}.{key}".lstrip("."))
    return f"{path}: {a!r} != {b!r}"


def _spec_json(spec: CampaignSpec) -> dict[str, Any]:
    """The spec as JSON, as a spec file would give it (no per-run algorithm in the base)."""
    return spec.model_dump(mode="json", exclude={"base": {"guidance": {"algorithm"}}})


def _problems_line(out: Path, problems: list[Problem]) -> str:
    first = problems[0]
    more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
    return f"--out {out}: {_RUNS}/{first.name}: {first.reason}{more}"


class CampaignStore:
    """A campaign folder ``out`` for one spec and seed: :meth:`open` it to run, or read an
    :meth:`existing` one. ``records``: the batches it holds, checked."""

    def __init__(self, out: Path, spec: CampaignSpec, seed: int) -> None:
        self.out, self.spec, self.seed = out, spec, seed
        self.runs_dir = out / _RUNS
        self.records: list[BatchRecord] = []
        self.set_aside: list[Problem] = []  # what open(repair=True) moved to SET_ASIDE

    @classmethod
    def open(
        cls, out: Path, spec: CampaignSpec, seed: int, *, force: bool = False,
        restart_other_code: bool = False, repair: bool = False,
    ) -> CampaignStore:  # fmt: skip
        """Create ``out`` or resume it. Refused: a run's folder; a folder holding another
        spec or seed, or rows written by other hexavoid code, unless ``force`` deletes what
        hexavoid wrote there first (``restart_other_code`` does so only for rows of other
        code, whatever campaign that code defined: ``hexavoid paper``'s own); a folder that
        is not a campaign but holds a file of the campaign's names; and batch files that fail
        the ledger's check, unless ``repair`` sets them aside."""
        store = cls(out, spec, seed)
        kind = folder_kind(out)
        if kind == "run":
            raise UserError(f"--out {out} holds a hexavoid run (trace.parquet), not a campaign; "
                            "use another --out")  # fmt: skip
        refuse_links(out, (_MANIFEST, LEDGER, _RUNS, _SUMMARY, _FIGURES, SET_ASIDE,
                           *(f"{_FIGURES}/{name}" for name in FIGURES)))  # fmt: skip
        if force and kind == "other":
            raise UserError(f"--force: --out {out} is not a hexavoid campaign (no {_MANIFEST}); "
                            "nothing deleted")  # fmt: skip
        manifest = {"format": _FORMAT, "spec": _spec_json(spec), "seed": seed,
                    "code": code_fingerprint()}  # fmt: skip
        held = None
        if not force and kind == "campaign":
            held = {k: _read_manifest(out / _MANIFEST).get(k) for k in manifest}
        same = held is not None and {**held, "code": None, "format": None} == {
            **manifest, "code": None, "format": None}  # fmt: skip
        other_code = same and held != manifest
        stale = held is not None and held.get("code") != manifest["code"]  # other code's rows
        if (force and kind == "campaign") or (stale and restart_other_code):
            store._clear()
            held = None
        elif held is not None and held != manifest:
            what = (
                "rows written by other hexavoid code, which a resume would mix with this code's"
                if other_code
                else f"another campaign ({_first_difference(held, manifest)})"
            )
            raise UserError(
                f"--out {out} holds {what}; use another --out, or --force to start over"
            )
        if held is None:
            foreign = [n for n in (_RUNS, LEDGER, _SUMMARY, _FIGURES) if os.path.lexists(out / n)]
            if foreign:
                raise UserError(f"--out {out} holds {', '.join(foreign)} that no hexavoid "
                                f"campaign wrote (no {_MANIFEST}); use another --out")  # fmt: skip
            store.write_json(
                _MANIFEST, {**manifest, "created_with": f"hexavoid {version('hexavoid')}"}
            )
        try:
            store.runs_dir.mkdir(exist_ok=True)
            store._remove_stale_tmp()
            store._check(repair)
        except OSError as err:
            raise UserError(f"--out {out}: cannot write there ({err.strerror or err})") from None
        return store

    @classmethod
    def existing(cls, out: Path) -> CampaignStore:
        """The campaign already in ``out``, to read (its spec and seed from the manifest;
        its batches checked against the ledger)."""
        path = out / _MANIFEST
        if not path.is_file():
            raise UserError(f"{out}: not a campaign folder (no {_MANIFEST})")
        held = _read_manifest(path)
        try:
            store = cls(out, CampaignSpec.model_validate(held["spec"]), int(held["seed"]))
        except ValidationError as err:
            raise UserError(format_validation_error(err, prefix=f"{path}: spec.")) from None
        except (KeyError, TypeError, ValueError) as err:
            raise UserError(f"{path}: not a valid manifest ({err!r})") from None
        store._check(repair=False, compact=False)
        return store

    def _check(self, repair: bool, compact: bool = True) -> None:
        """Load the ledger and check the batch files against it (see the module doc);
        ``compact``: rewrite the ledger without the records of batches that never landed."""
        records, problems = ledger.read_ledger(self.out / LEDGER)
        good, bad = ledger.check(self.runs_dir, records)
        problems += bad
        if problems and not repair:
            raise UserError(f"{_problems_line(self.out, problems)}; --repair sets the bad "
                            "files aside and flies their scenarios again")  # fmt: skip
        for problem in problems:
            if os.path.lexists(self.runs_dir / problem.name):
                self._move_aside(problem.name)
        self.set_aside = problems
        if compact and (len(good) != len(records) or problems):  # set aside, never landed
            ledger.rewrite(self.out / LEDGER, good)
        self.records = good

    def _move_aside(self, name: str) -> None:
        dest_dir = self.out / SET_ASIDE
        dest_dir.mkdir(exist_ok=True)
        dest, k = dest_dir / name, 0
        while os.path.lexists(dest):
            k += 1
            dest = dest_dir / f"{name}.{k}"
        os.rename(self.runs_dir / name, dest)

    def _remove_stale_tmp(self) -> None:
        """Temporary files a killed writer left (the lock says no writer is alive)."""
        for folder in (self.out, self.runs_dir):
            for name in os.listdir(folder):
                if _OUR_TMP.fullmatch(name) and (folder / name).is_file():
                    (folder / name).unlink()

    def _clear(self) -> None:
        """Delete what hexavoid wrote here (the ledger's batches, the manifest, the ledger,
        the summary and the figures), after checking that runs.parquet holds nothing else;
        never follows a link; leaves anything else in place."""
        records, _ = ledger.read_ledger(self.out / LEDGER)
        fmt = _read_manifest(self.out / _MANIFEST).get("format")
        ours = set(records)
        names = os.listdir(self.runs_dir) if self.runs_dir.is_dir() else []
        stray = [n for n in names if n not in ours and not _OUR_TMP.fullmatch(n)
                 and not (fmt == 1 and _V1_BATCH.fullmatch(n))]  # fmt: skip
        if stray:
            raise UserError(f"--force: --out {self.out}: {_RUNS}/ holds {len(stray)} file(s) "
                            f"hexavoid did not write ({stray[0]}, ...); move them away first; "
                            "nothing deleted")  # fmt: skip
        files = [self.runs_dir / n for n in names]
        files += [self.out / _FIGURES / n for n in FIGURES]
        files += [self.out / n for n in (_SUMMARY, LEDGER, _MANIFEST)]
        for path in files:
            if path.is_file() and not path.is_symlink():
                path.unlink()
        for folder in (self.runs_dir, self.out / _FIGURES):
            with contextlib.suppress(OSError):  # not there, or holds someone else's files
                folder.rmdir()

    def write_json(self, name: str, data: dict[str, Any]) -> Path:
        """Write ``out/name`` (:func:`hexavoid.sim.output.write_json`)."""
        write_json(self.out / name, data)
        return self.out / name

    def done_indices(self) -> np.ndarray:
        """Sorted indices of the scenarios whose rows are stored."""
        if not self.records:
            return np.empty(0, dtype=np.int64)
        return np.sort(np.concatenate([r.indices() for r in self.records]))

    def write_batch(self, table: pa.Table) -> Path:
        """Store one finished batch (see the module doc); its name is its first index."""
        import pyarrow.parquet as pq

        indices = table.column("index").to_numpy()
        ranges = ledger.ranges_of(indices)
        final = self.runs_dir / f"part-{ranges[0][0]:010d}.parquet"
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink)
        data = sink.getvalue().to_pybytes()
        record = BatchRecord(final.name, ranges, table.num_rows, ledger.sha256_of(data))
        tmp = self.runs_dir / f".{final.name}.{writer_id()}.tmp"
        try:
            with open(tmp, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            ledger.append(self.out / LEDGER, record)
            os.replace(tmp, final)
        except OSError as err:
            tmp.unlink(missing_ok=True)
            raise UserError(f"{final}: cannot write ({err.strerror or err})") from None
        self.records.append(record)
        return final

    def read(self, columns: list[str], n: int) -> pa.Table:
        """Index, algorithm and the named columns of the rows with ``index < n``, sorted by
        algorithm and index; read from bytes that hash as the ledger records."""
        import pyarrow.compute as pc
        import pyarrow.parquet as pq

        columns = list(dict.fromkeys(["index", "algorithm", *columns]))
        recorded = {r.file for r in self.records}
        names = sorted(os.listdir(self.runs_dir)) if self.runs_dir.is_dir() else []
        problems = [Problem(name, "appeared while the campaign ran") for name in names
                    if not name.startswith(".") and name not in recorded]  # fmt: skip
        tables = [pa.Table.from_batches([], SCHEMA).select(columns)]
        for record in self.records:
            path = self.runs_dir / record.file
            data = path.read_bytes() if path.is_file() else b""
            if ledger.sha256_of(data) != record.sha256:
                problems.append(Problem(record.file, "changed while the campaign ran"))
            if problems:
                raise UserError(f"{_problems_line(self.out, problems)}; run again with --repair")
            tables.append(pq.read_table(pa.BufferReader(data), columns=columns, schema=SCHEMA))
        table = pa.concat_tables(tables)
        table = table.filter(pc.less(table.column("index"), n))
        return table.sort_by([("algorithm", "ascending"), ("index", "ascending")])
