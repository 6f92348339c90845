"""The farthest pair of a point cloud, exactly: the input of paper eq 17.

:func:`farthest_pair` is exact (equal to brute force) and near linear on the clouds a LiDAR
returns of a surface, even a whole sphere, where every point has a near-antipode and no test
on boxes or balls of patches rules pairs of patches out. It searches each point's antipodal
window instead. About a centre ``c``, with ``r_p = |p - c|`` and unit ``d_p = (p - c) / r_p``,
``|p - q|^2 = r_p^2 + r_q^2 - 2 r_p r_q d_p.d_q``; for ``r_q <= r_max`` and ``r_p^2 <= t``,
``|p - q|^2 > t`` needs ``d_p.d_q < k_p = (r_p^2 + r_max^2 - t) / (2 r_p r_max)``: ``d_q`` within
the chord ``sqrt(2 + 2 k_p)`` of ``-d_p``, and nothing at all when ``k_p <= -1``. Directions
are bucketed in the cells of a cube map, so a window is a cell or a few. Windows are tight when
``c`` is near the centre of the smallest enclosing ball: ``c`` is the least-squares sphere's
centre or the midpoint of a double-normal pair, whichever promises the cheaper search. Each
test that skips work is an upper bound with a margin far above rounding, or a box bound that
rounding cannot undercut, so the result is the brute-force maximum exactly.
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.jit import njit

__all__ = ["farthest_pair", "farthest_pair_in", "farthest_pair_work", "farthest_pair_brute"]

_BRUTE_MAX_N = 96  # up to this size every pair is checked
_PER_CELL = 2.0  # mean points per direction cell
_CROWDED = 8  # cells with more points also get an exact box test (cheap exact ties)
_FIT_SAMPLES = 256  # points that choose the centre (any centre is exact; a good one is fast)
_REL_SLACK = 1e-9  # windows hold every q with |p - q|^2 > best - slack: far above rounding
_FACE_MIN = 1.0 / math.sqrt(3.0) - 1e-9  # |d_k| of a direction on face k is at least 1/sqrt 3


@njit
def _d2(P: np.ndarray, i: int, j: int) -> float:
    a = P[i, 0] - P[j, 0]
    b = P[i, 1] - P[j, 1]
    c = P[i, 2] - P[j, 2]
    return a * a + b * b + c * c


@njit
def farthest_pair_brute(P: np.ndarray) -> tuple[int, int, float]:
    """Indices and squared distance of the farthest pair, by checking every pair."""
    n = P.shape[0]
    bi, bj, best = 0, 0, -1.0
    for i in range(n):
        for j in range(i + 1, n):
            d = _d2(P, i, j)
            if d > best:
                bi, bj, best = i, j, d
    return bi, bj, max(best, 0.0)


@njit
def _farthest_from(P: np.ndarray, i: int) -> tuple[int, float]:
    bj, best = i, -1.0
    for j in range(P.shape[0]):
        d = _d2(P, i, j)
        if d > best:
            bj, best = j, d
    return bj, best


@njit
def _double_normal(P: np.ndarray) -> tuple[int, int, float]:
    """A pair each of whose points is the other's farthest (a lower bound), from the least x."""
    a = 0
    for i in range(P.shape[0]):
        if P[i, 0] < P[a, 0]:
            a = i
    j, best = _farthest_from(P, a)
    i = a
    for _ in range(32):
        k, d = _farthest_from(P, j)
        if d <= best:
            break
        i, j, best = j, k, d
    return i, j, best


@njit
def _search_cost(P: np.ndarray, stride: int, c: tuple[float, float, float], best: float) -> float:
    """Expected work of the search about ``c``, from a sample: for each point with a window
    (k_p > -1), an overhead plus the points in it, about n (1 + k_p) / 2 (chord ~ angle)."""
    n = P.shape[0]
    r2max = 0.0
    for s in range(0, n, stride):
        r2max = max(r2max, (P[s, 0] - c[0]) ** 2 + (P[s, 1] - c[1]) ** 2 + (P[s, 2] - c[2]) ** 2)
    rmax, cost = math.sqrt(r2max), 0.0
    for s in range(0, n, stride):
        rp = math.sqrt((P[s, 0] - c[0]) ** 2 + (P[s, 1] - c[1]) ** 2 + (P[s, 2] - c[2]) ** 2)
        kap = (rp * rp + r2max - best) / (2.0 * rp * rmax) if rp > 0.0 else 1.0
        if kap > -1.0:
            cost += 16.0 + 0.5 * n * min(1.0 + kap, 2.0)
    return cost


@njit
def _centre(P: np.ndarray, i: int, j: int, best: float) -> tuple[float, float, float]:
    """Of the algebraic least-squares sphere's centre and the midpoint of the pair P[i], P[j]
    (squared distance ``best``), the one the search about which looks cheaper on a sample."""
    n = P.shape[0]
    stride = max(1, n // _FIT_SAMPLES)
    mid = (0.5 * (P[i, 0] + P[j, 0]), 0.5 * (P[i, 1] + P[j, 1]), 0.5 * (P[i, 2] + P[j, 2]))
    ox, oy, oz = P[0, 0], P[0, 1], P[0, 2]  # moments about P[0], for conditioning
    mx = my = mz = sq = sxx = sxy = sxz = syy = syz = szz = bx = by = bz = 0.0
    k = 0
    for s in range(0, n, stride):
        x, y, z = P[s, 0] - ox, P[s, 1] - oy, P[s, 2] - oz
        q = x * x + y * y + z * z
        mx, my, mz, sq = mx + x, my + y, mz + z, sq + q
        sxx, sxy, sxz = sxx + x * x, sxy + x * y, sxz + x * z
        syy, syz, szz = syy + y * y, syz + y * z, szz + z * z
        bx, by, bz = bx + q * x, by + q * y, bz + q * z
        k += 1
    mx, my, mz, sq = mx / k, my / k, mz / k, sq / k
    # |p|^2 = 2 p.c + rho^2 - |c|^2 is linear in c; least squares: cov(p) c = cov(p, |p|^2) / 2
    cxx, cxy, cxz = sxx / k - mx * mx, sxy / k - mx * my, sxz / k - mx * mz
    cyy, cyz, czz = syy / k - my * my, syz / k - my * mz, szz / k - mz * mz
    ux, uy, uz = 0.5 * (bx / k - sq * mx), 0.5 * (by / k - sq * my), 0.5 * (bz / k - sq * mz)
    a00, a01, a02 = cyy * czz - cyz * cyz, cxz * cyz - cxy * czz, cxy * cyz - cyy * cxz
    a11, a12, a22 = cxx * czz - cxz * cxz, cxy * cxz - cxx * cyz, cxx * cyy - cxy * cxy
    det = cxx * a00 + cxy * a01 + cxz * a02
    if not abs(det) > 1e-9 * (cxx + cyy + czz) ** 3:  # flat or collinear: no sphere
        return mid
    fit = (
        ox + (a00 * ux + a01 * uy + a02 * uz) / det,
        oy + (a01 * ux + a11 * uy + a12 * uz) / det,
        oz + (a02 * ux + a12 * uy + a22 * uz) / det,
    )
    return fit if _search_cost(P, stride, fit, best) < _search_cost(P, stride, mid, best) else mid


@njit
def _face(x: float, y: float, z: float) -> tuple[int, float, float, float]:
    """Cube-map face of the direction (x, y, z): k (+) or k + 3 (-) for the largest |component|
    k, that component and the next two (u, v)."""
    ax, ay, az = abs(x), abs(y), abs(z)
    if ax >= ay and ax >= az:
        return (0 if x >= 0.0 else 3), x, y, z
    if ay >= az:
        return (1 if y >= 0.0 else 4), y, z, x
    return (2 if z >= 0.0 else 5), z, x, y


@njit
def _bin(u: float, N: int) -> int:
    """Bin of u in [-1, 1], N bins."""
    return min(max(int((u + 1.0) * 0.5 * N), 0), N - 1)


@njit
def _general_window(w: np.ndarray, ch: float, N: int, spans: np.ndarray) -> int:
    """Every face the chord ``ch`` about the unit ``w`` can reach, as rows [face, u0, u1, v0,
    v1] of ``spans`` (6, 5), from the ranges of d_k (>= 1/sqrt 3 on face k) and u = d_i / d_k.
    Returns the number of rows."""
    rows = 0
    for k in range(3):
        for neg in range(2):
            sk = -w[k] if neg else w[k]
            hi = min(sk + ch, 1.0)
            if hi < _FACE_MIN:
                continue
            lo = max(sk - ch, _FACE_MIN)
            spans[rows, 0] = k + 3 * neg
            for e in range(2):
                wi = w[(k + 1 + e) % 3]
                d0, d1 = max(wi - ch, -1.0), min(wi + ch, 1.0)
                spans[rows, 1 + 2 * e] = _bin(d0 / (lo if d0 < 0.0 else hi) - 1e-12, N)
                spans[rows, 2 + 2 * e] = _bin(d1 / (hi if d1 < 0.0 else lo) + 1e-12, N)
            rows += 1
    return rows


@njit
def _cells_per_face_side(n: int) -> int:
    """N of the cube map for ``n`` bucketed points: about ``_PER_CELL`` points a cell."""
    return max(1, int(math.sqrt(n / (6.0 * _PER_CELL))))


def farthest_pair_work(n: int) -> tuple:
    """Scratch space of :func:`farthest_pair_in` for clouds of up to ``n`` points; a loop that
    bounds a cloud every frame allocates it once. Rows: per point r, cell, index and
    [x, y, z, r]; per cell its offset, max r, crowd row, fill, box and the lists of cells.
    Not compiled: it runs once a world, and compiling it took 1.1 s of a cold start."""
    ncell = 6 * _cells_per_face_side(n) ** 2
    return (
        np.empty(n), np.empty(n, dtype=np.int32), np.empty(n, dtype=np.int32),
        np.empty((n, 4)), np.empty(ncell + 1, dtype=np.int32), np.empty(ncell),
        np.empty(ncell, dtype=np.int32), np.empty(ncell, dtype=np.int32),
        np.empty((ncell, 6)), np.empty(ncell, dtype=np.int32), np.empty(ncell, dtype=np.int32),
    )  # fmt: skip


@njit
def _bucket(
    P: np.ndarray,
    r: np.ndarray,
    c: tuple[float, float, float],
    rmax: float,
    thr: float,
    N: int,
    work: tuple,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Counting sort, by the cube-map cell of the direction from ``c``, of the points that can
    be farther than ``sqrt(thr)`` from another (``r + rmax > sqrt(thr)``), in ``work``.

    Returns the cell offsets (6 N^2 + 1), the original index of each sorted row, the rows
    [x, y, z, r], each cell's max r, the boxes [min xyz, max xyz] of crowded cells (row
    ``crowd[cell]``) and the occupied cells. Cell of (face, iu, iv): (face N + iu) N + iv.
    """
    ncell = 6 * N * N
    cell, index_w, X_w = work[1][: P.shape[0]], work[2], work[3]
    start, rmax_c, crowd, fill = work[4][: ncell + 1], work[5][:ncell], work[6][:ncell], work[7]
    start[:] = 0
    rmax_c[:] = 0.0
    for i in range(P.shape[0]):
        cell[i] = -1
        s = r[i] + rmax
        if s * s > thr:
            cc = 0
            if r[i] > 0.0:
                face, m, u, v = _face(P[i, 0] - c[0], P[i, 1] - c[1], P[i, 2] - c[2])
                cc = (face * N + _bin(u / abs(m), N)) * N + _bin(v / abs(m), N)
            cell[i] = cc
            start[cc + 1] += 1
            rmax_c[cc] = max(rmax_c[cc], r[i])
    n_crowd = n_occ = 0
    for cc in range(ncell):
        size = start[cc + 1]
        start[cc + 1] += start[cc]
        fill[cc] = start[cc]
        if size > 0:
            n_occ += 1
        crowd[cc] = -1
        if size > _CROWDED:
            crowd[cc] = n_crowd
            n_crowd += 1
    index, X = index_w[: start[ncell]], X_w[: start[ncell]]
    for i in range(P.shape[0]):  # read in order, write scattered (cheaper than the reverse)
        cc = cell[i]
        if cc >= 0:
            t = fill[cc]
            fill[cc] += 1
            index[t] = i
            X[t, 0], X[t, 1], X[t, 2], X[t, 3] = P[i, 0], P[i, 1], P[i, 2], r[i]
    box = work[8][:n_crowd]
    occ = work[9][:n_occ]
    n_occ = 0
    for cc in range(ncell):
        if start[cc + 1] > start[cc]:
            occ[n_occ] = cc
            n_occ += 1
        b = crowd[cc]
        if b >= 0:
            for k in range(3):
                lo, hi = math.inf, -math.inf
                for q in range(start[cc], start[cc + 1]):
                    lo, hi = min(lo, X[q, k]), max(hi, X[q, k])
                box[b, k], box[b, 3 + k] = lo, hi
    return start, index, X, rmax_c, crowd, box, occ


@njit
def _slack_thr(best: float, rmax: float) -> float:
    return best - _REL_SLACK * (best + rmax * rmax)


def farthest_pair(P: np.ndarray) -> tuple[int, int, float]:
    """Exact farthest pair of the finite points ``P`` (n, 3): indices ``i < j`` and squared
    distance. Same distance as :func:`farthest_pair_brute` (ties may pick another pair).
    :func:`farthest_pair_in` with scratch space made for ``P``."""
    return farthest_pair_in(P, farthest_pair_work(P.shape[0]))


@njit
def farthest_pair_in(P: np.ndarray, work: tuple) -> tuple[int, int, float]:
    """:func:`farthest_pair` in the scratch space ``work`` of :func:`farthest_pair_work` (made
    for at least ``P.shape[0]`` points)."""
    n = P.shape[0]
    if n <= _BRUTE_MAX_N:
        return farthest_pair_brute(P)
    bi, bj, best = _double_normal(P)
    if best == 0.0:  # every point is the same
        return 0, 1, 0.0
    c = _centre(P, bi, bj, best)
    r = work[0][:n]
    rmax = 0.0
    for i in range(n):
        x, y, z = P[i, 0] - c[0], P[i, 1] - c[1], P[i, 2] - c[2]
        r[i] = math.sqrt(x * x + y * y + z * z)
        rmax = max(rmax, r[i])
    rmax *= 1.0 + 1e-12
    thr = _slack_thr(best, rmax)
    n_keep = 0
    for i in range(n):
        s = r[i] + rmax
        if s * s > thr:
            n_keep += 1
    N = _cells_per_face_side(n_keep)
    start, index, X, rmax_c, crowd, box, occ = _bucket(P, r, c, rmax, thr, N, work)
    neg_from = 3 * N * N  # the first cell of the - faces
    spans = np.empty((6, 5), dtype=np.int64)
    cand = work[10]
    w = np.empty(3)
    for t in range(X.shape[0]):
        xp, yp, zp, rp = X[t, 0], X[t, 1], X[t, 2], X[t, 3]
        kap = (rp * rp + rmax * rmax - thr) / (2.0 * rp * rmax) if rp > 0.0 else 2.0
        if kap <= -1.0:
            continue
        # a pair is searched from its point on a + face, and from a - face among - faces only
        neg = start[neg_from] <= t
        # the cells to search: one block of one face (the usual case), or a list
        block, face, u0, u1, v0, v1, n_cand = False, 0, 0, 0, 0, 0, occ.shape[0] + 1
        if rp * rp <= thr and kap < 1.0:
            ch = math.sqrt(2.0 + 2.0 * kap) + 1e-12
            ir = 1.0 / rp
            w0, w1, w2 = (c[0] - xp) * ir, (c[1] - yp) * ir, (c[2] - zp) * ir  # -d_p
            face, wk, wu, wv = _face(w0, w1, w2)
            m = abs(wk)
            if m - abs(wu) > 1.5 * ch + 1e-12 and m - abs(wv) > 1.5 * ch + 1e-12 and m > 0.5 + ch:
                # all on this face (|d_k| - |d_i| >= m - |w_i| - sqrt(2) ch > 0), and along
                # the chord |grad u| <= 1 / d_k^2, so |du| <= ch / (m - ch)^2
                if neg and face < 3:
                    continue
                g = ch / ((m - ch) * (m - ch)) + 1e-12
                u0, u1 = _bin(wu / m - g, N), _bin(wu / m + g, N)
                v0, v1 = _bin(wv / m - g, N), _bin(wv / m + g, N)
                block, n_cand = True, (u1 - u0 + 1) * (v1 - v0 + 1)
            else:
                w[0], w[1], w[2] = w0, w1, w2
                rows = _general_window(w, ch, N, spans)
                n_cand = 0
                for s in range(rows):
                    n_cand += (spans[s, 2] - spans[s, 1] + 1) * (spans[s, 4] - spans[s, 3] + 1)
                if n_cand <= occ.shape[0]:
                    n_cand = 0
                    for s in range(rows):
                        if spans[s, 0] >= 3 or not neg:
                            for iu in range(spans[s, 1], spans[s, 2] + 1):
                                for iv in range(spans[s, 3], spans[s, 4] + 1):
                                    cand[n_cand] = (spans[s, 0] * N + iu) * N + iv
                                    n_cand += 1
        if n_cand > occ.shape[0]:  # fewer occupied cells than the window has
            block, n_cand = False, 0
            for cc in occ:
                if cc >= neg_from or not neg:
                    cand[n_cand] = cc
                    n_cand += 1
        iu, iv = u0, v0
        for e in range(n_cand):
            if block:
                cc = (face * N + iu) * N + iv
                iv += 1
                if iv > v1:
                    iu, iv = iu + 1, v0
            else:
                cc = cand[e]
            s = rp + rmax_c[cc]
            if s * s <= thr:
                continue
            if start[cc + 1] - start[cc] > _CROWDED:  # exact under rounding (monotone)
                b = crowd[cc]
                e0 = max(xp - box[b, 0], box[b, 3] - xp)
                e1 = max(yp - box[b, 1], box[b, 4] - yp)
                e2 = max(zp - box[b, 2], box[b, 5] - zp)
                if e0 * e0 + e1 * e1 + e2 * e2 <= best:
                    continue
            for q in range(start[cc], start[cc + 1]):
                dx, dy, dz = xp - X[q, 0], yp - X[q, 1], zp - X[q, 2]
                d = dx * dx + dy * dy + dz * dz
                if d > best:
                    bi, bj, best = int(index[t]), int(index[q]), d
                    thr = _slack_thr(best, rmax)
    return (bi, bj, best) if bi < bj else (bj, bi, best)
