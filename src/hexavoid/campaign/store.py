"""The campaign folder: ``manifest.json`` and ``runs.parquet/``, one Parquet file per batch.

``runs.parquet`` is a folder (a Parquet dataset) holding one file per finished batch, each
written under a hidden temporary name, flushed to disk and renamed into place, so a file
either is whole or is not there. The files are the record of what is done: re-opening the
folder with the same spec and seed resumes from them. The manifest holds the spec, the seed
and the fingerprint of the code that wrote the rows; a different one on an existing folder is
refused unless ``force`` clears the folder.

pyarrow's parquet, dataset and compute modules are imported where they are used (0.1 s): a
campaign's start, which its workers wait for, does not need them.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import shutil
from importlib.metadata import version
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa
from pydantic import ValidationError

from hexavoid.campaign.spec import CampaignSpec
from hexavoid.errors import UserError
from hexavoid.sim.output import prepare_out_dir, write_json
from hexavoid.validation import format_validation_error

if TYPE_CHECKING:
    import pyarrow.dataset as ds

__all__ = ["SCHEMA", "CampaignStore", "OUTPUT_NAMES", "code_fingerprint"]

_F, _I, _B, _S = pa.float64(), pa.int64(), pa.bool_(), pa.string()
# One row per (scenario index, algorithm): the draw, the run's outcome, its timing.
SCHEMA = pa.schema(
    [
        ("index", _I), ("algorithm", _S), ("excluded", _B), ("rejected_draws", _I),
        ("l_p_m", _F), ("t_go_s", _F), ("v_o_mps", _F), ("a_o_mps2", _F),
        ("theta_p_rad", _F), ("varphi_p_rad", _F), ("radius_m", _F),
        ("obs_x0_ned_m", _F), ("obs_y0_ned_m", _F), ("obs_z0_ned_m", _F),
        ("obs_vx0_ned_mps", _F), ("obs_vy0_ned_mps", _F), ("obs_vz0_ned_mps", _F),
        ("obs_ax_ned_mps2", _F), ("obs_ay_ned_mps2", _F), ("obs_az_ned_mps2", _F),
        ("min_separation_m", _F), ("min_separation_time_s", _F), ("collided", _B),
        ("margin_violated", _B), ("exit_status", _S), ("first_detection_time_s", _F),
        ("goal_reached_time_s", _F), ("max_speed_mps", _F), ("duration_s", _F),
        ("error", _S), ("wall_time_s", _F),
        ("separation_m", pa.list_(pa.float32())),  # every series_period_s from t = 0
    ]
)  # fmt: skip

_MANIFEST, _RUNS = "manifest.json", "runs.parquet"
OUTPUT_NAMES = (_MANIFEST, _RUNS, "summary.json", "figures")  # what force clears
_FORMAT = 1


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


@functools.cache
def code_fingerprint() -> str:
    """SHA-256 of this installation's hexavoid sources and built-in scenarios: rows written by
    other code are not resumed into a campaign (they would mix two versions' results)."""
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for path in sorted([*root.rglob("*.py"), *root.rglob("*.toml")]):
        digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def _spec_json(spec: CampaignSpec) -> dict[str, Any]:
    """The spec as JSON, as a spec file would give it (no per-run algorithm in the base)."""
    return spec.model_dump(mode="json", exclude={"base": {"guidance": {"algorithm"}}})


class CampaignStore:
    """A campaign folder ``out`` for one spec and seed: :meth:`open` it to run, or read an
    :meth:`existing` one."""

    def __init__(self, out: Path, spec: CampaignSpec, seed: int) -> None:
        self.out, self.spec, self.seed = out, spec, seed
        self.runs_dir = out / _RUNS

    @classmethod
    def open(
        cls, out: Path, spec: CampaignSpec, seed: int, *, force: bool = False,
        restart_other_code: bool = False,
    ) -> CampaignStore:  # fmt: skip
        """Create ``out`` or resume it: a folder holding another spec or seed, or rows written
        by other hexavoid code, is refused, unless ``force`` clears its campaign files
        (:data:`OUTPUT_NAMES`) first; ``restart_other_code`` clears them only in that last
        case (the same campaign, other code: its rows are out of date)."""
        store = cls(out, spec, seed)
        manifest = {"format": _FORMAT, "spec": _spec_json(spec), "seed": seed,
                    "code": code_fingerprint()}  # fmt: skip
        path = out / _MANIFEST
        held = None
        if not force and path.exists():
            held = {k: _read_manifest(path).get(k) for k in manifest}
        other_code = held is not None and held != manifest and {**held, "code": None} == {
            **manifest, "code": None}  # fmt: skip
        if force or (other_code and restart_other_code):
            store._clear()
            held = None
        prepare_out_dir(out)
        if held is not None and held != manifest:
            what = (
                "rows written by other hexavoid code, which a resume would mix with this code's"
                if other_code
                else f"another campaign ({_first_difference(held, manifest)})"
            )
            raise UserError(
                f"--out {out} holds {what}; use another --out, or --force to start over"
            )
        if held is None:
            if store.runs_dir.exists():
                raise UserError(f"--out {out}: {_RUNS} exists without {_MANIFEST}; use --force")
            store.write_json(
                _MANIFEST, {**manifest, "created_with": f"hexavoid {version('hexavoid')}"}
            )
        try:
            store.runs_dir.mkdir(exist_ok=True)
            for stale in store.runs_dir.glob(".*.tmp"):  # left by a killed run
                stale.unlink()
        except OSError as err:
            raise UserError(f"--out {out}: cannot write there ({err.strerror or err})") from None
        return store

    @classmethod
    def existing(cls, out: Path) -> CampaignStore:
        """The campaign already in ``out``, to read (its spec and seed from the manifest)."""
        path = out / _MANIFEST
        if not path.is_file():
            raise UserError(f"{out}: not a campaign folder (no {_MANIFEST})")
        held = _read_manifest(path)
        try:
            return cls(out, CampaignSpec.model_validate(held["spec"]), int(held["seed"]))
        except ValidationError as err:
            raise UserError(format_validation_error(err, prefix=f"{path}: spec.")) from None
        except (KeyError, TypeError, ValueError) as err:
            raise UserError(f"{path}: not a valid manifest ({err!r})") from None

    def _clear(self) -> None:
        for name in OUTPUT_NAMES:
            p = self.out / name
            if p.is_dir():
                shutil.rmtree(p)
            elif p.exists():
                p.unlink()

    def write_json(self, name: str, data: dict[str, Any]) -> Path:
        """Write ``out/name`` atomically; a full disk or lost folder is a user error."""
        path = self.out / name
        try:
            write_json(path, data)
        except OSError as err:
            raise UserError(f"{path}: cannot write ({err.strerror or err})") from None
        return path

    def dataset(self) -> ds.Dataset:
        """The finished rows as a pyarrow dataset (hidden temporary files are ignored)."""
        import pyarrow.dataset as ds

        return ds.dataset(self.runs_dir, format="parquet", schema=SCHEMA)

    def done_indices(self) -> np.ndarray:
        """Sorted indices of the scenarios whose rows are stored."""
        if not any(not p.name.startswith((".", "_")) for p in self.runs_dir.iterdir()):
            return np.empty(0, dtype=np.int64)  # a new campaign: no dataset to open
        idx = self.dataset().to_table(columns=["index"]).column("index").to_numpy()
        return np.unique(idx)

    def write_batch(self, table: pa.Table) -> Path:
        """Store one finished batch atomically; its name is its first scenario index."""
        import pyarrow.compute as pc
        import pyarrow.parquet as pq

        first = int(pc.min(table.column("index")).as_py())
        final = self.runs_dir / f"part-{first:010d}.parquet"
        tmp = self.runs_dir / f".{final.name}.tmp"
        try:
            with open(tmp, "wb") as f:
                pq.write_table(table, f)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, final)
        except OSError as err:
            tmp.unlink(missing_ok=True)
            raise UserError(f"{final}: cannot write ({err.strerror or err})") from None
        return final

    def read(self, columns: list[str], n: int) -> pa.Table:
        """Index, algorithm and the named columns of the rows with ``index < n``, sorted by
        algorithm and index."""
        import pyarrow.dataset as ds

        columns = list(dict.fromkeys(["index", "algorithm", *columns]))
        table = self.dataset().to_table(columns=columns, filter=ds.field("index") < n)
        return table.sort_by([("algorithm", "ascending"), ("index", "ascending")])
