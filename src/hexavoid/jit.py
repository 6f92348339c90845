"""One switch for compiling the hot path.

Every hot-path function is decorated with :func:`njit`. It is numba's ``njit`` with an on-disk
cache, so a second process loads the machine code instead of compiling it. Setting the
environment variable ``NUMBA_DISABLE_JIT=1`` turns every decorated function back into the
plain Python source it was written as: that is the *reference path*, and the tests check that
both paths agree.

Compiled code uses numpy's error model: a division by zero gives inf or NaN, as in numpy,
instead of raising, so that the hot loops carry no zero test before every division; the
loop's divergence check catches any non-finite state.

numba's cache knows a kernel's own source file, not the modules it calls: after an edit of a
callee in another module it would load the stale machine code. So the kernels are cached in a
folder keyed by the fingerprint of the whole package's sources
(:func:`hexavoid.fingerprint.code_fingerprint`): ``<base>/kernels-<16 hex>``, where ``<base>``
is ``NUMBA_CACHE_DIR`` or else the package's ``__pycache__``, or where that cannot be
written the user's cache folder (``$XDG_CACHE_HOME/hexavoid`` or ``~/.cache/hexavoid``). Any
edit of the sources starts a new folder (a cold compile); in the package's own
``__pycache__`` the folders of other fingerprints are removed (a shared folder may serve
other installations). Where neither can be written, a fresh temporary folder is the base,
for this process and the processes it starts, removed when it exits, and that is said once
on stderr.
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
from hexavoid.fingerprint import code_fingerprint

__all__ = ["njit", "njit_inline", "jit_enabled", "copy_into", "fill_nan", "load_numba_target"]

F = TypeVar("F", bound=Callable[..., object])
TEMPORARY_CACHE_NOTE = (
    "hexavoid: note: no numba cache folder can be written; compiled code is cached in {path} "
    "for this command only (set NUMBA_CACHE_DIR to keep it)"
)


_KEY_PREFIX = "kernels-"


def _remove(path: str, owner: int) -> None:
    if os.getpid() == owner:  # not in a forked child that exits through atexit
        shutil.rmtree(path, ignore_errors=True)


def _writable(folder: str) -> bool:
    try:
        os.makedirs(folder, exist_ok=True)
        probe = os.path.join(folder, f".probe-{os.getpid()}")
        with open(probe, "wb"):
            pass
        os.unlink(probe)
    except OSError:
        return False
    return True


def _use_keyed_cache() -> None:
    """Point numba's cache at this fingerprint's folder (module doc). ``NUMBA_CACHE_DIR`` is
    set to it too: numba reads its configuration from the environment again as it compiles,
    and the processes this one starts then use the same folder."""
    key = _KEY_PREFIX + code_fingerprint()[:16]
    given = os.environ.get("NUMBA_CACHE_DIR")
    if given and os.path.basename(given.rstrip(os.sep)).startswith(_KEY_PREFIX):
        given = os.path.dirname(given.rstrip(os.sep))  # set by a process like this one
    user = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    own = os.path.join(os.path.dirname(__file__), "__pycache__")
    base = next((b for b in (given or own, os.path.join(user, "hexavoid"))
                 if _writable(os.path.join(b, key))), "")  # fmt: skip
    if not base:
        try:
            base = tempfile.mkdtemp(prefix="hexavoid-numba-")
        except OSError as err:
            raise UserError(f"no numba cache folder can be written, nor a temporary one "
                            f"({err.strerror or err}): set NUMBA_CACHE_DIR to a writable "
                            f"folder") from None  # fmt: skip
        atexit.register(_remove, base, os.getpid())
        print(TEMPORARY_CACHE_NOTE.format(path=base), file=sys.stderr)
        os.makedirs(os.path.join(base, key))
    for old in os.listdir(base) if base == own else []:  # other sources': never loaded again
        if old.startswith(_KEY_PREFIX) and old != key:
            shutil.rmtree(os.path.join(base, old), ignore_errors=True)
    folder = os.path.join(base, key)
    numba.config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"] = folder  # type: ignore[attr-defined]


_use_keyed_cache()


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
