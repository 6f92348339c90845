"""One switch for compiling the hot path.

Every hot-path function is decorated with :func:`njit`. It is numba's ``njit`` with an on-disk
cache, so a second process loads the machine code instead of compiling it. Setting the
environment variable ``NUMBA_DISABLE_JIT=1`` turns every decorated function back into the
plain Python source it was written as: that is the *reference path*, and the tests check that
both paths agree.

Compiled code uses numpy's error model: a division by zero gives inf or NaN, as in numpy,
instead of raising, so that the hot loops carry no zero test before every division; the
loop's divergence check catches any non-finite state.

numba caches where it can write: ``NUMBA_CACHE_DIR``, else the package's ``__pycache__``
folders, else the user's cache folder (``$XDG_CACHE_HOME/numba`` or ``~/.cache/numba``), each
tried by writing a file there; where none can be written it refuses to decorate at all
(RuntimeError, "no locator available"). Then, before anything is decorated, this module
points ``NUMBA_CACHE_DIR`` at a fresh temporary folder, for this process and the processes
it starts, removed when it exits, and says so once on stderr.
"""

from __future__ import annotations

import atexit
import os
import shutil
import sys
import tempfile
from collections.abc import Callable
from typing import Literal, TypeVar

import numba
import numpy as np

from hexavoid.errors import UserError

__all__ = ["njit", "njit_inline", "jit_enabled", "copy_into", "fill_nan", "load_numba_target"]

F = TypeVar("F", bound=Callable[..., object])
TEMPORARY_CACHE_NOTE = (
    "hexavoid: note: no numba cache folder can be written; compiled code is cached in {path} "
    "for this command only (set NUMBA_CACHE_DIR to keep it)"
)


def _probe() -> None:
    """Decorated with ``cache=True`` only to learn whether numba finds a cache folder."""


def _remove(path: str, owner: int) -> None:
    if os.getpid() == owner:  # not in a forked child that exits through atexit
        shutil.rmtree(path, ignore_errors=True)


def _ensure_cache_folder() -> None:
    """A temporary ``NUMBA_CACHE_DIR`` when numba can write no cache folder (module doc)."""
    try:
        numba.njit(cache=True)(_probe)
    except RuntimeError as err:
        if "no locator available" not in str(err):
            raise
        try:
            path = tempfile.mkdtemp(prefix="hexavoid-numba-")
        except OSError as tmp_err:
            raise UserError(f"no numba cache folder can be written, nor a temporary one "
                            f"({tmp_err.strerror or tmp_err}): set NUMBA_CACHE_DIR to a "
                            f"writable folder") from None  # fmt: skip
        numba.config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"] = path  # type: ignore[attr-defined]
        atexit.register(_remove, path, os.getpid())
        print(TEMPORARY_CACHE_NOTE.format(path=path), file=sys.stderr)


_ensure_cache_folder()


def njit(fn: F) -> F:
    """Compile ``fn`` in nopython mode with an on-disk cache and numpy's error model (identity
    when JIT is disabled)."""
    return _compiled(fn, "never")


def njit_inline(fn: F) -> F:
    """:func:`njit`, and inlined into its compiled callers by numba itself (its
    ``inline="always"``), for a small function between two large ones: compiled on its own it
    would be one more kernel whose compile links and optimises everything it calls again."""
    return _compiled(fn, "always")


def _compiled(fn: F, inline: Literal["never", "always"]) -> F:
    dispatcher = numba.njit(cache=True, nogil=True, error_model="numpy", inline=inline)
    return dispatcher(fn)  # type: ignore[return-value]


def jit_enabled() -> bool:
    """True when numba compiles (``NUMBA_DISABLE_JIT`` is not set to 1)."""
    return not numba.config.DISABLE_JIT  # type: ignore[attr-defined]


@njit
def copy_into(dst: np.ndarray, src: np.ndarray) -> None:
    """``dst[:] = src`` for 1-D arrays, one element at a time. numba compiles an array slice
    assignment with a shape check whose error message alone costs about 2 s of a cold compile.
    """
    for i in range(src.shape[0]):
        dst[i] = src[i]


@njit
def fill_nan(rows: np.ndarray) -> None:
    """Every element of the 2-D ``rows`` set to NaN, one at a time (see :func:`copy_into`)."""
    for i in range(rows.shape[0]):
        for j in range(rows.shape[1]):
            rows[i, j] = np.nan


def load_numba_target() -> None:
    """Load numba's CPU target now, without scipy.linalg.

    The first call of any compiled function loads numba's typing and lowering registries. One
    of them imports scipy.linalg only to learn whether a BLAS is there for ``np.dot`` and
    ``np.linalg`` (0.1-0.2 s of a command's start here, most of it scipy's array-API layer
    importing numpy's lazy submodules). No hexavoid kernel calls them, so that import is
    refused while the registries load: numba then counts no BLAS, which only its 1-D dot
    products consult (they fall back to a loop). ``scipy.linalg`` imports as usual afterwards.
    """
    refused = "scipy.linalg" not in sys.modules
    if refused:
        sys.modules["scipy.linalg"] = None  # type: ignore[assignment]  # import raises ImportError
    try:
        copy_into(np.empty(0), np.empty(0))  # the first call of a compiled function loads it
    finally:
        if refused:
            del sys.modules["scipy.linalg"]
