"""The settings of perception by clusters (issue 16): a scenario's ``[perception]`` table."""

from __future__ import annotations

from pydantic import Field

from hexavoid.validation import Model, PositiveFloat

__all__ = ["PerceptionParams", "MAX_CLUSTERS"]

MAX_CLUSTERS = 64  # the most clusters a frame measures that a scenario may ask for


class PerceptionParams(Model):
    """How a frame's cloud becomes objects (``docs/tracking.md``): points within
    ``cluster_tol_m`` [m] of each other join one cluster (connected components); a component
    of fewer than ``min_points`` points is noise; at most ``max_clusters`` clusters a frame
    (the first by their first point) are measured, each as one sphere by the algorithm's model.

    ``cluster_tol_m`` must exceed the spacing of one surface's neighbouring returns (the
    obstacles' ``point_spacing_m``, 0.1 m by default: 0.25 m is 2.5 of it) and stay below the
    least gap that should keep two obstacles apart. ``min_points`` 1 counts every return, as
    the single-cloud perception did: a glimpse of one point is a detection.

    ``same_sphere_m`` [m]: two clusters whose points all lie within it of one fitted sphere
    are one obstacle (``perception/same_sphere.py``: this LiDAR sees through a sphere, so the
    field of view can cut one into a front and a back patch); 0 never joins them. The
    obstacles' returns lie on their spheres to rounding, so 1 cm is far above it and far below
    what two different spheres miss by."""

    cluster_tol_m: PositiveFloat = 0.25
    min_points: int = Field(default=1, ge=1)
    max_clusters: int = Field(default=16, ge=1, le=MAX_CLUSTERS)
    same_sphere_m: float = Field(default=0.01, ge=0.0, allow_inf_nan=False)
