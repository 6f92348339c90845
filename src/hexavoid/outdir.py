"""Output folders: a safe default name, one writer at a time, and what kind of folder it is.

- :func:`default_out` makes a scenario's or spec's ``name`` one safe path component under
  ``runs/``: a name never decides where outside ``runs/`` output goes.
- :func:`writer_lock` holds an exclusive advisory lock (``flock``) on ``.hexavoid.lock`` in
  the folder for as long as hexavoid writes there. The kernel releases it when the process
  ends, however it ends (SIGKILL included), so a lock is never stale; a second writer is
  refused at once, naming the holder. Re-entrant within a process.
- :func:`folder_kind` tells a run's folder from a campaign's, so that neither command
  writes over the other's outputs (:func:`check_run_folder`; the campaign store checks its
  own), and :func:`refuse_links` refuses a folder whose outputs are symbolic links.
"""

from __future__ import annotations

import contextlib
import datetime
import fcntl
import os
import re
import secrets
import socket
import time
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Literal

from hexavoid.errors import UserError

__all__ = [
    "LOCK_NAME",
    "prepare_out_dir",
    "MAX_COMPONENT_CHARS",
    "safe_component",
    "default_out",
    "writer_lock",
    "writer_id",
    "atomic_path",
    "folder_kind",
    "refuse_links",
    "check_run_folder",
]

LOCK_NAME = ".hexavoid.lock"
MAX_COMPONENT_CHARS = 100  # longer names are cut to this many characters
_UNSAFE = re.compile(r"[^A-Za-z0-9._-]")
_writer_ids: dict[int, str] = {}  # pid -> its identity (a forked child has its own)
_held: set[tuple[int, int]] = set()  # (device, inode) of the lock files this process holds


def safe_component(name: str) -> str:
    """``name`` as one path component: every character but ASCII letters, digits, ``.``,
    ``_`` and ``-`` becomes ``_`` (separators, NUL, spaces, non-ASCII), a leading ``.``
    becomes ``_`` (so no ``..`` and no hidden folder), cut to :data:`MAX_COMPONENT_CHARS`;
    an empty name is ``unnamed``."""
    safe = _UNSAFE.sub("_", name)[:MAX_COMPONENT_CHARS]
    if safe.startswith("."):
        safe = "_" + safe[1:]
    return safe or "unnamed"


def prepare_out_dir(path: Path) -> Path:
    """Create ``path`` (and parents); a folder that cannot be written is a user error."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".hexavoid-write-test.{writer_id()}.tmp"  # two writers: two probes
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as err:
        raise UserError(f"--out {path}: cannot write there ({err.strerror or err})") from None
    return path


def default_out(name: str) -> Path:
    """The output folder used when ``--out`` is not given: ``runs/<safe name>``."""
    return Path("runs") / safe_component(name)


@contextlib.contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path`` (named with :func:`writer_id`) to write; when the
    block ends it is flushed to disk and renamed to ``path``, and removed when it fails. An
    OSError is a :class:`UserError` naming ``path``."""
    tmp = path.with_name(f".{path.name}.{writer_id()}.tmp")
    try:
        yield tmp
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        tmp.replace(path)
    except OSError as err:
        raise UserError(f"{path}: cannot write ({err.strerror or err})") from None
    finally:
        with contextlib.suppress(OSError):  # gone already once renamed
            tmp.unlink(missing_ok=True)


def writer_id() -> str:
    """This process's identity in temporary file names: its pid and a random token."""
    pid = os.getpid()
    return _writer_ids.setdefault(pid, f"{pid}-{secrets.token_hex(4)}")


@contextlib.contextmanager
def writer_lock(out: Path, what: str) -> Iterator[Path]:
    """Create ``out`` and hold its writer lock for the block (``what``, e.g. ``"campaign"``,
    is written into the lock file for a refused writer's message). Raises :class:`UserError`
    when another process holds it."""
    prepare_out_dir(out)
    path = out / LOCK_NAME
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
    except OSError as err:
        raise UserError(f"--out {out}: cannot create {LOCK_NAME} ({err.strerror or err})") from None
    st = os.fstat(fd)
    key = (st.st_dev, st.st_ino)
    if key in _held:  # this process holds it already, in an enclosing block
        os.close(fd)
        yield out
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = _holder(fd)
        os.close(fd)
        raise UserError(
            f"--out {out} is in use by {holder}; wait for it to end or use another --out"
        ) from None
    except OSError as err:  # a file system without locks
        os.close(fd)
        raise UserError(f"--out {out}: cannot lock {LOCK_NAME} ({err.strerror or err})") from None
    since = datetime.datetime.now().astimezone().isoformat(timespec="seconds")
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"hexavoid {what} (pid {os.getpid()} on {socket.gethostname()}, since "
                  f"{since})\n".encode(), 0)  # fmt: skip
    _held.add(key)
    try:
        yield out
    finally:
        _held.discard(key)
        os.close(fd)  # releases the lock


def _holder(fd: int) -> str:
    """Who holds the lock, from the line the holder writes just after taking it (read again
    for up to 0.2 s, since a lock taken a moment ago may not have its line yet)."""
    for _ in range(20):
        line = os.pread(fd, 300, 0).decode("utf-8", "replace").strip()
        if line:
            return line
        time.sleep(0.01)
    return "another process"


def _entries(out: Path) -> list[str]:
    """The names in ``out`` but the lock file (none when ``out`` does not exist)."""
    try:
        return sorted(name for name in os.listdir(out) if name != LOCK_NAME)
    except FileNotFoundError:
        return []


def folder_kind(out: Path) -> Literal["campaign", "run", "empty", "other"]:
    """``campaign`` (it holds a ``manifest.json``), ``run`` (a ``trace.parquet``), ``empty``
    (missing, or nothing but the lock file) or ``other``."""
    if os.path.lexists(out / "manifest.json"):
        return "campaign"
    if os.path.lexists(out / "trace.parquet"):
        return "run"
    return "other" if _entries(out) else "empty"


def refuse_links(out: Path, names: Iterable[str]) -> None:
    """Refuse a folder where any of the paths hexavoid writes (``names``, relative to
    ``out``) is a symbolic link: writing or deleting through it would reach outside ``out``."""
    for name in names:
        if (out / name).is_symlink():
            raise UserError(f"--out {out}: {name} is a symbolic link; hexavoid writes only "
                            "into the folder itself")  # fmt: skip


def check_run_folder(out: Path) -> None:
    """Refuse ``out`` for a run when it is a campaign's folder or when a path the run writes
    (``summary.json``, ``trace.parquet``, ``figures/`` and what it holds) is a link."""
    if folder_kind(out) == "campaign":
        raise UserError(f"--out {out} holds a hexavoid campaign (manifest.json), not a run; "
                        "use another --out")  # fmt: skip
    figures = out / "figures"
    inside = os.listdir(figures) if figures.is_dir() and not figures.is_symlink() else []
    refuse_links(out, ("summary.json", "trace.parquet", "figures",
                       *(f"figures/{name}" for name in inside)))  # fmt: skip
