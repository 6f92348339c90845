"""The minimum-cost assignment of tracks to clusters, compiled (scipy's
``linear_sum_assignment`` cannot be called from numba).

:func:`assign_min_cost` is the Hungarian method in its shortest-augmenting-path form
(Kuhn-Munkres with potentials, O(r^2 c) for r <= c): every row of the smaller side gets a
distinct column and the total cost is the least possible, as scipy's. A rectangular problem
with more rows than columns is solved transposed. Its scratch arrays come from
:func:`assignment_work`, made once for the largest problem (the tracker's: its track capacity
by its cluster capacity), so that a frame allocates nothing.
"""

from __future__ import annotations

import numpy as np

from hexavoid.jit import njit

__all__ = ["assignment_work", "assign_min_cost"]


def assignment_work(max_rows: int, max_cols: int) -> tuple:
    """The scratch of :func:`assign_min_cost` for problems up to ``max_rows`` x ``max_cols``
    (either way round): potentials, the column matching and the search's arrays."""
    m = max(max_rows, max_cols) + 1
    return (np.empty(m), np.empty(m), np.empty(m, np.int64), np.empty(m, np.int64),
            np.empty(m), np.empty(m, np.bool_))  # fmt: skip


@njit
def _cost(C: np.ndarray, i: int, j: int, transposed: bool) -> float:
    return C[j, i] if transposed else C[i, j]


@njit
def assign_min_cost(C: np.ndarray, n_rows: int, n_cols: int, row_col: np.ndarray,
                    work: tuple) -> float:  # fmt: skip
    """Assign the rows of ``C[:n_rows, :n_cols]`` (finite costs) to distinct columns, or the
    columns to distinct rows when there are fewer columns, at the least total cost; write
    each row's column (-1 for a row left out) to ``row_col[:n_rows]`` and return the total."""
    for i in range(n_rows):
        row_col[i] = -1
    transposed = n_rows > n_cols
    n, m = (n_cols, n_rows) if transposed else (n_rows, n_cols)
    if n == 0:
        return 0.0
    u, v, p, way, minv, used = work  # 1-based: index 0 is the search's virtual start
    for j in range(m + 1):
        u[j] = v[j] = 0.0
        p[j] = 0
    for i in range(1, n + 1):
        p[0], j0 = i, 0
        for j in range(m + 1):
            minv[j], used[j] = np.inf, False
        while True:  # Dijkstra on reduced costs to the first free column
            used[j0] = True
            i0, delta, j1 = p[j0], np.inf, 0
            for j in range(1, m + 1):
                if not used[j]:
                    cur = _cost(C, i0 - 1, j - 1, transposed) - u[i0] - v[j]
                    if cur < minv[j]:
                        minv[j], way[j] = cur, j0
                    if minv[j] < delta:
                        delta, j1 = minv[j], j
            for j in range(m + 1):
                if used[j]:
                    u[p[j]] += delta
                    v[j] -= delta
                else:
                    minv[j] -= delta
            j0 = j1
            if p[j0] == 0:
                break
        while j0 != 0:  # augment along the path
            j1 = way[j0]
            p[j0] = p[j1]
            j0 = j1
    total = 0.0
    for j in range(1, m + 1):
        if p[j] != 0:
            r, c = (j - 1, p[j] - 1) if transposed else (p[j] - 1, j - 1)
            row_col[r] = c
            total += C[r, c]
    return total
