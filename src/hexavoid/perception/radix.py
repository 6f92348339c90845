"""LSD radix sort of non-negative int64 keys into arrays made once (for perception/clusters.py).

Digits of at most ``bit_length(n) + 1`` bits (a table of at most 4n counts), as few passes as
the largest key needs and digits of equal width: one pass for keys below about 2n. Stable:
equal keys keep their order.
"""

from __future__ import annotations

import numpy as np

from hexavoid.jit import njit

__all__ = ["radix_sort"]


@njit
def _bits(x: int) -> int:
    b = 0
    while x > 0:
        x >>= 1
        b += 1
    return b


@njit
def radix_sort(key: np.ndarray, n: int, n_keys: int, key2: np.ndarray, at: np.ndarray,
               at2: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Sort ``key[:n]`` (each in ``[0, n_keys)``); returns the sorted keys and their indices
    (views of ``key`` or ``key2`` and of ``at`` or ``at2``: the arrays ping-pong between
    passes; all four are overwritten). ``counts`` holds at least ``4 n`` entries."""
    bits = _bits(n_keys - 1)
    passes = max(1, -(-bits // (_bits(n) + 1)))
    b = -(-bits // passes)
    size, mask = 1 << b, (1 << b) - 1
    sk, si, dk, di = key, at2, key2, at
    for i in range(n):
        si[i] = i
    shift = 0
    for _ in range(passes):
        for d in range(size):
            counts[d] = 0
        for i in range(n):
            counts[(sk[i] >> shift) & mask] += 1
        total = 0
        for d in range(size):
            total, counts[d] = total + counts[d], total
        for i in range(n):
            k = sk[i]
            d = (k >> shift) & mask
            j = counts[d]
            counts[d] = j + 1
            dk[j], di[j] = k, si[i]
        sk, dk, si, di = dk, sk, di, si
        shift += b
    return sk[:n], si[:n]
