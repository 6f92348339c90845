"""One switch for compiling the hot path.

Every hot-path function is decorated with :func:`njit`. It is numba's ``njit`` with an on-disk
cache, so a second process loads the machine code instead of compiling it. Setting the
environment variable ``NUMBA_DISABLE_JIT=1`` turns every decorated function back into the
plain Python source it was written as: that is the *reference path*, and the tests check that
both paths agree.

Compiled code uses numpy's error model: a division by zero gives inf or NaN, as in numpy,
instead of raising, so that the hot loops carry no zero test before every division; the
loop's divergence check catches any non-finite state.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import numba
import numpy as np

__all__ = ["njit", "jit_enabled", "copy_into"]

F = TypeVar("F", bound=Callable[..., object])


def njit(fn: F) -> F:
    """Compile ``fn`` in nopython mode with an on-disk cache and numpy's error model (identity
    when JIT is disabled)."""
    return numba.njit(cache=True, nogil=True, error_model="numpy")(fn)  # type: ignore[return-value]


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
