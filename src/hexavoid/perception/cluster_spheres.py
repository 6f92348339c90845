"""One measured sphere per cluster of a frame (issue 16), by the algorithm's own model.

Each cluster of :func:`~hexavoid.perception.clusters.clusters_into` is measured as the
one-cloud frame measured its cloud before clustering: eqs 17-18's bounding sphere for
``proposed`` and ``baseline``
(``ENCLOSE_FARTHEST_PAIR`` or ``ENCLOSE_ALL``), the least-squares sphere for ``robust``
(``ENCLOSE_SPHERE_FIT``).
"""

from __future__ import annotations

import numpy as np

from hexavoid.jit import njit
from hexavoid.perception.bounding import bounding_sphere
from hexavoid.perception.clusters import ClusterWork
from hexavoid.perception.sphere_fit import ENCLOSE_SPHERE_FIT, sphere_fit

__all__ = ["measure_clusters"]


@njit
def measure_clusters(w: ClusterWork, n_clusters: int, enclose: int, fp_work: tuple,
                     out: np.ndarray) -> int:  # fmt: skip
    """Write the sphere of each of the first ``n_clusters`` clusters in ``w`` to the rows of
    ``out`` (C, 4) as ``[cx, cy, cz, r]`` [m, NED], by the model ``enclose``; ``fp_work`` is
    :func:`~hexavoid.perception.bounding.farthest_pair_work` of the largest cluster or more.
    Returns the rows written: ``min(n_clusters, C)`` (the first clusters, by first point)."""
    n = min(n_clusters, out.shape[0])
    for c in range(n):
        P = w.grouped[w.starts[c] : w.starts[c + 1]]
        if enclose == ENCLOSE_SPHERE_FIT:
            centre, radius = sphere_fit(P, fp_work)
        else:
            centre, radius = bounding_sphere(P, enclose, fp_work)
        out[c, 0], out[c, 1], out[c, 2], out[c, 3] = centre[0], centre[1], centre[2], radius
    return n
