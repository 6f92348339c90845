"""Compiled decisions of entry points (issue 17), flown inside the compiled frame loop.

:func:`~hexavoid.sim.loop.run_frames` takes a ``kernel`` argument, ``(decide, memory)``:
``decide`` is typed as numba's first-class function type :data:`KERNEL_TYPE` (the same type
for every kernel, so that the loop is compiled once and kept in numba's on-disk cache),
``memory`` the kernel's :data:`KERNEL_MEMORY` floats. A built-in's run carries
:func:`no_kernel`, which the loop never calls (it calls ``decide`` only for the registry's
``A_KERNEL``). A dispatcher given as a value of that type is called through its address with
numba's own calling convention, so an exception the kernel raises reaches Python
(measured, ``docs/performance.md``: about 10-30 ns a call more than a call numba links in).
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Iterator
from typing import Any

import numpy as np
from numba import types
from numba.core.dispatcher import Dispatcher
from numba.core.errors import NumbaExperimentalFeatureWarning

from hexavoid.guidance.contract import PluginError
from hexavoid.jit import jit_enabled, njit

__all__ = ["KERNEL_MEMORY", "KERNEL_ARGS", "KERNEL_NUMBA_SIGNATURE", "KERNEL_TYPE", "no_kernel",
           "NO_KERNEL", "checked_kernel", "quiet_first_class"]  # fmt: skip

KERNEL_MEMORY = 16  # floats of state a compiled decision keeps between frames

_V = types.float64[::1]  # a C-contiguous float64 vector
# docs/plugins.md: decide(t_s, r_ned, v_ned, xhat, P, ready, r_s_m, seen, centre_ned,
#                         radius_m, goal_ned, memory) -> (mode, r_cmd_ned)
KERNEL_ARGS = (types.float64, _V, _V, _V, types.float64[:, ::1], types.boolean, types.float64,
               types.boolean, _V, types.float64, _V, _V)  # fmt: skip
KERNEL_NUMBA_SIGNATURE = types.Tuple((types.int64, _V))(*KERNEL_ARGS)
KERNEL_TYPE = types.FunctionType(KERNEL_NUMBA_SIGNATURE)


@contextlib.contextmanager
def quiet_first_class() -> Iterator[None]:
    """A block in which numba's warning that first-class function types are experimental is
    not shown (hexavoid depends on them for entry-point kernels only; tests cover them)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=NumbaExperimentalFeatureWarning)
        yield


@njit
def no_kernel(
    t_s: float, r_ned: np.ndarray, v_ned: np.ndarray, xhat: np.ndarray, P: np.ndarray,
    ready: bool, r_s_m: float, seen: bool, centre_ned: np.ndarray, radius_m: float,
    goal_ned: np.ndarray, memory: np.ndarray,
) -> tuple[int, np.ndarray]:  # fmt: skip
    """The kernel a built-in's run carries (never called): fly to the goal."""
    return 0, goal_ned.copy()


class _NoKernel:
    """:func:`no_kernel` as a built-in's run carries it: numba's wrapper-address protocol with
    the address found once a process. Given the dispatcher itself, numba looks its addresses
    up at every call of the loop (0.14 ms: measured, ``docs/performance.md``)."""

    _address = 0

    def __wrapper_address__(self, *_: Any) -> int:
        if not self._address:
            from numba.experimental.function_type import _get_wrapper_address

            with quiet_first_class():
                self._address = _get_wrapper_address(no_kernel, KERNEL_NUMBA_SIGNATURE)
        return self._address


NO_KERNEL = _NoKernel()  # never called: the loop calls the kernel only for A_KERNEL
_checked: dict[int, Any] = {}


def checked_kernel(kernel: Any, name: str) -> Any:
    """``kernel`` compiled for the kernel signature (once a process); :class:`PluginError`
    naming ``name`` when it is no numba ``@njit`` function, does not compile for the
    signature, or returns another type than ``(int, float64 array)``."""
    if not jit_enabled():
        return kernel  # the reference path: the loop calls it as Python
    if id(kernel) in _checked:
        return _checked[id(kernel)]
    if not isinstance(kernel, Dispatcher):
        raise PluginError(f"{name}: {type(kernel).__name__} is no numba @njit function")
    try:
        with quiet_first_class():
            kernel.compile(KERNEL_NUMBA_SIGNATURE)
    except Exception as err:
        raise PluginError(f"{name}: does not compile for the kernel signature (docs/plugins.md)"
                          f": {type(err).__name__}: {err}") from err  # fmt: skip
    got = kernel.overloads[KERNEL_ARGS].signature.return_type  # type: ignore[attr-defined]
    if got != KERNEL_NUMBA_SIGNATURE.return_type:
        raise PluginError(f"{name}: returns {got}, not (mode: int, r_cmd_ned: float64 array)")
    _checked[id(kernel)] = kernel
    return kernel
